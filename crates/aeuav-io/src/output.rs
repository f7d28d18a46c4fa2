//! Outputs that never lose data: a file is written beside its destination and renamed into place
//! only once it is complete and on disk, and an output that is one of the inputs is refused before
//! anything is opened for writing.
//!
//! [`AtomicOutput::create`] makes a temporary file `.NAME.PID.N.tmp` in the destination's
//! directory (the rename must not cross file systems) and returns it with its guard. The caller
//! writes the whole output, finishes its writer (which flushes), then calls
//! [`AtomicOutput::commit`]: it refuses if any write failed (a swallowed error, as in a
//! `BufWriter` dropped without `flush`, still counts), syncs the file, renames it over the
//! destination and syncs the directory. Dropping the guard without committing removes the
//! temporary file, so an error, a panic or a full disk leaves the previous file, or nothing.
//! A signal that kills the process (SIGINT, SIGTERM, SIGKILL) leaves the previous file too, and
//! at worst the temporary file beside it. Every temporary file not yet committed or dropped is
//! listed for [`remove_pending_outputs`], which a handler of SIGINT and SIGTERM calls before the
//! process ends (`aeuav-cli` does), so that only SIGKILL can leave one.
//!
//! A destination that exists and is not a regular file (`/dev/null`, `/dev/full`, a FIFO) is
//! written in place: there is nothing to keep, and a rename would replace the device node.
//! A destination that is a symbolic link is resolved, so the link stays and its target is
//! replaced. The new file takes the permissions of the one it replaces.

use std::fs::{self, File};
use std::io::{self, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

/// Numbers the temporary files of this process.
static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// The temporary files of this process's outputs that are neither committed nor dropped, for
/// [`remove_pending_outputs`]. Held while a temporary file is created, renamed into place or
/// removed, so that the list and the directory agree whenever another thread looks.
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn pending() -> MutexGuard<'static, Vec<PathBuf>> {
    // The list stays consistent under a panic (each change is one push or retain).
    PENDING.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Removes the temporary file of every output of this process that is neither committed nor
/// dropped, for a handler of SIGINT or SIGTERM about to end the process: each destination keeps
/// its previous file, or stays absent (a commit already renaming finishes first). Returns how
/// many files it removed.
///
/// Call it only on the way out: it keeps the list locked until the process ends, so that no
/// output is created or put in place after it, and every later create, commit or drop of an
/// output waits forever.
#[must_use = "the count of temporary files removed (0: there were none)"]
pub fn remove_pending_outputs() -> usize {
    let list = pending();
    let removed = list.iter().filter(|p| fs::remove_file(p).is_ok()).count();
    std::mem::forget(list);
    removed
}

/// Faults of the output guard. Each names the destination.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// The output and an input are one file (same path once links are resolved, or same inode).
    #[error("refusing to write {}: it is the input {} (choose another output path)", .output.display(), .input.display())]
    SameAsInput {
        /// The input, as given.
        input: PathBuf,
        /// The output, as given.
        output: PathBuf,
    },
    /// The temporary file beside the destination could not be created.
    #[error("cannot create a temporary file in {} for {}", .dir.display(), .destination.display())]
    CreateTemp {
        /// The destination's directory.
        dir: PathBuf,
        /// The destination.
        destination: PathBuf,
        /// The operating system's reason.
        source: io::Error,
    },
    /// A write to the output failed earlier; the destination was left as it was.
    #[error("an earlier write to {} failed; it was left as it was", .destination.display())]
    EarlierWriteFailed {
        /// The destination.
        destination: PathBuf,
    },
    /// Syncing or renaming the finished file failed; the destination was left as it was.
    #[error("cannot put the finished output in place at {}", .destination.display())]
    Commit {
        /// The destination.
        destination: PathBuf,
        /// The operating system's reason.
        source: io::Error,
    },
}

impl From<OutputError> for io::Error {
    fn from(e: OutputError) -> Self {
        let kind = match &e {
            OutputError::SameAsInput { .. } => io::ErrorKind::AlreadyExists,
            OutputError::CreateTemp { source, .. } | OutputError::Commit { source, .. } => {
                source.kind()
            }
            OutputError::EarlierWriteFailed { .. } => io::ErrorKind::Other,
        };
        io::Error::new(kind, e)
    }
}

