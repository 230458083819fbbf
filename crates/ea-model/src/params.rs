//! Parameter specifications (unit-suffixed, serde) and their validated SI model types.
//!
//! A [`ScenarioSpec`] is what a user writes in a scenario TOML file (or passes as a dict from
//! Python): an `[aircraft]`, a `[battery]` and one or more `[[fade]]` tables. Unknown keys are
//! rejected. [`ScenarioSpec::validate`] turns it into a [`Scenario`] of SI model types, naming the
//! field, the value, its unit and the accepted range on the first problem found.
//!
//! The built-in presets live in [`presets`], each with its provenance.

use serde::{Deserialize, Serialize};

use crate::aero::Aircraft;
pub use crate::battery::{Battery, BatterySpec};
use crate::error::{ModelError, positive};
use crate::fade::Fade;
use crate::pack::{Pack, PackSpec};
use crate::units::{COULOMB_PER_AH, STANDARD_GRAVITY};

/// Heaviest aircraft accepted, kg (an A380 is 5.75·10⁵ kg): a bound that keeps every later
/// power and current finite.
pub const MAX_MASS_KG: f64 = 1e6;

/// Aircraft parameters with units in their names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AircraftSpec {
    /// Take-off mass, kg (weight = mass × standard gravity).
    pub mass_kg: f64,
    /// Wing area `S`, m².
    pub wing_area_m2: f64,
    /// Air density `ρ`, kg/m³.
    pub air_density_kg_m3: f64,
    /// Total system efficiency `η`, in (0, 1].
    pub efficiency: f64,
    /// Parasitic drag coefficient `C_D0`.
    pub cd0: f64,
    /// Induced drag coefficient `K`.
    pub k: f64,
    /// Total rotor disk area `A` for hover, m² (optional; needed by hover segments).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disk_area_m2: Option<f64>,
    /// Hover figure of merit `FM` in (0, 1], electric-to-ideal (optional; with `disk_area_m2`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub figure_of_merit: Option<f64>,
    /// Distributions of these parameters for Monte Carlo runs, by field name
    /// ([`crate::uncertain`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<crate::uncertain::UncertaintyMap>,
}

impl AircraftSpec {
    /// Validates into an SI [`Aircraft`].
    ///
    /// # Errors
    /// The first field that is not physical.
    pub fn validate(&self) -> Result<Aircraft, ModelError> {
        let m = positive("aircraft.mass_kg", self.mass_kg, "kg")?;
        let m = crate::error::in_range("aircraft.mass_kg", m, "kg", 1e-4, MAX_MASS_KG)?;
        let a = Aircraft::new(
            m * STANDARD_GRAVITY,
            self.wing_area_m2,
            self.air_density_kg_m3,
            self.efficiency,
            self.cd0,
            self.k,
        )?;
        match (self.disk_area_m2, self.figure_of_merit) {
            (None, None) => Ok(a),
            (Some(area), Some(fm)) => a.with_hover(area, fm),
            (Some(_), None) | (None, Some(_)) => Err(ModelError::Invalid {
                field: "aircraft.disk_area_m2".into(),
                message: "disk_area_m2 and figure_of_merit go together: give both or neither"
                    .into(),
            }),
        }
    }
}

/// Which of the three fade laws a `[[fade]]` table uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LawKind {
    /// Eq. 11.
    #[serde(rename = "linear")]
    Linear,
    /// Eq. 12.
    #[serde(rename = "sqrt")]
    Sqrt,
    /// Eq. 13.
    #[serde(rename = "sqrt-exp")]
    SqrtExp,
}

/// Longest scenario name accepted, characters.
pub const MAX_NAME_CHARS: usize = 64;

