//! The options of one fleet call as a value: what a front end's keywords (the Python wheel's
//! `fleet_simulate`, `fleet_update` and `fleet_optimize`, or any serde map with the same keys)
//! ask, deserialised into [`FleetSimulateOptions`], [`FleetUpdateOptions`] and
//! [`FleetOptimizeOptions`]; the last turned by [`FleetOptimizeOptions::call`] into the one
//! search it names ([`FleetOptimizeCall`]), with every default and "applies only with" rule of
//! the arguments stated once, in the library's one-line wordings. [`crate::answer`] runs them.
//!
//! The value types are [`ea_sweep::options`]'s (a range `(min, max[, step])` is the map
//! `{"range": [...]}`); a charge axis may also be the CLI's text `MIN..MAX[:STEP]`.

use ea_sweep::montecarlo::Draws;
use ea_sweep::options::{Names, Number, Range, StudyOptions, Whole, any_visitor};
use serde::Deserialize;
use serde::de::value::{MapAccessDeserializer, SeqAccessDeserializer};
use serde::de::{self, MapAccess, SeqAccess};

use crate::charge_rates::{ChargeRateOptions, parse_range};
use crate::montecarlo::MAX_SPARES;
use crate::{Error, OptimizeOptions, Policy};

/// Draws of a spares search when none are given (the CLI's `--draws` default).
pub const SPARES_DRAWS: u64 = 1000;
/// The confidence of a service-level spares search when none is given (`--confidence`).
pub const SERVICE_CONFIDENCE: f64 = 0.9;

/// A charge axis as given: the CLI's text `MIN..MAX[:STEP]`, or a range.
#[derive(Debug, Clone, PartialEq)]
pub enum AxisArg {
    /// `MIN..MAX[:STEP]`.
    Text(String),
    /// `(min, max[, step])`.
    Range(Range),
}

any_visitor!(
    AxisArg,
    "a range string \"MIN..MAX[:STEP]\" or a tuple (min, max[, step])",
    {
        fn visit_str<E: de::Error>(self, v: &str) -> Result<AxisArg, E> {
            Ok(AxisArg::Text(v.to_string()))
        }
        fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<AxisArg, A::Error> {
            Range::deserialize(MapAccessDeserializer::new(map)).map(AxisArg::Range)
        }
    }
);

impl AxisArg {
    /// `(min, max, step)` of `field` in `unit`, `step` defaulted.
    fn grid(&self, field: &str, unit: &str, step: f64) -> Result<(f64, f64, f64), Error> {
        match self {
            AxisArg::Text(s) => parse_range(field, s, unit, step),
            AxisArg::Range(r) => Ok(r.grid(field, unit, step)?),
        }
    }
}

/// Initial spares tried as given: `(min, max[, step])` whole packs, a tuple or a sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct SparesArg(pub Vec<Number>);

any_visitor!(SparesArg, "a tuple (min, max[, step]) of whole packs", {
    fn visit_seq<A: SeqAccess<'de>>(self, s: A) -> Result<SparesArg, A::Error> {
        Vec::deserialize(SeqAccessDeserializer::new(s)).map(SparesArg)
    }
    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<SparesArg, A::Error> {
        let r = Range::deserialize(MapAccessDeserializer::new(map))?;
        Ok(SparesArg(r.0))
    }
});

impl SparesArg {
    /// `(min, max, step)` packs (step 1 when left out).
    fn grid(&self) -> Result<(u32, u32, u32), Error> {
        let bad = |m: String| Error::Invalid {
            field: "spares".into(),
            message: m,
        };
        let n = |x: &Number| -> Result<u32, Error> {
            let v = x.0;
            if v.fract() == 0.0 && (0.0..=f64::from(MAX_SPARES)).contains(&v) {
                Ok(v as u32)
            } else {
                Err(Error::Invalid {
                    field: format!("spares = {v}"),
                    message: format!("expected 0 to {MAX_SPARES} packs"),
                })
            }
        };
        match &self.0[..] {
            [a, b] => Ok((n(a)?, n(b)?, 1)),
            [a, b, c] => Ok((n(a)?, n(b)?, n(c)?)),
            v => Err(bad(format!(
                "{} values: expected (min, max) or (min, max, step) packs",
                v.len()
            ))),
        }
    }
}

