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
//! Errors are exit 2 with one line naming the file and line, worded by the library; warnings go
//! to stderr and into the JSON `warnings`.

use std::path::{Path, PathBuf};

use ea_sweep::charge_fit::{
    ChargeExponentFit, fit_charge_exponent, fit_charge_resistance, read_charge_records,
    read_charged_cells,
};
use serde::Serialize;
use serde_json::json;

use crate::error::CliError;
use crate::output;

/// Largest charge-record or capacity-check file read, bytes.
const MAX_BYTES: u64 = 64 * 1024 * 1024;

/// Arguments of `eaplan charge`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    pub command: Command,
}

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
    match &a.command {
        Command::Fit(f) => match (&f.records, &f.cells) {
            (Some(r), _) => fit_records(f, r),
            (None, Some(c)) => fit_cells(c, f.c_ref, f.format),
            (None, None) => Err(CliError::usage(
                "give --records FILE.csv or --cells FILE.csv",
            )),
        },
    }
}

fn read(path: &Path, what: &str) -> Result<String, CliError> {
    Ok(ea_io::read_regular_to_string(path, what, MAX_BYTES).map_err(ea_sweep::Error::from)?)
}

#[derive(Serialize)]
struct RecordRow {
    record: usize,
    c_rate: f64,
    cv_voltage_v: f64,
    start_depth_mah: f64,
    time_s: f64,
    model_s: f64,
    error_pct: f64,
}

fn fit_records(a: &FitArgs, path: &Path) -> Result<String, CliError> {
    let cell_path = a
        .cell
        .as_deref()
        .ok_or_else(|| CliError::usage("--records needs --cell cell.json"))?;
    let cell = ea_io::load_cell_file(cell_path)
        .map_err(ea_sweep::Error::from)?
        .validate()?;
    let one_c = match a.one_c_a {
        Some(v) => ea_model::error::in_range("one-c-a", v, "A", 1e-6, 1e6)?,
        None => cell.capacity_mah() / 1000.0,
    };
    let name = path.display().to_string();
    let records = read_charge_records(&read(path, "records")?, &name, a.full_voltage)?;
    let fit = fit_charge_resistance(&cell, a.full_voltage, one_c, &records)?;
    if records.len() == 1 {
        output::warn(
            "one charge record: R_ch matches its time exactly and has no standard error; the \
             model's error shows only on charges it was not fitted to",
        );
    }
    let (lo, hi) = ea_sweep::charge_fit::RESISTANCE_RANGE_OHM;
    if fit.resistance_ohm < lo * 1.01 || fit.resistance_ohm > hi * 0.99 {
        output::warn(format!(
            "R_ch = {:.4e} ohm is at the edge of the searched range {lo:e} to {hi:e} ohm: the \
             optimum may lie outside it",
            fit.resistance_ohm
        ));
    }
    let rows: Vec<RecordRow> = records
        .iter()
        .zip(fit.model_s.iter().zip(&fit.rel_error))
        .enumerate()
        .map(|(k, (r, (m, e)))| RecordRow {
            record: k + 1,
            c_rate: r.charge.c_rate,
            cv_voltage_v: r.charge.cv_voltage_v,
            start_depth_mah: r.start_depth_mah,
            time_s: r.time_s,
            model_s: *m,
            error_pct: 100.0 * e,
        })
        .collect();
    let se = fit
        .resistance_se_ohm
        .map_or_else(|| "none (one record)".to_string(), |s| format!("{s:.4e}"));
    Ok(match a.format {
        ChargeFormat::Toml => format!(
            "# eaplan charge fit --records {name}: R_ch = {:.4e} ± {se} ohm on {} charges\n\
             charge_resistance_ohm = {:.6}\n",
            fit.resistance_ohm,
            records.len(),
            fit.resistance_ohm
        ),
        ChargeFormat::Json => output::json_document(
            "charge fit",
            json!({ "records": name, "cell": cell_path.display().to_string(),
                    "full_voltage_v": a.full_voltage, "one_c_a": one_c }),
            vec![
                (
                    "fit",
                    json!({
                        "resistance_ohm": fit.resistance_ohm,
                        "resistance_se_ohm": fit.resistance_se_ohm,
                        "rmse_log": fit.rmse_log,
                        "aic": fit.aic_bic.map(|x| x.0),
                        "bic": fit.aic_bic.map(|x| x.1),
                        "records": records.len(),
                    }),
                ),
                (
                    "results",
                    serde_json::to_value(&rows).map_err(|e| CliError::internal(e.to_string()))?,
                ),
            ],
        )?,
        ChargeFormat::Table => {
            let ic = fit.aic_bic.map_or_else(
                || "AIC/BIC none (no residual)".to_string(),
                |(a, b)| format!("AIC {a:.2}, BIC {b:.2}"),
            );
            let mut s = format!(
                "Charge resistance R_ch = {:.4e} ohm (standard error {se}) on {} charges: RMSE of ln t {:.4}, {ic}.\n\n",
                fit.resistance_ohm,
                records.len(),
                fit.rmse_log
            );
            s.push_str(&output::table(&rows)?);
            s
        }
    })
}