/// A named fade scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FadeSpec {
    /// Scenario name used in every result row: the battery type, e.g. `nmc-a`.
    pub name: String,
    /// A human name of the battery type, e.g. `"Sony-Murata VTC6 18650"` (echoed in JSON
    /// inputs; at most 200 characters, no control characters).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// Its chemistry, e.g. `"NMC"`, `"LFP"`, `"NCA"` (informational, same limits).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chemistry: Option<String>,
    /// The law.
    pub law: LawKind,
    /// `α` at 1C (α1, α2 or α3 of Table 3).
    pub alpha: f64,
    /// `α4` of the `sqrt-exp` law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha_exp: Option<f64>,
    /// `β` of the `sqrt-exp` law, cycles.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beta: Option<f64>,
    /// Calendar fade `a`, fraction of `Q0` per √day: a pack in service `d` days has lost
    /// `a·√d` of its capacity to time alone (default 0, no calendar fade). Only missions that
    /// know the time use it (the fleet simulation, `crates/ea-fleet`); the cycle-by-cycle
    /// lifetime engine ignores it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calendar_per_sqrt_day: Option<f64>,
    /// Internal-resistance growth beside the capacity law,
    /// `resistance = { law = "linear" | "sqrt", alpha = … }` ([`crate::resistance`]); needs the
    /// cell's `[pack] cell_resistance_ohm`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resistance: Option<crate::resistance::ResistanceSpec>,
    /// Distributions of the law's parameters, or a fit's covariance, for Monte Carlo runs
    /// (`[fade.uncertainty]`, [`crate::uncertain`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<crate::uncertain::FadeUncertainty>,
    /// The validity envelope of a fitted law: the flight, C-rate and DOD ranges of its data,
    /// `envelope = { flights = [lo, hi], c_rate = [lo, hi], dod = [lo, hi] }` (each optional).
    /// Studies that fly outside it say so (`ea_sweep::study::envelope_warnings`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub envelope: Option<Envelope>,
}

/// The ranges a fitted fade law was fitted on: outside them the law is an extrapolation.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Envelope {
    /// Flights (or cycles) of the data, `[first, last]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flights: Option<[f64; 2]>,
    /// C-rate of the flights of the data, `[lo, hi]`, 1/h.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c_rate: Option<[f64; 2]>,
    /// Depth of discharge of the flights of the data, `[lo, hi]`, fractions in `[0, 1]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dod: Option<[f64; 2]>,
}

impl Envelope {
    /// Checks every range: finite, non-negative, `lo <= hi`, and a DOD at most 1; `field`
    /// names the table in errors (e.g. `fade[nmc].envelope`).
    ///
    /// # Errors
    /// [`ModelError::Invalid`] naming the key and the values.
    pub fn validate(&self, field: &str) -> Result<Envelope, ModelError> {
        for (key, r, max, unit) in [
            ("flights", self.flights, f64::INFINITY, "flights"),
            ("c_rate", self.c_rate, f64::INFINITY, "1/h"),
            ("dod", self.dod, 1.0, "fraction"),
        ] {
            let Some([lo, hi]) = r else { continue };
            let ok = lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo <= hi && hi <= max;
            if !ok {
                return Err(ModelError::Invalid {
                    field: format!("{field}.{key}"),
                    message: format!(
                        "[{}, {}] {unit}: expected [lo, hi] with 0 <= lo <= hi{}, both finite",
                        crate::error::number(lo),
                        crate::error::number(hi),
                        if max.is_finite() { " <= 1" } else { "" }
                    ),
                });
            }
        }
        Ok(*self)
    }
}

