//! A Traub cell fitted from any discharge records (`eaplan discharge fit --records`):
//! constant-current curves, constant-power tests or logged missions with changing power.
//!
//! From the samples `(D, i, V)` of every record (`D` the charge discharged since the record's
//! start, [`ea_io::records`]):
//!
//! 1. `n` minimises the spread of `iⁿV` within bins of `D` (`C/60` wide): Traub's Eq. 3 on
//!    records, where bins holding samples at different currents fix it. It needs at least two
//!    currents a factor [`MIN_CURRENT_RATIO`] apart, else `--n` must be given.
//! 2. `F(D)` is the piecewise-linear least-squares estimate of `iⁿV` on knots `C/30` apart (tent
//!    weights), made non-increasing by weighted pool-adjacent-violators, written as a monotone
//!    curve. `C` is the deepest discharge of the records (or `--capacity`): a capacity check (a
//!    low-rate discharge to the cutoff) among the records anchors the deep end.
//! 3. `resistance_ohm` is the median of `−ΔV/ΔI` over current steps: consecutive samples of a
//!    record at most [`MAX_STEP_S`] apart whose current changes by at least 20 % (and 0.05 A) —
//!    the instantaneous (ohmic) resistance. Absent when the records have no step.
//!
//! Relaxation, temperature and ageing are not modelled: records of one fresh cell at one
//! temperature fit best.
//!
//! A fit the records cannot support says so in [`CellSpec::warnings`] (front ends print them as
//! they are): a fitted `n` at an end of its searched range ([`N_GRID`]: the records do not fix
//! it), an `F(D)` that falls by less than [`MIN_FALL_FRACTION`] of `F(0)` over the records (a
//! voltage that does not fall cannot place a cutoff), and a resistance not measured (no
//! current step). Voltage that *rises* through a steady discharge is refused when the records
//! are read ([`ea_io::records`]).
//!
//! The search for `n` evaluates the spread at every point of [`N_GRID`] in one pass over the
//! samples (a multiplication per sample and point, no power), so 10⁶ samples fit in seconds.

use ea_io::records::{MIN_DISCHARGE_A, Record};
use ea_model::discharge::{CELL_SCHEMA_VERSION, CellSpec, CurveSpec};

use crate::discharge::DischargeError;

/// Smallest ratio between the highest and lowest current for which `n` can be fitted.
pub const MIN_CURRENT_RATIO: f64 = 1.2;
/// Longest gap between two samples that can measure a current step, s.
pub const MAX_STEP_S: f64 = 2.0;
/// The values of `n` searched: `0, 0.0025, …, 0.4975` (200 points).
pub const N_GRID: (f64, usize) = (0.0025, 200);
/// Least fall of the fitted `F(D)` over the records, as a fraction of `F(0)`, below which the
/// fit warns that the voltage does not fall.
pub const MIN_FALL_FRACTION: f64 = 0.01;

/// Options of [`fit_records`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RecordFitOptions {
    /// A given `n` instead of a fitted one.
    pub n: Option<f64>,
    /// The capacity, mAh (default: the deepest discharge of the records).
    pub capacity_mah: Option<f64>,
}

struct Sample {
    d: f64,
    i: f64,
    v: f64,
}

/// `n` on [`N_GRID`] that minimises the collapse spread of `iⁿV` in bins of `width` mAh (the
/// first of equal minima). One pass over the samples: each adds `V·(i^{Δn})^k` to the bins of
/// every grid point `k`, a multiplication per point instead of a power.
fn fit_n(samples: &[Sample], width: f64) -> f64 {
    let bins = (samples.iter().map(|s| s.d).fold(0.0, f64::max) / width) as usize + 1;
    let (step, points) = N_GRID;
    let mut acc = crate::discharge::CollapseSpread::new(points * bins);
    for s in samples {
        let b = ((s.d / width) as usize).min(bins - 1);
        let ratio = (step * s.i.ln()).exp();
        let mut f = s.v;
        for k in 0..points {
            acc.add(k * bins + b, f);
            f *= ratio;
        }
    }
    (0..points)
        .map(|k| acc.total(k * bins..(k + 1) * bins))
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map_or(0.0, |(k, _)| k as f64 * step)
}

