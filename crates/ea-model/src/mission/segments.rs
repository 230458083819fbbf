//! Missions made of constant-power segments flown back to back (eVTOL take-off, cruise, hover,
//! landing), with a voltage end of life.
//!
//! # Segments
//!
//! Each segment `k` has a constant electric pack power `P_k` and a duration `T_k`, given
//! (`power_w`, `duration_s`) or derived from the aircraft:
//!
//! ```text
//! cruise   P = D(v) v / η            T = distance / v        (drag polar, Eq. 1–3)
//! hover    P = W^{3/2} / (FM √(2ρA))  T = duration_s          (momentum theory)
//! ```
//!
//! # One flight: the segment march
//!
//! Without a voltage-aware pack the current of a segment is `P_k / U` (nominal voltage). With a
//! pack `sS pP`, every cell carries `p_k = P_k/(s p)` and the flight is marched with the time step
//! `Δt = 1/N` h of the pack (`steps_per_hour`), segments back to back without rest. At the fresh
//! cell's scaled depth `x = D/h` (`h = Q/Q0`, the pack assumption of [`crate::pack`]) and the
//! relative internal resistance `r` of flight `n`, the cell voltage at current `i` is
//!
//! ```text
//! V(x, i) = F(x, i) / iⁿ − i · R0 · (r − 1)
//! ```
//!
//! (Traub's collapse `iⁿV = F(D)` for the fresh cell, minus the drop of the resistance grown since
//! — `R0` is the cell's `cell_resistance_ohm`). At constant cell power the current solves
//! `p = i V(x, i)`, i.e. `g(i) = i^{1−n} F − i² R0 (r−1) = p`; `g` is concave, so Newton's method
//! from the left of the root converges monotonically (from the `r = 1` solution
//! `(p/F)^{1/(1−n)}` at a segment's start, from the previous step's current after); when `p`
//! exceeds the peak of `g` the power cannot be delivered. `F` is taken at the previous state, as
//! in Traub's explicit march; the depth advances by `i Δt / h`. The voltage is also evaluated at
//! the end state of each segment, so the lowest voltage of the flight includes the moment a
//! segment ends.
//!
//! **Units inside the march** (not SI, like [`crate::discharge`]'s): the depth `x` is in mAh of
//! one cell, the unit in which the cell file gives `F(D)`, its knots and its capacity, so the
//! curve is read without a conversion; time is in s and the charge in A·s (= C), so a step adds
//! `i Δt` A·s and `1000 i Δt / (3600 h)` mAh. Everything the march returns is SI (the flight's
//! charge in C, voltages in V).
//!
//! A flight stops, ending the life, when
//!
//! * its voltage falls below the cutoff or a segment's power cannot be delivered before the last
//!   segment ends: [`StopReason::VoltageCutoff`] naming the segment;
//! * it would use the whole present capacity, or need a depth of discharge above `dod_max`:
//!   [`StopReason::DodLimit`].
//!
//! # Stress
//!
//! The flight's charge `q`, its mean current `Ī = q / ΣT_k` and its depth of discharge
//! `DOD = q/Q(n)` come from the march. Its fade stress is the existing rule
//! `s = (Ī / I_1C) · DOD / DOD_ref` with `DOD_ref = dod_max` (`design`, default `dod_max = 1`)
//! or the first flight's DOD (`first-flight`). This generalises the paper's constant-current
//! stress: a single segment flown at constant current to full discharge (`DOD = DOD_ref = 1`)
//! gives `s = I/I_1C`, Eq. 14; a constant leg gives the fixed-leg rule of Fig. 6. For segments
//! of different powers the C-rate factor is that of the charge-weighted mean current — the fade
//! law's α is linear in the stress, so only the flight's charge throughput and its mean rate
//! enter, not how the current is distributed among the segments (an assumption: a rate-dependent
//! fade that is convex in the current would weigh the high-power segments more).
//!
//! At nominal voltage (no `[pack]`) every flight draws the same charge, so a flight is a nominal
//! fixed leg's of that charge, duration and distance: [`Segments::nominal_leg`] gives that leg,
//! planning every flight bit for bit alike (both compute the stress as `(Ī/I_1C)/DOD_ref · DOD`;
//! test `a_nominal_segments_mission_is_its_nominal_leg_bit_for_bit`), so a fleet flies such
//! routes in the vector lanes of [`crate::lifetime::packs`].
//!
//! # Cost
//!
//! The faded curve cannot be reused across flights here, unlike the single-power profiles of
//! [`crate::pack`]: segment boundaries fall at fixed times, which the scaled fresh curve does not
//! preserve, and a grown resistance changes the curve's shape. Every flight is computed, or
//! interpolated between computed flights.
//!
//! **From a table (default).** Within one mission a flight that flies is a smooth function of
//! the SOH `h` and the grown resistance `r − 1` alone (the start depth a charge leaves is a
//! fixed scaled depth), so its segments' end depths are tabulated per mission on a grid over
//! `(h, r − 1)`, lazily along the lives that fly it, and interpolated by a tensor cubic; each
//! cell is checked against the exact flight at its centre before use and refined twice where
//! the check fails (near a knot of the curve, near the stop). The end currents, voltages,
//! charge and stress follow from the interpolated depths exactly as below. Stated bound:
//! 10⁻⁶ relative in charge (so in stress) and in the lowest voltage, tested between the nodes.
//! A flight whose state is outside the grid, whose stencil touches a flight that stops, or
//! whose interpolated outcome is within 10⁻⁴ of a decision (the cutoff current, the knee,
//! `dod_max`, the lowest segment) is computed exactly, so the flight that stops is always the
//! exact path's. Details in [`super::segment_table`]; [`Segments::with_exact_flights`] turns
//! it off (the exact path, `--exact`).
//!
//! **By quadrature (the exact path).** A flight that flies is the integral of the march, not the
//! march: within a segment the march is the explicit Euler method for `x' = i(x)/(3.6 h)`, whose
//! time from `x_a` to `x` is `3.6 h ∫ dξ/i(ξ) + (Δt/2) ln(i(x)/i(x_a))` to first order in `Δt`
//! (its modified equation); the integral is Gauss–Legendre on panels cut at the curve's knots,
//! with the current at each node from a table of the power balance's root, and each segment's end
//! is found by Newton's method on the panel's interpolant (details, assumptions and where it does
//! not apply in `quadrature.rs`). About 90–100 node evaluations per VAH01 flight instead of 980
//! steps, no power function or Newton iteration per node. It agrees with the 1 s march to
//! 5·10⁻⁷ in charge and 1 µV in voltage (without the `Δt/2` term the difference would be
//! 4·10⁻⁴ and 1.1 mV: the march's own step error). A flight that stops (cutoff, capacity, the
//! fold of the power balance) is flown again by the step march, so a life's end, its segment,
//! time and voltage are exactly the march's. Rate-aware cells, non-monotone curves and steps over
//! 1 s use the step march for every flight. [`Segments::with_step_march`] turns the quadrature
//! off.
//!
//! **The step march.** A few hundred to a few thousand steps. Each step reads `F` from a table
//! ([`TABLE_INTERVALS`] linear pieces, within 10⁻⁶ of the curve; rate-aware cells evaluate their
//! curves), predicts the current linearly from the last two steps and corrects it by chord
//! iterations with the last step's derivative (1.25 per step on the VAH01 mission) until the
//! correction is below 10⁻⁵ of the current, leaving an error near 10⁻⁸ of it; `i^{−n}` and `1/i`
//! follow by series in the relative change of the current, recomputed exactly at each segment
//! start and whenever that change is above 3·10⁻³ (then a full Newton solve is used).
//! `benches/segments.rs` measures the three on the 875-flight VAH01 life (figures in the
//! README).

use crate::aero::Aircraft;
use crate::battery::Battery;
use crate::charge::{CellCharge, Charge, ChargeTime};
use crate::discharge::{Cell, CurveModel, RateBehaviour};
use crate::error::ModelError;
pub use crate::input::flight::{
    MAX_SEGMENT_S, MAX_SEGMENT_W, MAX_SEGMENTS, SegmentKind, SegmentSpec, SegmentsSpec,
};
use crate::input::flight::{check_duration, check_power};
use crate::lifetime::{Flight, FlightPlan, FlightVoltage, Mission, StopReason};
use crate::pack::{MAX_PROFILE_STEPS, Pack};
use crate::scenario::Scenario;

use super::dod::{DodPolicy, DodRef};
use super::fixed_leg::NominalLeg;

/// A resolved segment: SI power and duration.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// Name.
    pub name: Box<str>,
    /// Electric pack power, W.
    pub power_w: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// Distance covered, m (0 but for cruise).
    pub distance_m: f64,
}

