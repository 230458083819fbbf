//! Scenario files: TOML ⇄ [`ScenarioSpec`].
//!
//! ```toml
//! [aircraft]
//! mass_kg = 600.0
//! wing_area_m2 = 10.0
//! air_density_kg_m3 = 1.1
//! efficiency = 0.68
//! cd0 = 0.025
//! k = 0.039
//!
//! [battery]
//! capacity_ah = 80.0
//! voltage_v = 250.0
//! eol_soh = 0.8
//! # one_c_current_a = 80.0   # default: capacity over one hour
//!
//! [[fade]]
//! name = "linear"
//! law = "linear"             # "linear" | "sqrt" | "sqrt-exp"
//! alpha = 2.86e-5
//! ```
//!
//! Unknown keys are errors; every error is one line `file:line:column: message`. Parsing checks
//! structure only; [`ScenarioSpec::validate`] then checks physics.
//!
//! **A file may be partial.** Every table is optional, and so is every key of `[aircraft]` and
//! `[battery]`: what the file leaves out comes from the built-in defaults (the E-Fan, its 80 Ah
//! pack), key by key. `[[fade]]`, when present, replaces the three built-in fade scenarios as a
//! whole. [`load_file_reporting`] says which defaults were used.

use std::path::Path;

use ea_model::input::{FadeTable, PackTable};
use ea_model::mission::MissionSpec;
use ea_model::params::ScenarioSpec;
use serde::Deserialize;

use crate::Error;

/// `[aircraft]` with every key optional.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct PartialAircraft {
    mass_kg: Option<f64>,
    wing_area_m2: Option<f64>,
    air_density_kg_m3: Option<f64>,
    efficiency: Option<f64>,
    cd0: Option<f64>,
    k: Option<f64>,
    disk_area_m2: Option<f64>,
    figure_of_merit: Option<f64>,
    uncertainty: Option<ea_model::uncertain::UncertaintyMap>,
}

/// `[battery]` with every key optional.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct PartialBattery {
    capacity_ah: Option<f64>,
    voltage_v: Option<f64>,
    eol_soh: Option<f64>,
    one_c_current_a: Option<f64>,
    uncertainty: Option<ea_model::uncertain::UncertaintyMap>,
}

/// A scenario file as written: every table optional.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct PartialScenario {
    aircraft: Option<PartialAircraft>,
    battery: Option<PartialBattery>,
    fade: Option<Vec<FadeTable>>,
    pack: Option<PackTable>,
    /// The mission the file is written for (flown when no `--mission` flag is given).
    mission: Option<MissionSpec>,
}

impl PartialScenario {
    /// The defaults with this file's keys laid over them, and the names of the defaults used.
    fn over_defaults(mut self) -> (ScenarioSpec, Vec<String>) {
        let mut spec = ScenarioSpec::default();
        let mut used = Vec::new();
        let u = &mut spec.uncertainty;
        u.set_table(
            "aircraft",
            self.aircraft.as_mut().and_then(|a| a.uncertainty.take()),
        );
        u.set_table(
            "battery",
            self.battery.as_mut().and_then(|b| b.uncertainty.take()),
        );
        macro_rules! lay {
            ($table:ident, $part:expr, $($key:ident),+) => {
                match $part {
                    None => used.push(format!("[{}] (all keys)", stringify!($table))),
                    Some(p) => {
                        $(match p.$key {
                            Some(v) => spec.$table.$key = v,
                            None => used.push(format!("{}.{}", stringify!($table), stringify!($key))),
                        })+
                    }
                }
            };
        }
        if let Some(a) = &self.aircraft {
            spec.aircraft.disk_area_m2 = a.disk_area_m2;
            spec.aircraft.figure_of_merit = a.figure_of_merit;
        }
        lay!(
            aircraft,
            self.aircraft,
            mass_kg,
            wing_area_m2,
            air_density_kg_m3,
            efficiency,
            cd0,
            k
        );
        // Without eol_soh, a pack with a cutoff voltage ends its life by voltage alone.
        let voltage_eol = self
            .pack
            .as_ref()
            .is_some_and(|p| p.cutoff_voltage_v.is_some());
        let no_eol = self.battery.as_ref().is_some_and(|b| b.eol_soh.is_none()) && voltage_eol;
        let one_c = self.battery.as_ref().and_then(|b| b.one_c_current_a);
        lay!(battery, self.battery, capacity_ah, voltage_v, eol_soh);
        spec.battery.one_c_current_a = one_c;
        if no_eol {
            spec.battery.eol_soh = 0.0;
            used.retain(|u| u != "battery.eol_soh");
        }
        match self.fade {
            Some(f) => spec.set_fade_tables(f),
            None => used.push("[[fade]] (the paper's linear, sqrt, sqrt-exp)".into()),
        }
        spec.set_pack_table(self.pack);
        spec.mission = self.mission;
        (spec, used)
    }
}

