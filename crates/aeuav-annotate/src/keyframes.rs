//! Keyframes: the sparse boxes an annotator draws, and the files they come in.
//!
//! - CSV with a header naming the columns: `t_us,cx,cy,w,h` (centre boxes, the layout every tool of
//!   this workspace writes) or `t_us,x,y,w,h` (top-left corner boxes), optionally `weight`; columns
//!   in any order, extra columns ignored. Without a header the columns are positional
//!   `t_us, a, b, w, h[, weight]` and [`BoxConvention`] says whether `a, b` are the centre or the
//!   corner.
//! - The AE-UAV layout: `<record>.txt`, one keyframe per line at frame indices of a 15 fps
//!   annotation clock. Its column order is not published, so it is an explicit
//!   [`AeuavLayout::columns`]; the default assumption is `frame,x,y,w,h` (top-left corner boxes,
//!   as the tracking toolkits' text ground truth), see [`AeuavLayout`].
//!
//! Both are read through [`crate::text_table`] (the `csv` crate, with the delimiter sniffed from
//! the first data line): fields may be separated by commas, spaces or tabs, mixed or padded;
//! comment lines (`#`) and blank lines are skipped; CRLF line ends and a UTF-8 byte-order mark
//! are accepted; a field may be quoted. Errors name the file and the line.

use std::io::BufRead;
use std::path::Path;

use fsft_core::BoundingBox;

use crate::error::{AnnotateError, Field, Result};
use crate::text_table::{Separators, TableError, TextTable};

/// One annotated box: time, centre and size in sensor pixels, and the weight of its residual in
/// the fit (1 unless given).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Keyframe {
    /// Time, µs of the sensor clock.
    pub timestamp_micros: i64,
    /// Centre x, px.
    pub cx: f64,
    /// Centre y, px.
    pub cy: f64,
    /// Width, px.
    pub w: f64,
    /// Height, px.
    pub h: f64,
    /// Weight of this keyframe's squared residual (positive).
    pub weight: f64,
}

impl Keyframe {
    /// A keyframe of weight 1.
    #[must_use]
    pub fn new(timestamp_micros: i64, [cx, cy, w, h]: [f64; 4]) -> Self {
        Self {
            timestamp_micros,
            cx,
            cy,
            w,
            h,
            weight: 1.0,
        }
    }

    /// `[cx, cy, w, h]`.
    #[must_use]
    pub fn values(&self) -> [f64; 4] {
        [self.cx, self.cy, self.w, self.h]
    }

    /// The box, in the tracker's `f32` pixels.
    #[must_use]
    pub fn bounding_box(&self) -> BoundingBox {
        bounding_box(self.values())
    }
}

/// `[cx, cy, w, h]` as the tracker's `f32` box.
#[must_use]
pub fn bounding_box([cx, cy, w, h]: [f64; 4]) -> BoundingBox {
    BoundingBox {
        cx: cx as f32,
        cy: cy as f32,
        w: w as f32,
        h: h as f32,
    }
}

/// Checks what every fit and baseline needs: at least `minimum` keyframes, strictly increasing
/// times, finite values, positive sizes and weights.
pub fn validate(keyframes: &[Keyframe], minimum: usize) -> Result<()> {
    if keyframes.len() < minimum {
        return Err(AnnotateError::TooFewKeyframes {
            found: keyframes.len(),
        });
    }
    for (index, k) in keyframes.iter().enumerate() {
        for (field, value) in [Field::Cx, Field::Cy, Field::W, Field::H]
            .into_iter()
            .zip(k.values())
        {
            if !value.is_finite() {
                return Err(AnnotateError::NotFinite {
                    index,
                    field,
                    value,
                });
            }
        }
        for (field, value) in [(Field::W, k.w), (Field::H, k.h)] {
            if value <= 0.0 {
                return Err(AnnotateError::BadSize {
                    index,
                    field,
                    value,
                });
            }
        }
        if !(k.weight.is_finite() && k.weight > 0.0) {
            return Err(AnnotateError::BadWeight {
                index,
                value: k.weight,
            });
        }
    }
    validate_times(keyframes, minimum)
}

