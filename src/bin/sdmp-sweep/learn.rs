//! `sdmp-sweep learn`: demonstrations -> model JSON, printing the spectrum and the fit.

use std::path::PathBuf;
use std::process::ExitCode;

use sdmp::dmp::{DmpConstants, DmpForm, ForcingScale};
use sdmp::learn::{
    self, FormRule, KernelConfig, LearnConfig, LearnOptions, Regressor, StyleCount, TauRule,
};
use sdmp::{Error, Result};

/// The regressor of step (iv).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum RegressorChoice {
    /// Locally weighted regression.
    Lwr,
    /// Regularised least squares on the normalised kernel features.
    Ls,
    /// Gaussian-process regression, projected on the kernel form (the paper's choice).
    Gpr,
}

/// Where the forcing term enters (see `sdmp::dmp::DmpForm`).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FormChoice {
    /// The acceleration form when every demonstration starts at rest, else the paper's (default).
    Auto,
    /// tau dz/dt = alpha_z (beta_z (g - y) - z) - alpha_z beta_z (g - y0) x + f, tau dy/dt = z:
    /// starts at rest without a kick, smooth accelerations (default).
    Acceleration,
    /// The paper's eq (7): tau dy/dt = z + f.
    Paper,
}

/// Flags of `sdmp-sweep learn`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Folder of *.csv demonstrations (file-name order) or one .json file holding them all.
    #[arg(long, value_name = "DIR|FILE")]
    pub demos: PathBuf,
    /// Number of styles J (1..=M). Default: the leave-one-out rule (each kept style explains
    /// at least 1 % of an unseen demonstration's forcing energy).
    #[arg(long, value_name = "J", conflicts_with = "energy")]
    pub styles: Option<usize>,
    /// Instead: the smallest J whose singular values hold this fraction of sum(sigma^2), in (0, 1].
    #[arg(long, value_name = "E")]
    pub energy: Option<f64>,
    /// Where the forcing term enters.
    #[arg(long, value_enum, default_value_t = FormChoice::Auto)]
    pub form: FormChoice,
    /// Number of Gaussian kernels N (2..=1000, and at most the samples of the shortest demonstration).
    #[arg(long, value_name = "N", default_value_t = 50)]
    pub kernels: usize,
    /// Regressor for the basis targets.
    #[arg(long, value_enum, default_value_t = RegressorChoice::Gpr)]
    pub regressor: RegressorChoice,
    /// alpha_z of eq (6) (dimensionless).
    #[arg(long, value_name = "A", default_value_t = 25.0)]
    pub alpha_z: f64,
    /// beta_z of eq (6) (dimensionless). Default alpha_z / 4 (critical damping).
    #[arg(long, value_name = "B")]
    pub beta_z: Option<f64>,
    /// alpha_x of eq (8) (dimensionless).
    #[arg(long, value_name = "A", default_value_t = 3.0)]
    pub alpha_x: f64,
    /// tau of the nominal demonstration, s. Default: such that x = 0.05 at its end.
    #[arg(long, value_name = "T")]
    pub tau: Option<f64>,
    /// Scale the forcing term by g - y0 per DoF (classic DMP form) instead of the paper's unit scale.
    #[arg(long)]
    pub goal_scaling: bool,
    /// Where to write the model JSON (`-`: stdout, and the report goes to stderr).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// Largest `--kernels`.
pub const MAX_KERNELS: usize = 1000;

/// Checks the size flags against what the demonstrations support: `--kernels` at most
/// [`MAX_KERNELS`] and the samples of the shortest demonstration, `--styles` at most the
/// number of demonstrations.
pub fn check_sizes(a: &Args, demos: &sdmp::learn::Demonstrations) -> Result<()> {
    let shortest = demos.demos().iter().map(|d| d.samples()).min().unwrap_or(0);
    let max = MAX_KERNELS.min(shortest);
    if a.kernels < 2 || a.kernels > max {
        return Err(Error::invalid(
            "--kernels",
            format!(
                "must be in 2..={max} (at most {MAX_KERNELS}, and at most the {shortest} samples of the shortest demonstration), got {}",
                a.kernels
            ),
        ));
    }
    if let Some(j) = a.styles {
        if j > demos.len() {
            return Err(Error::invalid(
                "--styles",
                format!("J = {j} but there are only {} demonstrations", demos.len()),
            ));
        }
    }
    Ok(())
}

