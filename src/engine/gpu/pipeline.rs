//! The compute pipeline of `shaders/rollout.wgsl` and its uniform block.
//!
//! The shader is embedded with `include_str!` and specialised per problem shape through
//! WGSL `override` constants (`D`, `J`, `NJ`, `ELBOW`, `OBJECTIVE`), so loops have
//! constant trip counts and the per-rollout arrays live in registers. Naga parses and
//! validates the module when the pipeline is created; any validation error is returned
//! as [`Error::Gpu`] (never a panic). Pipelines are cached per shape for the process
//! (the device is the process-wide one of [`super::device::context`]), so each shape is
//! compiled once per process; the driver-level `wgpu::PipelineCache` of the context
//! (when the adapter has one) makes the next process's compilation cheap too.
//!
//! # Runtime checks off ([`ShaderChecks::Trusted`], the default)
//!
//! By default the module is built with `create_shader_module_trusted` and
//! `ShaderRuntimeChecks::unchecked()`: naga then emits no bounds clamps on buffer and
//! array accesses, no loop-bounding counters and no guards around integer division.
//! That is safe for this shader because every one of those is ruled out by construction:
//!
//! * **Storage buffers.** Every access is guarded by `i < P.n` (the first statement of
//!   `main`), and the host binds, for a dispatch of `n <= cap` rollouts, buffers of
//!   `cap` entries ([`super::stream::Inputs`]): `styles[i * J + j]` with `j < J`
//!   (`cap * J` floats), `goals[i * D + d]` with `d < D` (`cap * D`), `scores[i]`
//!   (`cap`), `traj[(i * (steps + 1) + k) * D + d]` with `k <= steps`, `d < D` (only
//!   when `record == 1`, bound to a buffer of exactly `n * (steps + 1) * D` floats).
//!   `phase[k * D * J + d * J + j]` and `phase[(steps + 1) D J + k]` with `k <= steps`
//!   stay inside the `(steps + 1) (D J + 1)` floats uploaded for the problem whose
//!   `steps`, `D` and `J` are also the uniform's and the override constants (one
//!   [`Problem`] gives all three: [`PipelineKey::of`], [`Params::new`]). A strike
//!   (`OBJECTIVE == 3`) reads `ball[k]`, `k <= steps`, from its problem's table of
//!   `steps + 1` entries ([`Problem::ball_table`], bound as binding 6 by
//!   [`super::stream::Stream::bind`]); other objectives never read binding 6 (a 16-byte
//!   dummy).
//! * **Function arrays.** `s[j]` with `j < J <= MAX_J = 16` and every `[d]` with
//!   `d < D <= MAX_D = 8` ([`Problem::new`] refuses more: `MAX_STYLES`, `MAX_DOFS`);
//!   `P.chain[3 NJ + 2]` with `NJ = D <= 8` is below 27; `v4(a, d)` reads `a[d / 4]`,
//!   `d / 4 < 2`; `ps[m]`, `qs[m]` with `m < 4`.
//! * **Structure codes.** `PERMS[(code - 1) / 8]` and the vector index `r[k.x]`: a
//!   rotation code is `1 + 8 perm + signs` with `perm < 6` and PERMS holds values `< 3`;
//!   a translation code `2 + a` has `a < 3` ([`crate::arm::chain_codes`] produces no
//!   other).
//! * **Loops.** Every loop counts up to `J`, `D`, `NJ`, 4 or `P.steps`, and
//!   `steps <= MAX_STEPS = 2^24` (checked by [`Problem::new`]), so `k <= steps` ends
//!   before `k` could wrap: no loop is infinite, which is what loop bounding guards.
//! * **Integer division.** Only by the constants 4, 8 and unsigned: never by zero, no
//!   signed overflow.
//! * **Execution kernel** (`EXEC = true`, `shaders/execute.wgsl`). `executed[i]`
//!   (binding 7) is bound to [`super::execute`]'s buffer of `cap` records; `geom[r]`
//!   (binding 8) reads rows of the table [`super::execute::geometry_table`] builds and
//!   checks: every link's shape range lies inside the shape list, every body is
//!   `<= MAX_DOFS` (so `FR[3 b + 2]`, `FP[b]` stay inside their 27 and 9 entries), every
//!   pair names a link of the table; the segment-box clip writes at most 6 breakpoints
//!   after `ts[0]` (indices 1..=6 of 8, then reads up to index 7), and its insertion
//!   sort stops at `j = 1`.
//!   The plain kernel binds 160- and 64-byte dummies there and never reads them.
//!
//! `tests/gpu.rs` checks the trusted and the checked module bitwise equal on every
//! objective. [`ShaderChecks::Checked`] (or `SDMP_GPU_SHADER_CHECKS=checked` in the
//! environment) builds the checked module instead.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use super::device::GpuContext;
use crate::engine::problem::{Problem, BIG, MAX_DOFS};
use crate::engine::TauTables;
use crate::{Error, Result};

