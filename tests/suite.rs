//! The integration tests, as one test binary.
//!
//! Each `tests/NAME.rs` is a module of this one binary (`autotests = false` in
//! Cargo.toml): one link instead of thirty, which keeps a fresh CI build inside its disk
//! and time. Run one file's tests with `cargo test --release --test suite NAME::`.
//! `tests/fuzz.rs` stays a binary of its own, so CI can give it its own time limit.

mod affine_final;
mod cli_backend;
mod cli_core;
mod cli_property;
mod cli_situation;
mod cli_sweep;
mod collision;
mod collision_model;
mod common;
mod degenerate;
mod demos_tasks;
mod dynamics;
mod engine;
mod executable;
mod export;
mod feasible_search;
mod fig4;
mod fk_k;
mod gait_demos;
mod gait_leg;
mod gpu;
mod gpu_cli;
mod gpu_execution;
mod gpu_stream;
mod harden_answers;
mod harden_demos;
mod harden_interrupt;
mod harden_memory;
mod harden_outputs;
mod harden_sizes;
mod harden_streams;
mod hardening;
mod io_demos;
mod lasa;
mod layers;
mod learn;
mod limits;
mod map;
mod map_grow;
mod map_strike;
mod meshes;
mod natural_hit;
mod pinned_best;
mod rhythmic;
mod rhythmic_cli;
mod rhythmic_gait;
mod rhythmic_rollout;
mod rhythmic_settings;
mod rollout;
mod shared;
mod smooth_start;
mod smoothness;
mod start;
mod steer;
mod step_over;
mod step_sweep;
mod strike;
mod strikes;
mod strikes_loo;
mod sweep_builtin;
mod sweep_gpu;
mod sweep_synthetic;
mod targets;
mod view;
mod view_step;
