//! ROS 2 bag folders: a `metadata.yaml` beside one or more `.mcap` files, read in the order the
//! metadata lists them (`relative_file_paths`), as one stream: the events ([`Ros2BagSource`])
//! and the `sensor_msgs/msg/Imu` topic ([`Ros2BagImuSource`]).
//!
//! Only the few metadata keys needed are read, line by line (no YAML library): the storage
//! identifier and the relative file paths. SQLite (`.db3`) bags are refused with a hint. Each
//! file is opened as its own MCAP source; a decoder's state (EVT 3.0's time base) starts again
//! at each file, as ROS 2 splits bags at message boundaries. The IMU checks (times moving
//! forward, gaps; [`crate::imu`]) do not start again: they run over the whole bag.

use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use fsft_core::{EventBuffer, ImuSample};

use crate::OpenOptions;
use crate::error::{Error, ErrorKind, Limit, Location, Result};
use crate::imu::{ImuChecker, ImuChecks, ImuReadOptions, ImuSource, ImuStreamInfo};
use crate::mcap::McapImuReader;
use crate::source::{EventSource, StreamInfo, Trigger};

/// The metadata file of a ROS 2 bag folder.
pub const METADATA_FILE: &str = "metadata.yaml";
/// Largest metadata file read, bytes.
pub const MAX_METADATA_BYTES: u64 = 16 << 20;

/// Whether `path` is a ROS 2 bag folder.
#[must_use]
pub fn is_ros2_bag(path: &Path) -> bool {
    path.is_dir() && path.join(METADATA_FILE).is_file()
}

/// The bag's files, in order, from its `metadata.yaml`.
///
/// # Errors
/// A missing or unreadable metadata file, a storage other than MCAP, no files listed.
pub fn bag_files(folder: &Path) -> Result<Vec<PathBuf>> {
    let metadata = folder.join(METADATA_FILE);
    let bad = |detail: String| Error::bare(ErrorKind::BadHeader { detail }).in_file(&metadata);
    let len = std::fs::metadata(&metadata)
        .map_err(|e| Error::from(e).in_file(&metadata))?
        .len();
    if len > MAX_METADATA_BYTES {
        let limit = Limit {
            what: format!("the bag's {METADATA_FILE}"),
            claimed: len,
            limit: MAX_METADATA_BYTES,
            unit: "bytes",
            limit_name: "aeuav_io::rosbag::MAX_METADATA_BYTES",
        };
        return Err(
            Error::new(ErrorKind::OverLimit(Box::new(limit)), Location::Byte(0), 0)
                .in_file(&metadata),
        );
    }
    let text = std::fs::read_to_string(&metadata).map_err(|e| Error::from(e).in_file(&metadata))?;
    let mut files = Vec::new();
    let mut in_list = false;
    let mut storage = None;
    for line in text.lines() {
        let trimmed = line.trim();
        if let Some(v) = trimmed.strip_prefix("storage_identifier:") {
            storage = Some(v.trim().trim_matches('"').to_owned());
        }
        if trimmed.starts_with("relative_file_paths:") {
            in_list = true;
            continue;
        }
        if in_list {
            if let Some(item) = trimmed.strip_prefix("- ") {
                files.push(item.trim().trim_matches('"').to_owned());
                continue;
            }
            in_list = false;
        }
    }
    if files.is_empty() {
        return Err(bad("no relative_file_paths listed".into()));
    }
    if let Some(f) = files.iter().find(|f| {
        !Path::new(f)
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("mcap"))
    }) {
        let detail = format!(
            "bag file {f:?} (storage {:?}): only MCAP storage is read; convert with `ros2 bag convert`",
            storage.unwrap_or_default()
        );
        return Err(bad(detail));
    }
    Ok(files.into_iter().map(|f| folder.join(f)).collect())
}

/// The events of every file of a bag folder, in order.
pub struct Ros2BagSource {
    files: Vec<PathBuf>,
    next: usize,
    current: Box<dyn EventSource>,
    options: OpenOptions,
    info: StreamInfo,
    bytes_before: u64,
}

