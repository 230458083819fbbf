//! # ea-model — the physics of eaplan
//!
//! Pure models (no I/O, no threads, no optimiser) for battery-life planning of electric aircraft:
//!
//! * [`aero`] — drag polar, cruise power and battery current (Paek, Kim & Raj, Eq. 1–10);
//! * [`discharge`] — constant-power discharge from constant-current curves (Traub, Eq. 2–7), with a
//!   rate-aware extension and the cell file spec;
//! * [`fade`] — the three Li-ion capacity-fade laws with per-cycle stress (Eq. 11–18, Table 3);
//! * [`lifetime`] — flying cycle after cycle until end of life, for any [`lifetime::Mission`];
//! * [`mission`] — the missions: full discharge at constant speed and the fixed UAM-like leg
//!   within a DOD limit (Section 4, Fig. 6);
//! * [`params`] — serde parameter specs with unit-suffixed fields, validated into SI model types,
//!   and the built-in presets with their provenance.
//!
//! Everything inside is SI: metres, seconds, newtons, watts, coulombs, volts, amperes.
//! Unit-suffixed names (`speed_kmh`, `capacity_ah`) appear only in the specs at the boundary.
#![warn(missing_docs)]

pub mod aero;
pub mod closed_form;
pub mod discharge;
pub mod error;
pub mod fade;
pub mod lifetime;
pub mod mission;
pub mod pack;
pub mod params;
pub mod uncertainty;
pub mod units;

pub use error::ModelError;
