//! Parsing and validation at the edge: every file the library reads is parsed here into
//! validated types; the math never sees a path. Also the atomic file write every writer
//! uses ([`atomic`]).
//!
//! `io` sits low: it imports only the plain types its readers produce
//! ([`crate::demo`], [`crate::task`], [`crate::arm`]), never `learn`, `rollout`,
//! `measure`, `sweep`, `map` or the writers above them ([`crate::report`]).

pub mod atomic;
pub mod demos;
pub mod joint_limits;
pub mod json;
pub mod json_array;
pub mod target;
mod target_ball;
mod target_entries;
pub mod target_file;
pub mod target_step;
pub mod trajectory;
