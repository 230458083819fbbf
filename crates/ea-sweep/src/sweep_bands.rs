//! Monte Carlo bands on a sweep (issue 12): P10/P50/P90 of every number of every row of
//! `eaplan sweep` (fade scenario × speed, or × power scale), on any mission.
//!
//! Draw `k` builds the scenario of [`ScenarioSampler::draw`]`(seed, k)` (the one counter-based
//! stream of [`ea_model::uncertainty::DrawRng::for_draw`]), flies the whole sweep on it through
//! the studies' one path ([`crate::study::missions`] and [`crate::study::lives`]: the closed form
//! for a full discharge, O(1) per life; the lane engine for a fixed leg) and folds each number
//! of each row into its own streaming sketch, through [`crate::montecarlo::fold_draws`]. So the
//! determinism and memory rules of [`crate::montecarlo`] hold unchanged: the result depends only
//! on `(scenario, speeds, seed, draws)`, not on threads or chunks, and nothing is kept per draw.
//!
//! Rows are named `SCENARIO@SPEED` (the speed in km/h, shortest round-trip decimal, see
//! [`row_name`]), scenario-major then speed, the order of [`crate::sweep::sweep_mission`]; a
//! power-scale sweep names them `SCENARIO@xSCALE` ([`scale_row_name`]). Metrics:
//! [`FULL_DISCHARGE_METRICS`], [`LEG_METRICS`] or [`SEGMENTS_METRICS`] (the numeric fields of
//! [`crate::sweep::SweepRow`], [`crate::sweep::LegRow`] and [`crate::sweep::SegmentsRow`] that a
//! draw can change). Events per row: `cycle_cap:ROW` (the life hit the cycle cap: its totals are
//! lower bounds), and on a fixed leg or segments also `dod_limit:ROW` and `infeasible:ROW` (the
//! first flight cannot be flown on the drawn new pack: the draw counts 0 flights, as the nominal
//! row does, and no DOD), and on segments `voltage_cutoff:ROW` (the life ended at the cutoff
//! voltage).
//!
//! Limits: at most [`MAX_BAND_ROWS`] rows (each row holds a sketch per metric, a few kB), plus
//! the limits of [`crate::montecarlo`].

use ea_model::lifetime::StopReason;
use ea_model::mission::{AnyMission, MissionSpec};
use ea_model::uncertain::ScenarioSampler;
use ea_model::units::COULOMB_PER_AH;

use crate::Error;
use crate::montecarlo::{Draws, Layout, McStats, Progress, bad_draw, fold_draws, sampler};
use crate::request::Resolved;

/// Most rows (scenarios × speeds) of a banded sweep: every row keeps one sketch per metric in
/// every parallel accumulator, so this bounds the memory (≈ 10–50 MB at the limit).
pub const MAX_BAND_ROWS: usize = 1000;

/// Banded numbers of a full-discharge sweep row ([`crate::sweep::SweepRow`]).
pub const FULL_DISCHARGE_METRICS: [&str; 6] = [
    "capacity_ah",
    "current_a",
    "c_rate",
    "cycles",
    "total_endurance_h",
    "total_range_km",
];

/// Banded numbers of a fixed-leg sweep row ([`crate::sweep::LegRow`]).
pub const LEG_METRICS: [&str; 5] = [
    "capacity_ah",
    "flights",
    "distance_km",
    "first_dod",
    "last_dod",
];

/// Banded numbers of a segments sweep row ([`crate::sweep::SegmentsRow`]): the capacity, then
/// those of a segments lifetime ([`crate::montecarlo::SEGMENTS_METRICS`]).
pub const SEGMENTS_METRICS: [&str; 7] = capacity_then(crate::montecarlo::SEGMENTS_METRICS);

