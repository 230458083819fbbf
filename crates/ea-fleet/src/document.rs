//! The answers of the fleet commands as documents: the JSON `inputs` and sections of `fleet
//! simulate`, `fleet update`, `fleet compare` and `fleet optimize` (each of its questions), and
//! their headlines in words, built once here so that a front end renders a [`Document`]
//! instead of assembling one (the CLI writes the JSON envelope around it, and tables and CSV of
//! its rows; the Python binding does not use them yet).
//!
//! A [`Document`] holds plain [`serde_json::Value`]s: its sections in order, the keys inside a
//! value in `serde_json`'s map order (the order inserted where its `preserve_order` feature is
//! on, as in the CLI). A figure that does not exist is `null` ([`NONE_ALLOWED`]: a pack still
//! in service has no retirement day, …); every other `null` would be a NaN, and a front end
//! refuses it ([`Document::none_allowed`] says which keys may be `null`).

use serde::Serialize;
use serde_json::{Map, Value, json};

use ea_sweep::words::human_number as n;

use crate::charge_rates::ChargeRates;
use crate::compare::Comparison;
use crate::update::Update;
use crate::{Error, FleetOptimum, FleetReport, FleetSpec};

/// The fields of the fleet's rows that may be none: `null` in JSON, empty in CSV and in the
/// table (a pack still in service has no retirement day, a fleet whose packs do not retire no
/// mean pack life, a year without a pack in service no SOH, a group or route that flies no km
/// no cost per km). Every other `null` would be a NaN and is refused.
pub const NONE_ALLOWED: [&str; 22] = [
    "retired_day",
    // fleet update: a tail without checks, a first pack in service at the end
    "last_check_flights",
    "last_check_soh",
    "retire_day_p10",
    "retire_day_p50",
    "retire_day_p90",
    "retire_date_p10",
    "retire_date_p50",
    "retire_date_p90",
    // a turnaround row of a route without a charge, a CC-only charge, an unbounded day
    "charge_c_rate",
    "cc_min",
    "cv_min",
    "charge_min",
    "operating_hours_per_day",
    // a base without a charger power limit
    "charger_power_kw",
    "mean_pack_flights",
    "mean_pack_days",
    "mean_soh_end",
    "min_soh_end",
    "cost_per_km_usd",
    "cost_per_flight_usd",
    "cost_per_flight_hour_usd",
];

/// The fields of a comparison's rows ([`crate::compare::HeadlineRow`],
/// [`crate::compare::YearDiffRow`]) that are `null` where one plan has no such figure.
pub const COMPARE_NONE_ALLOWED: [&str; 13] = [
    "a",
    "b",
    "difference",
    "change_pct",
    "a_cost_usd",
    "b_cost_usd",
    "cost_difference_usd",
    "a_discounted_cost_usd",
    "b_discounted_cost_usd",
    "a_orders",
    "b_orders",
    "a_flights_lost",
    "b_flights_lost",
];

/// One command's answer: its name, its `inputs` and its sections in order (a front end adds
/// the envelope's `schema_version` before and the `warnings` after).
#[derive(Debug, Clone, PartialEq)]
pub struct Document {
    /// The command, e.g. `fleet simulate`.
    pub command: &'static str,
    /// What was asked: the fleet as parsed and the options.
    pub inputs: Value,
    /// The sections, in order.
    pub sections: Vec<(&'static str, Value)>,
    /// The keys whose `null` means none (every other `null` is a NaN, a bug).
    pub none_allowed: &'static [&'static str],
}

/// `x` as JSON (a `null` where serde writes one: the front end checks them).
pub fn value<T: Serialize + ?Sized>(x: &T, what: &str) -> Result<Value, Error> {
    serde_json::to_value(x).map_err(|e| Error::Internal(format!("{what}: {e}")))
}

/// The fleet file's echo in a JSON `inputs`: the fleet as parsed, and its `uncertainty` tables
/// (`{}` without: they are not part of the fleet's own serialisation, which `fleet compare
/// --set` writes back as a file).
pub fn fleet_inputs(spec: &FleetSpec) -> Result<Value, Error> {
    let mut v = value(spec, "inputs.fleet")?;
    v["uncertainty"] = value(&spec.uncertainty_tables(), "inputs.fleet.uncertainty")?;
    Ok(v)
}

