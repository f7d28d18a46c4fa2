//! The typed values of the command line: clap parses each argument once, into these or into the
//! libraries' own types, so a bad value is refused (with the possible values listed) before any
//! command starts.

use std::path::PathBuf;
use std::str::FromStr;

use clap::builder::{PossibleValuesParser, TypedValueParser};
use fsft_core::{BoundingBox, CameraFromImu};

/// A library enum with a fixed set of kebab-case names (`ALL` and `name()`), read back by its
/// own `FromStr`.
pub trait Named: Sized + Copy + Send + Sync + FromStr<Err: std::fmt::Display> + 'static {
    /// Every value.
    fn all() -> &'static [Self];
    /// The value's name on the command line.
    fn name(self) -> &'static str;
}

macro_rules! named {
    ($($ty:ty),* $(,)?) => {$(
        impl Named for $ty {
            fn all() -> &'static [Self] {
                const ALL: &[$ty] = &<$ty>::ALL;
                ALL
            }
            fn name(self) -> &'static str {
                <$ty>::name(self)
            }
        }
    )*};
    (slices: $($ty:ty),* $(,)?) => {$(
        impl Named for $ty {
            fn all() -> &'static [Self] {
                <$ty>::ALL
            }
            fn name(self) -> &'static str {
                <$ty>::name(self)
            }
        }
    )*};
}

named!(
    fsft_core::Variant,
    aeuav_eval::Compat,
    aeuav_io::Format,
    aeuav_sim::suite::Family,
);
named!(slices:
    aeuav_sim::MotionGeometry,
    aeuav_sim::Illumination,
    aeuav_sim::Background,
    aeuav_sim::Trajectory,
    aeuav_sim::SizeClass,
);

/// The parser of a [`Named`] enum: one of its names, listed by clap in the help and in the
/// error for any other (in any case where the argument says `ignore_case`), then read by the
/// library's own `FromStr` (the one lookup of a name).
pub fn named<T: Named>() -> impl TypedValueParser<Value = T> {
    PossibleValuesParser::new(T::all().iter().map(|v| v.name())).try_map(|name: String| {
        // clap matched `name` in any case where the argument allows it; the libraries' names
        // are lower case.
        name.to_ascii_lowercase()
            .parse::<T>()
            .map_err(|e| e.to_string())
    })
}

/// A value parsed by its library's `FromStr`, with the text as typed (for messages that quote
/// the user's own spelling).
#[derive(Clone, Debug, PartialEq)]
pub struct Spelled<T> {
    /// As typed.
    pub text: String,
    /// Parsed.
    pub value: T,
}

impl<T: FromStr> FromStr for Spelled<T>
where
    T::Err: std::fmt::Display,
{
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        let value = text.parse().map_err(|e: T::Err| e.to_string())?;
        Ok(Self {
            text: text.to_owned(),
            value,
        })
    }
}

/// As typed (what `dataset info --json` echoes).
impl<T> serde::Serialize for Spelled<T> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.text)
    }
}

impl<T> std::fmt::Display for Spelled<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.text)
    }
}

/// Numbers separated by commas.
fn numbers<const N: usize>(text: &str, what: &str) -> Result<[f32; N], String> {
    let values: Vec<f32> = text
        .split(',')
        .map(|v| v.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("expected {what}"))?;
    <[f32; N]>::try_from(values.as_slice())
        .map_err(|_| format!("expected {what}, got {} numbers", values.len()))
}

/// A box `cx,cy,w,h` in sensor pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxArg(pub BoundingBox);

impl FromStr for BoxArg {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        let [cx, cy, w, h] = numbers(text, "four numbers cx,cy,w,h")?;
        Ok(Self(BoundingBox { cx, cy, w, h }))
    }
}

/// `--init`: a box, or `auto` (the detector finds one).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InitBox {
    /// Found by the slow pathway's detector.
    Auto,
    /// Given.
    Given(BoundingBox),
}

impl FromStr for InitBox {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        if text.trim() == "auto" {
            return Ok(Self::Auto);
        }
        let [cx, cy, w, h] = numbers(text, "four numbers cx,cy,w,h or auto")?;
        Ok(Self::Given(BoundingBox { cx, cy, w, h }))
    }
}

/// `MIN,MAX` pixels, `0 < MIN <= MAX`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SidesPx {
    /// Smallest side, px.
    pub min: f32,
    /// Largest side, px.
    pub max: f32,
}

impl FromStr for SidesPx {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        let [min, max] = numbers(text, "MIN,MAX pixels")?;
        if !(min > 0.0 && max >= min) {
            return Err("need 0 < MIN <= MAX".into());
        }
        Ok(Self { min, max })
    }
}

impl std::fmt::Display for SidesPx {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{},{}", self.min, self.max)
    }
}

