//! Sensor geometry and boxes in sensor space.
//!
//! Sensor space: pixel `(x, y)` covers `[x, x + 1) × [y, y + 1)`, x to the right, y down, origin
//! at the top-left corner of the top-left pixel. Boxes are given by their centre and size in
//! pixels (`cx, cy, w, h`), the convention of the AE-UAV annotations.

/// The pixel array of an event camera.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SensorGeometry {
    /// Number of columns (x runs over `0..width`).
    pub width: u16,
    /// Number of rows (y runs over `0..height`).
    pub height: u16,
}

impl SensorGeometry {
    /// Prophesee EVK4 HD (IMX636), the AE-UAV camera: 1280 × 720.
    pub const EVK4_HD: Self = Self {
        width: 1280,
        height: 720,
    };

    /// A geometry of `width × height` pixels.
    ///
    /// # Errors
    /// [`GeometryError::Empty`] when either side is zero.
    pub const fn new(width: u16, height: u16) -> Result<Self, GeometryError> {
        if width == 0 || height == 0 {
            return Err(GeometryError::Empty { width, height });
        }
        Ok(Self { width, height })
    }

    /// Whether pixel `(x, y)` lies on the sensor.
    #[must_use]
    #[inline]
    pub const fn contains(&self, x: u16, y: u16) -> bool {
        x < self.width && y < self.height
    }

    /// Number of pixels.
    #[must_use]
    pub const fn pixel_count(&self) -> usize {
        self.width as usize * self.height as usize
    }
}

impl std::fmt::Display for SensorGeometry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}x{}", self.width, self.height)
    }
}

impl std::str::FromStr for SensorGeometry {
    type Err = GeometryError;

    /// Parses `WIDTHxHEIGHT`, e.g. `1280x720`.
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let bad = || GeometryError::Unparsable {
            text: text.to_owned(),
        };
        let (w, h) = text.trim().split_once(['x', 'X']).ok_or_else(bad)?;
        let width = w.trim().parse().map_err(|_| bad())?;
        let height = h.trim().parse().map_err(|_| bad())?;
        Self::new(width, height)
    }
}

/// An axis-aligned box in sensor space, by centre and size, in pixels.
///
/// # Examples
/// ```
/// use fsft_core::{BoundingBox, GeometryError, SensorGeometry};
///
/// let b = BoundingBox { cx: 640.0, cy: 360.0, w: 30.0, h: 20.0 };
/// assert!(b.is_valid() && b.validate_in(SensorGeometry::EVK4_HD).is_ok());
/// let away = BoundingBox { cx: -100.0, ..b };
/// assert!(matches!(
///     away.validate_in(SensorGeometry::EVK4_HD),
///     Err(GeometryError::BoxOutsideSensor { .. })
/// ));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct BoundingBox {
    /// Centre x in sensor pixels.
    pub cx: f32,
    /// Centre y in sensor pixels.
    pub cy: f32,
    /// Width in pixels.
    pub w: f32,
    /// Height in pixels.
    pub h: f32,
}

impl BoundingBox {
    /// Whether every field is finite and the size positive.
    #[must_use]
    pub fn is_valid(&self) -> bool {
        [self.cx, self.cy, self.w, self.h]
            .iter()
            .all(|v| v.is_finite())
            && self.w > 0.0
            && self.h > 0.0
    }

    /// Intersection over union with `other` by the workspace's one rule, [`iou_cxcywh`] (in
    /// f64, from the f32 fields): in `[0, 1]`, 0 when either box is not
    /// [valid](Self::is_valid).
    ///
    /// # Examples
    /// ```
    /// use fsft_core::BoundingBox;
    ///
    /// let a = BoundingBox { cx: 5.0, cy: 5.0, w: 10.0, h: 10.0 };
    /// let b = BoundingBox { cx: 10.0, ..a }; // half of `a`, shifted right
    /// assert!((a.iou(&b) - 1.0 / 3.0).abs() < 1e-12);
    /// assert_eq!(a.iou(&a), 1.0);
    /// assert_eq!(a.iou(&BoundingBox { w: 0.0, ..a }), 0.0); // degenerate: 0, never NaN
    /// ```
    #[must_use]
    pub fn iou(&self, other: &Self) -> f64 {
        let wide = |b: &Self| {
            [
                f64::from(b.cx),
                f64::from(b.cy),
                f64::from(b.w),
                f64::from(b.h),
            ]
        };
        iou_cxcywh(wide(self), wide(other))
    }