impl SegmentsSpec {
    /// The segments in SI for `aircraft`, cruise segments without a speed flying at
    /// `speed_ms`.
    ///
    /// # Errors
    /// As [`Self::validate`]; a hover segment on an aircraft without a disk area; a cruise
    /// segment without a speed when `speed_ms` is `None`; a derived power or duration out of
    /// range.
    pub fn resolve(
        &self,
        aircraft: &Aircraft,
        speed_ms: Option<f64>,
    ) -> Result<Vec<Segment>, ModelError> {
        self.validate()?;
        let mut out = Vec::with_capacity(self.segment.len());
        for (k, s) in self.segment.iter().enumerate() {
            let f = |key: &str| format!("mission.segment[{k}].{key}");
            let (power, duration, distance) = match s.resolved_kind() {
                Some(SegmentKind::Power) => {
                    (s.power_w.unwrap_or(0.0), s.duration_s.unwrap_or(0.0), 0.0)
                }
                Some(SegmentKind::Hover) => {
                    let p = aircraft
                        .hover_power_w()
                        .ok_or_else(|| ModelError::Invalid {
                            field: f("kind"),
                            message: format!(
                                "the hover segment \"{}\" needs [aircraft] disk_area_m2 and \
                             figure_of_merit",
                                s.name
                            ),
                        })?;
                    (p, s.duration_s.unwrap_or(0.0), 0.0)
                }
                _ => {
                    let v = match (s.speed_kmh, speed_ms) {
                        (Some(kmh), _) => crate::units::kmh_to_ms(kmh),
                        (None, Some(v)) => v,
                        (None, None) => {
                            return Err(ModelError::Invalid {
                                field: f("speed_kmh"),
                                message: format!(
                                    "the cruise segment \"{}\" gives no speed and the study \
                                     gives none (set speed_kmh or a --speed)",
                                    s.name
                                ),
                            });
                        }
                    };
                    let d = s.distance_km.unwrap_or(0.0) * 1000.0;
                    (aircraft.electric_power_w(v), d / v, d)
                }
            };
            let power = check_power(&f("power_w"), power * self.power_scale)?;
            let duration = check_duration(&f("duration_s"), duration)?;
            out.push(Segment {
                name: s.name.as_str().into(),
                power_w: power,
                duration_s: duration,
                distance_m: distance,
            });
        }
        Ok(out)
    }
}
/// What one flight of the segments did (see [`Segments::fly`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SegmentsOutcome {
    /// The flight was flown.
    Flew {
        /// Charge drawn from the pack, C.
        charge_c: f64,
        /// Lowest cell voltage and its segment (`None` at nominal voltage).
        voltage: Option<FlightVoltage>,
    },
    /// The cutoff voltage was reached, or the power could not be delivered, in this segment.
    Cutoff {
        /// Segment index.
        segment: u16,
        /// Time into the segment, s.
        at_s: f64,
        /// The voltage when it stopped, V (0 when the power could not be delivered).
        voltage_v: f64,
    },
    /// The present capacity was used up in this segment.
    Empty {
        /// Segment index.
        segment: u16,
    },
}

/// The cell-level march of a voltage-aware pack.
#[derive(Debug, Clone)]
struct PackMarch {
    cell: Cell,
    rate_aware: bool,
    /// Cells in series × parallel.
    cells: f64,
    parallel: f64,
    /// Cell power of each segment, W.
    cell_power_w: Vec<f64>,
    /// Whole steps and the fraction of a last partial step, per segment.
    steps: Vec<(u64, f64)>,
    dt_s: f64,
    cutoff_v: f64,
    r0_ohm: f64,
    i_max: f64,
    cap_mah: f64,
    /// `F` tabulated on [`TABLE_INTERVALS`] equal intervals of `[0, C]`: `(F_k, F_{k+1} − F_k)`.
    table: Vec<[f64; 2]>,
    /// Intervals per mAh.
    table_scale: f64,
    /// Segment durations, s.
    durations_s: Vec<f64>,
    /// Per segment, the current above which the voltage is below the cutoff (or the cell's
    /// limit), A.
    i_lim: Vec<f64>,
    /// The flight by quadrature, when it applies (see [`super::quadrature`]).
    quad: Option<super::quadrature::Quadrature>,
    /// The flights from a table of the quadrature's outcome (see [`super::segment_table`]);
    /// `None` on the exact path ([`Segments::with_exact_flights`]) or without a quadrature.
    flights: Option<super::segment_table::FlightTable>,
    /// The fresh depth every flight starts at, mAh: 0, or the energy window of a charge
    /// ([`crate::charge`]).
    start_mah: f64,
}

/// Intervals of the tabulated collapsed curve (a non-rate-aware cell): linear interpolation on
/// `C/8192` (0.38 mAh for a 3 Ah cell) replaces the curve's own evaluation in the march, which
/// removes a division and a search from each step; the tabulation error is below 10⁻⁶ of `F`
/// for the cells tested (checked in the tests).
pub const TABLE_INTERVALS: usize = 8192;

/// A flight whose fresh depth ends beyond this fraction of the cell's capacity is marched step
/// by step instead of computed by quadrature (see [`Segments::uses_quadrature`]).
pub const KNEE_FRACTION: f64 = 0.9;

#[derive(Debug, Clone)]
enum Draw {
    /// Current `P_k / U` in each segment.
    Nominal { charge_c: f64 },
    /// The march of a voltage-aware pack.
    Pack(Box<PackMarch>),
}

/// A segments mission ready to fly. See the [module docs](self).
#[derive(Debug, Clone)]
pub struct Segments {
    segments: Vec<Segment>,
    duration_s: f64,
    distance_m: f64,
    policy: DodPolicy,
    dod_ref: f64,
    /// At nominal voltage, `(Ī/I_1C)/DOD_ref` of the (constant) flight: a flight's stress is
    /// this times its DOD (NaN with a pack, whose charge varies from flight to flight).
    stress_per_dod: f64,
    q0_c: f64,
    one_c_current_a: f64,
    draw: Draw,
    first: SegmentsOutcome,
    problem: Option<Box<str>>,
    speed_ms: f64,
    /// The charge before every flight, when the mission states one.
    charge: Option<Box<MissionCharge>>,
    /// Factor on every flight's stress (1 unless [`Segments::with_stress_factor`]).
    stress_factor: f64,
}

/// The charge of a segments mission: the validated table and its model on the pack's cell.
#[derive(Debug, Clone)]
pub struct MissionCharge {
    /// `[mission.charge]`, validated.
    pub charge: Charge,
    /// The charge on one cell: its energy window and its time.
    pub cell: CellCharge,
}

/// Relative change of the current below which `i^{−n}` and `1/i` are updated by their series.
const SERIES_LIMIT: f64 = 3e-3;

/// `(1 + e)^{−n}` to fourth order (error below `e⁵ < 3·10⁻¹³` for `|e| < 3·10⁻³`, `n < 1`).
#[inline]
fn pow_neg_n_series(e: f64, n: f64) -> f64 {
    let c1 = -n;
    let c2 = n * (n + 1.0) * 0.5;
    let c3 = -c2 * (n + 2.0) / 3.0;
    let c4 = -c3 * (n + 3.0) / 4.0;
    1.0 + e * (c1 + e * (c2 + e * (c3 + e * c4)))
}

/// Solves `p = i^{1−n} F − i² R` for the current on the rising branch, from `i` with
/// `y = i^{−n}` (monotone from the left: see the module docs). `None` when the power cannot be
/// delivered.
#[inline]
fn solve_current(f: f64, p: f64, rp: f64, n: f64, mut i: f64, mut y: f64) -> Option<(f64, f64)> {
    let one_minus_n = 1.0 - n;
    for _ in 0..40 {
        let g = i * y * f - i * i * rp - p;
        let dg = one_minus_n * y * f - 2.0 * i * rp;
        if dg.is_nan() || dg <= 0.0 {
            return None;
        }
        let di = -g / dg;
        let next = i + di;
        if !(next > 0.0 && next.is_finite()) {
            return None;
        }
        let e = di / i;
        y = if e.abs() < SERIES_LIMIT {
            y * pow_neg_n_series(e, n)
        } else {
            next.powf(-n)
        };
        i = next;
        if di.abs() <= 1e-11 * i {
            return Some((i, y));
        }
    }
    None
}

/// The current at the start of a segment: from the `r = 1` solution, or from the peak of `g` when
/// that lies beyond it. `None` when `p` exceeds the peak (not deliverable).
#[inline]
fn start_current(f: f64, p: f64, rp: f64, n: f64) -> Option<(f64, f64)> {
    if !(f > 0.0 && f.is_finite()) {
        return None;
    }
    let mut i = (p / f).powf(1.0 / (1.0 - n));
    if rp > 0.0 {
        let peak = ((1.0 - n) * f / (2.0 * rp)).powf(1.0 / (1.0 + n));
        if peak.powf(1.0 - n) * f - peak * peak * rp < p {
            return None;
        }
        i = i.min(peak * (1.0 - 1e-9));
    }
    solve_current(f, p, rp, n, i, i.powf(-n))
}

