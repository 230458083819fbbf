//! Fits of the charge model of [`ea_model::charge`] (issue 20).
//!
//! # The charge resistance
//!
//! [`fit_charge_resistance`]: the one parameter of the charge time, `R_ch`, from timed CC-CV
//! charges of one cell (each from a known depth), by argmin's Brent method on
//! `S(ln R) = Σ (ln t_model − ln t_measured)²` over `R ∈ [10⁻⁴, 1] Ω`. With one charge it matches
//! that charge's time; the others are then a test of the model.
//!
//! # The charge exponent
//!
//! [`fit_charge_exponent`]: the pooled fit of cells flown on the same mission and charged at
//! different CC rates `c`, with the shared square-root law and the charge rate as covariate,
//!
//! ```text
//! 1 − SOH_c(n) = A · (c / c_ref)^k · √n              (Levenberg–Marquardt, ea-fit)
//! ```
//!
//! on every capacity check after the first (`n > 0`). It reports `k` with its standard error
//! and the AIC/BIC of the fit against the same law without the charge term (`k = 0`,
//! `AIC = m ln(S/m) + 2p`, `BIC = m ln(S/m) + p ln m`). The mission being the same, its discharge
//! stress is in `A`; `(c/c_ref)^k` is then the factor the charge term puts on every flight's
//! stress ([`ea_model::charge::ChargeStress`]). Three cells, one per rate, pin `k` only as far
//! as their cell-to-cell spread allows: the CMU study's three 1C replicas alone flew 573 to 981
//! missions.

use argmin::core::{CostFunction, Executor};
use argmin::solver::brent::BrentOpt;
use ea_fit::{LevenbergMarquardt, Problem};
use ea_model::charge::{CellCharge, Charge, ChargeSpec};
use ea_model::discharge::Cell;

use crate::Error;

mod request;
pub use request::{
    ChargeFitAnswer, ChargeFitRequest, ChargeRecordRow, ChargedCellRow, charge_line, fit,
    resistance_se,
};

/// One timed charge of a cell.
#[derive(Debug, Clone, PartialEq)]
pub struct ChargeRecord {
    /// The charge (rate, ceiling, cutoff; rests are not part of the time).
    pub charge: ChargeSpec,
    /// Fresh-cell depth at the start of the charge, mAh.
    pub start_depth_mah: f64,
    /// How long the CC and CV phases took together, s.
    pub time_s: f64,
}

/// The fitted charge resistance and the model's time of each record.
#[derive(Debug, Clone, PartialEq)]
pub struct ChargeResistanceFit {
    /// `R_ch`, Ω.
    pub resistance_ohm: f64,
    /// Per record, in order: the model's time, s.
    pub model_s: Vec<f64>,
    /// Per record: the model's relative error, `t_model / t_measured − 1`.
    pub rel_error: Vec<f64>,
    /// Standard error of `R_ch`, Ω, from the curvature of `S(ln R)` (`σ² = S/(m − 1)`,
    /// `var ln R = σ² / Σ J²`, `J` the sensitivity of `ln t` to `ln R`): `None` with a single
    /// record (it is matched exactly and leaves no residual).
    pub resistance_se_ohm: Option<f64>,
    /// RMSE of `ln t` (≈ the relative time error).
    pub rmse_log: f64,
    /// `AIC = m ln(S/m) + 2` and `BIC = m ln(S/m) + ln m` of the one-parameter fit: `None`
    /// when the fit leaves no residual (one record).
    pub aic_bic: Option<(f64, f64)>,
}

/// Bounds of the charge resistance searched, Ω.
pub const RESISTANCE_RANGE_OHM: (f64, f64) = (1e-4, 1.0);

struct TimeCost {
    /// Per record: its charge on the cell, start depth (mAh) and measured time (s).
    models: Vec<(CellChargeAt, f64, f64)>,
}

/// A record's charge on the cell, rebuilt with a given resistance.
struct CellChargeAt {
    cell: Cell,
    full_voltage_v: f64,
    charge: Charge,
    one_c_cell_a: f64,
}