/// `{"fleet": …, "engine": …}`, the `inputs` every fleet question starts from.
fn fleet_engine(spec: &FleetSpec) -> Result<Map<String, Value>, Error> {
    let mut m = Map::new();
    m.insert("fleet".into(), fleet_inputs(spec)?);
    m.insert("engine".into(), Value::from(spec.engine.name()));
    Ok(m)
}

/// `fleet simulate`: the fleet (with its `engine`) as inputs; `summary`, `cost_split`,
/// `per_year`, `groups`, `routes`, `packs`, `tails`, and `turnaround` and `bases` when the
/// fleet has them.
///
/// # Errors
/// A value serde cannot write (a bug).
pub fn simulate(spec: &FleetSpec, r: &FleetReport) -> Result<Document, Error> {
    let mut inputs = fleet_inputs(spec)?;
    inputs["engine"] = Value::from(spec.engine.name());
    let mut sections = vec![
        ("summary", value(&r.summary, "summary")?),
        ("cost_split", value(&r.cost_split, "cost_split")?),
        ("per_year", value(&r.per_year, "per_year")?),
        ("groups", value(&r.groups, "groups")?),
        ("routes", value(&r.routes, "routes")?),
        ("packs", value(&r.packs, "packs")?),
        ("tails", value(&r.tails, "tails")?),
    ];
    if !r.turnaround.is_empty() {
        sections.push(("turnaround", value(&r.turnaround, "turnaround")?));
    }
    if !r.bases.is_empty() {
        sections.push(("bases", value(&r.bases, "bases")?));
    }
    Ok(Document {
        command: "fleet simulate",
        inputs,
        sections,
        none_allowed: &NONE_ALLOWED,
    })
}

/// `fleet update`'s own sections: `update` (`checks`, `today_day`, `noise_soh`, and
/// `today_date` with `[fleet] start_date`), `retirement`, `rotations`, `rotations_note`.
///
/// # Errors
/// A value serde cannot write (a bug).
pub fn update_sections(u: &Update, noise_soh: f64) -> Result<Vec<(&'static str, Value)>, Error> {
    Ok(vec![
        ("update", update_meta(u, noise_soh)),
        ("retirement", value(&u.tails, "retirement")?),
        ("rotations", value(&u.rotations, "rotations")?),
        ("rotations_note", Value::from(u.rotations_note.as_str())),
    ])
}

/// What `fleet update` learned from: `{"checks", "today_day", "noise_soh"}`, and `"today_date"`
/// when today was given as a date.
pub fn update_meta(u: &Update, noise_soh: f64) -> Value {
    let mut meta = json!({
        "checks": u.checks,
        "today_day": u.today_day,
        "noise_soh": noise_soh,
    });
    if let Some(d) = &u.today_date {
        meta["today_date"] = Value::from(d.as_str());
    }
    meta
}

/// `fleet update` without draws: the replan as [`simulate`]'s document, then
/// [`update_sections`].
///
/// # Errors
/// A value serde cannot write (a bug).
pub fn update(spec: &FleetSpec, u: &Update, noise_soh: f64) -> Result<Document, Error> {
    let mut d = simulate(spec, &u.report)?;
    d.command = "fleet update";
    d.sections.extend(update_sections(u, noise_soh)?);
    Ok(d)
}

/// `fleet compare`: plans A and B as inputs (and the `engine`), `headline` and `per_year`.
///
/// # Errors
/// A value serde cannot write (a bug).
pub fn compare(a: &FleetSpec, b: &FleetSpec, c: &Comparison) -> Result<Document, Error> {
    Ok(Document {
        command: "fleet compare",
        inputs: json!({
            "a": value(a, "inputs.a")?,
            "b": value(b, "inputs.b")?,
            "engine": a.engine.name(),
        }),
        sections: vec![
            ("headline", value(&c.headline, "headline")?),
            ("per_year", value(&c.per_year, "per_year")?),
        ],
        none_allowed: &COMPARE_NONE_ALLOWED,
    })
}

