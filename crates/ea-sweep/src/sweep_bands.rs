//! Monte Carlo bands on a sweep (issue 12): P10/P50/P90 of every number of every row of
//! `eaplan sweep` (fade scenario × speed), on the full-discharge mission or a fixed leg.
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
//! [`row_name`]), scenario-major then speed, the order of [`crate::sweep::sweep_mission`].
//! Metrics: [`FULL_DISCHARGE_METRICS`] or [`LEG_METRICS`] (the numeric fields of
//! [`crate::sweep::SweepRow`] and [`crate::sweep::LegRow`] that a draw can change). Events per
//! row: `cycle_cap:ROW` (the life hit the cycle cap: its totals are lower bounds), and on a
//! fixed leg also `dod_limit:ROW` and `infeasible:ROW` (the first leg needs more than the DOD
//! limit: the draw counts 0 flights and 0 km, as the nominal row does, and no DOD).
//!
//! Limits: at most [`MAX_BAND_ROWS`] rows (each row holds a sketch per metric, a few kB), plus
//! the limits of [`crate::montecarlo`].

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

/// The statistics' row name of `scenario` at `speed_kmh`: `sqrt@100`.
pub fn row_name(scenario: &str, speed_kmh: f64) -> String {
    format!("{scenario}@{speed_kmh}")
}

/// Bands on every row of the sweep of `req` (its mission: full discharge or a fixed leg) over
/// `speeds_kmh`: rows [`row_name`], metrics [`FULL_DISCHARGE_METRICS`] or [`LEG_METRICS`], events
/// as in the module docs.
///
/// # Errors
/// Bad draws or counts, no uncertain parameter, invalid speeds, more than [`MAX_BAND_ROWS`] rows,
/// a segments mission (not banded yet), a draw outside the physical ranges, or
/// [`Error::Interrupted`].
pub fn sweep(
    req: &Resolved,
    speeds_kmh: &[f64],
    draws: &Draws,
    progress: &dyn Progress,
) -> Result<McStats, Error> {
    let sampler: ScenarioSampler = sampler(&req.spec)?;
    crate::study::check_speeds(speeds_kmh)?;
    let leg = match &req.mission {
        MissionSpec::FullDischarge => false,
        MissionSpec::FixedLeg(_) => true,
        MissionSpec::Segments(_) => {
            return Err(Error::invalid(
                "draws",
                "a banded sweep flies the full-discharge or the fixed-leg mission; segment \
                 missions are not banded in a sweep yet",
            ));
        }
    };
    let names: Vec<&str> = req.scenario.fades.iter().map(|f| f.name.as_str()).collect();
    let rows = names.len() * speeds_kmh.len();
    if rows > MAX_BAND_ROWS {
        return Err(Error::invalid(
            "speed",
            format!(
                "{} scenarios × {} speeds = {rows} rows: a banded sweep accepts at most \
                 {MAX_BAND_ROWS} (narrow or coarsen --speed)",
                names.len(),
                speeds_kmh.len()
            ),
        ));
    }
    let metrics: &[&str] = if leg {
        &LEG_METRICS
    } else {
        &FULL_DISCHARGE_METRICS
    };
    let kinds: &[&str] = if leg {
        &["cycle_cap", "dod_limit", "infeasible"]
    } else {
        &["cycle_cap"]
    };
    let mut slots = Vec::with_capacity(rows * metrics.len());
    let mut events = Vec::with_capacity(rows * kinds.len());
    for n in &names {
        for &v in speeds_kmh {
            let row = row_name(n, v);
            slots.extend(metrics.iter().map(|m| (row.clone(), m.to_string())));
            events.extend(kinds.iter().map(|k| format!("{k}:{row}")));
        }
    }
    let layout = Layout {
        study: if leg { "sweep-leg" } else { "sweep" }.into(),
        slots,
        events,
        parameters: sampler.parameters().to_vec(),
    };
    let (nm, nk, nf, nv) = (metrics.len(), kinds.len(), names.len(), speeds_kmh.len());
    let (mission, options) = (&req.mission, req.options);
    fold_draws(layout, draws, progress, |k, v, e| {
        let s = sampler
            .draw(draws.seed, k)
            .validate()
            .map_err(|err| bad_draw(k, draws.seed, err))?;
        let missions = crate::study::missions(&s, mission, speeds_kmh)?;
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
                e[0] = life.stop == ea_model::lifetime::StopReason::CycleCap;
                if leg {
                    e[1] = life.stop == ea_model::lifetime::StopReason::DodLimit;
                    e[2] = life.stop == ea_model::lifetime::StopReason::Infeasible;
                    v[1] = life.cycles as f64;
                    v[2] = life.total_distance_m / 1000.0;
                    if !e[2] {
                        v[3] = life.first_dod;
                        v[4] = life.last_dod;
                    }
                } else {
                    put_full_discharge(v, m, life);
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
        let req = request(MissionSpec::FullDischarge);
        let speeds = [90.0, 100.0, 110.5];
        let d = Draws::new(300, 11);
        let on = |threads: usize, d: Draws| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| sweep(&req, &speeds, &d, &Silent).unwrap())
        };
        let one = on(1, d);
        assert_eq!(on(2, d), one);
        let mut ab = on(2, Draws { count: 100, ..d });
        ab.merge(&on(
            1,
            Draws {
                count: 200,
                first: 100,
                ..d
            },
        ))
        .unwrap();
        assert_eq!(ab, one);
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
        let req = request(MissionSpec::FullDischarge);
        let d = Draws::new(2, 1);
        let many: Vec<f64> = (0..400).map(|i| 50.0 + 0.25 * f64::from(i)).collect();
        let e = sweep(&req, &many, &d, &Silent).unwrap_err().to_string();
        assert!(
            e.contains("1200 rows: a banded sweep accepts at most 1000"),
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
