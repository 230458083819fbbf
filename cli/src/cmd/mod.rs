//! One module per subcommand: its clap arguments and its `run`.

pub mod charge;
pub mod config;
pub mod discharge;
pub mod fade;
pub mod fleet;
pub mod fleet_report;
pub mod lifetime;
pub mod optimize;
pub mod sweep;