/// The options of one `fleet optimize` call; `None` when not given.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FleetOptimizeOptions {
    /// The cruise speeds searched per route, km/h (default [`OptimizeOptions::default`]'s).
    pub speed_kmh: Option<Range>,
    /// Candidate batteries (`[[fade]]` names) per group (default all).
    pub batteries: Option<Names>,
    /// Procurement policies searched (default: the file's).
    pub policy: Option<Names>,
    /// Initial spares searched, packs (default: the file's).
    pub spares: Option<SparesArg>,
    /// The smallest spares with P(no flight lost) at least this, a probability.
    pub spares_for: Option<Number>,
    /// The smallest spares flying at least this fraction of the scheduled flights.
    pub service: Option<Number>,
    /// The fraction of draws on which [`Self::service`] must hold (default
    /// [`SERVICE_CONFIDENCE`]).
    pub confidence: Option<Number>,
    /// Monte Carlo draws (a spares search: default [`SPARES_DRAWS`]; a charge table).
    pub draws: Option<Whole>,
    /// Seed of the draws.
    pub seed: Option<Whole>,
    /// CC charge rates tabulated, C (instead of the speed search).
    pub charge_rate: Option<AxisArg>,
    /// CV voltages tabulated with [`Self::charge_rate`], V per cell.
    pub cv: Option<AxisArg>,
}

/// The one search a `fleet optimize` call asks.
#[derive(Debug, Clone, PartialEq)]
pub enum FleetOptimizeCall {
    /// The fleet at every charge ([`crate::charge_rates::charge_rates`]).
    ChargeRates(ChargeRateOptions),
    /// The smallest spares per policy ([`crate::montecarlo::spares_by_policy`]).
    SparesByPolicy {
        /// The policies compared.
        policies: Vec<Policy>,
        /// The probability target (P(no flight lost), or the confidence of `service`).
        target: f64,
        /// The service level, a fraction of scheduled flights.
        service: Option<f64>,
        /// The draws.
        draws: Draws,
    },
    /// The smallest spares with P(no flight lost) ≥ `target` ([`crate::montecarlo::spares_for`]).
    SparesFor {
        /// The probability.
        target: f64,
        /// The draws.
        draws: Draws,
    },
    /// The smallest spares flying `service` on `confidence` of the draws
    /// ([`crate::montecarlo::spares_for_service`]).
    SparesForService {
        /// The fraction of scheduled flights.
        service: f64,
        /// The fraction of draws.
        confidence: f64,
        /// The draws.
        draws: Draws,
    },
    /// The speeds, batteries (and policies, spares) of least cost per km ([`crate::optimize()`]).
    Optimize(OptimizeOptions),
}

/// A refusal in the words of `message` (no field prefix: the message names the arguments).
fn refuse(field: &str, message: &str) -> Error {
    Error::Invalid {
        field: field.into(),
        message: message.into(),
    }
}

/// The draws of `draws` and `seed` (`None` without draws), checked by
/// [`StudyOptions::draws`] in its words.
fn draws_of(draws: Option<Whole>, seed: Option<Whole>) -> Result<Option<Draws>, Error> {
    let o = StudyOptions {
        draws,
        seed,
        ..StudyOptions::default()
    };
    Ok(o.draws()?)
}

/// The options of one `fleet simulate` call (`eaplan fleet simulate --draws N --seed S`).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FleetSimulateOptions {
    /// Monte Carlo draws of the fleet's uncertainty (the bands instead of the one fleet).
    pub draws: Option<Whole>,
    /// Seed of the draws.
    pub seed: Option<Whole>,
}

impl FleetSimulateOptions {
    /// The draws asked, checked (`None`: the one nominal fleet).
    ///
    /// # Errors
    /// A bad draw count or seed, named.
    pub fn draws(&self) -> Result<Option<Draws>, Error> {
        draws_of(self.draws, self.seed)
    }
}

/// The options of one `fleet update` call (`--draws`, `--seed`, `--today-day`, `--today`,
/// `--noise-soh`); the fleet and its checks file are the call's arguments.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FleetUpdateOptions {
    /// Monte Carlo draws of the replan, each learned pack's factor drawn from its posterior
    /// (`--draws`; without: the one replan).
    pub draws: Option<Whole>,
    /// Seed of the draws (`--seed`).
    pub seed: Option<Whole>,
    /// Today, a fleet day, 1 = the fleet's first (`--today-day`; default: the day of the
    /// latest check); its range is [`crate::update::update`]'s to check.
    pub today_day: Option<Whole>,
    /// Today as a date `YYYY-MM-DD` (`--today`; needs `[fleet] start_date`).
    pub today: Option<String>,
    /// Noise of a capacity check, SOH (`--noise-soh`; default
    /// [`crate::update::DEFAULT_NOISE_SOH`]; in (0, 0.2]).
    pub noise_soh: Option<Number>,
}

