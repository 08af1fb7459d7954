//! `sdmp-sweep eval` (to be written).

use std::process::ExitCode;

/// Flags of `sdmp-sweep eval`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `sdmp-sweep eval`.
pub fn run(_args: Args) -> sdmp::Result<ExitCode> {
    Err(sdmp::Error::invalid("command", "`eval` is not implemented yet"))
}
