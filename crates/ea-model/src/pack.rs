//! Voltage-aware packs: a cell model × cells in series × cells in parallel, flown at constant
//! power instead of at the nominal voltage of Paek, Kim & Raj's Eq. 4.
//!
//! ## The flight
//!
//! A pack `sS pP` of a [`Cell`] (Traub's constant-power model, [`crate::discharge`]) delivers the
//! electric power of cruise `P = D v / η` (Eq. 3). Each cell carries `P / (s p)`; the cell march of
//! Eq. 5–7 gives its voltage and current through the flight, so the pack current is
//! `I(t) = p · i(t) = P / (s V(t))` instead of the constant `P / U_nom`. Charge drawn, C-rate and
//! DOD follow from that current.
//!
//! ## Assumption on fade
//!
//! A faded pack of state of health `h = Q/Q0` behaves like the fresh pack *with its curve scaled to
//! the remaining capacity*: at discharged charge `D` it has the voltage the fresh pack has at
//! `D/h`. With `x = D/Q` the fraction of the present capacity drawn, the voltage is a function of
//! `x` only, so at constant power the current is too, and a flight of duration `T` on the faded
//! pack draws the fraction the fresh pack draws in `T/h`:
//!
//! ```text
//! x_h(T) = x_1(T / h)           charge = x_h(T) · Q          (same shape, shorter in time)
//! ```
//!
//! One constant-power march of the fresh pack per cruise power — a [`PowerProfile`], the fresh
//! fraction `x_1(t)` — therefore serves every flight of a lifetime. A full discharge at SOH `h`
//! lasts `h · T_end` and draws `x_end · Q`; its mean current `x_end Q0 / T_end` does not depend on
//! `h`. Internal resistance growth with age is not modelled.
//!
//! The pack replaces the `[battery]` capacity by `p × C_cell` (the 1C current follows it unless
//! `one_c_current_a` is set); the nominal voltage is not used.

use std::sync::atomic::{AtomicUsize, Ordering};

use crate::discharge::{
    Cell, DischargeRow, MarchOptions, StopReason as MarchStop, check_step_budget, presets, simulate,
};
use crate::error::{Expected, ModelError, positive};
pub use crate::input::tables::{DEFAULT_PACK_STEPS_PER_HOUR, PackSpec};
use crate::units::COULOMB_PER_AH;

