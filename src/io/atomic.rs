//! Outputs that are never half-written: every file is written to a temporary sibling
//! (`.<name>.tmp-<pid>-<n>` in the same folder, so the rename never crosses a file
//! system) and renamed into place; an interrupted or failed write leaves the old file
//! (or none) and no partial one. `-` means standard output.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::{Error, Result};

/// Whether `path` is `-` (standard output).
pub fn is_stdout(path: &Path) -> bool {
    path == Path::new("-")
}

/// A fresh temporary path beside `path`, with the same extension (plot backends pick
/// the format from it).
pub fn temp_path(path: &Path) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let n = N.fetch_add(1, Ordering::Relaxed);
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let tmp = match path.extension() {
        Some(e) => format!(
            ".{name}.tmp-{}-{n}.{}",
            std::process::id(),
            e.to_string_lossy()
        ),
        None => format!(".{name}.tmp-{}-{n}", std::process::id()),
    };
    path.with_file_name(tmp)
}

/// Calls `write(tmp)` to create a temporary sibling of `path`, then renames it onto
/// `path`. On any error the temporary file is removed and `path` is left as it was.
pub fn replace_with(path: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let tmp = temp_path(path);
    let done =
        write(&tmp).and_then(|()| std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e)));
    if done.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    done
}

/// Writes `bytes` to `path` atomically (or to standard output for `-`), synced to disk
/// before the rename.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<()> {
    write_with(path, bytes, true)
}

/// [`write_bytes`] without the sync to disk: still never half-written when the process is
/// interrupted (the rename), but a power cut soon after may lose it. For the outputs a
/// run writes per target (trajectory CSVs, exports), where a sync each costs more than
/// the target's answer (about 5 ms against 1-3 ms for a map query); the run's record
/// (`result.json`, written with [`write_bytes`]) says which targets were answered.
pub fn write_bytes_unsynced(path: &Path, bytes: &[u8]) -> Result<()> {
    write_with(path, bytes, false)
}

fn write_with(path: &Path, bytes: &[u8], sync: bool) -> Result<()> {
    if is_stdout(path) {
        let mut out = std::io::stdout().lock();
        return out
            .write_all(bytes)
            .and_then(|()| out.flush())
            .map_err(|e| Error::io(path, e));
    }
    replace_with(path, |tmp| {
        let mut f = std::fs::File::create(tmp).map_err(|e| Error::io(path, e))?;
        f.write_all(bytes)
            .and_then(|()| if sync { f.sync_all() } else { Ok(()) })
            .map_err(|e| Error::io(path, e))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_write_keeps_the_old_file() {
        let dir = std::env::temp_dir().join(format!("sdmp-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("r.json");
        write_bytes(&p, b"old").unwrap();
        let r = replace_with(&p, |tmp| {
            std::fs::write(tmp, b"half").unwrap();
            Err(Error::invalid("test", "interrupted"))
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read(&p).unwrap(), b"old");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
