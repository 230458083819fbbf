//! Unit conversions used at the boundary between unit-suffixed specs and the SI model.

/// Standard gravity, m/s² (used to turn the paper's "600 kgf" into newtons).
pub const STANDARD_GRAVITY: f64 = 9.80665;
/// Seconds per hour.
pub const SECONDS_PER_HOUR: f64 = 3600.0;
/// Coulombs per ampere-hour.
pub const COULOMB_PER_AH: f64 = 3600.0;

/// km/h → m/s.
pub fn kmh_to_ms(kmh: f64) -> f64 {
    kmh / 3.6
}

/// m/s → km/h.
pub fn ms_to_kmh(ms: f64) -> f64 {
    ms * 3.6
}

/// Ah → C.
pub fn ah_to_coulomb(ah: f64) -> f64 {
    ah * COULOMB_PER_AH
}

/// C → Ah.
pub fn coulomb_to_ah(c: f64) -> f64 {
    c / COULOMB_PER_AH
}