impl FadeSpec {
    /// Validates into a [`Fade`].
    ///
    /// # Errors
    /// Negative or non-finite coefficients, missing `alpha_exp`/`beta` for `sqrt-exp`, or
    /// `alpha_exp`/`beta` given for a law that has none.
    pub fn validate(&self) -> Result<Fade, ModelError> {
        self.calendar()?;
        let field = |f: &str| format!("fade[{}].{f}", self.name);
        let rename = |e: ModelError| match e {
            ModelError::OutOfRange {
                field: f,
                value,
                unit,
                expected,
            } => ModelError::OutOfRange {
                field: field(f.trim_start_matches("fade.")),
                value,
                unit,
                expected,
            },
            other => other,
        };
        if self.name.trim().is_empty() {
            return Err(ModelError::Invalid {
                field: "fade.name".into(),
                message: "must not be empty".into(),
            });
        }
        if self.name.chars().any(char::is_control) || self.name.chars().count() > MAX_NAME_CHARS {
            return Err(ModelError::Invalid {
                field: "fade.name".into(),
                message: format!(
                    "{:?}: a name must be at most {MAX_NAME_CHARS} characters without control \
                     characters (newlines, tabs)",
                    self.name.chars().take(40).collect::<String>()
                ),
            });
        }
        for (key, v) in [("label", &self.label), ("chemistry", &self.chemistry)] {
            if let Some(v) = v
                && (v.chars().any(char::is_control) || v.chars().count() > 200)
            {
                return Err(ModelError::Invalid {
                    field: field(key),
                    message: "must be at most 200 characters without control characters".into(),
                });
            }
        }
        match self.law {
            LawKind::Linear | LawKind::Sqrt => {
                for (key, v) in [("alpha_exp", self.alpha_exp), ("beta", self.beta)] {
                    if v.is_some() {
                        return Err(ModelError::Invalid {
                            field: field(key),
                            message: format!(
                                "only the sqrt-exp law has {key}; law \"{}\" takes just alpha",
                                if self.law == LawKind::Linear {
                                    "linear"
                                } else {
                                    "sqrt"
                                }
                            ),
                        });
                    }
                }
                if self.law == LawKind::Linear {
                    Fade::linear(self.alpha).map_err(rename)
                } else {
                    Fade::sqrt(self.alpha).map_err(rename)
                }
            }
            LawKind::SqrtExp => {
                let missing = |key: &str| ModelError::Invalid {
                    field: field(key),
                    message: "is required by the sqrt-exp law".into(),
                };
                let a4 = self.alpha_exp.ok_or_else(|| missing("alpha_exp"))?;
                let beta = self.beta.ok_or_else(|| missing("beta"))?;
                Fade::sqrt_exp(self.alpha, a4, beta).map_err(rename)
            }
        }
    }
}

impl FadeSpec {
    /// The validated calendar-fade coefficient `a` (fraction of `Q0` per √day; 0 when absent).
    ///
    /// # Errors
    /// A negative or non-finite value.
    pub fn calendar(&self) -> Result<f64, ModelError> {
        match self.calendar_per_sqrt_day {
            None => Ok(0.0),
            Some(a) => crate::error::non_negative(
                &format!("fade[{}].calendar_per_sqrt_day", self.name),
                a,
                "1/√day",
            ),
        }
    }
}

/// A complete scenario file: aircraft, battery and the fade scenarios to compare.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    /// The aircraft.
    pub aircraft: AircraftSpec,
    /// The battery pack.
    pub battery: BatterySpec,
    /// Fade scenarios, compared side by side.
    pub fade: Vec<FadeSpec>,
    /// A voltage-aware pack (cell model × series × parallel). Without it the nominal-voltage
    /// model of Eq. 4 is used.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pack: Option<PackSpec>,
    /// The mission the file is written for (`[mission] kind = …`); a front end's own mission
    /// choice overrides it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mission: Option<crate::mission::MissionSpec>,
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
        }
    }
}

/// A named, validated fade law.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedFade {
    /// Scenario name.
    pub name: String,
    /// The law.
    pub fade: Fade,
    /// The resistance-growth law, if any.
    pub resistance: Option<crate::resistance::ResistanceLaw>,
    /// The validity envelope of the law's data, if recorded.
    pub envelope: Option<Envelope>,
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

impl ScenarioSpec {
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
            fades.push(NamedFade {
                name: f.name.clone(),
                fade: f.validate()?,
                resistance,
                envelope,
            });
        }
        // The uncertainty tables (unknown keys, bad distributions, covariances).
        if self.aircraft.uncertainty.is_some()
            || self.battery.uncertainty.is_some()
            || self.fade.iter().any(|f| f.uncertainty.is_some())
        {
            crate::uncertain::ScenarioSampler::new(self)?;
        }
        Ok(Scenario {
            aircraft,
            battery,
            fades,
            pack,
        })
    }

    /// Keeps only the fade scenarios named in `names` (in that order); `"all"` keeps every one.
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
                            "unknown scenario \"{name}\": expected one of all, {}",
                            known.join(", ")
                        ),
                    });
                }
            }
        }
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

/// Built-in parameter sets, with provenance.
pub mod presets {
    use super::*;

