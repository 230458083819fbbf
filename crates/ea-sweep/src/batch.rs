//! Batches of independent lifetimes, one per *draw*: each draw brings its own fade law and
//! coefficients, pack capacity and cruise speed (a Monte Carlo over parameter uncertainty, a
//! fleet of differently aged packs…). Draws run on rayon's pool and come back in input order,
//! so a batch split into chunks and gathered again gives the same rows as one call.
//!
//! The aircraft and the rest of the battery come from a base [`ScenarioSpec`]; its own fade
//! scenarios are replaced by the draw's.
//!
//! Two missions: the paper's full discharge ([`full_discharge_batch`], rows of `eaplan sweep`)
//! and the UAM fixed leg ([`fixed_leg_batch`]: each draw also has its own leg and DOD limit; a
//! draw whose first flight cannot fly its leg is reported `infeasible`, not an error).

use ea_model::lifetime::LifetimeOptions;
use ea_model::mission::MissionSpec;
use ea_model::params::{FadeSpec, Scenario, ScenarioSpec};
use ea_model::units::kmh_to_ms;
use rayon::prelude::*;

use crate::Error;
pub use crate::sweep::LegRow;
use crate::sweep::{SweepRow, full_discharge_lifetime, leg_row, row};
use crate::uam::UamMission;

/// One draw of a full-discharge batch.
#[derive(Debug, Clone, PartialEq)]
pub struct Draw {
    /// The fade scenario of this draw (its name names the result row).
    pub fade: FadeSpec,
    /// Beginning-of-life capacity, Ah (`None`: the base spec's). A 1C current derived from the
    /// capacity follows it, as with [`ScenarioSpec::set_capacity_ah`].
    pub capacity_ah: Option<f64>,
    /// Cruise speed, km/h.
    pub speed_kmh: f64,
}

/// Flies every draw to end of life at full discharge, in parallel; rows in draw order.
///
/// `first_draw` is the number of `draws[0]` in the whole batch when `draws` is one chunk of it
/// (0 otherwise): errors name draws by that number.
///
/// # Errors
/// The first draw (in input order) whose fade, capacity or speed is not physical, as
/// [`Error::Invalid`] with field `draw[first_draw + i]` and the model's message.
pub fn full_discharge_batch(
    base: &ScenarioSpec,
    draws: &[Draw],
    first_draw: u64,
    options: &LifetimeOptions,
) -> Result<Vec<SweepRow>, Error> {
    per_draw(draws, first_draw, |d| {
        let scenario = draw_scenario(base, &d.fade, d.capacity_ah)?;
        let fade = &scenario.fades[0];
        let (m, s) = full_discharge_lifetime(&scenario, fade, d.speed_kmh, options)?;
        Ok(row(&scenario, &fade.name, d.speed_kmh, &m, &s))
    })
}

/// Runs `f` on every draw in parallel, rows in draw order. An error names its draw as
/// `draw[first_draw + i]`; all draws are collected before the first error (in input order) is
/// returned, so which error is reported does not depend on the thread count.
fn per_draw<D: Sync, R: Send>(
    draws: &[D],
    first_draw: u64,
    f: impl Fn(&D) -> Result<R, Error> + Sync,
) -> Result<Vec<R>, Error> {
    let rows: Vec<Result<R, Error>> = draws
        .par_iter()
        .enumerate()
        .map(|(i, d)| {
            f(d).map_err(|e| Error::Invalid {
                field: format!("draw[{}]", first_draw + i as u64),
                message: e.to_string(),
            })
        })
        .collect();
    rows.into_iter().collect()
}

fn draw_scenario(
    base: &ScenarioSpec,
    fade: &FadeSpec,
    capacity_ah: Option<f64>,
) -> Result<Scenario, Error> {
    let mut spec = ScenarioSpec {
        fade: vec![fade.clone()],
        ..base.clone()
    };
    if let Some(c) = capacity_ah {
        spec.set_capacity_ah(c)?;
    }
    Ok(spec.validate()?)
}

/// One draw of a fixed-leg (UAM) batch.
#[derive(Debug, Clone, PartialEq)]
pub struct LegDraw {
    /// Fade, capacity and cruise speed, as in a full-discharge draw.
    pub draw: Draw,
    /// The leg, its DOD limit and the stress reference of this draw.
    pub mission: UamMission,
}