impl Ros2BagSource {
    /// Opens the bag folder `folder` (its first file at once).
    ///
    /// # Errors
    /// As [`bag_files`] and [`crate::open`] on the first file.
    pub fn open(folder: &Path, options: &OpenOptions) -> Result<Self> {
        let files = bag_files(folder)?;
        let options = OpenOptions {
            format: Some(crate::Format::Mcap),
            ..options.clone()
        };
        // Each file's faults name that file, not the folder.
        let current = crate::open(&files[0], &options).map_err(|e| e.in_file(&files[0]))?;
        let mut info = current.info().clone();
        info.path = Some(folder.to_path_buf());
        info.total_bytes = Some(
            files
                .iter()
                .filter_map(|f| f.metadata().ok())
                .map(|m| m.len())
                .sum(),
        );
        info.header
            .push(("ros2_bag_files".into(), files.len().to_string()));
        Ok(Self {
            files,
            next: 1,
            current,
            options,
            info,
            bytes_before: 0,
        })
    }
}

impl EventSource for Ros2BagSource {
    fn info(&self) -> &StreamInfo {
        &self.info
    }

    fn read_chunk(
        &mut self,
        events: &mut EventBuffer,
        triggers: &mut Vec<Trigger>,
    ) -> Result<bool> {
        loop {
            let file = &self.files[self.next - 1];
            if self
                .current
                .read_chunk(events, triggers)
                .map_err(|e| e.in_file(file))?
            {
                return Ok(true);
            }
            let Some(file) = self.files.get(self.next) else {
                return Ok(false);
            };
            self.bytes_before += self.current.bytes_read();
            self.current = crate::open(file, &self.options).map_err(|e| e.in_file(file))?;
            self.next += 1;
        }
    }

    fn bytes_read(&self) -> u64 {
        self.bytes_before + self.current.bytes_read()
    }
}

/// One file's Imu reader.
type FileImuReader = McapImuReader<BufReader<File>>;

/// The `sensor_msgs/msg/Imu` samples of every file of a bag folder, in order, checked as one
/// stream: the checks of [`crate::imu`] carry on from file to file, so a sample in a later file
/// whose time does not follow the last one kept is skipped and counted (or, under
/// [`crate::imu::OnBadSample::Fail`], an error at its message in its file), as within a file.
///
/// The topic is the one chosen ([`ImuReadOptions::topic`]), else the only Imu topic of the
/// first file that has Imu messages; later files are read on that topic, and a file without it
/// gives no samples. Faults name the `.mcap` file they are in.
pub struct Ros2BagImuSource {
    files: Vec<PathBuf>,
    /// The next file to open.
    next: usize,
    /// The file being read, and its index in `files`.
    current: Option<(FileImuReader, usize)>,
    /// The checks, while no file holds them.
    checker: ImuChecker,
    /// Later files are opened on the topic found.
    options: ImuReadOptions,
    info: ImuStreamInfo,
    finished: bool,
}

impl Ros2BagImuSource {
    /// Opens the Imu topic of the bag folder `folder` at its first file that has one; `Ok(None)`
    /// when no file has Imu messages.
    ///
    /// # Errors
    /// As [`bag_files`]; an unreadable `.mcap` file, several Imu topics in one and none chosen,
    /// MCAP faults, each naming its file; a chosen topic that no file has, naming the folder.
    pub fn open(folder: &Path, options: &ImuReadOptions) -> Result<Option<Self>> {
        let files = bag_files(folder)?;
        let mut seen = std::collections::BTreeSet::new();
        for (k, file) in files.iter().enumerate() {
            let Some(mut reader) = open_file_imu(file, options, &mut seen)? else {
                continue;
            };
            let options = ImuReadOptions {
                topic: reader.topic().map(str::to_owned),
                ..options.clone()
            };
            let mut info = reader.info().clone();
            info.path = Some(folder.to_path_buf());
            info.header
                .push(("ros2_bag_files".into(), files.len().to_string()));
            let mut checker = ImuChecker::new(&options);
            reader.continue_checks(&mut checker);
            return Ok(Some(Self {
                files,
                next: k + 1,
                current: Some((reader, k)),
                checker,
                options,
                info,
                finished: false,
            }));
        }
        if let Some(topic) = &options.topic {
            let topics: Vec<String> = seen.into_iter().collect();
            let detail = format!(
                "topic {topic:?} is not a {} topic of any file of this bag (those: [{}])",
                crate::mcap::IMU_SCHEMA,
                topics.join(", ")
            );
            return Err(Error::bare(ErrorKind::BadHeader { detail }).in_file(folder));
        }
        Ok(None)
    }

