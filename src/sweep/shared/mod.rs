//! The shared search: many ball targets under one situation share one cover table, so a
//! ball costs a scan of the table and a polish, not tens of thousands of rollouts.
//!
//! At a fixed start `y0`, goal `g` and `tau` the rollout is exactly affine in the style,
//! `q_k(s) = base_k + gain_k s` ([`crate::rollout::affine`]). The cover styles are the same
//! for every ball (the same Owen-scrambled Sobol points over the same region as the
//! sweep's cover, [`super::cover`], plus the demonstrations' own styles), so their tips are
//! computed once per situation, on the f64 path, and kept as f32:
//!
//! ```text
//! table (once):  tip_ik   = FK(q_k(s_i))                     i < N styles, k <= T samples
//!                margin_i = min_k min_d min(q_kd - lo_d, hi_d - q_kd)
//!                n_i      = |L^-1 (s_i - mu)|                 (naturalness)
//! per ball c:    miss_i   = min_{k in window} |tip_ik - c|
//!                cost_i   = miss_i + W_LIMIT max(0, -margin_i) + W_NAT n_i   (objective::cost)
//!                near_i   = n_i + miss_i / NEAR_SCALE
//! ```
//!
//! The search per ball, from the scan:
//!
//! 1. the cheapest style by `cost_i` (the sweep's best cover style) is polished by
//!    Gauss-Newton ([`super::polish::polish_ball`]): the closest approach, reported when
//!    nothing hits; from that hit the most natural hit
//!    ([`super::natural_hit::most_natural_hit`]);
//! 2. from each of the `K` best distinct styles by `near_i` (natural styles that pass
//!    near the ball, within the joint limits) the most natural hit directly: its
//!    restoration phase moves the style onto the hit set by the smallest whitened step,
//!    then along it towards the demonstrations' mean. This takes the place of the sweep's
//!    refine stage (cross-entropy draws scored by the engine) and finds more natural hits:
//!    on 100 balls over the swing set's hitting region, the same 93 met as the sweep, with
//!    median naturalness 1.14 against the sweep's 1.94, none more than 10 % less natural
//!    (BENCHMARKS.md);
//! 3. every candidate is measured and ranked on the f64 reference path ([`super::rank`]),
//!    so the reported measures are exact as in the sweep.
//!
//! One ball never depends on another: its answer is the same whatever else the run holds.
//!
//! Cost per ball: `N ceil((w + 1) / 16)` box distances for a window of `w + 1` samples
//! (one per style and 16-sample block, vectorised over the styles), the exact
//! `w + 1` squared distances only for the styles that reach the front of the order
//! ([`SharedCover::starts`]), then `K + 1` searches; the table costs
//! `N (T + 1)` f64 FK evaluations, once per situation. The sweep's stages per ball are
//! `shared-cover` (the table's styles scored by the scan) and `polish`.
//!
//! Rooms: [`table`] (the table: building it, its tip bounds, the lazy miss order),
//! [`starts`] (a ball's starts from it), [`search`] (one ball's search, and many balls'),
//! [`cache`] (the one situation-keyed cache of tables, [`SharedTables`]).

// Index loops over small fixed dimensions (DoFs, style components) read like the
// equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod cache;
pub mod search;
pub mod starts;
pub mod table;

pub use cache::SharedTables;
pub use search::sweep_balls;
pub use starts::Starts;
pub use table::{SharedCover, MAX_TABLE_BYTES};

/// Miss that weighs as much as one unit of naturalness in the second set of starts, m.
pub const NEAR_SCALE: f64 = 0.01;

/// The stage name of the table scan.
pub const STAGE_SHARED: &str = "shared-cover";
