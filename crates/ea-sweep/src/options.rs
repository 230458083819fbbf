//! The options of one study call as values: what a front end's keywords (the Python wheel's
//! `lifetime`/`sweep`/`optimize` keyword arguments, or any serde map with the same keys) ask,
//! deserialised into [`StudyOptions`] and turned by [`StudyOptions::call`] into the library's
//! [`Request`] + [`Question`] + draws, with every range, default and "applies only to" rule of
//! the arguments stated once, in the library's one-line wordings.
//!
//! The value types keep what was given (a whole number as an integer or the float it was, a
//! speed as one number, a list or a range) so that [`StudyOptions::call`] refuses a bad value
//! naming the argument, the value, the unit and the accepted range; deserialisation itself fails
//! only on a value of the wrong *type* (`invalid type: …, expected …`, a front end's
//! `TypeError`). A range `(min, max[, step])` is the map `{"range": [min, max, step]}` (a front
//! end whose tuples and lists deserialise alike wraps its tuples so).
//!
//! Field names are the keywords', unit-suffixed where they carry a unit (`speed_kmh`,
//! `capacity_ah`, `leg_km`, `draw_window_kmh`).

use std::fmt;
use std::path::PathBuf;

use ea_model::mission::{DodRef, FixedLegSpec, MissionSpec};
use serde::de::value::SeqAccessDeserializer;
use serde::de::{self, MapAccess, SeqAccess};
use serde::{Deserialize, Serialize};

use crate::Error;
use crate::montecarlo::{Draws, MAX_DRAWS, bad_count};
use crate::optimize::Objective;
use crate::request::defaults::{self, Study as DefaultFor};
use crate::request::{Request, ScenarioSource, bad_max_cycles};
use crate::study::{Axis, Question, Speeds, check_speed};

/// Implements `Deserialize` for `$ty` by the visitor methods `$body` on any value,
/// `expecting` the words of the type error (the value types of this module, and of the
/// fleet's options).
#[macro_export]
macro_rules! any_visitor {
    ($ty:ty, $expecting:literal, { $($body:tt)* }) => {
        impl<'de> ::serde::Deserialize<'de> for $ty {
            fn deserialize<D: ::serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                struct V;
                impl<'de> ::serde::de::Visitor<'de> for V {
                    type Value = $ty;
                    fn expecting(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                        f.write_str($expecting)
                    }
                    $($body)*
                }
                d.deserialize_any(V)
            }
        }
    };
}
pub use crate::any_visitor;

/// A number: an integer or a float, not a bool and not text.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Number(pub f64);

any_visitor!(Number, "a number", {
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Number, E> {
        Ok(Number(v))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Number, E> {
        Ok(Number(v as f64))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Number, E> {
        Ok(Number(v as f64))
    }
    fn visit_i128<E: de::Error>(self, v: i128) -> Result<Number, E> {
        Ok(Number(v as f64))
    }
    fn visit_u128<E: de::Error>(self, v: u128) -> Result<Number, E> {
        Ok(Number(v as f64))
    }
});

/// A whole number as given: any integer, or a float (refused by [`StudyOptions::call`] in the
/// argument's words, as an integer outside its range is).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Whole {
    /// An integer.
    Int(i128),
    /// A float.
    Float(f64),
}

any_visitor!(Whole, "an int", {
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Whole, E> {
        Ok(Whole::Float(v))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Whole, E> {
        Ok(Whole::Int(v.into()))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Whole, E> {
        Ok(Whole::Int(v.into()))
    }
    fn visit_i128<E: de::Error>(self, v: i128) -> Result<Whole, E> {
        Ok(Whole::Int(v))
    }
    fn visit_u128<E: de::Error>(self, v: u128) -> Result<Whole, E> {
        Ok(i128::try_from(v).map_or(Whole::Float(v as f64), Whole::Int))
    }
});

impl Whole {
    /// The value within `lo..=hi`, or `None` (a float, or an integer outside).
    pub fn within(self, lo: u64, hi: u64) -> Option<u64> {
        match self {
            Whole::Int(i) => u64::try_from(i).ok().filter(|v| (lo..=hi).contains(v)),
            Whole::Float(_) => None,
        }
    }

    /// The value as a float (for a range message).
    pub fn as_f64(self) -> f64 {
        match self {
            Whole::Int(i) => i as f64,
            Whole::Float(f) => f,
        }
    }
}

impl fmt::Display for Whole {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Whole::Int(i) => write!(f, "{i}"),
            Whole::Float(x) => write!(f, "{x:?}"),
        }
    }
}

/// A bool (`true`/`false`; an integer is not one).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Flag(pub bool);

any_visitor!(Flag, "a bool", {
    fn visit_bool<E: de::Error>(self, v: bool) -> Result<Flag, E> {
        Ok(Flag(v))
    }
});

/// Text.
#[derive(Debug, Clone, PartialEq)]
pub struct Text(pub String);

any_visitor!(Text, "a str", {
    fn visit_str<E: de::Error>(self, v: &str) -> Result<Text, E> {
        Ok(Text(v.to_string()))
    }
});

/// The strings of `texts`.
pub(crate) fn strings(texts: Vec<Text>) -> Vec<String> {
    texts.into_iter().map(|t| t.0).collect()
}

/// A range `(min, max[, step])` as given: the map `{"range": [values…]}`, its length checked by
/// [`StudyOptions::call`].
#[derive(Debug, Clone, PartialEq)]
pub struct Range(pub Vec<Number>);

/// Reads the values of the `{"range": [...]}` map of a range.
pub(crate) fn range_map<'de, T: Deserialize<'de>, A: MapAccess<'de>>(
    mut map: A,
) -> Result<Vec<T>, A::Error> {
    let mut out = None;
    while let Some(k) = map.next_key::<String>()? {
        match k.as_str() {
            "range" => out = Some(map.next_value()?),
            other => return Err(de::Error::unknown_field(other, &["range"])),
        }
    }
    out.ok_or_else(|| de::Error::missing_field("range"))
}

