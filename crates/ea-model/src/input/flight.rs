//! What one flight of a mission is, as a user states it (units in the names): the fixed leg
//! (`[mission] kind = "fixed-leg"`) and the constant-power segments (`kind = "segments"`,
//! `[[mission.segment]]`). Plain data with the checks that need no aircraft; the missions are
//! built from them by [`super::MissionSpec::build`] (the segments' powers and durations by
//! [`SegmentsSpec::resolve`], in [`crate::mission::segments`]).

use serde::{Deserialize, Serialize};

use crate::error::{ModelError, positive, positive_in_range};
use crate::mission::dod::{DodPolicy, DodRef};

use super::tables::MAX_NAME_CHARS;

/// Shortest fixed leg accepted, km (1 m). Shorter legs are typos, and their subnormal charges
/// slow the arithmetic by orders of magnitude (audit finding F10).
pub const MIN_LEG_KM: f64 = 1e-3;
/// Longest fixed leg accepted, km (a quarter of the Earth's circumference).
pub const MAX_LEG_KM: f64 = 1e4;

fn default_dod_max() -> f64 {
    DodPolicy::PAPER.dod_max()
}

/// The fixed-leg (UAM-like) mission as a user states it, units in the names.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FixedLegSpec {
    /// Length of every flight, km.
    pub leg_km: f64,
    /// Largest depth of discharge a flight may need, fraction in `(0, 1]`.
    #[serde(default = "default_dod_max")]
    pub dod_max: f64,
    /// Reference of the DOD stress factor (`design` or `first-flight`).
    #[serde(default)]
    pub dod_ref: DodRef,
    /// The charge before every flight, `[mission.charge]` ([`crate::charge`]; default none:
    /// every flight starts full and the charge is not modelled). Its energy window bounds the
    /// leg's depth of discharge (see [`crate::mission`], "Fixed leg").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub charge: Option<super::charge::ChargeSpec>,
}

impl Default for FixedLegSpec {
    /// The paper's mission: 50 km legs, DOD at most 50 %, stress referred to the design DOD.
    fn default() -> Self {
        Self {
            leg_km: 50.0,
            dod_max: default_dod_max(),
            dod_ref: DodRef::Design,
            charge: None,
        }
    }
}

impl FixedLegSpec {
    /// Validates the leg and the DOD policy: the leg in metres and the policy.
    ///
    /// # Errors
    /// A leg that is not finite or outside [`MIN_LEG_KM`]`..=`[`MAX_LEG_KM`] km, or a
    /// `dod_max` outside `(0, 1]`. The charge is checked by [`super::MissionSpec::check`].
    pub fn validate(&self) -> Result<(f64, DodPolicy), ModelError> {
        let leg = positive("leg", self.leg_km, "km")?;
        if !(MIN_LEG_KM..=MAX_LEG_KM).contains(&leg) {
            return Err(crate::error::out_of_range(
                "leg",
                leg,
                "km",
                crate::error::Expected::Other(format!(
                    "a leg from {MIN_LEG_KM} km (1 m) to {MAX_LEG_KM} km"
                )),
            ));
        }
        Ok((leg * 1000.0, DodPolicy::new(self.dod_max, self.dod_ref)?))
    }
}

/// Most segments one mission may have.
pub const MAX_SEGMENTS: usize = 64;
/// Longest segment accepted, s (11.6 days).
pub const MAX_SEGMENT_S: f64 = 1e6;
/// Highest segment power accepted, W (1 GW).
pub const MAX_SEGMENT_W: f64 = 1e9;

fn one() -> f64 {
    1.0
}

/// How a segment's power and duration are found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SegmentKind {
    /// `power_w` and `duration_s` given (pack power).
    Power,
    /// Cruise at `speed_kmh` (or the study's speed) over `distance_km`: power from the drag
    /// polar.
    Cruise,
    /// Hover for `duration_s`: power from momentum theory (`[aircraft] disk_area_m2`,
    /// `figure_of_merit`).
    Hover,
}

