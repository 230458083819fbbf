//! Python arguments → the library's values: a [`Request`] (what to fly) and the pieces of a
//! [`ea_sweep::study::Question`]. Conversion only: every range, default and rule is the
//! library's; a value of the wrong Python type is a `TypeError` naming the argument, a number
//! outside what its type can hold a `ValueError` naming it (never an `OverflowError`).

use std::path::PathBuf;

use ea_model::mission::MissionSpec;
use ea_sweep::request::defaults::SpeedGrid;
use ea_sweep::request::{Request, ScenarioSource};
use ea_sweep::study::Speeds;
use numpy::PyReadonlyArray1;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyString, PyTuple};

use crate::{lib_error, value_error};

/// `obj`, unless it is absent or `None`.
pub fn given<'a, 'py>(obj: Option<&'a Bound<'py, PyAny>>) -> Option<&'a Bound<'py, PyAny>> {
    obj.filter(|o| !o.is_none())
}

/// An optional file argument: its path, `None` when not given.
pub fn opt_path(name: &str, obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<PathBuf>> {
    given(obj).map(|o| path(name, o)).transpose()
}

/// The `format` of a fit: `"json"` (false) or `"toml"` (true).
pub fn toml_format(format: &str) -> PyResult<bool> {
    match format {
        "json" => Ok(false),
        "toml" => Ok(true),
        other => Err(crate::value_error(format!(
            "invalid format \"{other}\": expected one of json, toml"
        ))),
    }
}

/// The Python type's name of `obj`.
pub fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "object".into())
}

/// An echo of a Python value for a message, cut to 60 characters.
fn echo(obj: &Bound<'_, PyAny>) -> String {
    let s = obj
        .repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "?".into());
    ea_sweep::words::shorten(&s)
}

/// A number (an int or a float, not a bool) named `name`.
pub fn number(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    if obj.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(format!(
            "{name} must be a number, not bool"
        )));
    }
    obj.extract::<f64>().map_err(|_| {
        PyTypeError::new_err(format!("{name} must be a number, not {}", type_name(obj)))
    })
}

/// A whole number named `name` within `lo..=hi` (`what`: the accepted range in words, e.g. `1
/// to 10000000 Monte Carlo draws`): a float, a bool or an int outside the range is a
/// `ValueError` naming the argument.
pub fn whole(name: &str, obj: &Bound<'_, PyAny>, lo: u64, hi: u64, what: &str) -> PyResult<u64> {
    let bad = || value_error(format!("invalid {name} = {}: expected {what}", echo(obj)));
    if obj.is_instance_of::<PyBool>() || !obj.is_instance_of::<PyInt>() {
        if obj.is_instance_of::<PyFloat>() || obj.is_instance_of::<PyBool>() {
            return Err(bad());
        }
        // numpy integers and other int-like objects.
        return match obj.call_method0("__index__") {
            Ok(i) => whole(name, &i, lo, hi, what),
            Err(_) => Err(PyTypeError::new_err(format!(
                "{name} must be an int, not {}",
                type_name(obj)
            ))),
        };
    }
    match obj.extract::<u64>() {
        Ok(v) if (lo..=hi).contains(&v) => Ok(v),
        _ => Err(bad()),
    }
}

/// [`whole`], a number out of `lo..=hi` refused in the library's words (`refuse`).
fn whole_or(
    name: &str,
    obj: &Bound<'_, PyAny>,
    (lo, hi): (u64, u64),
    refuse: impl FnOnce() -> ea_sweep::Error,
) -> PyResult<u64> {
    whole(name, obj, lo, hi, "").map_err(|e| match e.is_instance_of::<PyValueError>(obj.py()) {
        true => lib_error(refuse()),
        false => e,
    })
}

/// A float or a 1-D sequence / numpy array of floats (not bools, not text).
pub fn floats(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    if let Ok(a) = obj.extract::<PyReadonlyArray1<'_, f64>>() {
        return Ok(a.as_array().to_vec());
    }
    if obj.is_instance_of::<PyBool>() || obj.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err(format!(
            "{name} must be a number or a sequence of numbers, not {}",
            type_name(obj)
        )));
    }
    if let Ok(v) = obj.extract::<f64>() {
        return Ok(vec![v]);
    }
    let items: Vec<Bound<'_, PyAny>> =
        obj.try_iter().and_then(|it| it.collect()).map_err(|_| {
            PyTypeError::new_err(format!(
                "{name} must be a number or a sequence of numbers, not {}",
                type_name(obj)
            ))
        })?;
    items
        .iter()
        .enumerate()
        .map(|(i, x)| number(&format!("{name}[{i}]"), x))
        .collect()
}