/// `capacity_ah` followed by `metrics` (`M = N + 1`).
const fn capacity_then<const N: usize, const M: usize>(
    metrics: [&'static str; N],
) -> [&'static str; M] {
    assert!(M == N + 1, "one more metric: the capacity");
    let mut out = ["capacity_ah"; M];
    let mut i = 0;
    while i < N {
        out[i + 1] = metrics[i];
        i += 1;
    }
    out
}

/// The statistics' row name of `scenario` at `speed_kmh`: `sqrt@100`.
pub fn row_name(scenario: &str, speed_kmh: f64) -> String {
    format!("{scenario}@{speed_kmh}")
}

/// The statistics' row name of `scenario` at power scale `scale`: `vah01@x1.1`.
pub fn scale_row_name(scenario: &str, scale: f64) -> String {
    format!("{scenario}@x{scale}")
}

/// What a banded sweep varies.
#[derive(Debug, Clone, Copy)]
pub enum BandAxis<'a> {
    /// The cruise speeds, km/h.
    Speeds(&'a [f64]),
    /// Factors on every segment's power (a segments mission), at the study speed for cruise
    /// segments without their own.
    PowerScales {
        /// The factors (on top of the mission's own `power_scale`).
        scales: &'a [f64],
        /// The study speed, km/h.
        speed_kmh: Option<f64>,
    },
}

/// Bands on every row of the sweep of `req` (its mission: full discharge or a fixed leg) over
/// `speeds_kmh`: [`sweep_axis`] over speeds.
///
/// # Errors
/// As [`sweep_axis`].
pub fn sweep(
    req: &Resolved,
    speeds_kmh: &[f64],
    draws: &Draws,
    progress: &dyn Progress,
) -> Result<McStats, Error> {
    sweep_axis(req, BandAxis::Speeds(speeds_kmh), draws, progress)
}

/// The rows of a banded sweep: more than [`MAX_BAND_ROWS`] is refused.
///
/// # Errors
/// Too many rows.
pub fn check_band_rows(scenarios: usize, points: usize, what: &str) -> Result<(), Error> {
    let rows = scenarios * points;
    if rows > MAX_BAND_ROWS {
        return Err(Error::invalid(
            what,
            format!(
                "{scenarios} scenarios × {points} {what}s = {rows} rows: a banded sweep accepts \
                 at most {MAX_BAND_ROWS} (narrow or coarsen the {what} range)"
            ),
        ));
    }
    Ok(())
}

/// Bands on every row of the sweep of `req` (any mission) over `axis`: rows [`row_name`] or
/// [`scale_row_name`], metrics and events as in the module docs.
///
/// # Errors
/// Bad draws or counts, no uncertain parameter, invalid speeds or scales, more than
/// [`MAX_BAND_ROWS`] rows, a power-scale axis on another mission than segments, a draw outside
/// the physical ranges, or [`Error::Interrupted`].
pub fn sweep_axis(
    req: &Resolved,
    axis: BandAxis<'_>,
    draws: &Draws,
    progress: &dyn Progress,
) -> Result<McStats, Error> {
    let sampler: ScenarioSampler = sampler(&req.spec)?;
    #[derive(Clone, Copy, PartialEq)]
    enum Kind {
        Full,
        Leg,
        Segments,
    }
    let kind = match &req.mission {
        MissionSpec::FullDischarge(_) => Kind::Full,
        MissionSpec::FixedLeg(_) => Kind::Leg,
        MissionSpec::Segments(_) => Kind::Segments,
    };
    let (points, what): (Vec<f64>, &str) = match axis {
        BandAxis::Speeds(v) => {
            crate::study::check_speeds(v)?;
            (v.to_vec(), "speed")
        }
        BandAxis::PowerScales { scales, .. } => {
            if kind != Kind::Segments {
                return Err(Error::invalid(
                    "power_scale",
                    "a power-scale sweep applies only to a segments mission ([mission] kind = \
                     \"segments\")",
                ));
            }
            (scales.to_vec(), "power scale")
        }
    };
    let names: Vec<&str> = req.scenario.fades.iter().map(|f| f.name.as_str()).collect();
    check_band_rows(names.len(), points.len(), what)?;
    let metrics: &[&str] = match kind {
        Kind::Full => &FULL_DISCHARGE_METRICS,
        Kind::Leg => &LEG_METRICS,
        Kind::Segments => &SEGMENTS_METRICS,
    };
    let kinds: &[&str] = match kind {
        Kind::Full => &["cycle_cap"],
        Kind::Leg => &["cycle_cap", "dod_limit", "infeasible"],
        Kind::Segments => &["cycle_cap", "dod_limit", "infeasible", "voltage_cutoff"],
    };
    let name_of = |n: &str, x: f64| match axis {
        BandAxis::Speeds(_) => row_name(n, x),
        BandAxis::PowerScales { .. } => scale_row_name(n, x),
    };
    let rows = names.len() * points.len();
    let mut slots = Vec::with_capacity(rows * metrics.len());
    let mut events = Vec::with_capacity(rows * kinds.len());
    for n in &names {
        for &x in &points {
            let row = name_of(n, x);
            slots.extend(metrics.iter().map(|m| (row.clone(), m.to_string())));
            events.extend(kinds.iter().map(|k| format!("{k}:{row}")));
        }
    }
    let layout = Layout {
        study: match kind {
            Kind::Full => "sweep",
            Kind::Leg => "sweep-leg",
            Kind::Segments => "sweep-segments",
        }
        .into(),
        slots,
        events,
        parameters: sampler.parameters().to_vec(),
    };
    let (nm, nk, nf, nv) = (metrics.len(), kinds.len(), names.len(), points.len());
    let (mission, options) = (&req.mission, req.options);
    let build = |s: &ea_model::params::Scenario| -> Result<Vec<AnyMission>, Error> {
        match axis {
            BandAxis::Speeds(v) => crate::study::missions(s, mission, v),
            BandAxis::PowerScales { scales, speed_kmh } => {
                let MissionSpec::Segments(m) = mission else {
                    return Ok(Vec::new());
                };
                Ok(
                    crate::sweep::power_scaled_missions(s, m, scales, speed_kmh)?
                        .into_iter()
                        .map(|(_, m)| m)
                        .collect(),
                )
            }
        }
    };
    fold_draws(layout, draws, progress, |k, v, e| {
        let s = sampler
            .draw(draws.seed, k)
            .validate()
            .map_err(|err| bad_draw(k, draws.seed, err))?;
        let missions = match build(&s) {
            Ok(m) => m,
            // No point of the sweep can start on this draw's new pack: every row infeasible.
            Err(err) if err.is_infeasible() && kind != Kind::Full => {
                for row in 0..nf * nv {
                    e[row * nk + 2] = true;
                }
                return Ok(());
            }
            Err(err) => return Err(err),
        };
        let lives = crate::study::lives(&s, &missions, &options);
        let capacity_ah = s.battery.capacity_c() / COULOMB_PER_AH;
        for fi in 0..nf {
            for (si, m) in missions.iter().enumerate() {
                let life = &lives[si * nf + fi];
                let row = fi * nv + si;
                let (v, e) = (
                    &mut v[row * nm..(row + 1) * nm],
                    &mut e[row * nk..(row + 1) * nk],
                );
                v[0] = capacity_ah;
                e[0] = life.stop == StopReason::CycleCap;
                if kind == Kind::Full {
                    put_full_discharge(v, m, life);
                    continue;
                }
                e[1] = life.stop == StopReason::DodLimit;
                e[2] = life.stop == StopReason::Infeasible;
                v[1] = life.cycles as f64;
                if kind == Kind::Leg {
                    v[2] = life.total_distance_m / 1000.0;
                    if !e[2] {
                        v[3] = life.first_dod;
                        v[4] = life.last_dod;
                    }
                } else {
                    e[3] = matches!(life.stop, StopReason::VoltageCutoff { .. });
                    v[2] = life.total_duration_s / 3600.0;
                    if !e[2] {
                        v[3] = life.first_dod;
                        v[4] = life.last_dod;
                        v[5] = life.final_soh;
                        v[6] = life.final_resistance_factor;
                    }
                }
            }
        }
        Ok(())
    })
}

fn put_full_discharge(v: &mut [f64], m: &AnyMission, life: &ea_model::lifetime::LifetimeSummary) {
    v[1] = m.current_a();
    v[2] = m.c_rate();
    v[3] = life.cycles as f64;
    v[4] = life.total_duration_s / 3600.0;
    v[5] = life.total_distance_m / 1000.0;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::montecarlo::Silent;
    use crate::request::Request;

    /// The default scenario with a lognormal σ = 0.1 on every alpha, flying `mission`.
    fn request(mission: MissionSpec) -> Resolved {
        crate::montecarlo::tests::request(0.1, mission)
    }

    #[test]
    fn each_row_is_the_lifetime_bands_at_its_speed_on_any_thread_count() {
        let req = request(MissionSpec::full_discharge());
        let speeds = [90.0, 100.0, 110.5];
        let d = Draws::new(300, 11);
        let run = |d: Draws| sweep(&req, &speeds, &d, &Silent).unwrap();
        let one = crate::montecarlo::tests::same_on_threads_and_chunks(d, 100, run);
        // The same draws as the lifetime study at each speed: the same bands, row by row.
        for &v in &speeds {
            let life = crate::montecarlo::lifetimes(&req, v, &d, &Silent).unwrap();
            for f in &req.scenario.fades {
                for (sweep_m, life_m) in [
                    ("cycles", "cycles"),
                    ("total_range_km", "total_range_km"),
                    ("total_endurance_h", "total_endurance_h"),
                ] {
                    assert_eq!(
                        one.bands(&row_name(&f.name, v), sweep_m),
                        life.bands(&f.name, life_m),
                        "{} {v}",
                        f.name
                    );
                }
                // Nothing but alpha is drawn: capacity and current are the nominal ones.
                let c = one.bands(&row_name(&f.name, v), "capacity_ah").unwrap();
                assert!(
                    (c.p10 - 80.0).abs() < 0.1 && (c.p90 - 80.0).abs() < 0.1,
                    "{c:?}"
                );
                assert_eq!(
                    one.probability(&format!("cycle_cap:{}", row_name(&f.name, v))),
                    Some(0.0)
                );
            }
        }
        assert_eq!(one.layout.slots.len(), 3 * 3 * 6);
    }

    #[test]
    fn fixed_leg_rows_band_flights_and_count_outcomes() {
        let req = request(MissionSpec::fixed_leg(50.0));
        let speeds = [100.0, 140.0];
        let d = Draws::new(20, 3);
        let stats = sweep(&req, &speeds, &d, &Silent).unwrap();
        assert_eq!(stats.layout.study, "sweep-leg");
        let nominal =
            match crate::sweep::sweep_mission(&req.spec, &req.mission, &speeds, &[], &req.options)
                .unwrap()
            {
                crate::sweep::SweepTable::FixedLeg(rows) => rows,
                _ => unreachable!(),
            };
        for r in &nominal {
            let name = row_name(&r.scenario, r.speed_kmh);
            let b = stats.bands(&name, "flights").unwrap();
            assert!(b.p10 <= b.p50 && b.p50 <= b.p90, "{b:?}");
            // σ = 0.1 on alpha: the nominal count sits within a factor 1.5 of the median.
            let n = r.flights as f64;
            assert!(b.p50 > n / 1.5 && b.p50 < n * 1.5, "{name}: {b:?} vs {n}");
            let ends: f64 = ["cycle_cap", "dod_limit", "infeasible"]
                .iter()
                .map(|k| stats.probability(&format!("{k}:{name}")).unwrap())
                .sum();
            assert!((0.0..=1.0).contains(&ends));
        }
    }

    #[test]
    fn bad_sweeps_are_refused() {
        let req = request(MissionSpec::full_discharge());
        let d = Draws::new(2, 1);
        let many: Vec<f64> = (0..400).map(|i| 50.0 + 0.25 * f64::from(i)).collect();
        let e = sweep(&req, &many, &d, &Silent).unwrap_err().to_string();
        assert!(
            e.contains("= 1200 rows: a banded sweep accepts at most 1000"),
            "{e}"
        );
        assert!(sweep(&req, &[], &d, &Silent).is_err());
        let e = sweep(&req, &[100.0], &Draws::new(0, 1), &Silent)
            .unwrap_err()
            .to_string();
        assert!(e.contains("expected 1 to 10000000"), "{e}");
        let plain = Request::default().resolve().unwrap();
        assert!(sweep(&plain, &[100.0], &d, &Silent).is_err());
    }
}