impl SegmentKind {
    /// `power`, `cruise` or `hover`, as written in a file.
    pub fn as_str(&self) -> &'static str {
        match self {
            SegmentKind::Power => "power",
            SegmentKind::Cruise => "cruise",
            SegmentKind::Hover => "hover",
        }
    }
}

/// One segment as a user states it (`[[mission.segment]]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentSpec {
    /// Name used in results and errors (`takeoff`, `cruise`, `landing`…), unique within the
    /// mission.
    pub name: String,
    /// How power and duration are found; when left out: `power` if `power_w` is given, `cruise`
    /// if `distance_km` is given (`hover` must be stated).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<SegmentKind>,
    /// Electric pack power, W (`power`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub power_w: Option<f64>,
    /// Duration, s (`power`, `hover`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration_s: Option<f64>,
    /// Cruise speed, km/h (`cruise`; the study's speed when left out).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_kmh: Option<f64>,
    /// Cruise distance, km (`cruise`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distance_km: Option<f64>,
}

impl SegmentSpec {
    /// A constant-power segment.
    pub fn power(name: &str, power_w: f64, duration_s: f64) -> Self {
        Self {
            name: name.into(),
            kind: Some(SegmentKind::Power),
            power_w: Some(power_w),
            duration_s: Some(duration_s),
            speed_kmh: None,
            distance_km: None,
        }
    }

    /// The kind, stated or inferred.
    pub fn resolved_kind(&self) -> Option<SegmentKind> {
        self.kind.or(if self.power_w.is_some() {
            Some(SegmentKind::Power)
        } else if self.distance_km.is_some() {
            Some(SegmentKind::Cruise)
        } else {
            None
        })
    }
}

/// The segments mission as a user states it: `[mission] kind = "segments"` with
/// `[[mission.segment]]` tables.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentsSpec {
    /// The segments, flown in order.
    pub segment: Vec<SegmentSpec>,
    /// Largest depth of discharge a flight may need, fraction in `(0, 1]` (default 1).
    #[serde(default = "one")]
    pub dod_max: f64,
    /// Reference of the DOD stress factor (`design`: `dod_max`, default; or `first-flight`).
    #[serde(default)]
    pub dod_ref: DodRef,
    /// Factor on every segment's power (default 1): a sweep of the mission's power level.
    #[serde(default = "one")]
    pub power_scale: f64,
    /// The charge before every flight, `[mission.charge]` ([`crate::charge`]; default none: every
    /// flight starts full and the charge is not modelled).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub charge: Option<super::charge::ChargeSpec>,
    /// Fly every flight of a voltage-aware pack exactly, by the quadrature of its march, with
    /// no table of flights (default false: the table of [`crate::mission::segment_table`],
    /// within its stated 10⁻⁶ bound; the CLI's `--exact`, Python's `exact=True`).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub exact_flights: bool,
}

impl SegmentsSpec {
    /// Checks what can be checked without an aircraft: the segment list, names (each unique:
    /// results name the segment a flight ended in), given powers and durations, the DOD policy
    /// and the power scale.
    ///
    /// # Errors
    /// The first problem, naming `mission.segment[k]` and the field.
    pub fn validate(&self) -> Result<DodPolicy, ModelError> {
        if self.segment.is_empty() || self.segment.len() > MAX_SEGMENTS {
            return Err(ModelError::Invalid {
                field: "mission.segment".into(),
                message: format!(
                    "{} segments: a segments mission needs 1 to {MAX_SEGMENTS} [[mission.segment]] tables",
                    self.segment.len()
                ),
            });
        }
        positive_in_range("mission.power_scale", self.power_scale, "", 1e-6, 1e6)?;
        for (k, s) in self.segment.iter().enumerate() {
            self.check_segment(k, s)?;
        }
        if let Some(c) = &self.charge {
            c.validate()?;
        }
        DodPolicy::new(self.dod_max, self.dod_ref).map_err(|e| match e {
            ModelError::OutOfRange {
                value,
                unit,
                expected,
                ..
            } => ModelError::OutOfRange {
                field: "mission.dod_max".into(),
                value,
                unit,
                expected,
            },
            e => e,
        })
    }

