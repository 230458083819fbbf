//! Monte Carlo over whole fleets (issue 12): bands on packs bought, flights lost and cost per
//! km, and the smallest spares pool that keeps every flight with a given probability.
//!
//! Draw `k` of seed `s` is the fleet file with
//!
//! 1. its `[aircraft]`, `[battery]` and `[[fade]]` uncertainty tables sampled as
//!    [`ea_model::uncertain::ScenarioSampler::draw`]`(s, k)` does for a scenario, and
//! 2. its pack-to-pack variation (`alpha_spread`) drawn from the streams
//!    `DrawRng::new(s, StreamKey { draw: k, tail, pack })` ([`crate::sim::pack_normal`]), so
//!    each draw has its own packs; the sampler of step 1 takes the stream of `pack = 0`, which
//!    no pack uses (packs count from 1): one counter-based generator for every random number.
//!
//! ## Learned packs (`fleet update --draws`)
//!
//! A pack learned from checks ([`crate::update`]) has a posterior on its factor `f` relative to
//! the nominal law, and its prior already held the law's own uncertainty:
//! `sd = √(alpha_spread² + v)`, `v` the α entry of the `[[fade]]`'s `[fade.uncertainty] log_covariance`. A draw that
//! flew it at `f` on the drawn law (α drawn as `α₀ e^u`, `u ~ N(0, v)`) would count `v` twice:
//! `ln α = ln α₀ + u + ln f`, variance `v + var(ln f)`. So in draw `k` the learned pack's factor
//! is `f / (α_k / α₀)` and its α is `α₀ f`, the posterior's alone; every unchecked pack keeps
//! `α₀ e^u e^{alpha_spread z}`, the prior. Assumption, stated: a pack's checks teach that pack,
//! not the law (the other packs of a draw keep the law's draw); the law's other drawn parameters
//! (a knee's β) still vary with the draw.
//!
//! The file's own `[fleet] seed` is not used by the draws. Each draw is one
//! [`crate::simulate`]; the engine is [`ea_sweep::montecarlo::fold_draws`], so the statistics
//! are the same on any thread count and for any split of the draws.

use ea_model::uncertain::ScenarioSampler;
use ea_sweep::montecarlo::{Draws, Layout, McStats, Progress, bad_draw, fold_draws};

use crate::report::Summary;
use crate::{Error, FleetSpec};

/// Metrics of the `fleet` row of [`simulate_draws`]: all of them for a fleet that flies a
/// distance, all but `cost_per_km_usd` for one that flies 0 km ([`fleet_metrics`]; crate docs,
/// rule 6).
pub const FLEET_METRICS: [&str; 8] = [
    "packs_bought",
    "replacements",
    "flights_lost",
    "cost_per_km_usd",
    "cost_per_flight_usd",
    "cost_per_flight_hour_usd",
    "distance_km",
    "mean_pack_flights",
];

/// The metrics of the `fleet` row for a fleet whose nominal run is `nominal`: every one of
/// [`FLEET_METRICS`] that it reports (no cost per km for a fleet that flies 0 km).
pub fn fleet_metrics(nominal: &Summary) -> Vec<&'static str> {
    FLEET_METRICS
        .into_iter()
        .filter(|m| fleet_metric(nominal, m).is_some())
        .collect()
}

/// The value of metric `name` of [`FLEET_METRICS`] in `s` (`None` for an unknown name, or for
/// the cost per km of a fleet that flies 0 km, or the mean pack life of one whose packs do not
/// retire).
pub fn fleet_metric(s: &Summary, name: &str) -> Option<f64> {
    Some(match name {
        "packs_bought" => s.packs_bought as f64,
        "replacements" => s.replacements as f64,
        "flights_lost" => s.flights_lost as f64,
        "cost_per_km_usd" => s.cost_per_km_usd?,
        "cost_per_flight_usd" => s.cost_per_flight_usd,
        "cost_per_flight_hour_usd" => s.cost_per_flight_hour_usd,
        "distance_km" => s.distance_km,
        "mean_pack_flights" => s.mean_pack_flights?,
        _ => return None,
    })
}

/// The fleet of draw `k` (module docs): the sampled scenario tables. Its packs are keyed by
/// `(seed, k)` when it is flown ([`simulate_draw`]).
fn drawn(spec: &FleetSpec, sampler: &ScenarioSampler, seed: u64, k: u64) -> FleetSpec {
    let s = sampler.draw(seed, k);
    let mut f = spec.clone();
    f.aircraft.spec = s.aircraft;
    f.battery = s.battery;
    f.fade = s.fade;
    f
}

