//! SRDF `<disable_collisions link1="" link2="" reason=""/>`: link pairs never checked.
//!
//! Only `disable_collisions` elements are read (anywhere under the root); the other SRDF
//! elements (groups, states, end effectors) are ignored. A missing `link1`/`link2`, or a
//! link the URDF lacks, is an error naming the element's line and the link.
//!
//! **Discovery** ([`beside`]): an arm's SRDF is `<stem>.srdf` in the URDF's own folder
//! (`examples/arm7.urdf` -> `examples/arm7.srdf`, MoveIt's naming); the command-line tool
//! uses it when no `--srdf` is given and the execution checks are on, and says so on
//! stderr once. `--srdf FILE` always wins.

use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// The SRDF that sits beside `urdf` as `<stem>.srdf` (same folder, the URDF's file stem),
/// when that file exists; `None` otherwise (also for a path without a file stem).
pub fn beside(urdf: &Path) -> Option<PathBuf> {
    urdf.file_stem()?;
    let p = urdf.with_extension("srdf");
    (p != urdf && p.is_file()).then_some(p)
}

fn err(path: Option<&Path>, line: Option<u32>, message: impl Into<String>) -> Error {
    let loc = line.map(|l| format!("line {l}"));
    match path {
        Some(p) => Error::parse(p, loc, message),
        None => Error::invalid(
            format!("SRDF{}", loc.map(|l| format!(" ({l})")).unwrap_or_default()),
            message,
        ),
    }
}

/// The `(link1, link2)` pairs of the SRDF's `<disable_collisions>` elements; every name must
/// be one of `links` (the URDF's).
pub fn disabled_pairs(
    srdf: &str,
    path: Option<&Path>,
    links: &[&str],
) -> Result<Vec<(String, String)>> {
    let doc = roxmltree::Document::parse(srdf)
        .map_err(|e| err(path, None, format!("not valid XML: {e}")))?;
    let mut out = Vec::new();
    for node in doc
        .descendants()
        .filter(|n| n.has_tag_name("disable_collisions"))
    {
        let line = doc.text_pos_at(node.range().start).row;
        let mut pair = [String::new(), String::new()];
        for (k, attr) in ["link1", "link2"].iter().enumerate() {
            let name = node.attribute(*attr).ok_or_else(|| {
                err(
                    path,
                    Some(line),
                    format!("<disable_collisions> has no `{attr}` attribute"),
                )
            })?;
            if !links.contains(&name) {
                return Err(err(
                    path,
                    Some(line),
                    format!(
                        "<disable_collisions {attr}=\"{name}\">: the URDF has no link `{name}` (links: {})",
                        links.join(", ")
                    ),
                ));
            }
            pair[k] = name.to_string();
        }
        let [a, b] = pair;
        out.push((a, b));
    }
    Ok(out)
}
