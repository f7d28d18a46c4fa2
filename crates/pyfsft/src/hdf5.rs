//! HDF5 from Python: `write_hdf5` (OpenEB's layout with ECF, gzip or no filter, and per-event
//! labels in `/CD/labels` when given) and `read_hdf5` (the events of any layout, named or
//! guessed, with the file's labels when it carries them). Both release the GIL.

use std::io::{BufWriter, Write as _};
use std::path::PathBuf;

use aeuav_io::EventSource;
use aeuav_io::hdf5::labels::LabelReader;
use aeuav_io::hdf5::writer::{Compression, Hdf5Writer};
use aeuav_io::hdf5::{Hdf5Layout, Hdf5Options, Hdf5Reader};
use fsft_core::{EventBuffer, EventPacket};
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;

use crate::convert::{Columns, column, columns_of, contiguous, parse_sensor};
use crate::error::{FormatError, format_error, value_error};

fn layout(text: Option<&str>) -> PyResult<Option<Hdf5Layout>> {
    text.map(|t| {
        t.parse::<Hdf5Layout>()
            .map_err(|e| FormatError::new_err(format!("layout {t:?}: {e}")))
    })
    .transpose()
}

/// Writes events (columns `x, y, t, p`: `uint16`, `uint16`, `int64` µs in time order, `uint8`
/// 1 for ON) to `path` in OpenEB's HDF5 layout, `/CD/events` compressed with `compression`
/// (`ecf`, as Metavision writes; `gzip`; `none`), with `labels` (`uint8`, one per event) in
/// `/CD/labels` and `attributes` on the root group. Returns the events written.
#[pyfunction]
#[pyo3(signature = (path, x, y, t, p, *, sensor, compression = "ecf", labels = None, attributes = None))]
#[allow(clippy::too_many_arguments)] // the four columns, then keyword options
pub fn write_hdf5(
    py: Python<'_>,
    path: PathBuf,
    x: &Bound<'_, PyAny>,
    y: &Bound<'_, PyAny>,
    t: &Bound<'_, PyAny>,
    p: &Bound<'_, PyAny>,
    sensor: (u16, u16),
    compression: &str,
    labels: Option<PyReadonlyArray1<'_, u8>>,
    attributes: Option<Vec<(String, String)>>,
) -> PyResult<u64> {
    let geometry = parse_sensor(sensor)?;
    let compression: Compression = compression.parse().map_err(value_error)?;
    let (x, y, t, p) = (
        column::<u16>(x, "x")?,
        column::<u16>(y, "y")?,
        column::<i64>(t, "t")?,
        column::<u8>(p, "p")?,
    );
    let (x, y, t, p) = (
        contiguous(&x, "x")?,
        contiguous(&y, "y")?,
        contiguous(&t, "t")?,
        contiguous(&p, "p")?,
    );
    let packet = EventPacket::spanning(x, y, t, p).map_err(value_error)?;
    let labels = labels
        .as_ref()
        .map(|l| contiguous(l, "labels"))
        .transpose()?;
    if let Some(l) = labels
        && l.len() != x.len()
    {
        return Err(value_error(format!(
            "{} labels for {} events",
            l.len(),
            x.len()
        )));
    }
    let attributes = attributes.unwrap_or_default();
    py.detach(|| -> Result<u64, aeuav_io::Error> {
        let named = |e: aeuav_io::Error| e.in_file(&path);
        let file = std::fs::File::create(&path).map_err(|e| named(e.into()))?;
        let mut writer = Hdf5Writer::new(BufWriter::new(file), geometry, compression, &attributes)
            .map_err(named)?;
        if labels.is_some() {
            writer = writer.with_labels();
        }
        writer.write(&packet, &[]).map_err(named)?;
        if let Some(l) = labels {
            writer.write_labels(l).map_err(named)?;
        }
        writer
            .finish()
            .map_err(named)?
            .flush()
            .map_err(|e| named(e.into()))?;
        Ok(x.len() as u64)
    })
    .map_err(|e| format_error(&e))
}

/// Every event of the HDF5 file `path` as `(x, y, t, p)`, the sensor `(width, height)` when the
/// file states it, and its per-event labels (`uint8`, 1 on the target) when it carries them.
/// `layout` names where the events are (`events=/P[,labels=/P]`, `x=/P,y=/P,t=/P,p=/P[,labels=/P]
/// [,t_offset=/P][,unit=us|ns|ms|s]`, `prophesee`, `dsec`); `None` guesses it.
#[pyfunction]
#[pyo3(signature = (path, *, layout = None, geometry = None))]
#[allow(clippy::type_complexity)] // the columns, the sensor and the labels, as Python unpacks them
pub fn read_hdf5<'py>(
    py: Python<'py>,
    path: PathBuf,
    layout: Option<&str>,
    geometry: Option<(u16, u16)>,
) -> PyResult<(
    Columns<'py>,
    Option<(u16, u16)>,
    Option<Bound<'py, PyArray1<u8>>>,
)> {
    let options = Hdf5Options {
        layout: self::layout(layout)?,
        geometry: geometry.map(parse_sensor).transpose()?,
    };
    let (events, sensor, labels) = py
        .detach(|| -> Result<_, aeuav_io::Error> {
            let mut reader = Hdf5Reader::open(&path, &options)?;
            let sensor = reader.info().geometry;
            let n = usize::try_from(reader.event_count()).unwrap_or(0);
            let mut all = EventBuffer::with_capacity(n.min(1 << 28));
            let mut triggers = Vec::new();
            while reader
                .read_chunk(&mut all, &mut triggers)
                .map_err(|e| e.in_file(&path))?
            {
                triggers.clear();
            }
            let labels = match LabelReader::open(&path, options.layout.as_ref())? {
                Some(mut r) => {
                    let mut out = Vec::with_capacity(all.len());
                    while r.read(&mut out)? {}
                    Some(out)
                }
                None => None,
            };
            Ok((all, sensor, labels))
        })
        .map_err(|e| format_error(&e))?;
    Ok((
        columns_of(py, events),
        sensor.map(|s| (s.width, s.height)),
        labels.map(|l| PyArray1::from_vec(py, l)),
    ))
}