    /// Checks that the box is finite, has a positive size and overlaps the sensor.
    ///
    /// # Errors
    /// [`GeometryError::BoxNotFinite`], [`GeometryError::BoxEmpty`] or
    /// [`GeometryError::BoxOutsideSensor`], naming the box.
    pub fn validate_in(&self, sensor: SensorGeometry) -> Result<(), GeometryError> {
        let Self { cx, cy, w, h } = *self;
        if ![cx, cy, w, h].iter().all(|v| v.is_finite()) {
            return Err(GeometryError::BoxNotFinite { cx, cy, w, h });
        }
        if w <= 0.0 || h <= 0.0 {
            return Err(GeometryError::BoxEmpty { w, h });
        }
        let inside_x = cx + w / 2.0 > 0.0 && cx - w / 2.0 < f32::from(sensor.width);
        let inside_y = cy + h / 2.0 > 0.0 && cy - h / 2.0 < f32::from(sensor.height);
        if !(inside_x && inside_y) {
            return Err(GeometryError::BoxOutsideSensor {
                cx,
                cy,
                w,
                h,
                sensor,
            });
        }
        Ok(())
    }
}

/// Intersection over union of two boxes given as centre and size `[cx, cy, w, h]`, px: the one
/// IoU rule of the workspace (the tracker's mode choice, the annotator's checks and every score
/// of the evaluator use it).
///
/// Continuous coordinates, no "+1" pixel convention (got10k's `rect_iou`, pysot's
/// `overlap_ratio`): a box spans `[cx − w/2, cx − w/2 + w)` (computed so, from its corner) and
/// the same in y. The result is clipped to `[0, 1]`, and is 0 when either box has a non-finite
/// value or a side that is not positive: a degenerate box overlaps nothing, and the result is
/// never NaN.
#[must_use]
pub fn iou_cxcywh(a: [f64; 4], b: [f64; 4]) -> f64 {
    let valid = |[cx, cy, w, h]: [f64; 4]| {
        cx.is_finite() && cy.is_finite() && w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0
    };
    if !valid(a) || !valid(b) {
        return 0.0;
    }
    let corner = |[cx, cy, w, h]: [f64; 4]| [cx - 0.5 * w, cy - 0.5 * h, w, h];
    let [ax, ay, aw, ah] = corner(a);
    let [bx, by, bw, bh] = corner(b);
    let iw = ((ax + aw).min(bx + bw) - ax.max(bx)).max(0.0);
    let ih = ((ay + ah).min(by + bh) - ay.max(by)).max(0.0);
    let inter = iw * ih;
    let union = aw * ah + bw * bh - inter;
    if union > 0.0 {
        (inter / union).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// A point in sensor pixels: x to the right, y down, origin at the top-left corner of the
/// top-left pixel (so pixel `(x, y)`'s centre is `(x + ½, y + ½)`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(from = "(f32, f32)", into = "(f32, f32)")
)]
pub struct Point2 {
    /// Column coordinate, px.
    pub x: f32,
    /// Row coordinate, px.
    pub y: f32,
}

impl Point2 {
    /// The point `(x, y)`, px.
    #[must_use]
    pub const fn new(x: f32, y: f32) -> Self {
        Self { x, y }
    }
}

/// From `(x, y)`, px (serialized so too: `[x, y]`).
impl From<(f32, f32)> for Point2 {
    fn from((x, y): (f32, f32)) -> Self {
        Self { x, y }
    }
}

