//! Joining the parts of a sharded build (`sdmp-sweep map --shard K/N`, one process per
//! part, e.g. a Slurm array or a Kubernetes indexed Job) into one map.
//!
//! Part `K` of `N` holds the balls `i` with `i % N == K` ([`super::Shard::owns`]). The
//! parts must agree on everything but their balls (model, arm, situation, build
//! settings, interpolant) and be the `N` distinct parts of one build; the merged map
//! holds every ball by increasing index and no `shard` key, the same file one process
//! writes (a ball's answer depends only on its index, [`super::build`](mod@super::build)).
//!
//! Growth past the box ([`super::grow`], `build.grow`) depends on the hits of every part
//! (the ring next to the box grows from the box's hit balls near its faces, whichever
//! part swept them), so parts do not grow: the merge grows the merged map
//! ([`super::build::grow_file`], all cores) and gives the grown balls one process gives.

use super::file::MapFile;
use crate::{Error, Result};

/// The balls of the build that `map` lacks: the indices `i < build.points` it holds no
/// ball for (each part holds the `i` with `i % N == K`, so a part cut short, or a file
/// edited, lacks some). Empty for a complete map.
pub fn missing_balls(map: &MapFile) -> Vec<u32> {
    let mut have = vec![false; map.build.points as usize];
    for b in &map.balls {
        if let Some(h) = have.get_mut(b.index as usize) {
            *h = true;
        }
    }
    (0..map.build.points)
        .filter(|&i| !have[i as usize] && map.shard.is_none_or(|s| s.owns(i)))
        .collect()
}

/// Merges the parts of one sharded build (any order), then grows the merged map past its
/// box when the build asks for it (`progress(done, total)` over the grown balls, as in
/// [`super::grow::grow`]; not called without growth). A part that lacks some of its
/// balls ([`missing_balls`]) is an error naming it and how many it lacks, unless
/// `allow_incomplete` (the merged map then lacks them too: [`missing_balls`] says which).
pub fn merge(
    parts: Vec<MapFile>,
    allow_incomplete: bool,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<MapFile> {
    let Some(first) = parts.first() else {
        return Err(Error::invalid("map merge", "no parts given"));
    };
    let count =
        match first.shard {
            Some(s) => s.count,
            None => return Err(Error::invalid(
                "map merge",
                "part 1 is a whole map (no shard key); merge the files written with --shard K/N",
            )),
        };
    if parts.len() != count as usize {
        return Err(Error::invalid(
            "map merge",
            format!(
                "the build has {count} shards but {} parts were given",
                parts.len()
            ),
        ));
    }
    let mut seen = vec![false; count as usize];
    for (p, part) in parts.iter().enumerate() {
        let Some(s) = part.shard else {
            return Err(Error::invalid(
                "map merge",
                format!("part {} is a whole map (no shard key)", p + 1),
            ));
        };
        if s.count != count {
            return Err(Error::invalid(
                "map merge",
                format!(
                    "part {} is shard {}/{}, part 1 of a {count}-shard build",
                    p + 1,
                    s.index,
                    s.count
                ),
            ));
        }
        if std::mem::replace(&mut seen[s.index as usize], true) {
            return Err(Error::invalid(
                "map merge",
                format!("shard {}/{count} is given twice", s.index),
            ));
        }
        if !part.grown.is_empty() {
            return Err(Error::invalid(
                "map merge",
                format!("part {} holds grown balls (parts do not grow)", p + 1),
            ));
        }
        let same = part.model == first.model
            && part.arm == first.arm
            && part.situation == first.situation
            && part.build == first.build
            && part.interpolant == first.interpolant;
        if !same {
            return Err(Error::invalid(
                "map merge",
                format!(
                    "part {} was built with another model, arm, situation or build settings than part 1",
                    p + 1
                ),
            ));
        }
    }
    if !allow_incomplete {
        let short: Vec<String> = parts
            .iter()
            .enumerate()
            .filter_map(|(p, part)| {
                let lacks = missing_balls(part).len();
                let s = part.shard?;
                (lacks > 0).then(|| {
                    format!(
                        "part {} (shard {}/{count}) lacks {lacks} of its {} balls",
                        p + 1,
                        s.index,
                        lacks + part.balls.len()
                    )
                })
            })
            .collect();
        if !short.is_empty() {
            return Err(Error::invalid(
                "map merge",
                format!(
                    "the merged map would be incomplete: {}; rebuild those shards, or pass \
                     --allow-incomplete to merge what there is",
                    short.join(", ")
                ),
            ));
        }
    }
    let mut merged = first.clone();
    merged.shard = None;
    merged.balls = parts.into_iter().flat_map(|p| p.balls).collect();
    merged.balls.sort_by_key(|b| b.index);
    super::build::grow_file(&mut merged, progress)?;
    Ok(merged)
}
