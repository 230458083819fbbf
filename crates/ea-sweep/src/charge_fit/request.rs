//! `charge fit` as one request (`eaplan charge fit`, `eaplan.charge_fit`): the files are read
//! here (regular files of at most [`ea_io::MAX_CHARGE_DATA_BYTES`]), the fit runs, and the
//! answer carries its inputs, its JSON sections, its rows and its warnings, worded once for
//! both front ends.

use std::path::{Path, PathBuf};

use serde::Serialize;
use serde_json::{Value, json};

use super::{
    ChargeExponentFit, ChargeRecord, ChargeResistanceFit, ChargedCell, RESISTANCE_RANGE_OHM,
    fit_charge_exponent, fit_charge_resistance, read_charge_records, read_charged_cells,
};
use crate::Error;
use crate::fade_fit::Spelling;

/// What to fit: timed charges of one cell (`records` with its `cell`: the charge resistance)
/// or capacity checks of cells charged at different rates (`cells`: the charge exponent).
#[derive(Debug, Clone, PartialEq)]
pub struct ChargeFitRequest {
    /// Timed CC-CV charges of one cell (CSV, [`read_charge_records`]).
    pub records: Option<PathBuf>,
    /// The cell the records charged (a cell file of `discharge fit`).
    pub cell: Option<PathBuf>,
    /// The charge voltage to which the cell's capacity was measured, V.
    pub full_voltage_v: f64,
    /// The 1C current of the cell, A (`None`: its capacity in Ah, per hour).
    pub one_c_a: Option<f64>,
    /// Capacity checks of cells charged at different rates (CSV, [`read_charged_cells`]).
    pub cells: Option<PathBuf>,
    /// The reference charge rate of the exponent, C.
    pub c_ref: f64,
    /// How errors name the options.
    pub spelling: Spelling,
}

impl Default for ChargeFitRequest {
    fn default() -> Self {
        Self {
            records: None,
            cell: None,
            full_voltage_v: 4.2,
            one_c_a: None,
            cells: None,
            c_ref: 1.0,
            spelling: Spelling::Flags,
        }
    }
}

impl ChargeFitRequest {
    /// Option `key` in the request's spelling (`one_c_a` or `--one-c-a`).
    fn name(&self, key: &str) -> String {
        match self.spelling {
            Spelling::Keywords => key.to_string(),
            Spelling::Flags => format!("--{}", self.field(key)),
        }
    }

    /// The field `key` of a range message (`one_c_a` or `one-c-a`).
    fn field(&self, key: &str) -> String {
        match self.spelling {
            Spelling::Keywords => key.to_string(),
            Spelling::Flags => key.replace('_', "-"),
        }
    }
}

/// One record of a charge-resistance fit: the measured and the model's time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChargeRecordRow {
    /// Record number, from 1.
    pub record: usize,
    /// CC rate, C.
    pub c_rate: f64,
    /// CV ceiling, V.
    pub cv_voltage_v: f64,
    /// Fresh-cell depth at the start, mAh.
    pub start_depth_mah: f64,
    /// Measured time, s.
    pub time_s: f64,
    /// The model's time, s.
    pub model_s: f64,
    /// The model's error, percent of the measured time.
    pub error_pct: f64,
}

/// One cell of a charge-exponent fit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChargedCellRow {
    /// Cell name.
    pub cell: String,
    /// CC charge rate, C.
    pub c_rate: f64,
    /// Capacity checks after the first.
    pub checks: usize,
    /// The factor `(c / c_ref)^k` the charge term puts on the cell's stress.
    pub factor: f64,
}

/// The answer of a [`ChargeFitRequest`].
#[derive(Debug, Clone, PartialEq)]
pub enum ChargeFitAnswer {
    /// The charge resistance from timed charges.
    Resistance {
        /// The records file, as given.
        records: String,
        /// The cell file, as given.
        cell: String,
        /// The charge voltage, V.
        full_voltage_v: f64,
        /// The 1C current used, A.
        one_c_a: f64,
        /// The fit.
        fit: ChargeResistanceFit,
        /// Per record.
        rows: Vec<ChargeRecordRow>,
        /// What the fit leaves open.
        warnings: Vec<String>,
    },
    /// The charge exponent from cells charged at different rates.
    Exponent {
        /// The cells file, as given.
        cells: String,
        /// The fit (its `c_ref` is the reference rate).
        fit: ChargeExponentFit,
        /// Per cell.
        rows: Vec<ChargedCellRow>,
        /// What the fit leaves open.
        warnings: Vec<String>,
    },
}

/// Reads a charge data file (regular, at most [`ea_io::MAX_CHARGE_DATA_BYTES`]).
fn read(path: &Path, what: &str) -> Result<String, Error> {
    Ok(ea_io::read_regular_to_string(
        path,
        what,
        ea_io::MAX_CHARGE_DATA_BYTES,
    )?)
}

