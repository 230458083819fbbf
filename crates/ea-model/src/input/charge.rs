//! The charge between flights as a user states it: `[mission.charge]` ([`ChargeSpec`]) and the
//! charge term of a fade law, `[[fade]] charge = { k, c_ref, c_rate }` ([`ChargeStressSpec`]).
//! Plain data; [`crate::charge`] validates them and holds the physics.

use serde::{Deserialize, Serialize};

/// The default CV cutoff, in C: the hold ends when the current falls below C/30 (the CMU eVTOL
/// protocol's, and a common datasheet value).
pub const DEFAULT_CV_CUTOFF_C: f64 = 1.0 / 30.0;

fn default_cutoff() -> f64 {
    DEFAULT_CV_CUTOFF_C
}

/// `[mission.charge]`: a CC-CV charge before every flight.
///
/// ```toml
/// [mission.charge]
/// c_rate = 1.0          # CC current, in C (multiples of the battery's 1C current), 1/h
/// cv_voltage_v = 4.2    # the CV ceiling of one cell, V
/// cv_cutoff_c = 0.0333  # the hold ends below this current, in C (default C/30)
/// rest_before_min = 0   # rests around the charge, min (default 0)
/// rest_after_min = 0
/// to_soc = 1.0          # optional: stop at this state of charge (fraction of the capacity)
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChargeSpec {
    /// The constant current of the CC phase, in C (1/h): `c_rate × [battery] one_c_current_a`.
    pub c_rate: f64,
    /// The voltage of the CV hold, per cell, V.
    pub cv_voltage_v: f64,
    /// The current at which the CV hold ends, in C (default C/30).
    #[serde(default = "default_cutoff")]
    pub cv_cutoff_c: f64,
    /// Rest before the charge, min (default 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub rest_before_min: f64,
    /// Rest after the charge, min (default 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub rest_after_min: f64,
    /// A partial charge: stop at this state of charge, a fraction of the present capacity in
    /// `(0, 1]` (default: charge until the CV hold ends).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to_soc: Option<f64>,
}

impl ChargeSpec {
    /// The plain CC-CV charge: CC at `c_rate` (C) to `cv_voltage_v` (V per cell), CV until
    /// [`DEFAULT_CV_CUTOFF_C`], no rests, a full charge (what a file states with its two
    /// required keys alone).
    ///
    /// ```
    /// use ea_model::charge::{ChargeSpec, DEFAULT_CV_CUTOFF_C};
    /// let c = ChargeSpec::cc_cv(2.0, 4.2);
    /// assert_eq!((c.cv_cutoff_c, c.to_soc), (DEFAULT_CV_CUTOFF_C, None));
    /// ```
    pub fn cc_cv(c_rate: f64, cv_voltage_v: f64) -> Self {
        Self {
            c_rate,
            cv_voltage_v,
            cv_cutoff_c: DEFAULT_CV_CUTOFF_C,
            rest_before_min: 0.0,
            rest_after_min: 0.0,
            to_soc: None,
        }
    }
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// The charge term of a fade law: `[[fade]] charge = { k = 0.3, c_ref = 1.0, c_rate = [0.5, 1.5] }`.
/// Every flight's stress is multiplied by `(c_rate / c_ref)^k`, `c_rate` the mission's CC rate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChargeStressSpec {
    /// The exponent `k` (0: the charge rate does not change the fade).
    pub k: f64,
    /// The reference charge rate, in C (default 1): at it the factor is 1.
    #[serde(default = "one")]
    pub c_ref: f64,
    /// The charge rates of the data `k` was fitted on, `[lo, hi]` in C: outside them a study
    /// warns (the validity envelope of the charge term).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c_rate: Option<[f64; 2]>,
}

fn one() -> f64 {
    1.0
}
