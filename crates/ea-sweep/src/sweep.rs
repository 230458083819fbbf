//! Parallel lifetime sweeps over speed × fade scenario × capacity (Paek, Kim & Raj, Figs. 2 and 4).
//!
//! Each point is one full-discharge lifetime ([`ea_model::mission::FullDischarge`]): the E-Fan
//! flies at constant speed to full discharge, cycle after cycle, until end of life. Points are
//! independent, so they run on rayon's pool; results come back in input order (capacity-major,
//! then scenario in file order, then speed), whatever the thread count.

use ea_model::lifetime::{LifetimeOptions, LifetimeSummary, simulate};
use ea_model::mission::FullDischarge;
use ea_model::params::{NamedFade, Scenario, ScenarioSpec};
use ea_model::units::{COULOMB_PER_AH, kmh_to_ms};
use ea_model::with_law;
use rayon::prelude::*;
use serde::Serialize;

use crate::Error;

/// One lifetime of a sweep: the row of `eaplan sweep`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepRow {
    /// Fade scenario name.
    pub scenario: String,
    /// Beginning-of-life pack capacity, Ah.
    pub capacity_ah: f64,
    /// Cruise speed, km/h.
    pub speed_kmh: f64,
    /// Battery current at that speed, A.
    pub current_a: f64,
    /// `I / I_1C`.
    pub c_rate: f64,
    /// Flights (cycles) to end of life.
    pub cycles: u64,
    /// Cumulative lifetime endurance, h.
    pub total_endurance_h: f64,
    /// Cumulative lifetime range, km.
    pub total_range_km: f64,
    /// Why the life ended (`eol`, `cycle-cap`).
    pub end_reason: &'static str,
}

/// The lifetime of one fade scenario at one speed.
///
/// # Errors
/// A speed that is not finite and positive.
pub fn full_discharge_lifetime(
    scenario: &Scenario,
    fade: &NamedFade,
    speed_kmh: f64,
    options: &LifetimeOptions,
) -> Result<(FullDischarge, LifetimeSummary), Error> {
    let mission = full_discharge_mission(scenario, speed_kmh)?;
    let summary = with_law!(&fade.fade, |law| simulate(
        &scenario.battery,
        law,
        &mission,
        options,
        None
    ));
    Ok((mission, summary))
}

/// The full-discharge mission of `scenario` at `speed_kmh`: the nominal-voltage current of
/// Eq. 4, or, with a voltage-aware pack, the fresh pack's constant-power discharge at the cruise
/// power `D v / η` ([`ea_model::pack`]).
///
/// # Errors
/// A speed that is not finite and positive.
pub fn full_discharge_mission(scenario: &Scenario, speed_kmh: f64) -> Result<FullDischarge, Error> {
    if !(speed_kmh.is_finite() && speed_kmh > 0.0) {
        return Err(speed_error("speed", speed_kmh));
    }
    let v = kmh_to_ms(speed_kmh);
    Ok(match &scenario.pack {
        None => FullDischarge::new(&scenario.aircraft, &scenario.battery, v)?,
        Some(pack) => {
            let profile = pack.profile(scenario.aircraft.electric_power_w(v))?;
            FullDischarge::from_profile(v, &profile, &scenario.battery)
        }
    })
}

/// Builds the sweep row of a lifetime.
pub fn row(
    scenario: &Scenario,
    fade: &NamedFade,
    speed_kmh: f64,
    mission: &FullDischarge,
    s: &LifetimeSummary,
) -> SweepRow {
    SweepRow {
        scenario: fade.name.clone(),
        capacity_ah: scenario.battery.capacity_c() / COULOMB_PER_AH,
        speed_kmh,
        current_a: mission.current_a(),
        c_rate: mission.c_rate(),
        cycles: s.cycles,
        total_endurance_h: s.total_duration_s / 3600.0,
        total_range_km: s.total_distance_m / 1000.0,
        end_reason: s.stop.as_str(),
    }
}

/// Sweeps every fade scenario of `spec` over `speeds_kmh` and `capacities_ah` (empty: the spec's
/// own capacity), in parallel.
///
/// # Errors
/// An empty speed list, a speed or capacity that is not finite and positive, or an unphysical
/// spec.
pub fn sweep(
    spec: &ScenarioSpec,
    speeds_kmh: &[f64],
    capacities_ah: &[f64],
    options: &LifetimeOptions,
) -> Result<Vec<SweepRow>, Error> {
    if speeds_kmh.is_empty() {
        return Err(Error::Invalid {
            field: "speed".into(),
            message: "at least one speed is required".into(),
        });
    }
    for &v in speeds_kmh {
        if !(v.is_finite() && v > 0.0) {
            return Err(speed_error("speed", v));
        }
    }
    let scenarios = scenarios_for_capacities(spec, capacities_ah)?;
    let tasks: Vec<(usize, usize, f64)> = scenarios
        .iter()
        .enumerate()
        .flat_map(|(ci, s)| {
            (0..s.fades.len()).flat_map(move |fi| speeds_kmh.iter().map(move |&v| (ci, fi, v)))
        })
        .collect();
    tasks
        .par_iter()
        .map(|&(ci, fi, v)| {
            let s = &scenarios[ci];
            let f = &s.fades[fi];
            let (m, summary) = full_discharge_lifetime(s, f, v, options)?;
            Ok(row(s, f, v, &m, &summary))
        })
        .collect()
}

