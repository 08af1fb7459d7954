//! The crate's layering, checked: every import in `src/` (outside `src/bin`) points down.
//!
//! The top-level modules of `src/` are **rooms**, in the order of [`ROOMS`], bottom to top.
//! A file of room `A` may name `crate::B` (in a `use`, or as a path in code) only when `B`
//! is `A` itself or sits below it; a total order also rules out every import circle
//! between rooms. Inside one room the files may import each other, but not in a circle
//! ([`KNOWN_FILE_CIRCLES`] lists the ones being taken apart); edges into and out of a
//! folder's `mod.rs` (its re-exports and declarations) are not counted.
//!
//! What counts: `crate::a::b` and `use crate::{a::x, b}` paths, and `super::` paths that
//! climb to the crate root, in code outside `#[cfg(test)]` items (a test module may
//! import anything) and outside comments, doc comments and string literals. A new room
//! (a new file or folder at the top of `src/`) fails the test until it is placed in
//! [`ROOMS`]. Every offence is printed as `file:line`.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::Path;

/// The rooms of `src/`, bottom to top: a room may import only the rooms at or before its
/// place.
const ROOMS: &[&str] = &[
    "error",
    "dmp",
    "smoothness",
    "arm",
    "task",
    "demo",
    "io",
    "model",
    "rollout",
    "learn",
    "engine",
    "rhythmic",
    "measure",
    "sweep",
    "map",
    "report",
    "answer",
];

/// Items the crate root re-exports (`crate::Error`), and the room each lives in.
const ROOT_ITEMS: &[(&str, &str)] = &[("Error", "error"), ("Result", "error")];

/// Circles between the files of one room that are known, each as its files in order
/// (none today: `map/file.rs` and `map/grow.rs` share `map/lattice.rs` instead). A listed
/// circle that is gone fails the test too, so that the list shrinks with the code.
const KNOWN_FILE_CIRCLES: &[&[&str]] = &[];

/// One source file: its path relative to the repository root (`src/io/demos.rs`) and text.
struct Source {
    path: String,
    text: String,
}

/// A path the code names, made absolute (`["io", "atomic", "write_bytes"]`), with its line
/// and whether it is re-exported (`pub use`: the file is a façade for it, not its user).
struct Reference {
    segments: Vec<String>,
    line: usize,
    reexport: bool,
}

/// The char ranges of the `pub use ...;` (and `pub(crate) use ...;`) statements.
fn reexport_spans(c: &[char]) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut i = 0;
    while i + 3 <= c.len() {
        let word = c[i..i + 3] == ['u', 's', 'e']
            && (i == 0 || !is_ident(c[i - 1]))
            && c.get(i + 3).is_some_and(|ch| ch.is_whitespace());
        if word {
            let mut j = i;
            while j > 0 && c[j - 1].is_whitespace() {
                j -= 1;
            }
            if j > 0 && c[j - 1] == ')' {
                while j > 0 && c[j - 1] != '(' {
                    j -= 1;
                }
                j = j.saturating_sub(1);
            }
            let is_pub =
                j >= 3 && c[j - 3..j] == ['p', 'u', 'b'] && (j == 3 || !is_ident(c[j - 4]));
            let end = (i..c.len()).find(|&k| c[k] == ';').unwrap_or(c.len());
            if is_pub {
                spans.push((i, end));
            }
            i = end;
        }
        i += 1;
    }
    spans
}

