//! The charge between flights: a CC-CV charge (`[mission.charge]`), the energy window it leaves,
//! how long it takes, and its stress on the fade law.
//!
//! # Rest voltage
//!
//! The cell model is Traub's collapse `iⁿV = F(D)` ([`crate::discharge`]), a discharge model: at
//! rest (`i → 0`) it has no voltage. The charge needs one, and takes the curve's shape:
//!
//! ```text
//! V_rest(x) = V_full − (F(0) − F(x))          x: fresh-cell depth, mAh
//! ```
//!
//! with `V_full` the pack's `full_voltage_v`, the charge voltage to which the capacity `Q0` of the
//! cell file was measured (4.2 V for the CMU VTC6 cells). **Assumption:** the rest voltage falls
//! with depth as `F` does (a constant overpotential at the curve's 1 A), so no new parameter is
//! needed; near the top of the VTC6 curve it puts a 4.1 V rest at 5.7 % and 4.0 V at 19 % of the
//! capacity, the range datasheet open-circuit curves of NCA/NMC 18650 cells give.
//!
//! # Energy window
//!
//! A charge to a CV ceiling `V_cv ≤ V_full` leaves the cell at the depth where the rest voltage
//! equals the ceiling, `F(x_v) = F(0) − (V_full − V_cv)`; a partial charge `to_soc` leaves it at
//! `(1 − to_soc) C` at most. Every flight starts there ([`CellCharge::start_depth_mah`]): in the
//! scaled depth of [`crate::pack`]'s fade assumption the start is the same for every flight, so a
//! lower ceiling shortens each flight's headroom above the landing cutoff with no new fade
//! parameter. The ohmic offset of the CV's end (`I_cut · R`, 3.5 mV on the VTC6) is neglected
//! here: the capacity check that measured `Q0` ended its charge in the same way.
//!
//! # Charge time: the ohmic cell on the rest-voltage curve
//!
//! During the charge the terminal voltage is `V_rest(x) + I R_ch` (`R_ch` the pack's
//! `charge_resistance_ohm`, else its `cell_resistance_ohm`, plus the resistance grown since).
//! With `I_cc = c_rate · I_1C` per cell:
//!
//! ```text
//! CC    until V_rest(x) = V_cv − I_cc R_ch            t_cc = Δq_cc / I_cc
//! CV    I = (V_cv − V_rest(x)) / R_ch,  until I = I_cut (or to_soc)
//!       t_cv = R_ch ∫ dq / (V_cv − V_rest(x))         (q = 3.6 h x, A·s per mAh of depth)
//! ```
//!
//! The CV integral is taken by 4-point Gauss–Legendre on panels growing geometrically from the
//! ceiling's depth, where the integrand is singular (error below 10⁻⁶ of the time). One
//! parameter, `R_ch`, lumps the ohmic and the diffusion polarisation; fitted to one PyBaMM charge
//! of the LG M50 (DFN, Chen2020) at 1C (`R_ch = 0.0739 Ω`), the model gives the other three
//! (0.5, 2 and 3C) within 4 % (`tests/charge_time.rs`).
//!
//! # Charge stress
//!
//! A fade law with a charge term (`[[fade]] charge = { k, c_ref }`, [`ChargeStress`]) multiplies
//! every flight's stress by `(c_rate / c_ref)^k`. The charge rate is the same for every flight of
//! a mission, so the factor is applied once to the law's coefficients (capacity and resistance
//! growth: the stress scales every α, and `α (s f) = (α f) s`), at no cost per flight; `k = 0`
//! gives the factor 1 exactly. Where one law flies missions charged at different rates (a fleet
//! group's routes), the factor is carried by each mission instead
//! ([`crate::mission::AnyMission::with_stress_factor`]: the same product, up to rounding).
//!
//! ```
//! use ea_model::charge::ChargeStress;
//! let term = ChargeStress::new("fade[a].charge", 0.5, 1.0, None).unwrap();
//! assert_eq!(term.factor(4.0), 2.0);
//! assert_eq!(ChargeStress::new("k", 0.0, 1.0, None).unwrap().factor(3.0), 1.0);
//! ```