impl CellChargeAt {
    fn time(&self, r_ohm: f64, start_mah: f64) -> Result<f64, Error> {
        let c = CellCharge::new(
            &self.cell,
            self.full_voltage_v,
            &self.charge,
            self.one_c_cell_a,
            Some(r_ohm),
        )?;
        c.time(start_mah, 1.0, 0.0)
            .map(|t| t.cc_s + t.cv_s)
            .ok_or_else(|| {
                Error::invalid(
                    "charge",
                    "the cell's rest-voltage curve does not rise towards the top in the hold: \
                     no charge time",
                )
            })
    }
}

impl CostFunction for TimeCost {
    type Param = f64;
    type Output = f64;
    fn cost(&self, ln_r: &f64) -> Result<f64, argmin::core::Error> {
        let r = ln_r.exp();
        let mut s = 0.0;
        for (m, start, t) in &self.models {
            let model = m
                .time(r, *start)
                .map_err(|e| argmin::core::Error::msg(e.to_string()))?;
            s += (model.ln() - t.ln()).powi(2);
        }
        Ok(s)
    }
}

/// Fits the charge resistance of `cell` (capacity measured to `full_voltage_v`, 1C current
/// `one_c_cell_a`) to `records` (see the module docs).
///
/// # Errors
/// No record, a record's charge or time out of range, or a failure of the optimiser.
pub fn fit_charge_resistance(
    cell: &Cell,
    full_voltage_v: f64,
    one_c_cell_a: f64,
    records: &[ChargeRecord],
) -> Result<ChargeResistanceFit, Error> {
    if records.is_empty() {
        return Err(Error::invalid("charge", "no charge record to fit"));
    }
    let mut models = Vec::with_capacity(records.len());
    for (k, r) in records.iter().enumerate() {
        if !(r.time_s.is_finite() && r.time_s > 0.0) {
            return Err(Error::invalid(
                format!("charge[{k}].time_s"),
                format!(
                    "{} s: expected a finite time > 0",
                    ea_model::error::number(r.time_s)
                ),
            ));
        }
        models.push((
            CellChargeAt {
                cell: cell.clone(),
                full_voltage_v,
                charge: r.charge.validate()?,
                one_c_cell_a,
            },
            r.start_depth_mah,
            r.time_s,
        ));
    }
    let (lo, hi) = (RESISTANCE_RANGE_OHM.0.ln(), RESISTANCE_RANGE_OHM.1.ln());
    let cost = TimeCost { models };
    let res = Executor::new(
        cost,
        BrentOpt::new(lo, hi).set_tolerance(f64::EPSILON.sqrt(), 1e-10),
    )
    .configure(|s| s.max_iters(200))
    .run()
    .map_err(|e| Error::Optimizer(e.to_string()))?;
    let ln_r = res
        .state()
        .best_param
        .ok_or_else(|| Error::Optimizer("Brent returned no point".into()))?;
    let r = ln_r.exp();
    let models: Vec<(CellChargeAt, f64, f64)> = records
        .iter()
        .map(|rec| {
            Ok((
                CellChargeAt {
                    cell: cell.clone(),
                    full_voltage_v,
                    charge: rec.charge.validate()?,
                    one_c_cell_a,
                },
                rec.start_depth_mah,
                rec.time_s,
            ))
        })
        .collect::<Result<_, Error>>()?;
    let mut model_s = Vec::with_capacity(records.len());
    let mut rel_error = Vec::with_capacity(records.len());
    let (mut sse, mut jj) = (0.0, 0.0);
    // Central difference of ln t in ln R for the sensitivity.
    const H: f64 = 1e-4;
    for (m, start, t) in &models {
        let tm = m.time(r, *start)?;
        model_s.push(tm);
        rel_error.push(tm / t - 1.0);
        sse += (tm.ln() - t.ln()).powi(2);
        let j = (m.time((ln_r + H).exp(), *start)?.ln() - m.time((ln_r - H).exp(), *start)?.ln())
            / (2.0 * H);
        jj += j * j;
    }
    let n = records.len() as f64;
    let resistance_se_ohm =
        (records.len() > 1 && jj > 0.0).then(|| r * (sse / (n - 1.0) / jj).sqrt());
    let aic_bic = (records.len() > 1 && sse > 0.0).then(|| {
        let l = n * (sse / n).ln();
        (l + 2.0, l + n.ln())
    });
    Ok(ChargeResistanceFit {
        resistance_ohm: r,
        model_s,
        rel_error,
        resistance_se_ohm,
        rmse_log: (sse / n).sqrt(),
        aic_bic,
    })
}