/// Runs a charge fit: reads the files, fits, words the warnings.
///
/// # Errors
/// Neither or both of `records` and `cells`, `records` without `cell`, a file that cannot be
/// read (naming it), a value out of range (naming the option, its unit and the range), or a fit
/// that fails.
pub fn fit(req: &ChargeFitRequest) -> Result<ChargeFitAnswer, Error> {
    match (&req.records, &req.cells) {
        (Some(r), None) => fit_records(req, r),
        (None, Some(c)) => fit_cells(req, c),
        (Some(_), Some(_)) => Err(Error::invalid(
            req.name("cells"),
            format!(
                "give {} or {}, not both",
                req.name("records"),
                req.name("cells")
            ),
        )),
        (None, None) => Err(Error::invalid(
            "data",
            format!(
                "give {} FILE.csv or {} FILE.csv",
                req.name("records"),
                req.name("cells")
            ),
        )),
    }
}

fn fit_records(req: &ChargeFitRequest, path: &Path) -> Result<ChargeFitAnswer, Error> {
    let cell_path = req.cell.as_deref().ok_or_else(|| {
        Error::invalid(
            req.name("cell"),
            format!(
                "{} needs {} cell.json",
                req.name("records"),
                req.name("cell")
            ),
        )
    })?;
    let cell = ea_io::load_cell_file(cell_path)?.validate()?;
    let one_c = match req.one_c_a {
        Some(v) => ea_model::error::in_range(&req.field("one_c_a"), v, "A", 1e-6, 1e6)?,
        None => cell.capacity_mah() / 1000.0,
    };
    let name = path.display().to_string();
    let records = read_charge_records(&read(path, "records")?, &name, req.full_voltage_v)?;
    let fit = fit_charge_resistance(&cell, req.full_voltage_v, one_c, &records)?;
    let rows = record_rows(&records, &fit);
    Ok(ChargeFitAnswer::Resistance {
        records: name,
        cell: cell_path.display().to_string(),
        full_voltage_v: req.full_voltage_v,
        one_c_a: one_c,
        warnings: resistance_warnings(&fit, records.len()),
        fit,
        rows,
    })
}

fn record_rows(records: &[ChargeRecord], fit: &ChargeResistanceFit) -> Vec<ChargeRecordRow> {
    records
        .iter()
        .zip(fit.model_s.iter().zip(&fit.rel_error))
        .enumerate()
        .map(|(k, (r, (m, e)))| ChargeRecordRow {
            record: k + 1,
            c_rate: r.charge.c_rate,
            cv_voltage_v: r.charge.cv_voltage_v,
            start_depth_mah: r.start_depth_mah,
            time_s: r.time_s,
            model_s: *m,
            error_pct: 100.0 * e,
        })
        .collect()
}

/// What the resistance fit leaves open, worded once.
fn resistance_warnings(fit: &ChargeResistanceFit, records: usize) -> Vec<String> {
    let mut w = Vec::new();
    if records == 1 {
        w.push(
            "one charge record: R_ch matches its time exactly and has no standard error; the \
             model's error shows only on charges it was not fitted to"
                .to_string(),
        );
    }
    let (lo, hi) = RESISTANCE_RANGE_OHM;
    if fit.resistance_ohm < lo * 1.01 || fit.resistance_ohm > hi * 0.99 {
        w.push(format!(
            "R_ch = {:.4e} ohm is at the edge of the searched range {lo:e} to {hi:e} ohm: the \
             optimum may lie outside it",
            fit.resistance_ohm
        ));
    }
    w
}

fn fit_cells(req: &ChargeFitRequest, path: &Path) -> Result<ChargeFitAnswer, Error> {
    let (lo, hi) = ea_model::charge::C_RATE_RANGE;
    let c_ref = ea_model::error::in_range(&req.field("c_ref"), req.c_ref, "C", lo, hi)?;
    let name = path.display().to_string();
    let cells = read_charged_cells(&read(path, "cells")?, &name)?;
    let fit = fit_charge_exponent(&cells, c_ref)?;
    let rows = cells
        .iter()
        .map(|c| ChargedCellRow {
            cell: c.name.clone(),
            c_rate: c.c_rate,
            checks: c.checks.iter().filter(|x| x.0 > 0.0).count(),
            factor: (c.c_rate / c_ref).powf(fit.k),
        })
        .collect();
    Ok(ChargeFitAnswer::Exponent {
        cells: name,
        warnings: exponent_warnings(&fit, &cells),
        fit,
        rows,
    })
}