use crate::discharge::{Cell, CurveModel};
use crate::error::{Expected, ModelError, check, fmt_short, fraction, in_range};
pub use crate::input::charge::{ChargeSpec, ChargeStressSpec, DEFAULT_CV_CUTOFF_C};

/// Accepted CC rates, C.
pub const C_RATE_RANGE: (f64, f64) = (0.01, 20.0);
/// Accepted CV voltages of one cell, V.
pub const CV_VOLTAGE_RANGE: (f64, f64) = (1.5, 5.0);
/// Longest rest accepted before or after a charge, min (one day).
pub const MAX_REST_MIN: f64 = 1440.0;
/// Accepted charge exponents `k`.
pub const K_RANGE: (f64, f64) = (-5.0, 5.0);

/// A validated `[mission.charge]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Charge {
    /// CC rate, C.
    pub c_rate: f64,
    /// CV voltage of one cell, V.
    pub cv_voltage_v: f64,
    /// CV cutoff, C.
    pub cv_cutoff_c: f64,
    /// Rests before and after the charge together, s.
    pub rest_s: f64,
    /// The state of charge the charge stops at (1 when it is not partial).
    pub to_soc: f64,
}

impl ChargeSpec {
    /// Validates into a [`Charge`].
    ///
    /// # Errors
    /// A value out of its range, naming `mission.charge.<key>`, the value, its unit and the
    /// range.
    pub fn validate(&self) -> Result<Charge, ModelError> {
        let f = |k: &str| format!("mission.charge.{k}");
        let c_rate = in_range(
            &f("c_rate"),
            self.c_rate,
            "C",
            C_RATE_RANGE.0,
            C_RATE_RANGE.1,
        )?;
        let cv_voltage_v = in_range(
            &f("cv_voltage_v"),
            self.cv_voltage_v,
            "V per cell",
            CV_VOLTAGE_RANGE.0,
            CV_VOLTAGE_RANGE.1,
        )?;
        let cv_cutoff_c = check(
            &f("cv_cutoff_c"),
            self.cv_cutoff_c,
            "C",
            Expected::OpenInterval(0.0, c_rate),
        )?;
        let rest = |k: &str, v: f64| in_range(&f(k), v, "min", 0.0, MAX_REST_MIN);
        let rest_s = 60.0
            * (rest("rest_before_min", self.rest_before_min)?
                + rest("rest_after_min", self.rest_after_min)?);
        let to_soc = match self.to_soc {
            None => 1.0,
            Some(s) => fraction(&f("to_soc"), s)?,
        };
        Ok(Charge {
            c_rate,
            cv_voltage_v,
            cv_cutoff_c,
            rest_s,
            to_soc,
        })
    }
}

/// The charge term of a fade law, validated: `(c_rate / c_ref)^k`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChargeStress {
    /// Exponent.
    pub k: f64,
    /// Reference charge rate, C.
    pub c_ref: f64,
    /// Charge rates of the data, C, when recorded.
    pub seen: Option<[f64; 2]>,
}

impl ChargeStress {
    /// A validated term; `field` names the table in errors.
    ///
    /// # Errors
    /// `k` outside [`K_RANGE`], `c_ref` outside [`C_RATE_RANGE`], or an envelope that is not
    /// `[lo, hi]` within it.
    pub fn new(
        field: &str,
        k: f64,
        c_ref: f64,
        seen: Option<[f64; 2]>,
    ) -> Result<Self, ModelError> {
        let k = in_range(&format!("{field}.k"), k, "", K_RANGE.0, K_RANGE.1)?;
        let c_ref = in_range(
            &format!("{field}.c_ref"),
            c_ref,
            "C",
            C_RATE_RANGE.0,
            C_RATE_RANGE.1,
        )?;
        if let Some([lo, hi]) = seen {
            let ok = lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi;
            if !ok {
                return Err(ModelError::Invalid {
                    field: format!("{field}.c_rate"),
                    message: format!(
                        "[{}, {}] C: expected [lo, hi] with 0 < lo <= hi, both finite",
                        crate::error::number(lo),
                        crate::error::number(hi)
                    ),
                });
            }
        }
        Ok(Self { k, c_ref, seen })
    }

