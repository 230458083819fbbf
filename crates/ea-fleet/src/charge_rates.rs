//! `fleet optimize --charge-rate`: per route, the planner's table of the charge rate (and CV
//! voltage) against turnaround, flights per day, pack life, packs per year and cost per km
//! (issue 20, item 4) — the degradation-aware cost index applied to charging.
//!
//! # Method
//!
//! For each route that states a charge ([`crate::turnaround`]) and that some group flies, every
//! point of the grid `c_rate × cv_voltage_v` (the CV axis only when asked; the file's CV
//! otherwise) replaces that route's charge rate (and ceiling); the other routes keep the file's
//! charge, and the fleet is simulated ([`crate::simulate`], in parallel over the grid). This is
//! a one-route-at-a-time sweep, not a joint optimum: routes that share a group's packs are
//! coupled, and the best rate of one route is the best with the others at the file's charge.
//! A faster charge shortens the turnaround ([`ea_model::charge`]: a faster charge is never
//! longer) and buys flights where the day bounds them (`per_day = "max"`); with a charge term on
//! the battery's law (`[[fade]] charge = { k, c_ref }`) it also wears the route's packs faster,
//! by `(c_rate / c_ref)^k` on every flight's stress at the rate the pack is charged (after its
//! base's charger cap; [`ea_model::mission::AnyMission::with_stress_factor`]). A battery without
//! a term is flown without charge wear and warned of
//! ([`crate::warnings::charge_term_absent`]); a rate outside the term's data is warned as an
//! extrapolation ([`crate::warnings::charge_term_extrapolated`]). A lower CV ceiling's energy
//! window enters too.
//!
//! Each row's columns are the fleet's ([`crate::report::Summary`]), so a row's cost per km is
//! what the operator pays with that route at that rate:
//!
//! ```text
//! cost per km = battery + energy + aircraft-hours + lost flights            (USD/km)
//! battery        = (packs × price + swaps − residual value) / km
//! energy         = energy bought × tariff / km
//! aircraft-hours = flight hours × hourly_usd / km
//! lost flights   = flights lost × lost_flight_usd / km
//! ```
//!
//! **The day rule.** A point whose turnaround does not let the file's `per_day` count fit the
//! operating day is refused, as `fleet simulate` refuses it: its row says why (`refused`, the
//! library's line) and has no figures; it is never chosen. With `per_day = "max"` the day flies
//! what fits: a slower charge flies fewer flights (`flights_per_day` falls) and the row is
//! priced as flown.
//!
//! **The best rate** of a route is its cheapest row by cost per km (by cost per flight when the
//! fleet flies 0 km: power segments only, e.g. a cell protocol; [`ChargeRates::objective`]). Rows that cost the same
//! (relative 10⁻¹²) are a tie, warned as a tie and not ranked (the answer names the first of
//! them); a best rate on an end of the grid warns that the optimum may lie beyond the range
//! searched ([`crate::warnings`]; not said of a tie).
//!
//! `P(no flight lost)` needs Monte Carlo draws: with [`ChargeRateOptions::draws`] every row
//! carries it (the same draws for every row: common random numbers); without, the key is absent
//! and [`ChargeRates::absent`] says why.
//!
//! ```no_run
//! # fn main() -> Result<(), ea_fleet::Error> {
//! let spec: ea_fleet::FleetSpec = toml::from_str(&std::fs::read_to_string("fleet.toml").unwrap())
//!     .unwrap();
//! let opts = ea_fleet::charge_rates::ChargeRateOptions::new((0.5, 3.0, 0.25));
//! let t = ea_fleet::charge_rates::charge_rates(&spec, &opts)?;
//! for b in &t.best {
//!     println!("{}: {} C", b.route, b.c_rate);
//! }
//! # Ok(())
//! # }
//! ```

use rayon::prelude::*;
use serde::Serialize;

use crate::{Error, FleetSpec};
use ea_model::charge::{C_RATE_RANGE, CV_VOLTAGE_RANGE, ChargeSpec};
use ea_model::error::fmt_short as num;
use ea_model::mission::MissionSpec;
use ea_sweep::montecarlo::Draws;

/// Most grid points (charge rates × CV voltages) per route: each is a fleet simulation.
pub const MAX_CHARGE_POINTS: usize = 201;