/// The source with comments and the insides of string and char literals blanked (newlines
/// kept, so line numbers hold).
fn strip(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out: Vec<char> = Vec::with_capacity(c.len());
    let blank = |ch: char| if ch == '\n' { '\n' } else { ' ' };
    let mut i = 0;
    while i < c.len() {
        if c[i] == '/' && c.get(i + 1) == Some(&'/') {
            while i < c.len() && c[i] != '\n' {
                out.push(' ');
                i += 1;
            }
        } else if c[i] == '/' && c.get(i + 1) == Some(&'*') {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    out.extend([' ', ' ']);
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    out.extend([' ', ' ']);
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    out.push(blank(c[i]));
                    i += 1;
                }
            }
        } else if c[i] == 'r'
            && (c.get(i + 1) == Some(&'"') || c.get(i + 1) == Some(&'#'))
            && (i == 0 || !is_ident(c[i - 1]))
        {
            // A raw string r"..." or r#"..."#.
            let mut j = i + 1;
            let mut hashes = 0;
            while c.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if c.get(j) != Some(&'"') {
                out.push(c[i]);
                i += 1;
                continue;
            }
            out.extend(std::iter::repeat_n(' ', j + 1 - i));
            i = j + 1;
            while i < c.len() {
                if c[i] == '"' && (0..hashes).all(|h| c.get(i + 1 + h) == Some(&'#')) {
                    out.extend(std::iter::repeat_n(' ', 1 + hashes));
                    i += 1 + hashes;
                    break;
                }
                out.push(blank(c[i]));
                i += 1;
            }
        } else if c[i] == '"' {
            out.push(' ');
            i += 1;
            while i < c.len() && c[i] != '"' {
                if c[i] == '\\' {
                    out.push(' ');
                    i += 1;
                }
                if i < c.len() {
                    out.push(blank(c[i]));
                    i += 1;
                }
            }
            out.push(' ');
            i += 1;
        } else if c[i] == '\'' && (c.get(i + 1) == Some(&'\\') || c.get(i + 2) == Some(&'\'')) {
            // A char literal ('a', '\n', '\''); a lifetime ('a) has no closing quote.
            out.push(' ');
            i += 1;
            if c[i] == '\\' {
                out.push(' ');
                i += 1;
            }
            while i < c.len() && c[i] != '\'' {
                out.push(' ');
                i += 1;
            }
            out.push(' ');
            i += 1;
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out.into_iter().collect()
}

fn is_ident(ch: char) -> bool {
    ch.is_alphanumeric() || ch == '_'
}

/// `stripped` with every `#[cfg(test)]` item blanked, and the names of the test-only
/// modules kept in other files (`#[cfg(test)] mod tests;`).
fn without_test_items(stripped: &str) -> (String, Vec<String>) {
    const ATTR: &str = "#[cfg(test)]";
    let mut c: Vec<char> = stripped.chars().collect();
    let mut test_mods = Vec::new();
    let text: String = c.iter().collect();
    let mut starts: Vec<usize> = Vec::new();
    let mut from = 0;
    while let Some(p) = text[from..].find(ATTR) {
        starts.push(text[..from + p].chars().count());
        from += p + ATTR.len();
    }
    for start in starts.into_iter().rev() {
        let mut i = start + ATTR.chars().count();
        let mut depth = 0i32;
        let mut end = c.len();
        while i < c.len() {
            match c[i] {
                '(' | '[' => depth += 1,
                ')' | ']' => depth -= 1,
                ';' if depth == 0 => {
                    end = i + 1;
                    let item: String = c[start + ATTR.len()..i].iter().collect();
                    let words: Vec<&str> = item.split_whitespace().collect();
                    if let Some(k) = words.iter().position(|w| *w == "mod") {
                        if let Some(name) = words.get(k + 1) {
                            test_mods.push(name.to_string());
                        }
                    }
                    break;
                }
                '{' if depth == 0 => {
                    let mut braces = 0;
                    while i < c.len() {
                        if c[i] == '{' {
                            braces += 1;
                        } else if c[i] == '}' {
                            braces -= 1;
                            if braces == 0 {
                                break;
                            }
                        }
                        i += 1;
                    }
                    end = (i + 1).min(c.len());
                    break;
                }
                _ => {}
            }
            i += 1;
        }
        for ch in &mut c[start..end] {
            if *ch != '\n' {
                *ch = ' ';
            }
        }
    }
    (c.into_iter().collect(), test_mods)
}

/// Paths found, each with the index (in chars) where its own part starts.
type Found = Vec<(Vec<String>, usize)>;

/// Parses the path after a `::` at `i` (an identifier chain, or a `{...}` group of
/// paths), appending every full path to `out`.
fn parse_tail(c: &[char], mut i: usize, prefix: &[String], out: &mut Found) -> usize {
    while c.get(i).is_some_and(|ch| ch.is_whitespace()) {
        i += 1;
    }
    if c.get(i) == Some(&'{') {
        i += 1;
        loop {
            while c.get(i).is_some_and(|ch| ch.is_whitespace() || *ch == ',') {
                i += 1;
            }
            match c.get(i) {
                None => return i,
                Some('}') => return i + 1,
                _ => {}
            }
            let before = i;
            i = parse_chain(c, i, prefix, out);
            if i == before {
                i += 1; // `*` or anything else that names no module
            }
        }
    }
    parse_chain(c, i, prefix, out)
}