/// The capacity checks of one cell charged at one CC rate.
#[derive(Debug, Clone, PartialEq)]
pub struct ChargedCell {
    /// Name, for messages.
    pub name: String,
    /// CC charge rate, C.
    pub c_rate: f64,
    /// `(missions flown before the check, capacity as a fraction of the first check)`.
    pub checks: Vec<(f64, f64)>,
}

/// The pooled fit of the charge exponent (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct ChargeExponentFit {
    /// `A`, 1/√mission, at `c_ref`.
    pub a: f64,
    /// The exponent `k`.
    pub k: f64,
    /// Standard error of `k`.
    pub k_se: f64,
    /// Standard error of `A`.
    pub a_se: f64,
    /// Reference rate, C.
    pub c_ref: f64,
    /// Checks fitted (`m`).
    pub points: usize,
    /// RMSE of the SOH, with the charge term.
    pub rmse: f64,
    /// RMSE of the SOH, without it.
    pub rmse_without: f64,
    /// AIC with and without the charge term.
    pub aic: (f64, f64),
    /// BIC with and without the charge term.
    pub bic: (f64, f64),
    /// The charge rates of the cells, `[lo, hi]`, C: the envelope of the term.
    pub c_rate_range: [f64; 2],
}

struct Pooled {
    /// `(c/c_ref, √n, 1 − SOH)`.
    rows: Vec<(f64, f64, f64)>,
    with_k: bool,
}

impl Problem for Pooled {
    fn residual_count(&self) -> usize {
        self.rows.len()
    }
    fn residuals(&self, p: &[f64], r: &mut [f64]) {
        let k = if self.with_k { p[1] } else { 0.0 };
        for (r, (c, sn, y)) in r.iter_mut().zip(&self.rows) {
            *r = p[0] * c.powf(k) * sn - y;
        }
    }
}

/// Fits `k` on `cells` (module docs) at the reference rate `c_ref`.
///
/// # Errors
/// Fewer than two distinct charge rates, a check out of range, or a fit that does not determine
/// its parameters.
pub fn fit_charge_exponent(cells: &[ChargedCell], c_ref: f64) -> Result<ChargeExponentFit, Error> {
    let mut rows = Vec::new();
    let mut rates: Vec<f64> = Vec::new();
    for cell in cells {
        if !(cell.c_rate.is_finite() && cell.c_rate > 0.0) {
            return Err(Error::invalid(
                format!("{}.c_rate", cell.name),
                format!(
                    "{} C: expected a finite rate > 0",
                    ea_model::error::number(cell.c_rate)
                ),
            ));
        }
        if !rates.contains(&cell.c_rate) {
            rates.push(cell.c_rate);
        }
        for &(n, soh) in &cell.checks {
            if !(n.is_finite() && n >= 0.0 && soh.is_finite() && soh > 0.0 && soh <= 1.5) {
                return Err(Error::invalid(
                    format!("{}.checks", cell.name),
                    format!(
                        "({}, {}): expected missions >= 0 and a capacity fraction in (0, 1.5]",
                        ea_model::error::number(n),
                        ea_model::error::number(soh)
                    ),
                ));
            }
            if n > 0.0 {
                rows.push((cell.c_rate / c_ref, n.sqrt(), 1.0 - soh));
            }
        }
    }
    if rates.len() < 2 {
        return Err(Error::invalid(
            "cells",
            "a charge exponent needs cells charged at two rates at least",
        ));
    }
    let lm = LevenbergMarquardt::builder()
        .build()
        .map_err(|e| Error::Optimizer(e.to_string()))?;
    // Start from the fit without the term: A = Σ√n·y / Σn.
    let a0 =
        rows.iter().map(|r| r.1 * r.2).sum::<f64>() / rows.iter().map(|r| r.1 * r.1).sum::<f64>();
    let with = Pooled {
        rows: rows.clone(),
        with_k: true,
    };
    let without = Pooled {
        rows,
        with_k: false,
    };
    let fit = lm
        .minimize(&with, &[a0, 0.0])
        .map_err(|e| Error::Optimizer(e.to_string()))?;
    let fit0 = lm
        .minimize(&without, &[a0])
        .map_err(|e| Error::Optimizer(e.to_string()))?;
    let se = fit.std_errors.clone().ok_or_else(|| {
        Error::invalid(
            "cells",
            "the checks do not determine A and k (no covariance)",
        )
    })?;
    let m = with.rows.len() as f64;
    let ic = |sse: f64, p: f64| {
        let l = m * (sse / m).ln();
        (l + 2.0 * p, l + p * m.ln())
    };
    let (aic1, bic1) = ic(fit.sse, 2.0);
    let (aic0, bic0) = ic(fit0.sse, 1.0);
    let lo = rates.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = rates.iter().copied().fold(0.0, f64::max);
    Ok(ChargeExponentFit {
        a: fit.params[0],
        k: fit.params[1],
        k_se: se[1],
        a_se: se[0],
        c_ref,
        points: with.rows.len(),
        rmse: fit.rms,
        rmse_without: fit0.rms,
        aic: (aic1, aic0),
        bic: (bic1, bic0),
        c_rate_range: [lo, hi],
    })
}