impl PackSpec {
    /// Validates into a [`Pack`].
    ///
    /// # Errors
    /// Zero cells, not exactly one cell source, an unknown preset, a cell file not yet loaded,
    /// an invalid cell or march option.
    pub fn validate(&self) -> Result<Pack, ModelError> {
        let count = |field: &str, v: u32| {
            if v == 0 {
                Err(ModelError::Invalid {
                    field: format!("pack.{field}"),
                    message: "must be at least 1 cell".into(),
                })
            } else {
                Ok(v)
            }
        };
        let series = count("series", self.series)?;
        let parallel = count("parallel", self.parallel)?;
        let spec = match (&self.cell_preset, &self.cell, &self.cell_file) {
            (Some(name), None, None) => presets::cell(name).map_err(|_| ModelError::Invalid {
                field: "pack.cell_preset".into(),
                message: format!(
                    "unknown cell \"{name}\": expected one of {}",
                    presets::CELLS.join(", ")
                ),
            })?,
            (None, Some(c), _) => c.clone(),
            (None, None, Some(f)) => {
                return Err(ModelError::Invalid {
                    field: "pack.cell_file".into(),
                    message: format!(
                        "\"{f}\" has not been loaded (read scenario files with the eaplan loader)"
                    ),
                });
            }
            _ => {
                return Err(ModelError::Invalid {
                    field: "pack".into(),
                    message: "give exactly one of cell_preset and cell_file (or an inline cell)"
                        .into(),
                });
            }
        };
        let cell = spec.validate().map_err(|e| prefix(e, "pack.cell"))?;
        if self.steps_per_hour == 0 || self.steps_per_hour > MAX_STEPS_PER_HOUR {
            return Err(ModelError::Invalid {
                field: "pack.steps_per_hour".into(),
                message: format!(
                    "{} is out of range: expected 1 to {MAX_STEPS_PER_HOUR} steps per hour",
                    self.steps_per_hour
                ),
            });
        }
        let cutoff = match self.cutoff_voltage_v {
            Some(v) => Some(below_open_circuit(&cell, v)?),
            None => None,
        };
        // The pack's value, else the cell file's own.
        let cell_resistance_ohm = match self.cell_resistance_ohm.or(spec.resistance_ohm) {
            Some(r) => Some(crate::error::positive_in_range(
                "pack.cell_resistance_ohm",
                r,
                "ohm",
                1e-6,
                1e3,
            )?),
            None => None,
        };
        let full_voltage_v = self
            .full_voltage_v
            .map(|v| {
                crate::error::in_range(
                    "pack.full_voltage_v",
                    v,
                    "V per cell",
                    crate::charge::CV_VOLTAGE_RANGE.0,
                    crate::charge::CV_VOLTAGE_RANGE.1,
                )
            })
            .transpose()?;
        let charge_resistance_ohm = self
            .charge_resistance_ohm
            .map(|r| crate::error::in_range("pack.charge_resistance_ohm", r, "ohm", 1e-6, 1e3))
            .transpose()?;
        Ok(Pack {
            cell,
            cell_resistance_ohm,
            full_voltage_v,
            charge_resistance_ohm,
            series,
            parallel,
            march: MarchOptions {
                steps_per_hour: self.steps_per_hour,
                cutoff_voltage_v: cutoff,
                rate: self.rate,
                ..MarchOptions::default()
            },
        })
    }
}

/// The fresh cell's open-circuit voltage: `F(0)` of its collapsed curve (and of each
/// per-current curve), its voltage at `D = 0` and 1 A, V.
pub fn open_circuit_voltage_v(cell: &Cell) -> f64 {
    cell.rate_curves()
        .iter()
        .map(|r| r.curve().eval(0.0))
        .fold(cell.curve().eval(0.0), f64::max)
}

/// A cutoff voltage `v` the fresh `cell` starts above: positive and below its open-circuit
/// voltage. At or above it, no flight of any power starts (audit 2, finding G8): bad input,
/// not a mission a new pack cannot fly.
fn below_open_circuit(cell: &Cell, v: f64) -> Result<f64, ModelError> {
    let field = "pack.cutoff_voltage_v";
    let v = positive(field, v, "V")?;
    let ocv = open_circuit_voltage_v(cell);
    if v >= ocv {
        return Err(crate::error::out_of_range(
            field,
            v,
            "V",
            Expected::Other(format!(
                "a cutoff below the fresh cell's open-circuit voltage F(0) = {} V (a new pack \
                 cannot fly at or above it)",
                crate::error::fmt_short(ocv)
            )),
        ));
    }
    Ok(v)
}

fn prefix(e: ModelError, p: &str) -> ModelError {
    match e {
        ModelError::OutOfRange {
            field,
            value,
            unit,
            expected,
        } => ModelError::OutOfRange {
            field: format!("{p}.{field}"),
            value,
            unit,
            expected,
        },
        ModelError::Invalid { field, message } => ModelError::Invalid {
            field: format!("{p}.{field}"),
            message,
        },
    }
}

/// A validated pack.
#[derive(Debug, Clone, PartialEq)]
pub struct Pack {
    cell: Cell,
    cell_resistance_ohm: Option<f64>,
    full_voltage_v: Option<f64>,
    charge_resistance_ohm: Option<f64>,
    series: u32,
    parallel: u32,
    march: MarchOptions,
}