impl From<Point2> for (f32, f32) {
    fn from(v: Point2) -> Self {
        (v.x, v.y)
    }
}

/// A velocity in the sensor plane, px/s (x to the right, y down).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(from = "(f32, f32)", into = "(f32, f32)")
)]
pub struct Velocity {
    /// Rate along x, px/s.
    pub x: f32,
    /// Rate along y, px/s.
    pub y: f32,
}

impl Velocity {
    /// The velocity `(x, y)`, px/s.
    #[must_use]
    pub const fn new(x: f32, y: f32) -> Self {
        Self { x, y }
    }
}

/// From `(x, y)`, px/s (serialized so too: `[x, y]`).
impl From<(f32, f32)> for Velocity {
    fn from((x, y): (f32, f32)) -> Self {
        Self { x, y }
    }
}

impl From<Velocity> for (f32, f32) {
    fn from(v: Velocity) -> Self {
        (v.x, v.y)
    }
}

/// A sensor geometry or a box that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GeometryError {
    /// A sensor side is zero.
    #[error("sensor geometry {width}x{height} has no pixels")]
    Empty {
        /// Width given.
        width: u16,
        /// Height given.
        height: u16,
    },
    /// Not of the form `WIDTHxHEIGHT`.
    #[error("cannot read {text:?} as a sensor geometry WIDTHxHEIGHT (e.g. 1280x720)")]
    Unparsable {
        /// The text given.
        text: String,
    },
    /// A box coordinate is NaN or infinite.
    #[error("box (cx {cx}, cy {cy}, w {w}, h {h}) has a non-finite coordinate")]
    BoxNotFinite {
        /// Centre x.
        cx: f32,
        /// Centre y.
        cy: f32,
        /// Width.
        w: f32,
        /// Height.
        h: f32,
    },
    /// A box side is zero or negative.
    #[error("box size {w}x{h} is not positive")]
    BoxEmpty {
        /// Width.
        w: f32,
        /// Height.
        h: f32,
    },
    /// A box does not overlap the sensor at all.
    #[error("box (cx {cx}, cy {cy}, w {w}, h {h}) lies outside the {sensor} sensor")]
    BoxOutsideSensor {
        /// Centre x.
        cx: f32,
        /// Centre y.
        cy: f32,
        /// Width.
        w: f32,
        /// Height.
        h: f32,
        /// The sensor.
        sensor: SensorGeometry,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn geometry_parses_and_prints() {
        let g: SensorGeometry = "1280x720".parse().unwrap();
        assert_eq!(g, SensorGeometry::EVK4_HD);
        assert_eq!(g.to_string(), "1280x720");
        assert!("0x720".parse::<SensorGeometry>().is_err());
        assert!("1280*720".parse::<SensorGeometry>().is_err());
    }

    #[test]
    fn box_outside_sensor_rejected() {
        let sensor = SensorGeometry::EVK4_HD;
        let inside = BoundingBox {
            cx: 10.0,
            cy: 10.0,
            w: 4.0,
            h: 4.0,
        };
        assert!(inside.validate_in(sensor).is_ok());
        let outside = BoundingBox {
            cx: 2000.0,
            cy: 10.0,
            w: 4.0,
            h: 4.0,
        };
        assert!(matches!(
            outside.validate_in(sensor),
            Err(GeometryError::BoxOutsideSensor { .. })
        ));
        let empty = BoundingBox {
            cx: 10.0,
            cy: 10.0,
            w: 0.0,
            h: 4.0,
        };
        assert!(matches!(
            empty.validate_in(sensor),
            Err(GeometryError::BoxEmpty { .. })
        ));
        let nan = BoundingBox {
            cx: f32::NAN,
            cy: 10.0,
            w: 1.0,
            h: 4.0,
        };
        assert!(matches!(
            nan.validate_in(sensor),
            Err(GeometryError::BoxNotFinite { .. })
        ));
    }
}