impl PackMarch {
    fn new(pack: &Pack, segments: &[Segment]) -> Result<Self, ModelError> {
        let cells = f64::from(pack.series()) * f64::from(pack.parallel());
        let march = pack.march_options();
        let dt_s = 3600.0 / f64::from(march.steps_per_hour);
        let mut total: u64 = 0;
        let steps = segments
            .iter()
            .map(|s| {
                let x = s.duration_s / dt_s;
                let whole = (x * (1.0 + 1e-12)).floor();
                let frac = x - whole;
                let (w, fr) = if frac > 1e-9 {
                    (whole as u64, frac)
                } else {
                    (whole as u64, 0.0)
                };
                total += w + 1;
                (w, fr)
            })
            .collect();
        if total > MAX_PROFILE_STEPS {
            return Err(ModelError::Invalid {
                field: "pack.steps_per_hour".into(),
                message: format!(
                    "one flight of the segments needs {total} march steps at {} steps per hour, \
                     above the limit of {MAX_PROFILE_STEPS}: lower steps_per_hour or shorten \
                     the segments",
                    march.steps_per_hour
                ),
            });
        }
        let cell = pack.cell().clone();
        let cap = cell.capacity_mah();
        let rate_aware = march.rate == RateBehaviour::Auto && !cell.rate_curves().is_empty();
        let (table, table_scale) = if rate_aware {
            (Vec::new(), 0.0)
        } else {
            let mut hint = usize::MAX;
            let f: Vec<f64> = (0..=TABLE_INTERVALS)
                .map(|k| {
                    eval(
                        cell.curve(),
                        cap * k as f64 / TABLE_INTERVALS as f64,
                        &mut hint,
                    )
                })
                .collect();
            (
                f.windows(2).map(|w| [w[0], w[1] - w[0]]).collect(),
                TABLE_INTERVALS as f64 / cap,
            )
        };
        let cell_power_w: Vec<f64> = segments.iter().map(|s| s.power_w / cells).collect();
        let cutoff_v = march.cutoff_voltage_v.unwrap_or(0.0);
        let i_max = cell.max_current_a().unwrap_or(f64::INFINITY);
        let i_lim = cell_power_w
            .iter()
            .map(|&p| {
                if cutoff_v > 0.0 {
                    (p / cutoff_v).min(i_max)
                } else {
                    i_max
                }
            })
            .collect();
        let quad = if rate_aware {
            None
        } else {
            super::quadrature::Quadrature::new(
                cell.curve(),
                cell.n(),
                cap,
                &cell_power_w,
                dt_s,
                // Non-increasing, to rounding (an interpolant flat between equal knots).
                table.iter().all(|[f0, df]| *df <= 1e-12 * f0.abs()),
            )
        };
        let r0_ohm = pack.cell_resistance_ohm().unwrap_or(0.0);
        let flights = quad
            .as_ref()
            .map(|_| super::segment_table::FlightTable::new(r0_ohm > 0.0));
        Ok(Self {
            durations_s: segments.iter().map(|s| s.duration_s).collect(),
            i_lim,
            quad,
            flights,
            table,
            table_scale,
            rate_aware,
            cap_mah: cell.capacity_mah(),
            i_max: cell.max_current_a().unwrap_or(f64::INFINITY),
            cell,
            cells,
            parallel: f64::from(pack.parallel()),
            cell_power_w,
            steps,
            dt_s,
            cutoff_v,
            r0_ohm,
            start_mah: 0.0,
        })
    }

    /// The most electric power one fresh cell delivers at fresh depth `x_mah` with its voltage
    /// at or above the cutoff and its current within the cell's limit, W (∞ when nothing
    /// bounds it): the peak of the power balance `g(i) = i^{1−n} F(x)` of a fresh cell (no
    /// grown resistance) over those currents. `g` rises with `i` while the voltage `F i^{−n}`
    /// falls, so the peak is at the first bound: `V = V_cutoff`, `i = (F/V_cutoff)^{1/n}`, or
    /// the maximum current.
    fn most_power_w(&self, x_mah: f64) -> f64 {
        let f = self.cell.curve().eval(x_mah);
        let n = self.cell.n();
        if f.is_nan() || f <= 0.0 {
            return 0.0;
        }
        let i_cut = if self.cutoff_v <= 0.0 {
            f64::INFINITY
        } else if n > 0.0 {
            (f / self.cutoff_v).powf(1.0 / n)
        } else if f >= self.cutoff_v {
            f64::INFINITY
        } else {
            0.0
        };
        let i = i_cut.min(self.i_max);
        if i.is_finite() {
            i.powf(1.0 - n) * f
        } else {
            f64::INFINITY
        }
    }

    /// The fresh depth of one cell at the start of segment `k` of a new pack's first flight,
    /// mAh (the earlier segments marched; NaN when they do not fly).
    fn start_depth_mah(&self, k: usize) -> f64 {
        if k == 0 {
            return self.start_mah;
        }
        let mut head = self.clone();
        head.quad = None;
        head.flights = None;
        head.cell_power_w.truncate(k);
        head.steps.truncate(k);
        head.durations_s.truncate(k);
        head.i_lim.truncate(k);
        match head.march(1.0, 1.0) {
            SegmentsOutcome::Flew { charge_c, .. } => {
                self.start_mah + charge_c / self.parallel * (1000.0 / 3600.0)
            }
            _ => f64::NAN,
        }
    }

    /// What bounds a cell's power in [`Self::most_power_w`], in words.
    fn power_bound(&self) -> String {
        if self.cutoff_v > 0.0 {
            format!(
                "above its {} V cutoff",
                crate::error::fmt_short(self.cutoff_v)
            )
        } else {
            format!(
                "within the cell's {} A maximum current",
                crate::error::fmt_short(self.i_max)
            )
        }
    }

    /// `(F, C)` at fresh depth `x` mAh and current `i`.
    #[inline]
    fn behaviour(&self, x: f64, i: f64, hint: &mut usize) -> (f64, f64) {
        if self.rate_aware {
            let _ = hint;
            self.cell.behaviour(x, i, RateBehaviour::Auto)
        } else {
            let u = (x * self.table_scale).max(0.0);
            let k = (u as usize).min(TABLE_INTERVALS - 1);
            let [f0, df] = self.table[k];
            (f0 + (u - k as f64) * df, self.cap_mah)
        }
    }

    /// The outcome of a flight at SOH `h` and grown resistance `rho = max(r − 1, 0)` by
    /// quadrature: the fresh depth at the end of each segment, mAh (a node of the table, see
    /// [`super::segment_table`]); `None` where the exact path would not answer by quadrature
    /// (the flight stops, reaches the fold, or ends in the knee).
    fn node(&self, h: f64, rho: f64) -> Option<Box<[f64]>> {
        let q = self.quad.as_ref()?;
        let mut out = vec![0.0; self.durations_s.len()];
        let f = q.fly(
            self.cell.curve(),
            h,
            self.r0_ohm * rho,
            &self.durations_s,
            &self.i_lim,
            self.start_mah,
            Some(&mut out),
        )?;
        if self.start_mah + f.charge_as * (1000.0 / 3600.0) / h
            > KNEE_FRACTION * self.cell.capacity_mah()
        {
            return None;
        }
        Some(out.into_boxed_slice())
    }

    /// One flight from the table, when the table can guarantee it (see
    /// [`super::segment_table`], "Where the exact flight is used"; the DOD limit is checked by
    /// the caller): `(charge_c, voltage)`. The table gives each segment's end depth; the end
    /// currents and voltages follow exactly from the curve there, as in the quadrature.
    fn fly_table(&self, h: f64, r: f64) -> Option<(f64, FlightVoltage)> {
        use super::segment_table::MARGIN;
        let (t, q) = (self.flights.as_ref()?, self.quad.as_ref()?);
        if !(h > 0.0 && r.is_finite()) {
            return None;
        }
        let k_seg = self.durations_s.len();
        let mut x = [0.0; MAX_SEGMENTS];
        let x = &mut x[..k_seg];
        let rho = (r - 1.0).max(0.0);
        if !t.lookup(h, rho, self.start_mah, x, &|h, rho| self.node(h, rho)) {
            return None;
        }
        let depth = x[k_seg - 1] - self.start_mah;
        if depth.is_nan()
            || depth <= 0.0
            || self.start_mah + depth * (1.0 + MARGIN) > KNEE_FRACTION * self.cell.capacity_mah()
        {
            return None;
        }
        // Each segment's end current from the curve (the voltage reserve: above the cutoff by
        // more than the margin), the lowest voltage p_k / i_k (the first on a tie, as the
        // quadrature) and the next lowest: the two must be apart by more than the margin.
        let rp = self.r0_ohm * rho;
        let (mut min_v, mut next_v, mut min_seg) = (f64::INFINITY, f64::INFINITY, 0u16);
        let mut hint = usize::MAX;
        for (k, ((&xk, &p), &lim)) in x
            .iter()
            .zip(&self.cell_power_w)
            .zip(&self.i_lim)
            .enumerate()
        {
            let i = q.end_current(k, self.cell.curve().eval_hint(xk, &mut hint), rp)?;
            if i * (1.0 + MARGIN) > lim {
                return None;
            }
            let v = p / i;
            if v < min_v {
                next_v = min_v;
                min_v = v;
                min_seg = k as u16;
            } else if v < next_v {
                next_v = v;
            }
        }
        if next_v.is_finite() && next_v - min_v <= MARGIN * min_v {
            return None;
        }
        Some((
            3.6 * h * depth * self.parallel,
            FlightVoltage {
                min_voltage_v: min_v,
                segment: min_seg,
            },
        ))
    }

