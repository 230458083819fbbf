//! The options of one `discharge fit` / `discharge simulate` call as values: what a front end's
//! keywords (the Python wheel's `discharge_fit` and `discharge_simulate` keyword arguments, or
//! any serde map with the same keys) ask, deserialised into [`DischargeFitOptions`] and
//! [`DischargeSimulateOptions`] and turned by their `call` into the library's [`FitOptions`] /
//! [`MarchOptions`] and the cell to march, every default and rule stated once, in the library's
//! one-line wordings.
//!
//! As in [`crate::options`], deserialisation fails only on a value of the wrong *type*
//! (`invalid type: …, expected …`, a front end's `TypeError`); `call` refuses a bad value naming
//! the argument, the value, the unit and what is accepted.

use std::path::PathBuf;

use ea_model::discharge::{CellSpec, MAX_STEPS_PER_HOUR, MarchOptions, RateBehaviour, presets};
use serde::Deserialize;

use crate::Error;
use crate::discharge::{FitOptions, ModelChoice};
use crate::fit_options::PathArg;
use crate::options::{ConfigArg, Number, Text, Whole};

/// The options of one `discharge fit` call; `None` when not given.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DischargeFitOptions {
    /// Constant-current curves (CSV).
    pub curves: Option<PathArg>,
    /// A fixed collapse exponent `n` (default: fitted).
    pub n: Option<Number>,
    /// The form of `F(D)`: `auto` (default), `rational` or `monotone`.
    pub model: Option<Text>,
}

/// The fit a `discharge fit` call asks.
#[derive(Debug, Clone, PartialEq)]
pub struct DischargeFitCall {
    /// The curves file.
    pub curves: PathBuf,
    /// The fit's options (the cell named `fitted to CURVES`).
    pub options: FitOptions,
}

/// `model=`: `"auto"`, `"rational"` or `"monotone"`.
///
/// # Errors
/// Another name, named.
pub fn model_choice(name: &str) -> Result<ModelChoice, Error> {
    // The names are `ModelChoice`'s `FromStr`; only the wording is this argument's.
    name.parse().map_err(|_| {
        Error::invalid(
            format!("model \"{}\"", crate::words::shorten(name)),
            "expected one of auto, rational, monotone",
        )
    })
}

/// `rate=`: `"auto"` or `"plain"`.
///
/// # Errors
/// Another name, named.
pub fn rate_behaviour(name: &str) -> Result<RateBehaviour, Error> {
    match name {
        "auto" => Ok(RateBehaviour::Auto),
        "plain" => Ok(RateBehaviour::Plain),
        other => Err(Error::invalid(
            format!("rate \"{}\"", crate::words::shorten(other)),
            "expected one of auto, plain",
        )),
    }
}

impl DischargeFitOptions {
    /// The fit this call asks, its arguments checked (`n` is checked by the fit).
    ///
    /// # Errors
    /// No curves file, or an unknown model, named.
    pub fn call(&self) -> Result<DischargeFitCall, Error> {
        let model = self
            .model
            .as_ref()
            .map(|t| model_choice(&t.0))
            .transpose()?;
        let curves = self.curves.as_ref().map(|p| p.0.clone()).ok_or_else(|| {
            Error::Usage("give curves (a CSV file of constant-current curves)".into())
        })?;
        let options = FitOptions {
            n: self.n.map(|n| n.0),
            model: model.unwrap_or_default(),
            name: Some(format!("fitted to {}", curves.display())),
            ..FitOptions::default()
        };
        Ok(DischargeFitCall { curves, options })
    }
}

/// The cell a `discharge simulate` call marches.
#[derive(Debug, Clone, PartialEq)]
pub enum CellSource {
    /// A cell file.
    File(PathBuf),
    /// A cell file's content (a map with its schema).
    Spec(toml::Value),
    /// A built-in cell ([`presets::cell`]).
    Preset(String),
}