#[derive(Serialize)]
struct CellRow<'a> {
    cell: &'a str,
    c_rate: f64,
    checks: usize,
    factor: f64,
}

/// `charge fit --cells` and `fade fit --stress-charge`: the pooled charge exponent.
pub fn fit_cells(path: &Path, c_ref: f64, format: ChargeFormat) -> Result<String, CliError> {
    let c_ref = ea_model::error::in_range(
        "c-ref",
        c_ref,
        "C",
        ea_model::charge::C_RATE_RANGE.0,
        ea_model::charge::C_RATE_RANGE.1,
    )?;
    let name = path.display().to_string();
    let cells = read_charged_cells(&read(path, "cells")?, &name)?;
    let f = fit_charge_exponent(&cells, c_ref)?;
    for w in exponent_warnings(&f, &cells) {
        output::warn(w);
    }
    let rows: Vec<CellRow> = cells
        .iter()
        .map(|c| CellRow {
            cell: &c.name,
            c_rate: c.c_rate,
            checks: c.checks.iter().filter(|x| x.0 > 0.0).count(),
            factor: (c.c_rate / c_ref).powf(f.k),
        })
        .collect();
    let line = format!(
        "charge = {{ k = {:.4}, c_ref = {}, c_rate = [{}, {}] }}",
        f.k,
        ea_model::error::fmt_short(c_ref),
        ea_model::error::fmt_short(f.c_rate_range[0]),
        ea_model::error::fmt_short(f.c_rate_range[1])
    );
    Ok(match format {
        ChargeFormat::Toml => format!(
            "# eaplan charge fit --cells {name}: k = {:.4} ± {:.4} on {} checks (AIC {:.1} with, {:.1} without; BIC {:.1}, {:.1})\n{line}\n",
            f.k, f.k_se, f.points, f.aic.0, f.aic.1, f.bic.0, f.bic.1
        ),
        ChargeFormat::Json => output::json_document(
            "charge fit",
            json!({ "cells": name, "c_ref": c_ref }),
            vec![
                (
                    "fit",
                    json!({
                        "k": f.k, "k_se": f.k_se, "a": f.a, "a_se": f.a_se, "c_ref": f.c_ref,
                        "points": f.points, "rmse": f.rmse, "rmse_without": f.rmse_without,
                        "aic": f.aic.0, "aic_without": f.aic.1,
                        "bic": f.bic.0, "bic_without": f.bic.1,
                        "c_rate_range": f.c_rate_range,
                    }),
                ),
                (
                    "results",
                    serde_json::to_value(&rows).map_err(|e| CliError::internal(e.to_string()))?,
                ),
            ],
        )?,
        ChargeFormat::Table => {
            let mut s = format!(
                "Charge exponent k = {:.4} ± {:.4} (1 − SOH = A (c/{})^k √n, A = {:.4e} ± {:.1e}) on {} checks of {} cells: RMSE {:.4} (without the term {:.4}); AIC {:.2} vs {:.2} without, BIC {:.2} vs {:.2}: {}.\n{line}\n\n",
                f.k,
                f.k_se,
                ea_model::error::fmt_short(c_ref),
                f.a,
                f.a_se,
                f.points,
                cells.len(),
                f.rmse,
                f.rmse_without,
                f.aic.0,
                f.aic.1,
                f.bic.0,
                f.bic.1,
                preference(&f)
            );
            s.push_str(&output::table(&rows)?);
            s
        }
    })
}

/// Which model the criteria prefer, in words.
fn preference(f: &ChargeExponentFit) -> &'static str {
    match (f.aic.0 < f.aic.1, f.bic.0 < f.bic.1) {
        (true, true) => "both criteria prefer the charge term",
        (false, false) => "both criteria prefer no charge term",
        _ => "the criteria disagree",
    }
}

/// What the exponent fit leaves open, worded once.
fn exponent_warnings(
    f: &ChargeExponentFit,
    cells: &[ea_sweep::charge_fit::ChargedCell],
) -> Vec<String> {
    let mut w = Vec::new();
    if f.k.abs() < 2.0 * f.k_se {
        w.push(format!(
            "k = {:.4} is within two standard errors ({:.4}) of 0: the checks do not tell the \
             charge rates apart",
            f.k, f.k_se
        ));
    }
    let one_per_rate = cells
        .iter()
        .all(|c| cells.iter().filter(|d| d.c_rate == c.c_rate).count() == 1);
    if one_per_rate {
        w.push(
            "one cell per charge rate: k also carries the cells' own spread (replicas of one \
             protocol can differ by tens of percent in life)"
                .to_string(),
        );
    }
    w
}
