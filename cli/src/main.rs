//! `eaplan` — battery-life planning of electric-aircraft fleets.
//!
//! A thin binary over `ea-model` and `ea-sweep`: it parses arguments (values with units), calls
//! the library, and renders tables, CSV or JSON. See `eaplan --help`.

mod cmd;
mod common;
mod error;
mod figures;
mod output;
mod plot;
mod units;

use std::io::Write;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::error::{CliError, EXIT_USAGE};

/// Battery-life planning for electric aircraft: cruise speed, battery choice and lifetime, from
/// the physics of Paek, Kim & Raj (drag polar, Li-ion fade laws) and Traub (constant-power
/// discharge).
#[derive(Parser, Debug)]
#[command(name = "eaplan", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Fly one lifetime at constant speed and print the per-cycle history (Figs. 3 and 5; with
    /// --mission uam the per-flight DOD history of Fig. 6(b)).
    Lifetime(cmd::lifetime::Args),
    /// Total lifetime endurance and range over a speed range (Figs. 2 and 4).
    Sweep(cmd::sweep::Args),
    /// The cruise speed that maximises total lifetime endurance or range; with --mission uam,
    /// which battery gives the most flights of a fixed leg at which speed (Fig. 6(a)).
    Optimize(cmd::optimize::Args),
    /// Print the built-in scenario as a TOML file that `--config` accepts.
    Config(cmd::config::Args),
    /// Constant-power discharge from constant-current curves (Traub): fit a cell, simulate.
    Discharge(cmd::discharge::Args),
    /// A whole fleet over years: packs bought and when, spares, stock-outs, cost per km; the
    /// speed and battery per route and group that make it lowest.
    Fleet(cmd::fleet::Args),
}

fn run(cli: Cli) -> Result<String, CliError> {
    match cli.command {
        Command::Lifetime(a) => cmd::lifetime::run(&a),
        Command::Sweep(a) => cmd::sweep::run(&a),
        Command::Optimize(a) => cmd::optimize::run(&a),
        Command::Config(a) => cmd::config::run(&a),
        Command::Discharge(a) => cmd::discharge::run(&a),
        Command::Fleet(a) => cmd::fleet::run(&a),
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind::*;
            return match e.kind() {
                DisplayHelp | DisplayVersion => {
                    let _ = e.print();
                    ExitCode::SUCCESS
                }
                DisplayHelpOnMissingArgumentOrSubcommand => {
                    let _ = e.print();
                    ExitCode::from(EXIT_USAGE as u8)
                }
                _ => {
                    // clap's message is several lines (usage, hint); keep its first paragraph,
                    // which names the argument, the value and what was expected, as one line.
                    let text = e.render().to_string();
                    let head: Vec<&str> = text
                        .lines()
                        .take_while(|l| !l.trim().is_empty())
                        .map(str::trim)
                        .collect();
                    let line = if head.is_empty() {
                        "error: invalid arguments".to_string()
                    } else {
                        head.join(" ")
                    };
                    eprintln!("{line}");
                    ExitCode::from(EXIT_USAGE as u8)
                }
            };
        }
    };
    match run(cli) {
        Ok(out) => {
            let mut stdout = std::io::stdout().lock();
            match stdout
                .write_all(out.as_bytes())
                .and_then(|_| stdout.flush())
            {
                Ok(()) => ExitCode::SUCCESS,
                // `eaplan … | head`: the reader left; that is not an error.
                Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: writing to stdout: {e}");
                    ExitCode::from(1)
                }
            }
        }
        Err(e) => {
            eprintln!("error: {}", e.message);
            ExitCode::from(e.code as u8)
        }
    }
}
