//! `sdmp-sweep rollout` (to be written).

use std::process::ExitCode;

/// Flags of `sdmp-sweep rollout`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `sdmp-sweep rollout`.
pub fn run(_args: Args) -> sdmp::Result<ExitCode> {
    Err(sdmp::Error::invalid("command", "`rollout` is not implemented yet"))
}
