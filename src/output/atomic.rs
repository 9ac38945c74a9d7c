//! Output files that are never half-written: data goes to a temporary file beside the target,
//! which is renamed over it only when complete. Dropping an uncommitted file removes the
//! temporary, so an error mid-run leaves the previous file untouched. A target that exists and
//! is not a regular file (`/dev/null`, a pipe) is written directly: renaming over it would
//! replace the device with a file.

use crate::error::{Error, Result};
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// A file being written; it appears at its path only on [`AtomicFile::commit`].
pub struct AtomicFile {
    target: PathBuf,
    /// The temporary file, or `None` for a target written directly.
    temp: Option<PathBuf>,
    writer: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Starts writing `target`. Fails at once, before any work, if its folder is missing or not
    /// writable.
    pub fn create(target: &Path) -> Result<AtomicFile> {
        let dir = match target.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if !dir.is_dir() {
            return Err(
                Error::new(format!("the folder {} does not exist", dir.display()))
                    .in_file(target.display().to_string()),
            );
        }
        if let Ok(meta) = std::fs::metadata(target) {
            if meta.is_dir() {
                return Err(
                    Error::new("is a folder, not a file").in_file(target.display().to_string())
                );
            }
            if !meta.is_file() {
                let file = std::fs::OpenOptions::new()
                    .write(true)
                    .open(target)
                    .map_err(|e| Error::io(target, "write", e))?;
                return Ok(AtomicFile {
                    target: target.to_path_buf(),
                    temp: None,
                    writer: Some(BufWriter::with_capacity(1 << 16, file)),
                });
            }
        }
        let name = target
            .file_name()
            .ok_or_else(|| Error::new("not a file name").in_file(target.display().to_string()))?;
        let temp = dir.join(format!(
            ".{}.{}.tmp",
            name.to_string_lossy(),
            std::process::id()
        ));
        let file = File::create(&temp).map_err(|e| Error::io(target, "write", e))?;
        let temp = Some(temp);
        Ok(AtomicFile {
            target: target.to_path_buf(),
            temp,
            writer: Some(BufWriter::with_capacity(1 << 16, file)),
        })
    }

    /// The path the file will have.
    pub fn path(&self) -> &Path {
        &self.target
    }

    /// Flushes, syncs and renames the file into place (a target written directly: flushes).
    pub fn commit(mut self) -> Result<()> {
        let writer = self.writer.take().expect("committed once");
        let file = writer
            .into_inner()
            .map_err(|e| Error::io(&self.target, "write", e.into_error()))?;
        let Some(temp) = self.temp.take() else {
            return Ok(());
        };
        file.sync_all()
            .map_err(|e| Error::io(&self.target, "write", e))?;
        drop(file);
        std::fs::rename(&temp, &self.target).map_err(|e| Error::io(&self.target, "replace", e))
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.writer.as_mut().expect("not committed").write(buf)
    }

    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        self.writer.as_mut().expect("not committed").write_all(buf)
    }

    /// Many parts in one system call where they pass the buffer (an FST section's lists).
    fn write_vectored(&mut self, parts: &[std::io::IoSlice<'_>]) -> std::io::Result<usize> {
        self.writer
            .as_mut()
            .expect("not committed")
            .write_vectored(parts)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.writer.as_mut().expect("not committed").flush()
    }
}

/// Seeking writes out the buffered bytes first (as `BufWriter` does); FST's writer goes back
/// to fill in lengths.
impl Seek for AtomicFile {
    fn seek(&mut self, to: SeekFrom) -> std::io::Result<u64> {
        self.writer.as_mut().expect("not committed").seek(to)
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if let (Some(_), Some(temp)) = (self.writer.take(), &self.temp) {
            let _ = std::fs::remove_file(temp);
        }
    }
}

/// Makes sure the output folder `dir` exists, creating it and its parents as needed, before
/// any work. A path that cannot be a folder (under a file, or where creating is not permitted)
/// is an error naming it.
pub fn ensure_dir(dir: &Path) -> Result<()> {
    if dir.is_dir() {
        return Ok(());
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, "create the folder", e))
}

/// Writes `bytes` to `target` atomically.
pub fn write(target: &Path, bytes: &[u8]) -> Result<()> {
    let mut file = AtomicFile::create(target)?;
    file.write_all(bytes)
        .map_err(|e| Error::io(target, "write", e))?;
    file.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn appears_only_when_committed() {
        let dir = std::env::temp_dir().join(format!("glint-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("out.txt");
        std::fs::write(&target, "old").unwrap();
        {
            let mut f = AtomicFile::create(&target).unwrap();
            f.write_all(b"new, unfinished").unwrap();
            // dropped without commit
        }
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "old");
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            1,
            "temporary removed"
        );
        write(&target, b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
        let missing = AtomicFile::create(&dir.join("no/such/dir/x.vcd"))
            .err()
            .unwrap();
        assert!(missing.to_string().contains("does not exist"), "{missing}");
        ensure_dir(&dir.join("made/here")).unwrap();
        assert!(dir.join("made/here").is_dir());
        let under_file = ensure_dir(&target.join("sub")).unwrap_err().to_string();
        assert!(under_file.contains("out.txt/sub"), "{under_file}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A device is written, not replaced: renaming a temporary over `/dev/null` would leave a
    /// regular file in its place.
    #[cfg(unix)]
    #[test]
    fn devices_are_written_in_place() {
        use std::os::unix::fs::FileTypeExt;
        let null = Path::new("/dev/null");
        write(null, b"results").unwrap();
        assert!(std::fs::metadata(null)
            .unwrap()
            .file_type()
            .is_char_device());
        let full = Path::new("/dev/full");
        if std::fs::metadata(full).is_ok_and(|m| m.file_type().is_char_device()) {
            let err = write(full, &[0; 1 << 17]).unwrap_err().to_string();
            assert!(err.contains("/dev/full"), "{err}");
            assert!(std::fs::metadata(full)
                .unwrap()
                .file_type()
                .is_char_device());
        }
        let folder = AtomicFile::create(Path::new("/tmp"))
            .err()
            .unwrap()
            .to_string();
        assert!(folder.contains("is a folder"), "{folder}");
    }
}
