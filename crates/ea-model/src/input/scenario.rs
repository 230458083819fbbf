//! The scenario file as a whole: [`ScenarioSpec`], its serde form and its validation into a
//! [`Scenario`].

use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::pack::Pack;
use crate::scenario::{NamedFade, Scenario};
use crate::units::COULOMB_PER_AH;

use super::mission::MissionSpec;
use super::presets;
use super::table::AsWritten;
use super::tables::{
    AircraftSpec, BatterySpec, FadeSpec, FadeUncertainty, PackSpec, UncertaintyMap,
};
use super::uncertainty::{Plan, Uncertainty, fade_table};

/// The `[aircraft]` table as written: the spec and its `uncertainty`.
pub type AircraftTable = AsWritten<AircraftSpec, UncertaintyMap>;
/// The `[battery]` table as written: the spec and its `uncertainty`.
pub type BatteryTable = AsWritten<BatterySpec, UncertaintyMap>;
/// A `[[fade]]` table as written: the spec and its `[fade.uncertainty]`.
pub type FadeTable = AsWritten<FadeSpec, FadeUncertainty>;
/// The `[pack]` table as written: the spec and its `uncertainty`.
pub type PackTable = AsWritten<PackSpec, UncertaintyMap>;

/// A complete scenario file: aircraft, battery and the fade scenarios to compare.
///
/// In a file the `uncertainty` tables sit inside the tables they perturb (`[battery]
/// uncertainty = { … }`, `[fade.uncertainty]`); here they are one [`Uncertainty`] table keyed by
/// parameter path. Reading and writing move them between the two places, so a file reads and
/// writes back as it was.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "ScenarioFile", into = "ScenarioFile")]
pub struct ScenarioSpec {
    /// The aircraft.
    pub aircraft: AircraftSpec,
    /// The battery pack.
    pub battery: BatterySpec,
    /// Fade scenarios, compared side by side.
    pub fade: Vec<FadeSpec>,
    /// A voltage-aware pack (cell model × series × parallel). Without it the nominal-voltage
    /// model of Eq. 4 is used.
    pub pack: Option<PackSpec>,
    /// The mission the file is written for (`[mission] kind = …`); a front end's own mission
    /// choice overrides it.
    pub mission: Option<MissionSpec>,
    /// Every distribution of the scenario's parameters for Monte Carlo runs, by parameter path
    /// (the `uncertainty` tables of the file; [`super::uncertainty`]).
    pub uncertainty: Uncertainty,
}

/// A scenario file as written: each table with its `uncertainty` inside.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    aircraft: AircraftTable,
    battery: BatteryTable,
    fade: Vec<FadeTable>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pack: Option<PackTable>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    mission: Option<MissionSpec>,
}

impl From<ScenarioFile> for ScenarioSpec {
    fn from(f: ScenarioFile) -> Self {
        let mut spec = ScenarioSpec {
            aircraft: f.aircraft.spec,
            battery: f.battery.spec,
            fade: Vec::new(),
            pack: None,
            mission: f.mission,
            uncertainty: Uncertainty::default(),
        };
        spec.uncertainty
            .set_table("aircraft", f.aircraft.uncertainty);
        spec.uncertainty.set_table("battery", f.battery.uncertainty);
        spec.set_fade_tables(f.fade);
        spec.set_pack_table(f.pack);
        spec
    }
}

impl From<ScenarioSpec> for ScenarioFile {
    fn from(s: ScenarioSpec) -> Self {
        let u = &s.uncertainty;
        ScenarioFile {
            aircraft: AsWritten {
                uncertainty: u.map_table("aircraft"),
                spec: s.aircraft,
            },
            battery: AsWritten {
                uncertainty: u.map_table("battery"),
                spec: s.battery,
            },
            fade: s
                .fade
                .into_iter()
                .map(|f| AsWritten {
                    uncertainty: u.fade_uncertainty(&f.name),
                    spec: f,
                })
                .collect(),
            pack: s.pack.map(|p| AsWritten {
                uncertainty: u.map_table("pack"),
                spec: p,
            }),
            mission: s.mission,
        }
    }
}

impl Default for ScenarioSpec {
    /// E-Fan aircraft, 80 Ah pack, the three Table 3 scenarios.
    fn default() -> Self {
        Self {
            aircraft: presets::efan_aircraft(),
            battery: presets::efan_battery(),
            fade: presets::paper_fades(),
            pack: None,
            mission: None,
            uncertainty: Uncertainty::default(),
        }
    }
}

impl ScenarioSpec {
    /// Replaces the fade scenarios by `fades` as written, each with its `[fade.uncertainty]`
    /// (the uncertainty of the fades it had is dropped).
    pub fn set_fade_tables(&mut self, fades: Vec<FadeTable>) {
        self.uncertainty
            .retain_tables(|t| !(t.starts_with("fade[") && t.ends_with(']')));
        self.fade = fades
            .into_iter()
            .map(|AsWritten { spec, uncertainty }| {
                if uncertainty.is_some() {
                    self.uncertainty.set_fade_table(&spec.name, uncertainty);
                }
                spec
            })
            .collect();
    }