impl Pack {
    /// The cell model.
    pub fn cell(&self) -> &Cell {
        &self.cell
    }
    /// Cells in series.
    pub fn series(&self) -> u32 {
        self.series
    }
    /// Internal resistance of one fresh cell, Ω, when given.
    pub fn cell_resistance_ohm(&self) -> Option<f64> {
        self.cell_resistance_ohm
    }
    /// The charge voltage of one cell to which its capacity was measured, V, when given.
    pub fn full_voltage_v(&self) -> Option<f64> {
        self.full_voltage_v
    }
    /// The resistance of one fresh cell while it charges, Ω: `charge_resistance_ohm`, else
    /// `cell_resistance_ohm`, when either is given.
    pub fn charge_resistance_ohm(&self) -> Option<f64> {
        self.charge_resistance_ohm.or(self.cell_resistance_ohm)
    }
    /// Whether `charge_resistance_ohm` was stated (a charge time from `cell_resistance_ohm`
    /// alone, a DC resistance, is uncalibrated).
    pub fn charge_resistance_stated(&self) -> bool {
        self.charge_resistance_ohm.is_some()
    }
    /// Cell cutoff voltage, V, when given.
    pub fn cutoff_voltage_v(&self) -> Option<f64> {
        self.march.cutoff_voltage_v
    }
    /// March options of the pack's flights (steps per hour, cutoff, rate behaviour).
    pub fn march_options(&self) -> MarchOptions {
        self.march
    }
    /// Cells in parallel.
    pub fn parallel(&self) -> u32 {
        self.parallel
    }
    /// Beginning-of-life capacity `p × C_cell`, C.
    pub fn capacity_c(&self) -> f64 {
        f64::from(self.parallel) * self.cell.capacity_mah() * 1e-3 * COULOMB_PER_AH
    }

    /// Marches a fresh pack at constant electric power `power_w` until it stops.
    ///
    /// A power the cells cannot deliver even when full gives an empty profile
    /// ([`PowerProfile::can_start`] is false, [`PowerProfile::start_problem`] says why), not an
    /// error: at that speed no flight is possible.
    ///
    /// # Errors
    /// A power that is not finite and positive, or a march longer than
    /// [`MAX_PROFILE_STEPS`] steps (a huge pack or a very fine `steps_per_hour`): the profile
    /// is never silently truncated.
    pub fn profile(&self, power_w: f64) -> Result<PowerProfile, ModelError> {
        let p = positive("power", power_w, "W")?;
        let cells = f64::from(self.series) * f64::from(self.parallel);
        let cap_mah = self.cell.capacity_mah();
        let cell_power = p / cells;
        // The longest a cell can last at this power, bounded by its energy at its highest
        // voltage: a march longer than the cap is refused before it allocates anything.
        let mut march = self.march;
        march.max_steps = MAX_PROFILE_STEPS;
        let mut rows: Vec<DischargeRow> = Vec::new();
        // A march over the step cap is refused before it allocates (F2, F12).
        check_step_budget(&self.cell, cell_power, &march)?;
        let summary = match simulate(&self.cell, cell_power, &march, Some(&mut rows)) {
            Ok(s) => s,
            Err(e) => {
                return Ok(PowerProfile {
                    power_w: p,
                    times_s: vec![0.0],
                    fractions: vec![0.0],
                    mean_voltage_v: 0.0,
                    stop: MarchStop::PowerNotDeliverable,
                    problem: Some(e.to_string()),
                    hint: AtomicUsize::new(0),
                });
            }
        };
        if summary.stop == MarchStop::StepLimit {
            return Err(ModelError::Invalid {
                field: "pack.steps_per_hour".into(),
                message: format!(
                    "a full discharge of the fresh {}s{}p pack at {} W ({} W per cell) needs more \
                     than {MAX_PROFILE_STEPS} march steps at {} steps per hour (it lasts over {:.0} h): lower steps_per_hour or use a smaller pack",
                    self.series,
                    self.parallel,
                    crate::error::fmt_short(p),
                    crate::error::fmt_short(cell_power),
                    self.march.steps_per_hour,
                    summary.endurance_h
                ),
            });
        }
        let mut times_s = Vec::with_capacity(rows.len() + 1);
        let mut fractions = Vec::with_capacity(rows.len() + 1);
        times_s.push(0.0);
        fractions.push(0.0);
        for r in &rows {
            let t = r.time_h * 3600.0;
            // Keep the table strictly increasing in time (a shortened last step can coincide).
            if t > *times_s.last().unwrap_or(&0.0) {
                times_s.push(t);
                fractions.push(r.discharged_mah / cap_mah);
            }
        }
        Ok(PowerProfile {
            power_w: p,
            times_s,
            fractions,
            mean_voltage_v: summary.mean_voltage_v * f64::from(self.series),
            stop: summary.stop,
            problem: None,
            hint: AtomicUsize::new(0),
        })
    }
}

