//! Success, precision and normalized precision plots as OTB and LaSOT draw them (one curve per
//! tracker, its score in the legend, best first), and IoU over time; each as PNG and SVG,
//! 800×600 px, drawn by `plotters`. Text is set in DejaVu Sans, embedded, so plots look the
//! same on any machine. Series colours come from [`palette::series_colour`] by rank.
//!
//! The functions take plain data: curves as `(x, y)` points with a score, labels and ranges.
//! What the points mean (thresholds, steps, score units) is the evaluator's business.

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{Result, VizError};
use crate::palette;

/// Plot size, px.
pub const SIZE: (u32, u32) = (800, 600);
const FONT: &str = "sans-serif";

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // DejaVu Sans is a valid TrueType font; failing would only leave text undrawn.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
    });
}

/// One curve of a plot.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve<'a> {
    /// Legend label (the score is prefixed).
    pub name: &'a str,
    /// `(x, y)` points, in the plot's units.
    pub points: Vec<(f64, f64)>,
    /// The score shown in the legend (curves are ranked by it).
    pub score: f64,
}

/// Where the legend sits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LegendPosition {
    /// Top left.
    UpperLeft,
    /// Top right.
    UpperRight,
    /// Bottom left.
    LowerLeft,
    /// Bottom right.
    LowerRight,
}

impl LegendPosition {
    const fn to_plotters(self) -> SeriesLabelPosition {
        match self {
            Self::UpperLeft => SeriesLabelPosition::UpperLeft,
            Self::UpperRight => SeriesLabelPosition::UpperRight,
            Self::LowerLeft => SeriesLabelPosition::LowerLeft,
            Self::LowerRight => SeriesLabelPosition::LowerRight,
        }
    }
}

/// What a plot shows.
#[derive(Clone, Debug, PartialEq)]
pub struct PlotSpec<'a> {
    /// Title.
    pub title: &'a str,
    /// X axis label.
    pub x_label: &'a str,
    /// Y axis label.
    pub y_label: &'a str,
    /// X range.
    pub x_range: (f64, f64),
    /// Y range.
    pub y_range: (f64, f64),
    /// The curves, drawn best score first.
    pub curves: Vec<Curve<'a>>,
    /// Legend position.
    pub legend: LegendPosition,
    /// Digits of the legend score.
    pub score_digits: usize,
    /// Line width, px (dense series read better thin, and plotters' wide strokes overshoot on
    /// near-vertical segments).
    pub stroke: u32,
}

impl<'a> PlotSpec<'a> {
    fn otb(
        title: &'a str,
        x_label: &'a str,
        y_label: &'a str,
        x_max: f64,
        legend: LegendPosition,
        curves: Vec<Curve<'a>>,
    ) -> Self {
        Self {
            title,
            x_label,
            y_label,
            x_range: (0.0, x_max),
            y_range: (0.0, 1.0),
            curves,
            legend,
            score_digits: 3,
            stroke: 2,
        }
    }