any_visitor!(Range, "a tuple (min, max[, step]) of numbers", {
    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Range, A::Error> {
        range_map(map).map(Range)
    }
});

impl Range {
    /// `(min, max, step)`, `step` defaulted: `field`'s values in `unit`.
    ///
    /// # Errors
    /// Not 2 or 3 values.
    pub fn grid(&self, field: &str, unit: &str, step: f64) -> Result<(f64, f64, f64), Error> {
        match self.0[..] {
            [Number(lo), Number(hi)] => Ok((lo, hi, step)),
            [Number(lo), Number(hi), Number(s)] => Ok((lo, hi, s)),
            _ => Err(Error::invalid(
                field,
                format!(
                    "{} values: expected (min, max) or (min, max, step) in {unit}",
                    self.0.len()
                ),
            )),
        }
    }
}

/// Speeds as given: one, a sequence, or a range.
#[derive(Debug, Clone, PartialEq)]
pub enum SpeedArg {
    /// One speed, km/h.
    One(Number),
    /// The speeds themselves, km/h.
    List(Vec<Number>),
    /// A range `(min, max[, step])`, km/h.
    Range(Range),
}

any_visitor!(
    SpeedArg,
    "a number, a sequence of numbers or a tuple (min, max[, step])",
    {
        fn visit_f64<E: de::Error>(self, v: f64) -> Result<SpeedArg, E> {
            Ok(SpeedArg::One(Number(v)))
        }
        fn visit_i64<E: de::Error>(self, v: i64) -> Result<SpeedArg, E> {
            self.visit_f64(v as f64)
        }
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<SpeedArg, E> {
            self.visit_f64(v as f64)
        }
        fn visit_seq<A: SeqAccess<'de>>(self, s: A) -> Result<SpeedArg, A::Error> {
            Vec::deserialize(SeqAccessDeserializer::new(s)).map(SpeedArg::List)
        }
        fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<SpeedArg, A::Error> {
            range_map(map).map(|v| SpeedArg::Range(Range(v)))
        }
    }
);

/// Capacities as given: one (Ah), or a list (a study's capacity axis).
#[derive(Debug, Clone, PartialEq)]
pub enum Capacity {
    /// One capacity, Ah.
    One(Number),
    /// A capacity axis, Ah.
    List(Vec<Number>),
}

