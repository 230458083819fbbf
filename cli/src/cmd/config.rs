//! `eaplan config --default`: the built-in scenario as TOML.

use ea_model::params::ScenarioSpec;

use crate::error::CliError;

/// Arguments of `eaplan config`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Print the built-in default scenario (E-Fan, 80 Ah, Table 3 fade laws).
    #[arg(long, required = true)]
    pub default: bool,
}

/// Runs `eaplan config`.
pub fn run(_args: &Args) -> Result<String, CliError> {
    let mut s = String::from(
        "# eaplan scenario file: Paek, Kim & Raj (Tables 1-3): E-Fan, 80 Ah pack, three fade laws.\n\
         # Units are in the key names. law = \"linear\" | \"sqrt\" | \"sqrt-exp\".\n\
         # battery.one_c_current_a (optional) defaults to capacity_ah / 1 h.\n\n",
    );
    s.push_str(&ea_sweep::config::to_toml(&ScenarioSpec::default()));
    Ok(s)
}
