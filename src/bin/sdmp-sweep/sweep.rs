//! `sdmp-sweep sweep` (to be written).

use std::process::ExitCode;

/// Flags of `sdmp-sweep sweep`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `sdmp-sweep sweep`.
pub fn run(_args: Args) -> sdmp::Result<ExitCode> {
    Err(sdmp::Error::invalid("command", "`sweep` is not implemented yet"))
}