    /// Names of the built-in aircraft presets.
    pub const AIRCRAFT: &[&str] = &["efan"];
    /// Names of the built-in battery presets.
    pub const BATTERIES: &[&str] = &["efan-80ah"];
    /// Names of the built-in fade scenarios.
    pub const FADES: &[&str] = &["linear", "sqrt", "sqrt-exp"];

    fn unknown(kind: &str, name: &str, known: &[&str]) -> ModelError {
        ModelError::Invalid {
            field: kind.into(),
            message: format!(
                "unknown preset \"{name}\": expected one of {}",
                known.join(", ")
            ),
        }
    }

    /// The aircraft preset of that name (see [`AIRCRAFT`]).
    ///
    /// # Errors
    /// An unknown name; the message lists the known ones.
    pub fn aircraft(name: &str) -> Result<AircraftSpec, ModelError> {
        match name {
            "efan" => Ok(efan_aircraft()),
            _ => Err(unknown("aircraft", name, AIRCRAFT)),
        }
    }

    /// The battery preset of that name (see [`BATTERIES`]).
    ///
    /// # Errors
    /// An unknown name; the message lists the known ones.
    pub fn battery(name: &str) -> Result<BatterySpec, ModelError> {
        match name {
            "efan-80ah" => Ok(efan_battery()),
            _ => Err(unknown("battery", name, BATTERIES)),
        }
    }

    /// The fade scenario preset of that name (see [`FADES`]).
    ///
    /// # Errors
    /// An unknown name; the message lists the known ones.
    pub fn fade(name: &str) -> Result<FadeSpec, ModelError> {
        paper_fades()
            .into_iter()
            .find(|f| f.name == name)
            .ok_or_else(|| unknown("fade", name, FADES))
    }

    /// Airbus E-Fan two-seater, Paek, Kim & Raj Table 1 (after Kaptsov & Rodrigues 2017):
    /// W = 600 kgf (taken as 600 kg × standard gravity), S = 10 m², ρ = 1.1 kg/m³, η = 0.68,
    /// C_D0 = 0.025, K = 0.039.
    pub fn efan_aircraft() -> AircraftSpec {
        AircraftSpec {
            mass_kg: 600.0,
            wing_area_m2: 10.0,
            air_density_kg_m3: 1.1,
            efficiency: 0.68,
            cd0: 0.025,
            k: 0.039,
            disk_area_m2: None,
            figure_of_merit: None,
            uncertainty: None,
        }
    }

    /// E-Fan pack, Paek, Kim & Raj Table 2: 288 000 C (80 Ah), 250 V, I_1C = 80 A; end of life at
    /// 80 % SOH (Section 3).
    pub fn efan_battery() -> BatterySpec {
        BatterySpec {
            capacity_ah: 80.0,
            voltage_v: 250.0,
            eol_soh: 0.8,
            one_c_current_a: None,
            uncertainty: None,
        }
    }

    /// The three fade scenarios of Paek, Kim & Raj Table 3 (all at 80 % SOH after ≈ 7000 cycles
    /// at 1C): `linear` (α1 = 2.86e-5), `sqrt` (α2 = 2.41e-3), `sqrt-exp` (α3 = 2.00e-3,
    /// α4 = 3.10e-5, β = 1000).
    pub fn paper_fades() -> Vec<FadeSpec> {
        vec![
            FadeSpec {
                name: "linear".into(),
                label: None,
                chemistry: None,
                law: LawKind::Linear,
                alpha: 2.86e-5,
                alpha_exp: None,
                beta: None,
                calendar_per_sqrt_day: None,
                resistance: None,
                uncertainty: None,
                envelope: None,
            },
            FadeSpec {
                name: "sqrt".into(),
                label: None,
                chemistry: None,
                law: LawKind::Sqrt,
                alpha: 2.41e-3,
                alpha_exp: None,
                beta: None,
                calendar_per_sqrt_day: None,
                resistance: None,
                uncertainty: None,
                envelope: None,
            },
            FadeSpec {
                name: "sqrt-exp".into(),
                label: None,
                chemistry: None,
                law: LawKind::SqrtExp,
                alpha: 2.0e-3,
                alpha_exp: Some(3.1e-5),
                beta: Some(1000.0),
                calendar_per_sqrt_day: None,
                resistance: None,
                uncertainty: None,
                envelope: None,
            },
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
