//! Missions flown by the lifetime engine.
//!
//! # Full discharge
//!
//! [`FullDischarge`] is the paper's Section 4 study: every cycle flies at constant speed `v` until
//! the pack is empty, drawing the constant current `I(v)` of Eq. 4. With capacity `Q(n)` the cycle
//! adds endurance `E = Q(n)/I` and range `R = v Q(n)/I`, and fades with the C-rate stress
//! `s = I/I_1C` (Eq. 14).
//!
//! # Fixed leg (UAM-like mission)
//!
//! [`FixedLeg`] is the paper's "practical mission resembling urban air mobility operations"
//! (Paek, Kim & Raj, end of Section 4, Fig. 6): every flight covers the same leg `L` at constant
//! speed `v`, and the pack is never drained. With the nominal-voltage current of Eq. 4
//!
//! ```text
//! I(v)  = D(v) v / (η U)                      battery current, A
//! q     = I(v) · L / v = D(v) L / (η U)       charge of one flight, C
//! DOD_n = q / Q(n)                            depth of discharge of flight n
//! stop  if DOD_n > DOD_max                    (StopReason::DodLimit; Infeasible on flight 1)
//! s_n   = (I / I_1C) · DOD_n / DOD_ref        fade stress of flight n (scales every α)
//! ```
//!
//! As the pack fades, `Q(n)` falls, so the same leg needs a deeper discharge and each flight
//! stresses the pack more: the paper multiplies the fade slopes by `DOD_now/DOD_initial` "in a
//! similar manner described in Eq. (14)", on top of the C-rate factor.
//!
//! **Assumption.** The paper does not define `DOD_initial`. Two readings are offered by
//! [`DodRef`]:
//!
//! * [`DodRef::Design`] (the default): `DOD_ref = DOD_max`, the design depth of discharge
//!   (50 % in the paper). A flight at the design depth is stressed exactly by its C-rate; a
//!   shallower one less. With the E-Fan defaults this reproduces the paper's Fig. 6(a) story
//!   (√n battery best below ≈ 146 km/h, all three ≈ 7000 flights at the crossover).
//! * [`DodRef::FirstFlight`]: `DOD_ref = q/Q0`, the DOD of the pack's first flight, so the factor
//!   starts at 1 and the stress is `(I/I_1C) · Q0/Q(n)`. With the E-Fan defaults this gives no
//!   crossover near 146 km/h.
//!
//! The charge of a flight is found by a [`LegDraw`]: at the nominal voltage `U` (constant
//! current, [`Nominal`]) or by a voltage-aware pack's constant-power march ([`PackDraw`], see
//! [`crate::pack`]). [`FixedLeg`] is one mission over either.
//!
//! # Missions as values
//!
//! A [`MissionSpec`] is what a user states (serde, units in the names; [`crate::input`]):
//! `full-discharge`, `fixed-leg` with `leg_km`, `dod_max` and `dod_ref`, or `segments`.
//! [`MissionSpec::build`] turns it, for a validated scenario and a cruise speed, into an
//! [`AnyMission`], the one value every study flies: it picks nominal voltage or the pack march
//! from the scenario, in one place.
//!
//! # Segments (eVTOL missions)
//!
//! [`Segments`] flies named constant-power segments back to back (take-off, cruise, hover,
//! landing), marching a voltage-aware pack through them with a voltage end of life and
//! internal-resistance growth; see [`segments`] for its equations.

pub(crate) mod any;
pub(crate) mod dod;
pub(crate) mod fixed_leg;
pub(crate) mod full_discharge;
pub(crate) mod quadrature;
pub mod segment_table;
pub mod segments;

pub use any::AnyMission;
pub use dod::{DodPolicy, DodRef};
pub use fixed_leg::{FixedLeg, LegDraw, LegFlight, Nominal, NominalLeg, PackDraw, PackLeg};
pub use full_discharge::FullDischarge;
pub use segments::{MissionCharge, Segment, Segments, SegmentsOutcome};

pub use crate::input::flight::{
    FixedLegSpec, MAX_LEG_KM, MIN_LEG_KM, SegmentKind, SegmentSpec, SegmentsSpec,
};
pub use crate::input::mission::{CheckedMission, MissionKind, MissionSpec};
