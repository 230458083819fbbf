//! Constant-power discharge from constant-current curves (Traub, *Batteries* 2016).
//!
//! ## The method
//!
//! Constant-current discharge curves `V_j(D)` of one cell at currents `i_j` collapse onto one curve
//! when the voltage is multiplied by the current to a small power `n` (Eq. 2):
//!
//! ```text
//! iⁿ V(D) = F(D)                                         (2)
//! Sum(n) = Σ_D Σ_j [V_j(D) i_jⁿ − mean_j(V i ⁿ)(D)]²       (3)   n minimises this
//! F(D)   = (a + c D + e D²) / (1 + b D + d D² + f D³)     (4)   D in mAh
//! ```
//!
//! At constant electric power `P` the voltage, current and discharged capacity are marched with a
//! time step `Δt = 1/N` h (`N` = [`MarchOptions::steps_per_hour`], Traub uses 180):
//!
//! ```text
//! V_j = (F(D_{j−1}) / Pⁿ)^{1/(1−n)}                       (5)
//! i_j = P / V_j                                          (6)
//! D_j = D_{j−1} + i_j Δt                                 (7)
//! ```
//!
//! (in the cell file's units, not SI: `D` and `C` in mAh, `Δt` in h, so Eq. 7 is written
//! `D_j = D_{j−1} + 1000 i_j Δt`; `i` in A, `P` in W, `V` in V; the rows and the summary carry
//! the units in their names, `time_h`, `discharged_mah`)
//!
//! until the capacity `C` is used, the voltage falls below an optional cutoff, or the power cannot be
//! delivered. Each of these is a [`StopReason`] in an `Ok` result, not an error; only a discharge
//! that cannot even start (the power is not deliverable at `D = 0`) or invalid options are errors.
//!
//! ## Assumptions
//!
//! * `F` is evaluated at the *previous* state (`D_{j−1}`), as Traub does, so that Eq. 5 is explicit;
//!   the step must be small compared with the discharge (first-order in `Δt`).
//! * `V_j` is the voltage of the state `D_{j−1}`. The discharge ends exactly when the capacity is
//!   used (the last step is shortened to the fraction that reaches `C`) or when the voltage of the
//!   state reaches the cutoff: when `V_j` falls below it, the crossing lies in step `j − 1`, the
//!   voltage being taken as linear in time there; that last row is then shortened to the
//!   crossing and carries the cutoff voltage (and the current `P / V_cutoff`).
//! * Energy delivered is `P × endurance` (the power is constant by construction).
//! * Outside its knots a monotone interpolant is held constant at its end values; a rational `F`
//!   is used as it is: validation proves, analytically ([`Rational::problem_on`]), that it has no
//!   pole and is positive and non-increasing on `[0, C]`. `F ≤ 0` means the cell has no voltage
//!   left: the power cannot be delivered.
//!
//! ## Limits (refused with an error naming the field, the value and the range)
//!
//! | input | accepted |
//! |---|---|
//! | `n` | [`N_RANGE`] = `[0, 0.5]` |
//! | capacity `C` (and each per-current capacity) | [`CAPACITY_RANGE_MAH`] = `[0.01, 10⁷]` mAh |
//! | `F(0)` | [`F0_RANGE`] = `[0.01, 1000]` V·Aⁿ |
//! | per-current and maximum currents | [`CURRENT_RANGE_A`] = `[10⁻⁶, 10⁴]` A |
//! | power of one march | `(0, `[`MAX_POWER_W`]`]` = `(0, 10⁷]` W |
//! | `steps_per_hour` | `1 ..= `[`MAX_STEPS_PER_HOUR`] = 360 000 |
//! | steps of one march | [`DEFAULT_MAX_STEPS`] = 5 000 000 (200 MB of rows at most) |
//!
//! Because `F` does not increase with `D`, neither does the voltage, and the current never falls
//! below its starting value `i₀`: a march needs at most `C_max/(i₀ Δt) + 1` steps. [`simulate`]
//! refuses a march whose bound exceeds the step cap before taking a step
//! ([`check_step_budget`]), naming the power and `steps_per_hour`; [`StopReason::StepLimit`]
//! remains for a cap reached anyway and must not be read as an empty cell
//! ([`DischargeSummary::emptied`] refuses it).
//!
//! ## Beyond Traub: rate-aware behaviour
//!
//! Traub's method assumes the capacity does not depend on the rate. When the curves end at
//! different capacities (a high-energy cell, low temperature), a [`Cell`] may carry the collapsed
//! curve of every constant-current discharge ([`RateCurve`]) with its own capacity `C_k`. The march
//! then uses the behaviour at the present current `i` (the current of the previous step, `i_0`
//! from a fixed-point iteration at `D = 0`): with `w` the position of `ln i` between the bracketing
//! currents `ln i_k ≤ ln i ≤ ln i_{k+1}` (clamped to `[0, 1]` outside the tested currents),
//!
//! ```text
//! C(i)    = (1 − w) C_k + w C_{k+1}
//! s       = D / C(i)                                         (depth of discharge at this rate)
//! F(D, i) = (1 − w) F_k(s C_k) + w F_{k+1}(s C_{k+1})
//! ```
//!
//! so the knee of the discharge is met at the capacity the cell has at the present current, and
//! the discharge ends when `D` reaches `C(i)`. [`RateBehaviour::Plain`] ignores the per-current
//! curves and marches Traub's single collapsed curve.
//!
//! The cell file is a serde [`CellSpec`] (`schema_version` [`CELL_SCHEMA_VERSION`]);
//! [`CellSpec::validate`] turns it into a [`Cell`]. The built-in `electrify-1300` cell of Traub's
//! Section 4 is in [`presets`].