/// The plan of draw `k` of `seed` (of the drawn fleet `spec`, drawn from `nominal`): the
/// pack-to-pack variation keyed by `(seed, draw k, tail, pack)` instead of the file's `[fleet]
/// seed` and draw 0. With `first` (`fleet update --draws`) each learned pack draws its factor
/// from its posterior over the draw's α ratio (module docs, "Learned packs").
fn draw_plan(
    spec: &FleetSpec,
    nominal: &FleetSpec,
    seed: u64,
    k: u64,
    first: Option<&crate::update::Update>,
) -> Result<crate::spec::Plan, Error> {
    let mut plan = spec.plan(None)?;
    plan.keys = crate::sim::Keys { seed, draw: k };
    if let Some(u) = first {
        for g in &mut plan.groups {
            let ratio = match (spec.fade.get(g.fade_index), nominal.fade.get(g.fade_index)) {
                (Some(d), Some(n)) => d.alpha / n.alpha,
                _ => 1.0,
            };
            g.learned_scale = if ratio.is_finite() && ratio > 0.0 {
                ratio
            } else {
                1.0
            };
        }
        for ((g, f), o) in plan
            .groups
            .iter_mut()
            .zip(u.first_packs())
            .zip(u.learned_ordinals())
        {
            if f.iter()
                .any(|x| !matches!(x, crate::update::FirstPack::Plain))
            {
                g.first_pack = f.clone();
            }
            g.learned_ordinal = o.clone();
        }
    }
    Ok(plan)
}

/// [`crate::simulate`] of draw `k` of `seed` ([`draw_plan`]).
fn simulate_draw(
    spec: &FleetSpec,
    nominal: &FleetSpec,
    seed: u64,
    k: u64,
    first: Option<&crate::update::Update>,
) -> Result<crate::FleetReport, Error> {
    crate::sim::run(&draw_plan(spec, nominal, seed, k, first)?)
}

/// A failure of draw `k` as the draws' error: a drawn fleet outside the physical ranges is bad
/// input naming the draw; any other class keeps its own error.
fn to_sweep(k: u64, seed: u64, e: Error) -> ea_sweep::Error {
    match e {
        Error::Sweep(s) => s,
        e if e.kind() == ea_sweep::ErrorKind::BadInput => bad_draw(k, seed, e),
        e => ea_sweep::Error::Optimizer(e.to_string()),
    }
}

/// Bands of the fleet simulation over `draws`: row `fleet` ([`FLEET_METRICS`]), rows `year N`
/// (`replacements`, `flights_lost`, `cost_usd` of that year), and the event `no_flight_lost`.
///
/// # Errors
/// An invalid fleet or draw count, a drawn fleet outside the physical ranges (naming the
/// draw), or an interrupted run (`Error::Sweep(ea_sweep::Error::Interrupted)`).
pub fn simulate_draws(
    spec: &FleetSpec,
    draws: &Draws,
    progress: &dyn Progress,
) -> Result<McStats, Error> {
    draws_with_events(spec, draws, progress, None, None)
}

/// [`simulate_draws`] with each checked tail's first pack drawn from its posterior
/// ([`crate::update`]): the bands of `fleet update --draws`. Without checks (every first pack
/// [`crate::update::FirstPack::Plain`]) the statistics of [`simulate_draws`].
///
/// # Errors
/// As [`simulate_draws`].
pub fn simulate_draws_learned(
    spec: &FleetSpec,
    draws: &Draws,
    progress: &dyn Progress,
    update: &crate::update::Update,
) -> Result<McStats, Error> {
    draws_with_events(spec, draws, progress, None, Some(update))
}

