//! Parallel lifetime sweeps over speed × fade scenario × capacity (Paek, Kim & Raj, Figs. 2 and 4).
//!
//! Each point is one full-discharge lifetime ([`ea_model::mission::FullDischarge`]): the E-Fan
//! flies at constant speed to full discharge, cycle after cycle, until end of life. Points are
//! independent, so they run on rayon's pool; results come back in input order (capacity-major,
//! then scenario in file order, then speed), whatever the thread count.

use ea_model::lifetime::{LifetimeOptions, LifetimeSummary};
use ea_model::mission::{AnyMission, FixedLegSpec, MissionSpec};
use ea_model::params::{NamedFade, Scenario, ScenarioSpec};
use ea_model::units::{COULOMB_PER_AH, kmh_to_ms};
use serde::Serialize;

use crate::Error;
use crate::table::{Categorical, Column, SharedText, Table, TypedRows, Values};

/// Declares a table row (a `#[derive(Serialize)]` struct, [`crate::table`]) ending in the
/// charge-time columns of a mission with `[mission.charge]` (issue 20), and [`ChargeColumns`]
/// itself (no other field): the struct as written,
/// then `charge_min` with the doc comment written before the word `charge_min`, then its split
/// `charge_cc_min` and `charge_cv_min`; all three `Option<f64>`, left out of a serialised row
/// when none (filled by [`ChargeColumns`]). A table row carries them as its own fields, not as
/// a `#[serde(flatten)]` [`ChargeColumns`], so that [`crate::table::Table::new`] reads it as a
/// struct (the struct's lines are not indented inside the invocation: they read as the plain
/// struct they declare).
macro_rules! row_with_charge {
    (
        $(#[$attr:meta])*
        pub struct $name:ident $(<$lt:lifetime>)? {
            $($body:tt)*
        }
        $(#[$charge_doc:meta])*
        charge_min
    ) => {
        $(#[$attr])*
        pub struct $name $(<$lt>)? {
            $($body)*
            $(#[$charge_doc])*
            #[serde(skip_serializing_if = "Option::is_none")]
            pub charge_min: Option<f64>,
            /// Its constant-current phase, min.
            #[serde(skip_serializing_if = "Option::is_none")]
            pub charge_cc_min: Option<f64>,
            /// Its constant-voltage hold, min.
            #[serde(skip_serializing_if = "Option::is_none")]
            pub charge_cv_min: Option<f64>,
        }
    };
}
pub(crate) use row_with_charge;

row_with_charge! {
/// One lifetime of a sweep: the row of `eaplan sweep`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepRow {
    /// Fade scenario name.
    pub scenario: SharedText,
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
/// With `[mission.charge]`: the charge that refills the first cycle of the fresh pack, min
/// (as [`SegmentsRow::charge_min`]).
charge_min
}

impl TypedRows for SweepRow {
    /// The columns field by field, in the derive's order (the test below checks this equals
    /// `Table::new`).
    fn into_table(rows: Vec<Self>) -> Table {
        let scenario: Categorical = rows.iter().map(|r| r.scenario.as_str()).collect();
        let f = |name, get: fn(&Self) -> f64| {
            Column::new(name, Values::F64(rows.iter().map(get).collect()))
        };
        let opt = |name, get: fn(&Self) -> Option<f64>| {
            Column::optional(name, rows.iter().map(get).collect(), true)
        };
        let mut columns = vec![
            Column::new("scenario", Values::Categorical(scenario)),
            f("capacity_ah", |r| r.capacity_ah),
            f("speed_kmh", |r| r.speed_kmh),
            f("current_a", |r| r.current_a),
            f("c_rate", |r| r.c_rate),
            Column::new(
                "cycles",
                Values::U64(rows.iter().map(|r| r.cycles).collect()),
            ),
            f("total_endurance_h", |r| r.total_endurance_h),
            f("total_range_km", |r| r.total_range_km),
            Column::new(
                "end_reason",
                Values::Categorical(rows.iter().map(|r| r.end_reason).collect()),
            ),
        ];
        columns.extend(opt("charge_min", |r| r.charge_min));
        columns.extend(opt("charge_cc_min", |r| r.charge_cc_min));
        columns.extend(opt("charge_cv_min", |r| r.charge_cv_min));
        Table::of_rows(rows.len(), columns)
    }
}

row_with_charge! {
/// One fixed-leg lifetime: the row of `eaplan sweep --mission uam` and of a fixed-leg batch.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LegRow {
    /// Fade scenario name.
    pub scenario: SharedText,
    /// Beginning-of-life capacity, Ah.
    pub capacity_ah: f64,
    /// Cruise speed, km/h.
    pub speed_kmh: f64,
    /// Leg, km.
    pub leg_km: f64,
    /// DOD limit, fraction.
    pub dod_max: f64,
    /// Flights to end of life (0 when infeasible).
    pub flights: u64,
    /// Total distance, km.
    pub distance_km: f64,
    /// `eol`, `dod-limit`, `cycle-cap` or `infeasible`.
    pub end_reason: &'static str,
    /// DOD of the first flight; on an infeasible row, the DOD the first flight would need
    /// (above `dod_max`). Left out when not even that is known (a pack that cannot deliver the
    /// power).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub first_dod: Option<f64>,
    /// DOD of the last flight flown (left out when none was).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub last_dod: Option<f64>,
}
/// With `[mission.charge]`: the charge that refills the first flight of the fresh pack, min
/// (as [`SegmentsRow::charge_min`]).
charge_min
}

row_with_charge! {
/// One lifetime of a segments mission: the row of `eaplan sweep` on a `[mission] kind =
/// "segments"` scenario (and the summary of `eaplan lifetime` on one).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SegmentsRow {
    /// Fade scenario name.
    pub scenario: SharedText,
    /// Beginning-of-life capacity, Ah.
    pub capacity_ah: f64,
    /// Study cruise speed, km/h, for cruise segments without their own (left out when the
    /// mission takes none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed_kmh: Option<f64>,
    /// Factor on every segment's power.
    pub power_scale: f64,
    /// Flights to end of life.
    pub flights: u64,
    /// `eol`, `dod-limit`, `cycle-cap`, `infeasible` or `voltage-cutoff`.
    pub end_reason: &'static str,
    /// The segment where the voltage cutoff was reached (voltage-cutoff only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub end_segment: Option<String>,
    /// Total flight time, h.
    pub total_duration_h: f64,
    /// DOD of the first flight (on an infeasible row, the one it would need; left out when not
    /// even that is known).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub first_dod: Option<f64>,
    /// DOD of the last flight flown (left out when none was).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub last_dod: Option<f64>,
    /// State of health when the life ended.
    pub final_soh: f64,
    /// Internal resistance relative to the fresh pack when the life ended.
    pub final_resistance_factor: f64,
}
/// With `[mission.charge]`: the charge that refills the first flight of the fresh pack,
/// min (CC, CV and rests; left out without a charge, and explained in a warning when it
/// cannot be computed).
charge_min
}

row_with_charge! {
/// The charge time of a row of a mission with `[mission.charge]` (issue 20): the charge that
/// refills the row's flight, min, total (rests, CC and CV) and split; every cell `None` without
/// a charge, or when the time cannot be computed (no charge resistance: a warning says so; no
/// flight flown). Rows write them as optional columns, left out of a table where no row has one
/// ([`crate::table::ABSENT_WHEN_SKIPPED`]).
///
/// A row that is only serialised by serde (not a [`crate::table::Table`] row) carries them as
/// `#[serde(flatten)] charge: ChargeColumns`, which writes the same keys; a table row declares
/// them as its own fields (`row_with_charge!`, this module).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct ChargeColumns {
}
/// Rests, CC and CV together, min.
charge_min
}

impl ChargeColumns {
    /// The columns of a charge that takes `t`.
    pub fn of(t: Option<ea_model::charge::ChargeTime>) -> Self {
        Self {
            charge_min: t.map(|t| t.total_s() / 60.0),
            charge_cc_min: t.map(|t| t.cc_s / 60.0),
            charge_cv_min: t.map(|t| t.cv_s / 60.0),
        }
    }

    /// The charge that refills the first flight of a fresh pack of `q0_c` coulombs on
    /// `mission`, for a life `s` that flew it (none for a life that flew nothing).
    pub fn first_flight(mission: &AnyMission, s: &LifetimeSummary, q0_c: f64) -> Self {
        Self::of(if s.cycles > 0 {
            mission.charge_time(mission.first_charge_c(q0_c), q0_c, 1.0)
        } else {
            None
        })
    }
}

/// The first and last DOD of a life, as its rows report them: those flown; for a life that flew
/// nothing, the DOD its first flight would need (`needed`, when finite) and no last one.
pub fn dods(s: &LifetimeSummary, needed: f64) -> (Option<f64>, Option<f64>) {
    if s.cycles > 0 {
        (Some(s.first_dod), Some(s.last_dod))
    } else {
        (needed.is_finite().then_some(needed), None)
    }
}

/// Builds the row of a segments lifetime.
pub fn segments_row(
    scenario: &Scenario,
    name: impl Into<SharedText>,
    speed_kmh: Option<f64>,
    power_scale: f64,
    mission: &AnyMission,
    s: &LifetimeSummary,
) -> SegmentsRow {
    let end_segment = match s.stop {
        ea_model::lifetime::StopReason::VoltageCutoff { segment } => {
            mission.segment_name(segment).map(str::to_string)
        }
        _ => None,
    };
    let q0 = scenario.battery.capacity_c();
    let (first_dod, last_dod) = dods(s, mission.first_dod(q0));
    let charge = ChargeColumns::first_flight(mission, s, q0);
    SegmentsRow {
        scenario: name.into(),
        capacity_ah: scenario.battery.capacity_c() / COULOMB_PER_AH,
        speed_kmh,
        power_scale,
        flights: s.cycles,
        end_reason: s.stop.as_str(),
        end_segment,
        total_duration_h: s.total_duration_s / 3600.0,
        first_dod,
        last_dod,
        final_soh: s.final_soh,
        final_resistance_factor: s.final_resistance_factor,
        charge_min: charge.charge_min,
        charge_cc_min: charge.charge_cc_min,
        charge_cv_min: charge.charge_cv_min,
    }
}

/// The rows of a sweep: one table per mission kind.
#[derive(Debug, Clone, PartialEq)]
pub enum SweepTable {
    /// Full-discharge lifetimes.
    FullDischarge(Vec<SweepRow>),
    /// Fixed-leg lifetimes.
    FixedLeg(Vec<LegRow>),
    /// Segments lifetimes.
    Segments(Vec<SegmentsRow>),
}

/// The lifetime of one fade scenario at one speed, full discharge.
///
/// # Errors
/// A speed outside the accepted range.
pub fn full_discharge_lifetime(
    scenario: &Scenario,
    fade: &NamedFade,
    speed_kmh: f64,
    options: &LifetimeOptions,
) -> Result<(AnyMission, LifetimeSummary), Error> {
    let mission = full_discharge_mission(scenario, speed_kmh)?;
    let summary = crate::study::life(scenario, fade, &mission, options, None)?;
    Ok((mission, summary))
}

/// The full-discharge mission of `scenario` at `speed_kmh` ([`MissionSpec::build`]).
///
/// # Errors
/// A speed outside the accepted range.
pub fn full_discharge_mission(scenario: &Scenario, speed_kmh: f64) -> Result<AnyMission, Error> {
    let v = crate::study::check_speed("speed", speed_kmh)?;
    Ok(MissionSpec::full_discharge().build(scenario, kmh_to_ms(v))?)
}

/// Builds the sweep row of a full-discharge lifetime.
pub fn row(
    scenario: &Scenario,
    name: impl Into<SharedText>,
    speed_kmh: f64,
    mission: &AnyMission,
    s: &LifetimeSummary,
) -> SweepRow {
    let charge = ChargeColumns::first_flight(mission, s, scenario.battery.capacity_c());
    SweepRow {
        scenario: name.into(),
        capacity_ah: scenario.battery.capacity_c() / COULOMB_PER_AH,
        speed_kmh,
        current_a: mission.current_a(),
        c_rate: mission.c_rate(),
        cycles: s.cycles,
        total_endurance_h: s.total_duration_s / 3600.0,
        total_range_km: s.total_distance_m / 1000.0,
        end_reason: s.stop.as_str(),
        charge_min: charge.charge_min,
        charge_cc_min: charge.charge_cc_min,
        charge_cv_min: charge.charge_cv_min,
    }
}

/// Builds the row of a fixed-leg lifetime flown on `mission`.
pub fn leg_row(
    scenario: &Scenario,
    name: impl Into<SharedText>,
    speed_kmh: f64,
    leg: &FixedLegSpec,
    mission: &AnyMission,
    s: &LifetimeSummary,
) -> LegRow {
    let (first_dod, last_dod) = dods(s, mission.first_dod(scenario.battery.capacity_c()));
    let charge = ChargeColumns::first_flight(mission, s, scenario.battery.capacity_c());
    LegRow {
        scenario: name.into(),
        capacity_ah: scenario.battery.capacity_c() / COULOMB_PER_AH,
        speed_kmh,
        leg_km: leg.leg_km,
        dod_max: leg.dod_max,
        flights: s.cycles,
        distance_km: s.total_distance_m / 1000.0,
        end_reason: s.stop.as_str(),
        first_dod,
        last_dod,
        charge_min: charge.charge_min,
        charge_cc_min: charge.charge_cc_min,
        charge_cv_min: charge.charge_cv_min,
    }
}

/// Sweeps every fade scenario of `spec` over `speeds_kmh` and `capacities_ah` (empty: the spec's
/// own capacity) on `mission`, in parallel. Rows are capacity-major, then scenario in file
/// order, then speed, whatever the thread count.
///
/// # Errors
/// An empty or invalid speed list, an invalid capacity or mission, or an unphysical spec.
pub fn sweep_mission(
    spec: &ScenarioSpec,
    mission: &MissionSpec,
    speeds_kmh: &[f64],
    capacities_ah: &[f64],
    options: &LifetimeOptions,
) -> Result<SweepTable, Error> {
    sweep_mission_checked(spec, mission, speeds_kmh, capacities_ah, options).map(|(t, _)| t)
}

/// [`sweep_mission`] with the warnings of its own missions and lives
/// ([`crate::study::study_warnings`]: plausibility, validity envelope, every life infeasible),
/// found without flying anything twice; each warning once.
///
/// # Errors
/// As [`sweep_mission`].
pub fn sweep_mission_checked(
    spec: &ScenarioSpec,
    mission: &MissionSpec,
    speeds_kmh: &[f64],
    capacities_ah: &[f64],
    options: &LifetimeOptions,
) -> Result<(SweepTable, Vec<String>), Error> {
    let mut warnings: Vec<String> = Vec::new();
    mission.validate()?;
    let scenarios = scenarios_for_capacities(spec, capacities_ah)?;
    let mut full = Vec::new();
    let mut legs = Vec::new();
    let mut segs = Vec::new();
    let n = scenarios.iter().map(|s| s.fades.len()).sum::<usize>() * speeds_kmh.len();
    match mission {
        MissionSpec::FullDischarge(_) => full.reserve_exact(n),
        MissionSpec::FixedLeg(_) => legs.reserve_exact(n),
        MissionSpec::Segments(_) => segs.reserve_exact(n),
    }
    for s in &scenarios {
        let missions = crate::study::missions(s, mission, speeds_kmh)?;
        let lives = crate::study::lives(s, &missions, options);
        for w in crate::study::study_warnings(s, mission, Some(speeds_kmh), &missions, &lives) {
            if !warnings.contains(&w) {
                warnings.push(w);
            }
        }
        let nf = s.fades.len();
        for (fi, f) in s.fades.iter().enumerate() {
            // One copy of the name for all its rows.
            let f = SharedText::from(&f.name);
            for (k, &v) in speeds_kmh.iter().enumerate() {
                let life = &lives[k * nf + fi];
                let f = f.clone();
                match mission {
                    MissionSpec::FullDischarge(_) => full.push(row(s, f, v, &missions[k], life)),
                    MissionSpec::FixedLeg(leg) => {
                        legs.push(leg_row(s, f, v, leg, &missions[k], life))
                    }
                    MissionSpec::Segments(m) => segs.push(segments_row(
                        s,
                        f,
                        Some(v),
                        m.power_scale,
                        &missions[k],
                        life,
                    )),
                }
            }
        }
    }
    let table = match mission {
        MissionSpec::FullDischarge(_) => SweepTable::FullDischarge(full),
        MissionSpec::FixedLeg(_) => SweepTable::FixedLeg(legs),
        MissionSpec::Segments(_) => SweepTable::Segments(segs),
    };
    Ok((table, warnings))
}

/// [`sweep_mission`] on the paper's full-discharge mission.
///
/// # Errors
/// As [`sweep_mission`].
pub fn sweep(
    spec: &ScenarioSpec,
    speeds_kmh: &[f64],
    capacities_ah: &[f64],
    options: &LifetimeOptions,
) -> Result<Vec<SweepRow>, Error> {
    match sweep_mission(
        spec,
        &MissionSpec::full_discharge(),
        speeds_kmh,
        capacities_ah,
        options,
    )? {
        SweepTable::FullDischarge(rows) => Ok(rows),
        SweepTable::FixedLeg(_) | SweepTable::Segments(_) => Err(Error::Optimizer(
            "a full-discharge sweep returned fixed-leg rows".into(),
        )),
    }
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
    let n = ((end_kmh - start_kmh) / step_kmh + 1e-9).floor() + 1.0;
    let max = crate::study::MAX_SPEEDS;
    if n > max as f64 {
        return Err(Error::Invalid {
            field: "speed".into(),
            message: format!("range has {n:.0} points: at most {max} are accepted"),
        });
    }
    let n = n as usize;
    Ok((0..n)
        .map(|i| {
            let v = start_kmh + i as f64 * step_kmh;
            // Snap to 1e-9 km/h so 0.1-steps print as 50.1, not 50.100000000000001.
            (v * 1e9).round() / 1e9
        })
        .collect())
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

    /// `SweepRow`'s own columns are `Table::new`'s (the serde derive's) exactly: names, order,
    /// types, values, the optional charge columns present, optional or left out as the rows
    /// have them, and no columns for no rows.
    #[test]
    fn typed_rows_are_the_serde_table() {
        let spec = ScenarioSpec::default();
        let speeds: Vec<f64> = (0..21).map(|i| 50.0 + 5.0 * i as f64).collect();
        let opts = LifetimeOptions::with_max_cycles(3000).unwrap();
        let rows = sweep(&spec, &speeds, &[80.0, 40.0], &opts).unwrap();
        assert!(rows.iter().any(|r| r.end_reason == "cycle-cap"));
        assert!(rows.iter().any(|r| r.end_reason == "eol"));
        let same = |rows: &[SweepRow]| {
            let want = Table::new(rows).unwrap();
            assert_eq!(SweepRow::table(rows), want);
            want
        };
        assert_eq!(same(&rows).columns().len(), 9);
        assert!(same(&[]).is_empty() && same(&[]).columns().is_empty());
        // The charge columns: every row one (plain columns), some (optional, omitted when
        // none), none of one but others present.
        let mut charged = rows.clone();
        for (i, r) in charged.iter_mut().enumerate() {
            r.charge_min = Some(30.0 + i as f64);
            r.charge_cc_min = Some(20.0);
            r.charge_cv_min = (i % 3 != 0).then_some(10.0);
        }
        let t = same(&charged);
        assert_eq!(t.columns().len(), 12);
        assert!(matches!(t.column("charge_min"), Some(Values::F64(_))));
        assert!(matches!(t.column("charge_cv_min"), Some(Values::OptF64(_))));
        for r in charged.iter_mut().skip(1) {
            r.charge_cc_min = None;
        }
        charged[0].charge_min = None;
        assert!(
            same(&charged)
                .columns()
                .iter()
                .all(|c| c.name.starts_with("charge") == c.omit_none)
        );
        for r in &mut charged {
            r.charge_min = None;
        }
        assert_eq!(same(&charged).columns().len(), 11);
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

/// Most power scales one segments sweep may evaluate.
pub const MAX_POWER_SCALES: usize = 10_000;

/// Power scales `start, start + step, …, ≤ end` (no unit), computed as `start + i·step`.
///
/// # Errors
/// Non-finite or non-positive values, `start > end`, or more than [`MAX_POWER_SCALES`] points.
pub fn scale_grid((start, end, step): (f64, f64, f64)) -> Result<Vec<f64>, Error> {
    for (name, v) in [("start", start), ("end", end), ("step", step)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::invalid(
                "power_scale",
                format!("range {name} = {v}: expected a finite number > 0"),
            ));
        }
    }
    if start > end {
        return Err(Error::invalid(
            "power_scale",
            format!("range start {start} is above its end {end}"),
        ));
    }
    let n = ((end - start) / step + 1e-9).floor() + 1.0;
    if n > MAX_POWER_SCALES as f64 {
        return Err(Error::invalid(
            "power_scale",
            format!("range has {n:.0} points: give 1 to {MAX_POWER_SCALES} power scales"),
        ));
    }
    Ok((0..n as usize)
        .map(|k| ((start + k as f64 * step) * 1e9).round() / 1e9)
        .collect())
}

/// The lives of every fade scenario of `scenario` on the segments `mission` with its powers
/// multiplied by each of `scales` (on top of its own `power_scale`): scale-major, then scenario
/// order. `speed_kmh` is the study speed for cruise segments without their own.
///
/// # Errors
/// An empty or too long list, a scale outside `1e-6..=1e6`, an invalid mission, or a speed
/// needed but missing.
pub fn sweep_power_scale(
    scenario: &Scenario,
    mission: &ea_model::mission::SegmentsSpec,
    scales: &[f64],
    speed_kmh: Option<f64>,
    options: &LifetimeOptions,
) -> Result<Vec<SegmentsRow>, Error> {
    sweep_power_scale_checked(scenario, mission, scales, speed_kmh, options).map(|(r, _)| r)
}

/// [`sweep_power_scale`] with the warnings of its own missions and lives (validity envelope,
/// every life infeasible; [`crate::study::study_warnings`] without the speed plausibility).
///
/// # Errors
/// As [`sweep_power_scale`].
pub fn sweep_power_scale_checked(
    scenario: &Scenario,
    mission: &ea_model::mission::SegmentsSpec,
    scales: &[f64],
    speed_kmh: Option<f64>,
    options: &LifetimeOptions,
) -> Result<(Vec<SegmentsRow>, Vec<String>), Error> {
    if scales.is_empty() || scales.len() > MAX_POWER_SCALES {
        return Err(Error::invalid(
            "power_scale",
            format!(
                "{} scales: give 1 to {MAX_POWER_SCALES} power scales",
                scales.len()
            ),
        ));
    }
    let built = power_scaled_missions(scenario, mission, scales, speed_kmh)?;
    if built.iter().all(|(_, m)| !m.can_start()) {
        crate::study::check_first_flight(&built[0].1)?;
    }
    let missions: Vec<AnyMission> = built.iter().map(|(_, m)| m.clone()).collect();
    let lives = crate::study::lives(scenario, &missions, options);
    let nf = scenario.fades.len();
    let mut rows = Vec::with_capacity(lives.len());
    let names: Vec<SharedText> = scenario.fades.iter().map(|f| (&f.name).into()).collect();
    for (k, (scale, m)) in built.iter().enumerate() {
        for (fi, f) in names.iter().enumerate() {
            rows.push(segments_row(
                scenario,
                f.clone(),
                speed_kmh,
                *scale,
                m,
                &lives[k * nf + fi],
            ));
        }
    }
    let spec = MissionSpec::Segments(mission.clone());
    let warnings = crate::study::study_warnings(scenario, &spec, None, &missions, &lives);
    Ok((rows, warnings))
}

/// The segments `mission` with its powers multiplied by each of `scales` (on top of its own
/// `power_scale`), built for `scenario` at the study speed `speed_kmh` (for cruise segments
/// without their own): `(power_scale, mission)` per scale, in order.
///
/// # Errors
/// A scale outside `1e-6..=1e6`, a resistance law on the scenario's fades that the mission
/// cannot fly, an invalid mission, or a speed needed but missing or out of range.
pub fn power_scaled_missions(
    scenario: &Scenario,
    mission: &ea_model::mission::SegmentsSpec,
    scales: &[f64],
    speed_kmh: Option<f64>,
) -> Result<Vec<(f64, AnyMission)>, Error> {
    let speed_ms = speed_kmh
        .map(|v| crate::study::check_speed("speed", v).map(kmh_to_ms))
        .transpose()?;
    scales
        .iter()
        .map(|&k| {
            let k = ea_model::error::in_range("power_scale", k, "", 1e-6, 1e6)?;
            let spec = MissionSpec::Segments(ea_model::mission::SegmentsSpec {
                power_scale: mission.power_scale * k,
                ..mission.clone()
            });
            crate::study::check_resistance(scenario, &spec)?;
            let m = match speed_ms {
                Some(v) => spec.build(scenario, v)?,
                None => spec.build_without_speed(scenario)?,
            };
            Ok((mission.power_scale * k, m))
        })
        .collect()
}

#[cfg(test)]
mod segments_tests {
    use super::*;
    use ea_model::mission::{SegmentSpec, SegmentsSpec};

    fn spec() -> (Scenario, SegmentsSpec) {
        let s = crate::study::engine::tests::small_pack();
        let m = SegmentsSpec {
            segment: vec![
                SegmentSpec::power("takeoff", 40.0, 60.0),
                SegmentSpec {
                    kind: None,
                    power_w: None,
                    duration_s: None,
                    speed_kmh: None,
                    distance_km: Some(5.0),
                    name: "cruise".into(),
                },
                SegmentSpec::power("landing", 40.0, 60.0),
            ],
            dod_max: 1.0,
            dod_ref: ea_model::mission::DodRef::Design,
            power_scale: 1.0,
            charge: None,
            exact_flights: false,
        };
        (s.validate().unwrap(), m)
    }

    #[test]
    fn more_power_never_gives_more_flights() {
        let (s, m) = spec();
        let opts = LifetimeOptions::with_max_cycles(100_000).unwrap();
        let rows = sweep_power_scale(&s, &m, &[0.8, 1.0, 1.2], Some(60.0), &opts).unwrap();
        assert_eq!(rows.len(), 3 * s.fades.len());
        for f in 0..s.fades.len() {
            let a = &rows[f];
            let b = &rows[s.fades.len() + f];
            let c = &rows[2 * s.fades.len() + f];
            assert!(
                a.flights >= b.flights && b.flights >= c.flights,
                "{a:?} {b:?} {c:?}"
            );
            assert!(a.first_dod < c.first_dod);
        }
        assert!(sweep_power_scale(&s, &m, &[], Some(60.0), &opts).is_err());
        assert!(sweep_power_scale(&s, &m, &[f64::NAN], Some(60.0), &opts).is_err());
        // The cruise segment flies at the study speed: none given is an error.
        assert!(sweep_power_scale(&s, &m, &[1.0], None, &opts).is_err());
    }

    #[test]
    fn a_speed_sweep_flies_the_cruise_segment_at_each_speed() {
        let (s, m) = spec();
        let mission = MissionSpec::Segments(m);
        let missions = crate::study::missions(&s, &mission, &[40.0, 60.0, 90.0]).unwrap();
        // Longer at low speed, more power at high speed: the charge of the flight varies.
        let q: Vec<f64> = missions
            .iter()
            .map(|m| m.first_charge_c(s.battery.capacity_c()))
            .collect();
        assert!(q.iter().all(|x| *x > 0.0));
        assert!(q[0] != q[1] && q[1] != q[2]);
    }
}