/// Validates the flags into a learning configuration.
pub fn config(a: &Args) -> Result<LearnConfig> {
    let styles = match a.styles {
        Some(0) => return Err(Error::invalid("--styles", "J must be at least 1")),
        Some(j) => StyleCount::Fixed(j),
        None => match a.energy {
            Some(e) => StyleCount::Energy(e),
            None => StyleCount::CrossValidated,
        },
    };
    let beta_z = a.beta_z.unwrap_or(a.alpha_z / 4.0);
    let constants = DmpConstants {
        alpha_z: a.alpha_z,
        beta_z,
        alpha_x: a.alpha_x,
        tau: a.tau.unwrap_or(1.0),
        ..Default::default()
    };
    for (flag, v) in [
        ("--alpha-z", a.alpha_z),
        ("--beta-z", beta_z),
        ("--alpha-x", a.alpha_x),
        ("--tau", constants.tau),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::invalid(
                flag,
                format!("must be finite and > 0, got {v}"),
            ));
        }
    }
    Ok(LearnConfig {
        styles,
        kernels: KernelConfig {
            count: a.kernels,
            ..Default::default()
        },
        regressor: match a.regressor {
            RegressorChoice::Lwr => Regressor::Lwr,
            RegressorChoice::Ls => Regressor::Ls,
            RegressorChoice::Gpr => Regressor::Gpr,
        },
        constants,
        options: LearnOptions {
            tau_rule: if a.tau.is_some() {
                TauRule::Fixed
            } else {
                TauRule::PhaseAtEnd(0.05)
            },
            form: match a.form {
                FormChoice::Auto => FormRule::Auto,
                FormChoice::Acceleration => FormRule::Fixed(DmpForm::Acceleration),
                FormChoice::Paper => FormRule::Fixed(DmpForm::Paper),
            },
            forcing_scale: if a.goal_scaling {
                ForcingScale::GoalOffset
            } else {
                ForcingScale::Unit
            },
            ..Default::default()
        },
    })
}

/// Runs `sdmp-sweep learn`.
pub fn run(a: Args) -> Result<ExitCode> {
    let cfg = config(&a)?;
    crate::output::check_output("--out", &a.out, &[Some(a.demos.as_path())])?;
    if a.kernels < 2 || a.kernels > MAX_KERNELS {
        return Err(Error::invalid(
            "--kernels",
            format!("must be in 2..={MAX_KERNELS}, got {}", a.kernels),
        ));
    }
    let demos = sdmp::io::demos::load(&a.demos)?;
    check_sizes(&a, &demos)?;
    let (model, report) = learn::learn(&demos, &cfg)?;
    model.save(&a.out)?;
    if sdmp::io::atomic::is_stdout(&a.out) {
        // stdout holds the model; the report would corrupt it
        eprintln!(
            "learned {} demonstrations, J = {}, {} kernels",
            demos.len(),
            report.styles,
            model.n_kernels()
        );
        return Ok(ExitCode::SUCCESS);
    }
    let total: f64 = report.singular_values.iter().map(|s| s * s).sum();
    println!(
        "{} demonstrations, {} DoFs ({}), nominal: {} (tau = {:.6} s)",
        demos.len(),
        demos.dofs(),
        demos.dof_names().join(","),
        model.demos[report.nominal].name,
        report.tau
    );
    println!("singular spectrum (sigma, cumulative energy):");
    let mut acc = 0.0;
    for (i, s) in report.singular_values.iter().enumerate() {
        acc += s * s;
        let mark = if i + 1 == report.styles { "  <- J" } else { "" };
        println!(
            "  {:>3}  {:>14.6e}  {:>9.6}{mark}",
            i + 1,
            s,
            if total > 0.0 { acc / total } else { 1.0 }
        );
    }
    println!(
        "chosen J = {} ({}); energy {:.6}\n{}; regressor {}, {} kernels",
        report.styles,
        report.styles_reason,
        report.energy,
        report.form_reason,
        model.regressor,
        model.n_kernels()
    );
    println!("reconstruction (f64 rollout from each demo's own style, start, goal, duration, at the demo's samples;");
    println!("  errors are the RMS over the samples of the error norm over the joints; the demo's velocity and");
    println!("  acceleration are Savitzky-Golay estimates):");
    println!(
        "  {:>3}  {:<24} {:>14} {:>16} {:>16} {:>18}",
        "k", "demo", "position", "% largest joint", "velocity", "acceleration"
    );
    println!(
        "  {:>3}  {:<24} {:>14} {:>16} {:>16} {:>18}",
        "", "", "(units)", "range", "(units/s)", "(units/s^2)"
    );
    for (k, d) in report.demos.iter().enumerate() {
        println!(
            "  {:>3}  {:<24} {:>14.6e} {:>15.4}% {:>16.6e} {:>18.6e}",
            k + 1,
            d.name,
            d.rmse,
            100.0 * d.rmse / d.range.max(f64::MIN_POSITIVE),
            d.velocity_rmse,
            d.acceleration_rmse
        );
    }
    println!("wrote {}", a.out.display());
    Ok(ExitCode::SUCCESS)
}