/// Parses `a::b::...` (possibly ending in a group) at `i`.
fn parse_chain(c: &[char], mut i: usize, prefix: &[String], out: &mut Found) -> usize {
    let start = i;
    let mut path = prefix.to_vec();
    loop {
        let s = i;
        while c.get(i).is_some_and(|ch| is_ident(*ch)) {
            i += 1;
        }
        if i == s {
            break;
        }
        path.push(c[s..i].iter().collect());
        if c.get(i) == Some(&':') && c.get(i + 1) == Some(&':') {
            i += 2;
            if c.get(i) == Some(&'{') {
                return parse_tail(c, i, &path, out);
            }
        } else {
            break;
        }
    }
    if path.len() > prefix.len() {
        out.push((path, start));
    }
    i
}

/// The module path of a file: `src/io/demos.rs` -> `["io", "demos"]`, `src/map/mod.rs`
/// -> `["map"]`.
fn module_path(path: &str) -> Vec<String> {
    let rel = path.trim_start_matches("src/").trim_end_matches(".rs");
    let mut m: Vec<String> = rel.split('/').map(String::from).collect();
    if m.last().is_some_and(|s| s == "mod") {
        m.pop();
    }
    m
}

/// Every `crate::` path of the code (test items, comments and strings left out), and the
/// `super::` paths that climb out of the file's module, made absolute.
fn references(file: &Source) -> (Vec<Reference>, Vec<String>) {
    let (code, test_mods) = without_test_items(&strip(&file.text));
    let c: Vec<char> = code.chars().collect();
    let here = module_path(&file.path);
    let mut line_at = Vec::with_capacity(c.len() + 1);
    let mut line = 1;
    for ch in &c {
        line_at.push(line);
        if *ch == '\n' {
            line += 1;
        }
    }
    line_at.push(line);
    let reexports = reexport_spans(&c);
    let mut refs = Vec::new();
    let mut i = 0;
    while i < c.len() {
        let word_start = i == 0 || !(is_ident(c[i - 1]) || c[i - 1] == ':');
        let at = |j: usize, w: &str| {
            w.chars()
                .enumerate()
                .all(|(k, ch)| c.get(j + k) == Some(&ch))
        };
        let (prefix, skip) = if word_start && at(i, "crate::") {
            (Vec::new(), 7)
        } else if word_start && at(i, "super::") {
            let mut up = here.clone();
            let mut j = i;
            while at(j, "super::") {
                up.pop();
                j += 7;
            }
            (up, j - i)
        } else {
            i += 1;
            continue;
        };
        let mut paths = Vec::new();
        let end = parse_tail(&c, i + skip, &prefix, &mut paths);
        for (segments, start) in paths {
            refs.push(Reference {
                segments,
                line: line_at[start],
                reexport: reexports.iter().any(|(a, b)| (*a..*b).contains(&start)),
            });
        }
        i = end.max(i + 1);
    }
    (refs, test_mods)
}

/// The room a path names first (`io`, or `error` for `crate::Error`), if known.
fn room_of(first: &str) -> Option<&'static str> {
    ROOMS.iter().find(|r| **r == first).copied().or_else(|| {
        ROOT_ITEMS
            .iter()
            .find(|(n, _)| *n == first)
            .map(|(_, r)| *r)
    })
}

fn place(room: &str) -> usize {
    ROOMS
        .iter()
        .position(|r| *r == room)
        .expect("a room of ROOMS")
}