impl CellSource {
    /// The cell and the name of where it came from (the file, `cell` or the preset's name),
    /// read by the cell file's reader (so a given content is checked as a file is).
    ///
    /// # Errors
    /// A file or content that is not a cell, an unknown preset.
    pub fn load(&self) -> Result<(CellSpec, String), Error> {
        Ok(match self {
            CellSource::File(p) => (ea_io::load_cell_file(p)?, p.display().to_string()),
            CellSource::Spec(v) => {
                let text =
                    serde_json::to_vec(v).map_err(|e| Error::invalid("cell", e.to_string()))?;
                (ea_io::read_cell_spec(&text[..], "cell")?, "cell".into())
            }
            CellSource::Preset(p) => (presets::cell(p)?, p.clone()),
        })
    }
}

/// The options of one `discharge simulate` call; `None` when not given.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DischargeSimulateOptions {
    /// The constant electric power, W.
    pub power_w: Option<Number>,
    /// A cell file or its content (a map with the cell file's schema).
    pub cell: Option<ConfigArg>,
    /// A built-in cell.
    pub preset: Option<Text>,
    /// Time steps per hour (default [`MarchOptions::default`]'s).
    pub steps_per_hour: Option<Whole>,
    /// Stop when the voltage falls to this, V.
    pub cutoff_voltage_v: Option<Number>,
    /// `auto` (default: the per-current curves when the cell has them) or `plain`.
    pub rate: Option<Text>,
}

/// The march a `discharge simulate` call asks.
#[derive(Debug, Clone, PartialEq)]
pub struct DischargeSimulateCall {
    /// The constant electric power, W (finite, positive).
    pub power_w: f64,
    /// The cell to march ([`CellSource::load`]).
    pub cell: CellSource,
    /// The march's options.
    pub march: MarchOptions,
}