/// [`simulate_draws`], with the event `service_at_least` (flights flown ≥ `service` × flights
/// scheduled) beside `no_flight_lost` when `service` is given.
fn draws_with_events(
    spec: &FleetSpec,
    draws: &Draws,
    progress: &dyn Progress,
    service: Option<f64>,
    first: Option<&crate::update::Update>,
) -> Result<McStats, Error> {
    // Refused up front when the draws imply too much work (crate::work).
    let w = crate::work_estimate(spec)?;
    crate::work::check(
        w,
        draws.count as f64 + 1.0,
        &format!("({} draws + the nominal run)", draws.count),
    )?;
    // The nominal fleet must be valid before any draw; it says which metrics the fleet has.
    let nominal = crate::simulate(spec)?;
    let metrics = fleet_metrics(&nominal.summary);
    let sampler = ScenarioSampler::new(&spec.scenario())?;
    let years = spec.fleet.years;
    let mut slots: Vec<(String, String)> = metrics
        .iter()
        .map(|m| ("fleet".to_string(), m.to_string()))
        .collect();
    for y in 1..=years {
        for m in ["replacements", "flights_lost", "cost_usd"] {
            slots.push((format!("year {y}"), m.to_string()));
        }
    }
    let mut parameters = sampler.parameters().to_vec();
    parameters.push("pack-to-pack variation (alpha_spread)".into());
    let layout = Layout {
        study: "fleet-simulate".into(),
        slots,
        events: std::iter::once("no_flight_lost")
            .chain(service.map(|_| "service_at_least"))
            .map(String::from)
            .collect(),
        parameters,
    };
    let seed = draws.seed;
    Ok(fold_draws(layout, draws, progress, |k, v, e| {
        let r = simulate_draw(&drawn(spec, &sampler, seed, k), spec, seed, k, first)
            .map_err(|x| to_sweep(k, seed, x))?;
        let s = &r.summary;
        let m = metrics.len();
        for (x, name) in v.iter_mut().zip(&metrics) {
            // a drawn fleet flies the nominal routes: a distance when the nominal one does
            *x = fleet_metric(s, name).unwrap_or(f64::NAN);
        }
        for (i, y) in r.per_year.iter().enumerate() {
            v[m + 3 * i..m + 3 + 3 * i].copy_from_slice(&[
                y.replacements as f64,
                y.flights_lost as f64,
                y.cost_usd,
            ]);
        }
        e[0] = s.flights_lost == 0;
        if let Some(target) = service {
            let scheduled = (s.flights + s.flights_lost) as f64;
            e[1] = s.flights as f64 >= target * scheduled;
        }
        Ok(())
    })?)
}

/// P(no flight lost) of `spec` over `draws` ([`crate::charge_rates`]), silently.
pub(crate) fn p_no_flight_lost(spec: &FleetSpec, draws: &Draws) -> Result<f64, Error> {
    let stats = draws_with_events(spec, draws, &ea_sweep::montecarlo::Silent, None, None)?;
    Ok(stats.probability("no_flight_lost").unwrap_or(0.0))
}

/// Largest initial spares count [`spares_for`] tries.
pub const MAX_SPARES: u32 = 100_000;

/// The answer of [`spares_for`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SparesAnswer {
    /// The smallest initial spares count (per pack type) with P(no flight lost) ≥ the target.
    pub spares: u32,
    /// P(no flight lost) with that many.
    pub probability: f64,
    /// P(no flight lost) with one fewer; `None` (no JSON key) at 0 spares: there is no count
    /// below 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub probability_one_fewer: Option<f64>,
    /// Monte Carlo runs made (each of the full draw count): 1 for P(no flight lost) without
    /// shelf fade (one run with an unlimited pool decides every count: [`spares_for`]), else
    /// one per count the search tried.
    pub evaluations: u32,
}

#[cfg(test)]
fn p_no_loss(
    spec: &FleetSpec,
    spares: u32,
    draws: &Draws,
    progress: &dyn Progress,
) -> Result<f64, Error> {
    p_event(spec, spares, draws, progress, None)
}

/// P(no flight lost), or with `service` P(flights flown ≥ service × scheduled), with `spares`
/// initial spares.
fn p_event(
    spec: &FleetSpec,
    spares: u32,
    draws: &Draws,
    progress: &dyn Progress,
    service: Option<f64>,
) -> Result<f64, Error> {
    let mut s = spec.clone();
    if let Some(sp) = s.spares.as_mut() {
        sp.initial = spares;
    }
    let stats = draws_with_events(&s, draws, progress, service, None)?;
    let event = if service.is_some() {
        "service_at_least"
    } else {
        "no_flight_lost"
    };
    Ok(stats.probability(event).unwrap_or(0.0))
}