/// Checks only the count (at least `minimum`) and that times strictly increase: what a table of
/// truth rows needs, whose boxes may be invalid (a target out of view) for the scorer to judge.
pub fn validate_times(rows: &[Keyframe], minimum: usize) -> Result<()> {
    if rows.len() < minimum {
        return Err(AnnotateError::TooFewKeyframes { found: rows.len() });
    }
    for (index, pair) in rows.windows(2).enumerate() {
        if pair[1].timestamp_micros <= pair[0].timestamp_micros {
            return Err(AnnotateError::NotIncreasing {
                index: index + 1,
                t_micros: pair[1].timestamp_micros,
                previous_micros: pair[0].timestamp_micros,
            });
        }
    }
    Ok(())
}

/// What the two position columns of a box are.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BoxConvention {
    /// `cx, cy`: the centre.
    #[default]
    Center,
    /// `x, y`: the top-left corner.
    Corner,
}

/// Reads a keyframe CSV (see the module docs). `path` names the input in errors.
pub fn read_csv(
    input: impl BufRead,
    path: &Path,
    headerless: BoxConvention,
) -> Result<Vec<Keyframe>> {
    let mut table =
        TextTable::new(input, Separators::CommaOrWhitespace).map_err(|e| table_error(path, e))?;
    let mut columns: Option<CsvColumns> = None;
    let mut keyframes = Vec::new();
    while let Some(row) = table.next_row().map_err(|e| table_error(path, e))? {
        let fields = row.fields;
        let parse_error = |message: String| AnnotateError::Parse {
            path: path.to_path_buf(),
            line: row.line,
            message,
        };
        if columns.is_none() && fields[0].parse::<f64>().is_err() {
            columns = Some(CsvColumns::from_header(&fields).map_err(parse_error)?);
            continue;
        }
        let layout =
            columns.get_or_insert_with(|| CsvColumns::positional(headerless, fields.len()));
        let keyframe = layout.parse(&fields).map_err(parse_error)?;
        keyframes.push(keyframe);
    }
    Ok(keyframes)
}

/// A table fault as the annotator's error, naming `path`.
fn table_error(path: &Path, error: TableError) -> AnnotateError {
    match error {
        TableError::Io(source) => AnnotateError::Io {
            path: path.to_path_buf(),
            source,
        },
        TableError::Malformed { line, message } => AnnotateError::Parse {
            path: path.to_path_buf(),
            line,
            message,
        },
    }
}

/// Reads a keyframe CSV file (see the module docs).
pub fn read_csv_file(path: &Path, headerless: BoxConvention) -> Result<Vec<Keyframe>> {
    let file = std::fs::File::open(path).map_err(|source| AnnotateError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    read_csv(std::io::BufReader::new(file), path, headerless)
}

fn number(fields: &[&str], index: usize, name: &str) -> std::result::Result<f64, String> {
    let text = fields
        .get(index)
        .ok_or_else(|| format!("missing column {name} (field {})", index + 1))?;
    text.parse::<f64>()
        .map_err(|_| format!("{name} = {text:?} is not a number"))
}

fn time_micros(value: f64, name: &str) -> std::result::Result<i64, String> {
    if value.is_finite() && value.abs() < 9.0e18 {
        Ok(value.round() as i64)
    } else {
        Err(format!("{name} = {value} is not a time in µs"))
    }
}

/// Column positions of a keyframe CSV.
struct CsvColumns {
    t: usize,
    a: usize,
    b: usize,
    w: usize,
    h: usize,
    weight: Option<usize>,
    convention: BoxConvention,
}

impl CsvColumns {
    fn positional(convention: BoxConvention, fields: usize) -> Self {
        Self {
            t: 0,
            a: 1,
            b: 2,
            w: 3,
            h: 4,
            weight: (fields > 5).then_some(5),
            convention,
        }
    }

    fn from_header(names: &[&str]) -> std::result::Result<Self, String> {
        let find = |wanted: &[&str]| {
            names
                .iter()
                .position(|n| wanted.iter().any(|w| n.eq_ignore_ascii_case(w)))
        };
        let missing = |what: &str| format!("header {names:?} has no {what} column");
        let t = find(&["t_us", "timestamp_us", "time_us", "t"]).ok_or_else(|| missing("t_us"))?;
        let w = find(&["w", "width"]).ok_or_else(|| missing("w"))?;
        let h = find(&["h", "height"]).ok_or_else(|| missing("h"))?;
        let (a, b, convention) = match (find(&["cx"]), find(&["cy"]), find(&["x"]), find(&["y"])) {
            (Some(a), Some(b), _, _) => (a, b, BoxConvention::Center),
            (_, _, Some(a), Some(b)) => (a, b, BoxConvention::Corner),
            _ => return Err(missing("cx,cy (centre) or x,y (corner)")),
        };
        Ok(Self {
            t,
            a,
            b,
            w,
            h,
            weight: find(&["weight"]),
            convention,
        })
    }

    fn parse(&self, fields: &[&str]) -> std::result::Result<Keyframe, String> {
        let t = time_micros(number(fields, self.t, "t_us")?, "t_us")?;
        let (a, b) = (number(fields, self.a, "x")?, number(fields, self.b, "y")?);
        let (w, h) = (number(fields, self.w, "w")?, number(fields, self.h, "h")?);
        let weight = match self.weight {
            Some(i) => number(fields, i, "weight")?,
            None => 1.0,
        };
        let (cx, cy) = match self.convention {
            BoxConvention::Center => (a, b),
            BoxConvention::Corner => (a + 0.5 * w, b + 0.5 * h),
        };
        Ok(Keyframe {
            timestamp_micros: t,
            cx,
            cy,
            w,
            h,
            weight,
        })
    }
}

/// One column of an AE-UAV keyframe `.txt`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Column {
    /// Frame index on the annotation clock.
    Frame,
    /// Top-left corner x, px.
    X,
    /// Top-left corner y, px.
    Y,
    /// Centre x, px.
    Cx,
    /// Centre y, px.
    Cy,
    /// Width, px.
    W,
    /// Height, px.
    H,
    /// A column to skip.
    Skip,
}