/// The WGSL source of the rollout kernel: `shaders/rollout.wgsl` followed by
/// `shaders/execute.wgsl` (the execution measures, compiled in only when the override
/// `EXEC` is true, [`PipelineKey::exec`]).
pub const ROLLOUT_WGSL: &str = concat!(
    include_str!("../../../shaders/rollout.wgsl"),
    include_str!("../../../shaders/execute.wgsl")
);

/// Workgroup size of the kernel (must match `@workgroup_size` in the shader).
pub const WORKGROUP: u32 = 64;

/// Whether the shader module keeps wgpu's runtime checks (see the module docs).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub enum ShaderChecks {
    /// No runtime checks (`ShaderRuntimeChecks::unchecked()`): safe by construction.
    #[default]
    Trusted,
    /// wgpu's default checks (bounds clamps, loop bounding, division guards).
    Checked,
}

impl ShaderChecks {
    /// `Checked` when `SDMP_GPU_SHADER_CHECKS` is `checked` (or `1`, `on`), else `self`.
    pub fn or_env(self) -> ShaderChecks {
        match std::env::var("SDMP_GPU_SHADER_CHECKS") {
            Ok(v) if matches!(v.to_ascii_lowercase().as_str(), "checked" | "1" | "on") => {
                ShaderChecks::Checked
            }
            _ => self,
        }
    }
}

/// The specialisation of the kernel: one pipeline per distinct key.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PipelineKey {
    /// DoFs.
    pub d: u32,
    /// Style dimension.
    pub j: u32,
    /// Arm joints (0: no arm).
    pub nj: u32,
    /// Elbow joint.
    pub elbow: u32,
    /// Objective code (0 joint, 1 ball, 2 obstacle, 3 strike).
    pub objective: u32,
    /// Structure codes of the chain `(ROT_A, ROT_B, TRANS)` ([`crate::arm::chain_codes`]).
    pub codes: (u32, u32, u32),
    /// Runtime checks of the module.
    pub checks: ShaderChecks,
    /// Whether the kernel also observes the execution measures (override `EXEC`, output
    /// binding 7, geometry binding 8; [`super::execute`]).
    pub exec: bool,
}

impl PipelineKey {
    /// The key of a problem, with `checks`.
    pub fn of(problem: &Problem, checks: ShaderChecks) -> PipelineKey {
        let (nj, elbow) = problem
            .chain()
            .map(|c| (c.joints() as u32, c.elbow() as u32))
            .unwrap_or((0, 0));
        let codes = problem
            .chain()
            .map_or((0, 0, 0), |c| crate::arm::chain_codes(&c.zchain));
        PipelineKey {
            d: problem.dofs() as u32,
            j: problem.n_styles() as u32,
            nj,
            elbow,
            objective: problem.objective().code(),
            codes,
            checks,
            exec: false,
        }
    }
}

