//! Where results go: checks before any work, and the many-target result sink.
//!
//! * [`check_output`]: `-` (stdout) is always fine; otherwise the path must not be one of
//!   the inputs, and its folder must exist and take a new file (probed by creating and
//!   removing a temporary file), so a bad `--out` fails in milliseconds, before learning
//!   and the search.
//! * [`Results`]: every finished target is recorded as it ends. A `.jsonl` `--out` gets
//!   one compact line per target at once (flushed; `--resume` skips the targets already
//!   there); any other `--out` is written at the end, atomically ([`sdmp::io::atomic`]):
//!   one object for a single target, a top-level array for several. A target that failed
//!   is an object with `"met": false` and `"error"` (plus its result when the search
//!   itself succeeded). Exit code: 130 interrupted, else 1 when a target failed, else 2
//!   when one was not met, else 0.

use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use sdmp::io::atomic;
use sdmp::sweep::SweepResult;
use sdmp::task::Target;
use sdmp::{Error, Result};
use serde_json::Value;

/// Whether two paths name the same file: the same canonical path (by canonical folder
/// and file name for a file not yet there), or the same file by device and inode when
/// both exist (a hard link, a symbolic link, `-` and `/dev/stdout`). Two names of one
/// character device (`/dev/null` twice) are not the same output: a device takes both.
fn same_file(a: &Path, b: &Path) -> bool {
    if atomic::is_stdout(a) && atomic::is_stdout(b) {
        return true;
    }
    let canon = |p: &Path| -> Option<PathBuf> {
        if atomic::is_stdout(p) {
            return None;
        }
        if let Ok(c) = p.canonicalize() {
            return Some(c);
        }
        let dir = match p.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        Some(dir.canonicalize().ok()?.join(p.file_name()?))
    };
    if let (Some(x), Some(y)) = (canon(a), canon(b)) {
        if x == y {
            return true;
        }
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::{FileTypeExt, MetadataExt};
        let id = |p: &Path| {
            let p = if atomic::is_stdout(p) {
                Path::new("/dev/stdout")
            } else {
                p
            };
            std::fs::metadata(p).ok()
        };
        if let (Some(x), Some(y)) = (id(a), id(b)) {
            return x.dev() == y.dev() && x.ino() == y.ino() && !x.file_type().is_char_device();
        }
    }
    false
}

/// Checks that no two of the `outputs` (flag, path) name the same file (see
/// [`same_file`]; `-` twice is standard output twice), before any work: one would
/// silently replace the other, or two documents be glued together.
pub fn check_distinct(outputs: &[(&str, &Path)]) -> Result<()> {
    for (i, (fa, a)) in outputs.iter().enumerate() {
        for (fb, b) in &outputs[i + 1..] {
            if same_file(a, b) {
                let what = if atomic::is_stdout(a) && atomic::is_stdout(b) {
                    "standard output (-): the two documents would be glued together".to_string()
                } else {
                    format!(
                        "the same file ({} and {}): one would replace the other",
                        a.display(),
                        b.display()
                    )
                };
                return Err(Error::invalid(
                    format!("{fa} and {fb}"),
                    format!("both write to {what}; give each output its own name"),
                ));
            }
        }
    }
    Ok(())
}