/// Refuses `output` if it is one of `inputs`: the same path once links are resolved, or (on Unix)
/// the same device and inode. An output that does not exist yet is never an input.
///
/// # Errors
/// [`OutputError::SameAsInput`], naming both paths.
pub fn ensure_not_input<P: AsRef<Path>>(inputs: &[P], output: &Path) -> Result<(), OutputError> {
    let Ok(output_meta) = fs::metadata(output) else {
        return Ok(());
    };
    let output_canonical = fs::canonicalize(output).ok();
    for input in inputs {
        let input = input.as_ref();
        let Ok(input_meta) = fs::metadata(input) else {
            continue;
        };
        let same_path =
            output_canonical.is_some() && fs::canonicalize(input).ok() == output_canonical;
        if same_path || same_inode(&input_meta, &output_meta) {
            return Err(OutputError::SameAsInput {
                input: input.to_path_buf(),
                output: output.to_path_buf(),
            });
        }
    }
    Ok(())
}

#[cfg(unix)]
fn same_inode(a: &fs::Metadata, b: &fs::Metadata) -> bool {
    use std::os::unix::fs::MetadataExt as _;
    a.dev() == b.dev() && a.ino() == b.ino()
}

#[cfg(not(unix))]
fn same_inode(_: &fs::Metadata, _: &fs::Metadata) -> bool {
    false
}

/// The guard of an output being written: commit it once complete, or drop it to remove the
/// temporary file.
#[derive(Debug)]
pub struct AtomicOutput {
    destination: PathBuf,
    /// The destination with links resolved: what the rename replaces.
    target: PathBuf,
    /// The temporary file, until committed; `None` when writing in place (not a regular file).
    temp: Option<PathBuf>,
    /// A second handle on the file, to sync it.
    file: File,
    failed: Arc<AtomicBool>,
}

/// The file half of an [`AtomicOutput`]: write and seek it as any file (wrap it in a
/// `BufWriter`). A failed write or seek marks the output as failed.
#[derive(Debug)]
pub struct OutputFile {
    file: File,
    failed: Arc<AtomicBool>,
}

impl AtomicOutput {
    /// Creates the temporary file for `destination` and returns its guard and the file to write.
    ///
    /// # Errors
    /// [`OutputError::CreateTemp`] (a missing or read-only directory), or the fault opening a
    /// destination that is not a regular file; as `io::Error`s, the reason as their source.
    pub fn create(destination: impl AsRef<Path>) -> io::Result<(Self, OutputFile)> {
        let destination = destination.as_ref();
        let existing = fs::metadata(destination).ok();
        if let Some(meta) = &existing {
            if meta.is_dir() {
                return Err(io::Error::new(
                    io::ErrorKind::IsADirectory,
                    format!("{} is a directory", destination.display()),
                ));
            }
            if !meta.is_file() {
                let file = fs::OpenOptions::new()
                    .write(true)
                    .truncate(true)
                    .open(destination)?;
                return Self::assemble(destination, destination, None, file);
            }
        }
        // Replace a link's target, not the link.
        let target = match existing {
            Some(_) => fs::canonicalize(destination)?,
            None => destination.to_path_buf(),
        };
        let dir = match target.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut listed = pending();
        let (temp, file) = loop {
            let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
            let temp = dir.join(format!(".{name}.{}.{n}.tmp", std::process::id()));
            match fs::OpenOptions::new()
                .write(true)
                .read(true)
                .create_new(true)
                .open(&temp)
            {
                Ok(file) => break (temp, file),
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {}
                Err(source) => {
                    return Err(OutputError::CreateTemp {
                        dir,
                        destination: destination.to_path_buf(),
                        source,
                    }
                    .into());
                }
            }
        };
        listed.push(temp.clone());
        drop(listed);
        if let Some(meta) = fs::metadata(&target).ok().filter(fs::Metadata::is_file) {
            // Best effort: the new file keeps the old one's mode.
            let _ = fs::set_permissions(&temp, meta.permissions());
        }
        Self::assemble(destination, &target, Some(temp.clone()), file).inspect_err(|_| {
            let mut listed = pending();
            let _ = fs::remove_file(&temp);
            listed.retain(|p| *p != temp);
        })
    }