/// What to sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct ChargeRateOptions {
    /// CC charge rates tried, `(min, max, step)`, C.
    pub c_rate: (f64, f64, f64),
    /// CV voltages tried, `(min, max, step)`, V per cell; `None`: the file's.
    pub cv_voltage_v: Option<(f64, f64, f64)>,
    /// Monte Carlo draws for `P(no flight lost)`; `None`: not computed.
    pub draws: Option<Draws>,
}

impl ChargeRateOptions {
    /// The rates `c_rate`, the file's CV, no draws.
    pub fn new(c_rate: (f64, f64, f64)) -> Self {
        Self {
            c_rate,
            cv_voltage_v: None,
            draws: None,
        }
    }
}

/// One route at one charge. A figure that cannot be computed has no JSON key: a refused point
/// has only `refused` (why), a point whose fleet retires no pack has no `pack_life_flights`
/// and one that flies 0 km no cost per km (both said in [`ChargeRates::absent`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChargeRateRow {
    /// Route.
    pub route: String,
    /// CC charge rate, C.
    pub c_rate: f64,
    /// CV voltage, V per cell.
    pub cv_voltage_v: f64,
    /// The route's ground time (charge + `ground_min`), min: the longest over the groups that
    /// fly it. `None` when refused.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub turnaround_min: Option<f64>,
    /// The route's scheduled flights per flying day over the fleet, Σ per_day × tails of the
    /// groups that fly it. `None` when refused.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub flights_per_day: Option<u64>,
    /// Mean flights of the fleet's packs that retired; `None` when refused or none retired.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pack_life_flights: Option<f64>,
    /// Packs bought per year over the horizon (all pack types). `None` when refused.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub packs_per_year: Option<f64>,
    /// Flights lost to stock-outs over the horizon. `None` when refused.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lost_flights: Option<u64>,
    /// The fleet's cost per km, USD/km (the sum of the four below). `None` when refused or
    /// when the fleet flies 0 km.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cost_per_km_usd: Option<f64>,
    /// The fleet's cost per flight, USD (the objective of a fleet that flies 0 km).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cost_per_flight_usd: Option<f64>,
    /// Packs, swaps less residual value, USD/km.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub battery_per_km_usd: Option<f64>,
    /// Energy, USD/km.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub energy_per_km_usd: Option<f64>,
    /// Flight hours × `hourly_usd`, USD/km.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub aircraft_hours_per_km_usd: Option<f64>,
    /// Lost flights × `lost_flight_usd`, USD/km.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lost_flights_per_km_usd: Option<f64>,
    /// P(no flight lost) over the draws; absent without draws ([`ChargeRates::absent`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p_no_flight_lost: Option<f64>,
    /// Why this point was refused (its turnaround overflows the day, …): the library's line.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub refused: Option<String>,
}

/// The best charge of one route.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChargeRateBest {
    /// Route.
    pub route: String,
    /// The file's CC rate, C.
    pub file_c_rate: f64,
    /// The best CC rate, C.
    pub c_rate: f64,
    /// The best CV voltage, V per cell.
    pub cv_voltage_v: f64,
    /// Its fleet cost per km, USD/km (absent when the fleet flies 0 km).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cost_per_km_usd: Option<f64>,
    /// Its fleet cost per flight, USD.
    pub cost_per_flight_usd: f64,
    /// Other points that cost the same (a tie, not a ranking), `[c_rate, cv_voltage_v]`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub tied_with: Vec<[f64; 2]>,
}

/// What [`charge_rates`] returns.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChargeRates {
    /// Per route with a charge, per grid point (rates inner, then CV voltages).
    pub rows: Vec<ChargeRateRow>,
    /// Per route with a charge and a row that is not refused.
    pub best: Vec<ChargeRateBest>,
    /// What the best minimises: `cost_per_km_usd`, or `cost_per_flight_usd` for a fleet that
    /// flies 0 km (power segments only, e.g. a cell protocol).
    pub objective: &'static str,
    /// Keys that could not be computed, with why (e.g. `p_no_flight_lost` without draws).
    #[serde(skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub absent: std::collections::BTreeMap<&'static str, String>,
    /// Fleet simulations run (each Monte Carlo draw counted as one).
    pub evaluations: u64,
    /// Ties, answers on the edge of the grid, and the file fleet's own warnings.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