/// The smallest `[spares] initial` with P(no flight lost) ≥ `target` over `draws` (the same
/// draws for every candidate: common random numbers).
///
/// Without shelf fade each draw is flown once, with a pool that never runs out
/// (`sim::spares_need`): until a retirement meets an empty shelf, the run with `S`
/// initial spares makes the same pool events as that one, and a grounded tail loses a
/// flight, so draw `k` loses no flight with `S` spares exactly when the unlimited run loses
/// none and `S ≥ N_k = max_j (D_j − A_j)`, the largest excess of the retirements so far over
/// the packs put on the shelf before the `j`-th (per pack type, the largest over the types).
/// Then `P(S) = #{k : N_k ≤ S} / draws` for every `S` at once, and the answer is the smallest
/// `S` with `P(S) ≥ target`: the same count and probabilities as the search below, in one
/// Monte Carlo run instead of about `2 log₂ S` (tested against it). With shelf fade a pack's
/// wait on the shelf ages it, so the runs differ before any shelf is empty: the search
/// flies every candidate, by doubling then bisection, which assumes more spares never lose
/// more flights (as does [`spares_for_service`]'s, whose criterion depends on how many
/// flights a grounding loses).
///
/// # Errors
/// No `[spares]` table (without one a pack is there the moment it is needed, so no flight is
/// ever lost), `target` outside `(0, 1]`, no count up to [`MAX_SPARES`] reaching it, or what
/// [`simulate_draws`] returns.
pub fn spares_for(
    spec: &FleetSpec,
    target: f64,
    draws: &Draws,
    progress: &dyn Progress,
) -> Result<SparesAnswer, Error> {
    if !(target.is_finite() && target > 0.0 && target <= 1.0) {
        return Err(Error::Invalid {
            field: "spares_for".into(),
            message: format!("{target}: expected a probability in (0, 1], e.g. 0.99"),
        });
    }
    smallest_spares(spec, target, draws, progress, None)
}

/// The smallest `[spares] initial` whose fleet flies at least `service` of its scheduled
/// flights (flights flown / (flown + lost)) on at least `confidence` of the draws (the same
/// draws for every candidate), found as [`spares_for`] finds its count; `probability` in the
/// answer is that fraction of draws.
///
/// # Errors
/// `service` outside `(0, 1]` or `confidence` outside `(0, 1]` (each naming its argument),
/// and as [`spares_for`].
pub fn spares_for_service(
    spec: &FleetSpec,
    service: f64,
    confidence: f64,
    draws: &Draws,
    progress: &dyn Progress,
) -> Result<SparesAnswer, Error> {
    for (field, v, what) in [
        (
            "service",
            service,
            "a fraction of scheduled flights flown in (0, 1], e.g. 0.995",
        ),
        (
            "confidence",
            confidence,
            "a probability in (0, 1], e.g. 0.9",
        ),
    ] {
        if !(v.is_finite() && v > 0.0 && v <= 1.0) {
            return Err(Error::Invalid {
                field: field.into(),
                message: format!("{}: expected {what}", ea_model::error::number(v)),
            });
        }
    }
    smallest_spares(spec, confidence, draws, progress, Some(service))
}

/// One procurement policy's answer in [`spares_by_policy`]: its smallest spares and what its
/// nominal fleet (the file's seed) costs with them.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PolicySpares {
    /// `on-retirement` or `forecast`.
    pub policy: &'static str,
    /// Its smallest initial spares per pack type reaching the target.
    pub spares: u32,
    /// The probability reached with them.
    pub probability: f64,
    /// Monte Carlo runs made for it.
    pub evaluations: u32,
    /// Its nominal fleet's cost per km with those spares, USD/km (`None`, no key: 0 km).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cost_per_km_usd: Option<f64>,
    /// ... per flight, USD.
    pub cost_per_flight_usd: f64,
    /// ... packs bought.
    pub packs_bought: u64,
}

/// What [`spares_by_policy`] returns.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PolicyChoice {
    /// The policy chosen: the one whose nominal fleet, with its own smallest spares, costs
    /// least per km (per flight for a fleet that flies 0 km); ties: fewer spares, then the
    /// order asked.
    pub policy: &'static str,
    /// Its answer.
    pub spares: SparesAnswer,
    /// Every policy asked, in the order asked.
    pub policies: Vec<PolicySpares>,
    /// A tie between policies (not a ranking), when there is one.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

