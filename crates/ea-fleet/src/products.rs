//! Batteries as products and the aircraft's mass split: `[[battery_type]]` and
//! `[aircraft] operating_mass_kg` / `max_takeoff_mass_kg` of a fleet file.
//!
//! A **battery type** is a product an operator buys: its cells' fade law (a `[[fade]]` name),
//! its capacity, its price and its mass. A group flies one (`[[group]] battery = "<type>"`; a
//! `[[fade]]` name still works and is the type "that law, at the `[battery]` capacity, at the
//! `[cost] pack_usd_per_kwh` price, mass not stated").
//!
//! | key | unit | range | default |
//! |---|---|---|---|
//! | `name` | | 1 … 64 characters, unique among types and `[[fade]]` names | required |
//! | `fade` | | a `[[fade]]` name | required |
//! | `capacity_ah` | Ah | as `[battery] capacity_ah` | `[battery] capacity_ah` (or the group's) |
//! | `pack_usd` | USD per pack | 0 … [`MAX_PACK_USD`] | — |
//! | `usd_per_kwh` | USD/kWh of nominal energy | 0 … [`crate::spec::MAX_PACK_USD_PER_KWH`] | `[cost] pack_usd_per_kwh` |
//! | `pack_mass_kg` | kg | (0, [`MAX_PACK_MASS_KG`]] | — |
//! | `specific_energy_wh_per_kg` | Wh/kg of nominal energy | [`MIN_SPECIFIC_ENERGY`] … [`MAX_SPECIFIC_ENERGY`] | — |
//!
//! Price of one pack: `pack_usd`, else `usd_per_kwh × capacity_ah × voltage_v / 1000`, else the
//! same with `[cost] pack_usd_per_kwh` (at most one of `pack_usd`, `usd_per_kwh`). Mass of one
//! pack: `pack_mass_kg`, else `capacity_ah × voltage_v / specific_energy_wh_per_kg` (at most one
//! of the two).
//!
//! **The mass split.** `[aircraft] operating_mass_kg` (kg, (0, 10⁶]: the aircraft ready to fly
//! without its pack) replaces `[aircraft] mass_kg` (give one of the two): the take-off mass of a
//! group's aircraft is then `operating_mass_kg + pack mass of its battery type`, and every
//! cruise, hover and fixed-leg power of its flights is computed at that mass, so a heavier pack
//! costs power. With the split, every group's battery must be a type with a mass; without it,
//! a type's mass is refused (it would enter nothing). `[aircraft] max_takeoff_mass_kg` (kg,
//! (0, 10⁶]) refuses a group whose take-off mass exceeds it, naming the group, both masses and
//! the limit.

use serde::de::{
    DeserializeSeed, Deserializer, IntoDeserializer, MapAccess, Visitor,
    value::MapAccessDeserializer,
};
use serde::{Deserialize, Serialize, Serializer};

use ea_model::params::AircraftSpec;

/// Dearest pack a battery type may cost, USD (ten times a 1 MWh pack at 1000 USD/kWh).
pub const MAX_PACK_USD: f64 = 1e7;
/// Heaviest pack, kg.
pub const MAX_PACK_MASS_KG: f64 = 1e5;
/// Lowest specific energy of a pack, Wh/kg (lead-acid is ≈ 35).
pub const MIN_SPECIFIC_ENERGY: f64 = 10.0;
/// Highest specific energy of a pack, Wh/kg (ten times today's best lithium-ion packs).
pub const MAX_SPECIFIC_ENERGY: f64 = 2000.0;
/// Largest `operating_mass_kg` / `max_takeoff_mass_kg`, kg.
pub const MAX_AIRCRAFT_MASS_KG: f64 = 1e6;

/// `[[battery_type]]`: a battery as a product (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BatteryTypeSpec {
    /// The type's name, referred to by `[[group]] battery`.
    pub name: String,
    /// A `[[fade]]` name: the fade law of its packs.
    pub fade: String,
    /// Pack capacity, Ah (default: `[battery] capacity_ah`, or the group's `capacity_ah`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub capacity_ah: Option<f64>,
    /// Price of one pack, USD.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pack_usd: Option<f64>,
    /// Price per kWh of nominal energy, USD/kWh (default `[cost] pack_usd_per_kwh`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub usd_per_kwh: Option<f64>,
    /// Mass of one pack, kg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pack_mass_kg: Option<f64>,
    /// Specific energy of the pack (nominal energy over pack mass), Wh/kg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub specific_energy_wh_per_kg: Option<f64>,
}