/// What `fleet optimize`'s speed and battery search was asked, as its front end spelled it
/// (the JSON `inputs` echo the names given).
#[derive(Debug, Clone, Default)]
pub struct OptimizeAsked {
    /// Speeds tried per route: min, max, step, km/h.
    pub speed_kmh: (f64, f64, f64),
    /// The candidate batteries as given (`all`, or names).
    pub batteries: Vec<String>,
    /// The policies as given.
    pub policy: Vec<String>,
    /// The spares range asked, only when asked.
    pub spares: Option<(u32, u32, u32)>,
}

/// `fleet optimize`'s speed and battery search: `routes`, `groups`, `spares` when searched,
/// and the file's and the best cost per km with the saving.
///
/// # Errors
/// A value serde cannot write (a bug).
pub fn optimize(
    spec: &FleetSpec,
    asked: &OptimizeAsked,
    o: &FleetOptimum,
) -> Result<Document, Error> {
    let (lo, hi, step) = asked.speed_kmh;
    let mut inputs = fleet_engine(spec)?;
    inputs.insert("speed_min_kmh".into(), Value::from(lo));
    inputs.insert("speed_max_kmh".into(), Value::from(hi));
    inputs.insert("speed_step_kmh".into(), Value::from(step));
    inputs.insert("batteries".into(), Value::from(asked.batteries.clone()));
    inputs.insert("policy".into(), Value::from(asked.policy.clone()));
    if let Some((lo, hi, st)) = asked.spares {
        inputs.insert("spares".into(), json!([lo, hi, st]));
    }
    let mut sections = vec![
        ("routes", value(&o.routes, "routes")?),
        ("groups", value(&o.groups, "groups")?),
    ];
    if let Some(sp) = &o.spares {
        sections.push(("spares", value(sp, "spares")?));
    }
    sections.extend([
        ("file_cost_per_km_usd", Value::from(o.file_cost_per_km_usd)),
        ("best_cost_per_km_usd", Value::from(o.best_cost_per_km_usd)),
        ("saving_usd_per_km", Value::from(o.saving_usd_per_km)),
    ]);
    Ok(Document {
        command: "fleet optimize",
        inputs: Value::Object(inputs),
        sections,
        none_allowed: &[],
    })
}

/// What `--spares-for P` / `--service F --confidence C` ask: the target, and with a service
/// level the (fraction, confidence).
#[derive(Debug, Clone, Copy)]
pub struct SparesAsked {
    /// P(no flight lost), or with `service` the service level.
    pub target: f64,
    /// The service level and the fraction of draws that must reach it.
    pub service: Option<(f64, f64)>,
    /// The draws.
    pub draws: ea_sweep::montecarlo::Draws,
}

impl SparesAsked {
    /// The `inputs` of a spares search: the fleet, the engine, the target, then `extra`, then
    /// the draws and seed.
    fn inputs(&self, spec: &FleetSpec, extra: &[(&str, Value)]) -> Result<Value, Error> {
        let mut m = fleet_engine(spec)?;
        match self.service {
            Some((s, c)) => {
                m.insert("service".into(), Value::from(s));
                m.insert("confidence".into(), Value::from(c));
            }
            None => {
                m.insert("spares_for".into(), Value::from(self.target));
            }
        }
        for (k, v) in extra {
            m.insert((*k).into(), v.clone());
        }
        m.insert("draws".into(), Value::from(self.draws.count));
        m.insert("seed".into(), Value::from(self.draws.seed));
        Ok(Value::Object(m))
    }

    /// What the search asks, in words.
    pub fn words(&self) -> String {
        match self.service {
            Some((s, c)) => format!(
                "at least {} % of the scheduled flights flown on {} % of draws",
                (1e6 * 100.0 * s).round() / 1e6,
                (1e6 * 100.0 * c).round() / 1e6
            ),
            None => format!("P(no flight lost) >= {}", self.target),
        }
    }
}

