//! The writers: what the tool hands back, built from the motions and results of the
//! rooms below (`rollout`, `measure`, `sweep`, `map`).
//!
//! | module | writes |
//! |---|---|
//! | [`result`] | the result JSON (`--out`), the arm columns and numbered file names |
//! | [`trajectory`] | a trajectory as CSV (`--trajectory`, `rollout`) |
//! | [`export`] | a motion as controller-ready JointTrajectory JSON (`--export`) |
//! | [`plot`] | the figure (`--plot`, PNG or SVG), one file per panel |
//! | [`view`] | the self-contained 3-D page (`--view`, `view`) |
//!
//! Every file is written atomically through [`crate::io::atomic`] (an import that points
//! down); nothing below imports `report`.

pub mod export;
pub mod plot;
pub mod result;
pub mod trajectory;
pub mod view;