/// Most march steps one pack profile may take (one row each, 16 bytes stored): 2·10⁶, i.e.
/// 555 h of flight at the default one step per second.
pub const MAX_PROFILE_STEPS: u64 = 2_000_000;

/// Most march steps per hour a pack accepts (one per 10 ms): the march's own limit.
pub use crate::discharge::MAX_STEPS_PER_HOUR;

/// The fresh pack's constant-power discharge: fraction of capacity drawn vs time.
#[derive(Debug)]
pub struct PowerProfile {
    power_w: f64,
    times_s: Vec<f64>,
    fractions: Vec<f64>,
    mean_voltage_v: f64,
    stop: MarchStop,
    /// Why a fresh pack cannot start, when it cannot.
    problem: Option<String>,
    /// Last bracket found (flights of one lifetime look up increasing times). A hint only:
    /// every answer is the bracket a search finds (tested). Shared by the lives that fly this
    /// profile, hence atomic (relaxed: a plain load and store on x86). Computing the bracket
    /// from the time instead (`⌊t/Δt⌋`, no state) measured 25–40 % slower on pack fixed-leg
    /// lives (`benches/uam.rs`, `pack fixed-leg lives`): it puts a float-to-integer conversion
    /// and a dependent load on each flight's critical path, where the hint's load is not.
    hint: AtomicUsize,
}

impl Clone for PowerProfile {
    fn clone(&self) -> Self {
        Self {
            power_w: self.power_w,
            times_s: self.times_s.clone(),
            fractions: self.fractions.clone(),
            mean_voltage_v: self.mean_voltage_v,
            stop: self.stop,
            problem: self.problem.clone(),
            hint: AtomicUsize::new(self.hint.load(Ordering::Relaxed)),
        }
    }
}

impl PowerProfile {
    /// Electric power of the flight, W.
    pub fn power_w(&self) -> f64 {
        self.power_w
    }
    /// Whether the fresh pack can deliver the power at all.
    pub fn can_start(&self) -> bool {
        self.end_time_s() > 0.0
    }
    /// Why the fresh pack cannot deliver the power at all (the march's message), or `None`.
    pub fn start_problem(&self) -> Option<&str> {
        self.problem.as_deref()
    }
    /// Duration of a full discharge of the fresh pack, s.
    pub fn end_time_s(&self) -> f64 {
        *self.times_s.last().unwrap_or(&0.0)
    }
    /// Fraction of the fresh capacity drawn by a full discharge.
    pub fn end_fraction(&self) -> f64 {
        *self.fractions.last().unwrap_or(&0.0)
    }
    /// Why a full discharge ends (capacity used, cutoff voltage, power not deliverable).
    pub fn stop(&self) -> MarchStop {
        self.stop
    }
    /// Time-averaged pack voltage of a full discharge, V (0 when it cannot start).
    pub fn mean_voltage_v(&self) -> f64 {
        self.mean_voltage_v
    }

    /// Mean current of a full discharge of a pack of capacity `q0_c`, A.
    pub fn mean_current_a(&self, q0_c: f64) -> f64 {
        if self.can_start() {
            self.end_fraction() * q0_c / self.end_time_s()
        } else {
            0.0
        }
    }