/// `fleet optimize --spares-for P` (or `--service`): the smallest spares, `spares`.
///
/// # Errors
/// A value serde cannot write (a bug).
pub fn spares(
    spec: &FleetSpec,
    asked: &SparesAsked,
    ans: &crate::montecarlo::SparesAnswer,
) -> Result<Document, Error> {
    Ok(Document {
        command: "fleet optimize",
        inputs: asked.inputs(spec, &[])?,
        sections: vec![("spares", value(ans, "spares")?)],
        none_allowed: &[],
    })
}

/// The headline of [`spares`].
pub fn spares_words(asked: &SparesAsked, ans: &crate::montecarlo::SparesAnswer) -> String {
    format!(
        "The smallest initial spares per pack type with {}: {} (P = {:.3} over {} draws, seed \
         {}{}).\n",
        asked.words(),
        ans.spares,
        ans.probability,
        asked.draws.count,
        asked.draws.seed,
        ans.probability_one_fewer
            .map(|p| format!("; with {}: P = {p:.3}", ans.spares - 1))
            .unwrap_or_default()
    )
}

/// `fleet optimize --spares-for P --policy a,b`: the chosen `policy`, its `spares` and every
/// policy's smallest spares, `policies`.
///
/// # Errors
/// A value serde cannot write (a bug).
pub fn spares_by_policy(
    spec: &FleetSpec,
    asked: &SparesAsked,
    policy: &[String],
    ans: &crate::montecarlo::PolicyChoice,
) -> Result<Document, Error> {
    Ok(Document {
        command: "fleet optimize",
        inputs: asked.inputs(spec, &[("policy", Value::from(policy.to_vec()))])?,
        sections: vec![
            ("policy", Value::from(ans.policy)),
            ("spares", value(&ans.spares, "spares")?),
            ("policies", value(&ans.policies, "policies")?),
        ],
        none_allowed: &[],
    })
}

/// The headline of [`spares_by_policy`].
pub fn spares_by_policy_words(
    asked: &SparesAsked,
    ans: &crate::montecarlo::PolicyChoice,
) -> String {
    let rows: Vec<String> = ans
        .policies
        .iter()
        .map(|r| {
            format!(
                "{} needs {} ({})",
                r.policy,
                r.spares,
                match r.cost_per_km_usd {
                    Some(x) => format!("{} USD/km", n(x)),
                    None => format!("{} USD per flight", n(r.cost_per_flight_usd)),
                }
            )
        })
        .collect();
    format!(
        "Order {} with {} initial spares per pack type: of the smallest pools with {} ({}), its \
         fleet costs least (P = {:.3} over {} draws, seed {}).\n",
        ans.policy,
        ans.spares.spares,
        asked.words(),
        rows.join(", "),
        ans.spares.probability,
        asked.draws.count,
        asked.draws.seed
    )
}

/// `fleet optimize --charge-rate MIN..MAX[:STEP] [--cv …] [--draws N]`: the table,
/// `charge_rates`.
///
/// # Errors
/// A value serde cannot write (a bug).
pub fn charge_rates(
    spec: &FleetSpec,
    opts: &crate::charge_rates::ChargeRateOptions,
    t: &ChargeRates,
) -> Result<Document, Error> {
    let (lo, hi, st) = opts.c_rate;
    let mut inputs = fleet_engine(spec)?;
    inputs.insert("charge_rate".into(), json!([lo, hi, st]));
    if let Some((lo, hi, st)) = opts.cv_voltage_v {
        inputs.insert("cv".into(), json!([lo, hi, st]));
    }
    if let Some(d) = opts.draws {
        inputs.insert("draws".into(), Value::from(d.count));
        inputs.insert("seed".into(), Value::from(d.seed));
    }
    Ok(Document {
        command: "fleet optimize",
        inputs: Value::Object(inputs),
        sections: vec![("charge_rates", value(t, "charge_rates")?)],
        none_allowed: &[],
    })
}