    /// Replaces the pack by `pack` as written, with its `uncertainty` (`None`: no pack).
    pub fn set_pack_table(&mut self, pack: Option<PackTable>) {
        let (spec, table) = match pack {
            Some(p) => (Some(p.spec), p.uncertainty),
            None => (None, None),
        };
        self.pack = spec;
        self.uncertainty.set_table("pack", table);
    }

    /// Validates every part.
    ///
    /// # Errors
    /// The first unphysical field, an empty fade list, or duplicate scenario names.
    pub fn validate(&self) -> Result<Scenario, ModelError> {
        let aircraft = self.aircraft.validate()?;
        let pack = self.pack.as_ref().map(PackSpec::validate).transpose()?;
        let battery = match &pack {
            // The pack's capacity replaces [battery] capacity_ah.
            Some(p) => BatterySpec {
                capacity_ah: p.capacity_c() / COULOMB_PER_AH,
                ..self.battery.clone()
            }
            .validate()?,
            None => self.battery.validate()?,
        };
        let voltage_eol = pack
            .as_ref()
            .is_some_and(|p| p.cutoff_voltage_v().is_some());
        if battery.eol_soh() == 0.0 && !voltage_eol {
            return Err(ModelError::Invalid {
                field: "battery.eol_soh".into(),
                message: "is required (a fraction in (0, 1)) unless the pack has a \
                          cutoff_voltage_v, whose voltage end of life replaces it"
                    .into(),
            });
        }
        if let Some(m) = &self.mission {
            m.validate()?;
        }
        let charge_rate = self
            .mission
            .as_ref()
            .and_then(MissionSpec::charge)
            .map(|c| c.c_rate);
        if self.fade.is_empty() {
            return Err(ModelError::Invalid {
                field: "fade".into(),
                message: "at least one [[fade]] scenario is required".into(),
            });
        }
        let mut fades = Vec::with_capacity(self.fade.len());
        for f in &self.fade {
            if fades.iter().any(|n: &NamedFade| n.name == f.name) {
                return Err(ModelError::Invalid {
                    field: "fade.name".into(),
                    message: format!("duplicate scenario name \"{}\"", f.name),
                });
            }
            let resistance = match &f.resistance {
                None => None,
                Some(r) => {
                    let field = format!("fade[{}].resistance", f.name);
                    if pack.as_ref().and_then(Pack::cell_resistance_ohm).is_none() {
                        return Err(ModelError::Invalid {
                            field,
                            message: "a resistance law needs the cell's internal resistance: \
                                      set [pack] cell_resistance_ohm (ohm)"
                                .into(),
                        });
                    }
                    Some(r.validate(&field)?)
                }
            };
            let envelope = match &f.envelope {
                None => None,
                Some(e) => Some(e.validate(&format!("fade[{}].envelope", f.name))?),
            };
            let charge = f
                .charge
                .as_ref()
                .map(|c| c.validate(&format!("fade[{}].charge", f.name)))
                .transpose()?;
            // Under a charge, the charge term's factor on every flight's stress, applied once
            // to the law (crate::charge, "Charge stress"): none without either.
            let factor = match (&charge, &charge_rate) {
                (Some(term), Some(c)) => term.factor(*c),
                _ => 1.0,
            };
            fades.push(NamedFade {
                name: f.name.clone(),
                fade: f.validate()?.with_stress_factor(factor),
                resistance: resistance.map(|r| r.with_stress_factor(factor)),
                envelope,
                charge,
            });
        }
        // The uncertainty table (unknown keys, bad distributions, covariances).
        if !self.uncertainty.is_empty() {
            Plan::new(
                &self.uncertainty,
                &self.battery,
                self.pack.as_ref(),
                &self.fade,
            )?;
        }
        Ok(Scenario {
            aircraft,
            battery,
            fades,
            pack,
        })
    }

    /// Keeps only the fade scenarios named in `names` (in that order), with their
    /// uncertainty; `"all"` keeps every one.
    ///
    /// # Errors
    /// A name that is not a scenario of this spec; the message lists the known ones.
    pub fn select_fades(&mut self, names: &[String]) -> Result<(), ModelError> {
        if names.iter().any(|n| n == "all") {
            return Ok(());
        }
        let mut picked = Vec::with_capacity(names.len());
        for name in names {
            match self.fade.iter().find(|f| &f.name == name) {
                Some(f) => {
                    if !picked.iter().any(|p: &FadeSpec| &p.name == name) {
                        picked.push(f.clone())
                    }
                }
                None => {
                    let known: Vec<&str> = self.fade.iter().map(|f| f.name.as_str()).collect();
                    return Err(ModelError::Invalid {
                        field: "scenario".into(),
                        message: format!(
                            "unknown scenario \"{}\": expected one of all, {}",
                            crate::error::clip(name),
                            known.join(", ")
                        ),
                    });
                }
            }
        }
        let kept: Vec<String> = picked.iter().map(|f| fade_table(&f.name)).collect();
        self.uncertainty
            .retain_tables(|t| !t.starts_with("fade[") || kept.iter().any(|k| k == t));
        self.fade = picked;
        Ok(())
    }

