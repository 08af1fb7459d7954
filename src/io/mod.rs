//! Parsing and validation at the edge, and the writers: every file the library
//! reads is parsed here into validated types; the math never sees a path.

pub mod atomic;
pub mod demos;
pub mod export;
pub mod json;
pub mod plot;
pub mod result;
pub mod target;
mod target_entries;
pub mod trajectory;
pub mod view;
