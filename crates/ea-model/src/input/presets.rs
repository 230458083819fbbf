//! Built-in parameter sets, with provenance.

use crate::error::ModelError;

use super::tables::{AircraftSpec, BatterySpec, FadeSpec, LawKind};

/// Names of the built-in aircraft presets.
pub const AIRCRAFT: &[&str] = &["efan"];
/// Names of the built-in battery presets.
pub const BATTERIES: &[&str] = &["efan-80ah"];
/// Names of the built-in fade scenarios.
pub const FADES: &[&str] = &["linear", "sqrt", "sqrt-exp"];

fn unknown(kind: &str, name: &str, known: &[&str]) -> ModelError {
    ModelError::Invalid {
        field: kind.into(),
        message: format!(
            "unknown preset \"{name}\": expected one of {}",
            known.join(", ")
        ),
    }
}

/// The aircraft preset of that name (see [`AIRCRAFT`]).
///
/// # Errors
/// An unknown name; the message lists the known ones.
pub fn aircraft(name: &str) -> Result<AircraftSpec, ModelError> {
    match name {
        "efan" => Ok(efan_aircraft()),
        _ => Err(unknown("aircraft", name, AIRCRAFT)),
    }
}

/// The battery preset of that name (see [`BATTERIES`]).
///
/// # Errors
/// An unknown name; the message lists the known ones.
pub fn battery(name: &str) -> Result<BatterySpec, ModelError> {
    match name {
        "efan-80ah" => Ok(efan_battery()),
        _ => Err(unknown("battery", name, BATTERIES)),
    }
}

/// The fade scenario preset of that name (see [`FADES`]).
///
/// # Errors
/// An unknown name; the message lists the known ones.
pub fn fade(name: &str) -> Result<FadeSpec, ModelError> {
    paper_fades()
        .into_iter()
        .find(|f| f.name == name)
        .ok_or_else(|| unknown("fade", name, FADES))
}

/// Airbus E-Fan two-seater, Paek, Kim & Raj Table 1 (after Kaptsov & Rodrigues 2017):
/// W = 600 kgf (taken as 600 kg × standard gravity), S = 10 m², ρ = 1.1 kg/m³, η = 0.68,
/// C_D0 = 0.025, K = 0.039.
pub fn efan_aircraft() -> AircraftSpec {
    AircraftSpec {
        mass_kg: 600.0,
        wing_area_m2: 10.0,
        air_density_kg_m3: 1.1,
        efficiency: 0.68,
        cd0: 0.025,
        k: 0.039,
        disk_area_m2: None,
        figure_of_merit: None,
    }
}

/// E-Fan pack, Paek, Kim & Raj Table 2: 288 000 C (80 Ah), 250 V, I_1C = 80 A; end of life at
/// 80 % SOH (Section 3).
pub fn efan_battery() -> BatterySpec {
    BatterySpec {
        capacity_ah: 80.0,
        voltage_v: 250.0,
        eol_soh: 0.8,
        one_c_current_a: None,
    }
}

/// The three fade scenarios of Paek, Kim & Raj Table 3 (all at 80 % SOH after ≈ 7000 cycles
/// at 1C): `linear` (α1 = 2.86e-5), `sqrt` (α2 = 2.41e-3), `sqrt-exp` (α3 = 2.00e-3,
/// α4 = 3.10e-5, β = 1000).
pub fn paper_fades() -> Vec<FadeSpec> {
    vec![
        FadeSpec::new("linear", LawKind::Linear, 2.86e-5),
        FadeSpec::new("sqrt", LawKind::Sqrt, 2.41e-3),
        FadeSpec {
            alpha_exp: Some(3.1e-5),
            beta: Some(1000.0),
            ..FadeSpec::new("sqrt-exp", LawKind::SqrtExp, 2.0e-3)
        },
    ]
}
