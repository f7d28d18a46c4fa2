//! The published layout: flights, records, their files, split lists, record names.
//!
//! ```text
//! DIR/<MMDD-HHMMSS flight>/<record>/<record>.h5                           events (and labels)
//!                                  /<record>.txt                          keyframes
//!                                  /<record>_interpolation_functions.pkl  pickled spline (never read)
//! DIR/train_dataset.txt, val_dataset.txt, test_dataset.txt                split lists
//! DIR/attributes.json                                                     optional: record → tags
//! ```
//!
//! A record is a folder holding `<folder name>.h5` (or `.hdf5`) two levels below the root. A
//! split list is `DIR/<split>_dataset.txt`; the dataset says "one sample + description per
//! line", so each line's first field (up to a space, tab or comma) names a record (its name,
//! or a path whose last part, without `.h5`, is the name) and the rest is kept as its
//! description. `attributes.json`, when present, maps record names to lists of attribute
//! tags (the dataset publishes none; the per-attribute tables use them).

use std::path::{Path, PathBuf};

use crate::error::{DatasetError, Result, io, layout};

/// The split list of `split` in a dataset folder: `<split>_dataset.txt`.
#[must_use]
pub fn split_file_name(split: &str) -> String {
    format!("{split}_dataset.txt")
}

/// The optional attribute file of a dataset folder.
pub const ATTRIBUTES_FILE: &str = "attributes.json";

/// The parts of a record name `YYYY-MM-DD-HH-MM-SS-Sstart-Send[_tag](Fstart-Fend)`, e.g.
/// `2025-07-09-19-35-13-1430-1445(110-190)`: when the recording started, the segment's span in
/// seconds from the recording start, an optional tag, and the annotated frame range (15 fps
/// annotation frames, counted from the segment start: an inference, see [`crate::FrameBase`]).
#[derive(Clone, Debug, PartialEq)]
pub struct RecordName {
    /// `YYYY-MM-DD-HH-MM-SS`.
    pub recorded: String,
    /// Segment start and end, seconds from the recording start.
    pub segment_secs: (f64, f64),
    /// The tag after `_`, if any.
    pub tag: Option<String>,
    /// First and last annotated frame.
    pub frames: (u64, u64),
}

impl RecordName {
    /// Parses a record name; `None` when it does not follow the pattern.
    #[must_use]
    pub fn parse(name: &str) -> Option<Self> {
        let (head, frames) = name.strip_suffix(')')?.rsplit_once('(')?;
        let (f0, f1) = frames.split_once('-')?;
        let frames = (f0.parse().ok()?, f1.parse().ok()?);
        let (core, tag) = match head.split_once('_') {
            Some((core, tag)) => (core, Some(tag.to_owned())),
            None => (head, None),
        };
        let parts: Vec<&str> = core.split('-').collect();
        let [y, mo, d, h, mi, s, s0, s1] = parts.as_slice() else {
            return None;
        };
        let date_time = [y, mo, d, h, mi, s];
        if date_time
            .iter()
            .any(|p| p.is_empty() || !p.bytes().all(|b| b.is_ascii_digit()))
        {
            return None;
        }
        let recorded = date_time.map(|p| *p).join("-");
        let segment_secs = (s0.parse().ok()?, s1.parse().ok()?);
        Some(Self {
            recorded,
            segment_secs,
            tag,
            frames,
        })
    }
}

impl std::fmt::Display for RecordName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}-{}-{}",
            self.recorded, self.segment_secs.0, self.segment_secs.1
        )?;
        if let Some(tag) = &self.tag {
            write!(f, "_{tag}")?;
        }
        write!(f, "({}-{})", self.frames.0, self.frames.1)
    }
}

/// One record of the tree and its files.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// The flight folder's name.
    pub flight: String,
    /// The record's name (its folder).
    pub name: String,
    /// Its folder.
    pub dir: PathBuf,
    /// `<record>.h5` (or `.hdf5`).
    pub events: PathBuf,
    /// `<record>.txt`, when present.
    pub keyframes: Option<PathBuf>,
    /// `<record>_interpolation_functions.pkl`, when present: a Python pickle, never opened here
    /// (unpickling runs arbitrary code; `pyfsft` loads one only with `trust_pickle=True`).
    pub spline_pickle: Option<PathBuf>,
    /// The name's parts, when it follows the published pattern.
    pub parsed: Option<RecordName>,
    /// The splits whose lists name it.
    pub splits: Vec<String>,
    /// The description its split list gives (empty when none).
    pub description: String,
    /// Attribute tags from `attributes.json`.
    pub attributes: Vec<String>,
}