/// The cells of the CMU eVTOL charge-rate subset (`../shared/data/cmu-evtol-charge/
/// rpt_capacity.csv`, PROVENANCE.md there) with the rates of their protocols: VAH01 (baseline,
/// 1C), VAH06 (C/2), VAH16 (1.5C), all CC to 4.2 V, CV to C/30.
///
/// # Errors
/// A missing column, an unparsable number or an unknown protocol.
pub fn cmu_charged_cells(rpt_capacity_csv: &str) -> Result<Vec<ChargedCell>, Error> {
    let mut lines = rpt_capacity_csv.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| Error::invalid("rpt_capacity.csv", format!("no column {name}")))
    };
    let (ci, cp, cn, cf) = (
        col("cell_id")?,
        col("protocol")?,
        col("missions_before_rpt")?,
        col("capacity_fraction")?,
    );
    let mut out: Vec<ChargedCell> = Vec::new();
    for (k, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let at = |c: usize| -> Result<f64, Error> {
            f.get(c).and_then(|v| v.parse().ok()).ok_or_else(|| {
                Error::invalid(format!("rpt_capacity.csv:{}", k + 2), "a number expected")
            })
        };
        let rate = match f.get(cp).copied() {
            Some("Baseline") => 1.0,
            Some("CC charge C/2") => 0.5,
            Some("CC charge 1.5C") => 1.5,
            other => {
                return Err(Error::invalid(
                    format!("rpt_capacity.csv:{}", k + 2),
                    format!("unknown protocol {:?}", other.unwrap_or("")),
                ));
            }
        };
        let name = f.get(ci).copied().unwrap_or("").to_string();
        let check = (at(cn)?, at(cf)?);
        match out.last_mut() {
            Some(c) if c.name == name => c.checks.push(check),
            _ => out.push(ChargedCell {
                name,
                c_rate: rate,
                checks: vec![check],
            }),
        }
    }
    Ok(out)
}

/// Rows read from one CSV file at most (a charge-record or capacity-check file has tens).
pub const MAX_ROWS: usize = 100_000;

/// A charge-record or capacity-check file's header and data rows ([`ea_io::csv_rows`]).
fn csv_rows(text: &str, source: &str) -> Result<(Vec<String>, Vec<ea_io::CsvRow>), Error> {
    ea_io::csv_rows(text, source, "a file of charges or checks", MAX_ROWS).map_err(Error::Discharge)
}

