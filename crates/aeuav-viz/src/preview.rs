//! A scene's preview: events accumulated over the whole sensor (the last event of a pixel
//! deciding its colour) on the neutral background, the truth box, and the inset zoom on it.

use fsft_core::{BoundingBox, EventPacket, SensorGeometry};
use image::{Rgb, RgbImage};

use crate::draw::{draw_box, inset_zoom};
use crate::palette::{BACKGROUND, TRUTH, polarity_colour};

/// The preview of `events` with `truth` outlined and magnified (events outside `sensor` are not
/// drawn).
///
/// # Examples
/// ```
/// use aeuav_viz::palette::{OFF, TRUTH};
/// use aeuav_viz::preview::preview;
/// use fsft_core::{BoundingBox, EventPacket, SensorGeometry};
///
/// let sensor = SensorGeometry::new(640, 480)?;
/// let events = EventPacket::new(&[300], &[200], &[1_000], &[0], 0, 1_001)?;
/// let truth = BoundingBox { cx: 300.5, cy: 200.5, w: 10.0, h: 10.0 };
/// let img = preview(sensor, &events, &truth);
/// assert_eq!(img.get_pixel(300, 200).0, OFF);
/// assert_eq!(img.get_pixel(294, 200).0, TRUTH);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[must_use]
pub fn preview(sensor: SensorGeometry, events: &EventPacket<'_>, truth: &BoundingBox) -> RgbImage {
    let (w, h) = (u32::from(sensor.width), u32::from(sensor.height));
    let mut img = RgbImage::from_pixel(w, h, Rgb(BACKGROUND));
    for ((&x, &y), &p) in events.x().iter().zip(events.y()).zip(events.polarity()) {
        if let Some(pixel) = img.get_pixel_mut_checked(u32::from(x), u32::from(y)) {
            *pixel = Rgb(polarity_colour(p));
        }
    }
    draw_box(&mut img, truth, TRUTH);
    inset_zoom(&mut img, truth);
    img
}
