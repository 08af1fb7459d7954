//! The one writer of every output: never half-written, and never replacing what is not a
//! plain file.
//!
//! An output path is first resolved to its [`Dest`]:
//!
//! * `-`: standard output, written through.
//! * a regular file or a new name: written to a temporary sibling
//!   (`.<name>.tmp-<pid>-<n>` in the same folder, so the rename never crosses a file
//!   system) and renamed into place; an interrupted or failed write (`ENOSPC`, or `EFBIG`
//!   when the file-size limit `RLIMIT_FSIZE` cuts it: the binary ignores `SIGXFSZ` so the
//!   write returns the error) leaves the old file (or none) and no temporary file.
//! * a symbolic link: followed to its last target; a regular (or missing) target is
//!   replaced atomically as above and **the link is kept**.
//! * a character or block device (`/dev/null`, `/dev/full`), a FIFO, a socket, or a link
//!   into `/proc/<pid>/fd/`, `/dev/fd/`, `/dev/stdout`: written through, in place (never
//!   replaced by a regular file). A FIFO without a reader is an error, not a hang. A
//!   failed write (`/dev/full`: `ENOSPC`) is an error naming the path.
//!
//! Writers that need a file name of their own (the plot backends) write a temporary file
//! in the system's temporary folder for a written-through output, whose bytes are then
//! sent on and the file removed.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::{Error, Result};

/// Whether `path` is `-` (standard output).
pub fn is_stdout(path: &Path) -> bool {
    path == Path::new("-")
}

/// Where the bytes of an output path go (see the module docs).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Dest {
    /// Standard output (`-`).
    Stdout,
    /// This regular (or not yet existing) file, replaced atomically: the path itself, or
    /// the last target of the symbolic link the path names.
    Replace(PathBuf),
    /// Written in place: a device, a FIFO, a socket, or a link into a process's open files.
    Through(PathBuf),
}

/// Most symbolic links followed from one output path (as the kernel's `ELOOP`).
const MAX_LINKS: usize = 40;

/// Whether a link target names a process's open file (`/proc/<pid>/fd/N`, `/dev/fd/N`,
/// `/dev/stdout`, `/dev/stderr`): written through, as the kernel resolves it.
fn is_open_file_link(target: &Path) -> bool {
    let t = target.to_string_lossy();
    (t.starts_with("/proc/") && t.contains("/fd/"))
        || t.starts_with("/dev/fd/")
        || t == "/dev/stdout"
        || t == "/dev/stderr"
}

/// Resolves `path` to where its bytes go (see the module docs). A folder is an error.
pub fn destination(path: &Path) -> Result<Dest> {
    if is_stdout(path) {
        return Ok(Dest::Stdout);
    }
    let mut cur = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        let meta = match std::fs::symlink_metadata(&cur) {
            Ok(m) => m,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Dest::Replace(cur)),
            Err(e) => return Err(Error::io(path, e)),
        };
        let ft = meta.file_type();
        if ft.is_symlink() {
            let target = std::fs::read_link(&cur).map_err(|e| Error::io(path, e))?;
            if is_open_file_link(&target) || is_open_file_link(&cur) {
                return Ok(Dest::Through(cur));
            }
            cur = match cur.parent() {
                Some(dir) if target.is_relative() => dir.join(target),
                _ => target,
            };
        } else if ft.is_file() {
            return Ok(Dest::Replace(cur));
        } else if ft.is_dir() {
            return Err(Error::invalid(
                path.display().to_string(),
                "is a folder; name a file",
            ));
        } else {
            return Ok(Dest::Through(cur));
        }
    }
    Err(Error::invalid(
        path.display().to_string(),
        format!("more than {MAX_LINKS} symbolic links to follow"),
    ))
}

/// A fresh temporary path beside `path`, with the same extension (plot backends pick
/// the format from it).
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    path.with_file_name(temp_name(&name, path.extension()))
}

fn temp_name(name: &str, ext: Option<&std::ffi::OsStr>) -> String {
    static N: AtomicUsize = AtomicUsize::new(0);
    let n = N.fetch_add(1, Ordering::Relaxed);
    let pid = std::process::id();
    match ext {
        Some(e) => format!(".{name}.tmp-{pid}-{n}.{}", e.to_string_lossy()),
        None => format!(".{name}.tmp-{pid}-{n}"),
    }
}

