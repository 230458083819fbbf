//! The tables of a scenario as a user writes them, units in the names: `[aircraft]`,
//! `[battery]`, `[pack]` and `[[fade]]`. Plain data: each is turned into its validated SI model
//! type by the module of that type ([`AircraftSpec::validate`] in [`crate::aero`],
//! [`BatterySpec::validate`] in [`crate::battery`], [`PackSpec::validate`] in [`crate::pack`],
//! [`FadeSpec::validate`] in [`crate::fade`]), beside the type's private fields. Unknown keys
//! are refused.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::discharge::{CellSpec, RateBehaviour};
use crate::error::ModelError;
use crate::resistance::ResistanceSpec;
use crate::uncertainty::Distribution;

use super::table::{Table, read_alone};

/// Aircraft parameters with units in their names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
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
}

/// Battery pack parameters with units in their names (Paek, Kim & Raj's Table 2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct BatterySpec {
    /// Beginning-of-life capacity `Q0`, Ah.
    pub capacity_ah: f64,
    /// Nominal system voltage `U`, V.
    pub voltage_v: f64,
    /// End-of-life state of health, in (0, 1). May be left out (or 0: no SOH criterion) when the
    /// scenario has a voltage end of life (a pack with `cutoff_voltage_v`).
    #[serde(default)]
    pub eol_soh: f64,
    /// 1C current `I_1C`, A. Defaults to the capacity over one hour.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub one_c_current_a: Option<f64>,
}

/// Default march resolution of a pack flight: one step per second.
pub const DEFAULT_PACK_STEPS_PER_HOUR: u32 = 3600;

fn default_steps() -> u32 {
    DEFAULT_PACK_STEPS_PER_HOUR
}

/// The `[pack]` table of a scenario file: a cell model × cells in series × cells in parallel
/// ([`crate::pack`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct PackSpec {
    /// Cells in series.
    pub series: u32,
    /// Cells in parallel.
    pub parallel: u32,
    /// A built-in cell (`electrify-1300`), or
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell_preset: Option<String>,
    /// a cell file written by `eaplan discharge fit` (resolved by the loader into `cell`,
    /// relative to the scenario file), or
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell_file: Option<String>,
    /// the cell model inline.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell: Option<CellSpec>,
    /// Cell cutoff voltage, V: a flight may not discharge a cell below it. Below the fresh
    /// cell's open-circuit voltage `F(0)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cutoff_voltage_v: Option<f64>,
    /// March steps per hour of flight (default 3600).
    #[serde(default = "default_steps")]
    pub steps_per_hour: u32,
    /// Rate behaviour of the cell model (`auto` or `plain`).
    #[serde(default)]
    pub rate: RateBehaviour,
    /// Internal (DC) resistance of one fresh cell, Ω: the `R0` that a `[[fade]]` resistance
    /// law grows (default: the cell file's `resistance_ohm`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell_resistance_ohm: Option<f64>,
    /// The charge voltage of one cell to which its capacity was measured (the CV voltage of
    /// its capacity check), V: the top of the energy window of `[mission.charge]`
    /// ([`crate::charge`]); required by a charge.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub full_voltage_v: Option<f64>,
    /// The resistance of one fresh cell while it charges, Ω: the one parameter of the charge
    /// time ([`crate::charge`], fitted by `eaplan charge fit`; default: `cell_resistance_ohm`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub charge_resistance_ohm: Option<f64>,
}

impl PackSpec {
    /// A pack `series`S `parallel`P of an inline cell, with defaults.
    pub fn with_cell(series: u32, parallel: u32, cell: CellSpec) -> Self {
        Self {
            cell: Some(cell),
            ..Self::with_preset(series, parallel, None)
        }
    }

