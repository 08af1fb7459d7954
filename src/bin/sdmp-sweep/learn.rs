//! `sdmp-sweep learn` (to be written).

use std::process::ExitCode;

/// Flags of `sdmp-sweep learn`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `sdmp-sweep learn`.
pub fn run(_args: Args) -> sdmp::Result<ExitCode> {
    Err(sdmp::Error::invalid("command", "`learn` is not implemented yet"))
}