    /// Replaces the pack capacity (Ah). A 1C current that was derived from the capacity follows
    /// it; an explicit `one_c_current_a` is kept.
    ///
    /// # Errors
    /// The scenario has a voltage-aware pack, whose capacity is `parallel × cell capacity`.
    pub fn set_capacity_ah(&mut self, capacity_ah: f64) -> Result<(), ModelError> {
        if self.pack.is_some() {
            return Err(ModelError::Invalid {
                field: "capacity_ah".into(),
                message: "cannot be combined with a pack: its capacity is parallel × cell \
                          capacity (change pack.parallel instead)"
                    .into(),
            });
        }
        self.battery.capacity_ah = capacity_ah;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::presets;

    #[test]
    fn default_validates_to_paper_values() {
        let s = ScenarioSpec::default().validate().unwrap();
        assert_eq!(s.battery.capacity_c(), 288_000.0);
        assert_eq!(s.battery.one_c_current_a(), 80.0);
        assert_eq!(s.fades.len(), 3);
        assert!((s.aircraft.weight_n() - 5883.99).abs() < 0.01);
    }

    #[test]
    fn capacity_override_moves_derived_one_c_current() {
        let mut spec = ScenarioSpec::default();
        spec.set_capacity_ah(69.3).unwrap();
        assert_eq!(spec.validate().unwrap().battery.one_c_current_a(), 69.3);
        spec.battery.one_c_current_a = Some(80.0);
        assert_eq!(spec.validate().unwrap().battery.one_c_current_a(), 80.0);
    }

    #[test]
    fn errors_name_field_value_and_range() {
        let mut spec = ScenarioSpec::default();
        spec.battery.eol_soh = 1.2;
        assert_eq!(
            spec.validate().unwrap_err().to_string(),
            "invalid battery.eol_soh = 1.2: expected a finite number in (0, 1)"
        );
        let mut spec = ScenarioSpec::default();
        spec.fade[2].beta = None;
        assert_eq!(
            spec.validate().unwrap_err().to_string(),
            "invalid fade[sqrt-exp].beta: is required by the sqrt-exp law"
        );
        let mut spec = ScenarioSpec::default();
        spec.fade[0].alpha = -1.0;
        assert_eq!(
            spec.validate().unwrap_err().to_string(),
            "invalid fade[linear].alpha = -1 1/cycle: expected a finite number >= 0"
        );
    }

    #[test]
    fn every_advertised_preset_name_is_found() {
        for n in presets::AIRCRAFT {
            presets::aircraft(n).unwrap().validate().unwrap();
        }
        for n in presets::BATTERIES {
            presets::battery(n).unwrap().validate().unwrap();
        }
        for n in presets::FADES {
            assert_eq!(presets::fade(n).unwrap().name, *n);
        }
        assert!(presets::aircraft("cessna").is_err());
        assert_eq!(
            ScenarioSpec::default().aircraft,
            presets::aircraft("efan").unwrap()
        );
    }

    #[test]
    fn a_battery_type_carries_a_human_name_and_chemistry() {
        let mut spec = ScenarioSpec::default();
        spec.fade[1].label = Some("Sony-Murata VTC6 18650".into());
        spec.fade[1].chemistry = Some("NMC".into());
        assert!(spec.validate().is_ok());
        spec.fade[1].label = Some("two\nlines".into());
        let e = spec.validate().unwrap_err().to_string();
        assert!(e.contains("fade[sqrt].label"), "{e}");
    }

    #[test]
    fn calendar_fade_is_validated() {
        let mut spec = ScenarioSpec::default();
        assert_eq!(spec.fade[0].calendar().unwrap(), 0.0);
        spec.fade[0].calendar_per_sqrt_day = Some(1e-3);
        assert_eq!(spec.fade[0].calendar().unwrap(), 1e-3);
        assert!(spec.validate().is_ok());
        for bad in [-1e-3, f64::NAN, f64::INFINITY] {
            spec.fade[0].calendar_per_sqrt_day = Some(bad);
            let e = spec.validate().unwrap_err().to_string();
            assert!(e.contains("fade[linear].calendar_per_sqrt_day"), "{e}");
        }
    }

    #[test]
    fn select_fades_rejects_unknown_names() {
        let mut spec = ScenarioSpec::default();
        let e = spec.select_fades(&["sqrtt".into()]).unwrap_err();
        assert!(e.to_string().contains("unknown scenario \"sqrtt\""), "{e}");
        spec.select_fades(&["sqrt".into(), "linear".into()])
            .unwrap();
        assert_eq!(spec.fade[0].name, "sqrt");
        assert_eq!(spec.fade.len(), 2);
    }
}
