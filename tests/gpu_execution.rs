//! The execution measures inside the engines (`sdmp::engine::execution`): the CPU f32
//! lanes against the f64 reference of `sdmp::measure::limits` and the collision model on
//! the same rollouts (rates within a stated relative bound, distances within 1e-5 m, the
//! same pair / link), the task score bit for bit the plain `score`'s, the verdict against
//! the limits, and the errors (paper form, no execution); and the shader
//! (`shaders/execute.wgsl`) against the CPU lanes, bit for bit on every field (the GPU
//! test is `#[ignore = "needs a Vulkan adapter"]` like tests/gpu.rs': CI runs it with
//! `--include-ignored`, and there a missing adapter fails it).

use std::sync::Arc;

use sdmp::arm::collision::{Aabb, CollisionModel};
use sdmp::arm::{Arm, Execution};
use sdmp::dmp::DmpForm;
use sdmp::engine::cpu::CpuEngine;
use sdmp::engine::gpu::chunk::ChunkConfig;
use sdmp::engine::gpu::GpuConfig;
use sdmp::engine::workload::{self, WorkloadKind};
use sdmp::engine::{Batch, Engine, ExecTables, Executed, Objective, Problem, RolloutSetup};
use sdmp::model::Model;
use sdmp::rollout::{rollout, RolloutSpec, StyleSchedule, Trajectory};
use sdmp::task::{Obstacle, Target};

use crate::common::{require_gpu, root};

/// arm4 with its SRDF's collision model and the URDF's velocity limits, plus
/// acceleration and jerk limits (so every kind of limit is judged).
fn arm4() -> (Arm, Arc<CollisionModel>) {
    let mut arm = Arm::from_urdf_file(root().join("examples/arm4.urdf"), None, None).expect("arm4");
    let path = root().join("examples/arm4.srdf");
    let srdf = std::fs::read_to_string(&path).unwrap();
    let cm = Arc::new(
        CollisionModel::from_arm(&arm)
            .unwrap()
            .with_srdf(&srdf, Some(&path))
            .unwrap(),
    );
    let mut e = Execution::from_urdf(&arm);
    for j in &mut e.joints {
        j.acceleration = Some(40.0);
        j.jerk = Some(2000.0);
    }
    e.distances = Some(cm.clone());
    e.margin = 0.01;
    arm.set_execution(e).unwrap();
    (arm, cm)
}

fn model() -> Model {
    let m = workload::synthetic_model();
    assert_eq!(m.constants.form, DmpForm::Acceleration);
    m
}

const STEPS: usize = 200;

fn problem(model: &Model, arm: &Arm, kind: WorkloadKind) -> (Problem, Option<Target>) {
    let p = workload::problem(model, arm, kind, STEPS).unwrap();
    let target = workload::target(model, arm, kind);
    let p = p.with_execution(arm, target.as_ref()).unwrap();
    (p, target)
}

fn f64_rollout(model: &Model, s: &RolloutSetup, style: &[f32]) -> Trajectory {
    rollout(
        model,
        &RolloutSpec {
            style: StyleSchedule::Constant(style.iter().map(|&v| v as f64).collect()),
            y0: s.y0.clone(),
            v0: s.v0.clone(),
            goal: s.goal.clone(),
            tau: s.tau,
            dt: s.dt,
            duration: s.dt * s.steps as f64,
        },
    )
    .unwrap()
}

/// Relative bound of an f32 rate peak against f64: the f32 and f64 rollouts themselves
/// differ by f32 round-off accumulated over the steps (relative ~1e-6 of the state), and
/// the jerk divides a difference of accelerations by dt, which multiplies the
/// acceleration's round-off by `|a| / (dt |jerk|)`; 1e-3 of the peak covers both with a
/// margin (the measured worst is printed).
const RATE_REL: f64 = 1e-3;
/// Distances: f32 body frames and closed forms within 1e-5 m of f64 (issue 23).
const DIST_TOL: f64 = 1e-5;

