//! A validated scenario: the SI model types of one scenario file ([`Scenario`]), built by
//! [`crate::input::ScenarioSpec::validate`].

use crate::aero::Aircraft;
use crate::battery::Battery;
use crate::charge::ChargeStress;
use crate::fade::Fade;
use crate::input::tables::Envelope;
use crate::pack::Pack;
use crate::resistance::ResistanceLaw;

/// A named, validated fade law.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedFade {
    /// Scenario name.
    pub name: String,
    /// The law.
    pub fade: Fade,
    /// The resistance-growth law, if any.
    pub resistance: Option<ResistanceLaw>,
    /// The validity envelope of the law's data, if recorded.
    pub envelope: Option<Envelope>,
    /// The charge term, if any. Under a `[mission.charge]` its factor is already in `fade` and
    /// `resistance` ([`crate::charge`], "Charge stress").
    pub charge: Option<ChargeStress>,
}

/// A validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The aircraft.
    pub aircraft: Aircraft,
    /// The battery.
    pub battery: Battery,
    /// The fade scenarios, in file order.
    pub fades: Vec<NamedFade>,
    /// The voltage-aware pack, if any (its capacity is the battery's).
    pub pack: Option<Pack>,
}

impl Scenario {
    /// The names of the fade scenarios, in file order: the row names of every per-scenario
    /// table and band.
    pub fn fade_names(&self) -> Vec<String> {
        self.fades.iter().map(|f| f.name.clone()).collect()
    }
}
