//! The fleet file: TOML ⇄ [`FleetSpec`], validated into the plan the simulator runs.
//!
//! Every scenario table (`[aircraft]`, `[battery]`, `[[fade]]`, `[pack]`) is optional and takes
//! the built-in E-Fan defaults when absent. Unknown keys are errors. Every error of a file names
//! the file, line and column of the offending key: `fleet.toml:12:9: group[0].battery = "sqrtt":
//! unknown battery; expected one of linear, sqrt, sqrt-exp`.
//!
//! Limits (refused beyond): the file ≤ [`MAX_FLEET_BYTES`] and a regular file, `years` ≤ [`MAX_YEARS`], total tails ≤ [`MAX_TAILS`], flights per
//! tail and day ≤ [`MAX_FLIGHTS_PER_DAY`], scheduled flights in the horizon ≤
//! [`MAX_SCHEDULED_FLIGHTS`], `lead_time_days` ≤ 365·`years`, `alpha_spread` ≤
//! [`MAX_ALPHA_SPREAD`], initial spares ≤ [`MAX_TAILS`], `[spares] shelf_fade_per_year` ≤
//! [`MAX_SHELF_FADE_PER_YEAR`] per year, `max_orders_per_year` ≥ 1, group and route names ≤
//! [`MAX_NAME_CHARS`] characters without control characters, `calendar_per_sqrt_day` ≤
//! [`MAX_CALENDAR_PER_SQRT_DAY`], and every `[cost]` value in a stated range:
//!
//! | key | range |
//! |---|---|
//! | `pack_usd_per_kwh` | 0 … [`MAX_PACK_USD_PER_KWH`] USD/kWh |
//! | `energy_usd_per_kwh` | 0 … [`MAX_ENERGY_USD_PER_KWH`] USD/kWh |
//! | `swap_usd` | 0 … [`MAX_SWAP_USD`] USD |
//! | `hourly_usd` | 0 … [`MAX_HOURLY_USD`] USD/h |
//! | `charge_efficiency` | [`MIN_CHARGE_EFFICIENCY`] … 1 |
//! | `lost_flight_usd` | 0 … [`MAX_LOST_FLIGHT_USD`] USD per flight not flown (default 0) |
//! | `discount_rate` | 0 … [`MAX_DISCOUNT_RATE`] per year (default 0) |

use std::path::Path;

use ea_model::ModelError;
use ea_model::error::positive;
use ea_model::fade::Fade;
use ea_model::mission::{AnyMission, FixedLegSpec, MissionSpec};
use ea_model::mission::{DodPolicy, DodRef};
use ea_model::pack::PackSpec;
use ea_model::params::{Battery, BatterySpec, FadeSpec, MAX_NAME_CHARS, ScenarioSpec, presets};

use crate::products::{BatteryTypeSpec, FleetAircraft};
use crate::turnaround::PerDay;
use ea_model::charge::ChargeSpec;

/// The mission value of one route (today `ea_sweep::uam::Leg`; re-point it here and in
/// [`route_mission`] alone). Besides [`ea_model::lifetime::Mission`] the fleet needs
/// `first_dod(q0_c)`, the DOD of the first flight on a new pack, for validation.
pub type RouteMission = AnyMission;
use serde::{Deserialize, Serialize};

use crate::Error;
use ea_sweep::ConfigError;

/// Largest fleet file read, bytes (16 MiB, as a scenario file: `--config`); only a regular
/// file is read (a directory, FIFO or device such as `/dev/zero` is refused before reading).
pub const MAX_FLEET_BYTES: u64 = ea_sweep::config::MAX_SCENARIO_BYTES;
/// Most years a fleet file may ask for.
pub const MAX_YEARS: u32 = 100;
/// Most tails in one fleet.
pub const MAX_TAILS: u64 = 1_000_000;
/// Most flights one tail may fly per day.
pub const MAX_FLIGHTS_PER_DAY: u64 = 1_000;
/// Most scheduled flights (tails × flying days × flights per day) in one horizon: a bound of
/// the file itself; a run is limited further by the work it implies ([`crate::work`]).
pub const MAX_SCHEDULED_FLIGHTS: u64 = 20_000_000_000;
/// Largest `[fleet] tail_offset`: the place of a tail in the whole fleet (offset + index)
/// keys its packs' variation as a 32-bit number ([`crate::sim::pack_normal`]).
pub const MAX_TAIL_OFFSET: u64 = u32::MAX as u64 - MAX_TAILS;
/// Highest `[cost] pack_usd_per_kwh`, USD/kWh: 100 times the dearest aviation cells of today
/// (≈ 1000 USD/kWh at pack level).
pub const MAX_PACK_USD_PER_KWH: f64 = 1e5;
/// Highest `[cost] energy_usd_per_kwh`, USD/kWh: about 3000 times a retail tariff.
pub const MAX_ENERGY_USD_PER_KWH: f64 = 1e3;
/// Highest `[cost] swap_usd`, USD: ten times a pack of 1 MWh at today's prices.
pub const MAX_SWAP_USD: f64 = 1e7;
/// Highest `[cost] hourly_usd`, USD per aircraft-hour: about 50 times a wide-body airliner's
/// direct operating cost.
pub const MAX_HOURLY_USD: f64 = 1e6;
/// Highest `[cost] lost_flight_usd`, USD per flight: a chartered airliner's flight.
pub const MAX_LOST_FLIGHT_USD: f64 = 1e7;
/// Highest `[cost] discount_rate`, per year (100 %: money doubles every year).
pub const MAX_DISCOUNT_RATE: f64 = 1.0;
/// Lowest `[cost] charge_efficiency` (charger to pack): below 10 % a charger is a heater.
pub const MIN_CHARGE_EFFICIENCY: f64 = 0.1;
/// Highest `[[fade]] calendar_per_sqrt_day` a fleet flies, 1/√day. Lithium-ion cells lose
/// 2–5 % of their capacity in a first year of storage at room temperature, `a ≈ 0.001–0.003`;
/// at 0.05 a pack loses 20 % (the usual end of life) in 16 days and all of it in a year. With
/// the cost ranges above, every figure of a fleet stays finite.
pub const MAX_CALENDAR_PER_SQRT_DAY: f64 = 0.05;
/// Largest σ of the log-normal pack-to-pack factor.
pub const MAX_ALPHA_SPREAD: f64 = 2.0;
/// Highest `[spares] shelf_fade_per_year`, fraction per 365 days: lithium-ion cells stored at
/// room temperature and mid state of charge lose about 1–4 % a year (Keil et al., "Calendar
/// aging of lithium-ion batteries", J. Electrochem. Soc. 163 (2016) A1872); at 50 % a year a
/// pack is spent within the usual 20 % end of life in under six months.
pub const MAX_SHELF_FADE_PER_YEAR: f64 = 0.5;

/// `[fleet]`: the horizon and the DOD policy of every flight.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FleetParams {
    /// Horizon, 365-day years (1 … [`MAX_YEARS`]).
    pub years: u32,
    /// Largest depth of discharge a flight may need, fraction in (0, 1] (default 0.5).
    #[serde(default = "default_dod_max")]
    pub dod_max: f64,
    /// Reference of the DOD stress factor: `design` (default) or `first-flight`.
    #[serde(default)]
    pub dod_ref: DodRef,
    /// Seed of the pack-to-pack variation (default 0).
    #[serde(default)]
    pub seed: u64,
    /// Number of tails that precede this fleet's first tail in a larger fleet (default 0). The
    /// pack-to-pack variation is keyed by the tail's place in the whole fleet, so a fleet split
    /// into parts by group (`eaplan.dask.run_fleet`) draws the same packs as the whole.
    #[serde(default)]
    pub tail_offset: u64,
    /// The operating day of every tail, h in (0, 24] (default: not bounded): a tail's flights
    /// and their ground times must fit it ([`crate::turnaround`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub operating_hours_per_day: Option<f64>,
    /// The calendar date of day 1 of the horizon, ISO `YYYY-MM-DD` (default: none; the plan
    /// counts fleet days only). `eaplan fleet update` needs it to place checks by `date`.
    #[serde(
        default,
        deserialize_with = "crate::calendar::de_start_date",
        skip_serializing_if = "Option::is_none"
    )]
    pub start_date: Option<String>,
}

fn default_dod_max() -> f64 {
    DodPolicy::PAPER.dod_max()
}

fn default_days_per_week() -> u32 {
    7
}

fn default_efficiency() -> f64 {
    1.0
}

/// `[[route]]`: a fixed leg flown at a constant cruise speed (`leg_km` + `speed_kmh`), or a
/// segment mission (`mission = { kind = "segments", segment = [...] }`, the
/// [`ea_model::mission::SegmentsSpec`] of a scenario's `[mission]`; `speed_kmh` then only
/// serves its speed-less cruise segments). Exactly one of the two forms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RouteSpec {
    /// Route name, referred to by `[[group]] flights`.
    pub name: String,
    /// Leg length, km (the fixed-leg form).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leg_km: Option<f64>,
    /// Cruise speed, km/h (required by the fixed-leg form; with `mission`, the speed of cruise
    /// segments that give none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_kmh: Option<f64>,
    /// A segment mission flown every flight of this route (the segments form).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mission: Option<MissionSpec>,
    /// The charge after every flight, the keys of `[mission.charge]`
    /// ([`crate::turnaround`]); a segment route may give it as its mission's `charge` instead.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub charge: Option<ChargeSpec>,
    /// Ground time of every flight besides its charge (passengers, checks), min in
    /// 0 … [`crate::turnaround::MAX_GROUND_MIN`] (default 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub ground_min: f64,
}

impl RouteSpec {
    /// A fixed leg of `leg_km` at `speed_kmh`.
    pub fn fixed_leg(name: impl Into<String>, leg_km: f64, speed_kmh: f64) -> Self {
        Self {
            name: name.into(),
            leg_km: Some(leg_km),
            speed_kmh: Some(speed_kmh),
            mission: None,
            charge: None,
            ground_min: 0.0,
        }
    }

    /// The charge of this route as stated: its `charge`, else its segment mission's.
    pub fn charge_spec(&self) -> Option<&ChargeSpec> {
        self.charge
            .as_ref()
            .or_else(|| self.mission.as_ref().and_then(MissionSpec::charge))
    }

    /// The mission a segment route flies on a voltage-aware pack (`with_pack`): its own, with
    /// the route's `charge` as its `[mission.charge]` (the energy window of the charge); on the
    /// nominal-voltage pack its own.
    pub fn flown_mission(&self, with_pack: bool) -> Option<MissionSpec> {
        let mut m = self.mission.clone()?;
        if with_pack && let (MissionSpec::Segments(s), Some(c)) = (&mut m, &self.charge) {
            s.charge = Some(*c);
        }
        Some(m)
    }

    /// Whether this route flies a segment mission.
    pub fn is_segments(&self) -> bool {
        self.mission.is_some()
    }

    /// The speeds of the cruise segments with a distance of a segment route, km/h: each its own
    /// `speed_kmh`, else the route's (`None` where neither gives one); empty for a fixed leg.
    fn cruise_speeds(&self) -> Vec<Option<f64>> {
        let Some(MissionSpec::Segments(m)) = &self.mission else {
            return Vec::new();
        };
        m.segment
            .iter()
            .filter(|s| is_distance_cruise(s))
            .map(|s| s.speed_kmh.or(self.speed_kmh))
            .collect()
    }

    /// Whether `fleet optimize` can tune this route's cruise speed: a fixed leg, or a segment
    /// mission with a cruise segment over a distance (all of whose distance cruise segments then
    /// fly at the one speed chosen).
    pub fn tunable(&self) -> bool {
        !self.is_segments() || !self.cruise_speeds().is_empty()
    }

    /// The cruise speed the file flies this route at, km/h: a fixed leg's `speed_kmh`; for a
    /// segment route, the speed of its cruise segments with a distance when they share one
    /// (`None` when they differ or it has none).
    pub fn file_speed_kmh(&self) -> Option<f64> {
        if !self.is_segments() {
            return self.speed_kmh;
        }
        let v = self.cruise_speeds();
        let first = (*v.first()?)?;
        v.iter().all(|&x| x == Some(first)).then_some(first)
    }

    /// The speed to show for this route, km/h: [`Self::file_speed_kmh`], else the first distance
    /// cruise segment's, else the route's `speed_kmh`, else 0.
    pub fn shown_speed_kmh(&self) -> f64 {
        self.file_speed_kmh()
            .or_else(|| self.cruise_speeds().into_iter().flatten().next())
            .or(self.speed_kmh)
            .unwrap_or(0.0)
    }
}

/// A cruise segment over a distance (the segments `fleet optimize` gives a speed).
fn is_distance_cruise(s: &ea_model::mission::SegmentSpec) -> bool {
    s.distance_km.is_some()
        && matches!(
            s.resolved_kind(),
            Some(ea_model::mission::SegmentKind::Cruise)
        )
}

/// `m` with every cruise segment over a distance flown at `speed_kmh`.
pub fn with_cruise_speed(m: &MissionSpec, speed_kmh: f64) -> MissionSpec {
    let mut m = m.clone();
    if let MissionSpec::Segments(s) = &mut m {
        for seg in s.segment.iter_mut().filter(|x| is_distance_cruise(x)) {
            seg.speed_kmh = Some(speed_kmh);
        }
    }
    m
}

/// One entry of a group's daily schedule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlightsSpec {
    /// A `[[route]]` name.
    pub route: String,
    /// Flights of this route per flying day, or `"max"`: as many as the operating day allows
    /// ([`crate::turnaround`]).
    pub per_day: PerDay,
}