/// Parses a scenario file. `source_name` is used in error messages.
///
/// # Errors
/// [`Error::Config`] with line and column on a syntax error, an unknown or missing key, or a
/// value of the wrong type; [`Error::Model`] when the scenario is not physical.
pub fn parse_toml(text: &str, source_name: &str) -> Result<ScenarioSpec, Error> {
    let (mut spec, _) = parse_partial(text, source_name)?;
    resolve_cell_file(&mut spec, None)?;
    spec.validate()?;
    Ok(spec)
}

/// Reads a scenario file from disk: parses it, loads a `[pack] cell_file` (relative to the
/// scenario file's folder) into the inline cell, and validates.
///
/// # Errors
/// As [`parse_toml`], plus an unreadable scenario or cell file.
pub fn load_file(path: &Path) -> Result<ScenarioSpec, Error> {
    let name = path.display().to_string();
    let text = read_text(path, &name)?;
    let (mut spec, _) = parse_partial(&text, &name)?;
    resolve_cell_file(&mut spec, path.parent())?;
    spec.validate()?;
    Ok(spec)
}

/// [`load_file`], also returning which built-in defaults filled what the file left out (empty
/// for a complete file).
///
/// # Errors
/// As [`load_file`].
pub fn load_file_reporting(path: &Path) -> Result<(ScenarioSpec, Vec<String>), Error> {
    let name = path.display().to_string();
    let text = read_text(path, &name)?;
    let (mut spec, used) = parse_partial(&text, &name)?;
    resolve_cell_file(&mut spec, path.parent())?;
    spec.validate()?;
    Ok((spec, used))
}

/// Largest scenario file accepted, bytes (16 MiB).
pub const MAX_SCENARIO_BYTES: u64 = 16 << 20;

/// The scenario file as text, through ea-io's one bounded reader (a regular file of at most
/// [`MAX_SCENARIO_BYTES`]).
fn read_text(path: &Path, name: &str) -> Result<String, Error> {
    ea_io::read_regular_to_string(path, "scenario file", MAX_SCENARIO_BYTES).map_err(|e| {
        let reason = match e {
            ea_io::Error::Open { message, .. } => message,
            e => e.to_string(),
        };
        Error::invalid("config", format!("cannot read {name}: {reason}"))
    })
}

/// A scenario given as a value with the file's schema (e.g. a Python dict), which may be
/// partial exactly as a file may: what it leaves out comes from the built-in defaults, key by
/// key, and the names of the defaults used are returned. A structural error names the key path
/// (`config: battery.capacity_ah: invalid type: string "80", expected f64`); the physics is
/// checked by [`ScenarioSpec::validate`].
///
/// # Errors
/// [`Error::Invalid`] naming `source_name` and the key path; an unphysical scenario.
pub fn from_value(
    value: toml::Value,
    source_name: &str,
) -> Result<(ScenarioSpec, Vec<String>), Error> {
    let partial: PartialScenario = from_toml_value(value, source_name)?;
    let (mut spec, used) = partial.over_defaults();
    resolve_cell_file(&mut spec, None)?;
    spec.validate()?;
    Ok((spec, used))
}