    /// The success plot of OPE: success rate (fraction) over the overlap threshold in `[0, 1]`;
    /// scores are the AUC as a fraction.
    ///
    /// # Examples
    /// ```
    /// use aeuav_viz::plot::{Curve, PlotSpec, write_plot};
    ///
    /// let dir = tempfile::tempdir()?;
    /// let points = (0..=20).map(|k| (f64::from(k) * 0.05, 1.0 - f64::from(k) / 20.0)).collect();
    /// let curve = Curve { name: "FSFT", points, score: 0.524 };
    /// write_plot(&dir.path().join("success"), &PlotSpec::success(vec![curve]))?;
    /// assert!(dir.path().join("success.png").exists() && dir.path().join("success.svg").exists());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn success(curves: Vec<Curve<'a>>) -> Self {
        Self::otb(
            "Success plots of OPE",
            "Overlap threshold",
            "Success rate",
            1.0,
            LegendPosition::LowerLeft,
            curves,
        )
    }

    /// The precision plot of OPE: precision (fraction) over the location error threshold in
    /// `[0, 50]` px; scores are the precision at 20 px as a fraction.
    #[must_use]
    pub fn precision(curves: Vec<Curve<'a>>) -> Self {
        Self::otb(
            "Precision plots of OPE",
            "Location error threshold (px)",
            "Precision",
            50.0,
            LegendPosition::LowerRight,
            curves,
        )
    }

    /// The normalized precision plot of OPE: normalized precision (fraction) over the
    /// normalized location error threshold in `[0, 0.5]`; scores are the value at 0.2 as a
    /// fraction.
    #[must_use]
    pub fn norm_precision(curves: Vec<Curve<'a>>) -> Self {
        Self::otb(
            "Normalized precision plots of OPE",
            "Normalized location error threshold",
            "Normalized precision",
            0.5,
            LegendPosition::LowerRight,
            curves,
        )
    }

    /// IoU over time of one sequence: one curve per tracker from `(t_micros, iou)` points (a
    /// NaN IoU drawn as 0), time in seconds on the x axis, the mean IoU as the score.
    #[must_use]
    pub fn iou_over_time(title: &'a str, series: &[(&'a str, &[(i64, f64)])]) -> Self {
        let end = series
            .iter()
            .filter_map(|(_, p)| p.last().map(|&(t, _)| t as f64 * 1e-6))
            .fold(1e-3, f64::max);
        let curves = series
            .iter()
            .map(|&(name, points)| {
                let finite: Vec<(f64, f64)> = points
                    .iter()
                    .map(|&(t, v)| (t as f64 * 1e-6, if v.is_finite() { v } else { 0.0 }))
                    .collect();
                let mean = finite.iter().map(|p| p.1).sum::<f64>() / finite.len().max(1) as f64;
                Curve {
                    name,
                    points: finite,
                    score: mean,
                }
            })
            .collect();
        Self {
            title,
            x_label: "Time (s)",
            y_label: "IoU",
            x_range: (0.0, end),
            y_range: (0.0, 1.0),
            curves,
            legend: LegendPosition::LowerLeft,
            score_digits: 3,
            stroke: 1,
        }
    }
}

fn rgb(c: palette::Colour) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    spec: &PlotSpec<'_>,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(root)
        .caption(spec.title, (FONT, 24))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(60)
        .build_cartesian_2d(
            spec.x_range.0..spec.x_range.1,
            spec.y_range.0..spec.y_range.1,
        )?;
    chart
        .configure_mesh()
        .x_desc(spec.x_label)
        .y_desc(spec.y_label)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .light_line_style(RGBColor(235, 235, 235))
        .max_light_lines(4)
        .draw()?;
    let mut order: Vec<usize> = (0..spec.curves.len()).collect();
    order.sort_by(|&a, &b| spec.curves[b].score.total_cmp(&spec.curves[a].score));
    for (rank, &i) in order.iter().enumerate() {
        let curve = &spec.curves[i];
        let colour = rgb(palette::series_colour(rank));
        let style = ShapeStyle::from(colour).stroke_width(spec.stroke);
        chart
            .draw_series(LineSeries::new(curve.points.iter().copied(), style))?
            .label(format!(
                "[{:.*}] {}",
                spec.score_digits, curve.score, curve.name
            ))
            .legend(move |(x, y)| {
                PathElement::new(
                    vec![(x, y), (x + 24, y)],
                    ShapeStyle::from(colour).stroke_width(2),
                )
            });
    }
    chart
        .configure_series_labels()
        .position(spec.legend.to_plotters())
        .label_font((FONT, 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    root.present()
}

/// Draws `spec` to `<stem>.png` and `<stem>.svg` (the directory must exist).
///
/// # Errors
/// [`VizError::Plot`] naming the file that could not be drawn or written.
pub fn write_plot(stem: &Path, spec: &PlotSpec<'_>) -> Result<()> {
    register_font();
    let failed = |path: &Path, e: &dyn std::fmt::Display| VizError::Plot {
        path: path.to_path_buf(),
        detail: e.to_string(),
    };
    let svg = stem.with_extension("svg");
    {
        let root = SVGBackend::new(&svg, SIZE).into_drawing_area();
        draw(&root, spec).map_err(|e| failed(&svg, &e))?;
    }
    let png = stem.with_extension("png");
    let mut pixels = vec![255u8; (SIZE.0 * SIZE.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, SIZE).into_drawing_area();
        draw(&root, spec).map_err(|e| failed(&png, &e))?;
    }
    let image = image::RgbImage::from_raw(SIZE.0, SIZE.1, pixels)
        .ok_or_else(|| failed(&png, &"pixel buffer of the wrong size"))?;
    image.save(&png).map_err(|e| failed(&png, &e))
}