/// The index of the first of `names` in `header`.
fn column(header: &[String], names: &[&str], source: &str) -> Result<usize, Error> {
    names
        .iter()
        .find_map(|n| header.iter().position(|h| h == n))
        .ok_or_else(|| {
            Error::invalid(
                source,
                format!(
                    "no column {} (columns: {})",
                    names.join(" or "),
                    crate::words::shorten(&header.join(", "))
                ),
            )
        })
}

/// The number in `field` of a row, finite and within `[lo, hi]` (`unit` for the message).
fn number_at(
    rec: &csv::StringRecord,
    c: usize,
    name: &str,
    (source, line): (&str, u64),
    unit: &str,
    (lo, hi): (f64, f64),
) -> Result<f64, Error> {
    let raw = rec.get(c).unwrap_or("");
    let at = format!("{source}:{line}");
    let v: f64 = raw.parse().map_err(|_| {
        Error::invalid(
            &at,
            format!(
                "{name} = {:?}: expected a number{unit}",
                crate::words::shorten(raw)
            ),
        )
    })?;
    if !(v.is_finite() && v >= lo && v <= hi) {
        return Err(Error::invalid(
            &at,
            format!(
                "{name} = {}{unit}: expected a finite number from {} to {}",
                ea_model::error::number(v),
                ea_model::error::number(lo),
                ea_model::error::number(hi)
            ),
        ));
    }
    Ok(v)
}

/// Reads timed CC-CV charges of one cell (`eaplan charge fit --records`): CSV with the columns
/// `c_rate` (C), `start_depth_mah` (the fresh-cell depth the charge starts at, mAh) and
/// `time_s` (CC and CV together, s), optional `cv_voltage_v` (V, default `full_voltage_v`)
/// and `cv_cutoff_c` (C, default C/30); `#` comments. `source` names the file in errors, which
/// give its line.
///
/// # Errors
/// A missing column, a cell that is not a number in its range (naming `file:line`, the value,
/// its unit and the range), no row, or more than [`MAX_ROWS`].
pub fn read_charge_records(
    text: &str,
    source: &str,
    full_voltage_v: f64,
) -> Result<Vec<ChargeRecord>, Error> {
    use ea_model::charge::{C_RATE_RANGE, CV_VOLTAGE_RANGE, DEFAULT_CV_CUTOFF_C};
    let (header, rows) = csv_rows(text, source)?;
    let c_rate = column(&header, &["c_rate"], source)?;
    let depth = column(&header, &["start_depth_mah"], source)?;
    let time = column(&header, &["time_s"], source)?;
    let cv = column(&header, &["cv_voltage_v"], source).ok();
    let cut = column(&header, &["cv_cutoff_c"], source).ok();
    rows.iter()
        .map(|(line, rec)| {
            let at = (source, *line);
            let rate = number_at(rec, c_rate, "c_rate", at, " C", C_RATE_RANGE)?;
            let record = ChargeRecord {
                charge: ChargeSpec {
                    c_rate: rate,
                    cv_voltage_v: match cv {
                        Some(c) => number_at(rec, c, "cv_voltage_v", at, " V", CV_VOLTAGE_RANGE)?,
                        None => full_voltage_v,
                    },
                    cv_cutoff_c: match cut {
                        Some(c) => number_at(rec, c, "cv_cutoff_c", at, " C", (1e-6, rate))?,
                        None => DEFAULT_CV_CUTOFF_C,
                    },
                    rest_before_min: 0.0,
                    rest_after_min: 0.0,
                    to_soc: None,
                },
                start_depth_mah: number_at(rec, depth, "start_depth_mah", at, " mAh", (0.0, 1e7))?,
                time_s: number_at(rec, time, "time_s", at, " s", (1e-3, 1e7))?,
            };
            record
                .charge
                .validate()
                .map_err(|e| Error::invalid(format!("{source}:{line}"), e.to_string()))?;
            Ok(record)
        })
        .collect()
}

