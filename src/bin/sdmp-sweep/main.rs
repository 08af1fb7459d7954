//! `sdmp-sweep`: the command-line face of the `sdmp` library.
//!
//! The binary only parses flags into validated configurations and calls the library;
//! each subcommand lives in its own file. With no subcommand it runs the style sweep
//! (`sdmp-sweep --target ball.json`).
//!
//! Exit codes: 0 success (for a sweep: target met), 1 bad input or failure,
//! 2 a sweep searched but no style meets the target, 130 interrupted (Ctrl-C). Never
//! 101: input errors are typed errors, not panics.

mod bench;
mod common;
mod demo_pick;
mod eval;
mod learn;
mod limits;
mod map;
mod output;
mod rhythmic;
mod rollout;
mod style;
mod sweep;
mod view;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Stylistic Dynamic Movement Primitives: learn from demonstrations, roll out styles on
/// the GPU or CPU, and search style space for the motion that meets a target.
#[derive(Parser, Debug)]
#[command(
    name = "sdmp-sweep",
    version,
    about,
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,

    /// With no subcommand: sweep style space for a target (same flags as `sdmp-sweep sweep`).
    #[command(flatten)]
    sweep: sweep::Args,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Learn an SDMP from a folder (or JSON file) of demonstrations.
    Learn(learn::Args),
    /// Roll out one style of a learned model and write the trajectory as CSV.
    Rollout(rollout::Args),
    /// Infer the style of a new demonstration under a learned model.
    Style(style::Args),
    /// Evaluate every task measure of one style against a target.
    Eval(eval::Args),
    /// Headless batch benchmark of the CPU and GPU backends.
    Bench(bench::Args),
    /// Search style space for the motion that meets a target (the default command).
    Sweep(sweep::Args),
    /// Write a self-contained 3-D page (HTML) of a sweep's result.
    View(view::Args),
    /// Build a style map (ball position -> most natural hitting style) offline, or merge its shards.
    Map(map::Args),
}

fn main() -> ExitCode {
    // A write cut by the file-size limit (RLIMIT_FSIZE) must return EFBIG, so the writer
    // removes its temporary file and says so (exit 1), instead of SIGXFSZ's default
    // (kill, core dump) leaving the temporary file behind.
    #[cfg(unix)]
    let _ = signal_hook::flag::register(
        signal_hook::consts::SIGXFSZ,
        std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false)),
    );
    // Usage errors exit 1 (clap's default 2 means "target not met" here); --help and
    // --version exit 0.
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 1 } else { 0 });
        }
    };
    let result = match cli.command {
        Some(Command::Learn(a)) => learn::run(a),
        Some(Command::Rollout(a)) => rollout::run(a),
        Some(Command::Style(a)) => style::run(a),
        Some(Command::Eval(a)) => eval::run(a),
        Some(Command::Bench(a)) => bench::run(a),
        Some(Command::Sweep(a)) => sweep::run(a),
        Some(Command::View(a)) => view::run(a),
        Some(Command::Map(a)) => map::run(a),
        None => sweep::run(cli.sweep),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
