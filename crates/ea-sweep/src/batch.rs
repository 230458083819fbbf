//! Batches of independent lifetimes, one per *draw*: each draw brings its own fade law and
//! coefficients, pack capacity and cruise speed (a Monte Carlo over parameter uncertainty, a
//! fleet of differently aged packs…). Draws run on rayon's pool and come back in input order,
//! so a batch split into chunks and gathered again gives the same rows as one call.
//!
//! The aircraft and the rest of the battery come from a base [`ScenarioSpec`]; its own fade
//! scenarios are replaced by the draw's.

use ea_model::lifetime::LifetimeOptions;
use ea_model::params::{FadeSpec, ScenarioSpec};
use rayon::prelude::*;

use crate::Error;
use crate::sweep::{SweepRow, full_discharge_lifetime, row};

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
    let rows: Vec<Result<SweepRow, Error>> = draws
        .par_iter()
        .enumerate()
        .map(|(i, d)| {
            let wrap = |e: Error| Error::Invalid {
                field: format!("draw[{}]", first_draw + i as u64),
                message: e.to_string(),
            };
            let mut spec = ScenarioSpec {
                aircraft: base.aircraft.clone(),
                battery: base.battery.clone(),
                fade: vec![d.fade.clone()],
            };
            if let Some(c) = d.capacity_ah {
                spec.set_capacity_ah(c);
            }
            let scenario = spec.validate().map_err(|e| wrap(e.into()))?;
            let fade = &scenario.fades[0];
            let (m, s) =
                full_discharge_lifetime(&scenario, fade, d.speed_kmh, options).map_err(wrap)?;
            Ok(row(&scenario, fade, d.speed_kmh, &m, &s))
        })
        .collect();
    // Collected in full, so that the error reported is the first in input order whatever the
    // thread count.
    rows.into_iter().collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::sweep;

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
            e.starts_with("invalid draw[2]: invalid speed: NaN km/h"),
            "{e}"
        );
    }
}