    /// The stress factor of a charge at `c_rate` (C): `(c_rate / c_ref)^k`, exactly 1 for
    /// `k = 0`.
    pub fn factor(&self, c_rate: f64) -> f64 {
        if self.k == 0.0 {
            1.0
        } else {
            (c_rate / self.c_ref).powf(self.k)
        }
    }

    /// Whether `c_rate` lies within the charge rates of the data (true when none are recorded).
    pub fn covers(&self, c_rate: f64) -> bool {
        self.seen
            .is_none_or(|[lo, hi]| c_rate >= lo * (1.0 - 1e-9) && c_rate <= hi * (1.0 + 1e-9))
    }
}

impl crate::fade::Fade {
    /// The same law with every coefficient of its cycle fade (`α`, and `α4` of the knee)
    /// multiplied by `factor ≥ 0`: a constant stress factor on every flight. A factor of 1
    /// returns the law unchanged.
    pub fn with_stress_factor(self, factor: f64) -> Self {
        use crate::fade::{Fade, Linear, Sqrt, SqrtExp};
        if factor == 1.0 {
            return self;
        }
        match self {
            Fade::Linear(l) => Fade::Linear(Linear {
                alpha: l.alpha * factor,
            }),
            Fade::Sqrt(l) => Fade::Sqrt(Sqrt {
                alpha: l.alpha * factor,
            }),
            Fade::SqrtExp(l) => Fade::SqrtExp(SqrtExp {
                alpha: l.alpha * factor,
                alpha_exp: l.alpha_exp * factor,
                beta: l.beta,
            }),
        }
    }
}

impl ChargeStressSpec {
    /// Validates into a [`ChargeStress`]; `field` names the table (`fade[name].charge`).
    ///
    /// # Errors
    /// As [`ChargeStress::new`].
    pub fn validate(&self, field: &str) -> Result<ChargeStress, ModelError> {
        ChargeStress::new(field, self.k, self.c_ref, self.c_rate)
    }
}

/// How long one charge takes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChargeTime {
    /// The constant-current phase, s.
    pub cc_s: f64,
    /// The constant-voltage hold, s.
    pub cv_s: f64,
    /// The rests before and after, s.
    pub rest_s: f64,
}

impl ChargeTime {
    /// Rests, CC and CV together, s.
    pub fn total_s(&self) -> f64 {
        self.rest_s + self.cc_s + self.cv_s
    }
}

/// A charge on one cell: where it leaves the cell and how long it takes (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct CellCharge {
    curve: CurveModel,
    cap_mah: f64,
    /// `F` at the ceiling's depth: `F(0) − (V_full − V_cv)`.
    f_cv: f64,
    /// The ceiling's depth, mAh.
    x_v: f64,
    /// Where the charge stops at the latest (`to_soc`), mAh.
    x_soc: f64,
    i_cc_a: f64,
    i_cut_a: f64,
    r_ohm: Option<f64>,
    rest_s: f64,
}

/// A charge on a voltage-aware pack (`[pack]`): its cells' charge ([`CellCharge`]), and what
/// turns a pack's flight into a cell's depth. The full-discharge and fixed-leg missions carry
/// one (the segments mission its own [`crate::mission::MissionCharge`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PackCharge {
    /// The validated charge.
    pub charge: Charge,
    /// The charge on one cell.
    pub cell: CellCharge,
    parallel: f64,
    q0_c: f64,
    r0_ohm: f64,
}

