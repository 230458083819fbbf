//! The turnaround: the charge between a tail's flights, its ground time and the operating day
//! (issue 20, item 4).
//!
//! # The charge of a route
//!
//! A `[[route]]` states its charge with the keys of a scenario's `[mission.charge]`
//! ([`ea_model::charge::ChargeSpec`]), inline: `charge = { c_rate = 2.0, cv_voltage_v = 4.2 }`
//! (a segment route may give it as its mission's `charge` instead; not both). It is validated
//! by the same code as the scenario's, and named `route[i].charge.<key>` in errors. Its time
//! is that of the charge that refills a new pack after one flight of the route (its
//! first-flight charge `q`), by the model its pack has:
//!
//! * **A voltage-aware `[pack]`** with `full_voltage_v` and a charge resistance (the
//!   pack's `charge_resistance_ohm`, else `cell_resistance_ohm`): the CC-CV time of
//!   [`ea_model::charge`] (CC on the rest-voltage curve, the CV tail of the ohmic cell) from the
//!   landing depth `x = x_start + q / (parallel · 3.6)` mAh of one cell. On a segment route the
//!   charge is the mission's `[mission.charge]` (the energy window of a ceiling below
//!   `full_voltage_v` included, [`ea_model::mission::Segments::charge_time`]); on a fixed leg
//!   the route's charge is the leg's `[mission.charge]` likewise: the leg flies from the
//!   charge's energy window (a ceiling below `full_voltage_v`, a partial `to_soc`), as a
//!   scenario's fixed leg does ([`ea_model::mission`], "Fixed leg"), and the same ceilings are
//!   refused in the same words.
//! * **The nominal-voltage pack** (no `[pack]`): it has no cell curve and no resistance, so the
//!   CV tail cannot be computed. **Assumption:** the charge is its CC phase alone,
//!   `t = q / (c_rate · I_1C)` (+ the rests), a lower bound of a CC-CV charge; `cv_voltage_v`
//!   and `cv_cutoff_c` are validated but not used, and the fleet warns once per route
//!   ([`crate::warnings::charge_cc_only`]). The same holds for a `[pack]` without a charge
//!   resistance. A fixed leg's `to_soc` bounds its DOD (`min(dod_max, to_soc)`, as a scenario's
//!   nominal fixed leg); a segment route's `to_soc` needs a `[pack]` (refused without).
//!
//! The charge's time is taken once per group and route, on a new pack, and again at the end of
//! life (below).
//!
//! # Charge wear
//!
//! When the group's battery has a charge term (`[[fade]] charge = { k, c_ref }`,
//! [`ea_model::charge::ChargeStress`]), every flight of a route that charges at `c_rate` (after
//! its base's charger cap, [`crate::chargers`]) has its fade stress multiplied by
//! `(c_rate / c_ref)^k`, on capacity fade and resistance growth alike: the factor is carried by
//! the route's leg ([`ea_model::mission::AnyMission::with_stress_factor`]), so the vector lanes,
//! the `Life` store, the end-of-life state below and `fleet update`'s fade curve all fly it. A
//! group whose routes charge at different rates wears its packs by each flight's own route.
//! This is the scenario's rule (there the factor scales the law once; the same product up to
//! rounding, tested: a fleet at factor `f` against its law's α × `f`, every pack within one
//! flight and the same end reason). A battery without a term is flown without charge wear and
//! warned of once per route ([`crate::warnings::charge_term_absent`]); a rate outside the
//! term's data is warned as an extrapolation ([`crate::warnings::charge_term_extrapolated`]).
//! A route without a charge, and a term at its `c_ref` or with `k = 0`, change nothing.
//!
//! # The aged pack's charge
//!
//! An aged pack charges differently: its resistance has grown (a longer CV tail, an earlier end
//! of CC) and its capacity has faded. The turnaround rows give the charge also at the route's
//! **end-of-life state** (`charge_min_eol`, `turnaround_min_eol`): the state of a pack that
//! flies this route alone, flight after flight, from new to retirement, with the group's fade
//! and resistance laws at their nominal values — its SOH `h` and resistance factor `r` when its
//! life ends (`final_soh`, `final_resistance_factor` of [`ea_model::lifetime::simulate_with`],
//! no calendar fade, no uncertainty draws). The charge is that refilling a flight at that state
//! (or, when it cannot be flown, its last flight), by the same model as the fresh one with
//! the resistance `R_ch + R0 (r − 1)` and the SOH `h`. This is a state the fleet's packs reach
//! on this route, computed from the laws the fleet flies; a pack that shares routes or is
//! retired early by a fleet rule is between the two. Without a resistance law `r = 1`, and a CC-only charge
//! (no cell model) takes the same time at the end of life as new for the same charge.
//!
//! **The rule.** The day is planned on the new pack's turnaround (`per_day` checked, `"max"`
//! resolved, as above): a schedule fits when the fleet's packs are delivered. When the
//! end-of-life turnaround makes the same day overflow its operating day, the answer warns, naming
//! the group, the route, both turnarounds and how many flights fit at the end of life
//! ([`crate::warnings::turnaround_eol`]); the schedule is not refused, because a pack spends its
//! life between the two states and is replaced at the end of it. A fleet whose day fits at the
//! end of life is unchanged, warnings included.
//!
//! # Ground time and the operating day
//!
//! ```text
//! ground time  g = t_charge + ground_min          (route key, min, default 0)
//! flight time  f = the route's first flight on a new pack (distance / speed, or the segments' durations)
//! tail's day     = Σ_entries per_day · (f + g)     ≤ operating_hours_per_day · 3600 s
//! ```
//!
//! `[fleet] operating_hours_per_day` (in (0, 24] h) bounds the day of every group, a
//! `[[group]] operating_hours_per_day` the day of its own tails. Without either the day is not
//! bounded (today's fleets, bit for bit). A schedule beyond the day is refused with one line
//! naming the first flights entry that overflows, its `per_day`, the most the day leaves for it
//! after the entries before it, and the times in min and h. `per_day = "max"` (at most one entry
//! per group, and only with an operating day) flies `⌊(day − Σ other entries) / (f + g)⌋`
//! flights of that route (capped at [`crate::spec::MAX_FLIGHTS_PER_DAY`]); the answer says how
//! many in a warning ([`crate::warnings::per_day_max`]) and in the report's `turnaround` rows,
//! and a day that leaves room for none is refused. The last flight's ground time counts as
//! the others' (the day is `per_day` turnarounds, not `per_day − 1`).
//!
//! The turnaround rule only decides `per_day`: the flights flown are those of the resolved
//! schedule by the rules of the [crate docs](crate), so a fleet whose schedule fits its day is
//! the same fleet, bit for bit, with or without the rule (tested).
//!
//! ```
//! use ea_fleet::turnaround::PerDay;
//! let p: PerDay = serde_json::from_str("\"max\"").unwrap();
//! assert_eq!(p, PerDay::Max);
//! assert_eq!(serde_json::from_str::<PerDay>("6").unwrap().count(), Some(6));
//! ```