    /// Opens the next file with Imu messages on the topic, handing it the checks; at the end of
    /// the bag, settles them.
    fn open_next(&mut self) -> Result<()> {
        let mut seen = std::collections::BTreeSet::new();
        while let Some(file) = self.files.get(self.next) {
            let k = self.next;
            self.next += 1;
            if let Some(mut reader) = open_file_imu(file, &self.options, &mut seen)? {
                reader.continue_checks(&mut self.checker);
                self.current = Some((reader, k));
                return Ok(());
            }
        }
        self.checker.finish();
        self.finished = true;
        Ok(())
    }
}

/// The Imu reader of one `.mcap` file of a bag on `options.topic` (or its only Imu topic);
/// `Ok(None)` when the file has none, or its summary does not list the topic. Adds the Imu
/// topics its summary lists to `seen`. Errors name the file.
fn open_file_imu(
    file: &Path,
    options: &ImuReadOptions,
    seen: &mut std::collections::BTreeSet<String>,
) -> Result<Option<FileImuReader>> {
    let named = |e: Error| e.in_file(file);
    let (summary, file_bytes) = crate::mcap::summary_of(file).map_err(named)?;
    if let Some(summary) = &summary {
        let topics = crate::mcap::imu_topics(summary);
        let listed = options.topic.as_ref().is_none_or(|t| topics.contains(t));
        seen.extend(topics);
        if !listed {
            return Ok(None);
        }
    }
    let reader = BufReader::with_capacity(
        crate::READ_BUFFER_BYTES,
        File::open(file).map_err(|e| named(e.into()))?,
    );
    McapImuReader::new(reader, options, summary.as_ref(), file_bytes).map_err(named)
}

impl ImuSource for Ros2BagImuSource {
    fn info(&self) -> &ImuStreamInfo {
        &self.info
    }

    fn read_chunk(&mut self, samples: &mut Vec<ImuSample>) -> Result<bool> {
        while !self.finished {
            if let Some((reader, k)) = &mut self.current {
                match reader.read_chunk(samples) {
                    Ok(true) => return Ok(true),
                    Ok(false) => {
                        reader.hand_back_checks(&mut self.checker);
                        self.current = None;
                    }
                    Err(e) => {
                        // The reader keeps the checks, which [`Self::checks`] still shows.
                        self.finished = true;
                        return Err(e.in_file(&self.files[*k]));
                    }
                }
            }
            if let Err(e) = self.open_next() {
                self.finished = true;
                return Err(e);
            }
        }
        Ok(false)
    }

    fn checks(&self) -> &ImuChecks {
        match &self.current {
            Some((reader, _)) => reader.checks(),
            None => self.checker.checks(),
        }
    }
}

#[cfg(test)]
mod tests {
    use std::fmt::Write as _;

    use fsft_core::{EventPacket, SensorGeometry};

    use super::*;
    use crate::imu::{ImuChannel, OnBadSample, find_imu, read_all};
    use crate::mcap::McapWriter;

    fn sample(t: i64) -> ImuSample {
        ImuSample {
            timestamp_micros: t,
            gyro_rad_per_sec: [0.0, 0.0, t as f32 * 1e-6],
            accel_m_per_sec2: [0.0, 0.0, 9.81],
        }
    }

    /// A bag folder in `dir` of one `.mcap` file per entry of `files`: two events at the
    /// entry's first time (or at 0), then IMU samples on `/imu` at each of its times.
    fn write_bag(dir: &Path, files: &[&[i64]]) -> PathBuf {
        let folder = dir.join("bag");
        std::fs::create_dir(&folder).unwrap();
        let mut names = String::new();
        for (k, times) in files.iter().enumerate() {
            let name = format!("bag_{k}.mcap");
            let file = File::create(folder.join(&name)).unwrap();
            let mut writer =
                McapWriter::new(file, SensorGeometry::new(64, 48).unwrap(), "/events", 1000)
                    .unwrap();
            let t0 = times.first().copied().unwrap_or(0);
            let (x, y, p, t) = ([1, 2], [3, 4], [0, 1], [t0, t0 + 1]);
            let packet = EventPacket::new(&x, &y, &t, &p, t0, t0 + 2).unwrap();
            writer.write(&packet, &[]).unwrap();
            let samples: Vec<ImuSample> = times.iter().map(|&t| sample(t)).collect();
            if !samples.is_empty() {
                writer.write_imu(&ImuChannel::default(), &samples).unwrap();
            }
            writer.finish().unwrap();
            let _ = writeln!(names, "    - {name}");
        }
        let metadata = format!(
            "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: mcap\n  relative_file_paths:\n{names}"
        );
        std::fs::write(folder.join(METADATA_FILE), metadata).unwrap();
        folder
    }

