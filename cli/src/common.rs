//! Arguments shared by the commands: the scenario (presets or `--config`), its selection, and
//! the output format.

use std::path::PathBuf;

use ea_model::lifetime::{DEFAULT_MAX_CYCLES, LifetimeOptions};
use ea_model::params::ScenarioSpec;

use crate::error::CliError;
use crate::output::Format;
use crate::units;

/// Which aircraft, battery and fade scenarios to use.
#[derive(clap::Args, Debug, Clone)]
pub struct ScenarioArgs {
    /// Scenario file (TOML) replacing the built-in presets; see `eaplan config --default`.
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Fade scenarios to run, by name, comma-separated, or `all`. Built-in: linear, sqrt, sqrt-exp.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "all",
        value_name = "NAME"
    )]
    pub scenario: Vec<String>,
    /// Pack capacity, e.g. `80Ah` or `80000mAh` (the 1C current follows it unless the scenario
    /// file sets `one_c_current_a`).
    #[arg(long, allow_hyphen_values = true, value_parser = units::capacity_ah, value_name = "CAPACITY")]
    pub capacity: Option<f64>,
    /// Stop a lifetime after this many cycles if end of life is not reached.
    #[arg(long, default_value_t = DEFAULT_MAX_CYCLES, value_parser = clap::value_parser!(u64).range(1..), value_name = "N")]
    pub max_cycles: u64,
}

impl ScenarioArgs {
    /// The resolved spec: the file or the presets, the selected scenarios, the capacity.
    pub fn resolve(&self) -> Result<ScenarioSpec, CliError> {
        let mut spec = match &self.config {
            Some(path) => {
                let text = std::fs::read_to_string(path).map_err(|e| {
                    CliError::usage(format!("cannot read --config {}: {e}", path.display()))
                })?;
                ea_sweep::config::parse_toml(&text, &path.display().to_string())?
            }
            None => ScenarioSpec::default(),
        };
        spec.select_fades(&self.scenario)?;
        if let Some(c) = self.capacity {
            spec.set_capacity_ah(c);
        }
        spec.validate()?;
        Ok(spec)
    }

    /// Lifetime options.
    pub fn options(&self) -> LifetimeOptions {
        LifetimeOptions {
            max_cycles: self.max_cycles,
        }
    }
}

/// Output format selection.
#[derive(clap::Args, Debug, Clone)]
pub struct OutputArgs {
    /// Output format: a table for people, csv or json for programs.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
    /// Also write the paper's figure for this command as an SVG file.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
}