    fn check_segment(&self, k: usize, s: &SegmentSpec) -> Result<(), ModelError> {
        let f = |key: &str| format!("mission.segment[{k}].{key}");
        if s.name.trim().is_empty()
            || s.name.chars().any(char::is_control)
            || s.name.chars().count() > MAX_NAME_CHARS
        {
            return Err(ModelError::Invalid {
                field: f("name"),
                message: format!(
                    "{:?}: a segment name must be 1 to {MAX_NAME_CHARS} characters without \
                     control characters",
                    s.name.chars().take(40).collect::<String>(),
                ),
            });
        }
        // A life names the segment it ended in (`end_segment`): names must tell them apart.
        if let Some(j) = self.segment[..k].iter().position(|o| o.name == s.name) {
            return Err(ModelError::Invalid {
                field: f("name"),
                message: format!(
                    "duplicate segment name {:?} (also mission.segment[{j}]): a life names the \
                     segment it ends in, so every segment needs its own name",
                    s.name
                ),
            });
        }
        let Some(kind) = s.resolved_kind() else {
            return Err(ModelError::Invalid {
                field: f("kind"),
                message: format!(
                    "segment \"{}\" gives neither power_w (a power segment) nor distance_km \
                     (cruise); a hover segment needs kind = \"hover\"",
                    s.name
                ),
            });
        };
        let allowed: &[&str] = match kind {
            SegmentKind::Power => &["power_w", "duration_s"],
            SegmentKind::Cruise => &["speed_kmh", "distance_km"],
            SegmentKind::Hover => &["duration_s"],
        };
        for (key, given) in [
            ("power_w", s.power_w.is_some()),
            ("duration_s", s.duration_s.is_some()),
            ("speed_kmh", s.speed_kmh.is_some()),
            ("distance_km", s.distance_km.is_some()),
        ] {
            if given && !allowed.contains(&key) {
                return Err(ModelError::Invalid {
                    field: f(key),
                    message: format!(
                        "segment \"{}\" is a {} segment, which takes only {}",
                        s.name,
                        kind.as_str(),
                        allowed.join(" and ")
                    ),
                });
            }
        }
        let need = |key: &str, v: Option<f64>| {
            v.ok_or_else(|| ModelError::Invalid {
                field: f(key),
                message: format!(
                    "is required by the {} segment \"{}\"",
                    kind.as_str(),
                    s.name
                ),
            })
        };
        match kind {
            SegmentKind::Power => {
                check_power(&f("power_w"), need("power_w", s.power_w)?)?;
                check_duration(&f("duration_s"), need("duration_s", s.duration_s)?)?;
            }
            SegmentKind::Hover => {
                check_duration(&f("duration_s"), need("duration_s", s.duration_s)?)?;
            }
            SegmentKind::Cruise => {
                positive_in_range(
                    &f("distance_km"),
                    need("distance_km", s.distance_km)?,
                    "km",
                    MIN_LEG_KM,
                    MAX_LEG_KM,
                )?;
                if let Some(v) = s.speed_kmh {
                    positive_in_range(&f("speed_kmh"), v, "km/h", 0.1, 5000.0)?;
                }
            }
        }
        Ok(())
    }

    /// Whether a cruise segment flies at the study's speed (it gives no `speed_kmh`).
    pub fn uses_study_speed(&self) -> bool {
        self.segment
            .iter()
            .any(|s| s.resolved_kind() == Some(SegmentKind::Cruise) && s.speed_kmh.is_none())
    }
}

/// A segment's power, W, in `(0, `[`MAX_SEGMENT_W`]`]` (from 1 nW).
pub(crate) fn check_power(field: &str, p: f64) -> Result<f64, ModelError> {
    positive_in_range(field, p, "W", 1e-9, MAX_SEGMENT_W)
}

/// A segment's duration, s, from 1 ms to [`MAX_SEGMENT_S`].
pub(crate) fn check_duration(field: &str, t: f64) -> Result<f64, ModelError> {
    positive_in_range(field, t, "s", 1e-3, MAX_SEGMENT_S)
}