/// Flies every fixed-leg draw to the end of its life, in parallel; rows in draw order.
/// `first_draw` numbers the draws in errors, as in [`full_discharge_batch`].
///
/// # Errors
/// The first draw whose fade, capacity, speed, leg or DOD limit is not valid, as
/// [`Error::Invalid`] with field `draw[first_draw + i]`.
pub fn fixed_leg_batch(
    base: &ScenarioSpec,
    draws: &[LegDraw],
    first_draw: u64,
    options: &LifetimeOptions,
) -> Result<Vec<LegRow>, Error> {
    per_draw(draws, first_draw, |d| {
        let scenario = draw_scenario(base, &d.draw.fade, d.draw.capacity_ah)?;
        let mission = MissionSpec::FixedLeg(d.mission);
        mission.validate()?;
        let speed = crate::study::check_speed("speed", d.draw.speed_kmh)?;
        let leg = mission.build(&scenario, kmh_to_ms(speed))?;
        let fade = &scenario.fades[0];
        let s = crate::study::life(&scenario, fade, &leg, options, None)?;
        Ok(leg_row(&scenario, &fade.name, speed, &d.mission, &leg, &s))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::sweep;
    use crate::uam::uam_history;

    fn draws() -> Vec<Draw> {
        let fades = ScenarioSpec::default().fade;
        (0..12)
            .map(|i| Draw {
                fade: fades[i % 3].clone(),
                capacity_ah: if i % 2 == 0 { None } else { Some(69.3) },
                speed_kmh: 70.0 + 5.0 * i as f64,
            })
            .collect()
    }

    #[test]
    fn batch_equals_the_sweep_of_each_draw() {
        let base = ScenarioSpec::default();
        let opts = LifetimeOptions::default();
        let rows = full_discharge_batch(&base, &draws(), 0, &opts).unwrap();
        assert_eq!(rows.len(), 12);
        for (d, r) in draws().iter().zip(&rows) {
            let mut spec = base.clone();
            spec.select_fades(std::slice::from_ref(&d.fade.name))
                .unwrap();
            let caps: Vec<f64> = d.capacity_ah.into_iter().collect();
            let want = sweep(&spec, &[d.speed_kmh], &caps, &opts).unwrap();
            assert_eq!(&want[0], r);
        }
    }

    #[test]
    fn chunks_give_the_same_rows() {
        let base = ScenarioSpec::default();
        let opts = LifetimeOptions::default();
        let all = full_discharge_batch(&base, &draws(), 0, &opts).unwrap();
        let chunked: Vec<SweepRow> = draws()
            .chunks(5)
            .enumerate()
            .flat_map(|(k, c)| full_discharge_batch(&base, c, 5 * k as u64, &opts).unwrap())
            .collect();
        assert_eq!(all, chunked);
    }

    #[test]
    fn bad_draw_is_named() {
        let mut d = draws();
        d[4].fade.alpha = -1.0;
        let e = full_discharge_batch(&ScenarioSpec::default(), &d, 0, &Default::default())
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "invalid draw[4]: invalid fade[sqrt].alpha = -1 1/√cycle: expected a finite number >= 0"
        );
        let mut d = draws();
        d[2].speed_kmh = f64::NAN;
        let e = full_discharge_batch(&ScenarioSpec::default(), &d, 0, &Default::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("invalid draw[2]: invalid speed = NaN km/h"),
            "{e}"
        );
    }

    #[test]
    fn fixed_leg_rows_equal_the_uam_history_of_each_draw() {
        let base = ScenarioSpec::default();
        let opts = LifetimeOptions::default();
        let legs: Vec<LegDraw> = draws()
            .into_iter()
            .enumerate()
            .map(|(i, d)| LegDraw {
                draw: Draw {
                    speed_kmh: 100.0 + 5.0 * i as f64,
                    ..d
                },
                mission: UamMission {
                    leg_km: 20.0 + 5.0 * i as f64,
                    ..UamMission::default()
                },
            })
            .collect();
        let rows = fixed_leg_batch(&base, &legs, 0, &opts).unwrap();
        assert!(rows.iter().any(|r| r.end_reason == "infeasible"));
        assert!(rows.iter().any(|r| r.end_reason == "eol"));
        for (d, r) in legs.iter().zip(&rows) {
            let mut spec = base.clone();
            spec.select_fades(std::slice::from_ref(&d.draw.fade.name))
                .unwrap();
            if let Some(c) = d.draw.capacity_ah {
                spec.set_capacity_ah(c).unwrap();
            }
            let h = uam_history(
                &spec.validate().unwrap(),
                &d.mission,
                d.draw.speed_kmh,
                &opts,
            )
            .unwrap();
            let o = &h.scenarios[0].outcome;
            assert_eq!(
                (o.flights, o.distance_km, o.end_reason.as_str()),
                (r.flights, r.distance_km, r.end_reason)
            );
            assert_eq!((o.first_dod, o.last_dod), (r.first_dod, r.last_dod));
        }
        let mut bad = legs.clone();
        bad[3].mission.dod_max = 1.5;
        let e = fixed_leg_batch(&base, &bad, 10, &opts)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("invalid draw[13]: invalid dod_max = 1.5"),
            "{e}"
        );
    }
}
