//! # sdmp — Stylistic Dynamic Movement Primitives
//!
//! Learn one style-parameterised movement primitive from many demonstrations
//! (Matsubara et al., "Learning Stylistic Dynamic Movement Primitives from Multiple
//! Demonstrations"), then roll out thousands to millions of styles in parallel on the
//! GPU (WGSL compute shaders through `wgpu`) or the CPU, scored against a ball
//! via-point or an obstacle, and search style space for the motion that meets a target.
//!
//! Data flows one way:
//!
//! ```text
//! demos (CSV/JSON) --io--> Demos --learn--> Model --+
//! arm (URDF) ------arm--> Arm ----------------------+--> engine (cpu | gpu).score(styles) --> Scores --sweep--> Result --report--> JSON / CSV / plot
//! target (JSON) ---io--> Target --------------------+
//! ```
//!
//! | module | what it is |
//! |---|---|
//! | [`dmp`] | the paper's equations (6)-(10): canonical system, kernels, forcing term, the integrator |
//! | [`learn`] | steps (i)-(iv): alignment, forcing targets, SVD styles, regressors, style inference |
//! | [`model`] | the learned [`model::Model`] and its JSON format |
//! | [`rollout`] | the CPU reference path: f64 rollouts, the f32 twin of the shader, batches |
//! | [`smoothness`] | start speed, acceleration ripple and peak acceleration of a motion (Savitzky-Golay) |
//! | [`arm`] | serial revolute chains: FK, Jacobian, limits, URDF loading |
//! | [`task`] | targets (ball, obstacle) and their measures, the style statistics (naturalness) |
//! | [`measure`] | the f64 reference motion of a style and all its measures, in one place |
//! | [`rhythmic`] | the rhythmic (periodic) SDMP: model, learning from periodic demos, rollouts on every engine, style of a new cycle |
//! | [`engine`] | scoring batches of styles: the CPU backend and the GPU (WGSL) backend |
//! | [`sweep`] | style-space search: cover, refine, polish |
//! | [`map`] | the style map: ball position -> style, built offline, queried in ~1 ms |
//! | [`demo`] | validated demonstrations, the plain type the readers produce and learning reads |
//! | [`io`] | parsing and validation at the edge (demos, targets, motions, JSON), atomic writes |
//! | [`report`] | the writers: result JSON, trajectory CSV, export, plots, the 3-D page |
//! | [`answer`] | many targets answered: the model's source, the strategy (map, shared, sweep), blocks in parallel, labels |

pub mod answer;
pub mod arm;
pub mod demo;
pub mod dmp;
pub mod engine;
pub mod error;
pub mod io;
pub mod learn;
pub mod map;
pub mod measure;
pub mod model;
pub mod report;
pub mod rhythmic;
pub mod rollout;
pub mod smoothness;
pub mod sweep;
pub mod task;

pub use error::{Error, Result};

/// The README's Rust examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