/// What the exponent fit leaves open, worded once.
fn exponent_warnings(f: &ChargeExponentFit, cells: &[ChargedCell]) -> Vec<String> {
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

impl ChargeFitAnswer {
    /// What the fit leaves open (also on stderr and in the JSON `warnings`).
    pub fn warnings(&self) -> &[String] {
        match self {
            Self::Resistance { warnings, .. } | Self::Exponent { warnings, .. } => warnings,
        }
    }

    /// The JSON `inputs`.
    pub fn json_inputs(&self) -> Value {
        match self {
            Self::Resistance {
                records,
                cell,
                full_voltage_v,
                one_c_a,
                ..
            } => json!({ "records": records, "cell": cell,
                         "full_voltage_v": full_voltage_v, "one_c_a": one_c_a }),
            Self::Exponent { cells, fit, .. } => json!({ "cells": cells, "c_ref": fit.c_ref }),
        }
    }

    /// The JSON sections after `inputs`: `fit` and `results` (per record or cell).
    pub fn json_sections(&self) -> Vec<(&'static str, Value)> {
        let (fit, results) = match self {
            Self::Resistance { fit, rows, .. } => (
                json!({
                    "resistance_ohm": fit.resistance_ohm,
                    "resistance_se_ohm": fit.resistance_se_ohm,
                    "rmse_log": fit.rmse_log,
                    "aic": fit.aic_bic.map(|x| x.0),
                    "bic": fit.aic_bic.map(|x| x.1),
                    "records": rows.len(),
                }),
                serde_json::to_value(rows),
            ),
            Self::Exponent { fit: f, rows, .. } => (
                json!({
                    "k": f.k, "k_se": f.k_se, "a": f.a, "a_se": f.a_se, "c_ref": f.c_ref,
                    "points": f.points, "rmse": f.rmse, "rmse_without": f.rmse_without,
                    "aic": f.aic.0, "aic_without": f.aic.1,
                    "bic": f.bic.0, "bic_without": f.bic.1,
                    "c_rate_range": f.c_rate_range,
                }),
                serde_json::to_value(rows),
            ),
        };
        vec![("fit", fit), ("results", results.unwrap_or(Value::Null))]
    }

    /// The scenario-file line of the fit, with a comment line above naming the data: `[pack]
    /// charge_resistance_ohm = …` or `[[fade]] charge = { k, c_ref, c_rate }`.
    pub fn toml(&self) -> String {
        match self {
            Self::Resistance {
                records, fit, rows, ..
            } => format!(
                "# eaplan charge fit --records {records}: R_ch = {:.4e} ± {} ohm on {} \
                 charges\ncharge_resistance_ohm = {:.6}\n",
                fit.resistance_ohm,
                resistance_se(fit),
                rows.len(),
                fit.resistance_ohm
            ),
            Self::Exponent { cells, fit: f, .. } => format!(
                "# eaplan charge fit --cells {cells}: k = {:.4} ± {:.4} on {} checks (AIC {:.1} \
                 with, {:.1} without; BIC {:.1}, {:.1})\n{}\n",
                f.k,
                f.k_se,
                f.points,
                f.aic.0,
                f.aic.1,
                f.bic.0,
                f.bic.1,
                charge_line(f)
            ),
        }
    }
}

/// The standard error of `R_ch` in words: `none (one record)` or `1.2345e-2`.
pub fn resistance_se(fit: &ChargeResistanceFit) -> String {
    fit.resistance_se_ohm
        .map_or_else(|| "none (one record)".to_string(), |s| format!("{s:.4e}"))
}

/// The `[[fade]] charge = { k, c_ref, c_rate }` line of an exponent fit.
pub fn charge_line(f: &ChargeExponentFit) -> String {
    use ea_model::error::fmt_short;
    format!(
        "charge = {{ k = {:.4}, c_ref = {}, c_rate = [{}, {}] }}",
        f.k,
        fmt_short(f.c_ref),
        fmt_short(f.c_rate_range[0]),
        fmt_short(f.c_rate_range[1])
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_request_names_its_options_in_its_spelling() {
        let none = ChargeFitRequest::default();
        assert_eq!(
            fit(&none).unwrap_err().to_string(),
            "invalid data: give --records FILE.csv or --cells FILE.csv"
        );
        let py = ChargeFitRequest {
            records: Some("r.csv".into()),
            spelling: Spelling::Keywords,
            ..ChargeFitRequest::default()
        };
        assert_eq!(
            fit(&py).unwrap_err().to_string(),
            "invalid cell: records needs cell cell.json"
        );
        let c_ref = ChargeFitRequest {
            cells: Some("c.csv".into()),
            c_ref: 0.0,
            spelling: Spelling::Keywords,
            ..ChargeFitRequest::default()
        };
        let e = fit(&c_ref).unwrap_err();
        assert_eq!(e.kind(), crate::ErrorKind::BadInput);
        assert!(
            e.to_string().contains("c_ref") && !e.to_string().contains("--"),
            "{e}"
        );
        let missing = ChargeFitRequest {
            cells: Some("/nonexistent/cells.csv".into()),
            ..ChargeFitRequest::default()
        };
        let e = fit(&missing).unwrap_err();
        assert_eq!(e.kind(), crate::ErrorKind::BadInput);
        assert!(e.to_string().contains("/nonexistent/cells.csv"), "{e}");
    }
}
