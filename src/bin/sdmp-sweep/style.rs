//! `sdmp-sweep style` (to be written).

use std::process::ExitCode;

/// Flags of `sdmp-sweep style`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `sdmp-sweep style`.
pub fn run(_args: Args) -> sdmp::Result<ExitCode> {
    Err(sdmp::Error::invalid("command", "`style` is not implemented yet"))
}