impl FleetUpdateOptions {
    /// The draws asked, checked (`None`: the one replan).
    ///
    /// # Errors
    /// A bad draw count or seed, named.
    pub fn draws(&self) -> Result<Option<Draws>, Error> {
        draws_of(self.draws, self.seed)
    }

    /// The library's [`crate::update::UpdateOptions`]: the defaults filled, a day that is
    /// not a whole number refused (its range, and the noise's, are [`crate::update::update`]'s
    /// to check).
    ///
    /// # Errors
    /// A `today_day` that is not a whole day, named.
    pub fn update_options(&self) -> Result<crate::update::UpdateOptions, Error> {
        let today_day = self
            .today_day
            .map(|d| {
                d.within(0, u64::from(u32::MAX))
                    .and_then(|v| u32::try_from(v).ok())
                    .ok_or_else(|| Error::Invalid {
                        field: "today".into(),
                        message: format!("day {d}: expected a whole fleet day, 1 or more"),
                    })
            })
            .transpose()?;
        Ok(crate::update::UpdateOptions {
            noise_soh: self
                .noise_soh
                .map_or(crate::update::DEFAULT_NOISE_SOH, |n| n.0),
            today_day,
            today_date: self.today.clone(),
        })
    }
}

impl FleetOptimizeOptions {
    /// The draws of [`Self::draws`] and [`Self::seed`], `count` when no draws are given.
    fn draws_or(&self, count: Option<u64>) -> Result<Option<Draws>, Error> {
        draws_of(
            self.draws.or(count.map(|c| Whole::Int(c.into()))),
            self.seed,
        )
    }

