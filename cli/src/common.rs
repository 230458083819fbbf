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
    /// Voltage-aware pack: cells in series and parallel, e.g. `68s16p` (needs `--cell`). Each
    /// flight then draws constant power and its current follows the pack voltage.
    #[arg(long, value_parser = units::pack_layout, value_name = "SsPp", requires = "cell")]
    pub pack: Option<(u32, u32)>,
    /// Cell model of the pack: a cell file from `eaplan discharge fit`, or a built-in cell
    /// (`electrify-1300`).
    #[arg(long, value_name = "CELL.json|PRESET", requires = "pack")]
    pub cell: Option<String>,
    /// Cell cutoff voltage of the pack, e.g. `2.5V`: a flight may not discharge a cell below it.
    #[arg(long, allow_hyphen_values = true, value_parser = units::voltage_v, value_name = "VOLTAGE", requires = "pack")]
    pub cutoff_voltage: Option<f64>,
}

impl ScenarioArgs {
    /// The resolved spec: the file or the presets, the selected scenarios, the capacity.
    pub fn resolve(&self) -> Result<ScenarioSpec, CliError> {
        let mut spec = match &self.config {
            Some(path) => {
                if !path.is_file() {
                    return Err(CliError::usage(format!(
                        "cannot read --config {}: no such file",
                        path.display()
                    )));
                }
                ea_sweep::config::load_file(path)?
            }
            None => ScenarioSpec::default(),
        };
        spec.select_fades(&self.scenario)?;
        if let (Some((series, parallel)), Some(cell)) = (self.pack, &self.cell) {
            let cell_spec = if std::path::Path::new(cell).is_file() {
                ea_sweep::discharge::load_cell_file(std::path::Path::new(cell))
                    .map_err(|e| CliError::usage(e.to_string()))?
            } else {
                ea_model::discharge::presets::cell(cell).map_err(|_| {
                    CliError::usage(format!(
                        "--cell {cell}: no such cell file, and not a built-in cell (expected a file or one of {})",
                        ea_model::discharge::presets::CELLS.join(", ")
                    ))
                })?
            };
            let mut pack = ea_model::pack::PackSpec::with_cell(series, parallel, cell_spec);
            pack.cutoff_voltage_v = self.cutoff_voltage;
            spec.pack = Some(pack);
        }
        if let Some(c) = self.capacity {
            spec.set_capacity_ah(c).map_err(|_| {
                CliError::usage(
                    "--capacity cannot be combined with a pack: its capacity is parallel × cell capacity",
                )
            })?;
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
    #[arg(long, value_name = "FILE.svg", value_parser = crate::figures::svg_path)]
    pub plot: Option<PathBuf>,
}