/// How to read an AE-UAV `<record>.txt`.
///
/// Known (`../shared/notes/aeuav-and-efft.md`): keyframes are drawn on accumulated frames at
/// 15 fps, and the record name's `(Fstart-Fend)` is the annotated frame range. Not published: the
/// column order. The default assumes `frame,x,y,w,h` with frame indices counted from the
/// segment start, so `t = origin + frame / fps`; set [`columns`](Self::columns) (for example from
/// `"frame,cx,cy,w,h"`) and [`origin_micros`](Self::origin_micros) when a file says otherwise.
#[derive(Clone, Debug, PartialEq)]
pub struct AeuavLayout {
    /// Annotation frame rate, frames/s (AE-UAV: 15).
    pub fps: f64,
    /// The columns, in file order.
    pub columns: Vec<Column>,
    /// Time of frame 0, µs of the event clock.
    pub origin_micros: i64,
}

impl Default for AeuavLayout {
    fn default() -> Self {
        Self {
            fps: 15.0,
            columns: vec![Column::Frame, Column::X, Column::Y, Column::W, Column::H],
            origin_micros: 0,
        }
    }
}

impl AeuavLayout {
    /// Parses a column list such as `"frame,x,y,w,h"` (names: frame, x, y, cx, cy, w, h, skip).
    pub fn parse_columns(text: &str) -> std::result::Result<Vec<Column>, String> {
        let columns = text
            .split(',')
            .map(|name| match name.trim().to_ascii_lowercase().as_str() {
                "frame" => Ok(Column::Frame),
                "x" => Ok(Column::X),
                "y" => Ok(Column::Y),
                "cx" => Ok(Column::Cx),
                "cy" => Ok(Column::Cy),
                "w" => Ok(Column::W),
                "h" => Ok(Column::H),
                "skip" | "_" => Ok(Column::Skip),
                other => Err(format!(
                    "unknown column {other:?} (frame, x, y, cx, cy, w, h, skip)"
                )),
            })
            .collect::<std::result::Result<Vec<_>, _>>()?;
        let has = |c: Column| columns.contains(&c);
        let complete = has(Column::Frame)
            && has(Column::W)
            && has(Column::H)
            && ((has(Column::X) && has(Column::Y)) || (has(Column::Cx) && has(Column::Cy)));
        if !complete {
            return Err(format!(
                "columns {text:?} need frame, w, h and either x, y or cx, cy"
            ));
        }
        Ok(columns)
    }