/// Checks the output `path` of `flag` before any work: not equal to an input, not a
/// folder, and (for a file replaced atomically, [`atomic::destination`]) its folder
/// exists and is writable. `-` (stdout), devices and FIFOs (written through) pass.
pub fn check_output(flag: &str, path: &Path, inputs: &[Option<&Path>]) -> Result<()> {
    if atomic::is_stdout(path) {
        return Ok(());
    }
    if path.as_os_str().is_empty() {
        return Err(Error::invalid(flag, "empty file name"));
    }
    for input in inputs.iter().flatten() {
        if same_file(path, input) {
            return Err(Error::invalid(
                flag,
                format!(
                    "{} is also an input; refusing to overwrite it (choose another output name)",
                    path.display()
                ),
            ));
        }
    }
    let target = match atomic::destination(path) {
        Ok(atomic::Dest::Replace(t)) => t,
        Ok(_) => return Ok(()),
        Err(_) if path.is_dir() => {
            return Err(Error::invalid(
                flag,
                format!("{} is a folder; name a file", path.display()),
            ))
        }
        Err(e) => return Err(Error::invalid(flag, e.to_string())),
    };
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(Error::invalid(
            flag,
            format!("the folder {} does not exist", dir.display()),
        ));
    }
    let probe = atomic::temp_path(&target);
    match std::fs::File::create(&probe) {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(Error::invalid(
            flag,
            format!("cannot write in the folder {}: {e}", dir.display()),
        )),
    }
}

/// Writes `text` to `path` through the one writer ([`atomic::write_bytes`]: atomic for
/// a file, written through for `-`, a device or a FIFO).
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    atomic::write_bytes(path, text.as_bytes())
}

/// Rewrites every number of more than 12 digits in `text` in scientific notation (a
/// reason such as "top at 1e308 m" then stays readable).
pub fn readable_numbers(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut num = String::new();
    let flush = |num: &mut String, out: &mut String| {
        let digits = num.chars().filter(|c| c.is_ascii_digit()).count();
        match num.parse::<f64>() {
            Ok(v) if digits > 12 => out.push_str(&format!("{v:.3e}")),
            _ => out.push_str(num),
        }
        num.clear();
    };
    for c in text.chars() {
        if c.is_ascii_digit() || (c == '.' && !num.is_empty()) {
            num.push(c);
        } else {
            if !num.is_empty() {
                flush(&mut num, &mut out);
            }
            out.push(c);
        }
    }
    if !num.is_empty() {
        flush(&mut num, &mut out);
    }
    out
}

enum Sink {
    /// Written at the end (`.json`, `-`, any other name).
    Whole,
    /// One line per target, as it finishes.
    Lines(std::fs::File),
}

/// The results of a many-target run, as they finish (see the module docs).
pub struct Results {
    out: PathBuf,
    sink: Sink,
    values: Vec<Value>,
    /// Targets already in the `.jsonl` file (`--resume`), not failed.
    done: Vec<Value>,
    backend_choice: Option<String>,
    /// Targets that failed.
    pub failed: usize,
    /// Targets searched but not met.
    pub unmet: usize,
    /// Targets met.
    pub met: usize,
}

/// Whether `path` names a JSON Lines file.
pub fn is_jsonl(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("jsonl"))
}

impl Results {
    /// Opens the sink for `out`. With `resume` (a `.jsonl` `out` only) the targets
    /// already recorded there without an error are remembered, and new lines are appended.
    pub fn open(out: &Path, resume: bool, backend_choice: Option<String>) -> Result<Results> {
        let mut done = Vec::new();
        let sink = if is_jsonl(out) {
            if resume && out.is_file() {
                let f = std::fs::File::open(out).map_err(|e| Error::io(out, e))?;
                for line in std::io::BufReader::new(f).lines() {
                    let line = line.map_err(|e| Error::io(out, e))?;
                    // a line cut by an interruption is simply not done
                    if let Ok(v) = serde_json::from_str::<Value>(&line) {
                        if v.get("error").is_none() {
                            if let Some(t) = v.get("target") {
                                done.push(t.clone());
                            }
                        }
                    }
                }
            }
            let f = std::fs::OpenOptions::new()
                .create(true)
                .append(resume)
                .write(true)
                .truncate(!resume)
                .open(out)
                .map_err(|e| Error::io(out, e))?;
            Sink::Lines(f)
        } else {
            if resume {
                return Err(Error::invalid(
                    "--resume",
                    "needs a JSON Lines --out (a name ending in .jsonl)",
                ));
            }
            Sink::Whole
        };
        Ok(Results {
            out: out.to_path_buf(),
            sink,
            values: Vec::new(),
            done,
            backend_choice,
            failed: 0,
            unmet: 0,
            met: 0,
        })
    }