/// `[[group]]`: identical tails named `<name>-1 … <name>-<tails>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroupSpec {
    /// Group name.
    pub name: String,
    /// Number of tails (aircraft).
    pub tails: u32,
    /// A `[[fade]]` name: the battery every pack of this group is.
    pub battery: String,
    /// Pack capacity, Ah (default: `[battery] capacity_ah`; not with a `[pack]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub capacity_ah: Option<f64>,
    /// The daily schedule, flown in this order.
    pub flights: Vec<FlightsSpec>,
    /// Flying days per week, 0 … 7 (default 7): a tail flies on day `d` when
    /// `(d − 1) mod 7 < days_per_week`.
    #[serde(default = "default_days_per_week")]
    pub days_per_week: u32,
    /// σ of the log-normal factor `exp(σ z)` on every α of each new pack (default 0).
    #[serde(default)]
    pub alpha_spread: f64,
    /// The year its tails enter service, 1 … `[fleet] years` (default 1): they fly from day
    /// `365·(year − 1) + 1`, and their first packs are bought on that day.
    #[serde(default = "first_year", skip_serializing_if = "is_first_year")]
    pub in_service_from_year: u32,
    /// The operating day of this group's tails, h in (0, 24] (default: `[fleet]
    /// operating_hours_per_day`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub operating_hours_per_day: Option<f64>,
    /// The `[[base]]` its tails charge at ([`crate::chargers`]; absent: chargers enough).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<String>,
}

fn first_year() -> u32 {
    1
}

fn is_first_year(y: &u32) -> bool {
    *y == 1
}

/// `[spares]`: a base-stock pool per pack type.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SparesSpec {
    /// Spare packs on the shelf at day 1, for each pack type.
    pub initial: u32,
    /// Days from an order to the arrival of that pack.
    pub lead_time_days: u32,
    /// When a pack is ordered ([crate docs](crate), rule 5): at a retirement (default) or
    /// ahead of a pack's forecast end of life.
    #[serde(default, skip_serializing_if = "Policy::is_default")]
    pub policy: Policy,
    /// With `policy = "forecast"`: days added to the lead time, 0 … 365·years (default 0).
    #[serde(default, skip_serializing_if = "is_zero_u32")]
    pub margin_days: u32,
    /// Calendar fade of a spare pack on the shelf, fraction of its capacity lost per 365 days
    /// of storage, 0 … [`MAX_SHELF_FADE_PER_YEAR`] (default 0: packs on the shelf do not age).
    /// A pack that waited `t` days enters service at SOH `max(0, 1 − shelf_fade_per_year ·
    /// t/365)` ([crate docs](crate), rule 3).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub shelf_fade_per_year: f64,
    /// Most orders placed per 365-day year for each pack type, at least 1 (default: no cap);
    /// orders beyond it wait for the next year ([crate docs](crate), rule 5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_orders_per_year: Option<u32>,
}

/// The procurement policy of `[spares]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Policy {
    /// Every retirement orders one pack (base stock).
    #[default]
    OnRetirement,
    /// A pack whose forecast end of life falls within lead time + margin orders its
    /// replacement then; a retirement not foreseen orders one.
    Forecast,
}

impl Policy {
    fn is_default(&self) -> bool {
        *self == Policy::OnRetirement
    }

    /// Its name in the fleet file: `on-retirement` or `forecast`.
    pub fn name(self) -> &'static str {
        match self {
            Policy::OnRetirement => "on-retirement",
            Policy::Forecast => "forecast",
        }
    }

    /// The policy named `name` (`on-retirement` or `forecast`).
    ///
    /// # Errors
    /// Any other name, as `invalid policy: …` naming the two.
    pub fn from_name(name: &str) -> Result<Self, Error> {
        match name.trim() {
            "on-retirement" => Ok(Policy::OnRetirement),
            "forecast" => Ok(Policy::Forecast),
            other => Err(Error::Invalid {
                field: "policy".into(),
                message: format!(
                    "\"{}\": expected on-retirement or forecast",
                    ea_io::clip(other)
                ),
            }),
        }
    }
}

fn is_zero_u32(x: &u32) -> bool {
    *x == 0
}

/// `[cost]`: money, all 0 by default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CostSpec {
    /// Pack price per kWh of nominal energy, USD/kWh (price = this × Ah × V / 1000).
    #[serde(default)]
    pub pack_usd_per_kwh: f64,
    /// Electricity tariff, USD/kWh at the charger.
    #[serde(default)]
    pub energy_usd_per_kwh: f64,
    /// Charger-to-pack efficiency, in (0, 1] (default 1).
    #[serde(default = "default_efficiency")]
    pub charge_efficiency: f64,
    /// Cost of one pack swap, USD.
    #[serde(default)]
    pub swap_usd: f64,
    /// Cost of an aircraft-hour in the air (crew, maintenance reserve), USD/h.
    #[serde(default)]
    pub hourly_usd: f64,
    /// Cost of a scheduled flight not flown (lost revenue or penalty), USD per flight
    /// (default 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub lost_flight_usd: f64,
    /// Discount rate, fraction per year, for the NPV and the annualised cost (default 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub discount_rate: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

impl Default for CostSpec {
    fn default() -> Self {
        Self {
            pack_usd_per_kwh: 0.0,
            energy_usd_per_kwh: 0.0,
            charge_efficiency: 1.0,
            swap_usd: 0.0,
            hourly_usd: 0.0,
            lost_flight_usd: 0.0,
            discount_rate: 0.0,
        }
    }
}

/// Where a parsed file came from, kept to turn a key path into a file line in errors.
#[derive(Debug, Clone, PartialEq, Default)]
struct Source {
    name: String,
    text: String,
}

/// The engine that flies a fleet's packs in the vector lanes (a run option of every fleet
/// command, [`FleetSpec::engine`]; echoed as JSON `inputs.engine`).
///
/// **The error bound of [`Engine::Jumps`]:** every pack ends for the same reason as under
/// [`Engine::Exact`] (so the same packs are bought), each retired pack's life within ±1 flight
/// of the exact one's (a later pack on the same tail may be installed up to a day later per
/// pack before it). Why: a chunk of packs is advanced over a stretch of days in O(1) per pack
/// (prefix sums of the law's unit decrements and of their squares, `DaySchedule::with_jumps`
/// in `ea_model::lifetime::packs`) only when a lower bound on the capacity after it (all the
/// calendar fade first, the heaviest leg) stays above the level at which any flight could stop,
/// so every stop is flown flight by flight, from a capacity off by the step-controlled rounding
/// of the summed fade; that this moves a stop by at most one flight is tested, not proven:
/// `assert_jumps_agree` on the golden, random (property test) and air-taxi fleets in
/// `crates/ea-fleet/tests/golden.rs`, and the CLI's default against `--exact` on the README's
/// air-taxi fleet and `examples/fleet-chargers` in `cli/tests/fleet.rs`. Groups flown one
/// `Life` per tail (a voltage-aware pack, shelf-aged spares, lives beyond the unit table) step
/// every flight under either engine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Engine {
    /// Jump the stretches of days in which no pack can stop (the default).
    #[default]
    Jumps,
    /// Fly every flight: every pack bit-identical to `ea_model::lifetime::Life::step`.
    Exact,
}

impl Engine {
    /// Its name in the JSON `inputs`: `jumps` or `exact`.
    pub fn name(self) -> &'static str {
        match self {
            Engine::Jumps => "jumps",
            Engine::Exact => "exact",
        }
    }

    /// `Exact` when `exact`, else `Jumps` (the front ends' `--exact` / `exact=`).
    pub fn exact_if(exact: bool) -> Self {
        if exact { Engine::Exact } else { Engine::Jumps }
    }
}

/// A fleet file. Build it with [`FleetSpec::from_toml`] or [`FleetSpec::from_file`] (which
/// validate it), or fill the fields and call [`FleetSpec::validate`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FleetSpec {
    /// The aircraft (default: the E-Fan), with the optional mass split
    /// ([`crate::products`]).
    #[serde(default)]
    pub aircraft: FleetAircraft,
    /// The battery (default: the E-Fan 80 Ah pack).
    #[serde(default = "presets::efan_battery")]
    pub battery: BatterySpec,
    /// The fade scenarios = the batteries groups may use (default: Table 3).
    #[serde(default = "presets::paper_fades")]
    pub fade: Vec<FadeSpec>,
    /// Batteries as products: a fade law with its capacity, price and mass
    /// ([`crate::products`]); a group names one (or a `[[fade]]` directly).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub battery_type: Vec<BatteryTypeSpec>,
    /// A voltage-aware pack (default: the nominal-voltage model).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pack: Option<PackSpec>,
    /// Horizon and DOD policy.
    pub fleet: FleetParams,
    /// The routes.
    pub route: Vec<RouteSpec>,
    /// The groups of identical tails.
    pub group: Vec<GroupSpec>,
    /// The spares pool (absent: a new pack is there the moment it is needed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spares: Option<SparesSpec>,
    /// The bases groups charge at, with their chargers ([`crate::chargers`]; absent: chargers
    /// enough everywhere).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub base: Vec<crate::chargers::BaseSpec>,
    /// Money.
    #[serde(default)]
    pub cost: CostSpec,
    /// A run option, not read from the file (the CLI's `--exact`, Python's `exact=True`): the
    /// engine that flies the vector lanes' packs ([`Engine`]; default [`Engine::Jumps`]).
    #[serde(skip)]
    pub engine: Engine,
    /// A run option, not read from the file: how the vector lanes read each pack's unit
    /// decrement (`ea_model::lifetime::packs::LaneKernel`; every kernel gives the same packs
    /// bit for bit, only the speed differs). Default: the measured choice.
    #[serde(skip)]
    pub lane_kernel: ea_model::lifetime::packs::LaneKernel,
    /// The `uncertainty` tables of `[aircraft]`, `[battery]`, `[pack]` and each `[[fade]]`
    /// (`[fade.uncertainty]`), gathered by parameter path as a scenario gathers them
    /// ([`ea_model::input::Uncertainty`]): what `fleet simulate --draws` samples
    /// ([`crate::montecarlo`]). Read from the file's text by [`FleetSpec::from_toml`] /
    /// [`FleetSpec::from_file`], or from a value by [`FleetSpec::read_uncertainty`]; not
    /// written back by `Serialize` (the tables stay in the file).
    #[serde(skip)]
    pub uncertainty: ea_model::input::Uncertainty,
    #[serde(skip)]
    source: Source,
}

/// The `uncertainty` tables of a fleet, as [`FleetSpec::uncertainty_tables`] echoes them.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct UncertaintyEcho {
    /// `[aircraft] uncertainty`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub aircraft: Option<ea_model::input::UncertaintyMap>,
    /// `[battery] uncertainty`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub battery: Option<ea_model::input::UncertaintyMap>,
    /// `[pack] uncertainty`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pack: Option<ea_model::input::UncertaintyMap>,
    /// Each `[[fade]]`'s `[fade.uncertainty]`, by the fade's name.
    #[serde(skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub fade: std::collections::BTreeMap<String, ea_model::input::FadeUncertainty>,
}

/// The `uncertainty` tables of a fleet file's scenario tables, read beside the fleet's own
/// parse (which reads each table's `uncertainty` to refuse a malformed one, and drops it).
#[derive(Deserialize)]
struct UncertaintyTables {
    #[serde(default)]
    aircraft: Option<ea_model::input::AsWritten<toml::Table, ea_model::input::UncertaintyMap>>,
    #[serde(default)]
    battery: Option<ea_model::input::AsWritten<toml::Table, ea_model::input::UncertaintyMap>>,
    #[serde(default)]
    pack: Option<ea_model::input::AsWritten<toml::Table, ea_model::input::UncertaintyMap>>,
    #[serde(default)]
    fade: Vec<ea_model::input::AsWritten<toml::Table, ea_model::input::FadeUncertainty>>,
}

/// The validated, SI form of a group.
#[derive(Debug, Clone)]
pub(crate) struct GroupPlan {
    pub name: String,
    pub tails: u32,
    /// Index of the group's first tail in fleet order.
    pub first_tail: usize,
    /// Key of the group's first tail for the pack-to-pack variation: `first_tail` plus the
    /// fleet's `tail_offset`.
    pub key_first_tail: u64,
    pub battery: Battery,
    pub fade: Fade,
    pub calendar: f64,
    /// The battery's resistance-growth law, when the group flies a segment route.
    pub resistance: Option<ea_model::resistance::ResistanceLaw>,
    /// Index of the group's battery in the file's `[[fade]]` list (and in `Plan::fades`).
    pub fade_index: usize,
    pub alpha_spread: f64,
    pub days_per_week: u32,
    /// Mission of each flight slot of a flying day, in flying order.
    pub slots: Vec<usize>,
    /// The group's legs, one per route it flies (indexed by `slots`).
    pub legs: Vec<RouteMission>,
    /// The route (index in the file) of each leg.
    pub leg_routes: Vec<usize>,
    /// Pack type (pool) index.
    pub pack_type: usize,
    /// Price of one pack, USD.
    pub price_usd: f64,
    /// The battery's name: a `[[battery_type]]` or `[[fade]]` name.
    pub battery_name: String,
    /// The day its tails enter service (`in_service_from_year`), the first day of a year.
    pub start_day: u32,
    /// The SOH below which its packs retire: `eol_soh`, or higher where a route's first-flight
    /// charge would need more than `dod_max` (`charge / (dod_max · Q0)`); what the forecast
    /// policy extrapolates to.
    pub soh_limit: f64,
    /// How each local tail's learned pack (its first, or the ordinal in
    /// [`GroupPlan::learned_ordinal`]) draws its factor ([`crate::update`]); empty (the plain
    /// rule, `alpha_spread`) unless `fleet update` learned it from checks.
    pub first_pack: Vec<crate::update::FirstPack>,
    /// The ordinal of each local tail's learned pack (`fleet update`: its latest checked pack;
    /// empty or missing: 1, the first pack).
    pub learned_ordinal: Vec<u32>,
    /// A learned pack's factor is divided by this (1; in a draw of `fleet update --draws` the
    /// drawn `[[fade]]`'s α over the nominal α, so that the pack's α is its posterior's and the
    /// law's `[fade.uncertainty]` is not counted twice, [`crate::montecarlo`]).
    pub learned_scale: f64,
    /// Per leg, the time one charge holds a charger, s (CC + CV; 0 without a charge).
    pub charger_s: Vec<f64>,
    /// Flights each tail loses a flying day to its base's charger queue
    /// ([`crate::chargers`]; the group's last slots, gone from `slots`).
    pub queue_lost: u32,
    /// Flying days of one tail in the horizon (from `start_day`).
    pub flying_days: u64,
}