    /// One flight at SOH `h` and relative resistance `r`: by quadrature when it applies and the
    /// flight flies, else by the step march (the exact path).
    fn fly(&self, h: f64, r: f64) -> SegmentsOutcome {
        if h.is_nan() || h <= 0.0 {
            return SegmentsOutcome::Empty { segment: 0 };
        }
        if let Some(q) = &self.quad
            && let Some(f) = q.fly(
                self.cell.curve(),
                h,
                self.r0_ohm * (r - 1.0).max(0.0),
                &self.durations_s,
                &self.i_lim,
                self.start_mah,
                None,
            )
            // A flight that ends in the knee of the curve (beyond KNEE_FRACTION of the cell's
            // capacity) is marched: there the march's own second-order step error, which the
            // quadrature does not reproduce, reaches the mV.
            && self.start_mah + f.charge_as * (1000.0 / 3600.0) / h
                <= KNEE_FRACTION * self.cell.capacity_mah()
        {
            return SegmentsOutcome::Flew {
                charge_c: f.charge_as * self.parallel,
                voltage: Some(FlightVoltage {
                    min_voltage_v: f.min_voltage_v,
                    segment: f.min_segment,
                }),
            };
        }
        self.march(h, r)
    }

    /// Marches one flight at SOH `h` and relative resistance `r`, step by step.
    fn march(&self, h: f64, r: f64) -> SegmentsOutcome {
        let n = self.cell.n();
        let one_minus_n = 1.0 - n;
        let rp = self.r0_ohm * (r - 1.0).max(0.0);
        let dx_per_as = 1000.0 / 3600.0 / h; // mAh of fresh depth per A·s
        let mut x = self.start_mah;
        let mut charge_as = 0.0f64;
        let mut hint = usize::MAX;
        let mut i = 1.0f64;
        let mut min_v = f64::INFINITY;
        let mut min_seg = 0u16;
        for (k, (&p, &(whole, frac))) in self.cell_power_w.iter().zip(&self.steps).enumerate() {
            let seg = k as u16;
            let cutoff = |j: u64, v: f64| SegmentsOutcome::Cutoff {
                segment: seg,
                at_s: (j as f64).min(whole as f64 + frac) * self.dt_s,
                voltage_v: v,
            };
            // Above this current the voltage p/i is below the cutoff (or the cell's limit).
            let i_lim = if self.cutoff_v > 0.0 {
                (p / self.cutoff_v).min(self.i_max)
            } else {
                self.i_max
            };
            let (f, _) = self.behaviour(x, i, &mut hint);
            let Some((mut ic, mut y)) = start_current(f, p, rp, n) else {
                return cutoff(0, 0.0);
            };
            // The exact state at the segment start; inside it, `y = i^{-n}` and `1/i` follow
            // the current by their series (see the module docs), the Newton step uses the
            // derivative of the previous step, and the current is predicted linearly.
            let mut inv_i = 1.0 / ic;
            let mut dg = one_minus_n * y * f - 2.0 * ic * rp;
            let mut inv_dg = 1.0 / dg;
            let mut i_prev = ic;
            let mut i_top = ic;
            let total = whole + u64::from(frac > 0.0);
            // Steps 0..total; the last one is `frac` long when the segment is not whole steps.
            // Step j uses the state reached after step j−1; one more evaluation at the end state.
            for j in 0..=total {
                if j > 0 {
                    let (f, cap) = self.behaviour(x, ic, &mut hint);
                    if x >= cap {
                        return SegmentsOutcome::Empty { segment: seg };
                    }
                    // Chord iterations from the linear prediction with the previous step's
                    // derivative; each one shrinks the error by the relative change of the
                    // derivative over a step (≤ 10⁻³), so |Δi| ≤ 10⁻⁵ i leaves an error below
                    // ≈ 10⁻⁸ i — four orders below the march's own step error.
                    let mut e = (ic - i_prev) * inv_i;
                    let mut it = ic * (1.0 + e);
                    let mut fast = dg > 0.0 && e.abs() < SERIES_LIMIT;
                    let mut yy = y * pow_neg_n_series(e, n);
                    let mut converged = false;
                    let mut rounds = 0;
                    while fast && rounds < 4 {
                        rounds += 1;
                        let g = it * yy * f - it * it * rp - p;
                        let di = -g * inv_dg;
                        it += di;
                        e = (it - ic) * inv_i;
                        if e.abs() >= SERIES_LIMIT {
                            fast = false;
                            break;
                        }
                        yy = y * pow_neg_n_series(e, n);
                        if di.abs() <= 1e-5 * ic {
                            converged = true;
                            break;
                        }
                    }
                    i_prev = ic;
                    if fast && converged {
                        y = yy;
                        inv_i *= 1.0 + e * (-1.0 + e * (1.0 + e * (-1.0 + e)));
                        ic = it;
                    } else {
                        let Some((i2, y2)) = solve_current(f, p, rp, n, ic, y) else {
                            return cutoff(j, 0.0);
                        };
                        ic = i2;
                        y = y2;
                        inv_i = 1.0 / ic;
                    }
                    dg = one_minus_n * y * f - 2.0 * ic * rp;
                    inv_dg = 1.0 / dg;
                    if dg <= 0.0 || dg.is_nan() {
                        return cutoff(j, 0.0);
                    }
                    i_top = i_top.max(ic);
                }
                if ic > i_lim {
                    return cutoff(j, p / ic);
                }
                if j == total {
                    break;
                }
                let dt = if j == whole {
                    frac * self.dt_s
                } else {
                    self.dt_s
                };
                let dq = ic * dt;
                charge_as += dq;
                x += dq * dx_per_as;
            }
            // At constant power the lowest voltage of the segment is at its highest current.
            let v = p / i_top;
            if v < min_v {
                min_v = v;
                min_seg = seg;
            }
            i = ic;
        }
        SegmentsOutcome::Flew {
            charge_c: charge_as * self.parallel,
            voltage: Some(FlightVoltage {
                min_voltage_v: min_v,
                segment: min_seg,
            }),
        }
    }
}

#[inline]
fn eval(curve: &CurveModel, x: f64, hint: &mut usize) -> f64 {
    curve.eval_hint(x, hint)
}

impl Segments {
    /// The segments mission of `scenario`: nominal voltage without a pack, the segment march
    /// with one. `speed_ms` is the study's cruise speed (for cruise segments without their
    /// own).
    ///
    /// # Errors
    /// As [`SegmentsSpec::resolve`], or a march longer than [`MAX_PROFILE_STEPS`] steps.
    pub fn new(
        spec: &SegmentsSpec,
        scenario: &Scenario,
        speed_ms: Option<f64>,
    ) -> Result<Self, ModelError> {
        Self::with_policy(spec, spec.validate()?, scenario, speed_ms)
    }