/// One split list.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SplitList {
    /// The split's name (`train`, `val`, `test`), or the list file's stem.
    pub name: String,
    /// The list file.
    pub path: PathBuf,
    /// The records it names, with the line's description, in file order.
    pub entries: Vec<(String, String)>,
}

impl SplitList {
    /// Reads a split list (see the module docs).
    ///
    /// # Errors
    /// The file cannot be read; a line names a record twice.
    pub fn read(path: &Path, name: &str) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(io("reading", path))?;
        let mut entries: Vec<(String, String)> = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let end = line
                .find(|c: char| c.is_whitespace() || c == ',')
                .unwrap_or(line.len());
            let (sample, rest) = line.split_at(end);
            let record = record_of_sample(sample);
            let description = rest
                .trim_start_matches(|c: char| c.is_whitespace() || c == ',')
                .trim()
                .to_owned();
            if entries.iter().any(|(r, _)| *r == record) {
                return Err(DatasetError::Parse {
                    path: path.to_path_buf(),
                    line: i + 1,
                    message: format!("record {record:?} is listed twice"),
                });
            }
            entries.push((record, description));
        }
        Ok(Self {
            name: name.to_owned(),
            path: path.to_path_buf(),
            entries,
        })
    }
}

/// The record a split-list sample names: the last path part, without an event-file extension.
fn record_of_sample(sample: &str) -> String {
    let last = sample
        .trim_end_matches(['/', '\\'])
        .rsplit(['/', '\\'])
        .next()
        .unwrap_or(sample);
    [".h5", ".hdf5", ".txt"]
        .iter()
        .find_map(|e| last.strip_suffix(e))
        .unwrap_or(last)
        .to_owned()
}

/// A dataset tree: its records (sorted by flight, then name) and split lists.
#[derive(Clone, Debug, PartialEq)]
pub struct Dataset {
    /// The root folder.
    pub root: PathBuf,
    /// Every record found.
    pub records: Vec<Record>,
    /// The split lists found (`<split>_dataset.txt`), sorted by name.
    pub splits: Vec<SplitList>,
}

/// The records a split selects, and the names it lists that the tree lacks.
#[derive(Clone, Debug)]
pub struct Selection<'a> {
    /// The split's name, or `all`.
    pub split: String,
    /// The records, in list order (tree order for `all`).
    pub records: Vec<&'a Record>,
    /// Names listed but not found in the tree.
    pub missing: Vec<String>,
}

fn sorted_dirs(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(io("listing", dir))?
        .filter_map(std::result::Result::ok)
        .map(|e| e.path())
        .filter(|p| p.is_dir())
        .collect();
    out.sort();
    Ok(out)
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

impl Dataset {
    /// Finds the records, split lists and attributes under `root`.
    ///
    /// # Errors
    /// A folder that cannot be listed, a split list or `attributes.json` that cannot be read,
    /// a tree with no record.
    pub fn open(root: &Path) -> Result<Self> {
        let mut records = Vec::new();
        for flight in sorted_dirs(root)? {
            for dir in sorted_dirs(&flight)? {
                let name = file_name(&dir);
                let Some(events) = ["h5", "hdf5"]
                    .iter()
                    .map(|e| dir.join(format!("{name}.{e}")))
                    .find(|p| p.is_file())
                else {
                    continue;
                };
                let keyframes = Some(dir.join(format!("{name}.txt"))).filter(|p| p.is_file());
                let spline_pickle = Some(dir.join(format!("{name}_interpolation_functions.pkl")))
                    .filter(|p| p.is_file());
                records.push(Record {
                    flight: file_name(&flight),
                    parsed: RecordName::parse(&name),
                    name,
                    dir,
                    events,
                    keyframes,
                    spline_pickle,
                    splits: Vec::new(),
                    description: String::new(),
                    attributes: Vec::new(),
                });
            }
        }
        if records.is_empty() {
            return Err(layout(
                root,
                "no records: expected <flight>/<record>/<record>.h5 below the folder",
            ));
        }
        let mut splits = Vec::new();
        let mut listing: Vec<PathBuf> = std::fs::read_dir(root)
            .map_err(io("listing", root))?
            .filter_map(std::result::Result::ok)
            .map(|e| e.path())
            .filter(|p| p.is_file())
            .collect();
        listing.sort();
        for path in listing {
            if let Some(split) = file_name(&path).strip_suffix("_dataset.txt") {
                splits.push(SplitList::read(&path, split)?);
            }
        }
        for list in &splits {
            for (name, description) in &list.entries {
                if let Some(r) = records.iter_mut().find(|r| r.name == *name) {
                    r.splits.push(list.name.clone());
                    if r.description.is_empty() {
                        r.description.clone_from(description);
                    }
                }
            }
        }
        let attributes = root.join(ATTRIBUTES_FILE);
        if attributes.is_file() {
            let tags = read_attributes(&attributes)?;
            for r in &mut records {
                if let Some(t) = tags.get(&r.name) {
                    r.attributes.clone_from(t);
                }
            }
        }
        Ok(Self {
            root: root.to_path_buf(),
            records,
            splits,
        })
    }

    /// The records of `split`: a split list of the tree by name (`train`, `val`, `test`), or
    /// a list file given by path; `None` selects every record.
    ///
    /// # Errors
    /// A split the tree has no list for (the error names those it has), an unreadable list,
    /// a list none of whose records is in the tree.
    pub fn select(&self, split: Option<&str>) -> Result<Selection<'_>> {
        let Some(split) = split else {
            return Ok(Selection {
                split: "all".into(),
                records: self.records.iter().collect(),
                missing: Vec::new(),
            });
        };
        let read;
        let list = if let Some(list) = self.splits.iter().find(|l| l.name == split) {
            list
        } else if Path::new(split).is_file() {
            let path = Path::new(split);
            let stem = path
                .file_stem()
                .map_or_else(|| split.to_owned(), |s| s.to_string_lossy().into_owned());
            read = SplitList::read(path, stem.trim_end_matches("_dataset"))?;
            &read
        } else {
            let known: Vec<&str> = self.splits.iter().map(|l| l.name.as_str()).collect();
            return Err(layout(
                &self.root,
                format!(
                    "no split {split:?}: no {} here (splits found: {known:?}); give a list file's path instead",
                    split_file_name(split)
                ),
            ));
        };
        let mut records = Vec::new();
        let mut missing = Vec::new();
        for (name, _) in &list.entries {
            match self.records.iter().find(|r| r.name == *name) {
                Some(r) => records.push(r),
                None => missing.push(name.clone()),
            }
        }
        if records.is_empty() {
            return Err(layout(
                &list.path,
                format!(
                    "none of its {} records is in the tree under {}",
                    list.entries.len(),
                    self.root.display()
                ),
            ));
        }
        Ok(Selection {
            split: list.name.clone(),
            records,
            missing,
        })
    }
}

