//! Stage 2, refine: cross-entropy rounds ([`super::cem`]) around the cover's distinct
//! modes, all modes' draws scored in one engine batch per round.
//!
//! Each mode `m` keeps a diagonal Gaussian `N(mu_m, diag sigma_m^2)` and is updated from
//! its elite draws (`mu_m <- (1 - a) mu_m + a mean(elite_m)`, likewise `sigma_m`, floored);
//! see [`super::cem`] for the update. A returned mode is tagged `refine` when its style is
//! not one of the cover's (so the report names the stage that found it).

use std::time::Instant;

use super::cem::{self, Candidate, CemOptions};
use super::region::Region;
use super::report::StageReport;
use super::rng::Rng;
use super::scorer::{Progress, Scorer};
use super::SweepConfig;
use crate::Result;

/// Modes after the refine stage: the candidates, whether each came from refine (not
/// from the cover), and the stage's report.
pub struct Refinement {
    /// The modes, best first.
    pub modes: Vec<Candidate>,
    /// Per mode: found by refine (`true`) or kept from the cover.
    pub from_refine: Vec<bool>,
    /// The stage's report.
    pub report: StageReport,
}

/// Runs `rounds` cross-entropy rounds from `modes` (none: the modes are returned as they
/// are). `rng` continues into the polish stage.
pub fn refine(
    run: &mut Scorer<'_>,
    modes: Vec<Candidate>,
    region: &Region,
    cfg: &SweepConfig,
    rounds: usize,
    rng: &mut Rng,
    progress: &mut dyn FnMut(Progress<'_>),
) -> Result<Refinement> {
    let t = Instant::now();
    let mut rollouts = 0;
    let mut from_refine = vec![false; modes.len()];
    let mut modes = modes;
    if rounds > 0 {
        let opts = CemOptions {
            rounds,
            ..cfg.cem.clone()
        };
        let total = rounds * modes.len() * opts.per_mode;
        let mut done = 0;
        let refined = cem::refine(&modes, region, &opts, rng, |batch| {
            let sc = run.score(batch, "refine", done, total, progress)?;
            done += sc.len();
            Ok(run.costs(batch, &sc))
        })?;
        rollouts = refined.evaluations;
        from_refine = refined
            .modes
            .iter()
            .map(|m| !modes.iter().any(|c| c.style == m.style))
            .collect();
        modes = refined.modes;
    }
    let report = StageReport {
        name: "refine".into(),
        rollouts,
        seconds: t.elapsed().as_secs_f64(),
        best_cost: modes[0].cost,
    };
    Ok(Refinement {
        modes,
        from_refine,
        report,
    })
}
