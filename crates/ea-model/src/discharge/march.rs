//! The constant-power march of Eq. 5–7.

use serde::{Deserialize, Serialize};

use crate::error::{ModelError, positive};

use super::cell::{Cell, Hints, RateBehaviour};
use super::{DEFAULT_MAX_STEPS, DEFAULT_STEPS_PER_HOUR, MAX_STEPS_PER_HOUR};

/// Largest electric power of one march, W (the power of one cell or series module).
pub const MAX_POWER_W: f64 = 1e7;

/// Options of a constant-power march.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarchOptions {
    /// Steps per hour `N` (Δt = 1/N h). Default 180, at most [`MAX_STEPS_PER_HOUR`].
    pub steps_per_hour: u32,
    /// Stop when the voltage falls below this, V.
    pub cutoff_voltage_v: Option<f64>,
    /// Collapsed or rate-aware behaviour.
    pub rate: RateBehaviour,
    /// Cap on the number of steps (default [`DEFAULT_MAX_STEPS`], at most that): a march that
    /// would need more is refused up front ([`check_step_budget`]).
    pub max_steps: u64,
}

impl MarchOptions {
    /// Checks `steps_per_hour` in `1..=`[`MAX_STEPS_PER_HOUR`], `max_steps` in
    /// `1..=`[`DEFAULT_MAX_STEPS`] and a positive cutoff voltage.
    ///
    /// # Errors
    /// The first option out of range.
    pub fn validate(&self) -> Result<(), ModelError> {
        if !(1..=MAX_STEPS_PER_HOUR).contains(&self.steps_per_hour) {
            return Err(crate::error::out_of_range(
                "steps_per_hour",
                f64::from(self.steps_per_hour),
                "1/h",
                crate::error::Expected::Other(format!("an integer in [1, {MAX_STEPS_PER_HOUR}]")),
            ));
        }
        if !(1..=DEFAULT_MAX_STEPS).contains(&self.max_steps) {
            return Err(crate::error::out_of_range(
                "max_steps",
                self.max_steps as f64,
                "",
                crate::error::Expected::Other(format!("an integer in [1, {DEFAULT_MAX_STEPS}]")),
            ));
        }
        if let Some(v) = self.cutoff_voltage_v {
            positive("cutoff_voltage", v, "V")?;
        }
        Ok(())
    }
}

impl Default for MarchOptions {
    fn default() -> Self {
        Self {
            steps_per_hour: DEFAULT_STEPS_PER_HOUR,
            cutoff_voltage_v: None,
            rate: RateBehaviour::Auto,
            max_steps: DEFAULT_MAX_STEPS,
        }
    }
}

/// Why a constant-power discharge ended. A physical stop, not an error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StopReason {
    /// The discharged capacity reached the capacity (at the present rate, when rate-aware).
    CapacityUsed,
    /// The voltage fell to the cutoff voltage.
    CutoffVoltage,
    /// The cell cannot deliver the power any more (`F ≤ 0`, or the current would exceed the
    /// cell's maximum current).
    PowerNotDeliverable,
    /// The cap on the number of steps was reached before the discharge ended (not a physical
    /// end: callers must not take it for an empty cell). [`simulate`] refuses up front a march
    /// whose step count it can bound above the cap, so this is rare.
    StepLimit,
}

impl StopReason {
    /// Stable machine name used in CSV/JSON: `capacity-used`, `cutoff-voltage`,
    /// `power-not-deliverable`, `step-limit`.
    pub fn as_str(&self) -> &'static str {
        match self {
            StopReason::CapacityUsed => "capacity-used",
            StopReason::CutoffVoltage => "cutoff-voltage",
            StopReason::PowerNotDeliverable => "power-not-deliverable",
            StopReason::StepLimit => "step-limit",
        }
    }
}

/// One step of the march (Traub's Table 1 row).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DischargeRow {
    /// Step `j`, from 1.
    pub step: u64,
    /// Time at the end of the step, h.
    pub time_h: f64,
    /// Current `i_j`, A.
    pub current_a: f64,
    /// Voltage `V_j`, V.
    pub voltage_v: f64,
    /// Discharged capacity `D_j`, mAh.
    pub discharged_mah: f64,
}

/// Summary of a constant-power discharge.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DischargeSummary {
    /// Electric power, W.
    pub power_w: f64,
    /// Steps taken (the last may be partial).
    pub steps: u64,
    /// Endurance, h.
    pub endurance_h: f64,
    /// Energy delivered `P × endurance`, Wh.
    pub energy_wh: f64,
    /// Charge delivered, mAh.
    pub discharged_mah: f64,
    /// Time-averaged voltage (`energy / charge`), V.
    pub mean_voltage_v: f64,
    /// Voltage of the last step, V.
    pub final_voltage_v: f64,
    /// Current of the last step, A.
    pub final_current_a: f64,
    /// Why the discharge ended.
    pub stop: StopReason,
}

