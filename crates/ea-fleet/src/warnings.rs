//! The fleet's warnings, worded once: the CLI prints them on stderr (`warning: …`) and in its
//! JSON `warnings`, the Python package returns them with the same text. A warning is an answer
//! that hit a bound, a clamp or an undefined ratio; the numbers beside it stay as computed
//! (ARCHITECTURE.md, rule 6).

use ea_model::error::fmt_short as num;

/// The fleet flew no distance: every route it flies is made of power segments (no cruise
/// distance), so a cost per km is undefined and is left out; the costs per flight and per
/// flight-hour stand in for it.
pub fn no_distance(routes: &[&str], per_flight_usd: f64, per_hour_usd: f64) -> String {
    format!(
        "the fleet flies 0 km ({} power segments without a distance): the cost per km is \
         undefined and left out; the fleet costs {} USD per flight and {} USD per flight-hour",
        routes_fly(routes),
        num(per_flight_usd),
        num(per_hour_usd),
    )
}

/// No pack retired within the horizon of `days` days: the mean pack life is undefined and left
/// out (`null` in JSON, empty in CSV, NaN in Python), never 0.
pub fn no_retirement(days: u32) -> String {
    format!(
        "no pack retired within the {} days of the horizon: the mean pack life (flights, days) \
         is undefined and left out (null), not 0; the packs' SOH at the end is in the pack rows",
        days
    )
}

/// Route `route`, flown by group `group` at `mass_kg` take-off mass, has cruise speeds below the
/// stall speed: `stall` is the sentence of [`ea_sweep::study::stall_warning`], the fixed-leg
/// study's wording.
pub fn route_below_stall(route: &str, group: &str, mass_kg: f64, stall: &str) -> String {
    format!(
        "route \"{route}\" of group \"{group}\" ({} kg at take-off): {stall}",
        num(mass_kg.round())
    )
}

/// Candidate battery `battery` cannot fly group `group` at the optimum's speeds, refused by the
/// fleet's validation with `why`: the optimiser never chose it.
pub fn battery_cannot_fly(group: &str, battery: &str, why: &str) -> String {
    format!("group \"{group}\" cannot fly battery \"{battery}\" (not chosen): {why}")
}

/// Route `route`'s charge is its CC phase alone: its pack (the nominal-voltage pack, or a
/// `[pack]` without a charge resistance) has no model of the CV tail ([`crate::turnaround`]).
pub fn charge_cc_only(route: &str) -> String {
    format!(
        "route \"{route}\": the pack has no cell curve with a charge resistance, so its charge \
         time is the CC phase alone, charge drawn / (c_rate · I_1C), a lower bound without the \
         CV tail (cv_voltage_v and cv_cutoff_c not used)"
    )
}

/// Base `b` loses flights to its chargers' queue ([`crate::chargers`]): its tails wait for a
/// free charger until flights no longer land within their operating day.
pub fn chargers_short(b: &crate::chargers::BaseRow) -> String {
    let plural = |n: u64| if n == 1 { "" } else { "s" };
    let used = if b.chargers_used < b.chargers {
        format!(
            " (the plan leaves {} idle: using them would lose more)",
            b.chargers - b.chargers_used
        )
    } else {
        String::new()
    };
    format!(
        "base \"{}\": with {} charger{}{used} its tails wait up to {} min (mean {} min) per \
         charge for a free charger, and {} flight{} a flying day, {} in the horizon, are lost \
         because they would land after the operating day (counted in flights_lost; {} a day \
         tail by tail, the group losing its tails' most); more chargers or fewer flights would \
         fly them",
        b.base,
        b.chargers,
        plural(u64::from(b.chargers)),
        num((b.max_wait_min * 10.0).round() / 10.0),
        num((b.mean_wait_min * 10.0).round() / 10.0),
        b.flights_lost_per_day,
        plural(b.flights_lost_per_day),
        b.flights_lost,
        b.queue_flights_lost_per_day,
    )
}

/// Base `base` of `chargers` chargers lost flights, and the search for fewer chargers that lose
/// fewer ([`crate::chargers`]) stopped at `bound` charges simulated.
pub fn chargers_search_capped(base: &str, chargers: u32, bound: u64) -> String {
    format!(
        "base \"{base}\": the search for fewer of its {chargers} chargers that lose fewer flights \
         stopped at {bound} charges simulated, so a plan with more chargers may lose more flights \
         than one with fewer"
    )
}

/// Group `group` flies `per_day = "max"` on route `route`: `n` flights a day, of `cycle_min`
/// min each (flight and `ground_min` min of ground time) in its `hours`-hour day; `capped`:
/// the most flights per day a tail may fly stopped it first.
pub fn per_day_max(
    group: &str,
    route: &str,
    n: u64,
    capped: Option<u64>,
    hours: f64,
    cycle_min: f64,
    ground_min: f64,
) -> String {
    format!(
        "group \"{group}\": per_day = \"max\" flies route \"{route}\" {n} time{} a day, {} min \
         a flight with its turnaround ({} min on the ground), in its {} h operating day{}",
        if n == 1 { "" } else { "s" },
        num((cycle_min * 10.0).round() / 10.0),
        num((ground_min * 10.0).round() / 10.0),
        num(hours),
        match capped {
            Some(m) => format!(", capped at {m} flights a tail per day (more would fit)"),
            None => String::new(),
        }
    )
}