/// Compares the CPU lanes' observations of `styles` with the f64 reference; returns the
/// worst relative rate error and distance error seen.
fn compare_with_f64(
    model: &Model,
    arm: &Arm,
    cm: &CollisionModel,
    p: &Problem,
    target: Option<&Target>,
    styles: &[f32],
    got: &[Executed],
) -> (f64, f64) {
    let exec = arm.execution().unwrap();
    let (mut worst_rate, mut worst_dist) = (0.0f64, 0.0f64);
    for (i, x) in got.iter().enumerate() {
        let s = &styles[i * 4..(i + 1) * 4];
        let tr = f64_rollout(model, p.setup(), s);
        let table = sdmp::measure::limits::table(arm, exec, &tr);
        for (d, row) in table.joints.iter().enumerate() {
            let pairs = [
                (row.velocity.peak, x.exec.velocity[d]),
                (row.acceleration.peak, x.exec.acceleration[d]),
                (row.jerk.peak, x.exec.jerk[d]),
            ];
            for (k, (want, have)) in pairs.into_iter().enumerate() {
                let rel = (have as f64 - want).abs() / want.abs().max(1e-6);
                worst_rate = worst_rate.max(rel);
                assert!(
                    rel <= RATE_REL,
                    "rollout {i} joint {d} rate {k}: f32 {have} vs f64 {want} (rel {rel:e})"
                );
            }
        }
        let want = cm
            .motion_self_distance(arm, &tr.t, &tr.positions)
            .unwrap()
            .unwrap();
        let err = (x.exec.self_distance as f64 - want.pair.distance).abs();
        worst_dist = worst_dist.max(err);
        assert!(err <= DIST_TOL, "rollout {i}: self-distance {err:e} m off");
        let (a, b) = p.execution().unwrap().pairs[x.exec.self_pair as usize];
        assert_eq!(
            (a as usize, b as usize),
            (want.pair.a, want.pair.b),
            "rollout {i}"
        );
        if let Some(Target::Obstacle(o)) = target {
            let bx = Aabb::new(
                [o.footprint_min[0], o.footprint_min[1], o.floor],
                [o.footprint_max[0], o.footprint_max[1], o.height],
            )
            .unwrap();
            let want = cm
                .motion_box_distance(arm, &tr.t, &tr.positions, &bx)
                .unwrap()
                .unwrap();
            let err = (x.exec.clearance as f64 - want.link.distance).abs();
            worst_dist = worst_dist.max(err);
            assert!(err <= DIST_TOL, "rollout {i}: clearance {err:e} m off");
            assert_eq!(
                x.exec.clearance_link as usize, want.link.link,
                "rollout {i}"
            );
        } else {
            assert!(x.exec.clearance.is_infinite());
        }
    }
    (worst_rate, worst_dist)
}

#[test]
fn cpu_lanes_match_f64_measures_and_keep_the_score() {
    let model = model();
    let (arm, cm) = arm4();
    let styles = workload::styles(40, 4, 1.0);
    for kind in [
        WorkloadKind::Ball,
        WorkloadKind::Obstacle,
        WorkloadKind::Strike,
    ] {
        let (p, target) = problem(&model, &arm, kind);
        let mut cpu = CpuEngine::new();
        let got = cpu.score_executed(&p, &Batch::new(&styles)).unwrap();
        let plain = cpu.score(&p, &Batch::new(&styles)).unwrap();
        for (x, s) in got.iter().zip(&plain) {
            assert_eq!(
                bytemuck::bytes_of(&x.score),
                bytemuck::bytes_of(s),
                "{kind:?}"
            );
        }
        let (r, d) = compare_with_f64(&model, &arm, &cm, &p, target.as_ref(), &styles, &got);
        eprintln!("{kind:?}: worst rate rel {r:.2e}, worst distance {d:.2e} m");
    }
}

#[test]
fn per_rollout_tau_and_goals_match_separate_problems() {
    let model = model();
    let (arm, _) = arm4();
    let (p, _) = problem(&model, &arm, WorkloadKind::Ball);
    let styles = workload::styles(20, 4, 1.0);
    let tau0 = p.setup().tau as f32;
    let taus: Vec<f32> = (0..20)
        .map(|i| tau0 * if i % 2 == 0 { 1.0 } else { 1.25 })
        .collect();
    let mut cpu = CpuEngine::new();
    let batch = Batch {
        styles: &styles,
        goals: None,
        taus: Some(&taus),
    };
    let got = cpu.score_executed(&p, &batch).unwrap();
    for (i, x) in got.iter().enumerate() {
        let mut setup = p.setup().clone();
        setup.tau = taus[i] as f64;
        let one = Problem::new(&model, Some(&arm), p.objective().clone(), setup)
            .unwrap()
            .with_execution(&arm, None)
            .unwrap();
        let s = &styles[i * 4..(i + 1) * 4];
        let want = cpu.score_executed(&one, &Batch::new(s)).unwrap()[0];
        assert_eq!(
            bytemuck::bytes_of(&x.exec),
            bytemuck::bytes_of(&want.exec),
            "{i}"
        );
    }
}

