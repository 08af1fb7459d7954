//! The best styles that `sdmp-sweep --backend cpu` finds on the three example targets,
//! pinned to 1e-9 with the values measured before the v0.2 restructuring (issue 8), with
//! their exit codes. A refactor that changes any search arithmetic fails here; a change
//! that alters outputs on purpose regenerates these values and says so in its commit.

use crate::common;

use serde_json::Value;

/// Runs the default sweep on `target` (CPU backend) and returns (exit code, best styles).
fn best_styles(target: &str) -> (i32, Vec<Vec<f64>>) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("result.json");
    let status = common::bin()
        .current_dir(common::root())
        .args(["--target", target, "--backend", "cpu", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let text = std::fs::read_to_string(&out).unwrap_or_else(|e| {
        panic!(
            "{target}: no result ({e}); stderr: {}",
            String::from_utf8_lossy(&status.stderr)
        )
    });
    let json: Value = serde_json::from_str(&text).unwrap();
    let results = match json {
        Value::Array(a) => a,
        one => vec![one],
    };
    let styles = results
        .iter()
        .map(|r| {
            r["best"]["style"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect()
        })
        .collect();
    (status.status.code().unwrap(), styles)
}

fn check(target: &str, code: i32, expected: &[&[f64]]) {
    let (got_code, got) = best_styles(target);
    assert_eq!(got_code, code, "{target}: exit code");
    assert_eq!(got.len(), expected.len(), "{target}: number of results");
    for (k, (g, e)) in got.iter().zip(expected).enumerate() {
        assert_eq!(g.len(), e.len(), "{target} result {k}: style length");
        for (j, (a, b)) in g.iter().zip(e.iter()).enumerate() {
            assert!(
                (a - b).abs() <= 1e-9,
                "{target} result {k} s_{j}: got {a:.15}, pinned {b:.15}"
            );
        }
    }
}

#[test]
fn ball_best_style_is_pinned() {
    check("examples/ball.json", BALL_CODE, BALL);
}

#[test]
fn obstacle_best_style_is_pinned() {
    check("examples/obstacle.json", OBSTACLE_CODE, OBSTACLE);
}

#[test]
fn many_targets_best_styles_are_pinned() {
    check("examples/targets.json", TARGETS_CODE, TARGETS);
}

// Measured with `sdmp-sweep --target examples/<name>.json --backend cpu`.
//
// History (each change on purpose, regenerated here):
// * v0.1 (adaea04): ball [0.25481919997675817, 0.26013959587140556, 0.26877567276824393],
//   obstacle [0.2581142783164978, 0.006609192118048668], targets.json ball
//   [0.25715944170951843, 0.13081711530685425, -0.13364717364311218]; unchanged by the
//   restructuring (issue 8).
// * most-natural-hit rule (issue 9 item 3, e854453): the ball polish returns the most
//   natural style with miss <= 0.9 radius; ball [0.25491289088064273, 0.2545031715957369,
//   0.21488866818089836].
// * acceleration form (issue 9 item 2, 90d6fe8): the built-in sets start at rest, so they
//   are learned in the acceleration form with the start term; a different basis, hence
//   different styles for every target.
// * adaptive, warm-started cover (issue 10 item 4): the cover scores the demos' own
//   styles and grows from 4096 samples by doubling until its best cost stops improving
//   (ball.json stops at 4096 + 15, the targets.json ball at 32768 + 15), so the refine
//   and polish start from other modes: ball [0.2530943623188998, -0.24205126679093494,
//   0.22949808202592015] (naturalness 1.2401, now 1.2344), targets.json ball
//   [0.26119076228275845, -0.09310916567487015, -0.05359495185638662]; the obstacle is
//   unchanged. Exit codes unchanged (below).
// * most-natural-hit SQP on the miss cone (issue 10, 2026-12-18): the miss is linearised
//   as the cone |P (e + G d)| <= r with the direction of travel projected out, and the
//   search aims at 0.895 r once converged at 0.85 r, so it converges in a few steps to a
//   slightly more natural point of the same mode: ball [0.25322240332977236,
//   -0.24407177328347746, 0.22674911985931184] (naturalness 1.2344, now 1.2307),
//   targets.json ball [0.26108874126479975, -0.09413408961069084, -0.05028442176666832];
//   the obstacle and the exit codes are unchanged.
// * the smoothness rule (issue 23 section 5, branch smooth): the swing demos' jerk is
//   smooth, so the model is learned on 100 kernels (GPR length kept in time) with the
//   forcing's onset gated (they start at rest); the styles (the SVD of the targets) are
//   the same, the fitted basis a little different, so the found points move by <= 1e-5:
//   ball [0.2533626262495788, -0.246138429212939, 0.22378516589110964] ->
//   [0.2533628535792701, -0.24613432119580905, 0.22377724795505596] (naturalness 1.2307
//   both), targets.json ball [0.26105406901483613, -0.09362751094526955,
//   -0.04942749929109439] -> [0.2610540494807167, -0.09362039343365575,
//   -0.04942916259993047]; the obstacle (reach set, also 100 kernels and gated) and the
//   exit codes are unchanged.
const BALL_CODE: i32 = 0;
const BALL: &[&[f64]] = &[&[
    0.2533628535792701,
    -0.24613432119580905,
    0.22377724795505596,
]];
const OBSTACLE_CODE: i32 = 0;
const OBSTACLE: &[&[f64]] = &[&[0.2581808567047119, 0.0030507470946758986]];
const TARGETS_CODE: i32 = 0;
const TARGETS: &[&[f64]] = &[
    &[
        0.2610540494807167,
        -0.09362039343365575,
        -0.04942916259993047,
    ],
    &[0.2581808567047119, 0.0030507470946758986],
];
