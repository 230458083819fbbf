//! Built-in cells, with provenance.

use super::CELL_SCHEMA_VERSION;
use super::spec::{CellSpec, CurveSpec};
use crate::error::ModelError;

/// Names of the built-in cells.
pub const CELLS: &[&str] = &["electrify-1300"];

/// Electrify 1300 mAh 30C 3S LiPo (11.1 V), Traub Section 4: n = 0.05, Eq. 4 with
/// a = 12.3063, b = −0.000328, c = −0.008112, d = −4.7809e-7, e = −7.7835e-7,
/// f = 1.4086e-10 (D in mAh), C = 1300 mAh; fitted to 1.45, 4.8 and 7.5 A discharges at 20 °C.
pub fn electrify_1300() -> CellSpec {
    CellSpec {
        schema_version: CELL_SCHEMA_VERSION,
        name: Some("electrify-1300: Traub 2016, Electrify 1300 mAh 3S LiPo".into()),
        n: 0.05,
        capacity_mah: 1300.0,
        curve: CurveSpec::Rational {
            a: 12.3063,
            b: -0.000328,
            c: -0.008112,
            d: -4.7809e-7,
            e: -7.7835e-7,
            f: 1.4086e-10,
        },
        d_range_mah: [0.0, 1300.0],
        rate_curves: Vec::new(),
        max_current_a: None,
        resistance_ohm: None,
        fit: None,
        warnings: Vec::new(),
    }
}

/// The built-in cell called `name`.
///
/// # Errors
/// An unknown name; the message lists the known ones.
pub fn cell(name: &str) -> Result<CellSpec, ModelError> {
    match name {
        "electrify-1300" => Ok(electrify_1300()),
        _ => Err(ModelError::Invalid {
            field: "preset".into(),
            message: format!(
                "unknown cell preset \"{name}\": expected one of {}",
                CELLS.join(", ")
            ),
        }),
    }
}