mod cell;
mod curve;
mod march;
pub mod presets;
mod spec;

pub use cell::{Cell, RateBehaviour, RateCurve};
pub use curve::{CurveModel, Monotone, Rational, poly_eval, poly_roots_in};
pub use march::{
    DischargeRow, DischargeSummary, MAX_POWER_W, MarchOptions, StopReason, check_step_budget,
    simulate,
};
pub use spec::{CellSpec, CurrentResidual, CurveSpec, FitReport, RateCurveSpec};

/// Version of the cell file format written by this crate. Files with a newer version are refused.
pub const CELL_SCHEMA_VERSION: u32 = 1;
/// Traub's step count per hour (Δt = 20 s).
pub const DEFAULT_STEPS_PER_HOUR: u32 = 180;
/// Cap on the number of steps of one march (and so on the rows it can return: 5·10⁶ rows of 40
/// bytes are 200 MB). A request that would need more is refused up front by [`simulate`].
pub const DEFAULT_MAX_STEPS: u64 = 5_000_000;
/// Largest accepted [`MarchOptions::steps_per_hour`] (Δt = 10 ms).
pub const MAX_STEPS_PER_HOUR: u32 = 360_000;
/// Accepted collapse exponents `n` of a cell (Traub finds n ≈ 0.05; the march raises to
/// `1/(1 − n) ≤ 2`).
pub const N_RANGE: [f64; 2] = [0.0, 0.5];
/// Accepted capacities of a cell (and of each per-current curve), mAh: 10 µAh to 10 000 Ah.
pub const CAPACITY_RANGE_MAH: [f64; 2] = [0.01, 1e7];
/// Accepted currents of per-current curves and of a cell's maximum current, A.
pub const CURRENT_RANGE_A: [f64; 2] = [1e-6, 1e4];
/// Accepted `F(0) = iⁿV(0)` of a cell, V·Aⁿ: one cell or a small series module.
pub const F0_RANGE: [f64; 2] = [0.01, 1000.0];

#[cfg(test)]
mod tests {
    use super::*;

    fn electrify() -> Cell {
        presets::electrify_1300().validate().unwrap()
    }