    fn validate(&self) -> Result<()> {
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return Err(AnnotateError::BadOption {
                name: "fps",
                value: self.fps,
                reason: "the annotation frame rate must be positive",
            });
        }
        Ok(())
    }
}

/// Reads an AE-UAV keyframe `.txt` with `layout`.
pub fn read_aeuav_txt(
    input: impl BufRead,
    path: &Path,
    layout: &AeuavLayout,
) -> Result<Vec<Keyframe>> {
    layout.validate()?;
    let position = |c: Column| layout.columns.iter().position(|&k| k == c);
    let mut table =
        TextTable::new(input, Separators::CommaOrWhitespace).map_err(|e| table_error(path, e))?;
    let mut keyframes = Vec::new();
    while let Some(row) = table.next_row().map_err(|e| table_error(path, e))? {
        let fields = row.fields;
        let parsed = (|| {
            if fields.len() < layout.columns.len() {
                return Err(format!(
                    "{} fields, the layout has {} columns",
                    fields.len(),
                    layout.columns.len()
                ));
            }
            let get = |c: Column, name| position(c).map(|i| number(&fields, i, name)).transpose();
            let frame = get(Column::Frame, "frame")?.unwrap_or_default();
            let w = get(Column::W, "w")?.unwrap_or_default();
            let h = get(Column::H, "h")?.unwrap_or_default();
            let (cx, cy) = match (get(Column::Cx, "cx")?, get(Column::Cy, "cy")?) {
                (Some(cx), Some(cy)) => (cx, cy),
                _ => (
                    get(Column::X, "x")?.unwrap_or_default() + 0.5 * w,
                    get(Column::Y, "y")?.unwrap_or_default() + 0.5 * h,
                ),
            };
            let t = layout.origin_micros as f64 + frame * 1e6 / layout.fps;
            Ok(Keyframe {
                timestamp_micros: time_micros(t, "frame time")?,
                cx,
                cy,
                w,
                h,
                weight: 1.0,
            })
        })();
        keyframes.push(parsed.map_err(|message| AnnotateError::Parse {
            path: path.to_path_buf(),
            line: row.line,
            message,
        })?);
    }
    Ok(keyframes)
}

#[cfg(test)]
#[allow(clippy::needless_range_loop, clippy::float_cmp)] // matrix oracles index; exact values are the point
mod tests {
    use super::*;

    fn csv(text: &str, convention: BoxConvention) -> Result<Vec<Keyframe>> {
        read_csv(text.as_bytes(), Path::new("k.csv"), convention)
    }

    #[test]
    fn reads_centre_and_corner_csv_by_header() {
        let centre = csv(
            "t_us,cx,cy,w,h\n0,10,20,4,6\n# note\n\n66667,11,21,4,6\n",
            BoxConvention::Corner,
        )
        .expect("valid");
        assert_eq!(centre.len(), 2);
        assert_eq!(centre[1].values(), [11.0, 21.0, 4.0, 6.0]);
        let corner = csv(
            "h,w,y,x,t_us,weight\n6,4,17,8,0,2.5\n",
            BoxConvention::Center,
        )
        .expect("valid");
        assert_eq!(corner[0].values(), [10.0, 20.0, 4.0, 6.0]);
        assert_eq!(corner[0].weight, 2.5);
        let headerless = csv("0 8 17 4 6\n", BoxConvention::Corner).expect("valid");
        assert_eq!(headerless[0].values(), [10.0, 20.0, 4.0, 6.0]);
    }

    #[test]
    fn a_byte_order_mark_and_crlf_are_accepted() {
        let plain = csv("t_us,cx,cy,w,h\n0,10,20,4,6\n", BoxConvention::Center).expect("valid");
        let odd = csv(
            "\u{feff}t_us,cx,cy,w,h\r\n0,10,20,4,6\r\n",
            BoxConvention::Center,
        )
        .expect("valid");
        assert_eq!(plain, odd);
    }

