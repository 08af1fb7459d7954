//! Style-space search: cover, refine, polish.
//!
//! (Driver being written; the generic stages are in the submodules.)

pub mod cem;
pub mod lowdisc;
pub mod polish;
pub mod region;
pub mod rng;
pub mod objective;