/// `attributes.json`: `{"<record>": ["tag", …], …}`.
fn read_attributes(path: &Path) -> Result<std::collections::BTreeMap<String, Vec<String>>> {
    let text = std::fs::read_to_string(path).map_err(io("reading", path))?;
    serde_json::from_str(&text).map_err(|e| DatasetError::Parse {
        path: path.to_path_buf(),
        line: e.line(),
        message: format!("expected {{\"<record>\": [\"tag\", …]}}: {e}"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn record_names_parse_and_print_back() {
        let name = "2025-07-09-19-35-13-1430-1445(110-190)";
        let parsed = RecordName::parse(name).expect("the published example");
        assert_eq!(parsed.recorded, "2025-07-09-19-35-13");
        assert_eq!(parsed.segment_secs, (1430.0, 1445.0));
        assert_eq!(parsed.frames, (110, 190));
        assert_eq!(parsed.tag, None);
        assert_eq!(parsed.to_string(), name);
        let tagged = RecordName::parse("2025-07-09-19-35-13-30-32_pursuit(2-27)").expect("tagged");
        assert_eq!(tagged.tag.as_deref(), Some("pursuit"));
        assert_eq!(
            tagged.to_string(),
            "2025-07-09-19-35-13-30-32_pursuit(2-27)"
        );
        for bad in [
            "2025-07-09-19-35-13-1430-1445",
            "2025-07-09-19-35-1430-1445(1-2)",
            "2025-07-09-19-35-xx-1430-1445(1-2)",
            "record(1-2)",
        ] {
            assert_eq!(RecordName::parse(bad), None, "{bad}");
        }
    }

    #[test]
    fn split_lines_name_a_record_and_keep_the_description() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("test_dataset.txt");
        std::fs::write(
            &path,
            "# header\n\na(1-2) pursuit, day\n0709-193513/b(3-4)/b(3-4).h5\tnight\nc.h5,evasion\n",
        )
        .expect("write");
        let list = SplitList::read(&path, "test").expect("valid");
        assert_eq!(
            list.entries,
            vec![
                ("a(1-2)".to_owned(), "pursuit, day".to_owned()),
                ("b(3-4)".to_owned(), "night".to_owned()),
                ("c".to_owned(), "evasion".to_owned()),
            ]
        );
        std::fs::write(&path, "a x\na y\n").expect("write");
        let error = SplitList::read(&path, "test").expect_err("twice");
        assert!(
            error
                .to_string()
                .contains(":2: record \"a\" is listed twice"),
            "{error}"
        );
    }
}