/// `value` read as a `T` (a scenario, a mission, a fleet given as a dict): a structural error
/// names the key path under `what` (`invalid config.battery.capacity_ah: invalid type: string
/// "80", expected f64`, `invalid mission: missing field `leg_km``).
///
/// # Errors
/// [`Error::Invalid`] as above.
pub fn from_toml_value<T: serde::de::DeserializeOwned>(
    value: toml::Value,
    what: &str,
) -> Result<T, Error> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let message = crate::words::shorten_message(e.into_inner().message().trim());
        let field = if path.is_empty() || path == "." {
            what.to_string()
        } else {
            format!("{what}.{path}")
        };
        Error::invalid(field, message)
    })
}

fn parse_partial(text: &str, source_name: &str) -> Result<(ScenarioSpec, Vec<String>), Error> {
    let partial: PartialScenario =
        toml::from_str(text).map_err(|e| toml_error(text, source_name, &e))?;
    Ok(partial.over_defaults())
}

/// Loads `pack.cell_file` into `pack.cell` (a path relative to `base`, when given). Without a
/// base, relative paths are taken from the working directory.
///
/// # Errors
/// The cell file cannot be read or is not a valid cell file.
pub fn resolve_cell_file(spec: &mut ScenarioSpec, base: Option<&Path>) -> Result<(), Error> {
    let Some(pack) = spec.pack.as_mut() else {
        return Ok(());
    };
    let (Some(file), None) = (&pack.cell_file, &pack.cell) else {
        return Ok(());
    };
    let p = Path::new(file);
    let full = match base {
        Some(b) if p.is_relative() => b.join(p),
        _ => p.to_path_buf(),
    };
    pack.cell = Some(crate::discharge::load_cell_file(&full)?);
    Ok(())
}

fn toml_error(text: &str, source_name: &str, e: &toml::de::Error) -> Error {
    Error::Config(crate::ConfigError::at(
        source_name,
        text,
        e.span().map(|s| s.start),
        crate::words::shorten_message(e.message().trim()),
    ))
}

