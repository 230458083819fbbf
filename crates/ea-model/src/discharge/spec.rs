//! The serde cell file ([`CellSpec`]) and its validation into a [`Cell`].

use serde::{Deserialize, Serialize};

use crate::error::ModelError;

use super::cell::Cell;
use super::cell::in_range;
use super::curve::{CurveModel, Monotone, Rational};
use super::{CAPACITY_RANGE_MAH, CELL_SCHEMA_VERSION, N_RANGE};

/// A collapsed curve in a cell file: `{"model": "rational", "a": …, …, "f": …}` or
/// `{"model": "monotone", "d_mah": […], "f": […]}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "lowercase", deny_unknown_fields)]
pub enum CurveSpec {
    /// Eq. 4 with D in mAh.
    Rational {
        /// See [`Rational::a`].
        a: f64,
        /// See [`Rational::b`].
        b: f64,
        /// See [`Rational::c`].
        c: f64,
        /// See [`Rational::d`].
        d: f64,
        /// See [`Rational::e`].
        e: f64,
        /// See [`Rational::f`].
        f: f64,
    },
    /// Monotone cubic through the knots `(d_mah[k], f[k])`.
    Monotone {
        /// Knot positions, mAh, strictly increasing.
        d_mah: Vec<f64>,
        /// `F = iⁿV` at the knots, non-increasing.
        f: Vec<f64>,
    },
}

impl CurveSpec {
    /// From a rational curve.
    pub fn from_rational(r: &Rational) -> Self {
        CurveSpec::Rational {
            a: r.a,
            b: r.b,
            c: r.c,
            d: r.d,
            e: r.e,
            f: r.f,
        }
    }

    /// `"rational"` or `"monotone"`.
    pub fn model_name(&self) -> &'static str {
        match self {
            CurveSpec::Rational { .. } => "rational",
            CurveSpec::Monotone { .. } => "monotone",
        }
    }

    /// Validates into a [`CurveModel`] (a rational curve is checked for poles on `[0, d_max_mah]`).
    ///
    /// # Errors
    /// See [`Monotone::new`] and [`Rational::validate`].
    pub fn validate(&self, field: &str, d_max_mah: f64) -> Result<CurveModel, ModelError> {
        match self {
            &CurveSpec::Rational { a, b, c, d, e, f } => {
                let r = Rational { a, b, c, d, e, f };
                r.validate(field, d_max_mah)?;
                Ok(CurveModel::Rational(r))
            }
            CurveSpec::Monotone { d_mah, f } => Ok(CurveModel::Monotone(Monotone::new(
                field,
                d_mah.clone(),
                f.clone(),
            )?)),
        }
    }
}

/// One per-current collapsed curve of a cell file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RateCurveSpec {
    /// Constant current of the discharge, A.
    pub current_a: f64,
    /// Capacity delivered at that current, mAh.
    pub capacity_mah: f64,
    /// `F_k(D) = i_kⁿ V_k(D)`.
    pub curve: CurveSpec,
}

/// Collapse residual of one constant-current curve (Eq. 3), reported by the fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CurrentResidual {
    /// Current, A.
    pub current_a: f64,
    /// RMS of `(mean collapse − i ⁿV)/iⁿ` over the curve's D range, V.
    pub rms_v: f64,
}

/// How well the fit went (informative: not used by the march).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitReport {
    /// `true` when n was fitted (Eq. 3), `false` when it was given.
    pub n_fitted: bool,
    /// Collapse residual per current.
    pub collapse_rms_v: Vec<CurrentResidual>,
    /// RMS of the curve model against the mean collapsed data, V·Aⁿ.
    pub fit_rms: f64,
    /// Largest absolute deviation of the curve model from the mean collapsed data, V·Aⁿ.
    pub fit_max_abs: f64,
}

/// A cell file (JSON): what `eaplan discharge fit` writes and `simulate --cell` reads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellSpec {
    /// Format version; a newer one than [`CELL_SCHEMA_VERSION`] is refused.
    pub schema_version: u32,
    /// Optional name or provenance.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Collapse exponent `n`.
    pub n: f64,
    /// Capacity `C` of the collapsed model, mAh.
    pub capacity_mah: f64,
    /// The collapsed curve `F(D)`.
    pub curve: CurveSpec,
    /// Range of D covered by the data, `[lo, hi]` mAh.
    pub d_range_mah: [f64; 2],
    /// Per-current curves for the rate-aware behaviour (may be empty).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rate_curves: Vec<RateCurveSpec>,
    /// Largest current the cell may deliver, A.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_current_a: Option<f64>,
    /// Internal (DC) resistance of the fresh cell, Ω (fitted from records, or given): the `R0`
    /// that a `[[fade]]` resistance law grows when the pack gives no `cell_resistance_ohm`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resistance_ohm: Option<f64>,
    /// Fit residuals, when the cell was fitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit: Option<FitReport>,
    /// Warnings of the fit.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

impl CellSpec {
    /// Checks a `schema_version` found in a file.
    ///
    /// # Errors
    /// Version 0, or newer than [`CELL_SCHEMA_VERSION`].
    pub fn check_schema_version(version: u64) -> Result<(), ModelError> {
        if version == 0 || version > u64::from(CELL_SCHEMA_VERSION) {
            let message = if version == 0 {
                "must be at least 1".to_string()
            } else {
                format!(
                    "{version} is newer than this eaplan understands ({CELL_SCHEMA_VERSION}); upgrade eaplan or refit the cell"
                )
            };
            return Err(ModelError::Invalid {
                field: "schema_version".into(),
                message,
            });
        }
        Ok(())
    }

    /// Validates into a [`Cell`].
    ///
    /// # Errors
    /// The schema version, then the first field that is not valid.
    pub fn validate(&self) -> Result<Cell, ModelError> {
        Self::check_schema_version(u64::from(self.schema_version))?;
        let [lo, hi] = self.d_range_mah;
        if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi > lo) {
            return Err(ModelError::Invalid {
                field: "d_range_mah".into(),
                message: format!(
                    "[{}, {}] must satisfy 0 <= lo < hi",
                    crate::error::number(lo),
                    crate::error::number(hi)
                ),
            });
        }
        let capacity = in_range("capacity_mah", self.capacity_mah, "mAh", CAPACITY_RANGE_MAH)?;
        in_range("n", self.n, "", N_RANGE)?;
        let curve = self.curve.validate("curve", capacity)?;
        let mut cell = Cell::new(self.n, capacity, curve)?;
        if !self.rate_curves.is_empty() {
            let mut curves = Vec::with_capacity(self.rate_curves.len());
            for (k, rc) in self.rate_curves.iter().enumerate() {
                let c = in_range(
                    &format!("rate_curves[{k}].capacity_mah"),
                    rc.capacity_mah,
                    "mAh",
                    CAPACITY_RANGE_MAH,
                )?;
                curves.push((
                    rc.current_a,
                    c,
                    rc.curve.validate(&format!("rate_curves[{k}].curve"), c)?,
                ));
            }
            cell = cell.with_rate_curves(curves)?;
        }
        if let Some(i) = self.max_current_a {
            cell = cell.with_max_current_a(i)?;
        }
        Ok(cell)
    }
}