/// Opens a written-through destination for writing (`path` labels errors). A FIFO is
/// first opened without blocking, which fails at once (`ENXIO`) when it has no reader;
/// that probe stays open until the real descriptor is, so the reader never sees an end
/// of file in between. A link into a process's open files that ends at a regular file is
/// opened for appending (it continues that file, as a shell's `>>` would).
fn open_through(path: &Path, target: &Path) -> Result<std::fs::File> {
    let meta = std::fs::metadata(target).map_err(|e| Error::io(path, e))?;
    let mut opts = std::fs::OpenOptions::new();
    opts.write(true);
    #[cfg(unix)]
    if std::os::unix::fs::FileTypeExt::is_fifo(&meta.file_type()) {
        use std::os::unix::fs::OpenOptionsExt;
        let probe = std::fs::OpenOptions::new()
            .write(true)
            .custom_flags(libc::O_NONBLOCK)
            .open(target)
            .map_err(|e| match e.raw_os_error() {
                Some(libc::ENXIO) => Error::invalid(
                    path.display().to_string(),
                    "is a FIFO with no reader (start the reader first)",
                ),
                _ => Error::io(path, e),
            })?;
        let f = opts.open(target).map_err(|e| Error::io(path, e))?;
        drop(probe);
        return Ok(f);
    }
    if meta.is_file() {
        opts.append(true);
    }
    opts.open(target).map_err(|e| Error::io(path, e))
}

/// Opens `path` for writing in place when it is not a regular file (a device, a FIFO,
/// a link into a process's open files: [`Dest::Through`]; a FIFO without a reader is an
/// error, not a hang), `None` for a file to be replaced or standard output. For streams
/// that append as they go (the `.jsonl` results).
pub fn open_in_place(path: &Path) -> Result<Option<std::fs::File>> {
    match destination(path)? {
        Dest::Through(t) => open_through(path, &t).map(Some),
        _ => Ok(None),
    }
}

/// Sends `bytes` to a destination that is written through (`path` labels errors).
fn send(path: &Path, dest: &Dest, bytes: &[u8]) -> Result<()> {
    let io = |e| Error::io(path, e);
    match dest {
        Dest::Stdout => {
            let mut out = std::io::stdout().lock();
            out.write_all(bytes).and_then(|()| out.flush()).map_err(io)
        }
        Dest::Through(t) => {
            let mut f = open_through(path, t)?;
            f.write_all(bytes).and_then(|()| f.flush()).map_err(io)
        }
        Dest::Replace(t) => replace_at(path, t, |tmp| write_file(path, tmp, bytes, false)),
    }
}

/// Calls `write(tmp)` on a temporary sibling of `target` and renames it onto `target`;
/// on any error the temporary file is removed and `target` left as it was.
fn replace_at(path: &Path, target: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let tmp = temp_path(target);
    let done =
        write(&tmp).and_then(|()| std::fs::rename(&tmp, target).map_err(|e| Error::io(path, e)));
    if done.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    done
}

/// Calls `write(tmp)` to create a file at a temporary path and puts it at `path`: by a
/// rename for a regular file (see [`destination`]; on any error the temporary file is
/// removed and `path` left as it was), else by sending its bytes on (standard output, a
/// device, a FIFO), the temporary file (in the system's temporary folder) removed.
pub fn replace_with(path: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let dest = destination(path)?;
    if let Dest::Replace(target) = &dest {
        return replace_at(path, target, write);
    }
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "sdmp-out".into());
    let tmp = std::env::temp_dir().join(temp_name(&name, path.extension()));
    let done = write(&tmp).and_then(|()| {
        let bytes = std::fs::read(&tmp).map_err(|e| Error::io(&tmp, e))?;
        send(path, &dest, &bytes)
    });
    let _ = std::fs::remove_file(&tmp);
    done
}

/// Writes `bytes` to `path` (see the module docs), synced to disk before the rename.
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

fn write_file(path: &Path, tmp: &Path, bytes: &[u8], sync: bool) -> Result<()> {
    let mut f = std::fs::File::create(tmp).map_err(|e| Error::io(path, e))?;
    f.write_all(bytes)
        .and_then(|()| if sync { f.sync_all() } else { Ok(()) })
        .map_err(|e| Error::io(path, e))
}

fn write_with(path: &Path, bytes: &[u8], sync: bool) -> Result<()> {
    match destination(path)? {
        Dest::Replace(t) => replace_at(path, &t, |tmp| write_file(path, tmp, bytes, sync)),
        dest => send(path, &dest, bytes),
    }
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

    #[cfg(unix)]
    #[test]
    fn a_link_is_kept_and_its_target_replaced() {
        let dir = std::env::temp_dir().join(format!("sdmp-atomic-link-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let real = dir.join("real.json");
        let link = dir.join("link.json");
        std::fs::write(&real, b"old").unwrap();
        std::os::unix::fs::symlink("real.json", &link).unwrap();
        assert_eq!(destination(&link).unwrap(), Dest::Replace(real.clone()));
        write_bytes(&link, b"new").unwrap();
        assert!(std::fs::symlink_metadata(&link).unwrap().is_symlink());
        assert_eq!(std::fs::read(&real).unwrap(), b"new");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 2);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn devices_and_open_file_links_are_written_through() {
        let dev_null = Path::new("/dev/null");
        assert_eq!(
            destination(dev_null).unwrap(),
            Dest::Through(dev_null.into())
        );
        assert!(is_open_file_link(Path::new("/proc/self/fd/1")));
        assert!(is_open_file_link(Path::new("/dev/stdout")));
        assert!(!is_open_file_link(Path::new("/proc/cpuinfo")));
        assert!(destination(&std::env::temp_dir()).is_err());
    }
}