/// Writes a scenario as TOML that [`parse_toml`] reads back to the same spec.
pub fn to_toml(spec: &ScenarioSpec) -> String {
    // Serialising plain structs of numbers and strings cannot fail.
    toml::to_string(spec).unwrap_or_else(|e| format!("# serialisation failed: {e}\n"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn default_round_trips() {
        let spec = ScenarioSpec::default();
        let text = to_toml(&spec);
        assert_eq!(parse_toml(&text, "default.toml").unwrap(), spec);
    }

    #[test]
    fn unknown_key_names_line_and_key() {
        let text = to_toml(&ScenarioSpec::default()).replace("cd0 =", "cd_0 =");
        let e = parse_toml(&text, "s.toml").unwrap_err().to_string();
        assert!(e.starts_with("s.toml:"), "{e}");
        assert!(e.contains("cd_0"), "{e}");
        assert!(!e.contains('\n'), "{e}");
    }

    #[test]
    fn a_partial_file_overrides_the_defaults_key_by_key() {
        let text = "[battery]\ncapacity_ah = 69.3\n\n[aircraft]\nmass_kg = 700.0\n";
        let (spec, used) = parse_partial(text, "p.toml").unwrap();
        let d = ScenarioSpec::default();
        assert_eq!(spec.battery.capacity_ah, 69.3);
        assert_eq!(spec.battery.voltage_v, d.battery.voltage_v);
        assert_eq!(spec.aircraft.mass_kg, 700.0);
        assert_eq!(spec.aircraft.cd0, d.aircraft.cd0);
        assert_eq!(spec.fade, d.fade);
        assert!(used.contains(&"battery.voltage_v".to_string()), "{used:?}");
        assert!(used.contains(&"aircraft.cd0".to_string()), "{used:?}");
        assert!(used.iter().any(|u| u.starts_with("[[fade]]")), "{used:?}");
        assert!(!used.iter().any(|u| u == "battery.capacity_ah"), "{used:?}");
        // An empty file is the defaults; a complete one uses none.
        assert_eq!(parse_partial("", "e.toml").unwrap().0, d);
        assert!(parse_partial(&to_toml(&d), "c.toml").unwrap().1.is_empty());
        // Unknown keys are still errors with their line.
        let e = parse_partial("[battery]\ncapacity = 3\n", "u.toml").unwrap_err();
        assert!(e.to_string().starts_with("u.toml:2:"), "{e}");
    }

    #[test]
    fn a_partial_file_carries_uncertainty_and_bad_forms_name_their_line() {
        let text = "[battery]\ncapacity_ah = 69.3\nuncertainty = { capacity_ah = { normal = 1.5 } }\n\
                    [aircraft]\nuncertainty = { mass_kg = { uniform = [590, 610] } }\n\
                    [[fade]]\nname = \"s\"\nlaw = \"sqrt\"\nalpha = 2.41e-3\n\
                    [fade.uncertainty]\nalpha = { lognormal = 0.1 }\n";
        let spec = parse_toml(text, "u.toml").unwrap();
        let sm = ea_model::uncertain::ScenarioSampler::new(&spec).unwrap();
        assert_eq!(
            sm.parameters(),
            ["aircraft.mass_kg", "battery.capacity_ah", "fade[s].alpha"]
        );
        let bad = text.replace(
            "{ lognormal = 0.1 }",
            "{ lognormal = { sigma = 0.1, mu = 0 } }",
        );
        let e = parse_toml(&bad, "u.toml").unwrap_err().to_string();
        assert!(e.starts_with("u.toml:11:"), "{e}");
        assert!(e.contains("unknown key `mu` of a lognormal"), "{e}");
        let bad = text.replace("{ normal = 1.5 }", "{ normal = -1.5 }");
        let e = parse_toml(&bad, "u.toml").unwrap_err().to_string();
        assert_eq!(
            e,
            "invalid battery.uncertainty.capacity_ah.sd = -1.5 Ah: expected a finite number >= 0"
        );
    }

    #[test]
    fn unknown_law_is_rejected() {
        let text = to_toml(&ScenarioSpec::default()).replace("\"sqrt-exp\"", "\"cubic\"");
        let e = parse_toml(&text, "s.toml").unwrap_err().to_string();
        assert!(e.contains("cubic"), "{e}");
    }

    #[test]
    fn physics_is_validated() {
        let text = to_toml(&ScenarioSpec::default()).replace("eol_soh = 0.8", "eol_soh = 1.5");
        let e = parse_toml(&text, "s.toml").unwrap_err().to_string();
        assert_eq!(
            e,
            "invalid battery.eol_soh = 1.5: expected a finite number in (0, 1)"
        );
    }

    proptest! {
        #[test]
        fn random_specs_round_trip(
            mass in 1.0f64..1e5, cap in 0.1f64..1e4, eol in 0.05f64..0.95,
            a1 in 0.0f64..1e-3, a4 in 0.0f64..1e-3, beta in 1.0f64..1e5,
            one_c in proptest::option::of(0.1f64..1e4),
        ) {
            let mut spec = ScenarioSpec::default();
            spec.aircraft.mass_kg = mass;
            spec.battery.capacity_ah = cap;
            spec.battery.eol_soh = eol;
            spec.battery.one_c_current_a = one_c;
            spec.fade[0].alpha = a1;
            spec.fade[2].alpha_exp = Some(a4);
            spec.fade[2].beta = Some(beta);
            let back = parse_toml(&to_toml(&spec), "p.toml").unwrap();
            prop_assert_eq!(back, spec);
        }
    }
}
