//! `sdmp-sweep bench` (to be written).

use std::process::ExitCode;

/// Flags of `sdmp-sweep bench`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `sdmp-sweep bench`.
pub fn run(_args: Args) -> sdmp::Result<ExitCode> {
    Err(sdmp::Error::invalid("command", "`bench` is not implemented yet"))
}
