//! Where results go: checks before any work, the many-target result sink, and reading
//! a result file back (`view`).
//!
//! * [`check_output`]: `-` (stdout) is always fine; otherwise the path must not be one of
//!   the inputs, and its folder must exist and take a new file (probed by creating and
//!   removing a temporary file), so a bad `--out` fails in milliseconds, before learning
//!   and the search. Devices and FIFOs (written through, [`sdmp::io::atomic`]) pass.
//! * [`check_distinct`]: no two outputs of one run name the same file (one would replace
//!   the other) or both standard output (two documents glued together).
//! * [`Results`]: every finished target is recorded as it ends. A `.jsonl` `--out` gets
//!   one compact line per target at once (one appended write per line, under an
//!   exclusive lock that refuses a second run; `--resume` repairs a torn last line and
//!   skips the targets already there) and the record is dropped: the run keeps only its
//!   counters (met, unmet, failed), so its memory is flat in the number of targets (the
//!   first records `--view` draws are the one exception, at most
//!   [`crate::view::DEFAULT_MAX_TARGETS`]). Any other `--out` is written at the end,
//!   atomically ([`sdmp::io::atomic`]), streamed record by record into the temporary
//!   file: one object for a single target, a top-level array for several; until then
//!   each record is kept as its compact text (a few KB a target). A target that failed
//!   is an object with `"met": false` and `"error"` (plus its result when the search
//!   itself succeeded). Exit code: 130 interrupted, else 1 when a target failed, else 2
//!   when one was not met, else 0.
//! * [`read_results`]: the first records of a result file (`view --max-targets`) and
//!   how many it holds, read one record at a time; a `.jsonl` line that is not a whole
//!   record (torn by an interruption) is skipped and named.

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use sdmp::io::atomic;
use sdmp::sweep::SweepResult;
use sdmp::task::Target;
use sdmp::{Error, Result};
use serde_json::Value;