/// A compiled pipeline and its bind group layout.
pub struct RolloutPipeline {
    /// The pipeline.
    pub pipeline: wgpu::ComputePipeline,
    /// Group 0: params, phase, styles, goals, scores, traj, ball, executed, geometry.
    pub layout: wgpu::BindGroupLayout,
    /// Whether the kernel scores a strike (binding 6 must be the problem's ball table).
    pub strike: bool,
}

/// The uniform block `Params` of the shader (704 bytes, std140-compatible layout).
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Params {
    /// Rollouts in this dispatch.
    pub n: u32,
    /// Steps.
    pub steps: u32,
    /// Ball window, first sample.
    pub k_lo: u32,
    /// Ball window, last sample.
    pub k_hi: u32,
    /// 1: per-rollout goals.
    pub goal_mode: u32,
    /// 1: `k_d = g_d - y0_d`.
    pub scale_mode: u32,
    /// 1: record trajectories.
    pub record: u32,
    /// Padding.
    pub pad0: u32,
    /// Time step, s.
    pub dt: f32,
    /// Gain of the start term `o_d = c (y0_d - g_d)` (0: the paper form).
    pub offset_gain: f32,
    /// Execution measures: `tau` in f32 (the tau group's).
    pub tau: f32,
    /// `tau * tau`, rounded once in f32.
    pub tt: f32,
    /// `p00 p01 p10 p11`.
    pub c0: [f32; 4],
    /// `a0 a1 b0 b1`.
    pub c1: [f32; 4],
    /// Target parameters (see the shader).
    pub t0: [f32; 4],
    /// Target parameters (see the shader).
    pub t1: [f32; 4],
    /// Initial positions.
    pub y0: [f32; 8],
    /// Initial `z = tau v0` (start velocity; zeros from rest).
    pub z0: [f32; 8],
    /// Shared goal.
    pub goal: [f32; 8],
    /// Lower limits.
    pub lo: [f32; 8],
    /// Upper limits.
    pub hi: [f32; 8],
    /// Chain frames, three rows `(R[r][0..3], p[r])` per frame.
    pub chain: [[f32; 4]; 27],
}

const _: () = assert!(std::mem::size_of::<Params>() == 704);
const _: () = assert!(MAX_DOFS == 8);

impl Params {
    /// The uniform block for `problem` with the tables' coefficients and start state
    /// (n, record set later).
    pub fn new(problem: &Problem, tables: &TauTables, per_rollout_goals: bool) -> Params {
        let coeffs = &tables.coeffs;
        let mut p: Params = bytemuck::Zeroable::zeroed();
        p.steps = problem.steps() as u32;
        let (k_lo, k_hi) = problem.k_window();
        p.k_lo = k_lo;
        p.k_hi = k_hi;
        p.goal_mode = per_rollout_goals as u32;
        p.scale_mode = problem.goal_offset_scale() as u32;
        p.dt = problem.dt() as f32;
        p.offset_gain = problem.tables().offset_gain;
        p.tau = tables.tau as f32;
        p.tt = p.tau * p.tau;
        p.c0.copy_from_slice(&coeffs[0..4]);
        p.c1.copy_from_slice(&coeffs[4..8]);
        for (d, (&y, &g)) in problem.y0().iter().zip(problem.goal()).enumerate() {
            p.y0[d] = y;
            p.goal[d] = g;
        }
        p.z0[..tables.z0.len()].copy_from_slice(&tables.z0);
        p.lo = [-BIG; 8];
        p.hi = [BIG; 8];
        if let Some(c) = problem.chain() {
            p.lo[..c.lo.len()].copy_from_slice(&c.lo);
            p.hi[..c.hi.len()].copy_from_slice(&c.hi);
            for (i, f) in c.zchain.fixed.iter().enumerate() {
                for r in 0..3 {
                    p.chain[3 * i + r] = [f.rot[r][0], f.rot[r][1], f.rot[r][2], f.trans[r]];
                }
            }
        }
        match problem.objective() {
            crate::engine::Objective::Joint => {}
            crate::engine::Objective::Ball(b) => {
                p.t0 = [
                    b.position[0] as f32,
                    b.position[1] as f32,
                    b.position[2] as f32,
                    b.radius as f32,
                ];
                if b.strike.is_some() {
                    let a = problem.racket_axis();
                    p.t1 = [0.0, a[0], a[1], a[2]];
                }
            }
            crate::engine::Objective::Obstacle(o) => {
                p.t0 = [o.x.0 as f32, o.x.1 as f32, o.y.0 as f32, o.y.1 as f32];
                p.t1 = [o.top as f32, o.margin as f32, 0.0, 0.0];
            }
        }
        p
    }
}