/// `packs` pack rows had a state of health below 0 (reported as 0).
pub fn soh_below_zero(packs: usize) -> String {
    format!(
        "{packs} pack{} faded below 0 % state of health and {} reported at 0: calendar fade goes \
         on on days a pack does not fly, and a pack retires only before a flight (a group that \
         flies seldom, or a large calendar_per_sqrt_day)",
        if packs == 1 { "" } else { "s" },
        if packs == 1 { "is" } else { "are" },
    )
}

/// The file's speeds, some outside the range searched (`routes`: `(name, km/h)`), cost less
/// than the best fleet inside it: the answer keeps to the range asked.
pub fn file_beats_range(
    routes: &[(&str, f64)],
    (lo, hi): (f64, f64),
    file_usd_per_km: f64,
    best_usd_per_km: f64,
) -> String {
    let speeds: Vec<String> = routes
        .iter()
        .map(|(r, v)| format!("{r} at {} km/h", num(*v)))
        .collect();
    format!(
        "the file's speeds ({}, outside the range searched, {}..{} km/h) cost {} USD/km, less \
         than the best inside it, {} USD/km: the answer keeps to the range asked (widen the \
         speed range to include them)",
        speeds.join(", "),
        num(lo),
        num(hi),
        num(file_usd_per_km),
        num(best_usd_per_km)
    )
}

/// Route `route`'s best speed `v` lies on an end of the range searched (`upper`: its top), or
/// within one grid step of it (`v` refined off the grid from the end point).
pub fn speed_on_range_bound(route: &str, v: f64, (lo, hi): (f64, f64), upper: bool) -> String {
    let end = if upper { hi } else { lo };
    let end_word = if upper { "top" } else { "bottom" };
    format!(
        "route \"{route}\": the best speed, {} km/h, is {} of the range searched ({}..{} km/h): \
         a {} speed may cost less (widen the speed range)",
        num((v * 1e3).round() / 1e3),
        if v == end {
            format!("the {end_word}")
        } else {
            format!("within one grid step of the {end_word}")
        },
        num(lo),
        num(hi),
        if upper { "faster" } else { "slower" },
    )
}

/// Route `route`'s best speed `v` lies next to the DOD limit: at `beyond` km/h a new pack's
/// first flight needs more than `dod_max`.
pub fn speed_on_dod_limit(route: &str, v: f64, beyond: f64, dod_max: f64) -> String {
    format!(
        "route \"{route}\": the best speed, {} km/h, is next to the DOD limit: at {} km/h a new \
         pack's first flight needs more than dod_max {} % (the optimum is on that bound)",
        num(v),
        num(beyond),
        num(100.0 * dod_max)
    )
}

/// `[spares] max_orders_per_year = cap` held `held` orders back to a later year, `waiting` of
/// them still unplaced at the end of the horizon (neither paid nor counted in the residual
/// value).
pub fn orders_capped(cap: u32, held: u64, waiting: u64) -> String {
    format!(
        "max_orders_per_year = {cap} held {held} order{} back to a later year{}: the cap binds \
         (lost flights and the packs' timing are the capped plan's)",
        if held == 1 { "" } else { "s" },
        if waiting > 0 {
            format!(", {waiting} still waiting at the end of the horizon (not bought)")
        } else {
            String::new()
        }
    )
}

/// `fleet optimize --spares`: the best initial spares `n` lie on an end of the range searched.
pub fn spares_on_range_bound(n: u32, (lo, hi): (u32, u32), upper: bool) -> String {
    format!(
        "the best initial spares, {n} per pack type, is the {} of the range searched ({lo}..{hi}): \
         {} spares may cost less (widen the spares range)",
        if upper { "top" } else { "bottom" },
        if upper { "more" } else { "fewer" },
    )
}

/// `fleet optimize --policy`: the policies `tied` cost as little as the one chosen,
/// `usd_per_km`: the choice is not a ranking.
pub fn policies_tie(chosen: &str, tied: &[&str], usd_per_km: f64) -> String {
    format!(
        "procurement policy {chosen} ties with {} at {} USD/km: kept, but the search does not \
         rank them (their fleets cost the same; the policy does not matter here)",
        tied.join(", "),
        num(usd_per_km)
    )
}

/// `fleet optimize --charge-rate`: every charge point of route `route` was refused (each row
/// says why), so it has no best rate.
pub fn charge_all_refused(route: &str) -> String {
    format!(
        "route \"{route}\": every charge point searched was refused (see each row's refused): no \
         best charge rate"
    )
}

