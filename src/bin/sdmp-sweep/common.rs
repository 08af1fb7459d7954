//! Flag types and parsers shared by several subcommands.

use sdmp::{Error, Result};

/// Which engine rolls the styles out.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum BackendChoice {
    /// A GPU adapter when one exists, else the CPU backend (says which).
    #[default]
    Auto,
    /// The GPU (WGSL) engine; an error when no adapter exists.
    Gpu,
    /// The multi-threaded CPU backend.
    Cpu,
}

impl From<BackendChoice> for sdmp::engine::BackendChoice {
    fn from(c: BackendChoice) -> Self {
        match c {
            BackendChoice::Auto => sdmp::engine::BackendChoice::Auto,
            BackendChoice::Gpu => sdmp::engine::BackendChoice::Gpu,
            BackendChoice::Cpu => sdmp::engine::BackendChoice::Cpu,
        }
    }
}

/// Parses a comma-separated list of finite numbers such as `0.1,-0.2,0.3`.
///
/// `what` names the flag in the error message.
#[allow(dead_code)]
pub fn parse_list(what: &str, text: &str) -> Result<Vec<f64>> {
    text.split(',')
        .map(|item| {
            let item = item.trim();
            let v: f64 = item.parse().map_err(|_| {
                Error::invalid(
                    what,
                    format!(
                        "`{item}` is not a number (expected a comma-separated list like 0.1,-0.2)"
                    ),
                )
            })?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(Error::invalid(what, format!("`{item}` is not finite")))
            }
        })
        .collect()
}