any_visitor!(Capacity, "a number or a sequence of numbers", {
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Capacity, E> {
        Ok(Capacity::One(Number(v)))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Capacity, E> {
        self.visit_f64(v as f64)
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Capacity, E> {
        self.visit_f64(v as f64)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, s: A) -> Result<Capacity, A::Error> {
        Vec::deserialize(SeqAccessDeserializer::new(s)).map(Capacity::List)
    }
});

/// Names: `"all"`, `"linear,sqrt"` (as on the command line) or a sequence of names.
#[derive(Debug, Clone, PartialEq)]
pub struct Names(pub Vec<String>);

any_visitor!(Names, "a str or a sequence of str", {
    fn visit_str<E: de::Error>(self, v: &str) -> Result<Names, E> {
        Ok(Names(v.split(',').map(|p| p.trim().to_string()).collect()))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, s: A) -> Result<Names, A::Error> {
        Vec::deserialize(SeqAccessDeserializer::new(s)).map(|v| Names(strings(v)))
    }
});

/// A mission as given: a name, or a map with the schema of [`MissionSpec`].
#[derive(Debug, Clone, PartialEq)]
pub enum MissionArg {
    /// A name (`"full-discharge"`).
    Name(String),
    /// A [`MissionSpec`] as a TOML value (a NaN reaches the range checks).
    Spec(toml::Value),
}

any_visitor!(MissionArg, "None, a str or a dict", {
    fn visit_str<E: de::Error>(self, v: &str) -> Result<MissionArg, E> {
        Ok(MissionArg::Name(v.to_string()))
    }
    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<MissionArg, A::Error> {
        toml::Value::deserialize(de::value::MapAccessDeserializer::new(map)).map(MissionArg::Spec)
    }
});

/// Where the scenario comes from, as given: a TOML file, or a map with its schema.
#[derive(Debug, Clone, PartialEq)]
pub enum ConfigArg {
    /// A scenario TOML file.
    File(PathBuf),
    /// A value with the scenario file's schema, partial as a file may be.
    Value(toml::Value),
}

any_visitor!(ConfigArg, "a dict, a str or an os.PathLike", {
    fn visit_str<E: de::Error>(self, v: &str) -> Result<ConfigArg, E> {
        Ok(ConfigArg::File(v.into()))
    }
    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<ConfigArg, A::Error> {
        toml::Value::deserialize(de::value::MapAccessDeserializer::new(map)).map(ConfigArg::Value)
    }
});

impl ConfigArg {
    /// The scenario source of this argument.
    pub fn source(self) -> ScenarioSource {
        match self {
            ConfigArg::File(p) => ScenarioSource::File(p),
            ConfigArg::Value(v) => ScenarioSource::Value(v),
        }
    }
}

/// The options of one study call (`lifetime`, `sweep`, `optimize`; also their Monte Carlo
/// chunks and the deprecated fixed-leg aliases): every keyword a call may give, `None` when not
/// given. Which keywords a function takes is its front end's signature.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyOptions {
    /// Speeds, km/h: one (lifetime, a power-scale sweep), a list or a range (sweep, optimize).
    pub speed_kmh: Option<SpeedArg>,
    /// The mission (`None`: the scenario's `[mission]`, else the full discharge).
    pub mission: Option<MissionArg>,
    /// The battery types (`[[fade]]` names) flown, older spelling of [`Self::battery`].
    pub scenario: Option<Names>,
    /// The battery types (`[[fade]]` names) flown (default: all).
    pub battery: Option<Names>,
    /// The pack capacity, Ah, or a capacity axis (sweep, optimize).
    pub capacity_ah: Option<Capacity>,
    /// The scenario (default: the built-in one).
    pub config: Option<ConfigArg>,
    /// The cycle cap of every life (default [`ea_model::lifetime::DEFAULT_MAX_CYCLES`]).
    pub max_cycles: Option<Whole>,
    /// Monte Carlo draws (none: the nominal answer).
    pub draws: Option<Whole>,
    /// Seed of the draws (default 0).
    pub seed: Option<Whole>,
    /// First draw (a chunk of a distributed run; default 0).
    pub first_draw: Option<Whole>,
    /// Fly every segment flight exactly (the CLI's `--exact`).
    pub exact: Option<Flag>,
    /// A sweep over a factor on every segment's power, `(start, end[, step])` (default step 0.1).
    pub power_scale: Option<Range>,
    /// What `optimize` maximises: `endurance`, `range` or `flights`.
    pub objective: Option<Text>,
    /// With draws on a grid optimum: the speeds flown around the nominal optimum, km/h.
    pub draw_window_kmh: Option<Number>,
    /// A fixed leg, km (the deprecated aliases `uam` and `uam_lifetime`).
    pub leg_km: Option<Number>,
    /// The fixed leg's deepest depth of discharge (with `leg_km`).
    pub dod_max: Option<Number>,
    /// The fixed leg's DoD reference, `design` or `first-flight` (with `leg_km`).
    pub dod_ref: Option<Text>,
}

/// A study call: what to fly, what to ask, and the draws if any.
#[derive(Debug, Clone)]
pub struct StudyCall {
    /// What to fly.
    pub request: Request,
    /// What to ask of it.
    pub question: Question,
    /// The Monte Carlo draws (`None`: the nominal answer).
    pub draws: Option<Draws>,
}

/// The speed of `field` when one number is asked.
fn one_speed(field: &str, s: Option<&SpeedArg>) -> Result<Option<f64>, Error> {
    match s {
        None => Ok(None),
        Some(SpeedArg::One(Number(v))) => check_speed(field, *v).map(Some),
        Some(_) => Err(Error::invalid(
            field,
            "this study flies one speed: expected a number in km/h, not a list or a range",
        )),
    }
}

/// Speeds of a sweep or an optimisation (a missing range step: `step`).
fn speeds(s: Option<&SpeedArg>, step: f64) -> Result<Speeds, Error> {
    Ok(match s {
        None => Speeds::Default,
        Some(SpeedArg::Range(r)) => Speeds::Grid(r.grid("speed_kmh", "km/h", step)?),
        Some(SpeedArg::One(n)) => Speeds::List(vec![check_speed("speed_kmh", n.0)?]),
        Some(SpeedArg::List(v)) => Speeds::List(
            v.iter()
                .enumerate()
                .map(|(i, n)| check_speed(&format!("speed_kmh[{i}]"), n.0))
                .collect::<Result<_, _>>()?,
        ),
    })
}

/// A whole number within `0..=u64::MAX` named `field` (seed, first draw).
fn any_u64(field: &str, w: Option<Whole>) -> Result<u64, Error> {
    w.map_or(Ok(0), |w| {
        w.within(0, u64::MAX).ok_or_else(|| {
            Error::invalid(
                format!("{field} = {w}"),
                format!("expected a whole number from 0 to {}", u64::MAX),
            )
        })
    })
}

/// `objective=`: `"endurance"`, `"range"` or `"flights"`.
pub fn objective(name: &str) -> Result<Objective, Error> {
    match name {
        "endurance" => Ok(Objective::Endurance),
        "range" => Ok(Objective::Range),
        "flights" => Ok(Objective::Flights),
        other => Err(Error::invalid(
            format!("objective \"{}\"", crate::words::shorten(other)),
            "expected one of endurance, range, flights",
        )),
    }
}

impl StudyOptions {
    /// The draws asked (`None` without `draws`), checked.
    ///
    /// # Errors
    /// A count outside `1..=`[`MAX_DRAWS`], a seed or first draw outside `0..=u64::MAX`, or a
    /// range of draws that overflows.
    pub fn draws(&self) -> Result<Option<Draws>, Error> {
        let Some(n) = self.draws else {
            return Ok(None);
        };
        let count = n.within(1, MAX_DRAWS).ok_or_else(|| bad_count(n))?;
        let d = Draws {
            count,
            seed: any_u64("seed", self.seed)?,
            first: any_u64("first_draw", self.first_draw)?,
        };
        d.validate()?;
        Ok(Some(d))
    }

    /// The request: scenario source, battery types, capacity, cycle cap, mission (a `leg_km`
    /// makes it that fixed leg), exact flights; and the capacity axis, if a list was given.
    ///
    /// # Errors
    /// A bad value, named (see the module docs).
    pub fn request(&self) -> Result<(Request, Vec<f64>), Error> {
        let scenarios = match (&self.battery, &self.scenario) {
            (Some(_), Some(_)) => {
                return Err(Error::invalid(
                    "battery",
                    "give battery= or scenario= (its older spelling), not both: both name the \
                     battery types ([[fade]] names) to fly",
                ));
            }
            (Some(n), None) | (None, Some(n)) => n.0.clone(),
            (None, None) => Request::default().scenarios,
        };
        let (capacity_ah, caps) = match &self.capacity_ah {
            None => (None, Vec::new()),
            Some(Capacity::One(n)) => (Some(n.0), Vec::new()),
            Some(Capacity::List(v)) if v.is_empty() => {
                return Err(Error::invalid(
                    "capacity_ah",
                    "at least one capacity is required",
                ));
            }
            Some(Capacity::List(v)) => (None, v.iter().map(|n| n.0).collect()),
        };
        let max_cycles = match self.max_cycles {
            None => ea_model::lifetime::DEFAULT_MAX_CYCLES,
            Some(w) => w
                .within(0, u64::MAX)
                .ok_or_else(|| bad_max_cycles(w.as_f64()))?,
        };
        let mission = match &self.mission {
            None => None,
            Some(MissionArg::Name(s)) if s == "full-discharge" => {
                Some(MissionSpec::full_discharge())
            }
            Some(MissionArg::Name(s)) => {
                return Err(Error::invalid(
                    format!("mission \"{}\"", crate::words::shorten(s)),
                    "expected None, \"full-discharge\", or a dict such as {\"kind\": \
                     \"fixed-leg\", \"leg_km\": 50}",
                ));
            }
            Some(MissionArg::Spec(v)) => {
                Some(crate::config::from_toml_value(v.clone(), "mission")?)
            }
        };
        let mut r = Request {
            source: self
                .config
                .clone()
                .map_or(ScenarioSource::Defaults, ConfigArg::source),
            scenarios,
            capacity_ah,
            pack: None,
            max_cycles,
            mission_from_file: mission.is_none(),
            mission: mission.unwrap_or(MissionSpec::full_discharge()),
            exact_flights: self.exact.unwrap_or_default().0,
        };
        if let Some(Number(leg_km)) = self.leg_km {
            let d = FixedLegSpec::default();
            r.mission = MissionSpec::FixedLeg(FixedLegSpec {
                leg_km,
                dod_max: self.dod_max.map_or(d.dod_max, |n| n.0),
                dod_ref: match &self.dod_ref {
                    Some(Text(s)) => s.parse::<DodRef>()?,
                    None => d.dod_ref,
                },
                charge: None,
            });
            r.mission_from_file = false;
        }
        Ok((r, caps))
    }

    /// The question `command` (`lifetime`, `sweep` or `optimize`) asks with these options of
    /// `request` (its capacity axis `capacities_ah`).
    ///
    /// # Errors
    /// An unknown command, or a bad value, named.
    pub fn question(
        &self,
        command: &str,
        request: &Request,
        capacities_ah: Vec<f64>,
    ) -> Result<Question, Error> {
        let step = |s| defaults::speeds(s, request.mission.kind()).2;
        let speed = self.speed_kmh.as_ref();
        Ok(match command {
            "lifetime" => {
                if !capacities_ah.is_empty() {
                    return Err(Error::invalid(
                        "capacity_ah",
                        "a list of capacities applies only to sweep and optimize: a life flies \
                         one capacity",
                    ));
                }
                Question::Lifetime {
                    speed_kmh: one_speed("speed_kmh", speed)?,
                }
            }
            "sweep" => Question::Sweep {
                axis: match &self.power_scale {
                    Some(p) => Axis::PowerScale {
                        scales: p.grid("power_scale", "factors", 0.1)?,
                        speed_kmh: one_speed("speed_kmh", speed)?,
                    },
                    None => Axis::Speed(speeds(speed, step(DefaultFor::Sweep))?),
                },
                capacities_ah,
            },
            "optimize" => Question::Optimize {
                objective: self
                    .objective
                    .as_ref()
                    .map(|t| objective(&t.0))
                    .transpose()?,
                speeds: speeds(speed, step(DefaultFor::Optimize))?,
                capacities_ah,
                draw_window_kmh: self.draw_window_kmh.map(|n| n.0),
            },
            other => {
                return Err(Error::invalid(
                    format!("study \"{}\"", crate::words::shorten(other)),
                    "expected lifetime, sweep, optimize or fleet",
                ));
            }
        })
    }

    /// The call `command` makes with these options: its request, question and draws.
    ///
    /// # Errors
    /// As [`Self::request`], [`Self::question`] and [`Self::draws`].
    pub fn call(&self, command: &str) -> Result<StudyCall, Error> {
        let (request, caps) = self.request()?;
        let draws = self.draws()?;
        let question = self.question(command, &request, caps)?;
        Ok(StudyCall {
            request,
            question,
            draws,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opts(v: serde_json::Value) -> Result<StudyOptions, String> {
        serde_json::from_value(v).map_err(|e| e.to_string())
    }

    #[test]
    fn wrong_types_are_type_errors_naming_what_is_accepted() {
        let e = opts(serde_json::json!({"speed_kmh": "fast"})).unwrap_err();
        assert!(
            e.starts_with("invalid type: string \"fast\", expected a number, a sequence"),
            "{e}"
        );
        let e = opts(serde_json::json!({"exact": 1})).unwrap_err();
        assert!(e.contains("expected a bool"), "{e}");
        let e = opts(serde_json::json!({"max_cycles": true})).unwrap_err();
        assert!(e.contains("expected an int"), "{e}");
        let e = opts(serde_json::json!({"speed": 100})).unwrap_err();
        assert!(e.starts_with("unknown field `speed`"), "{e}");
        let e = opts(serde_json::json!({"power_scale": [1, 2]})).unwrap_err();
        assert!(e.contains("expected a tuple (min, max[, step])"), "{e}");
    }

    #[test]
    fn values_are_refused_in_the_library_words() {
        let call = |v| opts(v).unwrap().call("sweep").unwrap_err().to_string();
        assert_eq!(
            call(serde_json::json!({"speed_kmh": [100, 6000]})),
            "invalid speed_kmh[1] = 6000 km/h: expected a finite number from 0.1 to 5000"
        );
        assert_eq!(
            call(serde_json::json!({"speed_kmh": {"range": [50, 150, 1, 2]}})),
            "invalid speed_kmh: 4 values: expected (min, max) or (min, max, step) in km/h"
        );
        assert_eq!(
            call(serde_json::json!({"max_cycles": -3})),
            "invalid max_cycles = -3 cycles: expected a finite number > 0"
        );
        assert_eq!(
            call(serde_json::json!({"draws": 0})),
            "invalid draws = 0: expected 1 to 10000000 Monte Carlo draws (a whole number)"
        );
        assert_eq!(
            call(serde_json::json!({"draws": 5, "seed": -1})),
            "invalid seed = -1: expected a whole number from 0 to 18446744073709551615"
        );
        assert_eq!(
            call(serde_json::json!({"capacity_ah": []})),
            "invalid capacity_ah: at least one capacity is required"
        );
        assert!(
            call(serde_json::json!({"battery": "a", "scenario": "b"}))
                .starts_with("invalid battery: give battery= or scenario=")
        );
        assert_eq!(
            call(serde_json::json!({"mission": "uam"})),
            "invalid mission \"uam\": expected None, \"full-discharge\", or a dict such as \
             {\"kind\": \"fixed-leg\", \"leg_km\": 50}"
        );
        let e = opts(serde_json::json!({"objective": "speed"}))
            .unwrap()
            .call("optimize");
        assert_eq!(
            e.unwrap_err().to_string(),
            "invalid objective \"speed\": expected one of endurance, range, flights"
        );
        let e = opts(serde_json::json!({"speed_kmh": [90, 100]}))
            .unwrap()
            .call("lifetime");
        assert!(
            e.unwrap_err()
                .to_string()
                .starts_with("invalid speed_kmh: this study flies one speed")
        );
    }

    #[test]
    fn a_call_builds_the_request_question_and_draws() {
        let o = opts(serde_json::json!({
            "speed_kmh": {"range": [60, 120]}, "battery": "linear, sqrt", "capacity_ah": [80, 90],
            "mission": {"kind": "fixed-leg", "leg_km": 50}, "draws": 10, "seed": 7, "exact": true,
        }))
        .unwrap();
        let c = o.call("optimize").unwrap();
        assert_eq!(c.request.scenarios, ["linear", "sqrt"]);
        assert!(!c.request.mission_from_file && c.request.exact_flights);
        assert_eq!(c.draws, Some(Draws::new(10, 7)));
        let Question::Optimize {
            speeds,
            capacities_ah,
            objective,
            ..
        } = c.question
        else {
            panic!("not an optimisation")
        };
        assert_eq!(speeds, Speeds::Grid((60.0, 120.0, 1.0)));
        assert_eq!(capacities_ah, [80.0, 90.0]);
        assert_eq!(objective, None);
        let alias = opts(serde_json::json!({"leg_km": 30, "dod_max": 0.7}))
            .unwrap()
            .call("lifetime");
        let MissionSpec::FixedLeg(l) = alias.unwrap().request.mission else {
            panic!("not a fixed leg")
        };
        assert_eq!((l.leg_km, l.dod_max), (30.0, 0.7));
    }
}