/// Why `p_no_flight_lost` is absent without draws.
pub const P_ABSENT: &str = "P(no flight lost) needs Monte Carlo draws of the fleet (give \
                            --draws N, Python draws=N); without them only the nominal fleet is \
                            flown, and one run cannot give a probability";

/// A grid `lo, lo + step, … ≤ hi` of flag `flag` in `unit`, checked against `range` (closed) and
/// [`MAX_CHARGE_POINTS`].
fn grid(
    flag: &str,
    (lo, hi, step): (f64, f64, f64),
    unit: &str,
    range: (f64, f64),
) -> Result<Vec<f64>, Error> {
    let bad = |message: String| Error::Invalid {
        field: flag.into(),
        message,
    };
    let r = format!("{}..{} {unit}", num(range.0), num(range.1));
    for (what, v) in [("start", lo), ("end", hi)] {
        if !(v.is_finite() && v >= range.0 && v <= range.1) {
            return Err(bad(format!(
                "range {what} {} {unit}: expected a value in {r}",
                num(v)
            )));
        }
    }
    if lo > hi {
        return Err(bad(format!(
            "range {}..{} {unit}: its start is above its end (accepted: {r})",
            num(lo),
            num(hi)
        )));
    }
    let points = if step.is_finite() && step > 0.0 {
        ((hi - lo) / step + 1e-9).floor() + 1.0
    } else {
        return Err(bad(format!(
            "range step {} {unit}: expected a finite step > 0 {unit}",
            num(step)
        )));
    };
    if points > MAX_CHARGE_POINTS as f64 {
        return Err(bad(format!(
            "range {}..{}:{} {unit} has {} points: at most {MAX_CHARGE_POINTS} (each a fleet \
             simulation); use a coarser step",
            num(lo),
            num(hi),
            num(step),
            num(points)
        )));
    }
    Ok((0..points as usize).map(|k| lo + k as f64 * step).collect())
}

/// The examples of [`parse_range`]'s fields.
fn example(field: &str) -> &'static str {
    if field == "cv" {
        "4.0..4.2:0.05"
    } else {
        "0.5..3:0.25"
    }
}

/// A range `START..END[:STEP]` of numbers in `unit` (each may carry the unit, e.g.
/// `0.5C..3C:0.25C`), or one number (`START..START`); a missing step is `default_step`: the
/// syntax of `--charge-rate` / `--cv` and of Python's `charge_rate=` / `cv=` strings. Only the
/// syntax and finiteness are checked here; [`charge_rates`] checks the range.
///
/// ```
/// use ea_fleet::charge_rates::parse_range;
/// assert_eq!(parse_range("charge_rate", "0.5..3:0.25", "C", 0.25).unwrap(), (0.5, 3.0, 0.25));
/// assert_eq!(parse_range("cv", "4.0V..4.2V", "V", 0.05).unwrap(), (4.0, 4.2, 0.05));
/// assert!(parse_range("charge_rate", "fast", "C", 0.25).is_err());
/// ```
///
/// # Errors
/// A part that is not a finite number, naming `field`, the part and the unit.
pub fn parse_range(
    field: &str,
    s: &str,
    unit: &str,
    default_step: f64,
) -> Result<(f64, f64, f64), Error> {
    let part = |p: &str, name: &str| -> Result<f64, Error> {
        let p = p.trim();
        let bare = p
            .strip_suffix(unit)
            .or_else(|| p.strip_suffix(&unit.to_ascii_lowercase()))
            .unwrap_or(p)
            .trim();
        match bare.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(Error::Invalid {
                field: field.into(),
                message: format!(
                    "range {name} {} is not a finite number in {unit}; expected START..END[:STEP] \
                     in {unit}, e.g. {}",
                    ea_io::clip(p),
                    example(field)
                ),
            }),
        }
    };
    let Some((a, rest)) = s.split_once("..") else {
        let v = part(s, "value")?;
        return Ok((v, v, default_step));
    };
    let (b, step) = match rest.split_once(':') {
        Some((b, st)) => (b, part(st, "step")?),
        None => (rest, default_step),
    };
    Ok((part(a, "start")?, part(b, "end")?, step))
}

