//! `eaplan charge fit` (issue 20): the charge model's parameters from data, through
//! `ea_sweep::charge_fit`.
//!
//! * `--records FILE.csv --cell cell.json`: the charge resistance `R_ch` (the charge time's one
//!   parameter, `[pack] charge_resistance_ohm`) from timed CC-CV charges of one cell, with its
//!   standard error, the model's time and error per charge, RMSE of `ln t`, AIC and BIC;
//! * `--cells FILE.csv` (also `eaplan fade fit --stress-charge FILE.csv`): the charge exponent
//!   `k` of `[[fade]] charge = { k, c_ref, c_rate }` from the capacity checks of cells charged at
//!   different rates, with its standard error and AIC/BIC against no charge term.
//!
//! The library reads the files and words every error (exit 2, one line naming the file and
//! line) and warning (stderr and the JSON `warnings`); this module is flags → request → render.

use std::path::{Path, PathBuf};

use ea_sweep::charge_fit::{ChargeExponentFit, ChargeFitAnswer, ChargeFitRequest};

use crate::error::CliError;
use crate::output;

/// Arguments of `eaplan charge`.
pub type Args = super::Group<Command>;

/// The charge subcommands.
#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// Fit the charge resistance to timed charges (--records) or the charge exponent of the
    /// fade to cells charged at different rates (--cells).
    Fit(FitArgs),
}

/// Output of `charge fit`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ChargeFormat {
    /// A human summary.
    Table,
    /// JSON: `fit`, `results` (per record or cell), `warnings`.
    Json,
    /// The TOML line for a scenario file (`[pack] charge_resistance_ohm = …` or
    /// `[[fade]] charge = { … }`).
    Toml,
}

/// Arguments of `eaplan charge fit`.
#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("data").required(true).args(["records", "cells"])))]
pub struct FitArgs {
    /// Timed CC-CV charges of one cell (CSV): `c_rate` (C), `start_depth_mah`, `time_s`,
    /// optional `cv_voltage_v` and `cv_cutoff_c`.
    #[arg(long, value_name = "FILE.csv", requires = "cell")]
    pub records: Option<PathBuf>,
    /// The cell the records charged (a file written by `eaplan discharge fit`).
    #[arg(long, value_name = "cell.json")]
    pub cell: Option<PathBuf>,
    /// The charge voltage to which the cell's capacity was measured, e.g. `4.2V`.
    #[arg(long, default_value = "4.2V", value_parser = crate::units::voltage_v, value_name = "V")]
    pub full_voltage: f64,
    /// The 1C current of the cell, A [default: its capacity in Ah, per hour].
    #[arg(long, value_name = "A")]
    pub one_c_a: Option<f64>,
    /// Capacity checks of cells charged at different CC rates (CSV): `cell_id`, `c_rate`,
    /// `missions_before_rpt`, `capacity_fraction` (or the CMU `rpt_capacity.csv`).
    #[arg(long, value_name = "FILE.csv", conflicts_with_all = ["records", "cell"])]
    pub cells: Option<PathBuf>,
    /// The reference charge rate of the exponent, C (the factor is 1 there).
    #[arg(long, default_value_t = 1.0, value_name = "C")]
    pub c_ref: f64,
    /// Output format.
    #[arg(long, value_enum, default_value = "table")]
    pub format: ChargeFormat,
}

/// Runs `eaplan charge …`.
pub fn run(a: &Args) -> Result<String, CliError> {
    let Command::Fit(f) = &a.command;
    let req = ChargeFitRequest {
        records: f.records.clone(),
        cell: f.cell.clone(),
        full_voltage_v: f.full_voltage,
        one_c_a: f.one_c_a,
        cells: f.cells.clone(),
        c_ref: f.c_ref,
        ..ChargeFitRequest::default()
    };
    render(&ea_sweep::charge_fit::fit(&req)?, f.format)
}

/// `charge fit --cells` and `fade fit --stress-charge`: the pooled charge exponent.
pub fn fit_cells(path: &Path, c_ref: f64, format: ChargeFormat) -> Result<String, CliError> {
    let req = ChargeFitRequest {
        cells: Some(path.to_path_buf()),
        c_ref,
        ..ChargeFitRequest::default()
    };
    render(&ea_sweep::charge_fit::fit(&req)?, format)
}

/// The answer in `format`; its warnings on stderr (and so in the JSON `warnings`).
fn render(answer: &ChargeFitAnswer, format: ChargeFormat) -> Result<String, CliError> {
    for w in answer.warnings() {
        output::warn(w.as_str());
    }
    Ok(match format {
        ChargeFormat::Toml => answer.toml(),
        ChargeFormat::Json => {
            output::json_document("charge fit", answer.json_inputs(), answer.json_sections())?
        }
        ChargeFormat::Table => {
            let (mut s, table) = match answer {
                ChargeFitAnswer::Resistance { fit, rows, .. } => {
                    (resistance_summary(fit, rows.len()), output::table(rows)?)
                }
                ChargeFitAnswer::Exponent { fit, rows, .. } => {
                    (exponent_summary(fit, rows.len()), output::table(rows)?)
                }
            };
            s.push_str(&table);
            s
        }
    })
}

fn resistance_summary(fit: &ea_sweep::charge_fit::ChargeResistanceFit, records: usize) -> String {
    let ic = fit.aic_bic.map_or_else(
        || "AIC/BIC none (no residual)".to_string(),
        |(a, b)| format!("AIC {a:.2}, BIC {b:.2}"),
    );
    format!(
        "Charge resistance R_ch = {:.4e} ohm (standard error {}) on {records} charges: RMSE of \
         ln t {:.4}, {ic}.\n\n",
        fit.resistance_ohm,
        ea_sweep::charge_fit::resistance_se(fit),
        fit.rmse_log
    )
}

fn exponent_summary(f: &ChargeExponentFit, cells: usize) -> String {
    format!(
        "Charge exponent k = {:.4} ± {:.4} (1 − SOH = A (c/{})^k √n, A = {:.4e} ± {:.1e}) on {} \
         checks of {cells} cells: RMSE {:.4} (without the term {:.4}); AIC {:.2} vs {:.2} \
         without, BIC {:.2} vs {:.2}: {}.\n{}\n\n",
        f.k,
        f.k_se,
        ea_model::error::fmt_short(f.c_ref),
        f.a,
        f.a_se,
        f.points,
        f.rmse,
        f.rmse_without,
        f.aic.0,
        f.aic.1,
        f.bic.0,
        f.bic.1,
        preference(f),
        ea_sweep::charge_fit::charge_line(f)
    )
}

/// Which model the criteria prefer, in words.
fn preference(f: &ChargeExponentFit) -> &'static str {
    match (f.aic.0 < f.aic.1, f.bic.0 < f.bic.1) {
        (true, true) => "both criteria prefer the charge term",
        (false, false) => "both criteria prefer no charge term",
        _ => "the criteria disagree",
    }
}