/// A speed range `(min, max[, step])`, km/h, as the CLI's `--speed MIN..MAX[:STEP]`; a missing
/// step is the library's default step for the question (`default_step`).
pub fn speed_range(name: &str, obj: &Bound<'_, PyAny>, default_step: f64) -> PyResult<SpeedGrid> {
    let t = obj.cast::<PyTuple>().map_err(|_| {
        PyTypeError::new_err(format!(
            "{name} must be a tuple (min, max[, step]) of numbers, not {}",
            type_name(obj)
        ))
    })?;
    let v: Vec<f64> = t
        .iter()
        .enumerate()
        .map(|(i, x)| number(&format!("{name}[{i}]"), &x))
        .collect::<PyResult<_>>()?;
    match v[..] {
        [lo, hi] => Ok((lo, hi, default_step)),
        [lo, hi, step] => Ok((lo, hi, step)),
        _ => Err(value_error(format!(
            "invalid {name}: {} values: expected (min, max) or (min, max, step) in km/h",
            v.len()
        ))),
    }
}

/// Speeds: `None` (the library's default grid), a range tuple, or the speeds themselves (a
/// number, a sequence or a numpy array, each checked by the library under its index).
pub fn speeds(obj: Option<&Bound<'_, PyAny>>, default_step: f64) -> PyResult<Speeds> {
    let Some(o) = given(obj) else {
        return Ok(Speeds::Default);
    };
    if o.is_instance_of::<PyTuple>() {
        return Ok(Speeds::Grid(speed_range("speed_kmh", o, default_step)?));
    }
    let v = floats("speed_kmh", o)?;
    for (i, &x) in v.iter().enumerate() {
        ea_sweep::study::check_speed(&format!("speed_kmh[{i}]"), x).map_err(lib_error)?;
    }
    Ok(Speeds::List(v))
}