/// For each of `policies`, the smallest `[spares] initial` reaching the target — P(no flight
/// lost) ≥ `target` ([`spares_for`]) or, with `service`, flights flown ≥ `service` of the
/// scheduled on at least `target` of the draws ([`spares_for_service`]) — on the same draws,
/// and the policy whose nominal fleet then costs least ([`PolicyChoice::policy`]). A policy
/// set on the file keeps its `margin_days` for `forecast` (0 for `on-retirement`, which has
/// none).
///
/// # Errors
/// No policy given, and as [`spares_for`] / [`spares_for_service`] for each policy.
pub fn spares_by_policy(
    spec: &FleetSpec,
    policies: &[crate::Policy],
    target: f64,
    service: Option<f64>,
    draws: &Draws,
    progress: &dyn Progress,
) -> Result<PolicyChoice, Error> {
    use crate::Policy;
    if policies.is_empty() {
        return Err(Error::Invalid {
            field: "policy".into(),
            message: "no policy given: expected on-retirement, forecast or both".into(),
        });
    }
    let mut rows = Vec::new();
    let mut answers = Vec::new();
    for &p in policies {
        if rows.iter().any(|r: &PolicySpares| r.policy == p.name()) {
            continue;
        }
        let mut s = spec.clone();
        if let Some(sp) = s.spares.as_mut() {
            sp.policy = p;
            if p == Policy::OnRetirement {
                sp.margin_days = 0;
            }
        }
        let a = match service {
            Some(f) => spares_for_service(&s, f, target, draws, progress)?,
            None => spares_for(&s, target, draws, progress)?,
        };
        if let Some(sp) = s.spares.as_mut() {
            sp.initial = a.spares;
        }
        let nominal = crate::simulate(&s)?.summary;
        rows.push(PolicySpares {
            policy: p.name(),
            spares: a.spares,
            probability: a.probability,
            evaluations: a.evaluations,
            cost_per_km_usd: nominal.cost_per_km_usd,
            cost_per_flight_usd: nominal.cost_per_flight_usd,
            packs_bought: nominal.packs_bought,
        });
        answers.push(a);
    }
    let cost = |r: &PolicySpares| r.cost_per_km_usd.unwrap_or(r.cost_per_flight_usd);
    let best = (0..rows.len())
        .min_by(|&a, &b| {
            cost(&rows[a])
                .total_cmp(&cost(&rows[b]))
                .then(rows[a].spares.cmp(&rows[b].spares))
                .then(a.cmp(&b))
        })
        .unwrap_or(0);
    let tied: Vec<&str> = rows
        .iter()
        .enumerate()
        .filter(|&(i, r)| i != best && cost(r) == cost(&rows[best]))
        .map(|(_, r)| r.policy)
        .collect();
    let warnings = if tied.is_empty() {
        Vec::new()
    } else {
        vec![crate::warnings::policies_tie(
            rows[best].policy,
            &tied,
            cost(&rows[best]),
        )]
    };
    Ok(PolicyChoice {
        policy: rows[best].policy,
        spares: answers.swap_remove(best),
        policies: rows,
        warnings,
    })
}

/// The search of [`spares_for`] (`service` `None`: P(no flight lost) ≥ `target`) and of
/// [`spares_for_service`].
fn smallest_spares(
    spec: &FleetSpec,
    target: f64,
    draws: &Draws,
    progress: &dyn Progress,
    service: Option<f64>,
) -> Result<SparesAnswer, Error> {
    if spec.spares.is_none() {
        return Err(Error::Invalid {
            field: "spares_for".into(),
            message: "the fleet file has no [spares] table: without one a new pack is there the \
                      moment it is needed and no flight is ever lost (add [spares] initial and \
                      lead_time_days)"
                .into(),
        });
    }
    // Refused up front when its first two evaluations alone imply too much work.
    let w = crate::work_estimate(spec)?;
    crate::work::check(
        w,
        2.0 * (draws.count as f64 + 1.0),
        &format!(
            "2 evaluations (the fewest a spares search makes) × ({} draws + the nominal run)",
            draws.count
        ),
    )?;
    if service.is_none()
        && spec
            .spares
            .as_ref()
            .is_some_and(|s| s.shelf_fade_per_year == 0.0)
    {
        return spares_replayed(spec, target, draws, progress);
    }
    searched_spares(spec, target, draws, progress, service)
}