    fn times(samples: &[ImuSample]) -> Vec<i64> {
        samples.iter().map(|s| s.timestamp_micros).collect()
    }

    #[test]
    fn a_split_bag_gives_the_imu_samples_of_every_file_in_order() {
        let dir = tempfile::tempdir().unwrap();
        let first: Vec<i64> = (0..20).map(|k| 1_000 + k * 1_000).collect();
        let last: Vec<i64> = (20..45).map(|k| 1_000 + k * 1_000).collect();
        // The middle file has events and no IMU topic: it gives no samples.
        let folder = write_bag(dir.path(), &[&first, &[], &last]);

        let mut source = find_imu(&folder, &ImuReadOptions::default())
            .unwrap()
            .expect("the bag's Imu topic");
        let got = read_all(source.as_mut()).unwrap();
        let want: Vec<i64> = first.iter().chain(&last).copied().collect();
        assert_eq!(times(&got), want);
        let checks = source.checks();
        assert_eq!(checks.accepted, 45);
        assert_eq!(checks.out_of_order.count, 0);
        assert_eq!(checks.gaps.count, 0, "the step between files is no gap");
        assert_eq!(checks.nominal_period_micros, Some(1_000));
        assert_eq!(source.info().path.as_deref(), Some(folder.as_path()));
        assert_eq!(source.info().stream.as_deref(), Some("/imu"));

        // `--imu <bag folder>` opens the same stream.
        let mut named = crate::open_imu(&folder, &ImuReadOptions::default())
            .unwrap()
            .unwrap();
        assert_eq!(times(&read_all(named.as_mut()).unwrap()), want);

        // And the events come from all three files.
        let all = crate::read_all(&folder, &OpenOptions::default()).unwrap();
        assert_eq!(all.events.len(), 6);
    }

    #[test]
    fn samples_out_of_order_across_files_are_skipped_or_an_error_in_the_later_file() {
        let dir = tempfile::tempdir().unwrap();
        // The second file starts 2 ms before the first one ends.
        let folder = write_bag(
            dir.path(),
            &[&[1_000, 2_000, 3_000, 4_000], &[2_000, 5_000]],
        );

        let mut source = find_imu(&folder, &ImuReadOptions::default())
            .unwrap()
            .unwrap();
        let got = read_all(source.as_mut()).unwrap();
        assert_eq!(times(&got), [1_000, 2_000, 3_000, 4_000, 5_000]);
        let skipped = &source.checks().out_of_order;
        assert_eq!(skipped.count, 1);
        assert!(
            matches!(&skipped.first_at, Some(Location::Message { index: 0, topic, .. }) if topic == "/imu"),
            "{skipped:?}"
        );

        let fail = ImuReadOptions {
            on_bad_sample: OnBadSample::Fail,
            ..ImuReadOptions::default()
        };
        let mut source = find_imu(&folder, &fail).unwrap().unwrap();
        let e = read_all(source.as_mut()).unwrap_err();
        assert_eq!(e.path, Some(folder.join("bag_1.mcap")), "{e}");
        assert_eq!(e.events_before, 4, "{e}");
        assert!(
            e.to_string()
                .contains("IMU sample time 2000 µs does not follow the previous sample's 4000 µs"),
            "{e}"
        );
    }

    #[test]
    fn a_bag_without_imu_has_none_and_a_chosen_topic_it_lacks_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let folder = write_bag(dir.path(), &[&[], &[]]);
        assert!(
            find_imu(&folder, &ImuReadOptions::default())
                .unwrap()
                .is_none()
        );

        let dir = tempfile::tempdir().unwrap();
        let folder = write_bag(dir.path(), &[&[1_000], &[2_000]]);
        let options = ImuReadOptions {
            topic: Some("/other".into()),
            ..ImuReadOptions::default()
        };
        let e = find_imu(&folder, &options).err().expect("no such topic");
        assert_eq!(e.path.as_deref(), Some(folder.as_path()), "{e}");
        assert!(e.to_string().contains("\"/other\" is not a sensor_msgs/msg/Imu topic of any file of this bag (those: [/imu])"), "{e}");
    }
}