/// The accepted CV range of `spec`'s cells: above the `[pack]` cutoff, at most its
/// `full_voltage_v` (the voltage its capacity was measured to: a higher ceiling would charge
/// beyond the measured capacity). Refused without a `[pack]`: the nominal-voltage pack's charge
/// is CC only and has no CV voltage to vary.
fn cv_range(spec: &FleetSpec) -> Result<(f64, f64), Error> {
    let Some(p) = &spec.pack else {
        return Err(Error::Invalid {
            field: "cv".into(),
            message: "the fleet has no [pack] (the nominal-voltage pack): its charge is the CC \
                      phase alone and cv_voltage_v is not used, so there is no CV voltage to \
                      search (give a voltage-aware [pack] with full_voltage_v)"
                .into(),
        });
    };
    let hi = p.full_voltage_v.unwrap_or(CV_VOLTAGE_RANGE.1);
    let lo = p.cutoff_voltage_v.unwrap_or(CV_VOLTAGE_RANGE.0);
    Ok((lo, hi))
}

/// The charge of `route` (its own, else its segment mission's), mutably.
fn charge_mut(r: &mut crate::spec::RouteSpec) -> Option<&mut ChargeSpec> {
    if r.charge.is_some() {
        return r.charge.as_mut();
    }
    match r.mission.as_mut() {
        Some(MissionSpec::Segments(s)) => s.charge.as_mut(),
        _ => None,
    }
}

/// One grid point of route `ri`: the fleet simulated and its row (refused points too).
fn row(
    spec: &FleetSpec,
    ri: usize,
    c_rate: f64,
    cv: f64,
    draws: Option<&Draws>,
) -> Result<ChargeRateRow, Error> {
    let mut s = spec.clone();
    if let Some(c) = charge_mut(&mut s.route[ri]) {
        c.c_rate = c_rate;
        c.cv_voltage_v = cv;
    }
    let name = spec.route[ri].name.clone();
    let empty = |why: String| ChargeRateRow {
        route: name.clone(),
        c_rate,
        cv_voltage_v: cv,
        turnaround_min: None,
        flights_per_day: None,
        pack_life_flights: None,
        packs_per_year: None,
        lost_flights: None,
        cost_per_km_usd: None,
        cost_per_flight_usd: None,
        battery_per_km_usd: None,
        energy_per_km_usd: None,
        aircraft_hours_per_km_usd: None,
        lost_flights_per_km_usd: None,
        p_no_flight_lost: None,
        refused: Some(why),
    };
    let r = match crate::simulate(&s) {
        Ok(r) => r,
        // the point's own refusal (its day overflows, a ceiling the cell cannot take): a row
        // that says so; anything else (an interrupted run) is the caller's
        Err(e) if e.kind() == crate::ErrorKind::BadInput => return Ok(empty(e.to_string())),
        Err(e) => return Err(e),
    };
    let sm = &r.summary;
    let ta: Vec<_> = r.turnaround.iter().filter(|t| t.route == name).collect();
    let flights_per_day = spec
        .group
        .iter()
        .filter_map(|g| {
            ta.iter()
                .find(|t| t.group == g.name)
                .map(|t| u64::from(t.per_day) * u64::from(g.tails))
        })
        .sum();
    let km = sm.distance_km;
    let per_km = |usd: f64| (km > 0.0).then(|| usd / km);
    let cs = &r.cost_split;
    let p = match draws {
        Some(d) => Some(crate::montecarlo::p_no_flight_lost(&s, d)?),
        None => None,
    };
    Ok(ChargeRateRow {
        route: name.clone(),
        c_rate,
        cv_voltage_v: cv,
        turnaround_min: ta.iter().map(|t| t.turnaround_min).reduce(f64::max),
        flights_per_day: Some(flights_per_day),
        pack_life_flights: sm.mean_pack_flights,
        packs_per_year: Some(sm.packs_bought as f64 / f64::from(spec.fleet.years)),
        lost_flights: Some(sm.flights_lost),
        cost_per_km_usd: sm.cost_per_km_usd,
        cost_per_flight_usd: Some(sm.cost_per_flight_usd),
        battery_per_km_usd: per_km(cs.battery_usd + cs.swaps_usd - cs.residual_value_usd),
        energy_per_km_usd: per_km(cs.energy_usd),
        aircraft_hours_per_km_usd: per_km(cs.time_usd),
        lost_flights_per_km_usd: per_km(cs.lost_usd),
        p_no_flight_lost: p,
        refused: None,
    })
}

/// Relative cost difference below which two rows tie.
const TIE: f64 = 1e-12;