/// The answer of `fleet simulate` (and the replan of `fleet update`) in words: packs bought
/// and when, flights lost, cost per km (per flight for a fleet that flies 0 km) and its split,
/// the NPV at a discount rate, the mean pack life.
pub fn simulate_words(spec: &FleetSpec, r: &FleetReport) -> String {
    let s = &r.summary;
    let years = spec.fleet.years;
    let initial = s.tails;
    // the initial spares of every pack type (a pack type's shelf is sampled every block)
    let mut types: Vec<&str> = r
        .shelf_samples
        .iter()
        .map(|x| x.pack_type.as_str())
        .collect();
    types.sort_unstable();
    types.dedup();
    let spares = spec
        .spares
        .as_ref()
        .map_or(0, |sp| u64::from(sp.initial) * types.len() as u64);
    let mut per_year = vec![0u64; years as usize];
    for p in &r.packs {
        if let Some(d) = p.retired_day {
            per_year[((d - 1) / 365) as usize] += 1;
        }
    }
    let ordered: Vec<String> = per_year
        .iter()
        .enumerate()
        .filter(|(_, k)| **k > 0)
        .map(|(y, k)| format!("year {}: {k}", y + 1))
        .collect();
    let forecast = spec
        .spares
        .as_ref()
        .is_some_and(|s| s.policy == crate::Policy::Forecast);
    let how = if forecast {
        "ordered ahead of forecast ends of life or on retirement (retirements"
    } else {
        "ordered on retirement ("
    };
    let mut out = format!(
        "Over {years} years the fleet of {} tails flies {} flights ({} km, {} h) and buys {} \
         packs: {initial} at day 1, {spares} spares, {} {}.\n",
        count(s.tails),
        count(s.flights),
        count(s.distance_km.round() as u64),
        count(s.flight_hours.round() as u64),
        count(s.packs_bought),
        count(s.packs_bought - initial - spares),
        if ordered.is_empty() {
            how.split(" (").next().unwrap_or(how).to_string()
        } else if forecast {
            format!("{how} {})", ordered.join(", "))
        } else {
            format!("{how}{})", ordered.join(", "))
        }
    );
    // the flights a base's charger queue loses (ea_fleet::chargers) are lost too
    let queue: u64 = r.bases.iter().map(|b| b.flights_lost).sum();
    let stock_outs = s.flights_lost - queue.min(s.flights_lost);
    let share = |n: u64| 100.0 * n as f64 / (s.flights + s.flights_lost) as f64;
    out.push_str(&if stock_outs == 0 {
        "No flight is lost to a stock-out.\n".to_string()
    } else {
        format!(
            "{} flights ({:.2} %) are lost to stock-outs: tails grounded waiting for a pack.\n",
            count(stock_outs),
            share(stock_outs)
        )
    });
    if queue > 0 {
        out.push_str(&format!(
            "{} flights ({:.2} %) are lost to the chargers of their base (--table bases).\n",
            count(queue),
            share(queue)
        ));
    }
    // The split per km, or per flight for a fleet that flies 0 km (its cost per km is
    // undefined: the library's warning says so).
    let c = &r.cost_split;
    let split = |unit: f64| {
        format!(
            "battery {}, energy {}, time {}, swaps {}{}, less residual value {}",
            n(c.battery_usd / unit),
            n(c.energy_usd / unit),
            n(c.time_usd / unit),
            n(c.swaps_usd / unit),
            if c.lost_usd > 0.0 {
                format!(", lost flights {}", n(c.lost_usd / unit))
            } else {
                String::new()
            },
            n(c.residual_value_usd / unit),
        )
    };
    let total = count(s.cost_usd.round() as u64);
    out.push_str(&match s.cost_per_km_usd {
        Some(per_km) => format!(
            "Cost per km: {} USD ({}); total {total} USD.\nThat is {} USD per flight and {} USD \
             per flight-hour.\n",
            n(per_km),
            split(s.distance_km),
            n(s.cost_per_flight_usd),
            n(s.cost_per_flight_hour_usd)
        ),
        None => format!(
            "Cost per flight: {} USD ({}), per flight-hour {} USD; total {total} USD (no cost \
             per km: the fleet flies 0 km).\n",
            n(s.cost_per_flight_usd),
            split(s.flights as f64),
            n(s.cost_per_flight_hour_usd)
        ),
    });
    if s.lost_usd > 0.0 {
        out.push_str(&format!(
            "The lost flights cost {} USD ({} USD each), in the total.\n",
            count(s.lost_usd.round() as u64),
            n(spec.cost.lost_flight_usd)
        ));
    }
    if spec.cost.discount_rate > 0.0 {
        out.push_str(&format!(
            "At a discount rate of {} % a year: NPV {} USD, {} USD a year{}.\n",
            (1e6 * 100.0 * spec.cost.discount_rate).round() / 1e6,
            count(s.npv_usd.round().max(0.0) as u64),
            count(s.annualised_cost_usd.round().max(0.0) as u64),
            s.annualised_cost_per_km_usd
                .map(|x| format!(", {} USD per km annualised", n(x)))
                .unwrap_or_default()
        ));
    }
    let retired = r.packs.iter().filter(|p| p.retired_day.is_some()).count();
    out.push_str(&match (s.mean_pack_flights, s.mean_pack_days) {
        (Some(f), Some(d)) => format!(
            "Mean pack life: {} flights, {} days ({} packs retired).\n",
            n(f.round()),
            n(d.round()),
            count(retired as u64)
        ),
        _ => "No pack reaches its end of life within the horizon.\n".to_string(),
    });
    out
}