impl PackCharge {
    /// The charge `charge` on the cells of `pack` (battery `battery`, its 1C current).
    ///
    /// # Errors
    /// A pack without `full_voltage_v` (the charge voltage its capacity was measured to), or a
    /// ceiling [`CellCharge::new`] refuses.
    pub fn new(
        pack: &crate::pack::Pack,
        battery: &crate::battery::Battery,
        charge: &Charge,
    ) -> Result<Self, ModelError> {
        let full = pack.full_voltage_v().ok_or_else(|| ModelError::Invalid {
            field: "pack.full_voltage_v".into(),
            message: "is required by [mission.charge]: the charge voltage of one cell to which \
                      its capacity was measured, V (4.2 for most Li-ion cells' capacity checks)"
                .into(),
        })?;
        let parallel = f64::from(pack.parallel());
        let cell = CellCharge::new(
            pack.cell(),
            full,
            charge,
            battery.one_c_current_a() / parallel,
            pack.charge_resistance_ohm(),
        )?;
        Ok(Self {
            charge: *charge,
            cell,
            parallel,
            q0_c: battery.capacity_c(),
            r0_ohm: pack.cell_resistance_ohm().unwrap_or(0.0),
        })
    }

    /// The fraction of the fresh capacity above the depth every flight starts at (module docs,
    /// "Energy window"): exactly 0 for a full charge to the full voltage.
    pub fn start_fraction(&self) -> f64 {
        self.cell.start_depth_mah() / self.cell.cap_mah
    }

    /// The time of the charge that refills a flight of charge `charge_c` (C, the pack's) flown
    /// from the window's top with the pack at `capacity_c` and relative resistance `r` (the
    /// resistance grown, `R0 (r − 1)`, added to the charge resistance); `None` without a charge
    /// resistance ([`CellCharge::time`]).
    pub fn time(&self, charge_c: f64, capacity_c: f64, r: f64) -> Option<ChargeTime> {
        let h = capacity_c / self.q0_c;
        let x_start = self.cell.start_depth_mah() + charge_c / self.parallel / 3.6 / h;
        self.cell.time(x_start, h, self.r0_ohm * (r - 1.0).max(0.0))
    }
}

/// Samples of the curve searched for the first crossing of a level before bisection.
const SCAN: usize = 1024;

impl CellCharge {
    /// The charge `charge` of one `cell` whose capacity was measured after a charge to
    /// `full_voltage_v`, `one_c_cell_a` its 1C current and `r_ohm` its charge resistance
    /// (`None`: the charge time cannot be computed).
    ///
    /// # Errors
    /// A ceiling above `full_voltage_v`, or below the rest voltage of the empty cell.
    pub fn new(
        cell: &Cell,
        full_voltage_v: f64,
        charge: &Charge,
        one_c_cell_a: f64,
        r_ohm: Option<f64>,
    ) -> Result<Self, ModelError> {
        let curve = cell.curve().clone();
        let cap_mah = cell.capacity_mah();
        let f0 = curve.eval(0.0);
        let v = charge.cv_voltage_v;
        if v > full_voltage_v {
            return Err(ModelError::Invalid {
                field: "mission.charge.cv_voltage_v".into(),
                message: format!(
                    "{} V is above the pack's full_voltage_v = {} V: the capacity is measured \
                     to it, a charge beyond it is outside the cell model (expected {} to {} V)",
                    fmt_short(v),
                    fmt_short(full_voltage_v),
                    fmt_short(CV_VOLTAGE_RANGE.0),
                    fmt_short(full_voltage_v)
                ),
            });
        }
        let f_cv = f0 - (full_voltage_v - v);
        let empty_v = full_voltage_v - (f0 - curve.eval(cap_mah));
        if f_cv <= curve.eval(cap_mah) {
            return Err(ModelError::Invalid {
                field: "mission.charge.cv_voltage_v".into(),
                message: format!(
                    "{} V is at or below the rest voltage of the empty cell, {} V: the charge \
                     would leave it empty (expected {} to {} V)",
                    fmt_short(v),
                    fmt_short(empty_v),
                    fmt_short(empty_v),
                    fmt_short(full_voltage_v)
                ),
            });
        }
        let x_v = if v == full_voltage_v {
            0.0
        } else {
            first_below(&curve, cap_mah, f_cv)
        };
        Ok(Self {
            curve,
            cap_mah,
            f_cv,
            x_v,
            x_soc: (1.0 - charge.to_soc) * cap_mah,
            i_cc_a: charge.c_rate * one_c_cell_a,
            i_cut_a: charge.cv_cutoff_c * one_c_cell_a,
            r_ohm,
            rest_s: charge.rest_s,
        })
    }