    #[test]
    fn csv_errors_name_the_line_and_the_field() {
        let error = csv(
            "t_us,cx,cy,w,h\n0,1,2,3,4\n5,1,x,3,4\n",
            BoxConvention::Center,
        )
        .expect_err("bad number");
        let text = error.to_string();
        assert!(text.contains("k.csv:3") && text.contains("\"x\""), "{text}");
        let error = csv("t_us,cx,w,h\n", BoxConvention::Center).expect_err("no cy");
        assert!(error.to_string().contains("cx,cy"), "{error}");
        let error = csv("0,1,2,3\n", BoxConvention::Center).expect_err("short row");
        assert!(error.to_string().contains("missing column h"), "{error}");
    }

    #[test]
    fn every_separator_layout_reads_the_same_keyframes() {
        let want = csv(
            "t_us,cx,cy,w,h\n0,10,20,4,6\n66667,11,21,4,6\n",
            BoxConvention::Center,
        )
        .expect("valid");
        for text in [
            "t_us\tcx\tcy\tw\th\n0\t10\t20\t4\t6\n66667\t11\t21\t4\t6\n",
            "t_us cx cy w h\n0   10 20 4 6\n 66667 11 21 4 6 \n",
            "t_us, cx, cy, w, h\n0,\t10 20,4,6\n66667 11,21\t4 6\n",
            "\u{feff}t_us,cx,cy,w,h\r\n0,10,20,4,6\r\n\r\n66667,11,21,4,6\r\n",
            "# made by hand\n\n  # indented\nt_us,cx,cy,w,h\n0,10,20,4,6\n# mid\n66667,11,21,4,6",
            "\"t_us\",\"cx\",\"cy\",\"w\",\"h\"\n\"0\",10,20,4,6\n66667,11,21,4,6\n",
        ] {
            assert_eq!(
                csv(text, BoxConvention::Center).expect(text),
                want,
                "{text:?}"
            );
        }
        let error = csv(
            "# c\n\nt_us cx cy w h\n\n0 1 2 3 4\n\n# d\n5 1 2 x 4\n",
            BoxConvention::Center,
        )
        .expect_err("bad w");
        assert!(error.to_string().starts_with("k.csv:8:"), "{error}");
    }

    #[test]
    fn reads_the_aeuav_layout_at_fifteen_fps() {
        let text = "110 100 200 20 10\n111,102,200,20,10\n";
        let default = read_aeuav_txt(text.as_bytes(), Path::new("r.txt"), &AeuavLayout::default())
            .expect("valid");
        assert_eq!(default[0].timestamp_micros, 7_333_333);
        assert_eq!(default[0].values(), [110.0, 205.0, 20.0, 10.0]);
        let layout = AeuavLayout {
            columns: AeuavLayout::parse_columns("frame,cx,cy,w,h").expect("valid"),
            origin_micros: 1_000,
            ..AeuavLayout::default()
        };
        let centre = read_aeuav_txt(text.as_bytes(), Path::new("r.txt"), &layout).expect("valid");
        assert_eq!(centre[1].timestamp_micros, 1_000 + 7_400_000);
        assert_eq!(centre[1].values(), [102.0, 200.0, 20.0, 10.0]);
        assert!(AeuavLayout::parse_columns("frame,x,w,h").is_err());
        assert!(AeuavLayout::parse_columns("frame,x,y,w,z").is_err());
    }

    #[test]
    fn validation_names_the_keyframe() {
        let good = |t| Keyframe::new(t, [1.0, 2.0, 3.0, 4.0]);
        assert!(validate(&[good(0), good(1), good(2), good(3)], 4).is_ok());
        let error = validate(&[good(0), good(1)], 4).expect_err("too few");
        assert!(matches!(error, AnnotateError::TooFewKeyframes { found: 2 }));
        let error = validate(&[good(0), good(2), good(2), good(3)], 4).expect_err("repeated");
        assert!(
            error
                .to_string()
                .contains("keyframe 2 at 2 µs is not after keyframe 1"),
            "{error}"
        );
        let mut nan = good(3);
        nan.cy = f64::NAN;
        let error = validate(&[good(0), good(1), good(2), nan], 4).expect_err("nan");
        assert!(
            error.to_string().contains("keyframe 3: cy is NaN"),
            "{error}"
        );
        let mut zero = good(3);
        zero.w = 0.0;
        assert!(matches!(
            validate(&[good(0), good(1), good(2), zero], 4),
            Err(AnnotateError::BadSize {
                index: 3,
                field: Field::W,
                ..
            })
        ));
    }
}