impl DischargeSummary {
    /// The summary of a march that ended for a physical reason; one that reached its cap of
    /// `options.max_steps` steps ([`StopReason::StepLimit`], which the up-front step budget
    /// makes rare) did not empty the cell and is refused, naming the power and
    /// `steps_per_hour`: a front end maps the error by its kind, never re-wording it.
    ///
    /// # Errors
    /// A march stopped by [`StopReason::StepLimit`].
    pub fn emptied(self, options: &MarchOptions) -> Result<Self, ModelError> {
        if self.stop != StopReason::StepLimit {
            return Ok(self);
        }
        Err(ModelError::Invalid {
            field: "power".into(),
            message: format!(
                "{} W: the march reached its cap of {} steps before the cell was empty; raise \
                 the power or lower steps_per_hour ({})",
                crate::error::number(self.power_w),
                options.max_steps,
                options.steps_per_hour
            ),
        })
    }
}

/// Marches Eq. 5–7 at constant electric power `power_w` until a [`StopReason`].
///
/// When `rows` is given, one [`DischargeRow`] per step is appended; otherwise nothing is
/// allocated.
///
/// # Errors
/// A power outside `(0, `[`MAX_POWER_W`]`]` or an option that is not valid
/// ([`MarchOptions::validate`]), a power the cell cannot deliver at `D = 0` (the voltage would
/// already be below the cutoff, the current above the cell's maximum, or `F(0) ≤ 0`), or a march
/// that would need more than `max_steps` steps ([`check_step_budget`]).
pub fn simulate(
    cell: &Cell,
    power_w: f64,
    options: &MarchOptions,
    mut rows: Option<&mut Vec<DischargeRow>>,
) -> Result<DischargeSummary, ModelError> {
    let p = power_in_range(power_w)?;
    options.validate()?;
    let cutoff = options.cutoff_voltage_v.unwrap_or(0.0);
    let i_max = cell.max_current_a.unwrap_or(f64::INFINITY);
    let rate = options.rate;
    let n = cell.n;
    let inv = 1.0 / (1.0 - n);
    let p_n = p.powf(n);
    let dt_h = 1.0 / f64::from(options.steps_per_hour);
    let voltage = |f: f64| (f / p_n).powf(inv);

    let i_prev = match start_current(cell, p, rate) {
        Ok(i) => i,
        Err(why) => {
            return Err(not_deliverable(p, why));
        }
    };
    let v_start = p / i_prev;
    if v_start < cutoff {
        return Err(not_deliverable(
            p,
            format!(
                "its voltage would be {} V, below the {} V cutoff",
                crate::error::fmt_short(v_start),
                crate::error::number(cutoff)
            ),
        ));
    }
    if i_prev > i_max {
        return Err(not_deliverable(
            p,
            format!(
                "it would draw {} A, above its maximum current {} A",
                crate::error::fmt_short(i_prev),
                crate::error::number(i_max)
            ),
        ));
    }
    budget(cell, p, i_prev, options)?;

    // state after the last step taken (d, t) and before it (d_before, t_before)
    let mut d = 0.0;
    let mut t = 0.0;
    let mut d_before = 0.0;
    let mut t_before = 0.0;
    let mut v_prev = v_start;
    let rate_aware = cell.is_rate_aware(rate);
    let mut hints = Hints::NEW;
    let mut ln_i = i_prev.ln();
    let mut j: u64 = 0;
    let mut last = (v_start, i_prev);
    let stop = loop {
        if j >= options.max_steps {
            break StopReason::StepLimit;
        }
        let (f, cap) = cell.behaviour_hinted(d, ln_i, rate_aware, &mut hints);
        if !is_positive_finite(f) {
            break StopReason::PowerNotDeliverable;
        }
        // V_j is the voltage of the state D_{j-1} reached at t_{j-1}
        let v = voltage(f);
        if v < cutoff {
            // the state voltage fell through the cutoff during the last step taken (j ≥ 2 here,
            // since V_1 ≥ cutoff was checked): linear in time from V_{j-1} at t_{j-2} to V_j at
            // t_{j-1}; end the discharge there
            let theta = ((v_prev - cutoff) / (v_prev - v)).clamp(0.0, 1.0);
            t = t_before + theta * (t - t_before);
            d = d_before + theta * (d - d_before);
            last = (cutoff, p / cutoff);
            if let Some(r) = rows.as_deref_mut().and_then(|r| r.last_mut()) {
                r.time_h = t;
                r.discharged_mah = d;
                r.voltage_v = cutoff;
                r.current_a = p / cutoff;
            }
            break StopReason::CutoffVoltage;
        }
        let i = p / v;
        if i > i_max {
            break StopReason::PowerNotDeliverable;
        }
        let dd = i * dt_h * 1000.0;
        d_before = d;
        t_before = t;
        j += 1;
        let mut reason = None;
        if d + dd >= cap {
            t += dt_h * ((cap - d) / dd).clamp(0.0, 1.0);
            d = cap;
            reason = Some(StopReason::CapacityUsed);
        } else {
            d += dd;
            t = j as f64 * dt_h;
        }
        last = (v, i);
        if let Some(r) = rows.as_deref_mut() {
            r.push(DischargeRow {
                step: j,
                time_h: t,
                current_a: i,
                voltage_v: v,
                discharged_mah: d,
            });
        }
        if let Some(r) = reason {
            break r;
        }
        v_prev = v;
        if rate_aware {
            ln_i = i.ln();
        }
    };
    let energy_wh = p * t;
    Ok(DischargeSummary {
        power_w: p,
        steps: j,
        endurance_h: t,
        energy_wh,
        discharged_mah: d,
        mean_voltage_v: if d > 0.0 {
            energy_wh / (d / 1000.0)
        } else {
            v_start
        },
        final_voltage_v: last.0,
        final_current_a: last.1,
        stop,
    })
}

