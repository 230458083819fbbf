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

use std::path::Path;

use ea_model::params::ScenarioSpec;

use crate::Error;

/// Parses a scenario file. `source_name` is used in error messages.
///
/// # Errors
/// [`Error::Config`] with line and column on a syntax error, an unknown or missing key, or a
/// value of the wrong type; [`Error::Model`] when the scenario is not physical.
pub fn parse_toml(text: &str, source_name: &str) -> Result<ScenarioSpec, Error> {
    let mut spec = parse_toml_unvalidated(text, source_name)?;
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
    let text = std::fs::read_to_string(path).map_err(|e| Error::Invalid {
        field: "config".into(),
        message: format!("cannot read {name}: {e}"),
    })?;
    let mut spec = parse_toml_unvalidated(&text, &name)?;
    resolve_cell_file(&mut spec, path.parent())?;
    spec.validate()?;
    Ok(spec)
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

fn parse_toml_unvalidated(text: &str, source_name: &str) -> Result<ScenarioSpec, Error> {
    toml::from_str(text).map_err(|e| {
        let (line, column) = e.span().map(|s| line_col(text, s.start)).unwrap_or((1, 1));
        Error::Config {
            source_name: source_name.to_string(),
            line,
            column,
            message: e.message().trim().replace('\n', " "),
        }
    })
}

/// Writes a scenario as TOML that [`parse_toml`] reads back to the same spec.
pub fn to_toml(spec: &ScenarioSpec) -> String {
    // Serialising plain structs of numbers and strings cannot fail.
    toml::to_string(spec).unwrap_or_else(|e| format!("# serialisation failed: {e}\n"))
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let upto = &text[..offset.min(text.len())];
    let line = upto.matches('\n').count() + 1;
    let column = upto.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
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