    /// [`Self::new`] of a spec already validated into `policy` (its own values not checked
    /// again: [`crate::input::CheckedMission`]).
    pub(crate) fn with_policy(
        spec: &SegmentsSpec,
        policy: DodPolicy,
        scenario: &Scenario,
        speed_ms: Option<f64>,
    ) -> Result<Self, ModelError> {
        let segments = spec.resolve(&scenario.aircraft, speed_ms)?;
        let b = &scenario.battery;
        let charge = match (&spec.charge, &scenario.pack) {
            (None, _) => None,
            (Some(_), None) => {
                return Err(ModelError::Invalid {
                    field: "mission.charge".into(),
                    message: "a charge needs a voltage-aware [pack] with full_voltage_v: its \
                              energy window is a depth on the cell's curve"
                        .into(),
                });
            }
            (Some(c), Some(pack)) => {
                let charge = c.validate()?;
                let full = pack.full_voltage_v().ok_or_else(|| ModelError::Invalid {
                    field: "pack.full_voltage_v".into(),
                    message: "is required by [mission.charge]: the charge voltage of one cell \
                              to which its capacity was measured, V (4.2 for most Li-ion cells' \
                              capacity checks)"
                        .into(),
                })?;
                let one_c_cell_a = b.one_c_current_a() / f64::from(pack.parallel());
                let cell = CellCharge::new(
                    pack.cell(),
                    full,
                    &charge,
                    one_c_cell_a,
                    pack.charge_resistance_ohm(),
                )?;
                Some(Box::new(MissionCharge { charge, cell }))
            }
        };
        let draw = match &scenario.pack {
            None => Draw::Nominal {
                charge_c: segments
                    .iter()
                    .map(|s| s.power_w / b.voltage_v() * s.duration_s)
                    .sum(),
            },
            Some(pack) => {
                let mut m = PackMarch::new(pack, &segments)?;
                if let Some(c) = &charge {
                    m.start_mah = c.cell.start_depth_mah();
                }
                Draw::Pack(Box::new(m))
            }
        };
        let mut m = Self::assemble(segments, policy, b, draw, speed_ms.unwrap_or(0.0));
        m.charge = charge;
        Ok(if spec.exact_flights {
            m.with_exact_flights()
        } else {
            m
        })
    }

    fn assemble(
        segments: Vec<Segment>,
        policy: DodPolicy,
        b: &Battery,
        draw: Draw,
        speed_ms: f64,
    ) -> Self {
        let duration_s = segments.iter().map(|s| s.duration_s).sum();
        let distance_m = segments.iter().map(|s| s.distance_m).sum();
        let mut m = Self {
            segments,
            duration_s,
            distance_m,
            policy,
            dod_ref: policy.dod_max(),
            stress_per_dod: f64::NAN,
            q0_c: b.capacity_c(),
            one_c_current_a: b.one_c_current_a(),
            draw,
            first: SegmentsOutcome::Empty { segment: 0 },
            problem: None,
            speed_ms,
            charge: None,
            stress_factor: 1.0,
        };
        m.settle();
        m
    }

    /// The first flight, its problem and the first-flight DOD reference.
    fn settle(&mut self) {
        self.first = self.fly_exact(self.q0_c, 1.0);
        self.problem = self.first_problem().map(String::into_boxed_str);
        self.dod_ref = self.policy.dod_max();
        if self.policy.dod_ref() == DodRef::FirstFlight
            && let SegmentsOutcome::Flew { charge_c, .. } = self.first
        {
            self.dod_ref = charge_c / self.q0_c;
        }
        self.settle_stress();
    }

    /// At nominal voltage, the stress per DOD of every flight.
    fn settle_stress(&mut self) {
        if let Draw::Nominal { charge_c } = self.draw {
            // As `FixedLeg::with_charge`: C-rate of the mean current, then over DOD_ref (and
            // the charge term's factor, as `FixedLeg::with_stress_factor`).
            let c_rate = charge_c / self.duration_s / self.one_c_current_a;
            self.stress_per_dod = c_rate / self.dod_ref;
            if self.stress_factor != 1.0 {
                self.stress_per_dod *= self.stress_factor;
            }
        }
    }

    /// The same mission with every flight's stress multiplied by `factor ≥ 0` (the charge term
    /// of a fade law carried by the mission: [`super::FixedLeg::with_stress_factor`]); a factor
    /// of 1 changes nothing.
    #[must_use]
    pub fn with_stress_factor(mut self, factor: f64) -> Self {
        if factor != 1.0 {
            self.stress_factor *= factor;
            self.settle_stress();
        }
        self
    }

    /// The same mission flown by the step march alone (no quadrature, see the module docs,
    /// "Cost"): the reference the quadrature is tested against, and the baseline of
    /// `benches/segments.rs`.
    pub fn with_step_march(mut self) -> Self {
        if let Draw::Pack(m) = &mut self.draw {
            m.quad = None;
            m.flights = None;
        }
        self.settle();
        self
    }

    /// The same mission with every flight computed exactly (the quadrature, the step march
    /// where it stops; no table of flights, see [`super::segment_table`]): the exact path the
    /// table is tested against, and `--exact` of the single-life commands.
    pub fn with_exact_flights(mut self) -> Self {
        if let Draw::Pack(m) = &mut self.draw {
            m.flights = None;
        }
        self
    }

    /// The same mission answering flights from a new, empty table of flights (the default of
    /// [`Self::new`]; nothing where the quadrature does not apply, see [`Self::uses_table`]).
    pub fn with_table(mut self) -> Self {
        if let Draw::Pack(m) = &mut self.draw {
            m.flights = m
                .quad
                .as_ref()
                .map(|_| super::segment_table::FlightTable::new(m.r0_ohm > 0.0));
        }
        self
    }

    /// Nodes of the table computed so far.
    #[cfg(test)]
    pub(crate) fn table_nodes(&self) -> usize {
        match &self.draw {
            Draw::Pack(m) => m.flights.as_ref().map_or(0, |t| t.count_nodes()),
            Draw::Nominal { .. } => 0,
        }
    }

    /// Whether flights are answered from a table where it can guarantee them (the default
    /// with a quadrature; see [`super::segment_table`]).
    pub fn uses_table(&self) -> bool {
        matches!(&self.draw, Draw::Pack(m) if m.flights.is_some())
    }

    /// Whether flights that fly are computed by quadrature (a voltage-aware pack of a cell
    /// without per-current curves, steps of at most 1 s, a monotone positive curve); even then
    /// a flight that ends beyond [`KNEE_FRACTION`] of the cell's capacity is marched.
    pub fn uses_quadrature(&self) -> bool {
        matches!(&self.draw, Draw::Pack(m) if m.quad.is_some())
    }

    /// One flight with the pack at `capacity_c` coulombs and relative resistance `r`: from
    /// the table where it can guarantee the outcome ([`super::segment_table`]), else exactly
    /// ([`Self::fly_exact`]).
    pub fn fly(&self, capacity_c: f64, r: f64) -> SegmentsOutcome {
        if let Draw::Pack(m) = &self.draw
            && let Some((charge_c, voltage)) = m.fly_table(capacity_c / self.q0_c, r)
        {
            // A DOD within the margin of dod_max: the exact flight decides.
            let dod_max = self.policy.dod_max();
            if charge_c / capacity_c < dod_max * (1.0 - super::segment_table::MARGIN) {
                return SegmentsOutcome::Flew {
                    charge_c,
                    voltage: Some(voltage),
                };
            }
        }
        self.fly_exact(capacity_c, r)
    }

    /// One flight computed exactly: by quadrature where it applies and the flight flies, else
    /// by the step march (module docs, "Cost").
    pub fn fly_exact(&self, capacity_c: f64, r: f64) -> SegmentsOutcome {
        match &self.draw {
            Draw::Nominal { charge_c } => SegmentsOutcome::Flew {
                charge_c: *charge_c,
                voltage: None,
            },
            Draw::Pack(m) => m.fly(capacity_c / self.q0_c, r),
        }
    }

    /// The resolved segments.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }
    /// Name of segment `k`.
    pub fn segment_name(&self, k: u16) -> &str {
        self.segments.get(usize::from(k)).map_or("?", |s| &s.name)
    }
    /// Total duration of a flight, s.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }
    /// Cruise speed of the study, m/s (0 when none was given).
    pub fn speed_ms(&self) -> f64 {
        self.speed_ms
    }
    /// The first flight on a new pack.
    pub fn first(&self) -> SegmentsOutcome {
        self.first
    }
    /// Charge of the first flight, C (0 when it cannot be flown).
    pub fn first_charge_c(&self) -> f64 {
        match self.first {
            SegmentsOutcome::Flew { charge_c, .. } => charge_c,
            _ => 0.0,
        }
    }
    /// Mean current of the first flight, A (0 when it cannot be flown).
    pub fn first_current_a(&self) -> f64 {
        self.first_charge_c() / self.duration_s
    }
    /// Why a new pack cannot fly the mission, naming the segment, when it cannot.
    pub fn start_problem(&self) -> Option<&str> {
        self.problem.as_deref()
    }