fn power_in_range(power_w: f64) -> Result<f64, ModelError> {
    if power_w.is_finite() && power_w > 0.0 && power_w <= MAX_POWER_W {
        Ok(power_w)
    } else {
        Err(crate::error::out_of_range(
            "power",
            power_w,
            "W",
            crate::error::Expected::LeftOpen(0.0, MAX_POWER_W),
        ))
    }
}

fn not_deliverable(p: f64, why: String) -> ModelError {
    ModelError::Invalid {
        field: "power".into(),
        message: format!(
            "the cell cannot deliver {} W at D = 0: {why}",
            crate::error::number(p)
        ),
    }
}

/// Present current at `D = 0`: the fixed point of `i = P / V(F(0, i))` (immediate for a plain
/// cell); `Err(why)` when `F(0) ≤ 0` or the current is not finite.
fn start_current(cell: &Cell, p: f64, rate: RateBehaviour) -> Result<f64, String> {
    let inv = 1.0 / (1.0 - cell.n);
    let p_n = p.powf(cell.n);
    let voltage = |f: f64| (f / p_n).powf(inv);
    let f0 = cell.curve.eval(0.0);
    if !is_positive_finite(f0) {
        return Err(format!("F(0) = {f0} is not positive"));
    }
    let mut i_prev = p / voltage(f0);
    for _ in 0..50 {
        let (f, _) = cell.behaviour(0.0, i_prev, rate);
        if !is_positive_finite(f) {
            return Err(format!("F(0) = {f} is not positive"));
        }
        let next = p / voltage(f);
        let done = (next - i_prev).abs() <= 1e-12 * next;
        i_prev = next;
        if done {
            break;
        }
    }
    if !is_positive_finite(i_prev) {
        return Err(format!("its current {i_prev} A is not a finite number"));
    }
    Ok(i_prev)
}

/// Upper bound of the steps of a march starting at current `i0`: `F` does not increase with
/// `D`, so neither does the voltage, and the current never falls below `i0`; each step draws
/// at least `i0 Δt`, so at most `C_max / (i0 Δt) + 1` steps reach the largest capacity.
fn budget(cell: &Cell, p: f64, i0: f64, options: &MarchOptions) -> Result<(), ModelError> {
    let cap = cell
        .rate_curves()
        .iter()
        .map(|r| r.capacity_mah())
        .fold(cell.capacity_mah(), f64::max);
    let hours = cap / (1000.0 * i0);
    let need = (hours * f64::from(options.steps_per_hour)).ceil() + 1.0;
    if need > options.max_steps as f64 {
        return Err(ModelError::Invalid {
            field: "power".into(),
            message: format!(
                "a march at {} W per cell draws {i0:.4e} A and could last {hours:.4e} h: \
                 {need:.4e} steps at steps_per_hour = {}, above the limit of {} steps; \
                 raise the power (or use fewer cells) or lower steps_per_hour",
                crate::error::number(p),
                options.steps_per_hour,
                options.max_steps
            ),
        });
    }
    Ok(())
}

/// Refuses, up front, a march of `cell` at `power_w` that could need more than
/// `options.max_steps` steps (see the bound in the module docs of the march): the caller gets an
/// error naming the power and `steps_per_hour` instead of a march cut at its cap. A power the
/// cell cannot deliver at `D = 0` passes (there is nothing to march; [`simulate`] reports it).
///
/// # Errors
/// An invalid power or option, or a march over the step cap.
pub fn check_step_budget(
    cell: &Cell,
    power_w: f64,
    options: &MarchOptions,
) -> Result<(), ModelError> {
    let p = power_in_range(power_w)?;
    options.validate()?;
    match start_current(cell, p, options.rate) {
        Ok(i0) => budget(cell, p, i0, options),
        Err(_) => Ok(()),
    }
}

#[inline]
fn is_positive_finite(x: f64) -> bool {
    x.is_finite() && x > 0.0
}