/// The answer of `fleet optimize`'s speed and battery search in words.
pub fn optimize_words(o: &FleetOptimum) -> String {
    let routes: Vec<String> = o
        .routes
        .iter()
        .map(|r| {
            if !r.optimised {
                format!(
                    "{} as in the file (a segment mission without a cruise distance: not \
                     optimised)",
                    r.route
                )
            } else if r.best_speed_kmh == r.speed_kmh {
                format!("{} at {} km/h (as in the file)", r.route, n(r.speed_kmh))
            } else {
                format!(
                    "{} at {:.1} km/h (file: {} km/h)",
                    r.route,
                    r.best_speed_kmh,
                    n(r.speed_kmh)
                )
            }
        })
        .collect();
    let groups: Vec<String> = o
        .groups
        .iter()
        .map(|g| {
            if g.best_battery == g.battery {
                format!("{} keeps {}", g.group, g.battery)
            } else {
                format!("{} takes {} (file: {})", g.group, g.best_battery, g.battery)
            }
        })
        .collect();
    let pct = if o.file_cost_per_km_usd > 0.0 {
        100.0 * o.saving_usd_per_km / o.file_cost_per_km_usd
    } else {
        0.0
    };
    let saving = if o.saving_usd_per_km >= 0.0 {
        format!("a saving of {} USD/km ({pct:.2} %)", n(o.saving_usd_per_km))
    } else {
        // the file's speeds lie outside the range searched and cost less (the library warns)
        format!(
            "{} USD/km more than the file's speeds outside the range searched ({:.2} %)",
            n(-o.saving_usd_per_km),
            -pct
        )
    };
    let pool = match &o.spares {
        Some(sp) => format!(
            "; order {} with {} initial spares per pack type{}",
            sp.best_policy,
            sp.best_spares,
            if (sp.best_policy, sp.best_spares) == (sp.policy, sp.spares) {
                " (as in the file)".to_string()
            } else {
                format!(" (file: {}, {})", sp.policy, sp.spares)
            }
        ),
        None => String::new(),
    };
    format!(
        "Lowest fleet cost per km: fly {}; {}{pool}.\nCost per km {} USD instead of {} USD: \
         {saving}, {} fleet simulations.\n",
        routes.join(", "),
        groups.join(", "),
        n(o.best_cost_per_km_usd),
        n(o.file_cost_per_km_usd),
        o.evaluations
    )
}