impl BatteryTypeSpec {
    /// A type of the fade law `fade` with every other key left to its default.
    pub fn new(name: impl Into<String>, fade: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            fade: fade.into(),
            capacity_ah: None,
            pack_usd: None,
            usd_per_kwh: None,
            pack_mass_kg: None,
            specific_energy_wh_per_kg: None,
        }
    }

    /// Price of one pack of `capacity_ah` at `voltage_v`, USD, with `default_usd_per_kwh` the
    /// `[cost]` price.
    pub fn price_usd(&self, capacity_ah: f64, voltage_v: f64, default_usd_per_kwh: f64) -> f64 {
        match (self.pack_usd, self.usd_per_kwh) {
            (Some(p), _) => p,
            (None, Some(k)) => k * capacity_ah * voltage_v / 1000.0,
            (None, None) => default_usd_per_kwh * capacity_ah * voltage_v / 1000.0,
        }
    }

    /// Mass of one pack of `capacity_ah` at `voltage_v`, kg, when the type states one.
    pub fn mass_kg(&self, capacity_ah: f64, voltage_v: f64) -> Option<f64> {
        self.pack_mass_kg.or(self
            .specific_energy_wh_per_kg
            .map(|e| capacity_ah * voltage_v / e))
    }
}

/// `[aircraft]` of a fleet file: the scenario's [`AircraftSpec`] and the mass split (module
/// docs). Dereferences to the spec.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetAircraft {
    /// The aircraft as a scenario has it (with the split, `mass_kg` holds `operating_mass_kg`
    /// until a group's pack is added to it).
    pub spec: AircraftSpec,
    /// Mass without the pack, kg (the split), instead of `mass_kg`.
    pub operating_mass_kg: Option<f64>,
    /// Largest take-off mass, kg.
    pub max_takeoff_mass_kg: Option<f64>,
    /// The file gave `mass_kg` itself (with the split: an error).
    mass_given: bool,
}

impl From<AircraftSpec> for FleetAircraft {
    fn from(spec: AircraftSpec) -> Self {
        Self {
            spec,
            operating_mass_kg: None,
            max_takeoff_mass_kg: None,
            mass_given: true,
        }
    }
}

impl Default for FleetAircraft {
    fn default() -> Self {
        ea_model::params::presets::efan_aircraft().into()
    }
}

impl std::ops::Deref for FleetAircraft {
    type Target = AircraftSpec;
    fn deref(&self) -> &AircraftSpec {
        &self.spec
    }
}

impl std::ops::DerefMut for FleetAircraft {
    fn deref_mut(&mut self) -> &mut AircraftSpec {
        &mut self.spec
    }
}

impl FleetAircraft {
    /// Sets the mass split: `operating_mass_kg` (instead of `mass_kg`) and the take-off limit.
    pub fn with_split(mut self, operating_mass_kg: f64, max_takeoff_mass_kg: Option<f64>) -> Self {
        self.spec.mass_kg = operating_mass_kg;
        self.operating_mass_kg = Some(operating_mass_kg);
        self.max_takeoff_mass_kg = max_takeoff_mass_kg;
        self.mass_given = false;
        self
    }

    /// Whether the file gave both `mass_kg` and `operating_mass_kg`.
    pub(crate) fn both_masses(&self) -> bool {
        self.mass_given && self.operating_mass_kg.is_some()
    }
}

const OPERATING: &str = "operating_mass_kg";
const MTOW: &str = "max_takeoff_mass_kg";

/// The proxy of the `[aircraft]` map handed to [`AircraftSpec`]'s deserializer: it takes the
/// two split keys out (their values keep their TOML spans: they are read by the inner map) and,
/// when `operating_mass_kg` is given and `mass_kg` is not, yields `mass_kg` with its value at
/// the end.
struct Split<'a, M> {
    inner: M,
    operating: &'a mut Option<f64>,
    mtow: &'a mut Option<f64>,
    mass_seen: &'a mut bool,
    injecting: bool,
    injected: bool,
}

enum Key<V> {
    Ours(&'static str),
    Theirs(V),
}

/// The key seed: a split key is kept apart, any other goes to the spec's own seed inside the
/// inner map (so an unknown key is refused where it is written).
struct Peek<'a, K> {
    seed: &'a mut Option<K>,
    mass_seen: &'a mut bool,
}

impl<'de, K: DeserializeSeed<'de>> DeserializeSeed<'de> for Peek<'_, K> {
    type Value = Key<K::Value>;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        let key = String::deserialize(d)?;
        match key.as_str() {
            OPERATING => return Ok(Key::Ours(OPERATING)),
            MTOW => return Ok(Key::Ours(MTOW)),
            "mass_kg" => *self.mass_seen = true,
            _ => {}
        }
        let seed = self
            .seed
            .take()
            .ok_or_else(|| serde::de::Error::custom("internal: key seed used twice"))?;
        let de: serde::de::value::StringDeserializer<D::Error> = key.into_deserializer();
        seed.deserialize(de).map(Key::Theirs)
    }
}