/// Every offence against the layering, as `file:line: why`; and the circles between the
/// files of one room (each sorted), for [`KNOWN_FILE_CIRCLES`].
fn check(files: &[Source]) -> (Vec<String>, Vec<Vec<String>>) {
    let mut bad = Vec::new();
    let modules: BTreeMap<Vec<String>, &str> = files
        .iter()
        .map(|f| (module_path(&f.path), f.path.as_str()))
        .collect();
    let mut skip: BTreeSet<Vec<String>> = BTreeSet::new();
    let mut parsed = Vec::new();
    for f in files {
        let (refs, test_mods) = references(f);
        for m in test_mods {
            let mut p = module_path(&f.path);
            p.push(m);
            skip.insert(p);
        }
        parsed.push((f, refs));
    }
    let mut edges: BTreeMap<&str, BTreeSet<&str>> = BTreeMap::new();
    for (f, refs) in &parsed {
        let here = module_path(&f.path);
        if skip.iter().any(|s| here.starts_with(s)) {
            continue; // a test-only module in a file of its own
        }
        let Some(room) = here.first().and_then(|r| room_of(r)) else {
            bad.push(format!(
                "{}: room `{}` is not in ROOMS (tests/layers.rs): place it",
                f.path, here[0]
            ));
            continue;
        };
        for r in refs {
            let Some(first) = r.segments.first() else {
                continue;
            };
            let Some(to) = room_of(first) else {
                bad.push(format!(
                    "{}:{}: `crate::{}` names no room of ROOMS (tests/layers.rs)",
                    f.path,
                    r.line,
                    r.segments.join("::")
                ));
                continue;
            };
            if place(to) > place(room) {
                bad.push(format!(
                    "{}:{}: `crate::{}` points up: `{room}` may not import `{to}`",
                    f.path,
                    r.line,
                    r.segments.join("::"),
                ));
            }
            if to != room || r.reexport || f.path.ends_with("mod.rs") || here.len() < 2 {
                continue;
            }
            // The file the path lands in: its longest prefix that is a module.
            let target = (1..=r.segments.len())
                .rev()
                .find_map(|n| modules.get(&r.segments[..n]).copied());
            if let Some(t) = target.filter(|t| *t != f.path && !t.ends_with("mod.rs")) {
                edges.entry(f.path.as_str()).or_default().insert(t);
            }
        }
    }
    (bad, circles(&edges))
}

/// The strongly connected sets of more than one file (Tarjan), each sorted.
fn circles(edges: &BTreeMap<&str, BTreeSet<&str>>) -> Vec<Vec<String>> {
    struct State<'a> {
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on: BTreeSet<&'a str>,
        out: Vec<Vec<String>>,
    }
    fn visit<'a>(v: &'a str, e: &BTreeMap<&'a str, BTreeSet<&'a str>>, s: &mut State<'a>) {
        let n = s.index.len();
        s.index.insert(v, n);
        s.low.insert(v, n);
        s.stack.push(v);
        s.on.insert(v);
        for &w in e.get(v).into_iter().flatten() {
            if !s.index.contains_key(w) {
                visit(w, e, s);
                let lw = s.low[w];
                let lv = s.low.get_mut(v).unwrap();
                *lv = (*lv).min(lw);
            } else if s.on.contains(w) {
                let iw = s.index[w];
                let lv = s.low.get_mut(v).unwrap();
                *lv = (*lv).min(iw);
            }
        }
        if s.low[v] == s.index[v] {
            let mut set = Vec::new();
            while let Some(w) = s.stack.pop() {
                s.on.remove(w);
                set.push(w.to_string());
                if w == v {
                    break;
                }
            }
            if set.len() > 1 {
                set.sort();
                s.out.push(set);
            }
        }
    }
    let mut s = State {
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on: BTreeSet::new(),
        out: Vec::new(),
    };
    for &v in edges.keys() {
        if !s.index.contains_key(v) {
            visit(v, edges, &mut s);
        }
    }
    s.out
}

/// Every `.rs` file under `dir`, as repository-relative paths.
fn collect(root: &Path, dir: &Path, out: &mut Vec<Source>) {
    let mut entries: Vec<_> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            collect(root, &p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            let rel = p
                .strip_prefix(root)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            out.push(Source {
                text: fs::read_to_string(&p).unwrap(),
                path: rel,
            });
        }
    }
}

/// The library's files: `src/**/*.rs` but `src/lib.rs` (the root) and `src/bin/`.
fn library_sources() -> Vec<Source> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    collect(root, &root.join("src"), &mut files);
    files.retain(|f| f.path != "src/lib.rs" && !f.path.starts_with("src/bin/"));
    files
}