/// A pack type: a battery name with its capacity.
#[derive(Debug, Clone)]
pub(crate) struct PackType {
    /// `<battery> <capacity> Ah`.
    pub name: String,
    pub price_usd: f64,
    /// Its battery's `eol_soh` (the residual value of a shelf-aged pack).
    pub eol_soh: f64,
}

/// A validated fleet, ready to simulate.
#[derive(Debug, Clone)]
pub(crate) struct Plan {
    pub days: u32,
    /// What keys the pack-to-pack variation: `[fleet] seed` and draw 0, or a Monte Carlo
    /// draw's.
    pub keys: crate::sim::Keys,
    pub groups: Vec<GroupPlan>,
    pub types: Vec<PackType>,
    /// `(initial spares, lead time days)`; `None`: instant replacement.
    pub spares: Option<(u32, u32)>,
    /// `policy = "forecast"`: its margin, days.
    pub forecast_margin: Option<u32>,
    /// `[spares] shelf_fade_per_year` (0 without `[spares]`).
    pub shelf_fade_per_year: f64,
    /// `[spares] max_orders_per_year`.
    pub max_orders_per_year: Option<u32>,
    pub cost: CostSpec,
    pub tails: usize,
    /// The validated `[[fade]]` blocks in file order (names and validity envelopes).
    pub fades: Vec<ea_model::params::NamedFade>,
    /// Route names in file order.
    pub routes: Vec<String>,
    /// `[pack] steps_per_hour` of a voltage-aware pack (what a marched segment flight costs).
    pub pack_steps_per_hour: Option<u32>,
    /// What the plan itself warns of (a route flown below the stall speed), in file order.
    pub warnings: Vec<String>,
    /// [`FleetSpec::engine`] is [`Engine::Jumps`]: the vector lanes jump clear stretches of
    /// days.
    pub jumps: bool,
    /// [`FleetSpec::lane_kernel`].
    pub lane_kernel: ea_model::lifetime::packs::LaneKernel,
    /// The turnaround of every group's routes (empty when the file states none).
    pub turnaround: Vec<crate::turnaround::TurnaroundRow>,
    /// One row per `[[base]]` ([`crate::chargers`]; empty without).
    pub bases: Vec<crate::chargers::BaseRow>,
}

impl Plan {
    /// The last flight of the data group `g`'s `[[fade]]` block was fitted on
    /// (`envelope.flights`), flights; `None` when the block does not state it.
    pub fn last_data_flight(&self, g: &GroupPlan) -> Option<f64> {
        self.fades[g.fade_index]
            .envelope
            .as_ref()
            .and_then(|e| e.flights)
            .map(|[_, hi]| hi)
    }

    /// The names of the routes some group flies, in file order.
    pub fn flown_routes(&self) -> Vec<&str> {
        self.routes
            .iter()
            .enumerate()
            .filter(|(r, _)| self.groups.iter().any(|g| g.leg_routes.contains(r)))
            .map(|(_, n)| n.as_str())
            .collect()
    }
}

/// What an optimiser changes: a speed per route, a battery per group and, with `[spares]`,
/// the procurement policy and the initial spares.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Overrides {
    pub speeds_kmh: Vec<f64>,
    /// The battery of each group: an index into [`FleetSpec::battery_names`] (the
    /// `[[battery_type]]` entries, then the `[[fade]]` entries).
    pub batteries: Vec<usize>,
    /// `[spares] policy` (`None`: the file's).
    pub policy: Option<Policy>,
    /// `[spares] initial` (`None`: the file's).
    pub spares_initial: Option<u32>,
}

/// The mission of one route flown by packs of `battery`: the fixed leg of `--mission uam`
/// (nominal voltage, or the voltage-aware pack when the scenario has one). The one place the
/// fleet builds a mission, so the mission value can be re-pointed here alone.
///
/// # Errors
/// A leg or speed that is not finite and positive, or an invalid DOD policy.
pub fn route_mission(
    scenario: &ea_model::params::Scenario,
    leg_km: f64,
    speed_kmh: f64,
    dod_max: f64,
    dod_ref: DodRef,
) -> Result<RouteMission, ModelError> {
    route_mission_charged(scenario, leg_km, speed_kmh, dod_max, dod_ref, None)
}

/// [`route_mission`] flown from the route's `charge` (its energy window, as a scenario's
/// fixed leg with `[mission.charge]`: [`ea_model::mission`]).
///
/// # Errors
/// As [`route_mission`], or a charge the leg's pack refuses.
pub fn route_mission_charged(
    scenario: &ea_model::params::Scenario,
    leg_km: f64,
    speed_kmh: f64,
    dod_max: f64,
    dod_ref: DodRef,
    charge: Option<ChargeSpec>,
) -> Result<RouteMission, ModelError> {
    let speed = ea_model::error::positive("speed", speed_kmh, "km/h")?;
    MissionSpec::FixedLeg(FixedLegSpec {
        leg_km,
        dod_max,
        dod_ref,
        charge,
    })
    .build(scenario, ea_model::units::kmh_to_ms(speed))
}

/// The mission of one segments route: `spec` built for `scenario`, at `speed_kmh` for cruise
/// segments that give no speed of their own (without it, such a segment is an error). Distance
/// per flight is the segments' cruise distance.
///
/// # Errors
/// Invalid segments, or a speed that is not finite and positive.
pub fn segment_route_mission(
    scenario: &ea_model::params::Scenario,
    spec: &MissionSpec,
    speed_kmh: Option<f64>,
) -> Result<RouteMission, ModelError> {
    spec.validate()?;
    match speed_kmh {
        Some(v) => {
            let v = ea_model::error::positive("speed", v, "km/h")?;
            spec.build(scenario, ea_model::units::kmh_to_ms(v))
        }
        None => spec.build_without_speed(scenario),
    }
}

/// A validation failure: the dotted key path (`group[0].flights[1].route`) and the message.
struct KeyError {
    path: Vec<Seg>,
    message: String,
}