    /// The fresh-cell depth every flight starts at, mAh: the ceiling's, or the partial
    /// charge's when deeper (exactly 0 for a full charge to the full voltage).
    pub fn start_depth_mah(&self) -> f64 {
        self.x_v.max(self.x_soc)
    }

    /// The depth the rest voltage equals the CV ceiling at, mAh.
    pub fn ceiling_depth_mah(&self) -> f64 {
        self.x_v
    }

    /// The charge resistance of the fresh cell, Ω, when known.
    pub fn resistance_ohm(&self) -> Option<f64> {
        self.r_ohm
    }

    /// The time of a charge from fresh depth `x_start_mah` (the landing's) on a cell of SOH `h`
    /// whose resistance has grown by `grown_ohm`; `None` without a charge resistance or when the
    /// curve does not fall towards the empty end in the hold (the rest voltage must rise as the
    /// cell charges).
    pub fn time(&self, x_start_mah: f64, h: f64, grown_ohm: f64) -> Option<ChargeTime> {
        let r = self.r_ohm? + grown_ohm.max(0.0);
        let to_as = 3.6 * h; // A·s per mAh of fresh depth
        let x_start = x_start_mah.min(self.cap_mah);
        let level = |drop: f64| {
            if drop <= 0.0 {
                self.x_v
            } else if self.f_cv - drop <= self.curve.eval(self.cap_mah) {
                self.cap_mah
            } else {
                first_below(&self.curve, self.cap_mah, self.f_cv - drop)
            }
        };
        let x_cc = level(self.i_cc_a * r);
        let x_lo = level(self.i_cut_a * r).max(self.x_soc);
        let cc_end = x_cc.max(x_lo);
        let cc_s = (x_start - cc_end).max(0.0) * to_as / self.i_cc_a;
        let x_hi = x_start.min(x_cc);
        let cv_s = if x_hi > x_lo && r > 0.0 {
            r * to_as * self.cv_integral(x_lo, x_hi)?
        } else {
            0.0
        };
        Some(ChargeTime {
            cc_s,
            cv_s,
            rest_s: self.rest_s,
        })
    }

    /// `∫_{lo}^{hi} dx / (F_cv − F(x))`, V⁻¹·mAh, on panels growing geometrically from the
    /// ceiling's depth.
    fn cv_integral(&self, lo: f64, hi: f64) -> Option<f64> {
        use crate::mission::quadrature::{GL_T, GL_W};
        const GROWTH: f64 = 1.02;
        let d0 = (lo - self.x_v).max(1e-9 * self.cap_mah);
        let mut sum = 0.0;
        let mut a = lo;
        let mut d = d0;
        let mut hint = usize::MAX;
        while a < hi {
            d *= GROWTH;
            let b = (self.x_v + d).min(hi).max(a + 1e-12 * self.cap_mah).min(hi);
            let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
            for (t, w) in GL_T.iter().zip(GL_W) {
                let gap = self.f_cv - self.curve.eval_hint(mid + half * t, &mut hint);
                if gap.is_nan() || gap <= 0.0 {
                    return None;
                }
                sum += w * half / gap;
            }
            a = b;
        }
        Some(sum)
    }
}