/// Whether two paths name the same file: the same canonical path after their symbolic
/// links (by canonical folder and file name for a file not yet there), or the same file by device and inode when
/// both exist (a hard link, a symbolic link, `-` and `/dev/stdout`). Two names of one
/// character device (`/dev/null` twice) are not the same output: a device takes both.
fn same_file(a: &Path, b: &Path) -> bool {
    if atomic::is_stdout(a) && atomic::is_stdout(b) {
        return true;
    }
    let canon = |p: &Path| -> Option<PathBuf> {
        // through its symbolic links, also to a target not yet there
        let p = match atomic::destination(p) {
            Ok(atomic::Dest::Stdout) => return None,
            Ok(atomic::Dest::Replace(t) | atomic::Dest::Through(t)) => t,
            Err(_) => p.to_path_buf(),
        };
        let p = p.as_path();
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
    /// Written at the end (`.json`, `-`, any other name): the records kept until then,
    /// each as its compact text (about a fifth of its `Value`).
    Whole(Vec<String>),
    /// One line per target, as it finishes; nothing kept.
    Lines(std::fs::File),
}

/// The results of a many-target run, as they finish (see the module docs).
pub struct Results {
    out: PathBuf,
    sink: Sink,
    /// The first records kept for `--view` (a `.jsonl` run keeps no other), at most
    /// `view_cap`.
    view: Vec<String>,
    view_cap: usize,
    /// Targets already in the `.jsonl` file (`--resume`), not failed: each target's
    /// compact JSON and how many records it has left.
    done: HashMap<String, usize>,
    backend_choice: Option<String>,
    /// The target whose search Ctrl-C cut, once it did.
    interrupted: Option<usize>,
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

/// Takes an exclusive lock on the `.jsonl` `f` (`flock`, released when the file is
/// closed, also by a kill), or says which file another run is streaming into.
fn lock(f: &std::fs::File, out: &Path) -> Result<()> {
    #[cfg(unix)]
    {
        use std::os::fd::AsRawFd;
        // SAFETY: flock on a descriptor this File owns; no memory is passed.
        let r = unsafe { libc::flock(f.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
        if r != 0 {
            let e = std::io::Error::last_os_error();
            if e.raw_os_error() == Some(libc::EWOULDBLOCK) {
                return Err(Error::invalid(
                    "--out",
                    format!(
                        "another run is streaming into {} (it holds the file's lock); \
                         wait for it or choose another --out",
                        out.display()
                    ),
                ));
            }
            // Files that take no lock (a FIFO on some systems): nothing to share.
        }
    }
    #[cfg(not(unix))]
    let _ = (f, out);
    Ok(())
}

/// The targets recorded without an error in the `.jsonl` `f` (`--resume`), after
/// repairing a torn last line (a kill between a record and its newline): a last line
/// that is whole JSON gets its newline; one that is not is cut off. Says what it did.
fn resume_records(f: &mut std::fs::File, out: &Path) -> Result<HashMap<String, usize>> {
    use std::io::{Read, Seek};
    let io = |e| Error::io(out, e);
    let mut bytes = Vec::new();
    f.seek(std::io::SeekFrom::Start(0)).map_err(io)?;
    f.read_to_end(&mut bytes).map_err(io)?;
    let whole = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    if whole < bytes.len() {
        let tail = &bytes[whole..];
        if serde_json::from_slice::<Value>(tail).is_ok_and(|v| v.is_object()) {
            f.write_all(b"\n").map_err(io)?;
            bytes.push(b'\n');
            eprintln!(
                "--resume: the last record of {} had no newline; finished it",
                out.display()
            );
        } else {
            f.set_len(whole as u64).map_err(io)?;
            eprintln!(
                "--resume: dropped the torn last line of {} ({} bytes, cut by an interruption); its target runs again",
                out.display(),
                tail.len()
            );
            bytes.truncate(whole);
        }
    }
    let mut done = HashMap::new();
    for line in bytes.split(|&b| b == b'\n') {
        if let Ok(v) = serde_json::from_slice::<Value>(line) {
            if v.get("error").is_none() {
                if let Some(t) = v.get("target") {
                    *done.entry(t.to_string()).or_insert(0) += 1;
                }
            }
        }
    }
    Ok(done)
}

impl Results {
    /// Opens the sink for `out`. A `.jsonl` `out` is opened for appending whole lines
    /// (`O_APPEND`, one write per line) under an exclusive lock (a second run streaming
    /// into it is refused), and emptied unless `resume`; with `resume` its torn last line
    /// is repaired and the targets already recorded without an error are remembered.
    /// The first `view_cap` records are kept for [`Results::for_view`] (0: none).
    pub fn open(
        out: &Path,
        resume: bool,
        backend_choice: Option<String>,
        view_cap: usize,
    ) -> Result<Results> {
        let mut done = HashMap::new();
        let sink = if is_jsonl(out) {
            let mut f = match atomic::open_in_place(out)? {
                Some(f) => f,
                None => std::fs::OpenOptions::new()
                    .create(true)
                    .read(resume)
                    .append(true)
                    .open(out)
                    .map_err(|e| Error::io(out, e))?,
            };
            lock(&f, out)?;
            let regular = f.metadata().is_ok_and(|m| m.is_file());
            if resume && regular {
                done = resume_records(&mut f, out)?;
            } else if regular {
                f.set_len(0).map_err(|e| Error::io(out, e))?;
            }
            Sink::Lines(f)
        } else {
            if resume {
                return Err(Error::invalid(
                    "--resume",
                    "needs a JSON Lines --out (a name ending in .jsonl)",
                ));
            }
            Sink::Whole(Vec::new())
        };
        Ok(Results {
            out: out.to_path_buf(),
            sink,
            view: Vec::new(),
            view_cap,
            done,
            backend_choice,
            interrupted: None,
            failed: 0,
            unmet: 0,
            met: 0,
        })
    }

    /// Sets the backend note every record carries (`backend.choice`), known once the
    /// engine is chosen (after the sink is opened and locked).
    pub fn set_backend_choice(&mut self, choice: Option<String>) {
        self.backend_choice = choice;
    }

    /// Whether `target` is already recorded (`--resume`); each record is used once.
    pub fn already_done(&mut self, target: &Target) -> bool {
        let Ok(t) = serde_json::to_value(target) else {
            return false;
        };
        match self.done.get_mut(&t.to_string()) {
            Some(left) if *left > 0 => {
                *left -= 1;
                true
            }
            _ => false,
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
            if self.interrupted == Some(index) {
                m.insert("interrupted".into(), Value::Bool(true));
            }
        }
        match (error, result) {
            (Some(_), _) | (None, None) => self.failed += 1,
            (None, Some(r)) if r.met => self.met += 1,
            (None, Some(_)) => self.unmet += 1,
        }
        let text = serde_json::to_string(&v).map_err(ser)?;
        drop(v);
        match &mut self.sink {
            Sink::Lines(f) => {
                // One write of the whole line and its newline (appended: never torn by a
                // second writer; a kill leaves a line whole or cut, repaired by --resume).
                let line = text + "\n";
                f.write_all(line.as_bytes())
                    .and_then(|()| f.flush())
                    .map_err(|e| Error::io(&self.out, e))?;
                if self.view.len() < self.view_cap {
                    self.view.push(line);
                }
            }
            Sink::Whole(kept) => kept.push(text),
        }
        Ok(())
    }

    /// Records target `index` as interrupted by Ctrl-C inside its search: an error
    /// record (run again by `--resume`) with `"interrupted": true`.
    pub fn record_interrupted(&mut self, index: usize, target: &Target, e: &Error) -> Result<()> {
        self.interrupted = Some(index);
        self.record(index, target, None, Some(e))
    }

    /// The first records of this run (at most the `view_cap` of [`Results::open`]), in
    /// target order, and how many this run recorded in all (for `--view`).
    pub fn for_view(&self) -> Result<(Vec<Value>, usize)> {
        let kept = match &self.sink {
            Sink::Whole(kept) => kept,
            Sink::Lines(_) => &self.view,
        };
        let values = kept
            .iter()
            .take(self.view_cap)
            .map(|t| serde_json::from_str(t))
            .collect::<std::result::Result<Vec<Value>, _>>()
            .map_err(|e| Error::invalid("result", format!("could not read back: {e}")))?;
        Ok((values, self.met + self.unmet + self.failed))
    }

    /// Writes the whole file (not for `.jsonl`, which is already written): one object for
    /// one target of one, else an array; streamed record by record into the temporary
    /// file ([`atomic::replace_with`]), so no second copy of the whole text is built.
    /// The text is that of `serde_json::to_string_pretty` of the records.
    pub fn finish(&self, n_targets: usize) -> Result<()> {
        let Sink::Whole(kept) = &self.sink else {
            return Ok(());
        };
        atomic::replace_with(&self.out, |tmp| {
            let io = |e| Error::io(&self.out, e);
            let f = std::fs::File::create(tmp).map_err(io)?;
            let mut w = std::io::BufWriter::new(f);
            write_pretty(&mut w, kept, n_targets == 1 && kept.len() == 1).map_err(io)?;
            w.into_inner()
                .map_err(|e| io(e.into_error()))?
                .sync_all()
                .map_err(io)
        })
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

/// Writes the compact records `kept` as `serde_json::to_string_pretty` writes them: the
/// one record alone when `single`, else an array whose elements are indented by two
/// spaces (a JSON string holds no raw newline, so indenting lines is exact); then a
/// newline.
fn write_pretty(w: &mut impl Write, kept: &[String], single: bool) -> std::io::Result<()> {
    let pretty = |t: &String| -> std::io::Result<String> {
        let v: Value = serde_json::from_str(t)?;
        Ok(serde_json::to_string_pretty(&v)?)
    };
    if single {
        return writeln!(w, "{}", pretty(&kept[0])?);
    }
    if kept.is_empty() {
        return writeln!(w, "[]");
    }
    w.write_all(b"[\n")?;
    for (i, t) in kept.iter().enumerate() {
        let text = pretty(t)?;
        for (k, line) in text.lines().enumerate() {
            if k > 0 {
                w.write_all(b"\n")?;
            }
            write!(w, "  {line}")?;
        }
        w.write_all(if i + 1 < kept.len() { b",\n" } else { b"\n" })?;
    }
    w.write_all(b"]\n")
}

/// The first `keep` records of a `.jsonl` result and how many it holds: every line that
/// is a JSON object, read one line at a time (the lines past `keep` only checked and
/// counted); the others (a last line torn by an interruption, a line glued from two) are
/// skipped and named on stderr. No record at all is an error.
fn jsonl_records(path: &Path, keep: usize) -> Result<(Vec<Value>, usize)> {
    use std::io::BufRead;
    let f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut values = Vec::new();
    let mut total = 0;
    let mut skipped = Vec::new();
    for (i, l) in std::io::BufReader::new(f).lines().enumerate() {
        let l = l.map_err(|e| Error::io(path, e))?;
        if l.trim().is_empty() {
            continue;
        }
        match serde_json::from_str::<Value>(&l) {
            Ok(v) if v.is_object() => {
                total += 1;
                if values.len() < keep {
                    values.push(v);
                }
            }
            Ok(_) => skipped.push(format!("line {}: not a result object", i + 1)),
            Err(e) => skipped.push(format!("line {}: not JSON ({e})", i + 1)),
        }
    }
    if !skipped.is_empty() {
        eprintln!(
            "view: {}: skipped {} line(s) that are not whole records (torn by an interruption?): {}",
            path.display(),
            skipped.len(),
            skipped.join("; ")
        );
    }
    if total == 0 {
        return Err(Error::invalid(
            "view",
            format!("{}: no whole record to draw", path.display()),
        ));
    }
    Ok((values, total))
}

/// The first `keep` records of a sweep's result file (`view RESULT`) and how many it
/// holds: a `.json` object or array (an array read one element at a time,
/// [`sdmp::io::json_array`], the elements past `keep` dropped as they are read), or the
/// lines of a `.jsonl` ([`jsonl_records`]).
pub fn read_results(path: &Path, keep: usize) -> Result<(Vec<Value>, usize)> {
    if is_jsonl(path) {
        return jsonl_records(path, keep);
    }
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let bad = |e: String| Error::invalid("view", format!("{}: {e}", path.display()));
    if sdmp::io::json_array::is_array(&text) {
        let mut values = Vec::new();
        let total = sdmp::io::json_array::each_element(&text, |_, v| {
            if values.len() < keep {
                values.push(v);
            }
        })
        .map_err(|e| {
            let e = sdmp::io::json_array::whole_file_error(&text, e);
            bad(format!("not JSON: {e}"))
        })?;
        return Ok((values, total));
    }
    match serde_json::from_str::<Value>(&text).map_err(|e| bad(format!("not JSON: {e}")))? {
        v @ Value::Object(_) => Ok((vec![v], 1)),
        _ => Err(bad("expected a sweep result (an object or an array)".into())),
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
