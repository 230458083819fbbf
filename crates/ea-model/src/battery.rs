//! The battery pack at the level of Paek, Kim & Raj's Table 2: beginning-of-life capacity `Q0`,
//! nominal voltage `U`, 1C current `I_1C` and the end-of-life state of health. The spec
//! ([`BatterySpec`], in [`crate::input`]) carries unit-suffixed fields (`capacity_ah`,
//! `voltage_v`); the validated [`Battery`] is SI (coulombs).

use crate::error::{Expected, ModelError, check, positive_in_range};
pub use crate::input::tables::BatterySpec;
use crate::units::{COULOMB_PER_AH, ah_to_coulomb};

/// Smallest pack capacity accepted, Ah (1 mAh).
pub const MIN_CAPACITY_AH: f64 = 1e-3;
/// Largest pack capacity accepted, Ah (10 MAh: far beyond any aircraft).
pub const MAX_CAPACITY_AH: f64 = 1e7;
/// Lowest nominal pack voltage accepted, V.
pub const MIN_VOLTAGE_V: f64 = 0.1;
/// Highest nominal pack voltage accepted, V.
pub const MAX_VOLTAGE_V: f64 = 1e5;

impl BatterySpec {
    /// Validates into an SI [`Battery`].
    ///
    /// # Errors
    /// The first field that is not physical.
    pub fn validate(&self) -> Result<Battery, ModelError> {
        let cap = positive_in_range(
            "battery.capacity_ah",
            self.capacity_ah,
            "Ah",
            MIN_CAPACITY_AH,
            MAX_CAPACITY_AH,
        )?;
        let one_c = match self.one_c_current_a {
            Some(i) => positive_in_range("battery.one_c_current_a", i, "A", 1e-6, 1e8)?,
            None => cap,
        };
        Ok(Battery {
            capacity_c: ah_to_coulomb(cap),
            voltage_v: positive_in_range(
                "battery.voltage_v",
                self.voltage_v,
                "V",
                MIN_VOLTAGE_V,
                MAX_VOLTAGE_V,
            )?,
            eol_soh: if self.eol_soh == 0.0 {
                0.0
            } else {
                check(
                    "battery.eol_soh",
                    self.eol_soh,
                    "",
                    Expected::OpenInterval(0.0, 1.0),
                )?
            },
            one_c_current_a: one_c,
        })
    }
}

/// A validated battery pack in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Battery {
    capacity_c: f64,
    voltage_v: f64,
    eol_soh: f64,
    one_c_current_a: f64,
}

impl Battery {
    /// Beginning-of-life capacity `Q0`, C.
    pub fn capacity_c(&self) -> f64 {
        self.capacity_c
    }
    /// Beginning-of-life capacity, Ah.
    pub fn capacity_ah(&self) -> f64 {
        self.capacity_c / COULOMB_PER_AH
    }
    /// Nominal voltage `U`, V.
    pub fn voltage_v(&self) -> f64 {
        self.voltage_v
    }
    /// End-of-life SOH threshold (0: no SOH criterion).
    pub fn eol_soh(&self) -> f64 {
        self.eol_soh
    }
    /// 1C current `I_1C`, A.
    pub fn one_c_current_a(&self) -> f64 {
        self.one_c_current_a
    }
}