fn storage(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

type Cache = Mutex<HashMap<PipelineKey, Arc<RolloutPipeline>>>;

/// The compiled pipelines of the process-wide device, by key.
fn cache() -> std::sync::MutexGuard<'static, HashMap<PipelineKey, Arc<RolloutPipeline>>> {
    static CACHE: OnceLock<Cache> = OnceLock::new();
    // a poisoned lock means a compile panicked; the entries already cached are complete
    CACHE
        .get_or_init(Default::default)
        .lock()
        .unwrap_or_else(|e| e.into_inner())
}

/// The cached pipeline for `key`, compiled (and validated by naga) on first use.
/// Returns it and the time spent compiling (zero on a cache hit).
pub fn pipeline(
    ctx: &GpuContext,
    key: PipelineKey,
) -> Result<(Arc<RolloutPipeline>, std::time::Duration)> {
    if let Some(p) = cache().get(&key) {
        return Ok((p.clone(), std::time::Duration::ZERO));
    }
    let t0 = std::time::Instant::now();
    let device = &ctx.device;
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let desc = wgpu::ShaderModuleDescriptor {
        label: Some("rollout.wgsl"),
        source: wgpu::ShaderSource::Wgsl(ROLLOUT_WGSL.into()),
    };
    let module = match key.checks {
        ShaderChecks::Checked => device.create_shader_module(desc),
        // SAFETY: every index, loop and division of shaders/rollout.wgsl is bounded by
        // construction (module docs), and the host upholds the buffer sizes it relies on.
        ShaderChecks::Trusted => unsafe {
            device.create_shader_module_trusted(desc, wgpu::ShaderRuntimeChecks::unchecked())
        },
    };
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("rollout bindings"),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            },
            storage(1, true),
            storage(2, true),
            storage(3, true),
            storage(4, false),
            storage(5, false),
            storage(6, true),
            storage(7, false),
            storage(8, true),
        ],
    });
    let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("rollout layout"),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let constants = [
        ("D", key.d as f64),
        ("J", key.j as f64),
        ("NJ", key.nj as f64),
        ("ELBOW", key.elbow as f64),
        ("OBJECTIVE", key.objective as f64),
        ("ROT_A", key.codes.0 as f64),
        ("ROT_B", key.codes.1 as f64),
        ("TRANS", key.codes.2 as f64),
        ("EXEC", if key.exec { 1.0 } else { 0.0 }),
    ];
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("rollout"),
        layout: Some(&pl),
        module: &module,
        entry_point: Some("main"),
        compilation_options: wgpu::PipelineCompilationOptions {
            constants: &constants,
            zero_initialize_workgroup_memory: false,
        },
        cache: ctx.pipeline_cache.as_ref(),
    });
    if let Some(e) = pollster::block_on(scope.pop()) {
        return Err(Error::Gpu {
            message: format!("shaders/rollout.wgsl failed validation for {key:?}: {e}"),
        });
    }
    let p = Arc::new(RolloutPipeline {
        pipeline,
        layout,
        strike: key.objective == 3,
    });
    cache().insert(key, p.clone());
    let compiled = t0.elapsed();
    ctx.save_pipeline_cache();
    Ok((p, compiled))
}