    /// The search this call asks, its arguments checked.
    ///
    /// # Errors
    /// Arguments that do not go together, or a bad value, named.
    pub fn call(&self) -> Result<FleetOptimizeCall, Error> {
        let policies = || -> Result<Vec<Policy>, Error> {
            let names = self.policy.as_ref().map_or(&[][..], |n| &n.0[..]);
            names.iter().map(|n| Policy::from_name(n)).collect()
        };
        let speed_search = [
            self.speed_kmh.is_some(),
            self.batteries.is_some(),
            self.spares.is_some(),
        ];
        if let Some(c) = &self.charge_rate {
            if speed_search.contains(&true)
                || self.policy.is_some()
                || self.spares_for.is_some()
                || self.service.is_some()
            {
                return Err(refuse(
                    "charge_rate",
                    "it tabulates the fleet as it flies, one route's charge at a time: drop \
                     speed_kmh, batteries, policy, spares, spares_for and service",
                ));
            }
            return Ok(FleetOptimizeCall::ChargeRates(ChargeRateOptions {
                c_rate: c.grid("charge_rate", "C", 0.25)?,
                cv_voltage_v: self
                    .cv
                    .as_ref()
                    .map(|v| v.grid("cv", "V", 0.05))
                    .transpose()?,
                draws: self.draws_or(None)?,
            }));
        }
        if self.cv.is_some() {
            return Err(refuse("cv", "cv applies only with charge_rate"));
        }
        if self.service.is_some() && self.spares_for.is_some() {
            return Err(refuse(
                "service",
                "give spares_for (P(no flight lost)) or service (fraction of scheduled flights \
                 flown), not both",
            ));
        }
        if self.confidence.is_some() && self.service.is_none() {
            return Err(refuse("confidence", "confidence applies only with service"));
        }
        if let Some(Number(target)) = self.spares_for.or(self.service) {
            if speed_search.contains(&true) {
                return Err(refuse(
                    "spares_for",
                    "it searches the spares count of the fleet as it flies: drop speed_kmh, \
                     batteries and spares",
                ));
            }
            let draws = self.draws_or(Some(SPARES_DRAWS))?.expect("a default count");
            let confidence = self.confidence.map_or(SERVICE_CONFIDENCE, |n| n.0);
            let service = self.service.map(|n| n.0);
            return Ok(match (self.policy.is_some(), service) {
                (true, Some(s)) => FleetOptimizeCall::SparesByPolicy {
                    policies: policies()?,
                    target: confidence,
                    service: Some(s),
                    draws,
                },
                (true, None) => FleetOptimizeCall::SparesByPolicy {
                    policies: policies()?,
                    target,
                    service: None,
                    draws,
                },
                (false, Some(service)) => FleetOptimizeCall::SparesForService {
                    service,
                    confidence,
                    draws,
                },
                (false, None) => FleetOptimizeCall::SparesFor { target, draws },
            });
        }
        if self.draws.is_some() {
            return Err(refuse(
                "draws",
                "draws applies to fleet_optimize only with spares_for (the speed and battery \
                 search is deterministic)",
            ));
        }
        let d = OptimizeOptions::default();
        let (lo, hi, step) = match &self.speed_kmh {
            Some(r) => r.grid("speed_kmh", "km/h", d.speed_step_kmh)?,
            None => (d.speed_min_kmh, d.speed_max_kmh, d.speed_step_kmh),
        };
        Ok(FleetOptimizeCall::Optimize(OptimizeOptions {
            speed_min_kmh: lo,
            speed_max_kmh: hi,
            speed_step_kmh: step,
            batteries: self.batteries.clone().map_or(d.batteries, |n| n.0),
            policies: policies()?,
            spares: self.spares.as_ref().map(SparesArg::grid).transpose()?,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn call(v: &str) -> Result<FleetOptimizeCall, String> {
        let o: FleetOptimizeOptions = toml::from_str(v).map_err(|e| e.to_string())?;
        o.call().map_err(|e| e.to_string())
    }

    #[test]
    fn the_default_is_the_speed_search_of_the_cli() {
        let Ok(FleetOptimizeCall::Optimize(o)) = call("") else {
            panic!("not the speed search")
        };
        assert_eq!(o, OptimizeOptions::default());
        let Ok(FleetOptimizeCall::Optimize(o)) =
            call("speed_kmh = { range = [100, 180, 10] }\nspares = [0, 2]\nbatteries = \"sqrt\"")
        else {
            panic!("not the speed search")
        };
        assert_eq!(
            (o.speed_min_kmh, o.speed_max_kmh, o.speed_step_kmh),
            (100.0, 180.0, 10.0)
        );
        assert_eq!(
            (o.spares, o.batteries),
            (Some((0, 2, 1)), vec!["sqrt".to_string()])
        );
    }

    #[test]
    fn a_spares_search_defaults_its_draws_and_confidence() {
        let Ok(FleetOptimizeCall::SparesForService {
            confidence, draws, ..
        }) = call("service = 0.99\nseed = 4")
        else {
            panic!("not a service search")
        };
        assert_eq!(
            (confidence, draws),
            (SERVICE_CONFIDENCE, Draws::new(SPARES_DRAWS, 4))
        );
        assert!(matches!(
            call("spares_for = 0.9\npolicy = \"on-retirement,forecast\""),
            Ok(FleetOptimizeCall::SparesByPolicy { service: None, .. })
        ));
    }

    #[test]
    fn arguments_that_do_not_go_together_are_refused_in_one_line() {
        let e = call("charge_rate = \"1..3\"\nspeed_kmh = { range = [1, 2] }").unwrap_err();
        assert!(e.starts_with("invalid charge_rate: it tabulates"), "{e}");
        assert!(
            call("cv = \"4..4.2\"")
                .unwrap_err()
                .contains("cv applies only with charge_rate")
        );
        assert!(
            call("service = 0.9\nspares_for = 0.9")
                .unwrap_err()
                .contains("not both")
        );
        assert!(
            call("confidence = 0.9")
                .unwrap_err()
                .contains("only with service")
        );
        assert!(
            call("draws = 10")
                .unwrap_err()
                .contains("only with spares_for")
        );
        assert!(
            call("spares = [0, 1, 2, 3]")
                .unwrap_err()
                .starts_with("invalid spares: 4 values")
        );
        assert_eq!(
            call("spares = [0, 1.5]").unwrap_err(),
            "invalid spares = 1.5: expected 0 to 100000 packs"
        );
        assert!(
            call("charge_rate = \"fast\"")
                .unwrap_err()
                .starts_with("invalid charge_rate")
        );
    }
}