/// Fits a cell to `records`; `source` names them in messages.
///
/// # Errors
/// Fewer than 10 discharging samples, a single current without a given `n`, an `n` outside
/// `[0, 1)`, a capacity that is not positive or below the data, or a curve that cannot be
/// validated.
pub fn fit_records(
    records: &[Record],
    source: &str,
    options: &RecordFitOptions,
) -> Result<CellSpec, DischargeError> {
    let samples: Vec<Sample> = records
        .iter()
        .flat_map(|r| &r.samples)
        .filter(|s| s.current_a >= MIN_DISCHARGE_A)
        .map(|s| Sample {
            d: s.discharged_mah,
            i: s.current_a,
            v: s.voltage_v,
        })
        .collect();
    if samples.len() < 10 {
        return Err(DischargeError::Fit(format!(
            "{source}: {} discharging samples: at least 10 are needed to fit a cell",
            samples.len()
        )));
    }
    let d_max = samples.iter().map(|s| s.d).fold(0.0, f64::max);
    let cap = match options.capacity_mah {
        Some(c) if c.is_finite() && c >= d_max && c > 0.0 => c,
        Some(c) => {
            return Err(DischargeError::Fit(format!(
                "capacity {c} mAh: expected a finite number at least the deepest discharge of \
                 the records ({d_max:.1} mAh)"
            )));
        }
        None if d_max > 0.0 => d_max,
        None => {
            return Err(DischargeError::Fit(format!(
                "{source}: the records discharge no charge"
            )));
        }
    };
    let mut warnings = Vec::new();
    let (i_lo, i_hi) = samples.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), s| {
        (lo.min(s.i), hi.max(s.i))
    });
    let n = match options.n {
        Some(n) if n.is_finite() && (0.0..1.0).contains(&n) => n,
        Some(n) => {
            return Err(DischargeError::Fit(format!(
                "n = {n}: expected a finite number in [0, 1)"
            )));
        }
        None if i_hi >= MIN_CURRENT_RATIO * i_lo => {
            let n = fit_n(&samples, cap / 60.0);
            let n_hi = (N_GRID.1 - 1) as f64 * N_GRID.0;
            if n <= 0.0 || n >= n_hi {
                warnings.push(format!(
                    "n = {n} is at an end of the searched range [0, {n_hi}]: the records do not fix it (the spread of i^n V is lowest there), so the rate dependence of the cell is a guess"
                ));
            }
            n
        }
        None => {
            return Err(DischargeError::Fit(format!(
                "{source}: every sample draws {i_lo:.3}–{i_hi:.3} A: n needs currents at least \
                 {MIN_CURRENT_RATIO}× apart; give it with --n"
            )));
        }
    };
    let step = cap / 30.0;
    let knots = 31usize;
    let (mut sum, mut wsum) = (vec![0.0; knots], vec![0.0; knots]);
    for s in &samples {
        let u = s.d / step;
        let k = (u.floor() as usize).min(knots - 2);
        let w = (u - k as f64).clamp(0.0, 1.0);
        let f = s.i.powf(n) * s.v;
        sum[k] += (1.0 - w) * f;
        wsum[k] += 1.0 - w;
        sum[k + 1] += w * f;
        wsum[k + 1] += w;
    }
    let (mut d, mut f, mut w) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..knots {
        if wsum[k] > 1e-3 {
            d.push(k as f64 * step);
            f.push(sum[k] / wsum[k]);
            w.push(wsum[k]);
        }
    }
    if d.len() < 2 {
        return Err(DischargeError::Fit(format!(
            "{source}: the records cover too little depth to fit F(D) (need two knots {step:.1} mAh apart)"
        )));
    }
    let f = ea_fit::isotonic::non_increasing(&f, &w);
    let fall = f[0] - f[f.len() - 1];
    if fall < MIN_FALL_FRACTION * f[0] {
        warnings.push(format!(
            "F(D) falls by only {fall:.4} V (less than {} % of F(0) = {:.3} V) over the records' {:.1} mAh: the voltage does not fall with the charge drawn (constant voltage?), so the cell cannot place a cutoff",
            100.0 * MIN_FALL_FRACTION,
            f[0],
            d_max
        ));
    }
    let mut steps: Vec<f64> = Vec::new();
    for r in records {
        for p in r.samples.windows(2) {
            let (a, b) = (p[0], p[1]);
            let di = b.current_a - a.current_a;
            if b.time_s - a.time_s <= MAX_STEP_S
                && di.abs() >= 0.2 * a.current_a.max(b.current_a)
                && di.abs() >= 0.05
            {
                let r = -(b.voltage_v - a.voltage_v) / di;
                if r > 0.0 && r.is_finite() {
                    steps.push(r);
                }
            }
        }
    }
    steps.sort_by(f64::total_cmp);
    let resistance_ohm = (!steps.is_empty()).then(|| steps[steps.len() / 2]);
    if resistance_ohm.is_none() {
        warnings.push(format!(
            "resistance_ohm not measured: no two samples at most {MAX_STEP_S} s apart change the current by 20 % (and 0.05 A); give [pack] cell_resistance_ohm to fly the cell with a resistance"
        ));
    }
    let spec = CellSpec {
        schema_version: CELL_SCHEMA_VERSION,
        name: Some(format!("fitted from records {}", ea_io::clip(source))),
        n,
        capacity_mah: cap,
        curve: CurveSpec::Monotone { d_mah: d, f },
        d_range_mah: [0.0, d_max],
        rate_curves: Vec::new(),
        max_current_a: None,
        resistance_ohm,
        fit: None,
        warnings,
    };
    spec.validate()?;
    Ok(spec)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ea_io::records::RecordSample;

    /// A synthetic cell `V = F(D)/iⁿ` with `F = 4.2 − 0.4 D/C`, n = 0.08, C = 2000 mAh, flown
    /// by two constant-current records and a current step of known resistance.
    fn synthetic() -> Vec<Record> {
        let (n, c) = (0.08, 2000.0);
        let f = |d: f64| 4.2 - 0.4 * d / c;
        let rec = |id: &str, i: f64, t_end: f64| Record {
            id: id.into(),
            samples: (0..=200)
                .map(|k| {
                    let t = t_end * f64::from(k) / 200.0;
                    let d = i * t / 3.6;
                    RecordSample {
                        time_s: t,
                        current_a: i,
                        voltage_v: f(d) / i.powf(n),
                        discharged_mah: d,
                    }
                })
                .collect(),
        };
        let mut step = rec("step", 1.0, 10.0);
        let last = *step.samples.last().unwrap();
        step.samples.push(RecordSample {
            time_s: last.time_s + 1.0,
            current_a: 3.0,
            voltage_v: last.voltage_v - 2.0 * 0.02,
            discharged_mah: last.discharged_mah,
        });
        vec![
            rec("low", 0.4, c * 3.6 / 0.4),
            rec("high", 4.0, c * 3.6 / 4.0 * 0.9),
            step,
        ]
    }

    #[test]
    fn recovers_n_the_curve_and_the_resistance() {
        let cell = fit_records(&synthetic(), "synthetic", &RecordFitOptions::default()).unwrap();
        assert!((cell.n - 0.08).abs() < 0.006, "n = {}", cell.n);
        assert!((cell.capacity_mah - 2000.0).abs() < 1.0);
        let r = cell.resistance_ohm.unwrap();
        assert!((r - 0.02).abs() < 1e-9, "{r}");
        let c = cell.validate().unwrap();
        for d in [100.0, 700.0, 1500.0] {
            let want = 4.2 - 0.4 * d / 2000.0;
            let got = c.curve().eval(d);
            assert!((got / want - 1.0).abs() < 0.01, "F({d}) = {got} vs {want}");
        }
    }

    #[test]
    fn a_sound_fit_has_no_warnings_a_degenerate_one_says_why() {
        let cell = fit_records(&synthetic(), "synthetic", &RecordFitOptions::default()).unwrap();
        assert!(cell.warnings.is_empty(), "{:?}", cell.warnings);
        // constant voltage, no current step: n at the end of its range, F(D) flat, no resistance
        let mut flat = synthetic();
        flat.pop();
        for r in &mut flat {
            for s in &mut r.samples {
                s.voltage_v = 3.7;
            }
        }
        let cell = fit_records(&flat, "flat", &RecordFitOptions::default()).unwrap();
        let w = cell.warnings.join("\n");
        assert_eq!(cell.warnings.len(), 3, "{w}");
        assert!(
            w.contains("n = 0 is at an end of the searched range [0, 0.4975]"),
            "{w}"
        );
        assert!(w.contains("F(D) falls by only 0.0000 V"), "{w}");
        assert!(w.contains("resistance_ohm not measured"), "{w}");
        assert!(cell.warnings.iter().all(|w| !w.contains('\n')));
    }

    #[test]
    fn one_current_needs_a_given_n() {
        let recs = vec![synthetic().remove(0)];
        let e = fit_records(&recs, "x.csv", &RecordFitOptions::default()).unwrap_err();
        assert!(e.to_string().contains("--n"), "{e}");
        let ok = fit_records(
            &recs,
            "x.csv",
            &RecordFitOptions {
                n: Some(0.08),
                ..RecordFitOptions::default()
            },
        )
        .unwrap();
        assert_eq!(ok.n, 0.08);
        assert!(
            fit_records(
                &recs,
                "x.csv",
                &RecordFitOptions {
                    n: Some(1.5),
                    ..RecordFitOptions::default()
                }
            )
            .is_err()
        );
    }
}