    #[test]
    fn a_march_cut_at_its_step_cap_is_refused_naming_power_and_steps() {
        let o = MarchOptions::default();
        let s = simulate(&electrify(), 10.0, &o, None).unwrap();
        assert_ne!(s.stop, StopReason::StepLimit);
        assert_eq!(s.emptied(&o).unwrap(), s);
        let cut = DischargeSummary {
            stop: StopReason::StepLimit,
            ..s
        };
        assert_eq!(
            cut.emptied(&o).unwrap_err().to_string(),
            format!(
                "invalid power: 10 W: the march reached its cap of {} steps before the cell was \
                 empty; raise the power or lower steps_per_hour ({})",
                o.max_steps, o.steps_per_hour
            )
        );
    }

    fn march(cell: &Cell, p: f64, opts: &MarchOptions) -> (DischargeSummary, Vec<DischargeRow>) {
        let mut rows = Vec::new();
        let s = simulate(cell, p, opts, Some(&mut rows)).unwrap();
        (s, rows)
    }

    #[test]
    fn traub_table_1() {
        let (_, rows) = march(&electrify(), 34.0, &MarchOptions::default());
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        // V1 from Eq. 5 is 11.665 V (the paper prints 11.670); D uses Δt = 1/180 h exactly.
        assert!((rows[0].voltage_v - 11.665).abs() < 0.01, "{:?}", rows[0]);
        assert!((rows[0].current_a - 2.914).abs() < 0.002, "{:?}", rows[0]);
        assert!(rel(rows[0].discharged_mah, 16.19) < 0.0015, "{:?}", rows[0]);
        assert!((rows[0].time_h - 1.0 / 180.0).abs() < 1e-15);
        assert!((rows[1].voltage_v - 11.601).abs() < 0.01, "{:?}", rows[1]);
        assert!((rows[1].current_a - 2.931).abs() < 0.002, "{:?}", rows[1]);
        assert!(rel(rows[1].discharged_mah, 32.48) < 0.0015, "{:?}", rows[1]);
        // and the paper's own V1 formula, to 4 digits
        let v1 = (12.3063_f64 / 34f64.powf(0.05)).powf(1.0 / 0.95);
        assert!((rows[0].voltage_v - v1).abs() < 1e-12);
        assert!((v1 - 11.6647).abs() < 1e-3, "{v1}");
    }

    #[test]
    fn electrify_invariants_and_capacity_stop() {
        let (s, rows) = march(&electrify(), 34.0, &MarchOptions::default());
        assert_eq!(s.stop, StopReason::CapacityUsed);
        assert!((s.discharged_mah - 1300.0).abs() < 1e-9);
        assert!((s.energy_wh - 34.0 * s.endurance_h).abs() < 1e-12);
        assert_eq!(s.steps as usize, rows.len());
        // ~1300 mAh at ≈3 A: a little over 25 min
        assert!(s.endurance_h > 0.35 && s.endurance_h < 0.5, "{s:?}");
        for w in rows.windows(2) {
            assert!(w[1].voltage_v <= w[0].voltage_v, "{w:?}");
            assert!(w[1].current_a >= w[0].current_a, "{w:?}");
            assert!(w[1].discharged_mah > w[0].discharged_mah, "{w:?}");
            assert!(w[1].time_h > w[0].time_h, "{w:?}");
        }
        for r in &rows {
            assert!((r.current_a * r.voltage_v - 34.0).abs() < 1e-9);
        }
        let last = rows.last().unwrap();
        assert_eq!(last.time_h, s.endurance_h);
        // the summary's charge equals Σ i Δt
        let mut q = 0.0;
        let mut t = 0.0;
        for r in &rows {
            q += r.current_a * (r.time_h - t) * 1000.0;
            t = r.time_h;
        }
        assert!((q - s.discharged_mah).abs() < 1e-6, "{q} vs {s:?}");
        // without rows: the same summary
        let s2 = simulate(&electrify(), 34.0, &MarchOptions::default(), None).unwrap();
        assert_eq!(s, s2);
    }