#[test]
fn every_import_in_src_points_down_and_no_files_import_each_other_in_a_circle() {
    let files = library_sources();
    assert!(files.len() > 50, "read only {} files of src/", files.len());
    // Every room on disk is placed, and every placed room is on disk.
    let on_disk: BTreeSet<String> = files
        .iter()
        .map(|f| module_path(&f.path)[0].clone())
        .collect();
    let placed: BTreeSet<String> = ROOMS.iter().map(|r| r.to_string()).collect();
    let (mut bad, found) = check(&files);
    for r in placed.difference(&on_disk) {
        bad.push(format!("ROOMS names `{r}`, which src/ no longer holds"));
    }
    let known: Vec<Vec<String>> = KNOWN_FILE_CIRCLES
        .iter()
        .map(|c| {
            let mut v: Vec<String> = c.iter().map(|s| s.to_string()).collect();
            v.sort();
            v
        })
        .collect();
    for c in &found {
        if !known.contains(c) {
            bad.push(format!(
                "files import each other in a circle: {}",
                c.join(" <-> ")
            ));
        }
    }
    for c in &known {
        if !found.contains(c) {
            bad.push(format!(
                "KNOWN_FILE_CIRCLES lists {}, which is no longer a circle: remove it",
                c.join(" <-> ")
            ));
        }
    }
    assert!(
        bad.is_empty(),
        "the layering is broken (ROOMS, bottom to top: {}):\n{}",
        ROOMS.join(" < "),
        bad.join("\n")
    );
}

fn source(path: &str, text: &str) -> Source {
    Source {
        path: path.into(),
        text: text.into(),
    }
}

#[test]
fn an_upward_import_is_named_with_its_file_and_line() {
    let files = [
        source(
            "src/io/demos.rs",
            "use crate::{Error, demo::Demonstration};\n// crate::sweep in a comment\nfn f() -> String {\n    \"crate::map\".into()\n}\nuse crate::rollout::Trajectory;\n",
        ),
        source("src/rollout/mod.rs", "use crate::{io::{json, atomic}, model::Model};\n"),
        source("src/demo.rs", "pub struct Demonstration;\n"),
    ];
    let (bad, _) = check(&files);
    assert_eq!(bad.len(), 1, "{bad:?}");
    assert!(
        bad[0].starts_with("src/io/demos.rs:6: `crate::rollout::Trajectory` points up"),
        "{}",
        bad[0]
    );
}

#[test]
fn test_items_comments_and_group_imports_are_read_right() {
    let text = "use crate::{\n    task::Target,\n    sweep::{SweepResult, situation::Situation},\n};\n\
                #[cfg(test)]\nmod tests {\n    use crate::report::plot;\n    fn g(a: [u8; 2]) {}\n}\n\
                #[cfg(test)]\nuse crate::map::StyleMap;\n#[cfg(test)]\nmod more;\n\
                fn h<'a>(x: &'a str) -> char { let _ = r#\"crate::map\"#; '{' }\nfn k() { super::super::report::x(); }\n";
    let (refs, test_mods) = references(&source("src/measure/deep.rs", text));
    let got: Vec<(String, usize)> = refs
        .iter()
        .map(|r| (r.segments.join("::"), r.line))
        .collect();
    assert_eq!(
        got,
        [
            ("task::Target".to_string(), 2),
            ("sweep::SweepResult".to_string(), 3),
            ("sweep::situation::Situation".to_string(), 3),
            ("report::x".to_string(), 15),
        ]
    );
    assert_eq!(test_mods, ["more"]);
    // And a test-only module file is not checked.
    let files = [
        source("src/io/x.rs", "#[cfg(test)]\nmod tests;\n"),
        source("src/io/x/tests.rs", "use crate::report::plot;\n"),
    ];
    assert!(check(&files).0.is_empty());
}

#[test]
fn a_circle_between_files_of_one_room_is_found() {
    let files = [
        source("src/map/a.rs", "use super::b::B;\npub struct A;\n"),
        source("src/map/b.rs", "use crate::map::a::A;\npub struct B;\n"),
        source("src/map/mod.rs", "pub use a::A;\npub use b::B;\n"),
        source("src/map/c.rs", "use super::{A, B};\n"),
        // A façade re-exporting its helper is no circle.
        source(
            "src/map/d.rs",
            "pub use super::e::E;\npub(crate) fn join() {}\n",
        ),
        source("src/map/e.rs", "use super::d::join;\npub struct E;\n"),
    ];
    let (bad, found) = check(&files);
    assert!(bad.is_empty(), "{bad:?}");
    assert_eq!(
        found,
        [vec!["src/map/a.rs".to_string(), "src/map/b.rs".to_string()]]
    );
}
