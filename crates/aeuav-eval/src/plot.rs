//! Success, precision and normalized precision plots as OTB and LaSOT draw them (one curve per
//! tracker, the score in the legend, best first), and IoU over time; PNG and SVG. Text is set
//! in DejaVu Sans, embedded, so plots look the same on any machine.

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::io::{EvalError, Result};
use crate::report::TrackerResult;

/// Plot size, px.
const SIZE: (u32, u32) = (800, 600);
const FONT: &str = "sans-serif";

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // DejaVu Sans is a valid TrueType font; failing would only leave text undrawn.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
    });
}

/// One curve of a plot.
#[derive(Clone, Debug)]
pub struct Curve<'a> {
    /// Legend label (the score is prefixed).
    pub name: &'a str,
    /// `(x, y)` points.
    pub points: Vec<(f64, f64)>,
    /// The score shown in the legend.
    pub score: f64,
}

/// What a plot shows.
#[derive(Clone, Debug)]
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
    pub legend: SeriesLabelPosition,
    /// Digits of the legend score.
    pub score_digits: usize,
    /// Line width, px (dense series read better thin, and plotters' wide strokes overshoot on
    /// near-vertical segments).
    pub stroke: u32,
}

fn palette(i: usize) -> RGBColor {
    const COLOURS: [RGBColor; 10] = [
        RGBColor(214, 39, 40),
        RGBColor(31, 119, 180),
        RGBColor(44, 160, 44),
        RGBColor(255, 127, 14),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    COLOURS[i % COLOURS.len()]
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
        let colour = palette(rank);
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
        .position(spec.legend.clone())
        .label_font((FONT, 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    root.present()
}

/// Draws `spec` to `<stem>.png` and `<stem>.svg`.
pub fn write_plot(stem: &Path, spec: &PlotSpec<'_>) -> Result<()> {
    register_font();
    let failed = |path: &Path, e: &dyn std::fmt::Display| EvalError::Io {
        action: "drawing",
        path: path.to_path_buf(),
        source: std::io::Error::other(e.to_string()),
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

/// The three suite plots of `trackers` in `dir`: `success`, `precision`, `norm_precision`.
pub fn write_suite_plots(dir: &Path, trackers: &[TrackerResult]) -> Result<()> {
    let curves = |curve: fn(&TrackerResult) -> (&[f64], f64), step: f64| -> Vec<Curve<'_>> {
        trackers
            .iter()
            .map(|t| {
                let (values, score) = curve(t);
                Curve {
                    name: &t.name,
                    points: values
                        .iter()
                        .enumerate()
                        .map(|(k, &v)| (k as f64 * step, v))
                        .collect(),
                    score,
                }
            })
            .collect()
    };
    write_plot(
        &dir.join("success"),
        &PlotSpec {
            title: "Success plots of OPE",
            x_label: "Overlap threshold",
            y_label: "Success rate",
            x_range: (0.0, 1.0),
            y_range: (0.0, 1.0),
            curves: curves(
                |t| {
                    (
                        &t.overall.curves.success_curve,
                        t.overall.curves.success_auc / 100.0,
                    )
                },
                0.05,
            ),
            legend: SeriesLabelPosition::LowerLeft,
            score_digits: 3,
            stroke: 2,
        },
    )?;
    write_plot(
        &dir.join("precision"),
        &PlotSpec {
            title: "Precision plots of OPE",
            x_label: "Location error threshold (px)",
            y_label: "Precision",
            x_range: (0.0, 50.0),
            y_range: (0.0, 1.0),
            curves: curves(
                |t| {
                    (
                        &t.overall.curves.precision_curve,
                        t.overall.curves.precision_20 / 100.0,
                    )
                },
                1.0,
            ),
            legend: SeriesLabelPosition::LowerRight,
            score_digits: 3,
            stroke: 2,
        },
    )?;
    write_plot(
        &dir.join("norm_precision"),
        &PlotSpec {
            title: "Normalized precision plots of OPE",
            x_label: "Normalized location error threshold",
            y_label: "Normalized precision",
            x_range: (0.0, 0.5),
            y_range: (0.0, 1.0),
            curves: curves(
                |t| {
                    (
                        &t.overall.curves.norm_precision_curve,
                        t.overall.curves.norm_precision_02 / 100.0,
                    )
                },
                0.01,
            ),
            legend: SeriesLabelPosition::LowerRight,
            score_digits: 3,
            stroke: 2,
        },
    )
}

/// IoU over time of one sequence, one curve per tracker (mean IoU in the legend), to
/// `<stem>.png` and `<stem>.svg`.
pub fn write_iou_over_time(
    stem: &Path,
    title: &str,
    series: &[(&str, &[(i64, f64)])],
) -> Result<()> {
    let end = series
        .iter()
        .filter_map(|(_, p)| p.last().map(|&(t, _)| t as f64 * 1e-6))
        .fold(1e-3, f64::max);
    let curves = series
        .iter()
        .map(|(name, points)| {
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
    write_plot(
        stem,
        &PlotSpec {
            title,
            x_label: "Time (s)",
            y_label: "IoU",
            x_range: (0.0, end),
            y_range: (0.0, 1.0),
            curves,
            legend: SeriesLabelPosition::LowerLeft,
            score_digits: 3,
            stroke: 1,
        },
    )
}