impl DischargeSimulateOptions {
    /// The march this call asks, its arguments checked in the order power, cutoff voltage,
    /// steps per hour, rate, cell.
    ///
    /// # Errors
    /// A power or cutoff voltage that is not finite and positive, steps per hour outside
    /// `1..=`[`MAX_STEPS_PER_HOUR`], an unknown rate, neither or both of a cell and a preset.
    pub fn call(&self) -> Result<DischargeSimulateCall, Error> {
        let power_w = self
            .power_w
            .ok_or_else(|| Error::Usage("give power_w (W)".into()))?;
        let power_w = ea_model::error::positive("power_w", power_w.0, "W")?;
        let cutoff_voltage_v = self.cutoff_voltage_v.map(|n| n.0);
        if let Some(v) = cutoff_voltage_v {
            ea_model::error::positive("cutoff_voltage_v", v, "V")?;
        }
        let max = MAX_STEPS_PER_HOUR;
        let steps_per_hour = match self.steps_per_hour {
            None => MarchOptions::default().steps_per_hour,
            Some(w) => w
                .within(1, u64::from(max))
                .and_then(|v| u32::try_from(v).ok())
                .ok_or_else(|| {
                    Error::invalid(
                        format!("steps_per_hour = {w}"),
                        format!("expected an integer in 1..={max}"),
                    )
                })?,
        };
        let rate = self
            .rate
            .as_ref()
            .map(|t| rate_behaviour(&t.0))
            .transpose()?;
        let cell = match (&self.cell, &self.preset) {
            (Some(ConfigArg::File(p)), None) => CellSource::File(p.clone()),
            (Some(ConfigArg::Value(v)), None) => CellSource::Spec(v.clone()),
            (None, Some(p)) => CellSource::Preset(p.0.clone()),
            (Some(_), Some(_)) => return Err(Error::Usage("give cell or preset, not both".into())),
            (None, None) => {
                return Err(Error::Usage(
                    "give cell (a dict or a cell file) or preset".into(),
                ));
            }
        };
        Ok(DischargeSimulateCall {
            power_w,
            cell,
            march: MarchOptions {
                steps_per_hour,
                cutoff_voltage_v,
                rate: rate.unwrap_or(RateBehaviour::Auto),
                ..MarchOptions::default()
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sim(v: serde_json::Value) -> Result<DischargeSimulateCall, String> {
        let o: DischargeSimulateOptions = serde_json::from_value(v).map_err(|e| e.to_string())?;
        o.call().map_err(|e| e.to_string())
    }

    #[test]
    fn a_fit_call_reads_the_model_and_names_the_cell() {
        let o: DischargeFitOptions =
            serde_json::from_value(serde_json::json!({"curves": "cc.csv", "n": 0.1})).unwrap();
        let c = o.call().unwrap();
        assert_eq!(c.curves, PathBuf::from("cc.csv"));
        assert_eq!(c.options.n, Some(0.1));
        assert_eq!(c.options.model, ModelChoice::Auto);
        assert_eq!(c.options.name.as_deref(), Some("fitted to cc.csv"));
        let o: DischargeFitOptions =
            serde_json::from_value(serde_json::json!({"curves": "cc.csv", "model": "spline"}))
                .unwrap();
        assert_eq!(
            o.call().unwrap_err().to_string(),
            "invalid model \"spline\": expected one of auto, rational, monotone"
        );
        let e = serde_json::from_value::<DischargeFitOptions>(serde_json::json!({"curve": "a"}));
        assert!(
            e.unwrap_err()
                .to_string()
                .starts_with("unknown field `curve`")
        );
    }

    #[test]
    fn a_simulate_call_is_refused_in_the_library_words() {
        let e = |v| sim(v).unwrap_err();
        assert_eq!(
            e(serde_json::json!({"power_w": -1, "preset": "electrify-1300"})),
            "invalid power_w = -1 W: expected a finite number > 0"
        );
        assert_eq!(
            e(serde_json::json!({"power_w": 9, "preset": "electrify-1300", "steps_per_hour": 0})),
            "invalid steps_per_hour = 0: expected an integer in 1..=360000"
        );
        assert_eq!(
            e(serde_json::json!({"power_w": 9, "preset": "electrify-1300", "rate": "fast"})),
            "invalid rate \"fast\": expected one of auto, plain"
        );
        assert_eq!(
            e(serde_json::json!({"power_w": 9})),
            "give cell (a dict or a cell file) or preset"
        );
        assert_eq!(
            e(serde_json::json!({"power_w": 9, "cell": "c.json", "preset": "electrify-1300"})),
            "give cell or preset, not both"
        );
        assert!(e(serde_json::json!({"power_w": 9, "cell": 3})).contains("expected a dict, a str"));
    }

    #[test]
    fn a_simulate_call_builds_the_march() {
        let c = sim(serde_json::json!({
            "power_w": 34, "preset": "electrify-1300", "steps_per_hour": 360,
            "cutoff_voltage_v": 2.5, "rate": "plain",
        }))
        .unwrap();
        assert_eq!(c.power_w, 34.0);
        assert_eq!(c.cell, CellSource::Preset("electrify-1300".into()));
        assert_eq!(c.march.steps_per_hour, 360);
        assert_eq!(c.march.cutoff_voltage_v, Some(2.5));
        assert_eq!(c.march.rate, RateBehaviour::Plain);
        let (spec, name) = c.cell.load().unwrap();
        assert_eq!(name, "electrify-1300");
        let again = sim(
            serde_json::json!({"power_w": 34, "cell": ea_io::write_cell_spec(&spec)
            .map(|t| serde_json::from_str::<serde_json::Value>(&t).unwrap())
            .unwrap()}),
        )
        .unwrap();
        assert_eq!(
            again.march.steps_per_hour,
            MarchOptions::default().steps_per_hour
        );
        assert_eq!(again.cell.load().unwrap(), (spec, "cell".to_string()));
    }
}
