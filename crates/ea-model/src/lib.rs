//! # ea-model — the physics of eaplan
//!
//! Pure models (no I/O, no threads, no optimiser) for battery-life planning of electric aircraft:
//!
//! * [`aero`] — drag polar, cruise power and battery current (Paek, Kim & Raj, Eq. 1–10);
//! * [`discharge`] — constant-power discharge from constant-current curves (Traub, Eq. 2–7), with a
//!   rate-aware extension and the cell file spec;
//! * [`fade`] — the three Li-ion capacity-fade laws with per-cycle stress (Eq. 11–18, Table 3);
//! * [`lifetime`] — flying cycle after cycle until end of life, for any [`lifetime::Mission`];
//! * [`mission`] — the missions: full discharge at constant speed, the fixed UAM-like leg
//!   within a DOD limit (Section 4, Fig. 6) and constant-power segments;
//! * [`input`] — what a user writes: serde specs with unit-suffixed fields, the scenario's one
//!   uncertainty table, the built-in presets with their provenance, and their assembly into a
//!   validated [`scenario::Scenario`] and its missions ([`input::MissionSpec::build`]);
//!   [`params`] and [`uncertain`] keep the older paths of the same items.
//!
//! Everything inside is SI (metres, seconds, newtons, watts, coulombs, volts, amperes) but the
//! discharge marches, which run in the cell file's units: the depth of discharge and the cell's
//! capacity in mAh, the time step of [`discharge::simulate`] in hours (its rows say so:
//! `time_h`, `discharged_mah`), the depth of the segment march in mAh ([`mission::segments`]).
//! Their results are converted at their edge (pack profiles in s and fractions, flight charges in
//! C). Unit-suffixed names (`speed_kmh`, `capacity_ah`) appear only in the specs at the boundary.
//!
//! # Example: one pack's life on the paper's UAM leg
//!
//! ```
//! use ea_model::lifetime::{LifetimeOptions, StopReason, simulate};
//! use ea_model::input::{MissionSpec, ScenarioSpec};
//! use ea_model::units::kmh_to_ms;
//! use ea_model::with_law;
//!
//! // The E-Fan, its 80 Ah pack and the paper's three fade laws (Tables 1–3).
//! let scenario = ScenarioSpec::default().validate()?;
//! // A 50 km leg every flight, at most 50 % DOD (Section 4, Fig. 6), flown at 146 km/h.
//! let mission = MissionSpec::fixed_leg(50.0).build(&scenario, kmh_to_ms(146.0))?;
//! let sqrt = &scenario.fades[1];
//! let life = with_law!(&sqrt.fade, |law| simulate(
//!     &scenario.battery,
//!     law,
//!     &mission,
//!     &LifetimeOptions::default(),
//!     None
//! ));
//! assert_eq!(life.stop, StopReason::EndOfLife);
//! assert!((7000..8000).contains(&life.cycles)); // the paper: ≈ 7000 flights at 146 km/h
//! # Ok::<(), ea_model::ModelError>(())
//! ```
//!
//! # References
//!
//! * B. Paek, J. Kim, S. Raj, *Optimal Endurance and Range of Electric Aircraft with Battery
//!   Degradation* (research note): Eq. 1–18, Tables 1–3, Figs. 2–6.
//! * P. Traub, *Calculation of Constant Power Lithium Battery Discharge Curves*, Batteries 2016,
//!   2(2), 17, doi:10.3390/batteries2020017.
//! * M. Kaptsov, L. Rodrigues, *Electric Aircraft Flight Management Systems: Economic Mode and
//!   Maximum Endurance*, J. Guid. Control Dynam. 41 (2018), pp. 285–290 (the E-Fan parameters of
//!   Table 1).
//! * A. Bills et al., *A battery dataset for electric vertical takeoff and landing aircraft*,
//!   Sci. Data 10 (2023), doi:10.1038/s41597-023-02180-5 (data doi:10.1184/R1/14226830): the
//!   eVTOL cell used for validation.

pub mod aero;
pub mod battery;
pub mod charge;
pub mod closed_form;
pub mod discharge;
pub mod error;
pub mod fade;
pub mod input;
pub mod lifetime;
pub mod mission;
pub mod pack;
pub mod params;
pub mod resistance;
pub mod scenario;
pub mod uncertain;
pub mod uncertainty;
pub mod units;

pub use error::ModelError;
