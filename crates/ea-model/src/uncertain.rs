//! Uncertain scenario parameters (issue 12), at the paths they had before the specs got their
//! own module: the one uncertainty table of a scenario and its draw order are in
//! [`crate::input::uncertainty`], one draw of the whole scenario is
//! [`crate::input::ScenarioSampler`].

pub use crate::input::sampler::ScenarioSampler;
pub use crate::input::tables::{Covariance, FadeUncertainty, UncertaintyMap};
pub use crate::input::uncertainty::{
    AIRCRAFT_PARAMS, BATTERY_PARAMS, FADE_PARAMS, MAX_COVARIANCE_PARAMS, PACK_PARAMS, cholesky_psd,
};