/// The answer of `fleet compare` in words: the plans' names, then cost per km, NPV, flights
/// lost and packs bought of A and B with B − A (and its change in percent).
pub fn compare_words(c: &Comparison, a_name: &str, b_name: &str) -> String {
    let mut s = format!("Plan A: {a_name}\nPlan B: {b_name}\n");
    for (label, metric, unit) in [
        ("Cost per km", "cost_per_km_usd", "USD"),
        ("NPV", "npv_usd", "USD"),
        ("Flights lost", "flights_lost", "flights"),
        ("Packs bought", "packs_bought", "packs"),
    ] {
        let Some(h) = c.headline.iter().find(|h| h.metric == metric) else {
            continue;
        };
        s.push_str(&match (h.a, h.b, h.difference) {
            (Some(x), Some(y), Some(d)) => format!(
                "{label}: A {} {unit}, B {} {unit}, B − A {}{}{}.\n",
                n(x),
                n(y),
                if d > 0.0 { "+" } else { "" },
                n(d),
                h.change_pct
                    .map(|p| format!(" {unit} ({p:+.2} %)"))
                    .unwrap_or_else(|| format!(" {unit}"))
            ),
            _ => format!("{label}: not defined for both plans.\n"),
        });
    }
    s
}

/// A charge-rate row's mark in the table: `refused`, `best`, `tie` (one of a tie of best
/// charges, not ranked) or empty.
pub fn charge_rate_mark(t: &ChargeRates, r: &crate::charge_rates::ChargeRateRow) -> &'static str {
    match t.best.iter().find(|b| b.route == r.route) {
        _ if r.refused.is_some() => "refused",
        Some(b) if b.c_rate == r.c_rate && b.cv_voltage_v == r.cv_voltage_v => {
            if b.tied_with.is_empty() {
                "best"
            } else {
                "tie"
            }
        }
        Some(b) if b.tied_with.contains(&[r.c_rate, r.cv_voltage_v]) => "tie",
        _ => "",
    }
}

/// The answer of `fleet optimize --charge-rate` in words: the best charge per route (or the
/// tie), and the fleet simulations it took.
pub fn charge_rates_words(t: &ChargeRates) -> String {
    let best: Vec<String> = t
        .best
        .iter()
        .map(|b| {
            let cost = match b.cost_per_km_usd {
                Some(c) => format!("{} USD/km", n(c)),
                None => format!("{} USD per flight", n(b.cost_per_flight_usd)),
            };
            if b.tied_with.is_empty() {
                format!(
                    "{} at {} C to {} V (file: {} C), {cost}",
                    b.route,
                    n(b.c_rate),
                    n(b.cv_voltage_v),
                    n(b.file_c_rate),
                )
            } else {
                format!(
                    "{}: a tie of {} charges at {cost} (not ranked; file: {} C)",
                    b.route,
                    b.tied_with.len() + 1,
                    n(b.file_c_rate),
                )
            }
        })
        .collect();
    format!(
        "Lowest fleet cost, per route (the other routes at the file's charge): {}; {} fleet \
         simulations.\n",
        if best.is_empty() {
            "none (every point refused)".to_string()
        } else {
            best.join("; ")
        },
        t.evaluations
    )
}

/// What the charge-rate table leaves out, one line each: every refused point with its reason,
/// and every column absent with why.
pub fn charge_rates_notes(t: &ChargeRates) -> String {
    let mut s = String::new();
    for r in t.rows.iter().filter(|r| r.refused.is_some()) {
        s.push_str(&format!(
            "refused: {} at {} C to {} V: {}\n",
            r.route,
            n(r.c_rate),
            n(r.cv_voltage_v),
            r.refused.as_deref().unwrap_or_default()
        ));
    }
    for (k, why) in &t.absent {
        s.push_str(&format!("{k} is absent: {why}.\n"));
    }
    s
}

