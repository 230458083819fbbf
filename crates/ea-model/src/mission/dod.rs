//! The depth-of-discharge limit and the reference of the fixed-leg stress factor
//! `DOD_now/DOD_ref` (the paper's undefined `DOD_initial`; see the [parent module](super)).

use serde::{Deserialize, Serialize};

use crate::error::{ModelError, fraction};

/// Which depth of discharge the fixed-leg stress factor `DOD_now/DOD_ref` is referred to.
///
/// The paper's `DOD_initial` is not defined; see the [mission module docs](crate::mission) for the two readings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DodRef {
    /// `DOD_ref = DOD_max`, the design limit (default).
    #[default]
    Design,
    /// `DOD_ref = q/Q0`, the DOD of the pack's first flight.
    FirstFlight,
}

impl DodRef {
    /// Every reading, in documentation order.
    pub const ALL: [DodRef; 2] = [DodRef::Design, DodRef::FirstFlight];

    /// Stable machine name used on the command line and in CSV/JSON: `design`, `first-flight`.
    pub fn as_str(&self) -> &'static str {
        match self {
            DodRef::Design => "design",
            DodRef::FirstFlight => "first-flight",
        }
    }
}

impl std::fmt::Display for DodRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for DodRef {
    type Err = ModelError;

    /// Parses `design` or `first-flight` (ASCII case-insensitive).
    fn from_str(s: &str) -> Result<Self, ModelError> {
        let t = s.trim();
        DodRef::ALL
            .into_iter()
            .find(|r| r.as_str().eq_ignore_ascii_case(t))
            .ok_or_else(|| ModelError::Invalid {
                field: "dod_ref".into(),
                message: format!("unknown reading \"{s}\": expected design or first-flight"),
            })
    }
}

/// Depth-of-discharge limit and stress reference of a fixed-leg mission, validated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DodPolicy {
    dod_max: f64,
    dod_ref: DodRef,
}

impl DodPolicy {
    /// The paper's UAM policy: at most 50 % DOD, stress referred to the design limit.
    pub const PAPER: DodPolicy = DodPolicy {
        dod_max: 0.5,
        dod_ref: DodRef::Design,
    };

    /// A policy allowing flights up to `dod_max` (a fraction in `(0, 1]`).
    ///
    /// # Errors
    /// `dod_max` not finite or outside `(0, 1]`.
    pub fn new(dod_max: f64, dod_ref: DodRef) -> Result<Self, ModelError> {
        Ok(Self {
            dod_max: fraction("dod_max", dod_max)?,
            dod_ref,
        })
    }

    /// Largest depth of discharge a flight may need, fraction.
    pub fn dod_max(&self) -> f64 {
        self.dod_max
    }

    /// The stress reference reading.
    pub fn dod_ref(&self) -> DodRef {
        self.dod_ref
    }
}

impl Default for DodPolicy {
    fn default() -> Self {
        Self::PAPER
    }
}