/// `fleet optimize --charge-rate`: route `route`'s best charge `[c_rate, cv_voltage_v]` costs
/// `cost` (in `unit`: USD/km, or USD per flight for a fleet that flies 0 km), as do the points
/// `tied`: a tie, not a ranking.
pub fn charge_tie(route: &str, best: [f64; 2], tied: &[[f64; 2]], cost: f64, unit: &str) -> String {
    let others: Vec<String> = tied
        .iter()
        .map(|[c, v]| format!("{} C to {} V", num(*c), num(*v)))
        .collect();
    format!(
        "route \"{route}\": the charge at {} C to {} V ties with {} at {} {unit}: shown first, \
         but not ranked (their fleets cost the same)",
        num(best[0]),
        num(best[1]),
        others.join(", "),
        num(cost)
    )
}

/// `fleet optimize --charge-rate` / `--cv`: route `route`'s best `value` (in `unit`) is an end of
/// the range searched `lo..hi`: the optimum may lie beyond it.
pub fn charge_on_range_bound(route: &str, value: f64, unit: &str, (lo, hi): (f64, f64)) -> String {
    let flag = if unit == "C" { "--charge-rate" } else { "--cv" };
    format!(
        "route \"{route}\": the best {} {} {unit} is an end of the range searched ({}..{} \
         {unit}): a charge beyond it may cost less (widen {flag})",
        if unit == "C" {
            "charge rate"
        } else {
            "CV voltage"
        },
        num(value),
        num(lo),
        num(hi)
    )
}

/// Route `route`'s charge time takes the pack's `cell_resistance_ohm = r_ohm` (a DC
/// resistance) as its charge resistance: its CV tail is not fitted to charge records, so the
/// charge time is uncalibrated (the scenario's words, [`ea_sweep::warnings`]).
pub fn charge_uncalibrated(route: &str, r_ohm: f64) -> String {
    format!(
        "route \"{route}\": the charge time takes the pack's cell_resistance_ohm = {} ohm as its \
         charge resistance: a DC resistance, not fitted to charges, so the CV tail and the \
         turnaround are uncalibrated (set [pack] charge_resistance_ohm, e.g. from eaplan charge \
         fit)",
        num(r_ohm)
    )
}

/// Battery `battery` has no charge term and route `route` charges its packs: the charge sets
/// the route's turnaround and energy window, but not how fast its packs fade.
pub fn charge_term_absent(battery: &str, route: &str) -> String {
    format!(
        "route \"{route}\": battery \"{battery}\" has no charge term ([[fade]] charge = {{ k, \
         c_ref }}): the route's charge sets its turnaround and energy window but does not change \
         how fast its packs fade"
    )
}

/// Battery `battery`'s charge term was fitted on charge rates `term.seen = [lo, hi]`, and route
/// `route` charges its packs at `c_rate` (C, after its base's charger cap) outside them: the
/// factor `(c_rate / c_ref)^k` on its flights' stress is an extrapolation.
pub fn charge_term_extrapolated(
    battery: &str,
    route: &str,
    c_rate: f64,
    term: &ea_model::charge::ChargeStress,
) -> String {
    let [lo, hi] = term.seen.unwrap_or([c_rate, c_rate]);
    format!(
        "route \"{route}\": battery \"{battery}\" is charged at {} C, outside the charge rates \
         its charge term was fitted on ({} C to {} C): its factor (c_rate / c_ref)^k = {} on the \
         route's fade is an extrapolation",
        num(c_rate),
        num(lo),
        num(hi),
        num(term.factor(c_rate))
    )
}

/// `route "a" flies` or `routes "a", "b" fly`.
pub(crate) fn routes_fly(names: &[&str]) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
    if names.len() == 1 {
        format!("route {} flies", quoted[0])
    } else {
        format!("routes {} fly", quoted.join(", "))
    }
}

/// Group `group`'s day, planned on new packs, overflows its operating day at the end of life
/// ([`crate::turnaround`], "The aged pack's charge"): route `route`'s turnaround grows from
/// `turnaround_min[0]` to `turnaround_min[1]` min, and of its `per_day` flights `fit` fit then;
/// `day_h` is the end-of-life day and the operating day, h.
pub fn turnaround_eol(
    group: &str,
    route: &str,
    turnaround_min: [f64; 2],
    per_day: u64,
    fit: u64,
    day_h: [f64; 2],
) -> String {
    let n = |v: f64| ea_model::error::fmt_sig(v, 4);
    format!(
        "group \"{group}\": at the end of life its packs charge longer and its day takes {} h, \
         more than its operating day of {} h (the day is planned on new packs): route \
         \"{route}\"'s turnaround grows from {} to {} min (turnaround_min_eol), and {fit} of its \
         {per_day} flights a day fit then; fly fewer, charge faster or give a longer day",
        n(day_h[0]),
        n(day_h[1]),
        n(turnaround_min[0]),
        n(turnaround_min[1]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_distance_names_the_routes_and_the_stand_ins() {
        let w = no_distance(&["vah01"], 8.19, 30.1);
        assert!(w.contains("route \"vah01\" flies power segments"), "{w}");
        assert!(
            w.contains("8.19 USD per flight and 30.1 USD per flight-hour"),
            "{w}"
        );
        let w = no_distance(&["a", "b"], 1.0, 2.0);
        assert!(w.contains("routes \"a\", \"b\" fly"), "{w}");
    }
}