/// One speed, km/h (`None`: not given).
pub fn speed(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<f64>> {
    given(obj)
        .map(|o| {
            let v = number("speed_kmh", o)?;
            ea_sweep::study::check_speed("speed_kmh", v).map_err(lib_error)
        })
        .transpose()
}

/// `"all"`, `"sqrt"`, `"linear,sqrt"` (as on the command line) or a list of names.
pub fn names(name: &str, obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<String>> {
    let Some(obj) = given(obj) else {
        return Ok(Request::default().scenarios);
    };
    if let Ok(s) = obj.extract::<String>() {
        return Ok(s.split(',').map(|p| p.trim().to_string()).collect());
    }
    obj.extract::<Vec<String>>().map_err(|_| {
        PyTypeError::new_err(format!(
            "{name} must be a str or a sequence of str, not {}",
            type_name(obj)
        ))
    })
}

/// A dict as the TOML value serde reads (keys and values as Python has them; a TOML value, not
/// JSON, so that a NaN or an infinity reaches the library's range checks instead of becoming
/// a missing key).
pub fn dict_value(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    pythonize::depythonize(obj).map_err(|e| {
        value_error(format!(
            "invalid {name}: {}",
            ea_sweep::words::shorten_message(&e.to_string())
        ))
    })
}

/// A path (str or os.PathLike) named `name`.
pub fn path(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<PathBuf> {
    obj.extract().map_err(|e: PyErr| {
        // A KeyboardInterrupt raised inside `__fspath__` stays one.
        if !e.is_instance_of::<PyTypeError>(obj.py()) {
            return e;
        }
        PyTypeError::new_err(format!(
            "{name} must be a str or an os.PathLike, not {}",
            type_name(obj)
        ))
    })
}

/// Where the scenario comes from: the defaults, a dict with the TOML file's schema (partial as
/// a file may be), or a TOML file (str or PathLike). The library reads and validates it.
pub fn config_source(obj: Option<&Bound<'_, PyAny>>) -> PyResult<ScenarioSource> {
    let Some(obj) = given(obj) else {
        return Ok(ScenarioSource::Defaults);
    };
    if obj.is_instance_of::<PyDict>() {
        return Ok(ScenarioSource::Value(dict_value("config", obj)?));
    }
    if !obj.is_instance_of::<PyString>() && !obj.hasattr("__fspath__")? {
        return Err(PyTypeError::new_err(format!(
            "config must be a dict, a str or an os.PathLike, not {}",
            type_name(obj)
        )));
    }
    Ok(ScenarioSource::File(path("config", obj)?))
}

/// The mission: `None` (the scenario file's `[mission]`, else the full discharge),
/// `"full-discharge"`, or a dict with the schema of [`MissionSpec`].
pub fn mission(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<MissionSpec>> {
    let Some(obj) = given(obj) else {
        return Ok(None);
    };
    if let Ok(s) = obj.cast::<PyString>() {
        let s = s.to_str()?;
        return match s {
            "full-discharge" => Ok(Some(MissionSpec::full_discharge())),
            other => Err(value_error(format!(
                "invalid mission \"{}\": expected None, \"full-discharge\", or a dict such as \
                 {{\"kind\": \"fixed-leg\", \"leg_km\": 50}}",
                ea_sweep::words::shorten(other)
            ))),
        };
    }
    if obj.is_instance_of::<PyDict>() {
        let v = dict_value("mission", obj)?;
        return ea_sweep::config::from_toml_value(v, "mission")
            .map(Some)
            .map_err(lib_error);
    }
    Err(PyTypeError::new_err(format!(
        "mission must be None, a str or a dict, not {}",
        type_name(obj)
    )))
}

/// A capacity, or a list of capacities (a study's capacity axis), Ah.
pub fn capacities(obj: Option<&Bound<'_, PyAny>>) -> PyResult<(Option<f64>, Vec<f64>)> {
    let Some(o) = given(obj) else {
        return Ok((None, Vec::new()));
    };
    if !o.is_instance_of::<PyBool>()
        && let Ok(c) = o.extract::<f64>()
    {
        return Ok((Some(c), Vec::new()));
    }
    let v = floats("capacity_ah", o)?;
    if v.is_empty() {
        return Err(value_error(
            "invalid capacity_ah: at least one capacity is required",
        ));
    }
    Ok((None, v))
}

/// The battery types asked for: `battery=` (the name used throughout), or `scenario=`, its
/// older spelling; not both.
pub fn battery_types<'a, 'py>(
    battery: Option<&'a Bound<'py, PyAny>>,
    scenario: Option<&'a Bound<'py, PyAny>>,
) -> PyResult<Option<&'a Bound<'py, PyAny>>> {
    match (given(battery), given(scenario)) {
        (Some(_), Some(_)) => Err(value_error(
            "give battery= or scenario= (its older spelling), not both: both name the battery \
             types ([[fade]] names) to fly",
        )),
        (b, s) => Ok(b.or(s)),
    }
}

/// The request every study shares.
pub fn request(
    mission: Option<&Bound<'_, PyAny>>,
    scenario: Option<&Bound<'_, PyAny>>,
    capacity_ah: Option<f64>,
    config: Option<&Bound<'_, PyAny>>,
    max_cycles: Option<&Bound<'_, PyAny>>,
) -> PyResult<Request> {
    let m = self::mission(mission)?;
    // Any whole number goes to the library, which checks the range in its own words; one that
    // no u64 holds (negative, 10**20) is worded by the same rule.
    let max_cycles = match given(max_cycles) {
        None => ea_model::lifetime::DEFAULT_MAX_CYCLES,
        Some(n) => whole_or("max_cycles", n, (0, u64::MAX), || {
            ea_sweep::request::bad_max_cycles(n.extract().unwrap_or(f64::NAN))
        })?,
    };
    Ok(Request {
        source: config_source(config)?,
        scenarios: names("scenario", scenario)?,
        capacity_ah,
        pack: None,
        max_cycles,
        mission_from_file: m.is_none(),
        mission: m.unwrap_or(MissionSpec::full_discharge()),
        // a segments mission's own `exact_flights` key says it (the mission dict or file)
        exact_flights: false,
    })
}

/// `draws`, `seed` and `first_draw` as the library's draws (`None` without draws).
pub fn draws(
    draws: Option<&Bound<'_, PyAny>>,
    seed: Option<&Bound<'_, PyAny>>,
    first: Option<&Bound<'_, PyAny>>,
) -> PyResult<Option<ea_sweep::montecarlo::Draws>> {
    let Some(n) = given(draws) else {
        return Ok(None);
    };
    let count = whole_or("draws", n, (1, ea_sweep::montecarlo::MAX_DRAWS), || {
        ea_sweep::montecarlo::bad_count(echo(n))
    })?;
    let any_u64 = format!("a whole number from 0 to {}", u64::MAX);
    let read = |name, obj| given(obj).map_or(Ok(0), |o| whole(name, o, 0, u64::MAX, &any_u64));
    let (seed, first) = (read("seed", seed)?, read("first_draw", first)?);
    let d = ea_sweep::montecarlo::Draws { count, seed, first };
    d.validate().map_err(lib_error)?;
    Ok(Some(d))
}