/// [`spares_for`] by one run per draw with an unlimited pool (its docs): each draw's fewest
/// spares `N_k`, or `None` when it loses a flight anyway (the chargers' queue).
fn spares_replayed(
    spec: &FleetSpec,
    target: f64,
    draws: &Draws,
    progress: &dyn Progress,
) -> Result<SparesAnswer, Error> {
    use rayon::prelude::*;
    draws.validate()?;
    // The nominal fleet must be valid before any draw, as in every Monte Carlo run.
    let mut s0 = spec.clone();
    if let Some(sp) = s0.spares.as_mut() {
        sp.initial = 0;
    }
    crate::simulate(&s0)?;
    let sampler = ScenarioSampler::new(&spec.scenario())?;
    let seed = draws.seed;
    let needs: Vec<Option<u64>> = (draws.first..draws.first + draws.count)
        .into_par_iter()
        .map(|k| {
            if progress.cancelled() {
                return Err(Error::Sweep(ea_sweep::Error::Interrupted));
            }
            let plan = draw_plan(&drawn(&s0, &sampler, seed, k), &s0, seed, k, None)
                .map_err(|x| Error::Sweep(to_sweep(k, seed, x)))?;
            let n =
                crate::sim::spares_need(&plan).map_err(|x| Error::Sweep(to_sweep(k, seed, x)))?;
            progress.advance(1);
            Ok((n.flights_lost == 0).then_some(n.spares))
        })
        .collect::<Result<_, Error>>()?;
    let mut sorted: Vec<u64> = needs.into_iter().flatten().collect();
    sorted.sort_unstable();
    // P(S) as the Monte Carlo statistics give it: draws without a lost flight / draws.
    let p = |s: u64| sorted.partition_point(|&x| x <= s) as f64 / draws.count as f64;
    let p0 = p(0);
    if p0 >= target {
        return Ok(SparesAnswer {
            spares: 0,
            probability: p0,
            probability_one_fewer: None,
            evaluations: 1,
        });
    }
    // P steps up at the draws' counts only: the smallest of them that reaches the target.
    match sorted.iter().copied().find(|&s| p(s) >= target) {
        Some(s) if s <= u64::from(MAX_SPARES) => Ok(SparesAnswer {
            spares: s as u32,
            probability: p(s),
            probability_one_fewer: Some(p(s - 1)),
            evaluations: 1,
        }),
        _ => Err(too_few(None, p(u64::from(MAX_SPARES)), target)),
    }
}

/// No count up to [`MAX_SPARES`] reaches `target`: P stays at `p`.
fn too_few(service: Option<f64>, p: f64, target: f64) -> Error {
    Error::Invalid {
        field: "spares_for".into(),
        message: format!(
            "P({}) stays at {p} < {target} with {MAX_SPARES} spares: the lead time is too long \
             for the fleet (shorten lead_time_days)",
            match service {
                Some(s) => format!("flights flown >= {s} of scheduled"),
                None => "no flight lost".into(),
            }
        ),
    }
}