    /// Whether `target` is already recorded (`--resume`); each record is used once.
    pub fn already_done(&mut self, target: &Target) -> bool {
        let Ok(t) = serde_json::to_value(target) else {
            return false;
        };
        match self.done.iter().position(|d| *d == t) {
            Some(i) => {
                self.done.swap_remove(i);
                true
            }
            None => false,
        }
    }

    /// Records target `index`: its result (when the search finished) and the error that
    /// failed it, if any.
    pub fn record(
        &mut self,
        index: usize,
        target: &Target,
        result: Option<&SweepResult>,
        error: Option<&Error>,
    ) -> Result<()> {
        let ser =
            |e: serde_json::Error| Error::invalid("result", format!("could not serialise: {e}"));
        let mut v = match result {
            Some(r) => serde_json::to_value(r).map_err(ser)?,
            None => serde_json::json!({ "target": serde_json::to_value(target).map_err(ser)? }),
        };
        if let Value::Object(m) = &mut v {
            if let (Some(c), Some(Value::Object(b))) = (&self.backend_choice, m.get_mut("backend"))
            {
                b.insert("choice".into(), Value::String(c.clone()));
            }
            if let Some(e) = error {
                m.insert("met".into(), Value::Bool(false));
                m.insert("error".into(), Value::String(e.to_string()));
            }
            m.insert("target_index".into(), Value::from(index));
        }
        match (error, result) {
            (Some(_), _) | (None, None) => self.failed += 1,
            (None, Some(r)) if r.met => self.met += 1,
            (None, Some(_)) => self.unmet += 1,
        }
        if let Sink::Lines(f) = &mut self.sink {
            let line = serde_json::to_string(&v).map_err(ser)?;
            writeln!(f, "{line}")
                .and_then(|()| f.flush())
                .map_err(|e| Error::io(&self.out, e))?;
        }
        self.values.push(v);
        Ok(())
    }

    /// The records of this run so far (for `--view`), in target order.
    pub fn recorded(&self) -> &[Value] {
        &self.values
    }

    /// Writes the whole file (not for `.jsonl`, which is already written): one object for
    /// one target of one, else an array.
    pub fn finish(&self, n_targets: usize) -> Result<()> {
        if let Sink::Lines(_) = self.sink {
            return Ok(());
        }
        let text = if n_targets == 1 && self.values.len() == 1 {
            serde_json::to_string_pretty(&self.values[0])
        } else {
            serde_json::to_string_pretty(&self.values)
        }
        .map_err(|e| Error::invalid("result", format!("could not serialise: {e}")))?;
        write_text(&self.out, &(text + "\n"))
    }

    /// 130 when interrupted, else 1 when a target failed, else 2 when one was not met,
    /// else 0.
    pub fn exit_code(&self, interrupted: bool) -> ExitCode {
        if interrupted {
            ExitCode::from(130)
        } else if self.failed > 0 {
            ExitCode::from(1)
        } else if self.unmet > 0 {
            ExitCode::from(2)
        } else {
            ExitCode::SUCCESS
        }
    }
}

/// A flag set by the first Ctrl-C (SIGINT); a second one ends the process with 130 at once.
pub fn interrupt_flag() -> std::sync::Arc<std::sync::atomic::AtomicBool> {
    let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    #[cfg(unix)]
    {
        use signal_hook::consts::SIGINT;
        let _ = signal_hook::flag::register_conditional_shutdown(SIGINT, 130, flag.clone());
        let _ = signal_hook::flag::register(SIGINT, flag.clone());
    }
    flag
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_numbers_become_scientific() {
        let big = format!("top at {:.3} m", 1e308);
        let r = readable_numbers(&big);
        assert!(r.len() < 40, "{r}");
        assert!(r.contains("1.000e308"), "{r}");
        assert_eq!(readable_numbers("clearance 0.123 m"), "clearance 0.123 m");
    }
}