    /// Fraction of the fresh capacity drawn after `t_s` seconds, or `None` when the fresh pack
    /// stops before `t_s`. Linear between march steps.
    pub fn fraction_at(&self, t_s: f64) -> Option<f64> {
        let ts = &self.times_s;
        let n = ts.len();
        let end = ts[n - 1];
        if t_s.is_nan() || t_s < 0.0 || n < 2 || t_s > end * (1.0 + 1e-12) {
            return if t_s == 0.0 { Some(0.0) } else { None };
        }
        let t_s = t_s.min(end);
        // Bracket k with ts[k] <= t < ts[k+1], starting from the last one found.
        let mut k = self.hint.load(Ordering::Relaxed).min(n - 2);
        if ts[k] > t_s {
            k = ts
                .partition_point(|&x| x <= t_s)
                .saturating_sub(1)
                .min(n - 2);
        } else {
            let mut steps = 0;
            while k + 1 < n - 1 && ts[k + 1] <= t_s {
                k += 1;
                steps += 1;
                if steps > 8 {
                    k = ts
                        .partition_point(|&x| x <= t_s)
                        .saturating_sub(1)
                        .min(n - 2);
                    break;
                }
            }
        }
        self.hint.store(k, Ordering::Relaxed);
        let (t0, t1) = (ts[k], ts[k + 1]);
        let (x0, x1) = (self.fractions[k], self.fractions[k + 1]);
        Some(x0 + (x1 - x0) * (t_s - t0) / (t1 - t0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lifetime::{FlightPlan, Mission, StopReason};
    use crate::mission::{DodPolicy, FixedLeg};

    fn pack() -> Pack {
        // Traub's 3S LiPo as "cells": 1 s × 1 p, Table 1 conditions.
        PackSpec {
            steps_per_hour: 180,
            ..PackSpec::with_preset(1, 1, Some("electrify-1300"))
        }
        .validate()
        .unwrap()
    }

    #[test]
    fn profile_reproduces_the_cell_march() {
        let p = pack();
        let prof = p.profile(34.0).unwrap();
        // Table 1: D1 = 16.19 mAh after 20 s.
        let x1 = prof.fraction_at(20.0).unwrap();
        assert!((x1 * 1300.0 - 16.192).abs() < 0.01, "{}", x1 * 1300.0);
        assert!((prof.end_fraction() - 1.0).abs() < 1e-9);
        assert_eq!(prof.stop(), MarchStop::CapacityUsed);
        // Mean current × duration = charge drawn.
        let q0 = p.capacity_c();
        assert!((prof.mean_current_a(q0) * prof.end_time_s() / q0 - 1.0).abs() < 1e-12);
        assert!(prof.fraction_at(prof.end_time_s() + 1.0).is_none());
        // Increasing, and the hint does not change answers.
        let mut last = 0.0;
        for k in 0..=100 {
            let x = prof
                .fraction_at(prof.end_time_s() * k as f64 / 100.0)
                .unwrap();
            assert!(x >= last);
            last = x;
        }
        assert_eq!(prof.fraction_at(20.0).unwrap(), x1);
    }

    #[test]
    fn every_time_finds_the_bracket_a_search_finds() {
        // At the knots, between them, at the end and beyond, asked in any order: the bracket
        // is the last k ≤ n − 2 with ts[k] ≤ t, as a binary search gives it.
        let prof = pack().profile(34.0).unwrap();
        let (ts, xs) = (&prof.times_s, &prof.fractions);
        let n = ts.len();
        let searched = |t: f64| {
            let k = ts.partition_point(|&x| x <= t).saturating_sub(1).min(n - 2);
            xs[k] + (xs[k + 1] - xs[k]) * (t - ts[k]) / (ts[k + 1] - ts[k])
        };
        let mut times: Vec<f64> = ts.clone();
        times.extend(ts.windows(2).map(|w| 0.5 * (w[0] + w[1])));
        times.extend(ts.iter().map(|t| t * (1.0 + 1e-15)));
        times.push(prof.end_time_s() * (1.0 + 1e-13));
        for (i, t) in times
            .iter()
            .enumerate()
            .rev()
            .chain(times.iter().enumerate())
        {
            let t = t.min(prof.end_time_s());
            assert_eq!(
                prof.fraction_at(t).unwrap().to_bits(),
                searched(t).to_bits(),
                "time {i}: {t} s"
            );
        }
    }

    #[test]
    fn faded_pack_draws_a_deeper_fraction() {
        let p = pack();
        let battery = crate::battery::BatterySpec {
            capacity_ah: 1.3,
            voltage_v: 11.1,
            eol_soh: 0.8,
            one_c_current_a: None,
        }
        .validate()
        .unwrap();
        let prof = p.profile(34.0).unwrap();
        let leg = FixedLeg::from_profile(prof, &battery, 600.0, 1.0, DodPolicy::PAPER).unwrap();
        let q0 = battery.capacity_c();
        let (FlightPlan::Fly(a), FlightPlan::Fly(b)) = (leg.plan(1, q0), leg.plan(2, 0.9 * q0))
        else {
            panic!("both flights should fly");
        };
        assert!(b.dod > a.dod);
        // Scaled curve: the same time at 90 % SOH is the fresh pack's 1/0.9 of the time.
        let fresh = leg.profile().fraction_at(600.0 / 0.9).unwrap();
        assert!((b.dod - fresh).abs() < 1e-12);
        assert!(b.stress > a.stress);
        assert_eq!(
            leg.plan(3, 0.1 * q0),
            FlightPlan::Stop(StopReason::DodLimit)
        );
    }

    #[test]
    fn undeliverable_power_is_an_empty_profile() {
        // At 1 MW the first voltage (≈ 6.8 V) is already below a 9 V cutoff.
        let p = PackSpec {
            cutoff_voltage_v: Some(9.0),
            ..PackSpec::with_cell(1, 1, presets::electrify_1300())
        }
        .validate()
        .unwrap();
        let prof = p.profile(1e6).unwrap();
        assert!(!prof.can_start());
        assert_eq!(prof.fraction_at(1.0), None);
        assert_eq!(prof.mean_current_a(1.0), 0.0);
    }

    #[test]
    fn a_cutoff_at_or_above_the_fresh_open_circuit_voltage_is_refused_with_it() {
        // Traub's 3S LiPo: F(0) = a of its rational curve.
        let cell = presets::electrify_1300();
        let ocv = open_circuit_voltage_v(&cell.validate().unwrap());
        let mut s = PackSpec::with_cell(1, 1, cell);
        for bad in [ocv, ocv * 1.01, 1e308] {
            s.cutoff_voltage_v = Some(bad);
            let e = s.validate().unwrap_err().to_string();
            assert_eq!(
                e,
                format!(
                    "invalid pack.cutoff_voltage_v = {} V: expected a cutoff below the fresh \
                     cell's open-circuit voltage F(0) = {} V (a new pack cannot fly at or above \
                     it)",
                    crate::error::number(bad),
                    crate::error::fmt_short(ocv)
                )
            );
            assert!(e.len() < 170, "{e}");
        }
        s.cutoff_voltage_v = Some(ocv * 0.99);
        assert!(s.validate().is_ok());
    }

    #[test]
    fn spec_errors_name_the_field() {
        let err = |s: &PackSpec| s.validate().unwrap_err().to_string();
        let mut s = PackSpec::with_cell(0, 1, presets::electrify_1300());
        assert!(err(&s).contains("pack.series"));
        s.series = 1;
        s.cell_preset = Some("x".into());
        assert!(err(&s).contains("exactly one"));
        s.cell = None;
        assert!(err(&s).contains("unknown cell \"x\""));
        s.cell_preset = None;
        s.cell_file = Some("c.json".into());
        assert!(err(&s).contains("not been loaded"));
    }
}