use serde::{Deserialize, Serialize};

/// Longest `ground_min` accepted, min (one day).
pub const MAX_GROUND_MIN: f64 = 1440.0;
/// Longest operating day, h.
pub const MAX_OPERATING_HOURS: f64 = 24.0;

/// A flights entry's `per_day`: a count, or `"max"` (as many as the operating day allows).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PerDay {
    /// This many flights per flying day.
    Count(u32),
    /// As many as fit the operating day after the group's other entries.
    Max,
}

impl PerDay {
    /// The count, `None` for `"max"`.
    pub fn count(self) -> Option<u32> {
        match self {
            PerDay::Count(n) => Some(n),
            PerDay::Max => None,
        }
    }
}

impl From<u32> for PerDay {
    fn from(n: u32) -> Self {
        PerDay::Count(n)
    }
}

impl Serialize for PerDay {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            PerDay::Count(n) => s.serialize_u32(*n),
            PerDay::Max => s.serialize_str("max"),
        }
    }
}

impl<'de> Deserialize<'de> for PerDay {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        const WANT: &str = "a whole number of flights per day (0 to 4294967295) or \"max\"";
        impl serde::de::Visitor<'_> for V {
            type Value = PerDay;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(WANT)
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<PerDay, E> {
                u32::try_from(v)
                    .map(PerDay::Count)
                    .map_err(|_| E::invalid_value(serde::de::Unexpected::Unsigned(v), &WANT))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<PerDay, E> {
                u64::try_from(v)
                    .map_err(|_| E::invalid_value(serde::de::Unexpected::Signed(v), &WANT))
                    .and_then(|v| self.visit_u64(v))
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<PerDay, E> {
                if v.fract() == 0.0 && (0.0..=f64::from(u32::MAX)).contains(&v) {
                    Ok(PerDay::Count(v as u32))
                } else {
                    Err(E::invalid_value(serde::de::Unexpected::Float(v), &WANT))
                }
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<PerDay, E> {
                if v == "max" {
                    Ok(PerDay::Max)
                } else {
                    Err(E::invalid_value(
                        serde::de::Unexpected::Str(&ea_io::clip(v)),
                        &WANT,
                    ))
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// One group's route in the operating day: its flight, its charge and its ground time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TurnaroundRow {
    /// Group.
    pub group: String,
    /// Route.
    pub route: String,
    /// Flights of this route per flying day (resolved when the file says `"max"`).
    pub per_day: u32,
    /// Whether `per_day` was `"max"` in the file.
    pub per_day_max: bool,
    /// Flight time of one flight, min.
    pub flight_min: f64,
    /// The charge's CC rate, C (`None`: the route states no charge).
    pub charge_c_rate: Option<f64>,
    /// The charge's CC phase, min (`None`: no charge).
    pub cc_min: Option<f64>,
    /// The charge's CV hold, min (`None`: no charge, or a CC-only charge whose CV tail cannot
    /// be computed: see the module docs).
    pub cv_min: Option<f64>,
    /// The charge with its rests, min (`None`: no charge).
    pub charge_min: Option<f64>,
    /// The same charge at the end of life (module docs, "The aged pack's charge"), min
    /// (`None`: no charge).
    pub charge_min_eol: Option<f64>,
    /// The route's `ground_min`, min.
    pub ground_min: f64,
    /// Ground time of one flight: the charge plus `ground_min`, min.
    pub turnaround_min: f64,
    /// The ground time at the end of life: `charge_min_eol` plus `ground_min`, min (equal to
    /// `turnaround_min` without a charge).
    pub turnaround_min_eol: f64,
    /// Time of one flight and its turnaround, min.
    pub cycle_min: f64,
    /// The group's day: Σ per_day × (flight + ground time) over its routes, h.
    pub day_h: f64,
    /// The group's operating day, h (`None`: not bounded).
    pub operating_hours_per_day: Option<f64>,
}

/// The charge time of one route's flight, s: CC, CV (`None`: not computed, CC only) and rests;
/// with the same charge at the end of life.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ChargeSeconds {
    pub c_rate: f64,
    pub cc_s: f64,
    pub cv_s: Option<f64>,
    pub rest_s: f64,
    /// The charge at the end-of-life state, rests included, s (module docs).
    pub eol_s: f64,
}

impl ChargeSeconds {
    pub fn total_s(&self) -> f64 {
        self.cc_s + self.cv_s.unwrap_or(0.0) + self.rest_s
    }
}

/// The charge after one flight of `leg` on a new pack of scenario `sc` (module docs): by the
/// cell model where the pack has one, else CC only (`cv_s: None`); and at the end-of-life state
/// of a pack flying `leg` with the fade law `fade` (`None`: the new pack's time).
pub(crate) fn charge_seconds(
    sc: &ea_model::params::Scenario,
    leg: &crate::spec::RouteMission,
    charge: &ea_model::charge::Charge,
    fade: Option<&ea_model::params::NamedFade>,
) -> ChargeSeconds {
    use ea_model::mission::AnyMission;
    let q0 = sc.battery.capacity_c();
    let q = leg.first_charge_c(q0);
    // (charge drawn, capacity, resistance factor) → the cell model's time, when it has one
    let cell_time = |q: f64, cap: f64, r: f64| match (leg, &sc.pack) {
        (AnyMission::Segments(_), Some(_)) => leg.charge_time(q, cap, r),
        (_, Some(pack)) => pack.full_voltage_v().and_then(|_| {
            // a fixed leg's own charge when it states one, else the route's on its pack
            let own = ea_model::charge::PackCharge::new(pack, &sc.battery, charge).ok()?;
            own.time(q, cap, r)
        }),
        (_, None) => None,
    };
    let cc_only = |q: f64| q / (charge.c_rate * sc.battery.one_c_current_a());
    let eol = fade.and_then(|f| eol_state(sc, leg, f));
    let eol_s = match (eol, cell_time(q, q0, 1.0)) {
        (Some((q_e, cap_e, r_e)), Some(_)) => cell_time(q_e, cap_e, r_e).map(|t| t.total_s()),
        (Some((q_e, _, _)), None) => Some(cc_only(q_e) + charge.rest_s),
        (None, _) => None,
    };
    let (cc_s, cv_s, rest_s) = match cell_time(q, q0, 1.0) {
        Some(t) => (t.cc_s, Some(t.cv_s), t.rest_s),
        None => (cc_only(q), None, charge.rest_s),
    };
    let fresh_s = cc_s + cv_s.unwrap_or(0.0) + rest_s;
    ChargeSeconds {
        c_rate: charge.c_rate,
        cc_s,
        cv_s,
        rest_s,
        eol_s: eol_s.unwrap_or(fresh_s),
    }
}

/// The end-of-life state of a pack flying `leg` alone with the fade law `fade` (module docs):
/// the charge of a flight at that state, C (when it cannot be flown, the last flight's DOD times
/// the retirement capacity), that capacity, C, and its resistance factor; `None` when no flight
/// is flown.
fn eol_state(
    sc: &ea_model::params::Scenario,
    leg: &crate::spec::RouteMission,
    fade: &ea_model::params::NamedFade,
) -> Option<(f64, f64, f64)> {
    use ea_model::lifetime::{LifetimeOptions, simulate_with};
    let opts = LifetimeOptions::default();
    let s = ea_model::with_law!(&fade.fade, |l| simulate_with(
        &sc.battery,
        l,
        fade.resistance,
        leg,
        &opts,
        None
    ));
    use ea_model::lifetime::{FlightPlan, Mission};
    (s.cycles > 0).then(|| {
        let (cap, r) = (s.final_capacity_c, s.final_resistance_factor);
        // the flight at the retirement state; when it cannot be flown, the last one flown
        let q = match leg.plan_aged(s.cycles, cap, r) {
            FlightPlan::Fly(f) => f.charge_c,
            FlightPlan::Stop(_) => s.last_dod * cap,
        };
        (q, cap, r)
    })
}

/// The ground time of a flight at the end of life, s: its charge's there plus `ground_min`.
pub(crate) fn eol_ground_s(charge: Option<ChargeSeconds>, ground_min: f64) -> f64 {
    charge.map_or(0.0, |c| c.eol_s) + 60.0 * ground_min
}

/// The warning of group `group` whose day, planned on new packs, overflows its operating day of
/// `hours` h at the end of life ([`crate::warnings::turnaround_eol`]; nothing when it fits):
/// `entries` `(flights index, leg, per_day)` with their resolved `counts`, `legs` per leg
/// `(flight s, charge, ground s)`, and `route` the name and `ground_min` of a leg's route.
pub(crate) fn eol_day_warnings<'a>(
    group: &str,
    hours: f64,
    entries: &[(usize, usize, PerDay)],
    counts: &[u64],
    legs: &[(f64, Option<ChargeSeconds>, f64)],
    route: impl Fn(usize) -> (&'a String, f64),
    warnings: &mut Vec<String>,
) {
    let day_s = 3600.0 * hours;
    let eol_cycle = |li: usize| legs[li].0 + eol_ground_s(legs[li].1, route(li).1);
    let eol_day: f64 = entries
        .iter()
        .zip(counts)
        .map(|(e, &n)| n as f64 * eol_cycle(e.1))
        .sum();
    if eol_day <= day_s * (1.0 + 1e-12) {
        return;
    }
    // the leg whose turnaround grows the most, and what fits of it at the end of life
    let Some((k, li)) = entries
        .iter()
        .enumerate()
        .filter(|(k, _)| counts[*k] > 0)
        .map(|(k, e)| (k, e.1))
        .max_by(|a, b| {
            let grow = |li: usize| eol_cycle(li) - (legs[li].0 + legs[li].2);
            grow(a.1).total_cmp(&grow(b.1))
        })
    else {
        return;
    };
    let others = eol_day - counts[k] as f64 * eol_cycle(li);
    let w = crate::warnings::turnaround_eol(
        group,
        route(li).0,
        [
            legs[li].2 / 60.0,
            eol_ground_s(legs[li].1, route(li).1) / 60.0,
        ],
        counts[k],
        fits(day_s - others, eol_cycle(li)),
        [eol_day / 3600.0, hours],
    );
    if !warnings.contains(&w) {
        warnings.push(w);
    }
}

/// The time of a flight of `leg` on a new pack of capacity `q0_c`, s (0 when it cannot fly:
/// checked before).
pub(crate) fn flight_seconds(leg: &crate::spec::RouteMission, q0_c: f64) -> f64 {
    use ea_model::lifetime::{FlightPlan, Mission};
    match leg.plan(1, q0_c) {
        FlightPlan::Fly(f) => f.duration_s,
        FlightPlan::Stop(_) => 0.0,
    }
}

/// Most flights of `cycle_s` each that fit `room_s`, s (`0` when none does; a hair of
/// rounding, 10⁻⁹ of a cycle, is forgiven).
pub(crate) fn fits(room_s: f64, cycle_s: f64) -> u64 {
    if room_s <= 0.0 || cycle_s <= 0.0 {
        return 0;
    }
    (room_s / cycle_s + 1e-9).floor().min(u64::MAX as f64) as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn per_day_reads_a_count_or_max_and_refuses_anything_else_in_words() {
        let t: toml::Table = toml::from_str("a = 3\nb = \"max\"\n").unwrap();
        let a: PerDay = t["a"].clone().try_into().unwrap();
        let b: PerDay = t["b"].clone().try_into().unwrap();
        assert_eq!((a, b), (PerDay::Count(3), PerDay::Max));
        for bad in ["-1", "\"most\"", "2.5", "5000000000"] {
            let e = serde_json::from_str::<PerDay>(bad).unwrap_err().to_string();
            assert!(e.contains("\"max\""), "{bad}: {e}");
        }
        assert_eq!(serde_json::to_string(&PerDay::Max).unwrap(), "\"max\"");
        assert_eq!(serde_json::to_string(&PerDay::Count(4)).unwrap(), "4");
    }

    #[test]
    fn fits_floors_and_forgives_rounding_only() {
        assert_eq!(fits(3600.0, 600.0), 6);
        assert_eq!(fits(3600.0 - 1e-7, 600.0), 6);
        assert_eq!(fits(3599.0, 600.0), 5);
        assert_eq!(fits(0.0, 600.0), 0);
        assert_eq!(fits(-5.0, 600.0), 0);
    }
}