/// The search of [`smallest_spares`]: one Monte Carlo run per candidate count.
fn searched_spares(
    spec: &FleetSpec,
    target: f64,
    draws: &Draws,
    progress: &dyn Progress,
    service: Option<f64>,
) -> Result<SparesAnswer, Error> {
    let mut evaluations = 0;
    let mut eval = |n: u32| {
        evaluations += 1;
        p_event(spec, n, draws, progress, service)
    };
    let p0 = eval(0)?;
    if p0 >= target {
        return Ok(SparesAnswer {
            spares: 0,
            probability: p0,
            probability_one_fewer: None,
            evaluations,
        });
    }
    // Doubling: (lo, p_lo) fails, (hi, p_hi) reaches the target.
    let (mut lo, mut hi) = (0u32, 1u32);
    let mut p_hi = eval(hi)?;
    while p_hi < target {
        if hi >= MAX_SPARES {
            return Err(too_few(service, p_hi, target));
        }
        lo = hi;
        hi = (hi * 2).min(MAX_SPARES);
        p_hi = eval(hi)?;
    }
    let mut p_lo = if lo == 0 { p0 } else { eval(lo)? };
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        let p = eval(mid)?;
        if p >= target {
            hi = mid;
            p_hi = p;
        } else {
            lo = mid;
            p_lo = p;
        }
    }
    Ok(SparesAnswer {
        spares: hi,
        probability: p_hi,
        probability_one_fewer: Some(p_lo),
        evaluations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use ea_sweep::montecarlo::Silent;

    fn fleet() -> FleetSpec {
        FleetSpec::from_toml(crate::EXAMPLE_TOML, "example.toml").unwrap()
    }

    /// The example fleet with its `[spares]` table changed by `set`.
    fn fleet_with_spares(set: impl FnOnce(&mut crate::spec::SparesSpec)) -> FleetSpec {
        let mut f = fleet();
        set(f.spares.as_mut().unwrap());
        f
    }

    #[test]
    fn fleet_draws_do_not_depend_on_threads_or_chunks() {
        let spec = fleet();
        let d = Draws::new(24, 5);
        let on = |t: usize, d: Draws| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .unwrap()
                .install(|| simulate_draws(&spec, &d, &Silent).unwrap())
        };
        let one = on(1, d);
        assert_eq!(on(2, d), one);
        let mut a = on(2, Draws { count: 10, ..d });
        a.merge(&on(
            1,
            Draws {
                count: 14,
                first: 10,
                ..d
            },
        ))
        .unwrap();
        assert_eq!(a, one);
        let b = one.bands("fleet", "packs_bought").unwrap();
        assert!(b.p10 <= b.p50 && b.p50 <= b.p90, "{b:?}");
        assert!(one.bands("year 1", "replacements").is_some());
        // Different draws are different fleets: the cost per km varies.
        let c = one.bands("fleet", "cost_per_km_usd").unwrap();
        assert!(c.p90 > c.p10, "{c:?}");
    }

    #[test]
    fn spares_for_a_service_level_needs_no_more_than_for_no_loss() {
        let spec = fleet_with_spares(|s| s.lead_time_days = 150);
        let d = Draws::new(12, 4);
        let none_lost = spares_for(&spec, 0.9, &d, &Silent).unwrap();
        let service = spares_for_service(&spec, 0.995, 0.9, &d, &Silent).unwrap();
        // flying 99.5 % of the flights is a weaker demand than losing none
        assert!(
            service.spares <= none_lost.spares,
            "{service:?} vs {none_lost:?}"
        );
        assert!(service.probability >= 0.9);
        if let Some(p) = service.probability_one_fewer {
            assert!(p < 0.9);
            assert_eq!(
                p_event(&spec, service.spares - 1, &d, &Silent, Some(0.995)).unwrap(),
                p
            );
        }
        let e = spares_for_service(&spec, 1.5, 0.9, &d, &Silent).unwrap_err();
        assert!(e.to_string().contains("invalid service: 1.5"), "{e}");
        let e = spares_for_service(&spec, 0.99, 0.0, &d, &Silent).unwrap_err();
        assert!(e.to_string().contains("invalid confidence: 0"), "{e}");
    }

    /// The replay ([`spares_replayed`]) against the search ([`searched_spares`]) on `spec`:
    /// the same count and the same probabilities (or both refusing), and the probabilities
    /// recomputed with that many spares.
    fn replay_agrees(spec: &FleetSpec, target: f64, d: &Draws) {
        let fast = spares_replayed(spec, target, d, &Silent);
        let slow = searched_spares(spec, target, d, &Silent, None);
        match (&fast, &slow) {
            (Ok(a), Ok(b)) => {
                assert_eq!((a.spares, a.probability), (b.spares, b.probability));
                assert_eq!(a.probability_one_fewer, b.probability_one_fewer);
                assert_eq!(a.evaluations, 1);
                assert_eq!(
                    p_no_loss(spec, a.spares, d, &Silent).unwrap(),
                    a.probability
                );
            }
            (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string()),
            _ => panic!("replay {fast:?} vs search {slow:?}"),
        }
        // spares_for takes the replay without shelf fade
        assert_eq!(spares_for(spec, target, d, &Silent).ok(), fast.ok());
    }

    #[test]
    fn a_learned_packs_draws_count_the_laws_uncertainty_once() {
        use crate::update::{UpdateOptions, update};
        use ea_io::fleet_checks::{FleetCheck, FleetChecks, Measured};
        let mut spec = FleetSpec::from_toml(
            include_str!("../../../examples/fleet-air-taxi/fleet.toml"),
            "fleet.toml",
        )
        .unwrap();
        let (s, v) = (0.1_f64, 0.04_f64);
        for g in &mut spec.group {
            g.alpha_spread = s;
        }
        let plan = spec.plan(None).unwrap();
        let fi = plan.groups[0].fade_index;
        spec.uncertainty.set_covariance(
            &plan.fades[fi].name,
            ea_model::input::Covariance::Log(vec![vec![v]]),
        );
        // one precise check of city-1's first pack: a posterior far narrower than the law's √v
        let checks = FleetChecks {
            source: "k.csv".into(),
            checks: vec![FleetCheck {
                tail: "city-1".into(),
                pack: 1,
                flights: Some(300.0),
                date: None,
                measured: Measured::Soh(0.93),
                dcir_mohm: None,
                line: 2,
            }],
        };
        let o = UpdateOptions {
            noise_soh: 0.002,
            ..UpdateOptions::default()
        };
        let u = update(&spec, &checks, &o).unwrap();
        let row = &u.tails[0];
        assert_eq!(row.tail, "city-1");
        let post_w = (row.factor_p90 / row.factor_p10).ln();
        assert!(post_w < 0.3 * 2.0 * 1.2816 * v.sqrt(), "{row:?}");
        // the pack's α over the nominal law's in each draw: drawn law × the pack's factor
        let sampler = ScenarioSampler::new(&spec.scenario()).unwrap();
        let (mut learned, mut other) = (Vec::new(), Vec::new());
        for k in 0..600 {
            let d = drawn(&spec, &sampler, 11, k);
            let p = draw_plan(&d, &spec, 11, k, Some(&u)).unwrap();
            let g = &p.groups[0];
            let law = d.fade[fi].alpha / spec.fade[fi].alpha;
            learned.push((crate::sim::pack_factor(g, &p.keys, 0, 1) * law).ln());
            other.push((crate::sim::pack_factor(g, &p.keys, 1, 1) * law).ln());
        }
        let width = |x: &mut Vec<f64>| {
            x.sort_by(f64::total_cmp);
            let n = x.len() as f64;
            x[(0.9 * n) as usize] - x[(0.1 * n) as usize]
        };
        // the learned pack: the posterior's width (counting √v again would give ≈ 2·1.28·0.2)
        let lw = width(&mut learned);
        assert!(
            (lw / post_w - 1.0).abs() < 0.15,
            "learned pack's P10-P90 of ln α {lw} vs its posterior's {post_w}"
        );
        // an unchecked pack: the prior's, √(alpha_spread² + v)
        let want = 2.0 * 1.281_551_565_544_600_4 * (s * s + v).sqrt();
        let ow = width(&mut other);
        assert!(
            (ow / want - 1.0).abs() < 0.12,
            "unchecked pack's P10-P90 of ln α {ow} vs {want}"
        );
    }

    #[test]
    fn spares_replay_equals_the_search() {
        let air = FleetSpec::from_toml(
            include_str!("../../../examples/fleet-air-taxi/fleet.toml"),
            "fleet.toml",
        )
        .unwrap();
        let cases: Vec<(FleetSpec, f64, Draws)> = vec![
            (fleet(), 0.9, Draws::new(12, 4)),
            (
                fleet_with_spares(|s| s.lead_time_days = 150),
                0.75,
                Draws::new(16, 2),
            ),
            // forecast orders, and a yearly cap that holds orders back
            (
                fleet_with_spares(|s| {
                    s.lead_time_days = 90;
                    s.policy = crate::Policy::Forecast;
                    s.margin_days = 30;
                }),
                0.9,
                Draws::new(10, 7),
            ),
            (
                fleet_with_spares(|s| {
                    s.lead_time_days = 30;
                    s.max_orders_per_year = Some(3);
                }),
                0.8,
                Draws::new(10, 3),
            ),
            // no lead time: an order is on the shelf at once (only the cap grounds a tail)
            (
                fleet_with_spares(|s| {
                    s.lead_time_days = 0;
                    s.max_orders_per_year = Some(2);
                }),
                0.5,
                Draws::new(8, 5),
            ),
            (air.clone(), 0.99, Draws::new(8, 0)),
            (
                air,
                0.6,
                Draws {
                    count: 6,
                    first: 3,
                    seed: 11,
                },
            ),
        ];
        for (spec, target, d) in &cases {
            replay_agrees(spec, *target, d);
        }
    }

    #[test]
    fn spares_with_shelf_fade_are_searched() {
        let spec = fleet_with_spares(|s| s.shelf_fade_per_year = 0.01);
        let d = Draws::new(8, 2);
        let a = spares_for(&spec, 0.5, &d, &Silent).unwrap();
        assert_eq!(a, searched_spares(&spec, 0.5, &d, &Silent, None).unwrap());
        assert!(a.evaluations > 1, "{a:?}");
    }

    #[test]
    fn spares_for_finds_the_smallest_count() {
        let mut spec = fleet_with_spares(|s| s.lead_time_days = 120);
        let d = Draws::new(16, 2);
        let a = spares_for(&spec, 0.9, &d, &Silent).unwrap();
        assert!(a.spares > 0, "{a:?}");
        assert!(a.probability >= 0.9, "{a:?}");
        if let Some(p) = a.probability_one_fewer {
            assert!(p < 0.9, "{a:?}");
            // Recomputed directly: the same probabilities.
            assert_eq!(p_no_loss(&spec, a.spares - 1, &d, &Silent).unwrap(), p);
        }
        assert_eq!(
            p_no_loss(&spec, a.spares, &d, &Silent).unwrap(),
            a.probability
        );
        assert!(spares_for(&spec, 1.5, &d, &Silent).is_err());
        spec.spares = None;
        let e = spares_for(&spec, 0.99, &d, &Silent)
            .unwrap_err()
            .to_string();
        assert!(e.contains("no [spares] table"), "{e}");
    }
}