/// The table and the best charge per route; see the [module docs](self).
///
/// # Errors
/// An invalid fleet (as `fleet simulate` refuses it, at the file's charges), a bad range
/// (naming `charge_rate` or `cv`, the value, the unit and the accepted range), no route with a
/// charge, a `cv` range without a `[pack]`, too much work, or a failed draw.
pub fn charge_rates(spec: &FleetSpec, opts: &ChargeRateOptions) -> Result<ChargeRates, Error> {
    let (rates, cvs) = charge_grids(spec, opts)?;
    // the file's fleet must be valid as it stands
    let file = crate::simulate(spec)?;
    let routes = charged_routes(spec)?;
    let points = charge_points(spec, &routes, &rates, cvs.as_deref());
    let draws = opts.draws.as_ref();
    let runs = points.len() as f64 * draws.map_or(1.0, |d| d.count as f64 + 1.0);
    crate::work::check(
        crate::work_estimate(spec)?,
        runs,
        &format!(
            "({} charge points{})",
            points.len(),
            draws.map_or(String::new(), |d| format!(" × ({} draws + 1)", d.count))
        ),
    )?;
    let rows: Vec<ChargeRateRow> = points
        .par_iter()
        .map(|&(ri, c, cv)| row(spec, ri, c, cv, draws))
        .collect::<Result<_, _>>()?;
    let per_km = file.summary.cost_per_km_usd.is_some();
    let mut best = Vec::new();
    let mut warnings = file.warnings.clone();
    for &ri in &routes {
        if let Some(b) = route_best(
            spec,
            ri,
            &rows,
            &rates,
            cvs.as_deref(),
            per_km,
            &mut warnings,
        ) {
            best.push(b);
        }
    }
    let absent = absent_notes(&rows, draws.is_none());
    Ok(ChargeRates {
        rows,
        best,
        objective: if per_km {
            "cost_per_km_usd"
        } else {
            "cost_per_flight_usd"
        },
        absent,
        evaluations: 1 + runs as u64,
        warnings,
    })
}

/// The grids of charge rates and (with a `cv` range) CV voltages, checked, at most
/// [`MAX_CHARGE_POINTS`] points per route.
fn charge_grids(
    spec: &FleetSpec,
    opts: &ChargeRateOptions,
) -> Result<(Vec<f64>, Option<Vec<f64>>), Error> {
    let rates = grid("charge_rate", opts.c_rate, "C", C_RATE_RANGE)?;
    let cvs = match opts.cv_voltage_v {
        Some(r) => Some(grid("cv", r, "V", cv_range(spec)?)?),
        None => None,
    };
    if rates.len() * cvs.as_ref().map_or(1, Vec::len) > MAX_CHARGE_POINTS {
        return Err(Error::Invalid {
            field: "charge_rate".into(),
            message: format!(
                "{} charge rates × {} CV voltages: at most {MAX_CHARGE_POINTS} points per route \
                 (each a fleet simulation); use coarser steps",
                rates.len(),
                cvs.as_ref().map_or(1, Vec::len)
            ),
        });
    }
    Ok((rates, cvs))
}

/// The routes a group flies that state a charge; refuses a fleet with none.
fn charged_routes(spec: &FleetSpec) -> Result<Vec<usize>, Error> {
    let routes: Vec<usize> = spec
        .route
        .iter()
        .enumerate()
        .filter(|(_, r)| {
            r.charge_spec().is_some()
                && spec
                    .group
                    .iter()
                    .any(|g| g.flights.iter().any(|f| f.route == r.name))
        })
        .map(|(i, _)| i)
        .collect();
    if routes.is_empty() {
        return Err(Error::Invalid {
            field: "charge_rate".into(),
            message: "no route that a group flies states a charge (route charge = { c_rate, \
                      cv_voltage_v }, or its mission's charge): there is no charge rate to vary"
                .into(),
        });
    }
    Ok(routes)
}

/// Every point `(route, charge rate, CV voltage)` flown: each route at each rate and CV voltage
/// (the route's own CV voltage without a `cv` range).
fn charge_points(
    spec: &FleetSpec,
    routes: &[usize],
    rates: &[f64],
    cvs: Option<&[f64]>,
) -> Vec<(usize, f64, f64)> {
    let mut points = Vec::new();
    for &ri in routes {
        let file_cv = spec.route[ri].charge_spec().map_or(4.2, |c| c.cv_voltage_v);
        for &cv in cvs.unwrap_or(&[file_cv]) {
            for &c in rates {
                points.push((ri, c, cv));
            }
        }
    }
    points
}