/// The smallest depth in `[0, cap]` at which `F` falls to `level` (the first crossing, found on
/// [`SCAN`] samples and refined by bisection to 10⁻¹² of the capacity); `cap` when it never
/// does.
fn first_below(curve: &CurveModel, cap: f64, level: f64) -> f64 {
    let mut hint = usize::MAX;
    let mut prev = 0.0;
    for k in 0..=SCAN {
        let x = cap * k as f64 / SCAN as f64;
        if curve.eval_hint(x, &mut hint) <= level {
            if k == 0 {
                return 0.0;
            }
            let (mut a, mut b) = (prev, x);
            while b - a > 1e-12 * cap {
                let m = 0.5 * (a + b);
                if curve.eval(m) <= level {
                    b = m;
                } else {
                    a = m;
                }
            }
            return b;
        }
        prev = x;
    }
    cap
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::discharge::CurveSpec;

    /// The VTC6 cell of `examples/evtol-vtc6/scenario.toml` (its fitted curve's knots).
    fn cell() -> Cell {
        let d: Vec<f64> = (0..=21)
            .map(|k| 100.0 * f64::from(k))
            .chain([3089.338])
            .collect();
        let f = vec![
            4.441748, 4.361881, 4.335481, 4.315880, 4.288685, 4.268411, 4.240568, 4.206303,
            4.169923, 4.136263, 4.105853, 4.076531, 4.050344, 4.027194, 3.966748, 3.895651,
            3.807105, 3.748135, 3.652586, 3.547944, 3.515326, 3.508584, 2.420056,
        ];
        let curve = CurveSpec::Monotone { d_mah: d, f };
        Cell::new(0.0675, 3089.338, curve.validate("c", 3089.338).unwrap()).unwrap()
    }

    fn charge(c_rate: f64, v: f64) -> Charge {
        ChargeSpec::cc_cv(c_rate, v).validate().unwrap()
    }

    #[test]
    fn bad_values_are_refused_naming_key_value_unit_and_range() {
        let ok = ChargeSpec::cc_cv(1.0, 4.2);
        type Edit = fn(&mut ChargeSpec);
        let cases: [(Edit, &str); 6] = [
            (
                |s| s.c_rate = 1e308,
                "invalid mission.charge.c_rate = 1e308 C: expected a finite number from 0.01 to 20",
            ),
            (
                |s| s.cv_voltage_v = 840.0,
                "invalid mission.charge.cv_voltage_v = 840 V per cell: expected a finite number \
                 from 1.5 to 5",
            ),
            (
                |s| s.cv_cutoff_c = 2.0,
                "invalid mission.charge.cv_cutoff_c = 2 C: expected a finite number in (0, 1)",
            ),
            (
                |s| s.rest_after_min = -1.0,
                "invalid mission.charge.rest_after_min = -1 min: expected a finite number from 0 \
                 to 1440",
            ),
            (
                |s| s.to_soc = Some(1.5),
                "invalid mission.charge.to_soc = 1.5: expected a finite number in (0, 1]",
            ),
            (
                |s| s.c_rate = f64::NAN,
                "invalid mission.charge.c_rate = NaN C: expected a finite number from 0.01 to 20",
            ),
        ];
        for (edit, want) in cases {
            let mut s = ok;
            edit(&mut s);
            assert_eq!(s.validate().unwrap_err().to_string(), want);
        }
        assert!(ok.validate().is_ok());
    }

    #[test]
    fn a_charge_to_the_full_voltage_starts_at_depth_zero_exactly() {
        let c = CellCharge::new(&cell(), 4.2, &charge(1.0, 4.2), 1.3, Some(0.05)).unwrap();
        assert_eq!(c.start_depth_mah(), 0.0);
    }

    #[test]
    fn the_ceiling_depth_has_the_ceiling_as_rest_voltage() {
        let cell = cell();
        let f0 = cell.curve().eval(0.0);
        for v in [3.9, 4.0, 4.1] {
            let c = CellCharge::new(&cell, 4.2, &charge(1.0, v), 1.3, None).unwrap();
            let x = c.start_depth_mah();
            let rest = 4.2 - (f0 - cell.curve().eval(x));
            assert!((rest - v).abs() < 1e-9, "{v}: {rest} at {x}");
        }
    }

    #[test]
    fn a_ceiling_above_full_or_below_empty_is_refused_in_one_line() {
        let refused = |cv_voltage_v: f64| {
            CellCharge::new(&cell(), 4.2, &charge(1.0, cv_voltage_v), 1.3, None)
                .unwrap_err()
                .to_string()
        };
        let e = refused(4.3);
        assert!(
            e.starts_with("invalid mission.charge.cv_voltage_v: 4.3 V is above the pack's full_voltage_v = 4.2 V"),
            "{e}"
        );
        let e = refused(2.0);
        assert!(
            e.contains("at or below the rest voltage of the empty cell"),
            "{e}"
        );
        assert!(!e.contains('\n'));
    }

    #[test]
    fn a_full_cell_needs_no_time_and_no_resistance_no_answer() {
        let c = CellCharge::new(&cell(), 4.2, &charge(1.0, 4.2), 1.3, Some(0.05)).unwrap();
        let t = c.time(0.0, 1.0, 0.0).unwrap();
        assert_eq!(t.total_s(), 0.0);
        let none = CellCharge::new(&cell(), 4.2, &charge(1.0, 4.2), 1.3, None).unwrap();
        assert!(none.time(500.0, 1.0, 0.0).is_none());
    }

    #[test]
    fn a_linear_rest_curve_gives_the_exponential_tail_in_closed_form() {
        // F(x) = 4 − s x: the hold is an RC discharge of the overpotential, I(t) = I_cc e^{−t/τ}
        // with τ = R·3.6/s (s in V/mAh), so t_cv = τ ln(I_cc / I_cut) and CC returns the rest.
        let s = 1e-3;
        let curve = CurveSpec::Monotone {
            d_mah: vec![0.0, 1000.0],
            f: vec![4.0, 4.0 - s * 1000.0],
        };
        let cell = Cell::new(0.0, 1000.0, curve.validate("c", 1000.0).unwrap()).unwrap();
        let (r, i1) = (0.05, 1.0);
        let c = CellCharge::new(&cell, 4.0, &charge(2.0, 4.0), i1, Some(r)).unwrap();
        let t = c.time(900.0, 1.0, 0.0).unwrap();
        let tau = r * 3.6 / s;
        let want_cv = tau * (2.0f64 / DEFAULT_CV_CUTOFF_C).ln();
        assert!(
            (t.cv_s / want_cv - 1.0).abs() < 1e-6,
            "{} vs {want_cv}",
            t.cv_s
        );
        // CC from 900 mAh to where the overpotential is I_cc R: x = 2 · 0.05 / s = 100 mAh.
        let want_cc = (900.0 - 100.0) * 3.6 / 2.0;
        assert!(
            (t.cc_s / want_cc - 1.0).abs() < 1e-9,
            "{} vs {want_cc}",
            t.cc_s
        );
    }

    proptest::proptest! {
        #[test]
        fn a_faster_charge_never_takes_longer(
            c1 in 0.2f64..5.0, dc in 0.0f64..5.0, x in 0.0f64..3089.0, r in 0.005f64..0.2,
            v in 3.9f64..4.2, h in 0.7f64..1.0,
        ) {
            let cell = cell();
            let a = CellCharge::new(&cell, 4.2, &charge(c1, v), 1.3, Some(r)).unwrap();
            let b = CellCharge::new(&cell, 4.2, &charge(c1 + dc, v), 1.3, Some(r)).unwrap();
            let (ta, tb) = (a.time(x, h, 0.0).unwrap(), b.time(x, h, 0.0).unwrap());
            proptest::prop_assert!(tb.total_s() <= ta.total_s() * (1.0 + 1e-9) + 1e-9,
                "{} C: {} s, {} C: {} s", c1, ta.total_s(), c1 + dc, tb.total_s());
        }

        #[test]
        fn a_lower_ceiling_never_starts_a_flight_higher(v in 3.3f64..4.2, dv in 0.0f64..0.5) {
            let cell = cell();
            let hi = CellCharge::new(&cell, 4.2, &charge(1.0, v), 1.3, None).unwrap();
            let lo = CellCharge::new(&cell, 4.2, &charge(1.0, (v - dv).max(3.2)), 1.3, None);
            if let Ok(lo) = lo {
                proptest::prop_assert!(lo.start_depth_mah() >= hi.start_depth_mah());
            }
        }
    }
}