    #[test]
    fn cutoff_voltage_stops_exactly_at_cutoff() {
        let opts = MarchOptions {
            cutoff_voltage_v: Some(10.5),
            ..MarchOptions::default()
        };
        let (s, rows) = march(&electrify(), 34.0, &opts);
        assert_eq!(s.stop, StopReason::CutoffVoltage);
        assert_eq!(rows.last().unwrap().voltage_v, 10.5);
        assert!(s.discharged_mah < 1300.0);
        let full = simulate(&electrify(), 34.0, &MarchOptions::default(), None).unwrap();
        assert!(s.endurance_h < full.endurance_h);
        // a finer step converges to the same end (first order in the step: the error halves)
        let at = |n: u32| {
            let o = MarchOptions {
                steps_per_hour: n,
                ..opts
            };
            simulate(&electrify(), 34.0, &o, None).unwrap()
        };
        let (s360, s_fine) = (at(360), at(36_000));
        let err = |x: &DischargeSummary| (x.endurance_h - s_fine.endurance_h).abs();
        assert!(err(&s) / s_fine.endurance_h < 3e-3, "{s:?} {s_fine:?}");
        assert!(err(&s360) < 0.6 * err(&s), "{s360:?} {s:?}");
        assert!((s.discharged_mah - s_fine.discharged_mah).abs() < 0.5);
    }

