//! What a user writes: the scenario file's tables (serde, units in the names), the mission it
//! states, its one uncertainty table, and how they become model values.
//!
//! A [`ScenarioSpec`] is a scenario TOML file (or a Python dict): `[aircraft]`, `[battery]`, one
//! or more `[[fade]]`, optionally `[pack]` and `[mission]`. Unknown keys are rejected.
//! [`ScenarioSpec::validate`] turns it into a [`crate::scenario::Scenario`] of SI model types,
//! naming the field, the value, its unit and the accepted range on the first problem found;
//! [`MissionSpec::build`] turns the mission into the [`crate::mission::AnyMission`] every study
//! flies; [`ScenarioSampler`] draws the whole scenario from its [`Uncertainty`] table.
//!
//! Two layers live here, and the imports say which:
//!
//! * **the tables as written** ([`tables`], [`flight`], [`uncertainty`], [`table`]): plain data
//!   and the checks that need no physics. The model types build themselves from them, beside
//!   their private fields: `AircraftSpec::validate` in [`crate::aero`], `BatterySpec::validate`
//!   in [`crate::battery`], `FadeSpec::validate` in [`crate::fade`], `PackSpec::validate` in
//!   [`crate::pack`], `SegmentsSpec::resolve` and `Segments::new` in
//!   [`crate::mission::segments`];
//! * **the assembly** ([`scenario`], [`mission`], [`sampler`]): a whole scenario, a mission at
//!   a speed, a draw; these use the model types, and no model module uses them (the older
//!   paths below only re-export them).
//!
//! The built-in presets live in [`presets`], each with its provenance. The types are also
//! reachable at their older paths (`ea_model::params::ScenarioSpec`,
//! `ea_model::mission::MissionSpec`, `ea_model::battery::BatterySpec`, …).
//!
//! ```
//! use ea_model::input::ScenarioSpec;
//! use ea_model::uncertainty::Distribution;
//!
//! // The paper's scenario with a 2 Ah spread of the capacity and a lognormal sqrt-law alpha.
//! let mut spec = ScenarioSpec::default();
//! spec.uncertainty.insert("battery.capacity_ah", Distribution::Normal { sd: 2.0 });
//! spec.uncertainty.insert("fade[sqrt].alpha", Distribution::Lognormal { sigma: 0.1 });
//! let s = ea_model::input::ScenarioSampler::new(&spec)?;
//! assert_eq!(s.parameters(), ["battery.capacity_ah", "fade[sqrt].alpha"]);
//! assert_ne!(s.draw(7, 0).battery.capacity_ah, 80.0);
//! # Ok::<(), ea_model::ModelError>(())
//! ```

pub mod charge;
pub mod flight;
pub mod mission;
pub mod presets;
pub mod sampler;
pub mod scenario;
pub mod table;
pub mod tables;
pub mod uncertainty;

pub use charge::{ChargeSpec, ChargeStressSpec};
pub use flight::{FixedLegSpec, SegmentKind, SegmentSpec, SegmentsSpec};
pub use mission::{CheckedMission, MissionKind, MissionSpec};
pub use sampler::ScenarioSampler;
pub use scenario::{AircraftTable, BatteryTable, FadeTable, PackTable, ScenarioSpec};
pub use table::AsWritten;
pub use tables::{
    AircraftSpec, BatterySpec, Covariance, Envelope, FadeSpec, FadeUncertainty, LawKind, PackSpec,
    UncertaintyMap,
};
pub use uncertainty::{Entry, Uncertainty};
