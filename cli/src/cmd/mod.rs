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

/// The arguments of a command group (`eaplan charge`, `eaplan discharge`): its subcommand.
#[derive(clap::Args, Debug)]
pub struct Group<C: clap::Subcommand> {
    /// The subcommand and its arguments.
    #[command(subcommand)]
    pub command: C,
}