    fn first_problem(&self) -> Option<String> {
        match self.first {
            SegmentsOutcome::Flew { charge_c, .. } => {
                let dod = charge_c / self.q0_c;
                (dod > self.policy.dod_max()).then(|| {
                    format!(
                        "a new pack needs a depth of discharge of {:.3}, above dod_max = {}",
                        dod,
                        self.policy.dod_max()
                    )
                })
            }
            SegmentsOutcome::Cutoff {
                segment,
                at_s,
                voltage_v,
            } => {
                let name = self.segment_name(segment);
                let k = usize::from(segment);
                let power = crate::error::fmt_short(self.segments[k].power_w);
                let Draw::Pack(m) = &self.draw else {
                    return Some(format!("a new pack cannot fly segment \"{name}\""));
                };
                Some(if at_s > 0.0 && voltage_v > 0.0 {
                    // Flown part of the way: the fresh pack runs down to the cutoff in it.
                    format!(
                        "a new pack reaches its {} V cutoff {at_s:.0} s into segment \"{name}\" \
                         (power_w = {power} W)",
                        crate::error::fmt_short(m.cutoff_v)
                    )
                } else if at_s > 0.0 {
                    format!(
                        "a new pack cannot deliver the power of segment \"{name}\" (power_w = \
                         {power} W) {at_s:.0} s into it"
                    )
                } else {
                    // Not even at the segment's start: more than the fresh pack can deliver.
                    let most = m.most_power_w(m.start_depth_mah(k)) * m.cells;
                    format!(
                        "a new pack cannot fly segment \"{name}\": its power_w = {power} W is \
                         more than the {} W the fresh pack delivers at its start {}",
                        crate::error::fmt_sig(most, 4),
                        m.power_bound()
                    )
                })
            }
            SegmentsOutcome::Empty { segment } => Some(format!(
                "a new pack is empty during segment \"{}\"",
                self.segment_name(segment)
            )),
        }
    }
}

impl Mission for Segments {
    #[inline]
    fn plan(&self, flight: u64, capacity_c: f64) -> FlightPlan {
        self.plan_aged(flight, capacity_c, 1.0)
    }

    #[inline]
    fn plan_aged(&self, _flight: u64, capacity_c: f64, r: f64) -> FlightPlan {
        if let Draw::Nominal { charge_c } = self.draw {
            // The nominal leg's flight, written as [`NominalLeg`]'s so that the two agree bit for
            // bit ([`Self::nominal_leg`]): the stress is `(C-rate / DOD_ref) · DOD`.
            return self.nominal_leg_flight(charge_c, capacity_c);
        }
        match self.fly(capacity_c, r) {
            SegmentsOutcome::Flew { charge_c, voltage } => {
                let dod = charge_c / capacity_c;
                if dod.is_nan() || dod > self.policy.dod_max() {
                    return FlightPlan::Stop(StopReason::DodLimit);
                }
                let c_rate = charge_c / self.duration_s / self.one_c_current_a;
                FlightPlan::Fly(Flight {
                    duration_s: self.duration_s,
                    distance_m: self.distance_m,
                    charge_c,
                    dod,
                    stress: c_rate * dod / self.dod_ref * self.stress_factor,
                    voltage,
                })
            }
            SegmentsOutcome::Cutoff { segment, .. } => {
                FlightPlan::Stop(StopReason::VoltageCutoff { segment })
            }
            SegmentsOutcome::Empty { .. } => FlightPlan::Stop(StopReason::DodLimit),
        }
    }
}

impl Segments {
    /// A nominal-voltage flight (every flight draws `charge_c`): [`NominalLeg`]'s plan.
    #[inline(always)]
    fn nominal_leg_flight(&self, charge_c: f64, capacity_c: f64) -> FlightPlan {
        let dod = charge_c / capacity_c;
        if dod.is_nan() || dod > self.policy.dod_max() {
            return FlightPlan::Stop(StopReason::DodLimit);
        }
        FlightPlan::Fly(Flight {
            duration_s: self.duration_s,
            distance_m: self.distance_m,
            charge_c,
            dod,
            stress: self.stress_per_dod * dod,
            voltage: None,
        })
    }

    /// The same mission as a [`NominalLeg`] when it is flown at nominal voltage (no `[pack]`):
    /// every flight draws the same charge, so a flight is a nominal fixed leg's of that charge,
    /// duration and distance, and the two plan every flight bit for bit alike (the stress is
    /// `(Ī/I_1C)/DOD_ref · DOD` in both). Lets a fleet fly segment routes in the vector lanes of
    /// [`crate::lifetime::packs`]. `None` with a voltage-aware pack (the march) or when a new
    /// pack cannot fly it.
    pub fn nominal_leg(&self) -> Option<NominalLeg> {
        let Draw::Nominal { charge_c } = self.draw else {
            return None;
        };
        if self.problem.is_some() {
            return None;
        }
        Some(NominalLeg::from_segments(
            self.distance_m,
            self.speed_ms,
            self.duration_s,
            self.policy,
            charge_c,
            self.stress_per_dod,
            self.q0_c,
            self.one_c_current_a,
        ))
    }

    /// The 1C current of the battery, A.
    pub fn one_c_current_a(&self) -> f64 {
        self.one_c_current_a
    }

    /// The charge before every flight, when the mission states one.
    pub fn charge(&self) -> Option<&MissionCharge> {
        self.charge.as_deref()
    }