    fn assemble(
        destination: &Path,
        target: &Path,
        temp: Option<PathBuf>,
        file: File,
    ) -> io::Result<(Self, OutputFile)> {
        let failed = Arc::new(AtomicBool::new(false));
        let guard = Self {
            destination: destination.to_path_buf(),
            target: target.to_path_buf(),
            temp,
            file: file.try_clone()?,
            failed: Arc::clone(&failed),
        };
        Ok((guard, OutputFile { file, failed }))
    }

    /// The destination, as given.
    #[must_use]
    pub fn destination(&self) -> &Path {
        &self.destination
    }

    /// Puts the finished output in place: refuses if any write failed, syncs the file, renames it
    /// over the destination and syncs the directory. Finish (flush) the writer first.
    ///
    /// # Errors
    /// [`OutputError::EarlierWriteFailed`] or [`OutputError::Commit`], as `io::Error`s; the
    /// destination is then as it was and the temporary file is removed.
    pub fn commit(mut self) -> io::Result<()> {
        if self.failed.load(Ordering::SeqCst) {
            return Err(OutputError::EarlierWriteFailed {
                destination: self.destination.clone(),
            }
            .into());
        }
        let Some(temp) = self.temp.clone() else {
            return Ok(());
        };
        let commit_error = |source| OutputError::Commit {
            destination: self.destination.clone(),
            source,
        };
        self.file.sync_all().map_err(commit_error)?;
        let mut listed = pending();
        fs::rename(&temp, &self.target).map_err(commit_error)?; // dropping `self` then removes it
        self.temp = None;
        listed.retain(|p| *p != temp);
        drop(listed);
        if let Some(dir) = temp.parent() {
            // Best effort: makes the rename itself durable.
            let _ = File::open(dir).and_then(|d| d.sync_all());
        }
        Ok(())
    }
}

impl Drop for AtomicOutput {
    fn drop(&mut self) {
        if let Some(temp) = self.temp.take() {
            let mut listed = pending();
            let _ = fs::remove_file(&temp);
            listed.retain(|p| *p != temp);
        }
    }
}

impl OutputFile {
    fn mark<T>(&self, result: io::Result<T>) -> io::Result<T> {
        if result.is_err() {
            self.failed.store(true, Ordering::SeqCst);
        }
        result
    }
}

impl Write for OutputFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let result = self.file.write(buf);
        self.mark(result)
    }

    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        let result = self.file.write_all(buf);
        self.mark(result)
    }

    fn flush(&mut self) -> io::Result<()> {
        let result = self.file.flush();
        self.mark(result)
    }
}

impl Seek for OutputFile {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        let result = self.file.seek(pos);
        self.mark(result)
    }
}

/// Writes `bytes` to `destination` through an [`AtomicOutput`].
///
/// # Errors
/// As [`AtomicOutput::create`], a failed write, or as [`AtomicOutput::commit`].
pub fn write_atomically(destination: impl AsRef<Path>, bytes: impl AsRef<[u8]>) -> io::Result<()> {
    let (guard, mut file) = AtomicOutput::create(destination)?;
    file.write_all(bytes.as_ref())?;
    guard.commit()
}