impl<'de, M: MapAccess<'de>> MapAccess<'de> for Split<'_, M> {
    type Error = M::Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, M::Error> {
        let mut seed = Some(seed);
        loop {
            let peek = Peek {
                seed: &mut seed,
                mass_seen: &mut *self.mass_seen,
            };
            match self.inner.next_key_seed(peek)? {
                Some(Key::Theirs(v)) => return Ok(Some(v)),
                Some(Key::Ours(k)) => {
                    let v: f64 = self.inner.next_value()?;
                    *(if k == OPERATING {
                        &mut *self.operating
                    } else {
                        &mut *self.mtow
                    }) = Some(v);
                }
                None => {
                    if self.operating.is_some() && !*self.mass_seen && !self.injected {
                        self.injected = true;
                        self.injecting = true;
                        let Some(seed) = seed.take() else {
                            return Ok(None);
                        };
                        let de: serde::de::value::StrDeserializer<M::Error> =
                            "mass_kg".into_deserializer();
                        return seed.deserialize(de).map(Some);
                    }
                    return Ok(None);
                }
            }
        }
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, M::Error> {
        if self.injecting {
            self.injecting = false;
            let v = self.operating.unwrap_or(0.0);
            let de: serde::de::value::F64Deserializer<M::Error> = v.into_deserializer();
            return seed.deserialize(de);
        }
        self.inner.next_value_seed(seed)
    }
}

impl<'de> Deserialize<'de> for FleetAircraft {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = FleetAircraft;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("the [aircraft] table")
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<FleetAircraft, A::Error> {
                let (mut operating, mut mtow, mut mass_seen) = (None, None, false);
                let spec = AircraftSpec::deserialize(MapAccessDeserializer::new(Split {
                    inner: map,
                    operating: &mut operating,
                    mtow: &mut mtow,
                    mass_seen: &mut mass_seen,
                    injecting: false,
                    injected: false,
                }))?;
                Ok(FleetAircraft {
                    spec,
                    operating_mass_kg: operating,
                    max_takeoff_mass_kg: mtow,
                    mass_given: mass_seen,
                })
            }
        }
        d.deserialize_map(V)
    }
}

impl Serialize for FleetAircraft {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        if self.operating_mass_kg.is_none() && self.max_takeoff_mass_kg.is_none() {
            // a file without the split writes exactly what it did before
            return self.spec.serialize(s);
        }
        let mut t = match toml::Value::try_from(&self.spec) {
            Ok(toml::Value::Table(t)) => t,
            _ => return Err(serde::ser::Error::custom("the [aircraft] table")),
        };
        if !self.mass_given {
            t.remove("mass_kg");
        }
        if let Some(v) = self.operating_mass_kg {
            t.insert(OPERATING.into(), toml::Value::Float(v));
        }
        if let Some(v) = self.max_takeoff_mass_kg {
            t.insert(MTOW.into(), toml::Value::Float(v));
        }
        t.serialize(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_split_keys_are_taken_out_and_mass_kg_is_filled_in() {
        let a: FleetAircraft = toml::from_str(
            "wing_area_m2 = 16.0\nair_density_kg_m3 = 1.1\nefficiency = 0.8\ncd0 = 0.03\nk = 0.05\n\
             operating_mass_kg = 1800.0\nmax_takeoff_mass_kg = 2400.0\n",
        )
        .unwrap();
        assert_eq!(a.operating_mass_kg, Some(1800.0));
        assert_eq!(a.max_takeoff_mass_kg, Some(2400.0));
        assert_eq!(a.spec.mass_kg, 1800.0);
        assert!(!a.both_masses());
        // written back without the filled-in mass_kg: it reads the same
        let text = toml::to_string(&a).unwrap();
        assert!(!text.lines().any(|l| l.starts_with("mass_kg")), "{text}");
        let b: FleetAircraft = toml::from_str(&text).unwrap();
        assert_eq!(a, b);
        // an unknown key is still refused, on its own line
        let e = toml::from_str::<FleetAircraft>("mass_kg = 1.0\nwingg = 2.0\n").unwrap_err();
        assert!(e.to_string().contains("wingg"), "{e}");
        assert_eq!(e.span().map(|s| s.start), Some(14), "{e}");
        // without the split, the spec alone
        let c: FleetAircraft = toml::from_str(
            "mass_kg = 600.0\nwing_area_m2 = 16.0\nair_density_kg_m3 = 1.1\nefficiency = 0.8\n\
             cd0 = 0.03\nk = 0.05\n",
        )
        .unwrap();
        assert_eq!(
            toml::to_string(&c).unwrap(),
            toml::to_string(&c.spec).unwrap()
        );
    }

    #[test]
    fn a_type_prices_and_weighs_its_pack() {
        let mut t = BatteryTypeSpec::new("a", "sqrt");
        // 80 Ah × 250 V = 20 kWh
        assert_eq!(t.price_usd(80.0, 250.0, 100.0), 2000.0);
        t.usd_per_kwh = Some(300.0);
        assert_eq!(t.price_usd(80.0, 250.0, 100.0), 6000.0);
        t.pack_usd = Some(5000.0);
        assert_eq!(t.price_usd(80.0, 250.0, 100.0), 5000.0);
        assert_eq!(t.mass_kg(80.0, 250.0), None);
        t.specific_energy_wh_per_kg = Some(200.0);
        assert_eq!(t.mass_kg(80.0, 250.0), Some(100.0));
        t.pack_mass_kg = Some(90.0);
        assert_eq!(t.mass_kg(80.0, 250.0), Some(90.0));
    }
}
