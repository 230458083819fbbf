//! Parameter specifications and their validated SI model types, at the paths they had before
//! the specs got their own module: the specs are in [`crate::input`], the validated scenario in
//! [`crate::scenario`].
//!
//! A [`ScenarioSpec`] is what a user writes in a scenario TOML file (or passes as a dict from
//! Python): an `[aircraft]`, a `[battery]` and one or more `[[fade]]` tables. Unknown keys are
//! rejected. [`ScenarioSpec::validate`] turns it into a [`Scenario`] of SI model types, naming the
//! field, the value, its unit and the accepted range on the first problem found.
//!
//! The built-in presets live in [`presets`], each with its provenance.

pub use crate::aero::MAX_MASS_KG;
pub use crate::battery::Battery;
pub use crate::input::presets;
pub use crate::input::scenario::ScenarioSpec;
pub use crate::input::tables::{
    AircraftSpec, BatterySpec, Envelope, FadeSpec, LawKind, MAX_NAME_CHARS,
};
pub use crate::scenario::{NamedFade, Scenario};