#[derive(Clone)]
enum Seg {
    Key(&'static str),
    /// A key named at run time (from a model error's field).
    Name(String),
    Index(usize),
}

fn key_err(path: Vec<Seg>, message: impl Into<String>) -> KeyError {
    KeyError {
        path,
        message: message.into(),
    }
}

fn path_str(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Name(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

use Seg::{Index as I, Key as K};

fn model(path: Vec<Seg>, e: ModelError) -> KeyError {
    key_err(path, e.to_string())
}

/// `e` about the key at `path`, whatever field the model named (e.g. a group's `capacity_ah`,
/// which the model checks as `battery.capacity_ah`): the message names the key the user
/// wrote.
fn model_at(path: Vec<Seg>, e: ModelError) -> KeyError {
    let e = renamed(e, path_str(&path));
    key_err(path, e.to_string())
}

/// `e` about a field of the table at `parent` that the model names by its own dotted path
/// (a route's `mission`: `mission.segment[1].name`): named and located by the full path
/// (`route[0].mission.segment[1].name`).
fn model_in(parent: Vec<Seg>, e: ModelError) -> KeyError {
    let (ModelError::OutOfRange { field, .. } | ModelError::Invalid { field, .. }) = &e;
    let mut path = parent;
    for part in field.split('.') {
        let (key, rest) = part.split_once('[').unwrap_or((part, ""));
        path.push(Seg::Name(key.to_string()));
        for ix in rest.split('[') {
            if let Ok(i) = ix.trim_end_matches(']').parse() {
                path.push(Seg::Index(i));
            }
        }
    }
    model_at(path, e)
}

/// `e` about `[[fade]]` number `i` (the model names it `fade.alpha` or `fade[name].alpha`):
/// named and located as `fade[i].alpha`.
fn fade_error(i: usize, e: ModelError) -> KeyError {
    let (ModelError::OutOfRange { field, .. } | ModelError::Invalid { field, .. }) = &e;
    let rest = match field.strip_prefix("fade") {
        Some(r) if r.starts_with('[') => r.split_once("].").map(|(_, r)| r.to_string()),
        Some(r) => r.strip_prefix('.').map(str::to_string),
        None => None,
    };
    match rest {
        Some(rest) => model_in(vec![K("fade"), I(i)], renamed(e, rest)),
        None => model(vec![K("fade"), I(i)], e),
    }
}

/// `e` with its field named `field`.
fn renamed(e: ModelError, field: String) -> ModelError {
    match e {
        ModelError::OutOfRange {
            value,
            unit,
            expected,
            ..
        } => ModelError::OutOfRange {
            field,
            value,
            unit,
            expected,
        },
        ModelError::Invalid { message, .. } => ModelError::Invalid { field, message },
    }
}

/// An `operating_hours_per_day` in (0, 24] h, when given.
fn check_operating_hours(path: Vec<Seg>, hours: Option<f64>) -> Result<(), KeyError> {
    let Some(h) = hours else { return Ok(()) };
    ea_model::error::check(
        &path_str(&path),
        h,
        "h",
        ea_model::error::Expected::LeftOpen(0.0, crate::turnaround::MAX_OPERATING_HOURS),
    )
    .map(|_| ())
    .map_err(|e| model(path, e))
}

/// `e`, an error of the charge of route `ri` (which [`ChargeSpec::validate`] names
/// `mission.charge.<key>`), named by the key the file wrote: `route[i].charge.<key>` (`own`),
/// else `route[i].mission.charge.<key>`.
fn charge_error(ri: usize, own: bool, e: ModelError) -> KeyError {
    let (ModelError::OutOfRange { field, .. } | ModelError::Invalid { field, .. }) = &e;
    let key = field
        .strip_prefix("mission.charge")
        .unwrap_or(field)
        .trim_start_matches('.')
        .to_string();
    let mut path = vec![K("route"), I(ri)];
    if !own {
        path.push(K("mission"));
    }
    path.push(K("charge"));
    if !key.is_empty() {
        path.push(Seg::Name(key));
    }
    model_at(path, e)
}

fn check_pos(path: Vec<Seg>, v: f64, unit: &'static str) -> Result<f64, KeyError> {
    let name = path_str(&path);
    positive(&name, v, unit).map_err(|e| model(path, e))
}

/// A route or group name: not blank, at most [`MAX_NAME_CHARS`] characters, no control
/// characters (as a `[[fade]]` name): it is printed in tables, CSV and messages.
fn check_name(path: Vec<Seg>, name: &str) -> Result<(), KeyError> {
    if name.trim().is_empty() {
        return Err(key_err(path, "must not be empty"));
    }
    let n = name.chars().count();
    if n > MAX_NAME_CHARS || name.chars().any(char::is_control) {
        return Err(key_err(
            path,
            format!(
                "= \"{}\" ({n} characters): expected a name of at most {MAX_NAME_CHARS} \
                 characters without control characters (newlines, tabs)",
                ea_io::clip(name)
            ),
        ));
    }
    Ok(())
}

/// A name ([`check_name`]) not among the names `before` it of its kind (`what`: "route",
/// "group", …).
fn check_new_name<'a>(
    path: Vec<Seg>,
    name: &str,
    mut before: impl Iterator<Item = &'a str>,
    what: &str,
) -> Result<(), KeyError> {
    check_name(path.clone(), name)?;
    if before.any(|o| o == name) {
        return Err(key_err(path, format!("duplicate {what} name \"{name}\"")));
    }
    Ok(())
}

/// The price of a pack of `battery` at `usd_per_kwh` of nominal energy, USD.
fn price_per_kwh(usd_per_kwh: f64, battery: &Battery) -> f64 {
    usd_per_kwh * battery.capacity_ah() * battery.voltage_v() / 1000.0
}

/// A number for a message (at most 6 decimals, trailing zeros dropped).
use ea_model::error::fmt_short as fmt_num;

/// Seconds as minutes for a message, to 0.1 min.
fn fmt_min(s: f64) -> String {
    fmt_num((s / 6.0).round() / 10.0)
}

/// Seconds as hours for a message, to 0.01 h.
fn fmt_h(s: f64) -> String {
    fmt_num((s / 36.0).round() / 100.0)
}

impl FleetSpec {
    /// Parses and validates a fleet file. `source_name` (a path or `<string>`) is used in error
    /// messages.
    ///
    /// # Errors
    /// [`Error::Config`] naming the file, line and column of the key on any syntax error,
    /// unknown key, wrong type, unknown route or battery name, unphysical value, or a group whose
    /// new pack cannot fly one of its routes within `dod_max`.
    pub fn from_toml(text: &str, source_name: &str) -> Result<Self, Error> {
        let mut spec = Self::parse(text, source_name)?;
        spec.resolve_cell(None)?;
        spec.validate()?;
        Ok(spec)
    }

    /// Reads, parses and validates a fleet file; a `[pack] cell_file` is taken relative to the
    /// file's folder.
    ///
    /// # Errors
    /// As [`FleetSpec::from_toml`], plus a file that cannot be read, is not a regular file or
    /// is larger than [`MAX_FLEET_BYTES`].
    pub fn from_file(path: &Path) -> Result<Self, Error> {
        let name = path.display().to_string();
        let text =
            ea_io::read_regular_to_string(path, "fleet file", MAX_FLEET_BYTES).map_err(|e| {
                Error::Invalid {
                    field: "fleet".into(),
                    message: e.to_string(),
                }
            })?;
        let mut spec = Self::parse(&text, &name)?;
        spec.resolve_cell(path.parent())?;
        spec.validate()?;
        Ok(spec)
    }

    /// A fleet from `value`, a TOML value with the fleet file's schema (e.g. a Python dict);
    /// `source_name` names it in error messages, and a `[pack] cell_file` is taken relative to
    /// the working folder.
    ///
    /// # Errors
    /// As [`FleetSpec::from_toml`], the key named by its path instead of a line.
    pub fn from_value(value: toml::Value, source_name: &str) -> Result<Self, Error> {
        let mut spec: FleetSpec = ea_sweep::config::from_toml_value(value.clone(), source_name)?;
        spec.read_uncertainty(&value);
        spec.resolve_cell(None)?;
        spec.validate()?;
        Ok(spec)
    }

    /// The fleet of `text`: the TOML parsed once into its document tree, which both the fleet
    /// and its `uncertainty` tables are read from.
    fn parse(text: &str, source_name: &str) -> Result<Self, Error> {
        let config = |e: toml::de::Error| {
            let at = e.span().map(|s| s.start);
            let message = parse_message(text, at, e.message());
            Error::Config(ConfigError::at(source_name, text, at, message))
        };
        let root = toml::de::DeTable::parse(text).map_err(config)?;
        let mut spec =
            FleetSpec::deserialize(toml::de::Deserializer::from(root.clone())).map_err(config)?;
        spec.source = Source {
            name: source_name.to_string(),
            text: text.to_string(),
        };
        if let Ok(t) = UncertaintyTables::deserialize(toml::de::Deserializer::from(root)) {
            spec.set_uncertainty_tables(t);
        }
        Ok(spec)
    }

    /// The `uncertainty` tables of [`Self::uncertainty`] as a file writes them, for the JSON
    /// echo of the inputs (`inputs.uncertainty` of `fleet simulate` / `fleet update`): each
    /// table present in the file, by its table (`aircraft`, `battery`, `pack`) or, for a
    /// `[[fade]]`, under `fade` by its name; empty when the file has none.
    pub fn uncertainty_tables(&self) -> UncertaintyEcho {
        let u = &self.uncertainty;
        UncertaintyEcho {
            aircraft: u.map_table("aircraft"),
            battery: u.map_table("battery"),
            pack: u.map_table("pack"),
            fade: self
                .fade
                .iter()
                .filter_map(|f| u.fade_uncertainty(&f.name).map(|t| (f.name.clone(), t)))
                .collect(),
        }
    }

    /// Gathers the `uncertainty` tables of `value` (the fleet file as a TOML value, e.g. a
    /// Python dict) into [`Self::uncertainty`], keyed as a scenario keys them; a `[[fade]]`'s
    /// table goes with the `[[fade]]` at its place in the list. Tables that do not parse are
    /// left out here: the fleet's own parse has refused them already, naming their key.
    pub fn read_uncertainty(&mut self, value: &toml::Value) {
        if let Ok(t) = UncertaintyTables::deserialize(value.clone()) {
            self.set_uncertainty_tables(t);
        }
    }

    /// [`Self::uncertainty`] from the tables read ([`Self::read_uncertainty`]).
    fn set_uncertainty_tables(&mut self, t: UncertaintyTables) {
        let mut sc = scenario_of(self);
        sc.uncertainty = ea_model::input::Uncertainty::default();
        sc.uncertainty
            .set_table("aircraft", t.aircraft.and_then(|a| a.uncertainty));
        sc.uncertainty
            .set_table("battery", t.battery.and_then(|b| b.uncertainty));
        sc.uncertainty
            .set_table("pack", t.pack.and_then(|p| p.uncertainty));
        let fades = self
            .fade
            .iter()
            .cloned()
            .zip(
                t.fade
                    .into_iter()
                    .map(|f| f.uncertainty)
                    .chain(std::iter::repeat_with(|| None)),
            )
            .map(|(spec, uncertainty)| ea_model::input::AsWritten { spec, uncertainty })
            .collect();
        sc.set_fade_tables(fades);
        self.uncertainty = sc.uncertainty;
    }

    /// Loads a `[pack] cell_file` (relative to `base` when given) into the inline cell: for a
    /// spec deserialised from another source (e.g. a Python dict), before [`Self::validate`].
    ///
    /// # Errors
    /// The cell file cannot be read or is not a cell file.
    pub fn resolve_cell(&mut self, base: Option<&Path>) -> Result<(), Error> {
        let mut sc = scenario_of(self);
        ea_sweep::config::resolve_cell_file(&mut sc, base)?;
        self.pack = sc.pack;
        Ok(())
    }

    /// The scenario tables of this file as a [`ScenarioSpec`].
    pub fn scenario(&self) -> ScenarioSpec {
        scenario_of(self)
    }

    /// Days of the horizon (365 × `[fleet] years`).
    pub fn days(&self) -> u32 {
        365 * self.fleet.years
    }

    /// The tail names in fleet order (`<group>-1 … <group>-<tails>`, groups in file order).
    pub fn tail_names(&self) -> Vec<String> {
        self.group
            .iter()
            .flat_map(|g| (1..=g.tails).map(move |i| format!("{}-{i}", g.name)))
            .collect()
    }

    /// Checks everything [`FleetSpec::from_toml`] checks.
    ///
    /// # Errors
    /// As [`FleetSpec::from_toml`]; without a source text the error names the key path only.
    pub fn validate(&self) -> Result<(), Error> {
        self.plan(None).map(|_| ())
    }

    /// Validates into a plan, with optional speed/battery overrides (the optimiser's).
    pub(crate) fn plan(&self, ov: Option<&Overrides>) -> Result<Plan, Error> {
        self.plan_inner(ov).map_err(|e| self.locate(e))
    }

    fn locate(&self, e: KeyError) -> Error {
        let path = path_str(&e.path);
        let message = if e.message.starts_with("invalid ") {
            // A ModelError already names the field: keep its wording.
            e.message
        } else if e.message.starts_with("= ") {
            format!("{path} {}", e.message)
        } else {
            format!("{path}: {}", e.message)
        };
        if self.source.text.is_empty() {
            return Error::Invalid {
                field: "fleet".into(),
                message,
            };
        }
        let at = span_of(&self.source.text, &e.path);
        Error::Config(ConfigError::at(
            &self.source.name,
            &self.source.text,
            at,
            message,
        ))
    }

    fn plan_inner(&self, ov: Option<&Overrides>) -> Result<Plan, KeyError> {
        let frame = self.check_fleet()?;
        self.check_routes(ov)?;
        self.check_charges(&frame)?;
        if self.group.is_empty() {
            return Err(key_err(
                vec![K("group")],
                "at least one [[group]] is required",
            ));
        }
        self.check_cost()?;
        self.check_products()?;
        self.check_bases()?;
        let spares = self
            .check_spares(frame.days)?
            .map(|(n, lead)| (ov.and_then(|o| o.spares_initial).unwrap_or(n), lead));
        let mut tally = Tally::default();
        let mut groups = Vec::with_capacity(self.group.len());
        let mut warnings = Vec::new();
        for gi in 0..self.group.len() {
            groups.push(self.group_plan(gi, ov, &frame, &mut tally, &mut warnings)?);
        }
        let bases = self.resolve_bases(&mut groups);
        warnings.extend(crate::chargers::warnings(&bases));
        if tally.scheduled == 0 {
            return Err(key_err(
                vec![K("group")],
                "the fleet schedules no flight (every group has days_per_week = 0 or per_day = 0 \
                 in every flights entry)",
            ));
        }
        Ok(Plan {
            days: frame.days,
            keys: crate::sim::Keys {
                seed: self.fleet.seed,
                draw: 0,
            },
            groups,
            types: tally.types.into_iter().map(|t| t.2).collect(),
            spares,
            forecast_margin: self
                .spares
                .as_ref()
                .filter(|s| ov.and_then(|o| o.policy).unwrap_or(s.policy) == Policy::Forecast)
                .map(|s| s.margin_days),
            shelf_fade_per_year: self.spares.as_ref().map_or(0.0, |s| s.shelf_fade_per_year),
            max_orders_per_year: self.spares.as_ref().and_then(|s| s.max_orders_per_year),
            cost: self.cost.clone(),
            tails: tally.tails as usize,
            fades: frame.base_sc.fades.clone(),
            routes: self.route.iter().map(|r| r.name.clone()).collect(),
            pack_steps_per_hour: self.pack.as_ref().map(|p| p.steps_per_hour),
            warnings,
            jumps: self.engine == Engine::Jumps,
            lane_kernel: self.lane_kernel,
            turnaround: tally.turnaround,
            bases,
        })
    }

    /// Step 4b: every `[[base]]` has a new name, at least one charger and a positive power.
    fn check_bases(&self) -> Result<(), KeyError> {
        use crate::chargers::MAX_CHARGERS;
        for (i, b) in self.base.iter().enumerate() {
            let bp = |k: &'static str| vec![K("base"), I(i), K(k)];
            let before = self.base[..i].iter().map(|o| o.name.as_str());
            check_new_name(bp("name"), &b.name, before, "base")?;
            if b.chargers == 0 || b.chargers > MAX_CHARGERS {
                return Err(key_err(
                    bp("chargers"),
                    format!(
                        "= {}: expected a whole number of chargers in 1..={MAX_CHARGERS}",
                        b.chargers
                    ),
                ));
            }
            if let Some(p) = b.charger_power_kw {
                check_pos(bp("charger_power_kw"), p, "kW")?;
            }
        }
        Ok(())
    }

    /// The `[[base]]` index of group `gi`'s `base`, `None` without one.
    fn group_base(&self, gi: usize) -> Result<Option<usize>, KeyError> {
        let Some(name) = &self.group[gi].base else {
            return Ok(None);
        };
        match self.base.iter().position(|b| &b.name == name) {
            Some(bi) => Ok(Some(bi)),
            None => {
                let known: Vec<&str> = self.base.iter().map(|b| b.name.as_str()).collect();
                Err(key_err(
                    vec![K("group"), I(gi), K("base")],
                    format!(
                        "= \"{}\": unknown base; expected {}",
                        ea_io::clip(name),
                        if known.is_empty() {
                            "a [[base]] name (the file has none)".to_string()
                        } else {
                            format!("one of {}", known.join(", "))
                        }
                    ),
                ))
            }
        }
    }

    /// Step 6: each base's charger queue ([`crate::chargers`]) takes its groups' late slots
    /// that no longer fit the day; one row per base.
    fn resolve_bases(&self, groups: &mut [GroupPlan]) -> Vec<crate::chargers::BaseRow> {
        use crate::chargers::{BaseRow, QueueGroup, Slot, base_day};
        let mut rows = Vec::with_capacity(self.base.len());
        for (bi, b) in self.base.iter().enumerate() {
            let at: Vec<usize> = (0..groups.len())
                .filter(|&gi| self.group[gi].base.as_deref() == Some(b.name.as_str()))
                .collect();
            let day_s = |gi: usize| {
                self.group[gi]
                    .operating_hours_per_day
                    .or(self.fleet.operating_hours_per_day)
                    .map(|h| 3600.0 * h)
            };
            let hours = at
                .iter()
                .map(|&gi| day_s(gi).map_or(crate::turnaround::MAX_OPERATING_HOURS, |s| s / 3600.0))
                .fold(0.0, f64::max);
            // each leg's flight, and its ground time split about the charger
            let queue: Vec<QueueGroup> = at
                .iter()
                .map(|&gi| {
                    let g = &groups[gi];
                    let q0 = g.battery.capacity_c();
                    let legs: Vec<Slot> = (0..g.legs.len())
                        .map(|li| {
                            let r = &self.route[g.leg_routes[li]];
                            let rests = r
                                .charge_spec()
                                .map_or((0.0, 0.0), |c| (c.rest_before_min, c.rest_after_min));
                            Slot {
                                flight_s: crate::turnaround::flight_seconds(&g.legs[li], q0),
                                before_s: 60.0 * rests.0,
                                charger_s: g.charger_s[li],
                                after_s: 60.0 * (rests.1 + r.ground_min),
                            }
                        })
                        .collect();
                    QueueGroup {
                        tails: g.tails,
                        slots: g.slots.iter().map(|&li| legs[li]).collect(),
                        day_s: day_s(gi),
                    }
                })
                .collect();
            let (day, search_capped) = base_day(&queue, b.chargers);
            let mut row = BaseRow {
                base: b.name.clone(),
                chargers: b.chargers,
                chargers_used: day.chargers,
                charger_power_kw: b.charger_power_kw,
                tails: 0,
                charger_h_per_day: f64::from(b.chargers) * hours,
                charge_h_demanded_per_day: queue
                    .iter()
                    .map(|q| f64::from(q.tails) * q.slots.iter().map(|s| s.charger_s).sum::<f64>())
                    .sum::<f64>()
                    / 3600.0,
                flights_per_day: 0,
                flights_lost_per_day: day.flights_lost(&queue),
                queue_flights_lost_per_day: day.tail_flights_lost(),
                flights_lost: 0,
                charges_per_day: day.charges,
                mean_wait_min: day.wait_mean_s() / 60.0,
                max_wait_min: day.wait_max_s / 60.0,
                search_capped,
            };
            for (&gi, lost) in at.iter().zip(day.group_lost()) {
                let g = &mut groups[gi];
                let tails = u64::from(g.tails);
                row.tails += tails;
                row.flights_per_day += tails * g.slots.len() as u64;
                row.flights_lost += tails * u64::from(lost) * g.flying_days;
                g.slots.truncate(g.slots.len() - lost as usize);
                g.queue_lost = lost;
            }
            debug_assert_eq!(rows.len(), bi);
            rows.push(row);
        }
        rows
    }

    /// Step 2b: every route's `ground_min` and `charge` ([`crate::turnaround`]).
    fn check_charges(&self, frame: &Frame) -> Result<(), KeyError> {
        let pack = frame.base_sc.pack.as_ref();
        for (i, r) in self.route.iter().enumerate() {
            let path = vec![K("route"), I(i), K("ground_min")];
            ea_model::error::in_range(
                &path_str(&path),
                r.ground_min,
                "min",
                0.0,
                crate::turnaround::MAX_GROUND_MIN,
            )
            .map_err(|e| model(path, e))?;
            let own = r.charge.is_some();
            if own && r.mission.as_ref().and_then(MissionSpec::charge).is_some() {
                return Err(key_err(
                    vec![K("route"), I(i), K("charge")],
                    format!(
                        "route \"{}\" states a charge twice, as its charge and as its mission's \
                         charge: give one",
                        r.name
                    ),
                ));
            }
            let Some(spec) = r.charge_spec() else {
                continue;
            };
            let c = spec.validate().map_err(|e| charge_error(i, own, e))?;
            let at = |k: &'static str| {
                let mut p = vec![K("route"), I(i)];
                if !own {
                    p.push(K("mission"));
                }
                p.extend([K("charge"), K(k)]);
                p
            };
            match pack {
                None if spec.to_soc.is_some() && r.is_segments() => {
                    return Err(key_err(
                        at("to_soc"),
                        format!(
                            "= {}: a partial charge needs a voltage-aware [pack] (its state of \
                             charge is a depth on the cell's curve); remove to_soc",
                            fmt_num(c.to_soc)
                        ),
                    ));
                }
                Some(p) if !r.is_segments() => {
                    let Some(full) = p.full_voltage_v() else {
                        return Err(key_err(
                            vec![K("pack"), K("full_voltage_v")],
                            format!(
                                "is required by route \"{}\"'s charge: the charge voltage of one \
                                 cell to which its capacity was measured, V",
                                r.name
                            ),
                        ));
                    };
                    let one_c = frame.base_sc.battery.one_c_current_a() / f64::from(p.parallel());
                    // the leg flies the charge's window, as a scenario's fixed leg does
                    ea_model::charge::CellCharge::new(p.cell(), full, &c, one_c, None)
                        .map_err(|e| charge_error(i, own, e))?;
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// Step 1: `[fleet]` (horizon, DOD policy) and the scenario tables.
    fn check_fleet(&self) -> Result<Frame, KeyError> {
        let f = &self.fleet;
        if f.years == 0 || f.years > MAX_YEARS {
            return Err(key_err(
                vec![K("fleet"), K("years")],
                format!(
                    "= {}: expected a whole number of years in 1..={MAX_YEARS}",
                    f.years
                ),
            ));
        }
        if f.tail_offset > MAX_TAIL_OFFSET {
            return Err(key_err(
                vec![K("fleet"), K("tail_offset")],
                format!(
                    "= {}: expected 0..={MAX_TAIL_OFFSET} (a tail's place in the whole fleet \
                     keys its packs' variation in 32 bits)",
                    f.tail_offset
                ),
            ));
        }
        let policy = DodPolicy::new(f.dod_max, f.dod_ref)
            .map_err(|e| model(vec![K("fleet"), K("dod_max")], e))?;
        check_operating_hours(
            vec![K("fleet"), K("operating_hours_per_day")],
            f.operating_hours_per_day,
        )?;
        if let Some(d) = &f.start_date {
            ea_io::date::parse_date(d)
                .map_err(|m| key_err(vec![K("fleet"), K("start_date")], format!("= {m}")))?;
        }
        // Each [[fade]] alone first, so that an error names its index (`fade[1].alpha`).
        for (i, fs) in self.fade.iter().enumerate() {
            fs.validate().map_err(|e| fade_error(i, e))?;
        }
        let base = scenario_of(self);
        let base_sc = base.validate().map_err(|e| {
            let (ModelError::OutOfRange { field, .. } | ModelError::Invalid { field, .. }) = &e;
            match field.split_once('.') {
                // `battery.capacity_ah`, `aircraft.mass_kg`, `pack.series`: the key it names
                Some((t, _)) if ["aircraft", "battery", "pack"].contains(&t) => {
                    model_in(Vec::new(), e)
                }
                _ => match self
                    .fade
                    .iter()
                    .position(|f| field.starts_with(&format!("fade[{}]", f.name)))
                {
                    Some(i) => fade_error(i, e),
                    None => model(vec![K(scenario_table(field))], e),
                },
            }
        })?;
        for (i, fs) in self.fade.iter().enumerate() {
            let path = || vec![K("fade"), I(i), K("calendar_per_sqrt_day")];
            let a = fs.calendar().map_err(|e| model(path(), e))?;
            ea_model::error::in_range(
                &format!("fade[{}].calendar_per_sqrt_day", fs.name),
                a,
                "1/√day",
                0.0,
                MAX_CALENDAR_PER_SQRT_DAY,
            )
            .map_err(|e| model(path(), e))?;
        }
        Ok(Frame {
            days: 365 * f.years,
            policy,
            base,
            base_sc,
        })
    }

    /// Step 2: every `[[route]]` is one of the two forms, with a name and physical numbers.
    fn check_routes(&self, ov: Option<&Overrides>) -> Result<(), KeyError> {
        if self.route.is_empty() {
            return Err(key_err(
                vec![K("route")],
                "at least one [[route]] is required",
            ));
        }
        for (i, r) in self.route.iter().enumerate() {
            let rp = |k: &'static str| vec![K("route"), I(i), K(k)];
            let before = self.route[..i].iter().map(|o| o.name.as_str());
            check_new_name(rp("name"), &r.name, before, "route")?;
            let forms = "give either leg_km + speed_kmh (a fixed leg) or mission = { kind = \"segments\", segment = [...] }";
            match (r.leg_km, &r.mission) {
                (Some(_), Some(_)) => {
                    return Err(key_err(
                        rp("mission"),
                        format!("route \"{}\" has both leg_km and mission: {forms}", r.name),
                    ));
                }
                (None, None) => {
                    return Err(key_err(
                        rp("name"),
                        format!(
                            "route \"{}\" has neither leg_km nor mission: {forms}",
                            r.name
                        ),
                    ));
                }
                (Some(leg), None) => {
                    check_pos(rp("leg_km"), leg, "km")?;
                    let Some(v) = ov.map(|o| o.speeds_kmh[i]).or(r.speed_kmh) else {
                        return Err(key_err(
                            rp("leg_km"),
                            format!(
                                "route \"{}\": a fixed leg needs speed_kmh (km/h) too",
                                r.name
                            ),
                        ));
                    };
                    check_pos(rp("speed_kmh"), v, "km/h")?;
                }
                (None, Some(m)) => {
                    if !matches!(m, MissionSpec::Segments(_)) {
                        return Err(key_err(
                            rp("mission"),
                            format!(
                                "route \"{}\": mission kind \"{}\" is not a route mission; {forms}",
                                r.name,
                                m.kind_name()
                            ),
                        ));
                    }
                    if let Some(v) = r.speed_kmh {
                        check_pos(rp("speed_kmh"), v, "km/h")?;
                    }
                    m.validate()
                        .map_err(|e| model_in(vec![K("route"), I(i)], e))?;
                }
            }
        }
        Ok(())
    }

    /// Step 3: `[cost]`.
    fn check_cost(&self) -> Result<(), KeyError> {
        let c = &self.cost;
        for (k, v, unit, lo, hi) in [
            (
                "pack_usd_per_kwh",
                c.pack_usd_per_kwh,
                "USD/kWh",
                0.0,
                MAX_PACK_USD_PER_KWH,
            ),
            (
                "energy_usd_per_kwh",
                c.energy_usd_per_kwh,
                "USD/kWh",
                0.0,
                MAX_ENERGY_USD_PER_KWH,
            ),
            ("swap_usd", c.swap_usd, "USD", 0.0, MAX_SWAP_USD),
            ("hourly_usd", c.hourly_usd, "USD/h", 0.0, MAX_HOURLY_USD),
            (
                "lost_flight_usd",
                c.lost_flight_usd,
                "USD per flight",
                0.0,
                MAX_LOST_FLIGHT_USD,
            ),
            (
                "discount_rate",
                c.discount_rate,
                "per year",
                0.0,
                MAX_DISCOUNT_RATE,
            ),
            (
                "charge_efficiency",
                c.charge_efficiency,
                "",
                MIN_CHARGE_EFFICIENCY,
                1.0,
            ),
        ] {
            let path = vec![K("cost"), K(k)];
            ea_model::error::in_range(&path_str(&path), v, unit, lo, hi)
                .map_err(|e| model(path, e))?;
        }
        Ok(())
    }

    /// Step 3b: `[[battery_type]]` and the `[aircraft]` mass split ([`crate::products`]).
    fn check_products(&self) -> Result<(), KeyError> {
        use crate::products as p;
        let a = &self.aircraft;
        let ap = |k: &'static str| vec![K("aircraft"), K(k)];
        if a.both_masses() {
            return Err(key_err(
                ap("mass_kg"),
                format!(
                    "= {} kg and operating_mass_kg = {} kg are both given: give mass_kg (kg, the \
                     take-off mass, pack included) or operating_mass_kg (kg, without the pack, \
                     which each group's battery type adds), not both",
                    fmt_num(a.mass_kg),
                    fmt_num(a.operating_mass_kg.unwrap_or(0.0))
                ),
            ));
        }
        for (k, v) in [
            ("operating_mass_kg", a.operating_mass_kg),
            ("max_takeoff_mass_kg", a.max_takeoff_mass_kg),
        ] {
            if let Some(v) = v {
                let path = ap(k);
                check_pos(path.clone(), v, "kg")?;
                ea_model::error::in_range(&path_str(&path), v, "kg", 0.0, p::MAX_AIRCRAFT_MASS_KG)
                    .map_err(|e| model(path, e))?;
            }
        }
        if let Some(mtow) = a.max_takeoff_mass_kg
            && a.operating_mass_kg.is_none()
            && a.mass_kg > mtow
        {
            return Err(key_err(
                ap("mass_kg"),
                format!(
                    "= {} kg: more than max_takeoff_mass_kg = {} kg",
                    fmt_num(a.mass_kg),
                    fmt_num(mtow)
                ),
            ));
        }
        for (i, t) in self.battery_type.iter().enumerate() {
            let tp = |k: &'static str| vec![K("battery_type"), I(i), K(k)];
            let before = self.battery_type[..i].iter().map(|o| o.name.as_str());
            check_new_name(tp("name"), &t.name, before, "battery type")?;
            if self.fade.iter().any(|f| f.name == t.name) {
                return Err(key_err(
                    tp("name"),
                    format!(
                        "= \"{}\": also a [[fade]] name; a group's battery names one or the \
                         other, so give the type a name of its own",
                        t.name
                    ),
                ));
            }
            if !self.fade.iter().any(|f| f.name == t.fade) {
                let known: Vec<&str> = self.fade.iter().map(|f| f.name.as_str()).collect();
                return Err(key_err(
                    tp("fade"),
                    format!(
                        "= \"{}\": unknown fade law; expected one of the [[fade]] names {}",
                        ea_io::clip(&t.fade),
                        known.join(", ")
                    ),
                ));
            }
            if let Some(c) = t.capacity_ah {
                check_pos(tp("capacity_ah"), c, "Ah")?;
            }
            for (k1, v1, k2, v2) in [
                ("pack_usd", t.pack_usd, "usd_per_kwh", t.usd_per_kwh),
                (
                    "pack_mass_kg",
                    t.pack_mass_kg,
                    "specific_energy_wh_per_kg",
                    t.specific_energy_wh_per_kg,
                ),
            ] {
                if v1.is_some() && v2.is_some() {
                    return Err(key_err(
                        tp(k1),
                        format!("and {k2} are both given: give one of the two"),
                    ));
                }
            }
            for (k, v, unit, lo, hi) in [
                ("pack_usd", t.pack_usd, "USD", 0.0, p::MAX_PACK_USD),
                (
                    "usd_per_kwh",
                    t.usd_per_kwh,
                    "USD/kWh",
                    0.0,
                    MAX_PACK_USD_PER_KWH,
                ),
                (
                    "specific_energy_wh_per_kg",
                    t.specific_energy_wh_per_kg,
                    "Wh/kg",
                    p::MIN_SPECIFIC_ENERGY,
                    p::MAX_SPECIFIC_ENERGY,
                ),
            ] {
                if let Some(v) = v {
                    let path = tp(k);
                    ea_model::error::in_range(&path_str(&path), v, unit, lo, hi)
                        .map_err(|e| model(path, e))?;
                }
            }
            if let Some(m) = t.pack_mass_kg {
                let path = tp("pack_mass_kg");
                check_pos(path.clone(), m, "kg")?;
                ea_model::error::in_range(&path_str(&path), m, "kg", 0.0, p::MAX_PACK_MASS_KG)
                    .map_err(|e| model(path, e))?;
            }
            if a.operating_mass_kg.is_none()
                && (t.pack_mass_kg.is_some() || t.specific_energy_wh_per_kg.is_some())
            {
                let k = if t.pack_mass_kg.is_some() {
                    "pack_mass_kg"
                } else {
                    "specific_energy_wh_per_kg"
                };
                return Err(key_err(
                    tp(k),
                    "a pack's mass enters the aircraft's only with [aircraft] operating_mass_kg \
                     (kg, the aircraft without its pack, instead of mass_kg): give it, or leave \
                     the pack's mass out",
                ));
            }
        }
        Ok(())
    }

    /// Step 4: `[spares]` as `(initial, lead time days)`; `None`: instant replacement.
    fn check_spares(&self, days: u32) -> Result<Option<(u32, u32)>, KeyError> {
        let Some(s) = &self.spares else {
            return Ok(None);
        };
        if u64::from(s.initial) > MAX_TAILS {
            return Err(key_err(
                vec![K("spares"), K("initial")],
                format!("= {}: expected at most {MAX_TAILS} packs", s.initial),
            ));
        }
        if s.margin_days > days {
            return Err(key_err(
                vec![K("spares"), K("margin_days")],
                format!(
                    "= {} days: expected 0..={days} (the horizon)",
                    s.margin_days
                ),
            ));
        }
        if s.margin_days > 0 && s.policy != Policy::Forecast {
            return Err(key_err(
                vec![K("spares"), K("margin_days")],
                format!(
                    "= {} days: a margin applies only to policy = \"forecast\" (ordering ahead \
                     of a pack's forecast end of life)",
                    s.margin_days
                ),
            ));
        }
        let path = vec![K("spares"), K("shelf_fade_per_year")];
        ea_model::error::in_range(
            &path_str(&path),
            s.shelf_fade_per_year,
            "per year",
            0.0,
            MAX_SHELF_FADE_PER_YEAR,
        )
        .map_err(|e| model(path, e))?;
        if s.max_orders_per_year == Some(0) {
            return Err(key_err(
                vec![K("spares"), K("max_orders_per_year")],
                "= 0: expected at least 1 order a year per pack type (leave the key out for no \
                 cap)",
            ));
        }
        if s.lead_time_days > days {
            return Err(key_err(
                vec![K("spares"), K("lead_time_days")],
                format!(
                    "= {} days: expected 0..={days} (the horizon)",
                    s.lead_time_days
                ),
            ));
        }
        Ok(Some((s.initial, s.lead_time_days)))
    }

    /// Step 5, for group `gi`: its fields, its battery and pack, its flights (the legs a new
    /// pack must fly), its share of the schedule and its pack type.
    fn group_plan(
        &self,
        gi: usize,
        ov: Option<&Overrides>,
        frame: &Frame,
        tally: &mut Tally,
        warnings: &mut Vec<String>,
    ) -> Result<GroupPlan, KeyError> {
        let g = &self.group[gi];
        let gp = |k: &'static str| vec![K("group"), I(gi), K(k)];
        let before = self.group[..gi].iter().map(|o| o.name.as_str());
        check_new_name(gp("name"), &g.name, before, "group")?;
        if g.tails == 0 {
            return Err(key_err(gp("tails"), "= 0: expected at least 1 tail"));
        }
        self.group_base(gi)?;
        tally.tails += u64::from(g.tails);
        if tally.tails > MAX_TAILS {
            return Err(key_err(
                gp("tails"),
                format!("the fleet has more than {MAX_TAILS} tails: refused"),
            ));
        }
        if g.days_per_week > 7 {
            return Err(key_err(
                gp("days_per_week"),
                format!("= {}: expected 0..=7", g.days_per_week),
            ));
        }
        let spread = g.alpha_spread;
        if !(spread.is_finite() && (0.0..=MAX_ALPHA_SPREAD).contains(&spread)) {
            return Err(key_err(
                gp("alpha_spread"),
                format!("= {spread}: expected a finite σ in [0, {MAX_ALPHA_SPREAD}] (log-normal)"),
            ));
        }
        let bi = match ov {
            Some(o) => o.batteries[gi],
            None => self.battery_index(gi)?,
        };
        let (product, fade_idx, ty) = self.battery_of(bi);
        let fs = &self.fade[fade_idx];
        let sc = self.group_scenario(gi, bi, frame)?;
        let legs = self.group_legs(gi, ov, frame, &sc, &fs.name, warnings)?;
        tally.turnaround.extend(legs.rows.iter().cloned());
        for &ri in &legs.routes {
            let speeds = self.cruise_speeds_flown(ri, ov);
            if let Some(w) = ea_sweep::study::stall_warning(&sc, &speeds) {
                warnings.push(crate::warnings::route_below_stall(
                    &self.route[ri].name,
                    &g.name,
                    sc.aircraft.weight_n() / ea_model::units::STANDARD_GRAVITY,
                    &w,
                ));
            }
        }
        let days = frame.days;
        let years = self.fleet.years;
        if g.in_service_from_year == 0 || g.in_service_from_year > years {
            return Err(key_err(
                gp("in_service_from_year"),
                format!(
                    "= {}: expected a year of the horizon, 1..={years}",
                    g.in_service_from_year
                ),
            ));
        }
        let start_day = 365 * (g.in_service_from_year - 1) + 1;
        let flying_to = |d: u32| u64::from(d / 7 * g.days_per_week + (d % 7).min(g.days_per_week));
        let flying_days = flying_to(days) - flying_to(start_day - 1);
        let charger_s = legs.charger_s.clone();
        tally.scheduled += u64::from(g.tails) * flying_days * legs.slots.len() as u64;
        if tally.scheduled > MAX_SCHEDULED_FLIGHTS {
            return Err(key_err(
                gp("tails"),
                format!(
                    "the fleet schedules more than {MAX_SCHEDULED_FLIGHTS} flights in the \
                     horizon: refused (split the fleet by group or tail range)"
                ),
            ));
        }
        let battery = sc.battery;
        let q0 = battery.capacity_c();
        let dod_max = frame.policy.dod_max();
        let soh_limit = legs
            .legs
            .iter()
            .map(|l| l.first_charge_c(q0) / (dod_max * q0))
            .fold(battery.eol_soh(), f64::max);
        let price = match ty {
            Some(t) => t.price_usd(
                battery.capacity_ah(),
                battery.voltage_v(),
                self.cost.pack_usd_per_kwh,
            ),
            None => price_per_kwh(self.cost.pack_usd_per_kwh, &battery),
        };
        let pack_type = tally.pack_type(product, &battery, price);
        let price_usd = tally.types[pack_type].2.price_usd;
        let fade = fs
            .validate()
            .map_err(|e| model(vec![K("fade"), I(fade_idx)], e))?;
        let first_tail = tally.tails - u64::from(g.tails);
        Ok(GroupPlan {
            name: g.name.clone(),
            tails: g.tails,
            first_tail: first_tail as usize,
            key_first_tail: first_tail + self.fleet.tail_offset,
            battery,
            fade,
            calendar: fs.calendar_per_sqrt_day.unwrap_or(0.0),
            // resistance growth is flown by segment missions only (the voltage of a fixed
            // leg does not see it)
            resistance: if legs.segment_routes {
                sc.fades
                    .iter()
                    .find(|n| n.name == fs.name)
                    .and_then(|n| n.resistance)
            } else {
                None
            },
            fade_index: fade_idx,
            alpha_spread: spread,
            days_per_week: g.days_per_week,
            slots: legs.slots,
            legs: legs.legs,
            leg_routes: legs.routes,
            pack_type,
            price_usd,
            battery_name: product.to_string(),
            start_day,
            soh_limit,
            first_pack: Vec::new(),
            learned_ordinal: Vec::new(),
            learned_scale: 1.0,
            charger_s,
            queue_lost: 0,
            flying_days,
        })
    }

    /// The scenario of group `gi`'s packs of battery `bi` ([`FleetSpec::battery_names`]): the
    /// file's, with the capacity of the battery type or of the group, and with the mass split the
    /// take-off mass `operating_mass_kg + pack mass` ([`crate::products`]).
    fn group_scenario(
        &self,
        gi: usize,
        bi: usize,
        frame: &Frame,
    ) -> Result<ea_model::params::Scenario, KeyError> {
        let g = &self.group[gi];
        let (name, _, ty) = self.battery_of(bi);
        let ti = bi;
        let cap = match (ty.and_then(|t| t.capacity_ah), g.capacity_ah) {
            (Some(_), Some(c)) => {
                return Err(key_err(
                    vec![K("group"), I(gi), K("capacity_ah")],
                    format!(
                        "= {} Ah: battery type \"{name}\" gives its own capacity_ah; give the \
                         capacity in one place",
                        fmt_num(c)
                    ),
                ));
            }
            (Some(c), None) => Some((c, vec![K("battery_type"), I(ti), K("capacity_ah")])),
            (None, Some(c)) => Some((c, vec![K("group"), I(gi), K("capacity_ah")])),
            (None, None) => None,
        };
        let split = self.aircraft.operating_mass_kg;
        if cap.is_none() && split.is_none() {
            return Ok(frame.base_sc.clone());
        }
        let mut spec = frame.base.clone();
        let mut sc = frame.base_sc.clone();
        if let Some((cap, path)) = cap {
            check_pos(path.clone(), cap, "Ah")?;
            spec.set_capacity_ah(cap)
                .map_err(|e| model_at(path.clone(), e))?;
            sc = spec.validate().map_err(|e| {
                // the capacity is the group's or the type's: name its key, not [battery]'s
                let (ModelError::OutOfRange { field, .. } | ModelError::Invalid { field, .. }) = &e;
                if field == "battery.capacity_ah" {
                    model_at(path.clone(), e)
                } else {
                    model(path.clone(), e)
                }
            })?;
        }
        let Some(operating) = split else {
            return Ok(sc);
        };
        let at = || vec![K("group"), I(gi), K("battery")];
        let (cap_ah, volts) = (sc.battery.capacity_ah(), sc.battery.voltage_v());
        let Some(pack_kg) = ty.and_then(|t| t.mass_kg(cap_ah, volts)) else {
            return Err(key_err(
                at(),
                format!(
                    "= \"{}\": with [aircraft] operating_mass_kg the take-off mass is the \
                     aircraft's plus its pack's, and this battery states no mass: name a \
                     [[battery_type]] with pack_mass_kg (kg) or specific_energy_wh_per_kg (Wh/kg)",
                    ea_io::clip(name)
                ),
            ));
        };
        let takeoff = operating + pack_kg;
        if let Some(mtow) = self.aircraft.max_takeoff_mass_kg
            && takeoff > mtow
        {
            return Err(key_err(
                at(),
                format!(
                    "= \"{}\": a pack of {} kg on {} kg operating mass makes {} kg, more than \
                     [aircraft] max_takeoff_mass_kg = {} kg (a lighter pack or a smaller \
                     capacity)",
                    ea_io::clip(name),
                    fmt_num(pack_kg),
                    fmt_num(operating),
                    fmt_num(takeoff),
                    fmt_num(mtow)
                ),
            ));
        }
        spec.aircraft.mass_kg = takeoff;
        spec.validate().map_err(|e| model(at(), e))
    }

    /// The first-flight DOD of every fixed-leg route at any speed ([`RouteDods`]), for the
    /// optimiser's feasibility: it depends on the route, the speed and the groups' packs, not
    /// on their batteries' fade laws nor on the other routes.
    pub(crate) fn route_dods(&self) -> Result<RouteDods, Error> {
        let frame = self.check_fleet().map_err(|e| self.locate(e))?;
        let groups = (0..self.group.len())
            .map(|gi| {
                let bi = self.battery_index(gi).map_err(|e| self.locate(e))?;
                let sc = self
                    .group_scenario(gi, bi, &frame)
                    .map_err(|e| self.locate(e))?;
                let routes = self
                    .route
                    .iter()
                    .enumerate()
                    .filter(|(_, r)| self.group[gi].flights.iter().any(|f| f.route == r.name))
                    .map(|(ri, _)| ri)
                    .collect();
                Ok((sc, routes))
            })
            .collect::<Result<_, Error>>()?;
        Ok(RouteDods {
            dod_max: frame.policy.dod_max(),
            dod_ref: self.fleet.dod_ref,
            kinds: self
                .route
                .iter()
                .map(|r| match (r.flown_mission(self.pack.is_some()), r.leg_km) {
                    (Some(m), _) if r.tunable() => RouteKind::Segments(m, r.speed_kmh),
                    (Some(_), _) => RouteKind::Fixed,
                    (None, Some(km)) => RouteKind::Leg(km, r.charge),
                    (None, None) => RouteKind::Fixed,
                })
                .collect(),
            groups,
        })
    }

    /// The names a group's `battery` may take, in the order of the battery indices of the plan
    /// and the optimiser: every `[[battery_type]]`, then every `[[fade]]`.
    pub fn battery_names(&self) -> Vec<&str> {
        self.battery_type
            .iter()
            .map(|t| t.name.as_str())
            .chain(self.fade.iter().map(|f| f.name.as_str()))
            .collect()
    }

    /// Battery `bi` ([`Self::battery_names`]): its name, the index of its `[[fade]]` and its
    /// type (`None` for a `[[fade]]` named directly). A type's fade name is checked before.
    pub(crate) fn battery_of(&self, bi: usize) -> (&str, usize, Option<&BatteryTypeSpec>) {
        match self.battery_type.get(bi) {
            Some(t) => (
                t.name.as_str(),
                self.fade.iter().position(|f| f.name == t.fade).unwrap_or(0),
                Some(t),
            ),
            None => {
                let fi = bi - self.battery_type.len();
                (self.fade[fi].name.as_str(), fi, None)
            }
        }
    }

    /// The cruise speeds route `ri` is flown at, km/h (with the optimiser's override): a fixed
    /// leg's speed, or the speeds of a segment route's distance cruise segments.
    fn cruise_speeds_flown(&self, ri: usize, ov: Option<&Overrides>) -> Vec<f64> {
        let r = &self.route[ri];
        let over = ov.map(|o| o.speeds_kmh[ri]).filter(|v| v.is_finite());
        if !r.is_segments() {
            return over.or(r.speed_kmh).into_iter().collect();
        }
        r.cruise_speeds()
            .into_iter()
            .filter_map(|v| over.or(v))
            .collect()
    }

    /// The battery index ([`Self::battery_names`]) of group `gi`'s battery.
    fn battery_index(&self, gi: usize) -> Result<usize, KeyError> {
        let g = &self.group[gi];
        self.battery_names()
            .iter()
            .position(|&n| n == g.battery)
            .ok_or_else(|| {
                let known: Vec<&str> = self.fade.iter().map(|f| f.name.as_str()).collect();
                let types: Vec<&str> = self.battery_type.iter().map(|t| t.name.as_str()).collect();
                key_err(
                    vec![K("group"), I(gi), K("battery")],
                    if types.is_empty() {
                        format!(
                            "= \"{}\": unknown battery; expected one of the [[fade]] names {}",
                            ea_io::clip(&g.battery),
                            known.join(", ")
                        )
                    } else {
                        format!(
                            "= \"{}\": unknown battery; expected one of the [[battery_type]] \
                             names {} or the [[fade]] names {}",
                            ea_io::clip(&g.battery),
                            types.join(", "),
                            known.join(", ")
                        )
                    },
                )
            })
    }

    /// The legs of group `gi` (one per route it flies, each checked on a new pack of scenario
    /// `sc`, battery `battery`) and its flight slots of a flying day.
    fn group_legs(
        &self,
        gi: usize,
        ov: Option<&Overrides>,
        frame: &Frame,
        sc: &ea_model::params::Scenario,
        battery: &str,
        warnings: &mut Vec<String>,
    ) -> Result<GroupLegs, KeyError> {
        let g = &self.group[gi];
        if g.flights.is_empty() {
            return Err(key_err(
                vec![K("group"), I(gi), K("flights")],
                "at least one { route, per_day } is required",
            ));
        }
        let mut out = GroupLegs {
            legs: Vec::new(),
            routes: Vec::new(),
            slots: Vec::new(),
            segment_routes: false,
            rows: Vec::new(),
            charger_s: Vec::new(),
        };
        // (entry, leg, per_day)
        let mut entries: Vec<(usize, usize, PerDay)> = Vec::with_capacity(g.flights.len());
        for (fi, fl) in g.flights.iter().enumerate() {
            let fp = |k: &'static str| vec![K("group"), I(gi), K("flights"), I(fi), K(k)];
            let Some(ri) = self.route.iter().position(|r| r.name == fl.route) else {
                let known: Vec<&str> = self.route.iter().map(|r| r.name.as_str()).collect();
                return Err(key_err(
                    fp("route"),
                    format!(
                        "= \"{}\": unknown route; expected one of {}",
                        ea_io::clip(&fl.route),
                        known.join(", ")
                    ),
                ));
            };
            if let Some(n) = fl.per_day.count()
                && u64::from(n) > MAX_FLIGHTS_PER_DAY
            {
                return Err(key_err(
                    fp("per_day"),
                    format!("= {n}: expected at most {MAX_FLIGHTS_PER_DAY}"),
                ));
            }
            let li = match out.routes.iter().position(|&r| r == ri) {
                Some(li) => li,
                None => {
                    let (leg, segments) =
                        self.route_leg(ri, ov, frame, sc, battery, fp("route"))?;
                    out.segment_routes |= segments;
                    out.legs.push(leg);
                    out.routes.push(ri);
                    out.legs.len() - 1
                }
            };
            entries.push((fi, li, fl.per_day));
        }
        let counts = self.turnaround(gi, sc, battery, &entries, &mut out, warnings)?;
        for (&(_, li, _), n) in entries.iter().zip(counts) {
            out.slots.extend(std::iter::repeat_n(li, n as usize));
        }
        if out.slots.len() as u64 > MAX_FLIGHTS_PER_DAY {
            return Err(key_err(
                vec![K("group"), I(gi), K("flights")],
                format!(
                    "{} flights per day: expected at most {MAX_FLIGHTS_PER_DAY}",
                    out.slots.len()
                ),
            ));
        }
        Ok(out)
    }

    /// The turnaround of group `gi` ([`crate::turnaround`]) on packs of scenario `sc`: its day
    /// checked and a `"max"` entry resolved, the flights per day of each of its `entries`
    /// `(flights index, leg, per_day)`; `out.rows` filled when the file states a turnaround.
    fn turnaround(
        &self,
        gi: usize,
        sc: &ea_model::params::Scenario,
        battery: &str,
        entries: &[(usize, usize, PerDay)],
        out: &mut GroupLegs,
        warnings: &mut Vec<String>,
    ) -> Result<Vec<u32>, KeyError> {
        let g = &self.group[gi];
        check_operating_hours(
            vec![K("group"), I(gi), K("operating_hours_per_day")],
            g.operating_hours_per_day,
        )?;
        let hours = g
            .operating_hours_per_day
            .or(self.fleet.operating_hours_per_day);
        let max = self.turnaround_max_entry(gi, entries, hours)?;
        let mut counts: Vec<u64> = entries
            .iter()
            .map(|e| u64::from(e.2.count().unwrap_or(0)))
            .collect();
        let on = hours.is_some()
            || self
                .route
                .iter()
                .any(|r| r.charge_spec().is_some() || r.ground_min > 0.0);
        if !on {
            out.charger_s = vec![0.0; out.legs.len()];
            return Ok(counts.into_iter().map(|n| n as u32).collect());
        }
        let legs = self.leg_turnarounds(gi, sc, battery, out, warnings)?;
        let day = GroupDay {
            gi,
            entries,
            legs,
            hours,
        };
        if let Some(h) = hours {
            self.fit_operating_day(&day, h, &mut counts, max, &out.routes, warnings)?;
            self.eol_day_warnings(&day, h, &counts, &out.routes, warnings);
        }
        self.turnaround_rows(&day, &counts, out);
        Ok(counts.into_iter().map(|n| n as u32).collect())
    }

    /// The index in `entries` of group `gi`'s `"max"` entry, if any; refuses two, or one
    /// without an operating day.
    fn turnaround_max_entry(
        &self,
        gi: usize,
        entries: &[(usize, usize, PerDay)],
        hours: Option<f64>,
    ) -> Result<Option<usize>, KeyError> {
        let g = &self.group[gi];
        let maxes: Vec<usize> = entries
            .iter()
            .enumerate()
            .filter(|(_, e)| e.2 == PerDay::Max)
            .map(|(k, _)| k)
            .collect();
        if let [a, b, ..] = maxes[..] {
            return Err(key_err(
                per_day_key(gi, entries[b].0),
                format!(
                    "= \"max\": group \"{}\" may fly one flights entry at \"max\" (entries {} and \
                     {} are): give the others a number of flights per day",
                    g.name, entries[a].0, entries[b].0
                ),
            ));
        }
        if let (Some(&k), None) = (maxes.first(), hours) {
            return Err(key_err(
                per_day_key(gi, entries[k].0),
                "= \"max\": needs an operating day, [fleet] or [[group]] operating_hours_per_day \
                 (h in (0, 24]), to fit the flights in",
            ));
        }
        Ok(maxes.first().copied())
    }

    /// Each of `out`'s legs' `(flight s, charge, ground s)` on packs of scenario `sc` at group
    /// `gi`'s base's chargers; `out.charger_s` filled, a leg's stress factored by the charge
    /// term, and the charges' warnings.
    fn leg_turnarounds(
        &self,
        gi: usize,
        sc: &ea_model::params::Scenario,
        battery: &str,
        out: &mut GroupLegs,
        warnings: &mut Vec<String>,
    ) -> Result<Vec<LegTime>, KeyError> {
        use crate::turnaround as ta;
        let power_kw = self
            .group_base(gi)?
            .and_then(|bi| self.base[bi].charger_power_kw);
        let q0 = sc.battery.capacity_c();
        let mut legs = Vec::with_capacity(out.legs.len());
        for li in 0..out.legs.len() {
            let r = &self.route[out.routes[li]];
            let charge = self.leg_charge(li, sc, battery, power_kw, out, warnings)?;
            let leg = &out.legs[li];
            charge_model_warnings(&r.name, charge, sc, warnings);
            let flight_s = ta::flight_seconds(leg, q0);
            let ground_s = charge.map_or(0.0, |c| c.total_s()) + 60.0 * r.ground_min;
            out.charger_s
                .push(charge.map_or(0.0, |c| c.total_s() - c.rest_s));
            legs.push((flight_s, charge, ground_s));
        }
        Ok(legs)
    }

    /// The charge time of `out`'s leg `li` (`None`: its route is not charged), at the rate
    /// capped by the base's `power_kw`; the leg's stress factored by the battery's charge term.
    fn leg_charge(
        &self,
        li: usize,
        sc: &ea_model::params::Scenario,
        battery: &str,
        power_kw: Option<f64>,
        out: &mut GroupLegs,
        warnings: &mut Vec<String>,
    ) -> Result<Option<crate::turnaround::ChargeSeconds>, KeyError> {
        let energy_kwh = sc.battery.capacity_ah() * sc.battery.voltage_v() / 1000.0;
        let fade = sc.fades.iter().find(|f| f.name == battery);
        let ri = out.routes[li];
        let r = &self.route[ri];
        Ok(match r.charge_spec() {
            Some(c) => {
                let c = c
                    .validate()
                    .map_err(|e| charge_error(ri, r.charge.is_some(), e))?;
                let c = ea_model::charge::Charge {
                    c_rate: crate::chargers::capped_c_rate(c.c_rate, power_kw, energy_kwh),
                    ..c
                };
                // The battery's charge term at the rate the pack is charged (capped by its
                // base's chargers): a factor on every flight's stress, carried by the leg
                // (ea_model::charge, "Charge stress"), so both stores and the end-of-life
                // charge below fly it.
                let term = fade.and_then(|f| f.charge.as_ref());
                if term.is_none() {
                    let w = crate::warnings::charge_term_absent(battery, &r.name);
                    if !warnings.contains(&w) {
                        warnings.push(w);
                    }
                }
                if let Some(term) = term {
                    let factor = term.factor(c.c_rate);
                    if factor != 1.0 {
                        out.legs[li] = out.legs[li].clone().with_stress_factor(factor);
                    }
                    if !term.covers(c.c_rate) {
                        let w = crate::warnings::charge_term_extrapolated(
                            battery, &r.name, c.c_rate, term,
                        );
                        if !warnings.contains(&w) {
                            warnings.push(w);
                        }
                    }
                }
                Some(crate::turnaround::charge_seconds(
                    sc,
                    &out.legs[li],
                    &c,
                    fade,
                ))
            }
            None => None,
        })
    }

    /// Fits group `day.gi`'s fixed entries in its operating day of `h` h (refusing one that
    /// overflows it) and resolves its `"max"` entry `max` to the flights that fit.
    fn fit_operating_day(
        &self,
        day: &GroupDay<'_>,
        h: f64,
        counts: &mut [u64],
        max: Option<usize>,
        routes: &[usize],
        warnings: &mut Vec<String>,
    ) -> Result<(), KeyError> {
        use crate::turnaround as ta;
        let g = &self.group[day.gi];
        let (entries, legs) = (day.entries, &day.legs);
        let day_s = 3600.0 * h;
        let mut used = 0.0;
        for (k, &(fi, li, _)) in entries.iter().enumerate() {
            let next = used + counts[k] as f64 * day.cycle(li);
            if next > day_s * (1.0 + 1e-12) {
                let (f, gr) = (legs[li].0, legs[li].2);
                return Err(key_err(
                    per_day_key(day.gi, fi),
                    format!(
                        "= {}: group \"{}\" flies route \"{}\" {} times a day at {} min a \
                         flight and its turnaround ({} min in the air, {} min on the ground), \
                         {} h with the entries before it, more than its operating day of {} \
                         h (operating_hours_per_day); at most {} fit",
                        counts[k],
                        g.name,
                        self.route[routes[li]].name,
                        counts[k],
                        fmt_min(f + gr),
                        fmt_min(f),
                        fmt_min(gr),
                        fmt_h(next),
                        fmt_num(h),
                        ta::fits(day_s - used, day.cycle(li))
                    ),
                ));
            }
            used = next;
        }
        if let Some(k) = max {
            let (fi, li, _) = entries[k];
            let room = day_s - used;
            let fixed: u64 = counts.iter().sum();
            let fit = ta::fits(room, day.cycle(li));
            let n = fit.min(MAX_FLIGHTS_PER_DAY.saturating_sub(fixed));
            let route = &self.route[routes[li]].name;
            if n == 0 {
                return Err(key_err(
                    per_day_key(day.gi, fi),
                    format!(
                        "= \"max\": group \"{}\"'s operating day of {} h leaves {} min after \
                         its other entries, less than one flight of route \"{route}\" with \
                         its turnaround, {} min: fly fewer flights, or give a longer day",
                        g.name,
                        fmt_num(h),
                        fmt_min(room.max(0.0)),
                        fmt_min(day.cycle(li))
                    ),
                ));
            }
            counts[k] = n;
            warnings.push(crate::warnings::per_day_max(
                &g.name,
                route,
                n,
                (n < fit).then_some(MAX_FLIGHTS_PER_DAY),
                h,
                day.cycle(li) / 60.0,
                legs[li].2 / 60.0,
            ));
        }
        Ok(())
    }

    /// The warning of group `day.gi`'s day overflowing its operating day of `h` h at the end
    /// of life ([`crate::turnaround::eol_day_warnings`]).
    fn eol_day_warnings(
        &self,
        day: &GroupDay<'_>,
        h: f64,
        counts: &[u64],
        routes: &[usize],
        warnings: &mut Vec<String>,
    ) {
        crate::turnaround::eol_day_warnings(
            &self.group[day.gi].name,
            h,
            day.entries,
            counts,
            &day.legs,
            |li| {
                (
                    &self.route[routes[li]].name,
                    self.route[routes[li]].ground_min,
                )
            },
            warnings,
        );
    }

    /// One turnaround row per leg of group `day.gi` into `out.rows`, its flights per day from
    /// `counts`.
    fn turnaround_rows(&self, day: &GroupDay<'_>, counts: &[u64], out: &mut GroupLegs) {
        use crate::turnaround as ta;
        let g = &self.group[day.gi];
        let entries = day.entries;
        let day_h = entries
            .iter()
            .zip(counts)
            .map(|(e, &n)| n as f64 * day.cycle(e.1))
            .sum::<f64>()
            / 3600.0;
        for (li, &ri) in out.routes.iter().enumerate() {
            let (flight_s, charge, ground_s) = day.legs[li];
            let per_day: u64 = entries
                .iter()
                .zip(counts)
                .filter(|(e, _)| e.1 == li)
                .map(|(_, &n)| n)
                .sum();
            let r = &self.route[ri];
            out.rows.push(ta::TurnaroundRow {
                group: g.name.clone(),
                route: r.name.clone(),
                per_day: per_day as u32,
                per_day_max: entries.iter().any(|e| e.1 == li && e.2 == PerDay::Max),
                flight_min: flight_s / 60.0,
                charge_c_rate: charge.map(|c| c.c_rate),
                cc_min: charge.map(|c| c.cc_s / 60.0),
                cv_min: charge.and_then(|c| c.cv_s).map(|s| s / 60.0),
                charge_min: charge.map(|c| c.total_s() / 60.0),
                charge_min_eol: charge.map(|c| c.eol_s / 60.0),
                ground_min: r.ground_min,
                turnaround_min: ground_s / 60.0,
                turnaround_min_eol: ta::eol_ground_s(charge, r.ground_min) / 60.0,
                cycle_min: (flight_s + ground_s) / 60.0,
                day_h,
                operating_hours_per_day: day.hours,
            });
        }
    }

    /// The mission of route `ri` for packs of scenario `sc` (battery `battery`), checked: a new
    /// pack flies it within `dod_max` (else an error at `at`, the group's flight entry).
    /// `true` with a segment route.
    fn route_leg(
        &self,
        ri: usize,
        ov: Option<&Overrides>,
        frame: &Frame,
        sc: &ea_model::params::Scenario,
        battery: &str,
        at: Vec<Seg>,
    ) -> Result<(RouteMission, bool), KeyError> {
        let r = &self.route[ri];
        let policy = frame.policy;
        let flown = r.flown_mission(sc.pack.is_some());
        let (leg, what) = match (&flown, r.leg_km) {
            (Some(m), _) => {
                // fleet optimize sets the speed of its cruise segments with a distance (a NaN
                // speed: as in the file)
                let tuned = ov.map(|o| o.speeds_kmh[ri]).filter(|v| v.is_finite());
                let tuned_spec = tuned.map(|v| with_cruise_speed(m, v));
                let leg = segment_route_mission(sc, tuned_spec.as_ref().unwrap_or(m), r.speed_kmh)
                    .map_err(|e| model_in(vec![K("route"), I(ri)], e))?;
                if !leg.can_start() {
                    return Err(key_err(
                        at,
                        format!(
                            "= \"{}\": a new {battery} pack cannot fly its segments: {}",
                            r.name,
                            leg.start_problem().unwrap_or("it cannot deliver the power")
                        ),
                    ));
                }
                (
                    leg,
                    tuned.map(|v| format!("segment mission at {} km/h cruise", fmt_num(v))),
                )
            }
            (None, leg_km) => {
                let leg_km = leg_km.unwrap_or(0.0);
                let v = ov.map(|o| o.speeds_kmh[ri]).or(r.speed_kmh).unwrap_or(0.0);
                let leg = route_mission_charged(
                    sc,
                    leg_km,
                    v,
                    policy.dod_max(),
                    self.fleet.dod_ref,
                    r.charge,
                )
                .map_err(|e| {
                    // the leg's and the speed's ranges are the route's keys
                    let (ModelError::OutOfRange { field, .. } | ModelError::Invalid { field, .. }) =
                        &e;
                    match field.as_str() {
                        "leg" => model_at(vec![K("route"), I(ri), K("leg_km")], e),
                        "speed" if ov.is_none() => {
                            model_at(vec![K("route"), I(ri), K("speed_kmh")], e)
                        }
                        _ => model(at.clone(), e),
                    }
                })?;
                (
                    leg,
                    Some(format!("{} km leg at {} km/h", fmt_num(leg_km), fmt_num(v))),
                )
            }
        };
        let battery_c = sc.battery.capacity_c();
        let dod = leg.first_dod(battery_c);
        if dod > policy.dod_max() || dod.is_nan() {
            return Err(key_err(
                at,
                format!(
                    "= \"{}\": a new {battery} pack of {} Ah cannot fly this {} within dod_max \
                     {} %: its first flight needs DOD {} %",
                    r.name,
                    fmt_num(sc.battery.capacity_ah()),
                    what.as_deref().unwrap_or("segment mission"),
                    fmt_num(100.0 * policy.dod_max()),
                    if dod.is_finite() {
                        fmt_num((1000.0 * dod).round() / 10.0)
                    } else {
                        "more than 100".into()
                    }
                ),
            ));
        }
        Ok((leg, r.is_segments()))
    }
}

/// The first-flight DOD of a new pack on each fixed-leg route, at any speed: what decides
/// whether the fleet can fly a route at that speed (crate docs, rule 4).
pub(crate) struct RouteDods {
    /// `[fleet] dod_max`.
    pub dod_max: f64,
    dod_ref: DodRef,
    /// Per route: what its speed changes.
    kinds: Vec<RouteKind>,
    /// Per group: its packs' scenario and the routes it flies.
    groups: Vec<(ea_model::params::Scenario, Vec<usize>)>,
}

impl RouteDods {
    /// The deepest first-flight DOD, over the groups that fly route `ri`, of its leg at
    /// `speed_kmh` on a new pack (`+∞` where the leg cannot be built or flown); 0 for a segment
    /// route or one no group flies.
    pub fn first_dod(&self, ri: usize, speed_kmh: f64) -> f64 {
        let kind = &self.kinds[ri];
        if matches!(kind, RouteKind::Fixed) {
            return 0.0;
        }
        self.groups
            .iter()
            .filter(|(_, routes)| routes.contains(&ri))
            .map(|(sc, _)| {
                let m = match kind {
                    RouteKind::Leg(km, charge) => route_mission_charged(
                        sc,
                        *km,
                        speed_kmh,
                        self.dod_max,
                        self.dod_ref,
                        *charge,
                    )
                    .ok(),
                    RouteKind::Segments(m, v) => {
                        segment_route_mission(sc, &with_cruise_speed(m, speed_kmh), *v).ok()
                    }
                    RouteKind::Fixed => None,
                };
                let d = m.map_or(f64::INFINITY, |m| m.first_dod(sc.battery.capacity_c()));
                if d.is_nan() { f64::INFINITY } else { d }
            })
            .fold(0.0, f64::max)
    }

    /// Whether a new pack of every group flies route `ri` at `speed_kmh` within `dod_max`.
    pub fn flies(&self, ri: usize, speed_kmh: f64) -> bool {
        self.first_dod(ri, speed_kmh) <= self.dod_max
    }
}

/// What the speed of a route changes, for [`RouteDods`].
enum RouteKind {
    /// A fixed leg of this many km, flown from its charge's energy window (as the plan flies
    /// it: [`route_mission_charged`]).
    Leg(f64, Option<ChargeSpec>),
    /// A segment mission whose distance cruise segments fly at the speed (with the route's
    /// `speed_kmh`).
    Segments(MissionSpec, Option<f64>),
    /// Nothing: a segment mission without a distance cruise.
    Fixed,
}

/// The checked `[fleet]` and scenario tables the groups are built from.
struct Frame {
    days: u32,
    policy: DodPolicy,
    /// The file's scenario tables, and the same validated.
    base: ScenarioSpec,
    base_sc: ea_model::params::Scenario,
}

/// What the groups add up to as they are planned in file order.
#[derive(Default)]
struct Tally {
    tails: u64,
    scheduled: u64,
    turnaround: Vec<crate::turnaround::TurnaroundRow>,
    /// `(battery name, capacity bits, type)` in order of first use.
    types: Vec<(String, u64, PackType)>,
}

impl Tally {
    /// The index of the pack type of `battery` packs named `name` (a new type at its first use).
    fn pack_type(&mut self, name: &str, battery: &Battery, price: f64) -> usize {
        let cap_key = battery.capacity_c().to_bits();
        if let Some(t) = self
            .types
            .iter()
            .position(|(n, c, _)| n == name && *c == cap_key)
        {
            return t;
        }
        self.types.push((
            name.to_string(),
            cap_key,
            PackType {
                name: format!("{name} {} Ah", fmt_num(battery.capacity_ah())),
                price_usd: price,
                eol_soh: battery.eol_soh(),
            },
        ));
        self.types.len() - 1
    }
}

/// A leg's `(flight s, charge, ground s)` in a group's turnaround.
type LegTime = (f64, Option<crate::turnaround::ChargeSeconds>, f64);

/// A group's day as the steps of [`FleetSpec::turnaround`] see it.
struct GroupDay<'a> {
    /// The group's index.
    gi: usize,
    /// Its flight entries `(flights index, leg, per_day)`.
    entries: &'a [(usize, usize, PerDay)],
    /// Each leg's times.
    legs: Vec<LegTime>,
    /// Its operating day, h.
    hours: Option<f64>,
}

impl GroupDay<'_> {
    /// A flight of leg `li` and its turnaround, s.
    fn cycle(&self, li: usize) -> f64 {
        self.legs[li].0 + self.legs[li].2
    }
}

/// The key of group `gi`'s flights entry `fi`'s `per_day`.
fn per_day_key(gi: usize, fi: usize) -> Vec<Seg> {
    vec![K("group"), I(gi), K("flights"), I(fi), K("per_day")]
}

/// The warnings of a charged leg of route `route` whose charge time is CC only, or whose CV
/// tail is from the pack's uncalibrated DC resistance.
fn charge_model_warnings(
    route: &str,
    charge: Option<crate::turnaround::ChargeSeconds>,
    sc: &ea_model::params::Scenario,
    warnings: &mut Vec<String>,
) {
    if charge.is_some_and(|c| c.cv_s.is_none()) {
        let w = crate::warnings::charge_cc_only(route);
        if !warnings.contains(&w) {
            warnings.push(w);
        }
    } else if let (Some(_), Some(p)) = (charge, &sc.pack)
        && !p.charge_resistance_stated()
    {
        // a CV tail from the DC cell_resistance_ohm: uncalibrated (issue 20, item 3)
        let w = crate::warnings::charge_uncalibrated(
            route,
            p.cell_resistance_ohm().unwrap_or(f64::NAN),
        );
        if !warnings.contains(&w) {
            warnings.push(w);
        }
    }
}

/// A group's legs (one per route it flies) and its flight slots of a flying day.
struct GroupLegs {
    legs: Vec<RouteMission>,
    /// The route of each leg.
    routes: Vec<usize>,
    slots: Vec<usize>,
    /// One of the routes flies a segment mission.
    segment_routes: bool,
    /// Its turnaround rows, one per leg (empty when the file states no turnaround).
    rows: Vec<crate::turnaround::TurnaroundRow>,
    /// Per leg, the time one charge holds a charger, s ([`GroupPlan::charger_s`]).
    charger_s: Vec<f64>,
}

/// The message of a TOML or type error at byte `at`: one line, prefixed with the key path the
/// offending value has when the file parses as TOML (`fleet.years: invalid type: …`), numbers
/// of more than 20 characters written as `1e308`, at most 300 characters.
fn parse_message(text: &str, at: Option<usize>, message: &str) -> String {
    let mut m = short_numbers(message.trim());
    if let Some(path) = at.and_then(|o| path_at(text, o)) {
        m = format!("{path}: {m}");
    }
    ea_sweep::words::shorten_message(&m)
}

/// `message` with every number quoted in backticks that is longer than 20 characters (a
/// serde echo of `1e308` as 309 digits) written short ([`ea_model::error::number`]).
fn short_numbers(message: &str) -> String {
    let parts: Vec<&str> = message.split('`').collect();
    parts
        .iter()
        .enumerate()
        .map(|(i, p)| match p.parse::<f64>() {
            Ok(v) if i % 2 == 1 && p.len() > 20 => ea_model::error::number(v),
            _ => p.to_string(),
        })
        .collect::<Vec<_>>()
        .join("`")
}

/// The dotted key path (`group[1].tails`) of the deepest key or array element whose key or
/// value spans byte `offset` of `text`, when `text` parses as TOML. A table written under a
/// header (`[fleet]`, `[[group]]`) has no span of its own: its keys are searched.
fn path_at(text: &str, offset: usize) -> Option<String> {
    use toml::de::{DeTable, DeValue};
    fn spans(k: std::ops::Range<usize>, v: std::ops::Range<usize>, offset: usize) -> bool {
        k.start <= offset && offset < v.end.max(k.end)
    }
    fn in_value(v: &DeValue, offset: usize, path: &mut Vec<Seg>) -> bool {
        if let Some(t) = v.as_table() {
            return in_table(t, offset, path);
        }
        if let Some(arr) = v.as_array() {
            for (i, el) in arr.iter().enumerate() {
                path.push(Seg::Index(i));
                let sp = el.span();
                // deeper when it can (an inline table), else the element itself
                if in_value(el.get_ref(), offset, path) || (sp.start <= offset && offset < sp.end) {
                    return true;
                }
                path.pop();
            }
        }
        false
    }
    fn in_table(t: &DeTable, offset: usize, path: &mut Vec<Seg>) -> bool {
        for (k, v) in t.iter() {
            path.push(Seg::Name(k.get_ref().to_string()));
            // deeper when it can, else this key (its value is where the offset is)
            if in_value(v.get_ref(), offset, path) || spans(k.span(), v.span(), offset) {
                return true;
            }
            path.pop();
        }
        false
    }
    let root = DeTable::parse(text).ok()?.into_inner();
    let mut path = Vec::new();
    (in_table(&root, offset, &mut path) && !path.is_empty()).then(|| path_str(&path))
}

/// Which top-level table a scenario error belongs to, from its dotted field name.
fn scenario_table(field: &str) -> &'static str {
    if field.starts_with("aircraft") {
        "aircraft"
    } else if field.starts_with("battery") {
        "battery"
    } else if field.starts_with("pack") {
        "pack"
    } else {
        "fade"
    }
}

fn scenario_of(spec: &FleetSpec) -> ScenarioSpec {
    ScenarioSpec {
        aircraft: spec.aircraft.spec.clone(),
        battery: spec.battery.clone(),
        fade: spec.fade.clone(),
        pack: spec.pack.clone(),
        // Routes state their own fixed-leg mission.
        mission: None,
        uncertainty: spec.uncertainty.clone(),
    }
}

/// Byte offset of the key at `path` in `text` (the deepest part of the path that exists).
fn span_of(text: &str, path: &[Seg]) -> Option<usize> {
    use toml::de::{DeTable, DeValue};
    let root = DeTable::parse(text).ok()?.into_inner();
    // The span of a key is where its name starts; for an array element, where the element is.
    let mut best: Option<usize> = None;
    let mut table: Option<&DeTable> = Some(&root);
    let mut value: Option<&DeValue> = None;
    for seg in path {
        match seg {
            Seg::Key(k) => {
                let t = match (table, value) {
                    (Some(t), _) => t,
                    (None, Some(v)) => v.as_table()?,
                    _ => return best,
                };
                let Some((key, v)) = t.get_key_value(*k) else {
                    return best;
                };
                best = Some(key.span().start);
                value = Some(v.get_ref());
                table = None;
            }
            Seg::Name(k) => {
                let t = match (table, value) {
                    (Some(t), _) => t,
                    (None, Some(v)) => v.as_table()?,
                    _ => return best,
                };
                let Some((key, v)) = t.get_key_value(k.as_str()) else {
                    return best;
                };
                best = Some(key.span().start);
                value = Some(v.get_ref());
                table = None;
            }
            Seg::Index(i) => {
                let Some(arr) = value.and_then(|v| v.as_array()) else {
                    return best;
                };
                let Some(el) = arr.get(*i) else { return best };
                best = Some(el.span().start);
                value = Some(el.get_ref());
                table = None;
            }
        }
    }
    best
}