/// The best charge of route `ri` among `rows` by the objective (per km with `per_km`, else per
/// flight); warns of a route all refused, a tie, or a best on a range's bound.
fn route_best(
    spec: &FleetSpec,
    ri: usize,
    rows: &[ChargeRateRow],
    rates: &[f64],
    cvs: Option<&[f64]>,
    per_km: bool,
    warnings: &mut Vec<String>,
) -> Option<ChargeRateBest> {
    let objective = |r: &ChargeRateRow| {
        if per_km {
            r.cost_per_km_usd
        } else {
            r.cost_per_flight_usd
        }
    };
    let name = &spec.route[ri].name;
    let mine: Vec<&ChargeRateRow> = rows.iter().filter(|r| &r.route == name).collect();
    let priced: Vec<(&ChargeRateRow, f64)> = mine
        .iter()
        .filter_map(|r| objective(r).map(|c| (*r, c)))
        .collect();
    let Some(&(b, cost)) = priced.iter().min_by(|a, b| a.1.total_cmp(&b.1)) else {
        warnings.push(crate::warnings::charge_all_refused(name));
        return None;
    };
    let tied_with: Vec<[f64; 2]> = priced
        .iter()
        .filter(|(r, c)| !std::ptr::eq(*r, b) && (c - cost).abs() <= TIE * cost.abs())
        .map(|(r, _)| [r.c_rate, r.cv_voltage_v])
        .collect();
    if !tied_with.is_empty() {
        let objective_unit = if per_km { "USD/km" } else { "USD per flight" };
        warnings.push(crate::warnings::charge_tie(
            name,
            [b.c_rate, b.cv_voltage_v],
            &tied_with,
            cost,
            objective_unit,
        ));
    }
    // a tie is not an answer on the edge: the edge warnings speak of a unique best
    let (lo, hi) = (rates[0], rates[rates.len() - 1]);
    if tied_with.is_empty() && rates.len() > 1 && (b.c_rate == lo || b.c_rate == hi) {
        warnings.push(crate::warnings::charge_on_range_bound(
            name,
            b.c_rate,
            "C",
            (lo, hi),
        ));
    }
    if let Some(cvs) = cvs.filter(|v| v.len() > 1 && tied_with.is_empty()) {
        let (lo, hi) = (cvs[0], cvs[cvs.len() - 1]);
        if b.cv_voltage_v == lo || b.cv_voltage_v == hi {
            warnings.push(crate::warnings::charge_on_range_bound(
                name,
                b.cv_voltage_v,
                "V",
                (lo, hi),
            ));
        }
    }
    Some(ChargeRateBest {
        route: name.clone(),
        file_c_rate: spec.route[ri].charge_spec().map_or(f64::NAN, |c| c.c_rate),
        c_rate: b.c_rate,
        cv_voltage_v: b.cv_voltage_v,
        cost_per_km_usd: b.cost_per_km_usd,
        cost_per_flight_usd: b.cost_per_flight_usd.unwrap_or(f64::NAN),
        tied_with,
    })
}

/// Why a column is absent from some or all rows (`without_draws`: `p_no_flight_lost`).
fn absent_notes(
    rows: &[ChargeRateRow],
    without_draws: bool,
) -> std::collections::BTreeMap<&'static str, String> {
    let mut absent = std::collections::BTreeMap::new();
    if without_draws {
        absent.insert("p_no_flight_lost", P_ABSENT.to_string());
    }
    let flown = |r: &&ChargeRateRow| r.refused.is_none();
    if rows
        .iter()
        .filter(flown)
        .any(|r| r.pack_life_flights.is_none())
    {
        absent.insert(
            "pack_life_flights",
            "absent on the rows whose fleet retires no pack within the horizon: the mean life \
             of no pack is undefined, not 0"
                .to_string(),
        );
    }
    if rows
        .iter()
        .filter(flown)
        .any(|r| r.cost_per_km_usd.is_none())
    {
        absent.insert(
            "cost_per_km_usd",
            "absent on the rows whose fleet flies 0 km (power segments only): a cost per km is \
             undefined"
                .to_string(),
        );
    }
    absent
}