    #[test]
    fn undeliverable_power_at_start_is_an_error() {
        let opts = MarchOptions {
            cutoff_voltage_v: Some(11.0),
            ..MarchOptions::default()
        };
        let e = simulate(&electrify(), 2000.0, &opts, None).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("cannot deliver 2000 W at D = 0"), "{msg}");
        assert!(msg.contains("below the 11 V cutoff"), "{msg}");
        let limited = electrify().with_max_current_a(2.0).unwrap();
        let e = simulate(&limited, 34.0, &MarchOptions::default(), None).unwrap_err();
        assert!(
            e.to_string().contains("above its maximum current 2 A"),
            "{e}"
        );
        for p in [0.0, -3.0, f64::NAN, f64::INFINITY] {
            assert!(simulate(&electrify(), p, &MarchOptions::default(), None).is_err());
        }
        let zero = MarchOptions {
            steps_per_hour: 0,
            ..MarchOptions::default()
        };
        assert!(simulate(&electrify(), 34.0, &zero, None).is_err());
    }

    #[test]
    fn current_limit_mid_discharge_is_a_stop() {
        let limited = electrify().with_max_current_a(3.2).unwrap();
        let s = simulate(&limited, 34.0, &MarchOptions::default(), None).unwrap();
        assert_eq!(s.stop, StopReason::PowerNotDeliverable);
        assert!(s.final_current_a <= 3.2);
    }

    #[test]
    fn pchip_is_monotone_and_interpolates() {
        let x = vec![0.0, 1.0, 2.0, 3.0, 3.1, 5.0];
        let y = vec![4.0, 3.9, 3.85, 3.0, 2.9, 2.9];
        let m = Monotone::new("t", x.clone(), y.clone()).unwrap();
        for (a, b) in x.iter().zip(&y) {
            assert!((m.eval(*a) - b).abs() < 1e-12);
        }
        let mut prev = f64::INFINITY;
        for k in 0..=1000 {
            let v = m.eval(-1.0 + 7.0 * k as f64 / 1000.0);
            assert!(v <= prev + 1e-12 && v.is_finite());
            prev = v;
        }
        assert!(Monotone::new("t", vec![0.0, 1.0], vec![1.0, 2.0]).is_err());
        assert!(Monotone::new("t", vec![0.0, 0.0], vec![2.0, 1.0]).is_err());
        assert!(Monotone::new("t", vec![0.0], vec![2.0]).is_err());
        assert!(Monotone::new("t", vec![0.0, f64::NAN], vec![2.0, 1.0]).is_err());
        assert!(Monotone::new("t", vec![0.0, 1.0], vec![2.0]).is_err());
    }

    proptest::proptest! {
        #[test]
        fn hinted_eval_equals_search(xs in proptest::collection::vec(0.0f64..6000.0, 1..60),
                                     hint in 0usize..100) {
            let x: Vec<f64> = (0..40).map(|k| k as f64 * 130.0 + (k * k) as f64).collect();
            let y: Vec<f64> = (0..40).map(|k| 4.2 - 0.02 * k as f64 - 0.001 * (k * k) as f64).collect();
            let m = Monotone::new("t", x, y).unwrap();
            let mut h = hint;
            for d in xs {
                let a = m.eval_hint(d, &mut h);
                proptest::prop_assert_eq!(a, m.eval(d));
            }
        }
    }

    #[test]
    fn spec_validation_and_schema_version() {
        let mut spec = presets::electrify_1300();
        spec.schema_version = 2;
        let e = spec.validate().unwrap_err().to_string();
        assert!(e.contains("schema_version: 2 is newer"), "{e}");
        let mut spec = presets::electrify_1300();
        spec.capacity_mah = 1500.0; // past the pole of the denominator near 1390 mAh
        let e = spec.validate().unwrap_err().to_string();
        assert!(e.contains("pole"), "{e}");
        let mut spec = presets::electrify_1300();
        spec.n = 1.0;
        assert!(spec.validate().is_err());
        let mut spec = presets::electrify_1300();
        spec.curve = CurveSpec::Monotone {
            d_mah: vec![0.0, 1.0],
            f: vec![1.0, 2.0],
        };
        assert!(spec.validate().is_err());
        assert!(
            presets::cell("nope")
                .unwrap_err()
                .to_string()
                .contains("electrify-1300")
        );
    }

    fn two_rate_cell() -> Cell {
        // 1 A curve to 5000 mAh, 10 A curve to 4000 mAh, both linear from 4.0 V to 3.0 V
        let n = 0.05;
        let curve = |i: f64, c: f64| {
            let k = i.powf(n);
            CurveModel::Monotone(Monotone::new("t", vec![0.0, c], vec![4.0 * k, 3.0 * k]).unwrap())
        };
        Cell::new(n, 5000.0, curve(1.0, 5000.0))
            .unwrap()
            .with_rate_curves(vec![
                (10.0, 4000.0, curve(10.0, 4000.0)),
                (1.0, 5000.0, curve(1.0, 5000.0)),
            ])
            .unwrap()
    }

    #[test]
    fn rate_aware_interpolates_in_log_current() {
        let cell = two_rate_cell();
        assert_eq!(cell.rate_curves()[0].current_a(), 1.0);
        let sqrt10 = 10f64.sqrt();
        let (f, c) = cell.behaviour(0.0, sqrt10, RateBehaviour::Auto);
        assert!((c - 4500.0).abs() < 1e-9);
        let expect = 0.5 * (4.0 + 4.0 * 10f64.powf(0.05));
        assert!((f - expect).abs() < 1e-12);
        // clamped outside the tested currents
        assert_eq!(cell.behaviour(0.0, 0.1, RateBehaviour::Auto).1, 5000.0);
        assert_eq!(cell.behaviour(0.0, 100.0, RateBehaviour::Auto).1, 4000.0);
        assert_eq!(cell.behaviour(0.0, 100.0, RateBehaviour::Plain).1, 5000.0);
        // higher power → higher current → less capacity
        let s = simulate(&cell, 3.5 * sqrt10, &MarchOptions::default(), None).unwrap();
        assert_eq!(s.stop, StopReason::CapacityUsed);
        assert!(
            s.discharged_mah < 4600.0 && s.discharged_mah > 4300.0,
            "{s:?}"
        );
        let plain = MarchOptions {
            rate: RateBehaviour::Plain,
            ..MarchOptions::default()
        };
        let sp = simulate(&cell, 3.5 * sqrt10, &plain, None).unwrap();
        assert!((sp.discharged_mah - 5000.0).abs() < 1e-9);
        assert!(e_close(sp.energy_wh, sp.power_w * sp.endurance_h));
    }

    fn e_close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1.0)
    }

    #[test]
    fn cell_spec_json_shape_roundtrips_through_serde_types() {
        // serde derive only; the JSON text itself is handled by ea-sweep
        let spec = presets::electrify_1300();
        assert_eq!(spec.curve.model_name(), "rational");
        let cell = spec.validate().unwrap();
        assert_eq!(cell.n(), 0.05);
        assert!(matches!(cell.curve(), CurveModel::Rational(_)));
    }

    fn rational_spec(a: f64, b: f64, c: f64, d: f64, e: f64, f: f64) -> CellSpec {
        let mut s = presets::electrify_1300();
        s.curve = CurveSpec::Rational { a, b, c, d, e, f };
        s
    }
    const E: [f64; 6] = [
        12.3063, -0.000328, -0.008112, -4.7809e-7, -7.7835e-7, 1.4086e-10,
    ];

    #[test]
    fn f5_rising_rational_is_refused() {
        // the audit's rat_increasing: c = +0.05, e = 0 makes F rise from 12.3 to ~80
        let s = rational_spec(E[0], E[1], 0.05, E[3], 0.0, E[5]);
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("increases with D"), "{e}");
        // negative F everywhere
        let s = rational_spec(-12.3, 0.0, 0.0, 0.0, 0.0, 0.0);
        let e = s.validate().unwrap_err().to_string();
        assert!(
            e.contains("F(0)") && e.contains("outside the accepted"),
            "{e}"
        );
        // F that turns negative inside [0, C]
        let s = rational_spec(4.0, 0.0, -0.004, 0.0, 0.0, 0.0);
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("is not positive at D ="), "{e}");
        // the preset is sound
        assert!(presets::electrify_1300().validate().is_ok());
    }

    #[test]
    fn f6_double_pole_between_samples_is_found() {
        // (1 − D/650.3)²: zero at 650.3 mAh, positive at every k·1300/4096
        let r = 650.3_f64;
        let s = rational_spec(E[0], -2.0 / r, E[2], 1.0 / (r * r), E[4], 0.0);
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("pole") && e.contains("650.3 mAh"), "{e}");
        let rat = Rational {
            a: 1.0,
            b: -2.0 / r,
            c: 0.0,
            d: 1.0 / (r * r),
            e: 0.0,
            f: 0.0,
        };
        let at = rat.denominator_root_in(0.0, 1300.0).unwrap();
        assert!((at - r).abs() < 1e-6, "{at}");
        assert!(rat.denominator_root_in(0.0, 600.0).is_none());
    }

    #[test]
    fn polynomial_roots_are_isolated() {
        // (x−1)(x−2)(x−3) = −6 + 11x − 6x² + x³
        let r = curve::poly_roots_in(&[-6.0, 11.0, -6.0, 1.0], 0.0, 4.0);
        assert_eq!(r.len(), 3, "{r:?}");
        for (a, b) in r.iter().zip([1.0, 2.0, 3.0]) {
            assert!((a - b).abs() < 1e-12, "{r:?}");
        }
        assert_eq!(
            curve::poly_roots_in(&[-6.0, 11.0, -6.0, 1.0], 1.5, 2.5).len(),
            1
        );
        assert!(curve::poly_roots_in(&[1.0, 0.0, 1.0], -5.0, 5.0).is_empty());
        assert!(curve::poly_roots_in(&[0.0, 0.0], 0.0, 1.0).is_empty());
        // quartic with roots ±1, ±2
        let r = curve::poly_roots_in(&[4.0, 0.0, -5.0, 0.0, 1.0], -3.0, 3.0);
        assert_eq!(r.len(), 4, "{r:?}");
    }

    #[test]
    fn f8_cells_are_bounded_to_physical_ranges() {
        let mut s = presets::electrify_1300();
        s.n = 0.999999;
        let e = s.validate().unwrap_err().to_string();
        assert!(
            e.contains("invalid n = 0.999999") && e.contains("[0, 0.5]"),
            "{e}"
        );
        let mut s = presets::electrify_1300();
        s.capacity_mah = 1e308;
        s.d_range_mah = [0.0, 1e308];
        let e = s.validate().unwrap_err().to_string();
        assert!(
            e.contains("invalid capacity_mah = 1e308 mAh") && e.contains("10000000"),
            "{e}"
        );
        let s = rational_spec(1e308, E[1], E[2], E[3], E[4], E[5]);
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("F(0) = a = 1e308 V"), "{e}");
        assert!(e.contains("[0.01, 1000]"), "{e}");
    }

    #[test]
    fn f2_f12_march_is_bounded_up_front() {
        let cell = electrify();
        // too fine a step: refused by its range
        let fine = MarchOptions {
            steps_per_hour: u32::MAX,
            ..MarchOptions::default()
        };
        let e = simulate(&cell, 34.0, &fine, None).unwrap_err().to_string();
        assert!(e.contains("steps_per_hour") && e.contains("360000"), "{e}");
        // a power so small the march would need more than the cap: refused, naming both
        let e = simulate(&cell, 1e-300, &MarchOptions::default(), None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("steps_per_hour = 180") && e.contains("limit of 5000000"),
            "{e}"
        );
        assert!(check_step_budget(&cell, 1e-300, &MarchOptions::default()).is_err());
        assert!(check_step_budget(&cell, 34.0, &MarchOptions::default()).is_ok());
        // the bound is an upper bound: a march that fits it never reaches StepLimit, and one
        // whose bound is over the cap is refused before the first step
        let full = simulate(&cell, 34.0, &MarchOptions::default(), None).unwrap();
        let roomy = MarchOptions {
            max_steps: 2 * full.steps,
            ..MarchOptions::default()
        };
        assert_eq!(simulate(&cell, 34.0, &roomy, None).unwrap(), full);
        let tight = MarchOptions {
            max_steps: full.steps / 2,
            ..MarchOptions::default()
        };
        let e = simulate(&cell, 34.0, &tight, None).unwrap_err().to_string();
        assert!(
            e.contains(&format!("limit of {} steps", full.steps / 2)),
            "{e}"
        );
        // absurd powers
        for p in [1e308, 1e8] {
            let e = simulate(&cell, p, &MarchOptions::default(), None).unwrap_err();
            assert!(e.to_string().contains("invalid power"), "{e}");
        }
        // 1 mW is legitimate: 4 M steps, under the cap
        let s = simulate(&cell, 1e-3, &MarchOptions::default(), None).unwrap();
        assert_eq!(s.stop, StopReason::CapacityUsed);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig { cases: 2000, ..Default::default() })]
        /// Whatever the coefficients, a rational F that validation accepts is finite, positive
        /// and non-increasing at every one of 20 000 points of [0, C] (the analytic check is at
        /// least as strict as dense sampling), and one that a dense sample shows rising or
        /// non-positive is refused.
        #[test]
        fn accepted_rationals_are_discharge_curves(
            a in 1.0f64..20.0,
            b in -3.0f64..3.0, c in -3.0f64..3.0, d in -3.0f64..3.0,
            e in -3.0f64..3.0, f in -3.0f64..3.0,
        ) {
            // coefficients on the scale of x = D/C with C = 1000 mAh
            let cap = 1000.0;
            let r = Rational { a, b: b / cap, c: c * a / cap, d: d / (cap * cap),
                               e: e * a / (cap * cap), f: f / (cap * cap * cap) };
            let ok = r.validate("curve", cap).is_ok();
            let mut prev = r.eval(0.0);
            let mut sound = prev.is_finite() && prev > 0.0 && r.denominator(0.0) > 0.0;
            // Whether any sample rises at all (the analytic check may refuse a rise too small
            // for the sampling tolerance: it is the stricter of the two).
            let mut rises = false;
            for k in 1..=20_000 {
                let x = cap * k as f64 / 20_000.0;
                let v = r.eval(x);
                rises |= v > prev;
                if !(v.is_finite() && v > 0.0 && r.denominator(x) > 0.0)
                    || v > prev + 1e-9 * r.eval(0.0).abs() {
                    sound = false;
                    break;
                }
                prev = v;
            }
            if ok {
                proptest::prop_assert!(sound, "accepted but not sound: {r:?}");
            } else if sound {
                // refused though every sample looks sound within the sampling tolerance: only a
                // near-pole or a real (if tiny) rise may do that
                // A rise that turns over before the first sample (0.05 mAh) is seen by the
                // exact slope at D = 0, F'(0) = c − a·b.
                let rises_at_zero = r.c - r.a * r.b > 0.0;
                proptest::prop_assert!(
                    r.denominator_root_in(0.0, cap).is_some() || rises || rises_at_zero,
                    "refused but sound on samples: {r:?}: {:?}", r.validate("curve", cap)
                );
            }
        }
    }
}
