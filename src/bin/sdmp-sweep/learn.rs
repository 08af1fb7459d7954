//! `sdmp-sweep learn`: demonstrations -> model JSON, printing the spectrum and the fit.

use std::path::PathBuf;
use std::process::ExitCode;

use sdmp::dmp::DmpForm;
use sdmp::learn::{self, FormRule, LearnSettings, Regressor};
use sdmp::Result;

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
    /// Number of kernels N (2..=1000, and at most the samples of the nominal demonstration).
    /// Default: 50 Gaussian kernels (100 on smooth demonstrations, by the smoothness rule);
    /// with --rhythmic, 50 periodic kernels (width factor 0.5).
    #[arg(long, value_name = "N")]
    pub kernels: Option<usize>,
    /// Regressor for the basis targets.
    #[arg(long, value_enum, default_value_t = RegressorChoice::Gpr)]
    pub regressor: RegressorChoice,
    /// alpha_z of eq (6) (dimensionless).
    #[arg(long, value_name = "A", default_value_t = LearnSettings::default().alpha_z)]
    pub alpha_z: f64,
    /// beta_z of eq (6) (dimensionless). Default alpha_z / 4 (critical damping).
    #[arg(long, value_name = "B")]
    pub beta_z: Option<f64>,
    /// alpha_x of eq (8) (dimensionless).
    #[arg(long, value_name = "A", default_value_t = LearnSettings::default().alpha_x)]
    pub alpha_x: f64,
    /// tau of the nominal demonstration, s. Default: such that x = 0.05 at its end.
    #[arg(long, value_name = "T")]
    pub tau: Option<f64>,
    /// Scale the forcing term by g - y0 per DoF (classic DMP form) instead of the paper's unit scale.
    #[arg(long)]
    pub goal_scaling: bool,
    /// Learn a rhythmic (periodic) model: each demo's period, steady cycles and phase are
    /// estimated, its forcing folded onto phase, styles and periodic kernels learned
    /// (`sdmp::rhythmic`).
    #[arg(long)]
    pub rhythmic: bool,
    /// With --rhythmic: leave the first K cycles of every demo out (default: detect the
    /// start transient: the leading whole cycles that differ from the last one by more than 2 % of a
    /// joint's range RMS).
    #[arg(long, value_name = "K", requires = "rhythmic")]
    pub skip_cycles: Option<usize>,
    /// With --rhythmic: phase 0 at a joint's maximum or minimum in every demo,
    /// `JOINT:max|min` (default: the nominal demo's cycle, others by cross-correlation).
    #[arg(long, value_name = "JOINT:max|min", requires = "rhythmic")]
    pub phase_origin: Option<String>,
    /// With --rhythmic: width factor of the periodic kernels (> 0; 1: neighbours cross at
    /// half height; default 0.5, wider: on examples/demos/gait the walks' own styles then
    /// measure jerk ripple 0.01-0.32 instead of 0.16-1.19, and the step_over sweep holds
    /// gaits to 0.10).
    #[arg(long, value_name = "F", requires = "rhythmic")]
    pub kernel_width: Option<f64>,
    /// Where to write the model JSON (`-`: stdout, and the report goes to stderr).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

impl Args {
    /// The flags as the library's learning settings (validated by
    /// [`LearnSettings::config`]).
    pub fn settings(&self) -> LearnSettings {
        LearnSettings {
            styles: self.styles,
            energy: self.energy,
            kernels: self.kernels.unwrap_or(LearnSettings::default().kernels),
            regressor: match self.regressor {
                RegressorChoice::Lwr => Regressor::Lwr,
                RegressorChoice::Ls => Regressor::Ls,
                RegressorChoice::Gpr => Regressor::Gpr,
            },
            form: match self.form {
                FormChoice::Auto => FormRule::Auto,
                FormChoice::Acceleration => FormRule::Fixed(DmpForm::Acceleration),
                FormChoice::Paper => FormRule::Fixed(DmpForm::Paper),
            },
            alpha_z: self.alpha_z,
            beta_z: self.beta_z,
            alpha_x: self.alpha_x,
            tau: self.tau,
            goal_scaling: self.goal_scaling,
        }
    }
}

/// Runs `sdmp-sweep learn`.
pub fn run(a: Args) -> Result<ExitCode> {
    if a.rhythmic {
        return crate::rhythmic::learn(&a);
    }
    let cfg = a.settings().config()?;
    crate::output::check_output("--out", &a.out, &[Some(a.demos.as_path())])?;
    let demos = sdmp::io::demos::load(&a.demos)?;
    cfg.check_sizes(&demos)?;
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
    println!(
        "{} demonstrations, {} DoFs ({}), nominal: {} (tau = {:.6} s)",
        demos.len(),
        demos.dofs(),
        demos.dof_names().join(","),
        model.demos[report.nominal].name,
        report.tau
    );
    print_spectrum(&report.singular_values, report.styles);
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

/// Prints the singular spectrum with each value's cumulative energy and the chosen J
/// marked (the discrete and the rhythmic `learn`).
pub fn print_spectrum(singular_values: &[f64], styles: usize) {
    let total: f64 = singular_values.iter().map(|s| s * s).sum();
    println!("singular spectrum (sigma, cumulative energy):");
    let mut acc = 0.0;
    for (i, s) in singular_values.iter().enumerate() {
        acc += s * s;
        let mark = if i + 1 == styles { "  <- J" } else { "" };
        println!(
            "  {:>3}  {:>14.6e}  {:>9.6}{mark}",
            i + 1,
            s,
            if total > 0.0 { acc / total } else { 1.0 }
        );
    }
}