#[test]
fn judgement_names_feasibility_and_the_worst_ratio() {
    let model = model();
    let (arm, _) = arm4();
    let (p, _) = problem(&model, &arm, WorkloadKind::Ball);
    let styles = workload::styles(64, 4, 1.0);
    let got = CpuEngine::new()
        .score_executed(&p, &Batch::new(&styles))
        .unwrap();
    // acceleration limits at the median observed peak of each joint: some rollouts are
    // over them, some are not
    let mut t = p.execution().unwrap().clone();
    for d in 0..4 {
        let mut a: Vec<f32> = got.iter().map(|x| x.exec.acceleration[d]).collect();
        a.sort_by(f32::total_cmp);
        t.limits[d][1] = Some(a[a.len() / 2] as f64);
    }
    let (mut feasible, mut not) = (0, 0);
    for x in &got {
        let j = t.judge(&x.score, &x.exec);
        // the worst ratio recomputed here from the limits and the margin
        let mut worst = 0.0f64;
        for (d, l) in t.limits.iter().enumerate() {
            let peaks = [x.exec.velocity[d], x.exec.acceleration[d], x.exec.jerk[d]];
            for (pk, l) in peaks.iter().zip(l) {
                worst = worst.max(*pk as f64 / l.unwrap_or(f64::INFINITY));
            }
        }
        worst = worst.max(1.0 + (t.margin - x.exec.self_distance as f64) / 0.01);
        if x.score.limit_margin < 0.0 {
            worst = worst.max(1.0 - x.score.limit_margin as f64 / 0.01);
        }
        assert_eq!(j.worst_ratio, worst);
        let over = (0..4).any(|d| {
            let l = &t.limits[d];
            [x.exec.velocity[d], x.exec.acceleration[d], x.exec.jerk[d]]
                .iter()
                .zip(l)
                .any(|(pk, l)| l.is_some_and(|l| *pk as f64 > l))
        }) || (x.exec.self_distance as f64) < t.margin;
        assert_eq!(j.feasible, !over);
        if j.feasible {
            feasible += 1;
        } else {
            not += 1;
        }
    }
    eprintln!("{feasible} feasible, {not} not");
    assert!(
        feasible > 0 && not > 0,
        "both verdicts occur: {feasible}/{not}"
    );
}