/// The validated scenario for each capacity (the spec's own when `capacities_ah` is empty).
///
/// # Errors
/// A capacity that is not finite and positive, or an unphysical spec.
pub fn scenarios_for_capacities(
    spec: &ScenarioSpec,
    capacities_ah: &[f64],
) -> Result<Vec<Scenario>, Error> {
    if capacities_ah.is_empty() {
        return Ok(vec![spec.validate()?]);
    }
    capacities_ah
        .iter()
        .map(|&c| {
            let mut s = spec.clone();
            s.set_capacity_ah(c)?;
            Ok(s.validate()?)
        })
        .collect()
}

/// Speeds `start, start + step, …, ≤ end` (km/h), computed as `start + i·step` so that decimal
/// steps do not accumulate rounding.
///
/// # Errors
/// Non-finite or non-positive values, `step ≤ 0`, or `start > end`.
pub fn speed_grid(start_kmh: f64, end_kmh: f64, step_kmh: f64) -> Result<Vec<f64>, Error> {
    for (name, v) in [("start", start_kmh), ("end", end_kmh), ("step", step_kmh)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::Invalid {
                field: "speed".into(),
                message: format!("range {name} = {v} km/h: expected a finite number > 0"),
            });
        }
    }
    if start_kmh > end_kmh {
        return Err(Error::Invalid {
            field: "speed".into(),
            message: format!("range start {start_kmh} km/h is above its end {end_kmh} km/h"),
        });
    }
    let n = ((end_kmh - start_kmh) / step_kmh + 1e-9).floor() as usize + 1;
    if n > 10_000_000 {
        return Err(Error::Invalid {
            field: "speed".into(),
            message: format!("range has {n} points: at most 10000000 are accepted"),
        });
    }
    Ok((0..n)
        .map(|i| {
            let v = start_kmh + i as f64 * step_kmh;
            // Snap to 1e-9 km/h so 0.1-steps print as 50.1, not 50.100000000000001.
            (v * 1e9).round() / 1e9
        })
        .collect())
}

fn speed_error(field: &str, v: f64) -> Error {
    Error::Invalid {
        field: field.into(),
        message: format!("{v} km/h: expected a finite number > 0"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_is_inclusive_and_exact() {
        let g = speed_grid(50.0, 150.0, 1.0).unwrap();
        assert_eq!(g.len(), 101);
        assert_eq!(g[100], 150.0);
        let g = speed_grid(50.0, 51.0, 0.1).unwrap();
        assert_eq!(g.len(), 11);
        assert_eq!(g[3], 50.3);
        assert!(speed_grid(50.0, 40.0, 1.0).is_err());
        assert!(speed_grid(50.0, 60.0, 0.0).is_err());
        assert!(speed_grid(f64::NAN, 60.0, 1.0).is_err());
    }

    #[test]
    fn order_is_independent_of_thread_count() {
        let spec = ScenarioSpec::default();
        let speeds: Vec<f64> = (0..20).map(|i| 60.0 + 5.0 * i as f64).collect();
        let opts = LifetimeOptions::default();
        let par = sweep(&spec, &speeds, &[80.0, 69.3], &opts).unwrap();
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| sweep(&spec, &speeds, &[80.0, 69.3], &opts).unwrap());
        assert_eq!(par, one);
        assert_eq!(par.len(), 2 * 3 * 20);
        assert_eq!(par[0].capacity_ah, 80.0);
        assert_eq!(par[0].scenario, "linear");
        assert_eq!(par[1].speed_kmh, 65.0);
        assert_eq!(par[20].scenario, "sqrt");
        assert_eq!(par[60].capacity_ah, 69.3);
    }

    #[test]
    fn bad_speeds_are_rejected() {
        let spec = ScenarioSpec::default();
        let o = LifetimeOptions::default();
        assert!(sweep(&spec, &[], &[], &o).is_err());
        assert!(sweep(&spec, &[100.0, -1.0], &[], &o).is_err());
        assert!(sweep(&spec, &[100.0], &[0.0], &o).is_err());
    }
}