/// `--truth`: which truth a sequence is scored against.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum TruthArg {
    /// The dense `<seq>.gt.csv` when present, else the B-spline of `<seq>.keyframes.csv`.
    Auto,
    /// Only the dense truth.
    Dense,
    /// Only the keyframes, through the annotator.
    Keyframes,
}

/// `annotate --keyframe-format`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum KeyframeFormat {
    /// CSV `t_us,cx,cy,w,h` (or corner boxes by header).
    Csv,
    /// An AE-UAV `<record>.txt`.
    Aeuav,
}

/// `annotate --method`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    /// The paper's cubic B-spline.
    Bspline,
    /// EV-UAV's piecewise-constant extension.
    Linear,
}

/// `sim suite --format`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SuiteFormat {
    /// EVT 3.0.
    Raw,
    /// ROS 2 MCAP.
    Mcap,
}

impl SuiteFormat {
    /// The file extension.
    pub fn extension(self) -> &'static str {
        match self {
            Self::Raw => "raw",
            Self::Mcap => "mcap",
        }
    }
}

/// `annotate --knots`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KnotsArg(pub aeuav_annotate::Knots);

impl FromStr for KnotsArg {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        use aeuav_annotate::Knots;
        Ok(Self(match text {
            "keyframes" => Knots::AtKeyframes,
            "not-a-knot" => Knots::NotAKnot,
            spacing => Knots::Spacing {
                seconds: spacing.parse().map_err(|_| {
                    format!("{spacing:?}: use keyframes, not-a-knot or a spacing in seconds")
                })?,
            },
        }))
    }
}

/// Keyframe columns (`frame,x,y,w,h`).
#[derive(Clone, Debug, PartialEq)]
pub struct Columns(pub Vec<aeuav_annotate::Column>);

impl FromStr for Columns {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        aeuav_annotate::AeuavLayout::parse_columns(text).map(Self)
    }
}

/// `--imu`: where the observer's IMU comes from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ImuChoice {
    /// The file's own stream, else an `x.imu.csv` beside it.
    Auto,
    /// No IMU.
    None,
    /// This file.
    File(PathBuf),
}

impl FromStr for ImuChoice {
    type Err = std::convert::Infallible;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        Ok(match text {
            "auto" => Self::Auto,
            "none" => Self::None,
            path => Self::File(PathBuf::from(path)),
        })
    }
}

/// A camera-from-IMU rotation: `flu`, `identity`, or nine numbers (the rows), separated by
/// commas, spaces or brackets.
///
/// # Errors
/// The text is none of these, or its nine numbers are not a rotation.
pub fn parse_camera_from_imu(text: &str) -> Result<CameraFromImu, String> {
    match text.trim() {
        "flu" => return Ok(CameraFromImu::FLU_BODY),
        "identity" => return Ok(CameraFromImu::IDENTITY),
        _ => {}
    }
    let numbers: Vec<f32> = text
        .split(|c: char| c == ',' || c == '[' || c == ']' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(str::parse)
        .collect::<Result<_, _>>()
        .map_err(|_| format!("{text:?}: not flu, identity or nine numbers"))?;
    let Ok(values) = <[f32; 9]>::try_from(numbers.as_slice()) else {
        return Err(format!(
            "{text:?}: {} numbers, the rotation's rows need nine",
            numbers.len()
        ));
    };
    let rows = [0, 1, 2].map(|r| [values[3 * r], values[3 * r + 1], values[3 * r + 2]]);
    CameraFromImu::from_rows(rows).map_err(|e| e.to_string())
}

/// `--camera-from-imu` parsed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraFromImuArg(pub CameraFromImu);

impl FromStr for CameraFromImuArg {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        parse_camera_from_imu(text).map(Self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn init_box_is_auto_or_four_numbers() {
        assert_eq!(" auto ".parse::<InitBox>(), Ok(InitBox::Auto));
        assert_eq!(
            "1,2,3,4".parse::<InitBox>(),
            Ok(InitBox::Given(BoundingBox {
                cx: 1.0,
                cy: 2.0,
                w: 3.0,
                h: 4.0
            }))
        );
        assert!("1,2,3".parse::<InitBox>().unwrap_err().contains("got 3"));
    }

    #[test]
    fn sides_need_an_order() {
        assert!("8,4".parse::<SidesPx>().is_err());
        assert_eq!("6,128".parse::<SidesPx>().unwrap().to_string(), "6,128");
    }

    #[test]
    fn spelled_keeps_the_text() {
        let s: Spelled<aeuav_dataset::TimeOrigin> = "+5".parse().unwrap();
        assert_eq!(s.to_string(), "+5");
        assert_eq!(s.value, aeuav_dataset::TimeOrigin::Micros(5));
    }
}