#[test]
fn execution_errors() {
    let (arm, _) = arm4();
    let mut paper = model();
    paper.constants.form = DmpForm::Paper;
    let p = workload::problem(&paper, &arm, WorkloadKind::Ball, 50).unwrap();
    let e = p.with_execution(&arm, None).unwrap_err().to_string();
    assert!(e.contains("acceleration form"), "{e}");
    let bare = Arm::from_urdf_file(root().join("examples/arm4.urdf"), None, None).unwrap();
    let p = workload::problem(&model(), &bare, WorkloadKind::Ball, 50).unwrap();
    assert!(p.clone().with_execution(&bare, None).is_err());
    let e = CpuEngine::new()
        .score_executed(&p, &Batch::new(&[0.0; 4]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no execution"), "{e}");
    assert!(matches!(p.objective(), Objective::Ball(_)));
}

/// The first field where two observations differ, or `None` when they are equal bit for
/// bit (every byte of the score and of the execution record).
fn first_difference(a: &Executed, b: &Executed) -> Option<String> {
    let (x, y) = (&a.exec, &b.exec);
    let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
    let fields = [
        (
            "score",
            bytemuck::bytes_of(&a.score) == bytemuck::bytes_of(&b.score),
        ),
        ("velocity", bits(&x.velocity) == bits(&y.velocity)),
        (
            "acceleration",
            bits(&x.acceleration) == bits(&y.acceleration),
        ),
        ("jerk", bits(&x.jerk) == bits(&y.jerk)),
        (
            "self_distance",
            x.self_distance.to_bits() == y.self_distance.to_bits(),
        ),
        ("self_pair", x.self_pair == y.self_pair),
        ("self_step", x.self_step == y.self_step),
        ("clearance", x.clearance.to_bits() == y.clearance.to_bits()),
        ("clearance_link", x.clearance_link == y.clearance_link),
        ("clearance_step", x.clearance_step == y.clearance_step),
        ("pad", x.pad == y.pad),
    ];
    let bad: Vec<&str> = fields.iter().filter(|f| !f.1).map(|f| f.0).collect();
    (!bad.is_empty()).then(|| format!("{bad:?}: cpu {a:?} vs gpu {b:?}"))
}

fn assert_bitwise(cpu: &[Executed], gpu: &[Executed], what: &str) {
    assert_eq!(cpu.len(), gpu.len(), "{what}");
    for (i, (a, b)) in cpu.iter().zip(gpu).enumerate() {
        if let Some(d) = first_difference(a, b) {
            panic!("{what}: rollout {i} differs in {d}");
        }
    }
}

#[test]
#[ignore = "needs a Vulkan adapter"]
fn gpu_execution_equals_cpu_lanes_bitwise() {
    let model = model();
    let (arm, _) = arm4();
    let styles = workload::styles(32, 4, 1.0);
    let mut cpu = CpuEngine::new();
    let mut gpu = require_gpu(GpuConfig::default());
    // tiny chunks: chunk boundaries change nothing
    let mut tiny = require_gpu(GpuConfig {
        chunk: ChunkConfig {
            max_chunk_rollouts: Some(5),
            ..Default::default()
        },
        ..Default::default()
    });
    for kind in [
        WorkloadKind::Ball,
        WorkloadKind::Obstacle,
        WorkloadKind::Strike,
    ] {
        let (p, target) = problem(&model, &arm, kind);
        let batch = Batch::new(&styles);
        let want = cpu.score_executed(&p, &batch).unwrap();
        let got = gpu.score_executed(&p, &batch).unwrap();
        assert_bitwise(&want, &got, &format!("{kind:?}"));
        let small = tiny.score_executed(&p, &batch).unwrap();
        assert_bitwise(&want, &small, &format!("{kind:?}, chunks of 5"));
        // the execution kernel's scores are the plain kernel's, bit for bit
        let plain = gpu.score(&p, &batch).unwrap();
        for (i, (x, s)) in got.iter().zip(&plain).enumerate() {
            assert_eq!(
                bytemuck::bytes_of(&x.score),
                bytemuck::bytes_of(s),
                "{kind:?} rollout {i}"
            );
        }
        // every measure was observed (not left at its sentinel)
        for (i, x) in got.iter().enumerate() {
            assert!(x.exec.self_distance.is_finite(), "{kind:?} rollout {i}");
            assert!(x.exec.jerk[..4].iter().any(|&j| j > 0.0), "{kind:?} {i}");
            let boxed = matches!(target, Some(Target::Obstacle(_)));
            assert_eq!(x.exec.clearance.is_finite(), boxed, "{kind:?} rollout {i}");
        }
        eprintln!(
            "{kind:?}: {} rollouts bitwise equal; self-distance {:.4}..{:.4} m",
            got.len(),
            got.iter()
                .map(|x| x.exec.self_distance)
                .fold(f32::INFINITY, f32::min),
            got.iter()
                .map(|x| x.exec.self_distance)
                .fold(f32::NEG_INFINITY, f32::max),
        );
    }
    // per-rollout tau and goals: tau groups and gathered chunks
    let (p, _) = problem(&model, &arm, WorkloadKind::Ball);
    let tau0 = p.setup().tau as f32;
    let taus: Vec<f32> = (0..32).map(|i| tau0 * [1.0, 1.25, 0.8][i % 3]).collect();
    let goals: Vec<f32> = (0..32)
        .flat_map(|i| p.goal().iter().map(move |g| g + 0.01 * (i % 4) as f32))
        .collect();
    let batch = Batch {
        styles: &styles,
        goals: Some(&goals),
        taus: Some(&taus),
    };
    let want = cpu.score_executed(&p, &batch).unwrap();
    assert_bitwise(
        &want,
        &gpu.score_executed(&p, &batch).unwrap(),
        "tau groups",
    );
    assert_bitwise(
        &want,
        &tiny.score_executed(&p, &batch).unwrap(),
        "tau groups, chunks of 5",
    );
    // the same errors as the CPU engine's
    let bare = Arm::from_urdf_file(root().join("examples/arm4.urdf"), None, None).unwrap();
    let p = workload::problem(&model, &bare, WorkloadKind::Ball, 50).unwrap();
    let e = gpu
        .score_executed(&p, &Batch::new(&[0.0; 4]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no execution"), "{e}");
}

/// Every branch of the closed forms in the shader: arm4 with the torso (`shoulder`) and
/// the `forearm` as cuRobo spheres (sphere-sphere, sphere-capsule both ways,
/// capsule-capsule), boxes that the arm crosses and one that holds it whole (the
/// segment-box breakpoints, the inside depth of a capsule and of a sphere), larger
/// styles; GPU = CPU f32 bit for bit on every field.
#[test]
#[ignore = "needs a Vulkan adapter"]
fn gpu_execution_bitwise_on_spheres_and_crossing_boxes() {
    let model = model();
    let (mut arm, _) = arm4();
    let spheres = "collision_spheres:\n  shoulder:\n    - {center: [0.0, 0.1, -0.1], radius: 0.09}\n    - {center: [0.0, 0.3, -0.4], radius: 0.1}\n  forearm:\n    - {center: [0.0, 0.0, 0.0], radius: 0.04}\n    - {center: [0.0, 0.0, -0.13], radius: 0.035}\n    - {center: [0.0, 0.0, -0.26], radius: 0.035}\n";
    let path = root().join("examples/arm4.srdf");
    let srdf = std::fs::read_to_string(&path).unwrap();
    let cm = CollisionModel::from_arm(&arm)
        .unwrap()
        .with_spheres(&arm, spheres, None)
        .unwrap()
        .with_srdf(&srdf, Some(&path))
        .unwrap();
    let mut e = arm.execution().unwrap().clone();
    e.distances = Some(Arc::new(cm));
    arm.set_execution(e).unwrap();
    let styles = workload::styles(32, 4, 2.0);
    let boxes = [
        ([-0.3, -0.3], [0.3, 0.3], -0.5, 0.3),
        ([0.0, -3.0], [3.0, 3.0], -0.4, 3.0),
        ([-3.0, -3.0], [3.0, 3.0], -3.0, 3.0),
    ];
    let mut cpu = CpuEngine::new();
    let mut gpu = require_gpu(GpuConfig::default());
    let (mut kinds, mut inside, mut isolated_runs) = (std::collections::BTreeSet::new(), 0, 0);
    for (lo, hi, floor, height) in boxes {
        let target = Target::Obstacle(Obstacle {
            height,
            floor,
            footprint_min: lo,
            footprint_max: hi,
            margin: 0.0,
        });
        let p = workload::problem(&model, &arm, WorkloadKind::Ball, STEPS)
            .unwrap()
            .with_execution(&arm, Some(&target))
            .unwrap();
        let t = p.execution().unwrap();
        for &(a, b) in &t.pairs {
            let kind = |l: u32| t.shapes[t.ranges[l as usize].0 as usize].kind;
            kinds.insert((kind(a), kind(b)));
        }
        let batch = Batch::new(&styles);
        let want = cpu.score_executed(&p, &batch).unwrap();
        let got = gpu.score_executed(&p, &batch).unwrap();
        assert_bitwise(&want, &got, &format!("box {lo:?}..{hi:?}"));
        inside += got.iter().filter(|x| x.exec.clearance < 0.0).count();
        if height < 1.0 {
            // the minimum hides every other pair and link: each one alone, bit for bit
            for one in isolated(t) {
                let q = p.clone().with_exec_tables(one.clone()).unwrap();
                let want = cpu.score_executed(&q, &batch).unwrap();
                let got = gpu.score_executed(&q, &batch).unwrap();
                assert_bitwise(&want, &got, &format!("pairs {:?}", one.pairs));
                isolated_runs += 1;
            }
        }
        eprintln!(
            "box {lo:?}..{hi:?} z {floor}..{height}: clearance {:.4}..{:.4} m, \
             self-distance {:.4}..{:.4} m",
            got.iter()
                .map(|x| x.exec.clearance)
                .fold(f32::INFINITY, f32::min),
            got.iter()
                .map(|x| x.exec.clearance)
                .fold(f32::NEG_INFINITY, f32::max),
            got.iter()
                .map(|x| x.exec.self_distance)
                .fold(f32::INFINITY, f32::min),
            got.iter()
                .map(|x| x.exec.self_distance)
                .fold(f32::NEG_INFINITY, f32::max),
        );
    }
    eprintln!(
        "pair kinds (0 sphere, 1 capsule): {kinds:?}; {inside} rollouts inside a box; \
         {isolated_runs} single pair / single link runs"
    );
    assert!(kinds.contains(&(0, 0)) || kinds.len() >= 3, "{kinds:?}");
    assert!(inside > 0, "no rollout enters a box");
}

/// The tables with one checked pair and no box, then one moving link against the box
/// and no pair (the other links' shape ranges emptied).
fn isolated(t: &ExecTables) -> Vec<ExecTables> {
    let mut out = Vec::new();
    for &pair in &t.pairs {
        out.push(ExecTables {
            pairs: vec![pair],
            obstacle: None,
            ..t.clone()
        });
    }
    for (l, r) in t.ranges.iter().enumerate() {
        if r.2 == 0 || r.0 == r.1 {
            continue;
        }
        let ranges = t
            .ranges
            .iter()
            .enumerate()
            .map(|(i, &(s0, s1, b))| if i == l { (s0, s1, b) } else { (s0, s0, b) })
            .collect();
        out.push(ExecTables {
            pairs: Vec::new(),
            ranges,
            ..t.clone()
        });
    }
    out
}