/// Reads the capacity checks of cells charged at different rates (`eaplan fade fit
/// --stress-charge`, `eaplan charge fit --cells`): CSV with a cell column (`cell_id` or
/// `cell`), its CC rate `c_rate` (C), the flights before each check (`missions_before_rpt` or
/// `flights`) and the capacity as a fraction of the cell's first check (`capacity_fraction` or
/// `soh`); rows of one cell together. The CMU file (`rpt_capacity.csv`, with its `protocol`
/// and no `c_rate`) is read by [`cmu_charged_cells`].
///
/// # Errors
/// As [`read_charge_records`]; a cell whose rows are not together.
pub fn read_charged_cells(text: &str, source: &str) -> Result<Vec<ChargedCell>, Error> {
    let (header, rows) = csv_rows(text, source)?;
    if !header.iter().any(|h| h == "c_rate") && header.iter().any(|h| h == "protocol") {
        return cmu_charged_cells(text);
    }
    let ci = column(&header, &["cell_id", "cell"], source)?;
    let cr = column(&header, &["c_rate"], source)?;
    let cn = column(&header, &["missions_before_rpt", "flights"], source)?;
    let cf = column(&header, &["capacity_fraction", "soh"], source)?;
    let mut out: Vec<ChargedCell> = Vec::new();
    for (line, rec) in &rows {
        let at = (source, *line);
        let name = rec.get(ci).unwrap_or("").to_string();
        let rate = number_at(rec, cr, "c_rate", at, " C", ea_model::charge::C_RATE_RANGE)?;
        let check = (
            number_at(rec, cn, "flights", at, "", (0.0, 1e9))?,
            number_at(rec, cf, "capacity_fraction", at, "", (1e-6, 1.5))?,
        );
        match out.last_mut() {
            Some(c) if c.name == name => {
                if c.c_rate != rate {
                    return Err(Error::invalid(
                        format!("{source}:{line}"),
                        format!(
                            "c_rate = {} C for cell {:?}, charged at {} C in its rows above: one \
                             rate per cell",
                            ea_model::error::number(rate),
                            crate::words::shorten(&name),
                            ea_model::error::number(c.c_rate)
                        ),
                    ));
                }
                c.checks.push(check);
            }
            _ => {
                if out.iter().any(|c| c.name == name) {
                    return Err(Error::invalid(
                        format!("{source}:{line}"),
                        format!(
                            "cell {:?} again after other cells: keep each cell's rows together",
                            crate::words::shorten(&name)
                        ),
                    ));
                }
                out.push(ChargedCell {
                    name,
                    c_rate: rate,
                    checks: vec![check],
                });
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn synthetic(k: f64, noise: f64) -> Vec<ChargedCell> {
        // 1 − SOH = 0.006 c^k √n, plus a deterministic ±noise pattern.
        [0.5, 1.0, 1.5]
            .iter()
            .enumerate()
            .map(|(j, &c)| ChargedCell {
                name: format!("c{j}"),
                c_rate: c,
                checks: (0..=16)
                    .map(|i| {
                        let n = 50.0 * f64::from(i);
                        let e = noise * if (i + j as i32) % 2 == 0 { 1.0 } else { -1.0 };
                        (n, 1.0 - 0.006 * c.powf(k) * n.sqrt() + e)
                    })
                    .collect(),
            })
            .collect()
    }

    #[test]
    fn the_pooled_fit_recovers_a_known_exponent_within_two_standard_errors() {
        for k in [0.0, 0.3, 1.0] {
            let f = fit_charge_exponent(&synthetic(k, 0.003), 1.0).unwrap();
            assert!((f.k - k).abs() < 2.0 * f.k_se + 1e-9, "{k}: {f:?}");
            assert!(f.k_se > 0.0 && f.k_se < 0.2);
            assert_eq!(f.c_rate_range, [0.5, 1.5]);
        }
        // A real term is preferred by both criteria.
        let f = fit_charge_exponent(&synthetic(1.0, 0.001), 1.0).unwrap();
        assert!(f.aic.0 < f.aic.1 && f.bic.0 < f.bic.1, "{f:?}");
    }

    #[test]
    fn one_charge_rate_is_refused() {
        let mut cells = synthetic(0.0, 0.0);
        for c in &mut cells {
            c.c_rate = 1.0;
        }
        let e = fit_charge_exponent(&cells, 1.0).unwrap_err().to_string();
        assert!(e.contains("two rates at least"), "{e}");
    }
}