    /// A pack `series`S `parallel`P of the built-in cell `preset` (`None`: no cell yet), with
    /// defaults.
    pub fn with_preset(series: u32, parallel: u32, preset: Option<&str>) -> Self {
        Self {
            series,
            parallel,
            cell_preset: preset.map(str::to_string),
            cell_file: None,
            cell: None,
            cutoff_voltage_v: None,
            steps_per_hour: DEFAULT_PACK_STEPS_PER_HOUR,
            rate: RateBehaviour::Auto,
            cell_resistance_ohm: None,
            full_voltage_v: None,
            charge_resistance_ohm: None,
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

impl LawKind {
    /// `linear`, `sqrt` or `sqrt-exp`, as written in a file.
    pub fn as_str(&self) -> &'static str {
        match self {
            LawKind::Linear => "linear",
            LawKind::Sqrt => "sqrt",
            LawKind::SqrtExp => "sqrt-exp",
        }
    }
}

/// Longest scenario name accepted, characters.
pub const MAX_NAME_CHARS: usize = 64;

/// A named fade scenario: the `[[fade]]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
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
    /// know the time use it (the fleet simulation, `crates/ea-fleet`, which also bounds it);
    /// the cycle-by-cycle lifetime engine ignores it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calendar_per_sqrt_day: Option<f64>,
    /// Internal-resistance growth beside the capacity law,
    /// `resistance = { law = "linear" | "sqrt", alpha = … }` ([`crate::resistance`]); needs the
    /// cell's `[pack] cell_resistance_ohm`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resistance: Option<ResistanceSpec>,
    /// The validity envelope of a fitted law: the flight, C-rate and DOD ranges of its data,
    /// `envelope = { flights = [lo, hi], c_rate = [lo, hi], dod = [lo, hi] }` (each optional).
    /// Studies that fly outside it say so (`ea_sweep::study::envelope_warnings`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub envelope: Option<Envelope>,
    /// The charge term, `charge = { k, c_ref, c_rate = [lo, hi] }`: every flight's stress times
    /// `(c_rate / c_ref)^k` under a `[mission.charge]` ([`crate::charge`]; default none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub charge: Option<super::charge::ChargeStressSpec>,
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

/// Distributions of one table's parameters, keyed by the parameter's name: the `uncertainty`
/// table of `[aircraft]`, `[battery]` or `[pack]` as written.
pub type UncertaintyMap = BTreeMap<String, Distribution>;

/// The `uncertainty` table of a `[[fade]]` as written: per-parameter distributions and, for a
/// fitted block, the covariance of the law's parameters or of their logarithms
/// ([`super::uncertainty`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FadeUncertainty {
    /// Distributions by parameter name.
    pub params: UncertaintyMap,
    /// Covariance over the law's parameters (`alpha`; or `alpha, alpha_exp, beta`), of the
    /// parameters (`covariance = …`) or of their logarithms (`log_covariance = …`).
    pub covariance: Option<Covariance>,
}

/// The joint distribution of a fade law's parameters: jointly normal, or jointly log-normal
/// ([`super::uncertainty`]).
#[derive(Debug, Clone, PartialEq)]
pub enum Covariance {
    /// `covariance = [[…]]`: `x = x₀ + L z`, `L Lᵀ` the matrix.
    Normal(Vec<Vec<f64>>),
    /// `log_covariance = [[…]]`: `x = x₀ e^{L z}`, `L Lᵀ` the matrix of `ln x`.
    Log(Vec<Vec<f64>>),
}

/// The key of a fade table's covariance of the parameters.
pub(crate) const COVARIANCE: &str = "covariance";
/// The key of a fade table's covariance of the logarithms of the parameters.
pub(crate) const LOG_COVARIANCE: &str = "log_covariance";

impl Covariance {
    /// The matrix.
    pub fn matrix(&self) -> &[Vec<f64>] {
        match self {
            Covariance::Normal(m) | Covariance::Log(m) => m,
        }
    }

    /// Its key in a `[fade.uncertainty]` table: `covariance` or `log_covariance`.
    pub fn key(&self) -> &'static str {
        match self {
            Covariance::Normal(_) => COVARIANCE,
            Covariance::Log(_) => LOG_COVARIANCE,
        }
    }

    /// Whether the matrix is that of the logarithms.
    pub fn is_log(&self) -> bool {
        matches!(self, Covariance::Log(_))
    }
}

impl From<Vec<Vec<f64>>> for Covariance {
    /// A covariance of the parameters themselves.
    fn from(m: Vec<Vec<f64>>) -> Self {
        Covariance::Normal(m)
    }
}

impl Serialize for FadeUncertainty {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(None)?;
        for (k, v) in &self.params {
            m.serialize_entry(k, v)?;
        }
        if let Some(c) = &self.covariance {
            m.serialize_entry(c.key(), c.matrix())?;
        }
        m.end()
    }
}

impl<'de> Deserialize<'de> for FadeUncertainty {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = FadeUncertainty;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(
                    "a table of parameter = distribution, and optionally covariance or \
                     log_covariance",
                )
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut a: A,
            ) -> Result<FadeUncertainty, A::Error> {
                let mut out = FadeUncertainty::default();
                while let Some(k) = a.next_key::<String>()? {
                    if k == COVARIANCE || k == LOG_COVARIANCE {
                        if out.covariance.is_some() {
                            return Err(serde::de::Error::custom(
                                "give covariance or log_covariance, not both",
                            ));
                        }
                        let m = a.next_value()?;
                        out.covariance = Some(if k == COVARIANCE {
                            Covariance::Normal(m)
                        } else {
                            Covariance::Log(m)
                        });
                    } else {
                        let d = a.next_value::<Distribution>()?;
                        out.params.insert(k, d);
                    }
                }
                Ok(out)
            }
        }
        d.deserialize_map(V)
    }
}

// Read alone, outside a scenario file (a fleet file's tables), a table may carry its
// `uncertainty`: here it is read (so a malformed one is refused) and dropped; a reader that
// draws it reads it with [`super::AsWritten`] (a scenario, and `ea_fleet::FleetSpec`, which
// gathers a fleet file's tables into its `uncertainty` beside this parse).
read_alone!(AircraftSpec, UncertaintyMap);
read_alone!(BatterySpec, UncertaintyMap);
read_alone!(PackSpec, UncertaintyMap);
read_alone!(FadeSpec, FadeUncertainty);

impl Table for AircraftSpec {}
impl Table for BatterySpec {}
impl Table for PackSpec {}
impl Table for FadeSpec {
    /// `[fade.uncertainty]` is written before the envelope, where the field stood before the
    /// uncertainty tables were gathered into one.
    const UNCERTAINTY_BEFORE: Option<&'static str> = Some("envelope");
}