    /// The time of the charge that refills a flight of charge `charge_c` (C, the pack's), flown
    /// with the pack at `capacity_c` and relative resistance `r`; `None` without a charge, a
    /// voltage-aware pack or a charge resistance (see [`CellCharge::time`]).
    pub fn charge_time(&self, charge_c: f64, capacity_c: f64, r: f64) -> Option<ChargeTime> {
        let (c, Draw::Pack(m)) = (self.charge.as_deref()?, &self.draw) else {
            return None;
        };
        let h = capacity_c / self.q0_c;
        let x_start = m.start_mah + charge_c / m.parallel / 3.6 / h;
        c.cell.time(x_start, h, m.r0_ohm * (r - 1.0).max(0.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::discharge::{MarchOptions, presets, simulate};
    use crate::lifetime::{LifetimeOptions, simulate_with};
    use crate::pack::PackSpec;
    use crate::params::ScenarioSpec;
    use crate::resistance::ResistanceSpec;

    /// `three(60.0)` on a cell with R0 = 0.05 Ω whose cutoff is `below_v` under the lowest
    /// voltage of the fresh pack's first flight: a life that ends at the cutoff.
    fn cutoff_below_fresh(below_v: f64) -> (Scenario, Segments) {
        let fresh = Segments::new(&three(60.0), &scenario(None, Some(0.05)), None).unwrap();
        let SegmentsOutcome::Flew {
            voltage: Some(v), ..
        } = fresh.first()
        else {
            panic!("the fresh pack flies with a voltage record")
        };
        let s = scenario(Some(v.min_voltage_v - below_v), Some(0.05));
        let m = Segments::new(&three(60.0), &s, None).unwrap();
        (s, m)
    }

    fn scenario(cutoff: Option<f64>, r0: Option<f64>) -> Scenario {
        ScenarioSpec {
            pack: Some(PackSpec {
                cutoff_voltage_v: cutoff,
                cell_resistance_ohm: r0,
                ..PackSpec::with_cell(1, 1, presets::electrify_1300())
            }),
            ..ScenarioSpec::default()
        }
        .validate()
        .unwrap()
    }

    fn three(p_hi: f64) -> SegmentsSpec {
        SegmentsSpec {
            segment: vec![
                SegmentSpec::power("takeoff", p_hi, 75.0),
                SegmentSpec::power("cruise", 20.0, 800.0),
                SegmentSpec::power("landing", p_hi, 105.0),
            ],
            dod_max: 1.0,
            dod_ref: DodRef::Design,
            power_scale: 1.0,
            charge: None,
            exact_flights: false,
        }
    }

    #[test]
    fn duplicate_segment_names_are_refused_naming_the_second() {
        let mut spec = three(54.0);
        assert!(spec.validate().is_ok());
        spec.segment[2].name = "takeoff".into();
        let e = spec.validate().unwrap_err().to_string();
        assert!(
            e.starts_with("invalid mission.segment[2].name: duplicate segment name \"takeoff\""),
            "{e}"
        );
        assert!(e.contains("also mission.segment[0]"), "{e}");
    }

    #[test]
    fn one_segment_equals_the_cell_march() {
        // A single constant-power segment of whole steps is Traub's march (Eq. 5–7).
        let s = scenario(None, None);
        let spec = SegmentsSpec {
            segment: vec![SegmentSpec::power("hold", 34.0, 600.0)],
            ..three(34.0)
        };
        let m = Segments::new(&spec, &s, None).unwrap();
        let SegmentsOutcome::Flew { charge_c, voltage } = m.fly(s.battery.capacity_c(), 1.0) else {
            panic!("should fly");
        };
        let opts = MarchOptions {
            steps_per_hour: 3600,
            ..MarchOptions::default()
        };
        let mut rows = Vec::new();
        simulate(
            s.pack.as_ref().unwrap().cell(),
            34.0,
            &opts,
            Some(&mut rows),
        )
        .unwrap();
        let want_mah = rows[599].discharged_mah;
        // Equal to the march but for the tabulation of F (below 1e-6 of F).
        assert!(
            (charge_c / 3.6 / want_mah - 1.0).abs() < 1e-6,
            "{} vs {want_mah}",
            charge_c / 3.6
        );
        // Lowest voltage is at the end state: below the last step's voltage.
        let v = voltage.unwrap();
        assert!(v.min_voltage_v < rows[599].voltage_v && v.min_voltage_v > rows[650].voltage_v);
    }

    #[test]
    fn grown_resistance_lowers_the_voltage_and_draws_more_charge() {
        let s = scenario(None, Some(0.05));
        let m = Segments::new(&three(60.0), &s, None).unwrap();
        let q0 = s.battery.capacity_c();
        let (
            SegmentsOutcome::Flew {
                charge_c: a,
                voltage: va,
            },
            SegmentsOutcome::Flew {
                charge_c: b,
                voltage: vb,
            },
        ) = (m.fly(q0, 1.0), m.fly(q0, 1.5))
        else {
            panic!("both fly");
        };
        assert!(b > a);
        let (va, vb) = (va.unwrap(), vb.unwrap());
        assert!(vb.min_voltage_v < va.min_voltage_v);
        assert_eq!(m.segment_name(va.segment), "landing");
        // A faded pack draws a deeper fraction.
        let SegmentsOutcome::Flew { charge_c: c, .. } = m.fly(0.8 * q0, 1.0) else {
            panic!()
        };
        assert!(c / (0.8 * q0) > a / q0);
    }

    #[test]
    fn tabulated_curve_is_within_a_millionth_of_the_curve() {
        let s = scenario(None, None);
        let m = Segments::new(&three(60.0), &s, None).unwrap();
        let Draw::Pack(march) = &m.draw else { panic!() };
        let cell = s.pack.as_ref().unwrap().cell();
        let mut worst = 0.0f64;
        for k in 0..=10_000 {
            let x = cell.capacity_mah() * f64::from(k) / 10_000.0 * 0.999_9;
            let mut hint = usize::MAX;
            let (f, _) = march.behaviour(x, 1.0, &mut hint);
            worst = worst.max((f / cell.curve().eval(x) - 1.0).abs());
        }
        assert!(worst < 1e-6, "{worst:e}");
    }

    #[test]
    fn current_solves_the_power_balance() {
        let (f, p, rp, n) = (12.0, 50.0, 0.02, 0.05);
        let (i, y) = start_current(f, p, rp, n).unwrap();
        let v = f / i.powf(n) - i * rp;
        assert!((i * v / p - 1.0).abs() < 1e-10);
        assert!((y / i.powf(-n) - 1.0).abs() < 1e-12);
        // Warm start from a nearby current converges to the same root.
        let (i2, _) = solve_current(f, p * 1.0001, rp, n, i, y).unwrap();
        let v2 = f / i2.powf(n) - i2 * rp;
        assert!((i2 * v2 / (p * 1.0001) - 1.0).abs() < 1e-10);
        // Above the peak of i^{1-n} F - i² R no current delivers the power.
        assert!(start_current(f, 1e5, rp, n).is_none());
    }

    #[test]
    fn cutoff_names_the_segment_and_ends_the_life() {
        let (s, m) = cutoff_below_fresh(0.1);
        assert!(m.start_problem().is_none(), "{:?}", m.start_problem());
        let law = crate::fade::Sqrt { alpha: 0.01 };
        let life = simulate_with(
            &s.battery,
            &law,
            Some(
                ResistanceSpec::Linear { alpha: 0.01 }
                    .validate("test")
                    .unwrap(),
            ),
            &m,
            &LifetimeOptions::default(),
            None,
        );
        let StopReason::VoltageCutoff { segment } = life.stop else {
            panic!("{:?}", life.stop);
        };
        assert!(life.cycles > 1);
        assert!(life.final_resistance_factor > 1.0);
        assert_eq!(m.segment_name(segment), "landing");
        // A cutoff a new pack reaches at once: the first flight is refused, naming it.
        let s = scenario(Some(11.2), None);
        let m = Segments::new(&three(60.0), &s, None).unwrap();
        let why = m.start_problem().unwrap();
        assert!(why.contains("segment \"takeoff\""), "{why}");
    }

    #[test]
    fn a_power_above_what_the_fresh_pack_delivers_names_the_segment_and_the_most_it_can() {
        // Traub's cell, 10 V cutoff: a fresh cell delivers at most i^{1−n} F(x) at the current
        // i = (F(x)/10 V)^{1/n} where its voltage reaches the cutoff (audit 2, finding G8).
        let s = scenario(Some(10.0), None);
        let cell = s.pack.as_ref().unwrap().cell();
        let (f0, n) = (cell.curve().eval(0.0), cell.n());
        let most = (f0 / 10.0).powf(1.0 / n).powf(1.0 - n) * f0;
        let takeoff = |p: f64| {
            let mut m = three(60.0);
            m.segment[0] = SegmentSpec::power("takeoff", p, 75.0);
            Segments::new(&m, &s, None).unwrap()
        };
        let why = takeoff(1.02 * most).start_problem().unwrap().to_string();
        assert_eq!(
            why,
            format!(
                "a new pack cannot fly segment \"takeoff\": its power_w = {} W is more than the \
                 {} W the fresh pack delivers at its start above its 10 V cutoff",
                crate::error::fmt_short(1.02 * most),
                crate::error::fmt_sig(most, 4)
            )
        );
        // Just below the bound the fresh pack starts the segment (it reaches the cutoff in it).
        let below = takeoff(0.98 * most);
        let why = below.start_problem().unwrap();
        assert!(
            why.starts_with("a new pack reaches its 10 V cutoff"),
            "{why}"
        );
        assert!(
            why.contains("into segment \"takeoff\" (power_w = "),
            "{why}"
        );
        // A later segment's bound is at the depth the earlier ones leave: lower than at D = 0.
        let mut m = three(50.0);
        m.segment[2] = SegmentSpec::power("landing", 1e6, 105.0);
        let why = Segments::new(&m, &s, None)
            .unwrap()
            .start_problem()
            .unwrap()
            .to_string();
        let at = why.split("more than the ").nth(1).unwrap();
        let landing_most: f64 = at.split(' ').next().unwrap().parse().unwrap();
        assert!(
            why.starts_with("a new pack cannot fly segment \"landing\": its power_w = 1000000 W"),
            "{why}"
        );
        assert!(landing_most < most, "{landing_most} vs {most}");
    }

    proptest::proptest! {
        #[test]
        fn a_nominal_segments_mission_is_its_nominal_leg_bit_for_bit(
            p_hi in 1e3f64..2e5, p_lo in 1e3f64..1e5, t_lo in 10.0f64..3000.0,
            soh in 0.05f64..1.0, dod_max in 0.3f64..1.0, first in proptest::bool::ANY,
        ) {
            // The fleet flies a segment route without a pack as its nominal leg in the vector
            // lanes: every flight (fly or stop, every field's bits) must be the segments' own.
            let s = ScenarioSpec::default().validate().unwrap();
            let mut spec = three(p_hi);
            spec.segment[1] = SegmentSpec::power("cruise", p_lo, t_lo);
            spec.dod_max = dod_max;
            spec.dod_ref = if first { DodRef::FirstFlight } else { DodRef::Design };
            let m = Segments::new(&spec, &s, None).unwrap();
            let q = soh * s.battery.capacity_c();
            match m.nominal_leg() {
                Some(leg) => {
                    proptest::prop_assert_eq!(leg.plan(7, q), m.plan_aged(7, q, 1.3));
                    proptest::prop_assert_eq!(leg.duration_s().to_bits(), m.duration_s().to_bits());
                    proptest::prop_assert_eq!(leg.charge_c().to_bits(), m.first_charge_c().to_bits());
                }
                // Only a mission a new pack cannot fly has none.
                None => proptest::prop_assert!(m.start_problem().is_some()),
            }
        }
    }

    #[test]
    fn a_pack_segments_mission_has_no_nominal_leg() {
        let s = scenario(None, Some(0.05));
        assert!(
            Segments::new(&three(60.0), &s, None)
                .unwrap()
                .nominal_leg()
                .is_none()
        );
    }

    #[test]
    fn nominal_voltage_current_is_power_over_voltage() {
        let s = ScenarioSpec::default().validate().unwrap();
        let m = Segments::new(&three(60_000.0), &s, None).unwrap();
        let want = (60_000.0 * 180.0 + 20.0 * 800.0) / 250.0;
        assert!((m.first_charge_c() / want - 1.0).abs() < 1e-12);
        let FlightPlan::Fly(f) = m.plan(1, s.battery.capacity_c()) else {
            panic!()
        };
        // Stress = C-rate of the mean current × DOD / dod_max.
        let c_rate = want / 980.0 / 80.0;
        assert!((f.stress / (c_rate * f.dod) - 1.0).abs() < 1e-12);
        assert!(f.voltage.is_none());
    }

    #[test]
    fn bad_segments_are_refused_naming_the_field() {
        let s = ScenarioSpec::default().validate().unwrap();
        for (p, t, field) in [
            (0.0, 10.0, "segment[1].power_w"),
            (-5.0, 10.0, "segment[1].power_w"),
            (f64::NAN, 10.0, "segment[1].power_w"),
            (10.0, 0.0, "segment[1].duration_s"),
            (10.0, f64::INFINITY, "segment[1].duration_s"),
        ] {
            let mut spec = three(60.0);
            spec.segment[1] = SegmentSpec::power("cruise", p, t);
            let e = Segments::new(&spec, &s, None).unwrap_err().to_string();
            assert!(e.contains(field), "{e}");
        }
        let mut spec = three(60.0);
        spec.segment[0].kind = Some(SegmentKind::Hover);
        spec.segment[0].power_w = None;
        let e = Segments::new(&spec, &s, None).unwrap_err().to_string();
        assert!(e.contains("disk_area_m2"), "{e}");
        spec.segment.clear();
        assert!(spec.validate().is_err());
    }

    #[test]
    fn hover_and_cruise_powers_come_from_the_aircraft() {
        let mut spec = ScenarioSpec::default();
        spec.aircraft.disk_area_m2 = Some(10.0);
        spec.aircraft.figure_of_merit = Some(0.7);
        let s = spec.validate().unwrap();
        let seg = SegmentsSpec {
            segment: vec![
                SegmentSpec {
                    kind: Some(SegmentKind::Hover),
                    power_w: None,
                    ..SegmentSpec::power("hover", 0.0, 60.0)
                },
                SegmentSpec {
                    kind: None,
                    power_w: None,
                    duration_s: None,
                    speed_kmh: None,
                    distance_km: Some(30.0),
                    name: "cruise".into(),
                },
            ],
            ..three(1.0)
        };
        let v = crate::units::kmh_to_ms(120.0);
        let r = seg.resolve(&s.aircraft, Some(v)).unwrap();
        let w = s.aircraft.weight_n();
        let hover = w.powf(1.5) / (0.7 * (2.0 * 1.1 * 10.0f64).sqrt());
        assert!((r[0].power_w / hover - 1.0).abs() < 1e-12);
        assert!((r[1].power_w / s.aircraft.electric_power_w(v) - 1.0).abs() < 1e-12);
        assert!((r[1].duration_s - 30_000.0 / v).abs() < 1e-9);
        assert!(seg.resolve(&s.aircraft, None).is_err());
    }

    proptest::proptest! {
        #[test]
        fn more_power_or_resistance_never_raises_the_voltage(
            p_hi in 30.0f64..70.0, p_lo in 5.0f64..25.0, extra in 1.0f64..1.5,
            soh in 0.75f64..1.0, r in 1.0f64..1.8,
        ) {
            // Invariants of the march: more power, a more faded pack or a grown resistance
            // never give a higher lowest voltage, and never draw less charge.
            let s = scenario(None, Some(0.05));
            let mk = |k: f64| {
                let mut m = three(p_hi * k);
                m.segment[1] = SegmentSpec::power("cruise", p_lo * k, 300.0);
                Segments::new(&m, &s, None).unwrap()
            };
            let (base, more) = (mk(1.0), mk(extra));
            let q0 = s.battery.capacity_c();
            let fly = |m: &Segments, h: f64, r: f64| match m.fly(h * q0, r) {
                SegmentsOutcome::Flew { charge_c, voltage } => Some((charge_c, voltage.unwrap().min_voltage_v)),
                _ => None,
            };
            let a = fly(&base, soh, r);
            for b in [fly(&more, soh, r), fly(&base, soh * 0.97, r), fly(&base, soh, r * 1.1)] {
                match (a, b) {
                    (Some((qa, va)), Some((qb, vb))) => {
                        proptest::prop_assert!(vb <= va + 1e-9, "{vb} > {va}");
                        proptest::prop_assert!(qb >= qa * (1.0 - 1e-9), "{qb} < {qa}");
                    }
                    // The harder flight may stop where the easier one flies, not the reverse.
                    (None, Some(_)) => proptest::prop_assert!(false, "easier flight stopped"),
                    _ => {}
                }
            }
        }
    }

    proptest::proptest! {
        #[test]
        fn quadrature_equals_the_step_march(
            p_hi in 30.0f64..70.0, p_lo in 5.0f64..25.0, t_lo in 50.0f64..900.0,
            soh in 0.7f64..1.0, r in 1.0f64..2.0, r0 in 0.001f64..0.08,
        ) {
            // On Traub's cell (rational F), any three segments, SOH and grown resistance: a
            // flight that flies by quadrature gives the march's charge within 2·10⁻⁵ and its
            // lowest voltage within 1 mV, in the same segment; any other flight is the march's.
            // (Scanned: below 10⁻⁶ and 20 µV but for flights ending in the knee, where the
            // march's own second-order step error grows, up to 1.5 mV: those, beyond
            // KNEE_FRACTION of the capacity, are marched.)
            let s = scenario(None, Some(r0));
            let mut spec = three(p_hi);
            spec.segment[1] = SegmentSpec::power("cruise", p_lo, t_lo);
            let quad = Segments::new(&spec, &s, None).unwrap();
            proptest::prop_assert!(quad.uses_quadrature());
            let step = quad.clone().with_step_march();
            let q0 = s.battery.capacity_c();
            match (quad.fly_exact(soh * q0, r), step.fly(soh * q0, r)) {
                (
                    SegmentsOutcome::Flew { charge_c: qa, voltage: Some(va) },
                    SegmentsOutcome::Flew { charge_c: qb, voltage: Some(vb) },
                ) => {
                    proptest::prop_assert!((qa / qb - 1.0).abs() < 2e-5, "{qa} vs {qb}");
                    proptest::prop_assert!(
                        (va.min_voltage_v - vb.min_voltage_v).abs() < 1e-3,
                        "{va:?} vs {vb:?}"
                    );
                    proptest::prop_assert_eq!(va.segment, vb.segment);
                }
                (a, b) => proptest::prop_assert_eq!(a, b),
            }
        }
    }

    #[test]
    fn the_step_march_is_used_where_the_quadrature_does_not_apply() {
        // Steps longer than 1 s: every flight is marched (and equals the step march exactly).
        let mut spec = ScenarioSpec {
            pack: Some(PackSpec {
                steps_per_hour: 1800,
                ..PackSpec::with_cell(1, 1, presets::electrify_1300())
            }),
            ..ScenarioSpec::default()
        };
        let s = spec.clone().validate().unwrap();
        let m = Segments::new(&three(60.0), &s, None).unwrap();
        assert!(!m.uses_quadrature());
        let step = m.clone().with_step_march();
        assert_eq!(
            m.fly(0.9 * s.battery.capacity_c(), 1.2),
            step.fly(0.9 * s.battery.capacity_c(), 1.2)
        );
        // At 1 s it applies; a nominal-voltage mission has no march at all.
        spec.pack.as_mut().unwrap().steps_per_hour = 3600;
        let s = spec.validate().unwrap();
        assert!(
            Segments::new(&three(60.0), &s, None)
                .unwrap()
                .uses_quadrature()
        );
        let nominal = ScenarioSpec::default().validate().unwrap();
        assert!(
            !Segments::new(&three(60_000.0), &nominal, None)
                .unwrap()
                .uses_quadrature()
        );
    }

    #[test]
    fn a_stopping_flight_is_the_march_s_stop() {
        // The flight that reaches the cutoff is flown by the step march: the same segment, time
        // and voltage as the reference.
        let (s, m) = cutoff_below_fresh(0.05);
        let step = m.clone().with_step_march();
        let q0 = s.battery.capacity_c();
        let mut stops = 0;
        for k in 0..40 {
            let r = 1.0 + 0.05 * f64::from(k);
            let (a, b) = (m.fly(0.95 * q0, r), step.fly(0.95 * q0, r));
            if let SegmentsOutcome::Cutoff { .. } = b {
                stops += 1;
                assert_eq!(a, b);
            }
        }
        assert!(stops > 5, "{stops}");
    }

    #[test]
    fn segments_parse_from_toml() {
        let spec: crate::mission::MissionSpec = toml::from_str(
            r#"
kind = "segments"
[[segment]]
name = "takeoff"
power_w = 54
duration_s = 75
[[segment]]
name = "cruise"
power_w = 16
duration_s = 800
"#,
        )
        .unwrap();
        let crate::mission::MissionSpec::Segments(s) = spec else {
            panic!()
        };
        assert_eq!(s.segment.len(), 2);
        assert_eq!(s.segment[1].resolved_kind(), Some(SegmentKind::Power));
    }
}