/// The nominal rows of `fleet simulate --draws` (and `fleet update --draws`): the fleet's
/// banded metrics ([`crate::montecarlo::fleet_metrics`]; the counts as integers, as in the
/// summary), then one row per year (`replacements`, `flights_lost`, `cost_usd`), each named by
/// its `row`.
pub fn banded_rows(nominal: &FleetReport) -> Vec<Map<String, Value>> {
    let s = &nominal.summary;
    let mut fleet_row = Map::new();
    fleet_row.insert("row".into(), Value::from("fleet"));
    for m in crate::montecarlo::fleet_metrics(s) {
        let v = crate::montecarlo::fleet_metric(s, m).unwrap_or(f64::NAN);
        let v = match m {
            "packs_bought" | "replacements" | "flights_lost" => Value::from(v as u64),
            _ => Value::from(v),
        };
        fleet_row.insert(m.into(), v);
    }
    let mut rows = vec![fleet_row];
    for y in &nominal.per_year {
        let mut r = Map::new();
        r.insert("row".into(), Value::from(format!("year {}", y.year)));
        r.insert("replacements".into(), Value::from(y.replacements));
        r.insert("flights_lost".into(), Value::from(y.flights_lost));
        r.insert("cost_usd".into(), Value::from(y.cost_usd));
        rows.push(r);
    }
    rows
}

/// The answer of `fleet simulate --draws` in words: packs bought, flights lost and the cost
/// per km (per flight for a fleet that flies 0 km: the library's warning says so) over the
/// draws, P(no flight lost), and the nominal run beside them.
pub fn banded_words(nominal: &FleetReport, stats: &ea_sweep::montecarlo::McStats) -> String {
    use ea_sweep::words::banded;
    let s = &nominal.summary;
    let p = stats.probability("no_flight_lost").unwrap_or(0.0);
    let (metric, unit, nominal_cost) = match s.cost_per_km_usd {
        Some(x) => ("cost_per_km_usd", "USD/km", x),
        None => (
            "cost_per_flight_usd",
            "USD per flight",
            s.cost_per_flight_usd,
        ),
    };
    format!(
        "Over the draws the fleet buys {} packs, loses {} flights and costs {} {unit}; no \
         flight is lost on {:.1} % of draws.\n(Nominal run with the file's seed: {} packs, {} \
         flights lost, {} {unit}.)\n",
        banded(stats.bands("fleet", "packs_bought")),
        banded(stats.bands("fleet", "flights_lost")),
        banded(stats.bands("fleet", metric)),
        100.0 * p,
        s.packs_bought,
        s.flights_lost,
        n(nominal_cost)
    )
}

/// `{"fleet": …, "engine": …}`: the `inputs` of `fleet simulate --draws`.
///
/// # Errors
/// A value serde cannot write (a bug).
pub fn banded_inputs(spec: &FleetSpec) -> Result<Value, Error> {
    Ok(Value::Object(fleet_engine(spec)?))
}

/// Thousands separators for counts.
pub fn count(x: u64) -> String {
    let s = x.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_take_thousands_separators() {
        for (x, words) in [
            (0, "0"),
            (999, "999"),
            (1000, "1,000"),
            (1_234_567, "1,234,567"),
        ] {
            assert_eq!(count(x), words);
        }
    }

    #[test]
    fn a_simulation_s_document_has_its_sections_in_order() {
        let spec = FleetSpec::from_toml(crate::EXAMPLE_TOML, "fleet.toml").unwrap();
        let r = crate::simulate(&spec).unwrap();
        let d = simulate(&spec, &r).unwrap();
        assert_eq!(d.command, "fleet simulate");
        let keys: Vec<&str> = d.sections.iter().map(|(k, _)| *k).collect();
        assert_eq!(
            keys.join(" "),
            "summary cost_split per_year groups routes packs tails"
        );
        assert_eq!(d.inputs["engine"], spec.engine.name());
        assert!(d.inputs["uncertainty"].is_object());
        assert_eq!(d.sections[0].1["flights"], r.summary.flights);
        assert_eq!(d.none_allowed, NONE_ALLOWED);
    }

    #[test]
    fn spares_words_say_the_target() {
        let asked = SparesAsked {
            target: 0.99,
            service: None,
            draws: ea_sweep::montecarlo::Draws::new(10, 1),
        };
        assert_eq!(asked.words(), "P(no flight lost) >= 0.99");
        let asked = SparesAsked {
            service: Some((0.995, 0.9)),
            ..asked
        };
        assert_eq!(
            asked.words(),
            "at least 99.5 % of the scheduled flights flown on 90 % of draws"
        );
    }
}