/// Creates `destination` through an [`AtomicOutput`], lets `write` fill it through a `BufWriter`,
/// and commits it if `write` succeeds (and the buffer flushes).
///
/// # Errors
/// As [`AtomicOutput::create`], `write`'s error, a failed flush, or as [`AtomicOutput::commit`].
pub fn write_with<E: From<io::Error>>(
    destination: impl AsRef<Path>,
    write: impl FnOnce(&mut io::BufWriter<OutputFile>) -> Result<(), E>,
) -> Result<(), E> {
    let (guard, file) = AtomicOutput::create(destination)?;
    let mut out = io::BufWriter::with_capacity(1 << 20, file);
    write(&mut out)?;
    out.flush()?;
    drop(out);
    guard.commit()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_files(dir: &Path) -> Vec<PathBuf> {
        fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "tmp"))
            .collect()
    }

    #[test]
    fn pending_outputs_are_listed_until_committed_or_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let listed = |dir: &Path| -> Vec<PathBuf> {
            pending()
                .iter()
                .filter(|p| p.starts_with(dir))
                .cloned()
                .collect()
        };
        let (kept, mut file) = AtomicOutput::create(dir.path().join("kept.csv")).unwrap();
        let (dropped, _) = AtomicOutput::create(dir.path().join("dropped.csv")).unwrap();
        file.write_all(b"x").unwrap();
        let mut on_disk = temp_files(dir.path());
        let mut in_list = listed(dir.path());
        on_disk.sort();
        in_list.sort();
        assert_eq!(in_list.len(), 2);
        assert_eq!(in_list, on_disk, "the list is what lies in the directory");
        drop(dropped);
        kept.commit().unwrap();
        assert!(listed(dir.path()).is_empty());
        assert!(temp_files(dir.path()).is_empty());
        assert_eq!(fs::read(dir.path().join("kept.csv")).unwrap(), b"x");
    }

    #[test]
    fn committed_output_replaces_the_destination() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.csv");
        fs::write(&path, "old").unwrap();
        let (guard, mut file) = AtomicOutput::create(&path).unwrap();
        file.write_all(b"new").unwrap();
        assert_eq!(
            fs::read(&path).unwrap(),
            b"old",
            "not in place before commit"
        );
        guard.commit().unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"new");
        assert!(temp_files(dir.path()).is_empty());
    }

    #[test]
    fn dropped_output_leaves_the_previous_file_and_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.csv");
        fs::write(&path, "old").unwrap();
        let (guard, mut file) = AtomicOutput::create(&path).unwrap();
        file.write_all(b"half").unwrap();
        drop(guard);
        assert_eq!(fs::read(&path).unwrap(), b"old");
        assert!(temp_files(dir.path()).is_empty());
        let failed: io::Result<()> = write_with(&path, |_| Err(io::Error::other("late fault")));
        assert!(failed.is_err());
        assert_eq!(fs::read(&path).unwrap(), b"old");
        assert!(temp_files(dir.path()).is_empty());
    }

    #[test]
    fn a_symbolic_link_keeps_pointing_at_the_replaced_file() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("target.csv");
        let link = dir.path().join("link.csv");
        fs::write(&target, "old").unwrap();
        std::os::unix::fs::symlink(&target, &link).unwrap();
        write_atomically(&link, "new").unwrap();
        assert!(
            fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(fs::read(&target).unwrap(), b"new");
    }

    #[test]
    fn writing_twice_keeps_the_last_content() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("plain.txt");
        write_atomically(&path, "a").unwrap();
        write_atomically(&path, "b").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"b");
    }

    #[test]
    fn an_input_is_refused_as_output_by_path_link_or_inode() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("in.raw");
        fs::write(&input, "x").unwrap();
        let link = dir.path().join("link.raw");
        std::os::unix::fs::symlink(&input, &link).unwrap();
        let hard = dir.path().join("hard.raw");
        fs::hard_link(&input, &hard).unwrap();
        let dotted = dir.path().join(".").join("in.raw");
        for output in [&input, &link, &hard, &dotted] {
            let err = ensure_not_input(&[&input], output).unwrap_err();
            let text = err.to_string();
            assert!(
                text.contains("in.raw") && text.contains(&*output.to_string_lossy()),
                "{text}"
            );
        }
        assert!(ensure_not_input(&[&input], &dir.path().join("new.raw")).is_ok());
    }

    #[test]
    fn a_failed_write_blocks_the_commit() {
        let (guard, mut file) = AtomicOutput::create("/dev/full").unwrap();
        assert!(file.write_all(&[0; 4096]).is_err());
        assert!(guard.commit().is_err());
    }
}
