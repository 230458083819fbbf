//! A fleet that learns (issue 21 §3, `eaplan fleet update`): the factor on the fade rate of each
//! tail's pack in service (its first, or a replacement), learned from its capacity checks, and a
//! replan of the fleet with it.
//!
//! ## The model of a check
//!
//! A tail of group `g` flies its schedule from the group's first day; its first pack with
//! factor `f = e^b` on every α is checked after `n` flights, at the end of the day of its
//! `n`-th flight, `d_p(n)` days in service. The engine flies a fixed leg at the stress
//! `k q/Q`, which rises as the capacity falls ([`ea_model::lifetime::packs`]): each flight
//! takes `s = Q/Q0` by `f c_k/s`, and the end of each day in service takes it by the calendar
//! loss `y_d = a (√d − √(d−1))`. So the flights are additive in `s²`, not in `s`:
//! `s_{k+1}² = s_k² − 2 f c_k + (f c_k/s_k)²`, and the model of a check is the trajectory
//! through the plan's own schedule,
//!
//! ```text
//! SOH(n) = S(h(n)) − (1/S(h(n))) Σ_{d ≤ d_p} y_d S(h(n_d)) + ε,   S(h) = √(1 − 2 f h),   ε ~ N(0, σ²)
//! ```
//!
//! `h(n) = Σ_{k ≤ n} c_k` the unit fade of the group's schedule (flown by
//! [`ea_model::lifetime::Life`] on the group's legs in slot order at factor [`H_FACTOR`], so
//! that it exists beyond the pack's end of life: `c_k = s_k (s_k − s_{k+1})/H`, exact for the
//! engine's step), `n_d` the pack's flights by the end of its day `d` in service, `a` the
//! battery's `calendar_per_sqrt_day`, `σ` the check noise (`UpdateOptions::noise_soh`, default
//! [`DEFAULT_NOISE_SOH`], SOH). A check in Ah is `SOH = capacity_ah / the group's rated
//! capacity`. The calendar term is first order in the calendar fade: linearising
//! `ds = −f dh/s − dY` about the flights-only trajectory `S`, a loss `y` at a point where the
//! capacity is `S_d` costs `y S_d/S(h(n))` at the check (a lower capacity raises the stress of
//! every later flight; the propagator of `dδ = f δ dh/S² − dY`); the sum over days is the
//! integral over `√t` (in which `a √t` is uniform) by 8-point Gauss–Legendre. Left out: the
//! flights' second-order term (relative `1/N` of the fade of `N` flights) and the calendar's
//! second order. Checks flown by the engine itself are reproduced within 2·10⁻⁴ SOH at SOH 0.8
//! (a calendar loss of 0.04) and learn their factor back within 0.2 % (tests): the model
//! `1 − f h − a √d_p` that this replaces, at the fresh pack's stress, learned a factor 2 as
//! 2.17.
//!
//! ## Dates
//!
//! With `[fleet] start_date` (the date of fleet day 1, [`crate::calendar`]) a check may give
//! its `date` instead of, or beside, its `flights`. A dated check is taken at the end of its
//! fleet day `d`: without flights it is placed at `n = F(d)`, the flights its tail's schedule
//! had flown by the end of that day (the same schedule as above: the group's slots per flying
//! day from its first day, `days_per_week`); with flights they must agree within that day's
//! flights, `F(d − 1) ≤ n ≤ F(d)`, and the flights are used. Its calendar age is
//! `d_p = d − (group's first day) + 1` (a date on a day without flights ages the pack without
//! flights). Today may be a date too (`UpdateOptions::today_date`), and the retirement band's
//! days are also given as dates ([`RetireDates`]). Without a start date a dated check or
//! today is refused, saying what to add.
//!
//! ## Replacement packs
//!
//! A check of pack `k ≥ 2` of a tail (`city-1#2`) counts from that pack's install, and the
//! install is the fleet's own plan's: the packs table of the plain run ([`crate::simulate`] of
//! the same fleet, what `fleet simulate` prints), row `<tail>#k`, gives its installation day
//! `D` and its SOH then (`installed_soh`, `s₀`: 1, or less after the shelf). The pack's first
//! flight is slot `j` of day `D`, `j` = the flights its tail's earlier packs flew in the plan
//! beyond the schedule's flights before day `D` (clamped to that day's flights: the old pack
//! retires before a flight, the new one flies the next); its `n`-th flight is the schedule's
//! `(F(D − 1) + j + n)`-th, its calendar age at the end of day `d` is `d − D + 1`, and
//! its checks follow the model above with `S(h) = √(s₀² − 2 f h)` and `h_j`, flown as `h` from
//! slot `j`, for `h`. A dated check is placed at the pack's flights by the
//! end of its day, `F(d) − F(D − 1) − j`. A tail learns its highest checked pack (the one it
//! flies); the checks of its earlier packs are checked as any other (ranges, dates, rising
//! capacity) and set aside, with a warning. In the replan and the band runs the learned pack
//! draws its factor from its posterior (or is fixed at its quantile) and the tail's earlier
//! packs fly as in the plan, so the learned pack is installed when the plan installs it (with
//! `[spares]`, unless a pool that runs short delays it). Its band's flights are that pack's
//! flights at retirement in the three runs, and its retirement day is the day of its flight
//! after the last on the plan's calendar (from `D`, not from the run's install, which a pool
//! drawn at other factors may delay): a pack already installed is not moved. The band runs of
//! a fleet with a learned replacement fly the whole horizon (the shortened runs assume first
//! packs). Refused: a pack the plan never installs, a check dated before its install, flights
//! beyond what it could have flown since its install by today. Assumption: a pack installed on
//! another day than the plan's is learned as if installed on the plan's day.
//!
//! ## Prior, posterior, replan
//!
//! The prior of `b` is `N(0, sd²)`, median 1, by the fleet's own model of a pack's α: the
//! group's `alpha_spread` (drawn per pack) and, when its `[[fade]]` carries a
//! `[fade.uncertainty] log_covariance` (drawn per Monte Carlo draw), that matrix's α entry `v`:
//! `sd = √(alpha_spread² + v)` (`prior_sd`). A block of `fade fit --pooled --format toml`
//! written as it comes (`v = σ² + se(μ)²`, the population spread of a new pack) with no
//! `alpha_spread`, or edited as its comment says for a fleet (`alpha_spread = σ`,
//! `v = se(μ)²`), gives the same prior, the population's; a fleet without the table keeps
//! `sd = alpha_spread`. The posterior is of the pack's whole factor on the nominal law (law and
//! pack together), so `fleet update --draws` flies a learned pack at its posterior's factor over
//! the draw's α ratio, counting `v` once ([`crate::montecarlo`], "Learned packs"). The
//! posterior is [`ea_fit::pooled::factor_posterior`] (the pooled fit's trapezoid grid, averaged
//! over the plain and a robust heavy-tailed prior, so that a check that contradicts the prior
//! widens the band). The replan re-flies the whole horizon by the rules of [`crate::simulate`]
//! with each checked tail's first pack drawing its factor from its posterior (the inverse of
//! its cumulative mass at the uniform `DrawRng::new(seed, (draw, tail, pack k)).open_uniform()`, `k` its ordinal)
//! and every other pack as before: at "today" each checked pack has flown its schedule and has
//! the capacity its posterior factor gives, and the years before today are a re-run of the
//! plan, not the record. A tail without checks is untouched, so `fleet update` without checks
//! is `fleet simulate` bit for bit (tested).
//!
//! A tail's retirement band: three more runs with every learned pack's (a tail without checks:
//! its first pack's) factor fixed at its posterior's (or, without checks, its prior's
//! `e^{sd·z_u}`) P10, P50 and P90; the pack's retirement day (and flights) at P90 of the factor
//! is the band's P10, and so on (retirement is monotone in the factor; a first pack flies before
//! any pool decision; a replacement's day is placed on the plan's calendar, above).
//!
//! ## Rotation (which packs to move onto lower-stress schedules)
//!
//! The rule, bounded and stated: a group's *stress* is its fade per calendar day at factor 1,
//! `s_g = h_g(k)·days_per_week/7` (`k` its flights per flying day, `h` as above: a fresh pack
//! on the group's own legs in slot order). For every ordered pair of groups of one pack type
//! with `s_high > s_low`, the checked first packs of the high group by decreasing median factor
//! are paired with the first packs of the low group by increasing median factor (an unchecked
//! pack has its prior's median, 1), as long as the high pack's factor is the larger; each
//! candidate scores `ln(f_high/f_low)·(s_high − s_low)`. The best
//! [`MAX_ROTATION_CANDIDATES`] candidates with no tail twice are evaluated: the replan with
//! every first pack at its median factor (the P50 band run, which then flies the whole
//! horizon: one run, not two), and the same with the two packs' factors swapped.
//! A swap is proposed (a row of [`RotationRow`]) when it lowers the fleet's battery cost —
//! packs bought + swaps + lost flights − the residual value at the end, by the fleet's
//! `[cost]` — by more than [`MIN_ROTATION_SAVING_USD`]. Assumptions: the swapped run flies
//! each pack on the other tail's schedule for the whole horizon, not from today (exact when
//! the checks are early in the packs' lives; a planner should read the saving as the size of
//! the effect, not a quote); the median factor stands for the expectation; one swap at a
//! time (the savings of two rows need not add). With one group or one route the table is
//! empty and [`Update::rotations_note`] says why; it always says what was found.
//!
//! ## Refused (exit 2, one line `file:line: column c: …`)
//!
//! A tail not in the fleet; a pack the fleet's plan never installs on that tail (`#k` beyond the
//! plan's packs of it); a replacement's check dated before its install; flights beyond what the tail could have flown by today (its
//! schedule from its group's first day to `today`, or to the end of the horizon without a
//! `today`); a date without `[fleet] start_date`, before its tail's group enters service,
//! after today (or the horizon), or whose given flights are not within its day's; a SOH above the tail's lowest earlier SOH (by flights) by more than
//! [`RISE_SIGMAS`] × the noise; a check the group's pack cannot have survived even at
//! [`H_FACTOR`] of the fade. `dcir_mohm` is carried and ignored (the fleet's resistance law is
//! not learned), with a warning.

use std::collections::HashMap;
use std::sync::Arc;

use ea_fit::pooled::{FactorPosterior, factor_posterior};
use ea_io::fleet_checks::{FleetCheck, FleetChecks, Measured};
use ea_io::input_err;
use ea_model::error::number;
use ea_model::fade::{Factored, FadeLaw};
use ea_model::lifetime::packs::flies;
use ea_model::lifetime::{Life, Step};
use ea_model::uncertainty::{DrawRng, StreamKey};
use ea_model::with_law;
use serde::Serialize;

use crate::calendar::Calendar;
use crate::report::FleetReport;
use crate::sim::Keys;
use crate::spec::{GroupPlan, Plan};
use crate::{Error, FleetSpec};

/// Default check noise, SOH (1 % of the rated capacity: the repeatability of a capacity check
/// of a pack in service).
pub const DEFAULT_NOISE_SOH: f64 = 0.01;
/// A SOH more than this many noise σ above a tail's lowest earlier SOH is refused.
pub const RISE_SIGMAS: f64 = 3.0;
/// The factor at which `h(n)` is flown (module docs).
pub const H_FACTOR: f64 = 0.05;
/// A tail whose checks leave its band at least this fraction of its prior's width (log P90/P10)
/// is warned of: its checks hardly move its prior.
pub const LITTLE_MOVED: f64 = 0.9;

/// How a tail's learned pack (its first, or its latest checked one) draws its factor in a run.
#[derive(Debug, Clone, Default)]
pub enum FirstPack {
    /// By the plain rule (`alpha_spread`, [`crate::sim::pack_normal`]).
    #[default]
    Plain,
    /// From its posterior, at the run's uniform of (seed, draw, tail, pack ordinal).
    Posterior(Arc<FactorPosterior>),
    /// This factor.
    Fixed(f64),
}

impl FirstPack {
    /// The factor of the learned pack `ordinal` of the tail keyed `tail` (its place in the
    /// whole fleet), or `None` for the plain rule.
    pub(crate) fn factor(&self, keys: &Keys, tail: u64, ordinal: u32) -> Option<f64> {
        match self {
            FirstPack::Plain => None,
            FirstPack::Fixed(f) => Some(*f),
            FirstPack::Posterior(p) => {
                let key = StreamKey {
                    draw: keys.draw,
                    tail: u32::try_from(tail).unwrap_or(u32::MAX),
                    pack: ordinal,
                };
                Some(p.quantile(DrawRng::new(keys.seed, key).open_uniform()))
            }
        }
    }
}

/// Options of [`update`].
#[derive(Debug, Clone, PartialEq)]
pub struct UpdateOptions {
    /// Check noise σ, SOH, in `(0, 0.2]`.
    pub noise_soh: f64,
    /// Today, a fleet day `1 …` the horizon; `None`: [`UpdateOptions::today_date`], or the day
    /// of the latest check (its date, or the day its tail flew the check's flights).
    pub today_day: Option<u32>,
    /// Today as a calendar date `YYYY-MM-DD` (needs `[fleet] start_date`; not with
    /// [`UpdateOptions::today_day`]).
    pub today_date: Option<String>,
}

impl Default for UpdateOptions {
    fn default() -> Self {
        Self {
            noise_soh: DEFAULT_NOISE_SOH,
            today_day: None,
            today_date: None,
        }
    }
}

/// The calendar dates of a tail's retirement band (with `[fleet] start_date`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RetireDates {
    /// The date of `retire_day_p10`; `None`: in service at the end of the horizon.
    pub retire_date_p10: Option<String>,
    /// The date of `retire_day_p50`.
    pub retire_date_p50: Option<String>,
    /// The date of `retire_day_p90`.
    pub retire_date_p90: Option<String>,
}

/// One tail: what its checks say and its learned pack's retirement band.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UpdateRow {
    /// `<group>-<n>`.
    pub tail: String,
    /// Its group.
    pub group: String,
    /// The pack the row learns and bands: `<tail>#<n>`, the tail's latest checked pack (its
    /// first, `#1`, without checks).
    pub pack: String,
    /// Its checks (of that pack).
    pub checks: u32,
    /// Flights of that pack at its latest check (by flights); `None` without checks.
    pub last_check_flights: Option<f64>,
    /// SOH of that check; `None` without checks.
    pub last_check_soh: Option<f64>,
    /// P10 of the pack's factor on the fade rate (its prior without checks).
    pub factor_p10: f64,
    /// Median factor.
    pub factor_p50: f64,
    /// P90 of the factor.
    pub factor_p90: f64,
    /// P10 of the pack's flights at retirement (or at the end of the horizon).
    pub retire_flights_p10: u64,
    /// Median.
    pub retire_flights_p50: u64,
    /// P90.
    pub retire_flights_p90: u64,
    /// P10 of the pack's retirement day; `None` (JSON `null`): in service at the end of the
    /// horizon (or, for a replacement, not installed in that run).
    pub retire_day_p10: Option<u32>,
    /// Median retirement day; `None`: beyond the horizon.
    pub retire_day_p50: Option<u32>,
    /// P90 of the retirement day; `None`: beyond the horizon.
    pub retire_day_p90: Option<u32>,
    /// The retirement days' calendar dates, when the fleet has a `[fleet] start_date` (the
    /// keys `retire_date_p10/p50/p90` after the day keys; absent without a start date).
    #[serde(flatten)]
    pub dates: Option<RetireDates>,
}

/// The answer of [`update`].
#[derive(Debug, Clone)]
pub struct Update {
    /// The replan (every figure of [`crate::simulate`]).
    pub report: FleetReport,
    /// One row per tail, in fleet order.
    pub tails: Vec<UpdateRow>,
    /// Today, fleet day.
    pub today_day: u32,
    /// Today's calendar date, with `[fleet] start_date`.
    pub today_date: Option<String>,
    /// Checks read.
    pub checks: usize,
    /// What the user should know of the checks (the replan's own are in `report.warnings`).
    pub warnings: Vec<String>,
    /// The rotations the rule proposes (module docs, "Rotation"), largest saving first.
    pub rotations: Vec<RotationRow>,
    /// What the rotation rule found, in words: why the table is empty, or how many of the
    /// candidates it evaluated save.
    pub rotations_note: String,
    first: Vec<Vec<FirstPack>>,
    ordinals: Vec<Vec<u32>>,
}

/// A group's schedule: flights flown by the end of each day, from its first day.
struct Schedule {
    start: u32,
    /// `by_day[d]`: flights flown by the end of fleet day `d` (index 0 unused).
    by_day: Vec<u64>,
}

impl Schedule {
    fn new(g: &GroupPlan, days: u32) -> Self {
        let per_day = g.slots.len() as u64;
        let mut by_day = vec![0; days as usize + 1];
        for d in 1..=days {
            let flown = d >= g.start_day && flies(g.days_per_week, d);
            by_day[d as usize] = by_day[d as usize - 1] + if flown { per_day } else { 0 };
        }
        Self {
            start: g.start_day,
            by_day,
        }
    }
    /// The fleet day of the `n`-th flight (`n ≥ 1`), if within the horizon.
    fn day_of(&self, n: u64) -> Option<u32> {
        let d = self.by_day.partition_point(|&x| x < n);
        (d < self.by_day.len()).then_some(d as u32)
    }
}

/// Where a checked pack's flights and days count from (module docs, "Replacement packs").
#[derive(Debug, Clone, Copy, PartialEq)]
struct Origin {
    /// The pack's ordinal on its tail.
    ordinal: u32,
    /// Its installation day (the group's first day for pack 1).
    day: u32,
    /// The tail's schedule's flights before the pack's first flight.
    base: u64,
    /// The slot of its first flight in its installation day.
    slot: usize,
    /// Its SOH when installed (1, or less after the shelf).
    soh0: f64,
}

impl Origin {
    fn first(g: &GroupPlan) -> Self {
        Self {
            ordinal: 1,
            day: g.start_day,
            base: 0,
            slot: 0,
            soh0: 1.0,
        }
    }
    /// The pack's flights by the end of fleet day `d` of its tail's schedule `s`.
    fn flown_by(&self, s: &Schedule, d: u32) -> u64 {
        s.by_day[d as usize].saturating_sub(self.base)
    }
    /// The fleet day of its `n`-th flight (`n ≥ 1`), if within the horizon.
    fn day_of(&self, s: &Schedule, n: u64) -> Option<u32> {
        s.day_of(self.base + n)
    }
    /// Days in service at the end of the day of its `n`-th flight (0 for `n = 0`).
    fn days_in_service(&self, s: &Schedule, n: u64) -> u32 {
        if n == 0 {
            0
        } else {
            self.day_of(s, n).map_or(0, |d| d + 1 - self.day)
        }
    }
}

/// The origin of pack `k ≥ 2` of tail `name` in the fleet's plan run `nominal` (module docs,
/// "Replacement packs"), or the refusal's message.
fn replacement_origin(
    nominal: &FleetReport,
    name: &str,
    k: u32,
    s: &Schedule,
) -> Result<Origin, String> {
    let mine: Vec<&crate::report::PackRow> =
        nominal.packs.iter().filter(|p| p.tail == name).collect();
    let want = format!("{name}#{k}");
    let Some(row) = mine.iter().find(|p| p.pack == want) else {
        return Err(format!(
            "\"{}\": the fleet's plan never installs pack #{k} on tail {name} (its packs in the \
             plan, `fleet simulate`'s packs table: #1 to #{}); expected a pack from #1 to #{}",
            ea_io::clip(&want),
            mine.len(),
            mine.len()
        ));
    };
    let prev: u64 = mine
        .iter()
        .filter(|p| {
            p.pack
                .rsplit('#')
                .next()
                .and_then(|o| o.parse::<u32>().ok())
                < Some(k)
        })
        .map(|p| p.flights)
        .sum();
    let d = row.installed_day;
    let (before, through) = (s.by_day[d as usize - 1], s.by_day[d as usize]);
    let slot = prev.saturating_sub(before).min(through - before);
    Ok(Origin {
        ordinal: k,
        day: d,
        base: before + slot,
        slot: slot as usize,
        soh0: row.installed_soh,
    })
}

/// Gauss–Legendre nodes and weights on `[−1, 1]`, 8 points (exact for polynomials of degree
/// 15): the calendar integral of a check's model (module docs).
const GAUSS_8: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_3, 0.101_228_536_290_376_3),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_5),
    (-0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_5),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_3),
];

/// One check of a learned pack, ready for its model (module docs, "The model of a check").
struct CheckPoint {
    /// `h(n)` at the check's flights.
    h: f64,
    /// The pack's SOH when installed, `s₀`.
    soh0: f64,
    /// The calendar integral's nodes: (weight, `h` at the node's day), the weights summing
    /// to `a √d_p`.
    calendar: [(f64, f64); 8],
    /// The checked SOH.
    soh: f64,
}

impl CheckPoint {
    /// The SOH the engine's trajectory at factor `f` gives at this check (module docs):
    /// `S(h) = √(s₀² − 2 f h)`, `SOH = S(h(n)) − (1/S(h(n))) Σ w_m S(h_m)`.
    fn model(&self, f: f64) -> f64 {
        let flown = |h: f64| (self.soh0 * self.soh0 - 2.0 * f * h).max(0.0).sqrt();
        let at = flown(self.h).max(1e-9);
        let lost: f64 = self.calendar.iter().map(|&(w, h)| w * flown(h)).sum();
        at - lost / at
    }
}

/// `h(n)`, `n = 0 … n_max` (module docs) of a pack whose first flight is the group's slot
/// `slot` of a day, or the flights the pack could fly at [`H_FACTOR`]: flown at [`H_FACTOR`],
/// each flight's `c_k = s_k (s_k − s_{k+1}) / H` (exact for the engine's step
/// `s ← s − H c/s`), summed.
fn nominal_loss(g: &GroupPlan, n_max: u64, slot: usize) -> Result<Vec<f64>, u64> {
    fn fly<L: FadeLaw>(g: &GroupPlan, law: &L, n_max: u64, slot: usize) -> Result<Vec<f64>, u64> {
        let mut life = Life::new(
            &g.battery,
            Factored {
                inner: law.cursor(),
                factor: H_FACTOR,
            },
        )
        .with_resistance(g.resistance);
        let mut h = Vec::with_capacity(n_max as usize + 1);
        h.push(0.0);
        let (mut sum, mut before) = (0.0, life.soh());
        for n in 1..=n_max {
            let leg = &g.legs[g.slots[(slot + n as usize - 1) % g.slots.len()]];
            if let Step::Stopped(_) = life.step(leg, u64::MAX) {
                return Err(n - 1);
            }
            let after = life.soh();
            sum += before * (before - after) / H_FACTOR;
            before = after;
            h.push(sum);
        }
        Ok(h)
    }
    with_law!(g.fade, |law| fly(g, &law, n_max, slot))
}

/// The `u`-quantile of the standard normal for `u` in {0.1, 0.5, 0.9}.
const Z: [f64; 3] = [-1.281_551_565_544_600_4, 0.0, 1.281_551_565_544_600_4];

/// Learns each checked tail's first pack from `checks` and replans the fleet (module docs).
/// Learns each checked tail's first pack from `checks` and replans the fleet (module docs).
///
/// # Errors
/// An invalid fleet, noise or today; a bad check (module docs), naming `file:line`; the work
/// of four simulations beyond [`crate::work::MAX_WORK`].
pub fn update(
    spec: &FleetSpec,
    checks: &FleetChecks,
    options: &UpdateOptions,
) -> Result<Update, Error> {
    let noise = options.noise_soh;
    check_noise(noise)?;
    let mut plan = spec.plan(None)?;
    crate::work::check(
        crate::work::of_plan(&plan),
        4.0,
        "(the replan and the three band runs)",
    )?;
    let calendar = Calendar::of(spec);
    let today_given = given_today(options, &plan, calendar.as_ref())?;
    let fleet = Fleet::new(spec, &plan, checks.source.as_str());
    let mut warnings = Vec::new();
    let (mut per_tail, origins) = read_checks(
        spec,
        &plan,
        &fleet,
        checks,
        calendar.as_ref(),
        today_given,
        &mut warnings,
    )?;
    let today = today_of_checks(
        &plan,
        &fleet,
        &per_tail,
        &origins,
        calendar.as_ref(),
        today_given,
    )?;
    check_no_rise(&fleet, &mut per_tail, &origins, noise)?;
    let (per_tail, learned_origin) = latest_packs(per_tail, &origins, &mut warnings);
    let prior_sds = group_prior_sds(spec, &plan, &mut warnings);
    let (first, bands) = learn(
        &plan,
        &fleet,
        &per_tail,
        &learned_origin,
        &prior_sds,
        noise,
        &mut warnings,
    )?;
    // the replan, then the three band runs
    let ordinals = ordinals_of(&plan, &learned_origin);
    for ((g, f), o) in plan.groups.iter_mut().zip(&first).zip(&ordinals) {
        if f.iter().any(|x| !matches!(x, FirstPack::Plain)) {
            g.first_pack = f.clone();
        }
        g.learned_ordinal = o.clone();
    }
    let report = crate::sim::run(&plan)?;
    let later = ordinals.iter().flatten().any(|&k| k > 1);
    let checked: Vec<bool> = per_tail.iter().map(|c| !c.is_empty()).collect();
    let names = &fleet.names;
    let candidates = rotation_candidates(&plan, names, &bands, &checked);
    // the P50 band run flies the whole horizon when it is also the rotations' baseline
    let (runs, p50) = band_runs(&plan, &bands, names, !later, candidates.is_ok())?;
    let (rotations, rotations_note) =
        propose_rotations(&plan, names, &bands, candidates, p50.as_ref())?;
    let tails = update_rows(
        &plan,
        &fleet,
        &per_tail,
        &learned_origin,
        &bands,
        &runs,
        calendar.as_ref(),
    );
    Ok(Update {
        report,
        tails,
        today_day: today,
        today_date: calendar.map(|c| c.date_of(today)),
        checks: checks.checks.len(),
        warnings,
        rotations,
        rotations_note,
        first,
        ordinals,
    })
}

/// Refuses a check noise outside `(0, 0.2]` SOH.
fn check_noise(noise: f64) -> Result<(), Error> {
    if !(noise > 0.0 && noise <= 0.2) {
        return Err(Error::Invalid {
            field: "noise_soh".into(),
            message: format!(
                "{}: expected a check noise in (0, 0.2] (SOH)",
                number(noise)
            ),
        });
    }
    Ok(())
}

/// Today as the options give it (a fleet day, or a date on `calendar`), checked; `None`: not given.
fn given_today(
    options: &UpdateOptions,
    plan: &Plan,
    calendar: Option<&Calendar>,
) -> Result<Option<u32>, Error> {
    if let Some(t) = options.today_day
        && !(1..=plan.days).contains(&t)
    {
        return Err(Error::Invalid {
            field: "today".into(),
            message: format!(
                "day {t}: expected a fleet day in 1 ..= {} (the horizon)",
                plan.days
            ),
        });
    }
    Ok(match (&options.today_date, options.today_day) {
        (None, d) => d,
        (Some(_), Some(_)) => {
            return Err(Error::Invalid {
                field: "today".into(),
                message: "give today as a fleet day or as a date, not both".into(),
            });
        }
        (Some(text), None) => Some(today_of_date(calendar, text, plan.days)?),
    })
}

/// The fleet's tails as [`update`]'s steps see them.
struct Fleet<'a> {
    /// Every tail's name, in fleet order.
    names: Vec<String>,
    /// Each tail's group index.
    tail_group: Vec<usize>,
    /// Each group's schedule.
    schedules: Vec<Schedule>,
    /// The checks' file, for the errors.
    src: &'a str,
}

impl<'a> Fleet<'a> {
    /// The tails, groups and schedules of `plan`, the checks read from `src`.
    fn new(spec: &FleetSpec, plan: &Plan, src: &'a str) -> Self {
        let tail_group: Vec<usize> = plan
            .groups
            .iter()
            .enumerate()
            .flat_map(|(gi, g)| std::iter::repeat_n(gi, g.tails as usize))
            .collect();
        let schedules: Vec<Schedule> = plan
            .groups
            .iter()
            .map(|g| Schedule::new(g, plan.days))
            .collect();
        Self {
            names: spec.tail_names(),
            tail_group,
            schedules,
            src,
        }
    }
    /// The group index of tail `t`.
    fn group_of(&self, t: usize) -> usize {
        self.tail_group[t]
    }
}

/// A tail's checks: (pack ordinal, (flights, soh, line, the check's fleet day when dated)).
type TailChecks = Vec<Vec<(u32, Check)>>;
/// The origin of each checked (tail, pack ordinal).
type Origins = HashMap<(usize, u32), Origin>;

/// Reads every check onto its tail and pack, with each checked pack's origin; warns of the
/// `dcir_mohm` carried but not used.
fn read_checks(
    spec: &FleetSpec,
    plan: &Plan,
    fleet: &Fleet<'_>,
    checks: &FleetChecks,
    calendar: Option<&Calendar>,
    today_given: Option<u32>,
    warnings: &mut Vec<String>,
) -> Result<(TailChecks, Origins), Error> {
    let names = &fleet.names;
    let src = fleet.src;
    let index: HashMap<&str, usize> = names
        .iter()
        .enumerate()
        .map(|(i, n)| (n.as_str(), i))
        .collect();
    let mut per_tail: TailChecks = vec![Vec::new(); names.len()];
    let mut dcir = 0;
    // the plan's run (`fleet simulate`): the replacements' calendar, when a check names one
    let mut nominal: Option<FleetReport> = None;
    let mut origins: Origins = HashMap::new();
    for c in &checks.checks {
        let col = if c.pack > 1 || names.is_empty() {
            "pack"
        } else {
            "tail"
        };
        let Some(&t) = index.get(c.tail.as_str()) else {
            let g: Vec<&str> = spec.group.iter().map(|g| g.name.as_str()).collect();
            return Err(input_err(
                src,
                Some(c.line),
                Some(col),
                format!(
                    "\"{}\" is not a tail of the fleet (expected <group>-<n>, groups {}, n from 1)",
                    ea_io::clip(&c.tail),
                    ea_io::clip(&g.join(", "))
                ),
            )
            .into());
        };
        let g = &plan.groups[fleet.group_of(t)];
        let origin = check_origin(plan, fleet, &mut origins, &mut nominal, t, c)?;
        let soh = match c.measured {
            Measured::Soh(s) => s,
            Measured::CapacityAh(q) => q / g.battery.capacity_ah(),
        };
        if c.dcir_mohm.is_some() {
            dcir += 1;
        }
        let (flights, day) = check_flights(plan, fleet, c, t, &origin, calendar, today_given)?;
        per_tail[t].push((origin.ordinal, (flights, soh, c.line, day)));
    }
    if dcir > 0 {
        warnings.push(format!(
            "{dcir} check(s) give dcir_mohm: carried but not used (fleet update learns the \
             capacity fade only, not the resistance law)"
        ));
    }
    Ok((per_tail, origins))
}

/// The origin of the pack check `c` names on tail `t`, remembered in `origins`; a replacement's
/// from the plan's run `nominal`, flown the first time one is named.
fn check_origin(
    plan: &Plan,
    fleet: &Fleet<'_>,
    origins: &mut Origins,
    nominal: &mut Option<FleetReport>,
    t: usize,
    c: &FleetCheck,
) -> Result<Origin, Error> {
    if let Some(o) = origins.get(&(t, c.pack)) {
        return Ok(*o);
    }
    let g = &plan.groups[fleet.group_of(t)];
    let s = &fleet.schedules[fleet.group_of(t)];
    let o = if c.pack <= 1 {
        Origin::first(g)
    } else {
        let n = match &*nominal {
            Some(n) => n,
            None => {
                crate::work::check(
                    crate::work::of_plan(plan),
                    5.0,
                    "(the plan's run for the replacements' calendar, the replan and \
                     the three band runs)",
                )?;
                &*nominal.insert(crate::sim::run(plan)?)
            }
        };
        replacement_origin(n, &fleet.names[t], c.pack, s)
            .map_err(|m| input_err(fleet.src, Some(c.line), Some("pack"), m))?
    };
    origins.insert((t, c.pack), o);
    Ok(o)
}

/// The flights of check `c` of tail `t`'s pack from `origin`, and its fleet day when dated
/// (its date's flights, checked against the schedule).
fn check_flights(
    plan: &Plan,
    fleet: &Fleet<'_>,
    c: &FleetCheck,
    t: usize,
    origin: &Origin,
    calendar: Option<&Calendar>,
    today_given: Option<u32>,
) -> Result<(f64, Option<u32>), Error> {
    let src = fleet.src;
    let g = &plan.groups[fleet.group_of(t)];
    let s = &fleet.schedules[fleet.group_of(t)];
    Ok(match c.date {
        None => (c.flights.unwrap_or(0.0), None),
        Some(z) => {
            let d = dated(DatedCheck {
                src,
                line: c.line,
                z,
                calendar,
                tail: &fleet.names[t],
                group: g,
                origin,
                today: today_given,
                days: plan.days,
            })?;
            let (lo, hi) = (origin.flown_by(s, d - 1), origin.flown_by(s, d));
            match c.flights {
                None => (hi as f64, Some(d)),
                Some(n) if (lo as f64..=hi as f64).contains(&n) => (n, Some(d)),
                Some(n) => {
                    return Err(input_err(
                        src,
                        Some(c.line),
                        Some("flights"),
                        format!(
                            "{} flights on {} (fleet day {d}): {}'s schedule had flown \
                             {lo} to {hi} flights that day; expected flights in [{lo}, {hi}], \
                             or leave flights or date empty",
                            number(n),
                            ea_io::date::format_date(z),
                            who(&fleet.names[t], origin)
                        ),
                    )
                    .into());
                }
            }
        }
    })
}

/// Today: the given day, or the day of the latest check; refuses a check of more flights than
/// its pack could have flown by then.
fn today_of_checks(
    plan: &Plan,
    fleet: &Fleet<'_>,
    per_tail: &TailChecks,
    origins: &Origins,
    calendar: Option<&Calendar>,
    today_given: Option<u32>,
) -> Result<u32, Error> {
    let mut today = today_given.unwrap_or(1);
    for (t, cs) in per_tail.iter().enumerate() {
        let gi = fleet.group_of(t);
        let s = &fleet.schedules[gi];
        for &(k, (n, _, line, day)) in cs {
            if let Some(d) = day {
                today = today.max(d);
                continue;
            }
            let o = origins[&(t, k)];
            let by = o.flown_by(s, today_given.unwrap_or(plan.days));
            if n > by as f64 {
                let from = if k <= 1 {
                    format!("its schedule from day {}", s.start)
                } else {
                    format!(
                        "from its installation on fleet day {} in the fleet's plan",
                        o.day
                    )
                };
                return Err(input_err(
                    fleet.src,
                    Some(line),
                    Some("flights"),
                    format!(
                        "{} flights: {} could have flown at most {by} flights by {} ({from}); \
                         expected flights in [0, {by}]",
                        number(n),
                        who(&fleet.names[t], &o),
                        today_given.map_or("the end of the horizon".to_string(), |d| format!(
                            "day {d}{}",
                            calendar.map_or(String::new(), |c| format!(" ({})", c.date_of(d)))
                        )),
                    ),
                )
                .into());
            }
            if today_given.is_none() && n >= 1.0 {
                today = today.max(o.day_of(s, n.ceil() as u64).unwrap_or(plan.days));
            }
        }
    }
    Ok(today)
}

/// Sorts each tail's checks by pack and flights, and refuses a pack's SOH that rises above its
/// earlier lowest by more than [`RISE_SIGMAS`] × the noise.
fn check_no_rise(
    fleet: &Fleet<'_>,
    per_tail: &mut TailChecks,
    origins: &Origins,
    noise: f64,
) -> Result<(), Error> {
    for cs in per_tail.iter_mut() {
        cs.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.0.total_cmp(&b.1.0)));
    }
    let mut lowest = f64::INFINITY;
    let mut prev: Option<(usize, u32)> = None;
    for (t, cs) in per_tail.iter().enumerate() {
        for &(k, (n, soh, line, _)) in cs {
            if prev != Some((t, k)) {
                lowest = f64::INFINITY;
                prev = Some((t, k));
            }
            if soh > lowest + RISE_SIGMAS * noise {
                return Err(input_err(
                    fleet.src,
                    Some(line),
                    None,
                    format!(
                        "{}: SOH {} at {} flights rises above the earlier {} by more than \
                         {RISE_SIGMAS} x the check noise of {} (SOH): capacity fade does not reverse",
                        who(&fleet.names[t], &origins[&(t, k)]),
                        number(soh),
                        number(n),
                        number(lowest),
                        number(noise)
                    ),
                )
                .into());
            }
            lowest = lowest.min(soh);
        }
    }
    Ok(())
}

/// Each tail's checks of its latest checked pack, and that pack's origin; warns of the checks
/// of earlier packs set aside.
fn latest_packs(
    per_tail: TailChecks,
    origins: &Origins,
    warnings: &mut Vec<String>,
) -> (Vec<Vec<Check>>, Vec<Option<Origin>>) {
    let mut stale = 0;
    let mut learned_origin: Vec<Option<Origin>> = vec![None; per_tail.len()];
    let per_tail: Vec<Vec<Check>> = per_tail
        .into_iter()
        .enumerate()
        .map(|(t, cs)| {
            let Some(k) = cs.iter().map(|c| c.0).max() else {
                return Vec::new();
            };
            learned_origin[t] = Some(origins[&(t, k)]);
            stale += cs.iter().filter(|c| c.0 < k).count();
            cs.into_iter().filter(|c| c.0 == k).map(|c| c.1).collect()
        })
        .collect();
    if stale > 0 {
        warnings.push(format!(
            "{stale} check(s) of packs a tail no longer flies (earlier than its latest checked \
             pack): checked, not learned (a tail learns the pack it flies; the fleet's plan sets \
             when the earlier packs retired)"
        ));
    }
    (per_tail, learned_origin)
}

/// Each group's prior sd of ln factor ([`prior_sd`]); says so of a group whose prior takes its
/// `[[fade]]`'s log_covariance.
fn group_prior_sds(spec: &FleetSpec, plan: &Plan, warnings: &mut Vec<String>) -> Vec<f64> {
    let prior_sds: Vec<f64> = plan
        .groups
        .iter()
        .map(|g| prior_sd(spec, plan, g))
        .collect();
    for (g, &sd) in plan.groups.iter().zip(&prior_sds) {
        if sd != g.alpha_spread {
            warnings.push(format!(
                "group {}: the prior of a pack's fade factor takes its [[fade]] {}'s [fade.uncertainty] log_covariance of alpha with alpha_spread = {}: sd = {} (of ln factor)",
                g.name,
                plan.fades[g.fade_index].name,
                number(g.alpha_spread),
                number(sd)
            ));
        }
    }
    prior_sds
}

/// Each group's learned packs and every tail's factor band (P10, P50, P90), [`learn`]'s answer.
type Learned = (Vec<Vec<FirstPack>>, Vec<[f64; 3]>);

/// The posterior of every checked tail's learned pack: each group's learned packs and every
/// tail's factor band (P10, P50, P90; its prior's without checks); warns of the tails whose
/// checks contradict, hardly move or pass beyond their prior's envelope.
fn learn(
    plan: &Plan,
    fleet: &Fleet<'_>,
    per_tail: &[Vec<Check>],
    learned_origin: &[Option<Origin>],
    prior_sds: &[f64],
    noise: f64,
    warnings: &mut Vec<String>,
) -> Result<Learned, Error> {
    let names = &fleet.names;
    let mut first: Vec<Vec<FirstPack>> = plan
        .groups
        .iter()
        .map(|g| vec![FirstPack::Plain; g.tails as usize])
        .collect();
    let mut bands: Vec<[f64; 3]> = Vec::with_capacity(names.len());
    let mut h_tables: HashMap<(usize, usize), Vec<f64>> = HashMap::new();
    let mut beyond_envelope = 0;
    let mut little = Vec::new();
    let mut contradict = Vec::new();
    let mut group_max = vec![0u64; plan.groups.len()];
    for (t, cs) in per_tail.iter().enumerate() {
        if let Some(c) = cs.last() {
            group_max[fleet.group_of(t)] = group_max[fleet.group_of(t)].max(c.0.ceil() as u64);
        }
    }
    for (t, cs) in per_tail.iter().enumerate() {
        let gi = fleet.group_of(t);
        let g = &plan.groups[gi];
        let sd = prior_sds[gi];
        if cs.is_empty() {
            bands.push(Z.map(|z| (sd * z).exp()));
            continue;
        }
        let origin = learned_origin[t].unwrap_or(Origin::first(g));
        let h = h_table(&mut h_tables, g, gi, group_max[gi], &origin, cs, fleet.src)?;
        let pts = check_points(g, &fleet.schedules[gi], &origin, h, cs);
        let sse = |b: f64| {
            let f = b.exp();
            pts.iter()
                .map(|c| (c.soh - c.model(f)).powi(2))
                .sum::<f64>()
        };
        let post = factor_posterior(&sse, sd, noise);
        let band = post.band();
        let prior_w = 2.0 * Z[2] * sd;
        if post.wide_weight > 0.5 {
            contradict.push(format!("{} (factor P50 {:.2})", names[t], band.p50));
        } else if sd > 0.0 && (band.p90 / band.p10).ln() >= LITTLE_MOVED * prior_w {
            little.push(names[t].clone());
        }
        if let Some(hi) = plan.last_data_flight(g)
            && cs.iter().any(|c| c.0 > hi)
        {
            beyond_envelope += 1;
        }
        bands.push([band.p10, band.p50, band.p90]);
        first[gi][t - g.first_tail] = FirstPack::Posterior(Arc::new(post));
    }
    learn_warnings(&contradict, &little, beyond_envelope, warnings);
    Ok((first, bands))
}

/// `h(n)` of group `gi`'s packs from `origin`'s slot up to `n_max` flights, flown once per
/// (group, slot) into `h_tables`; refuses a check beyond the flights a pack can fly.
fn h_table<'h>(
    h_tables: &'h mut HashMap<(usize, usize), Vec<f64>>,
    g: &GroupPlan,
    gi: usize,
    n_max: u64,
    origin: &Origin,
    cs: &[Check],
    src: &str,
) -> Result<&'h [f64], Error> {
    let key = (gi, origin.slot);
    let h = match h_tables.entry(key) {
        std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
        std::collections::hash_map::Entry::Vacant(e) => match nominal_loss(g, n_max, origin.slot) {
            Ok(h) => e.insert(h),
            Err(life) => {
                let &(n, _, line, _) = cs
                    .iter()
                    .find(|c| c.0 > life as f64)
                    .unwrap_or(&cs[cs.len() - 1]);
                return Err(input_err(
                    src,
                    Some(line),
                    Some("flights"),
                    format!(
                        "{} flights: a pack of group {} flies at most {life} flights even \
                             at {H_FACTOR} of its fade; expected flights in [0, {life}]",
                        number(n),
                        g.name
                    ),
                )
                .into());
            }
        },
    };
    Ok(h.as_slice())
}

/// The checks `cs` of a pack from `origin` on schedule `s`, ready for their model on `h(n)`.
fn check_points(
    g: &GroupPlan,
    s: &Schedule,
    origin: &Origin,
    h: &[f64],
    cs: &[Check],
) -> Vec<CheckPoint> {
    // a fractional flight count: the fade of the flights begun, interpolated
    let h_at = |n: f64| {
        let (k, fr) = (n.floor() as usize, n - n.floor());
        if fr > 0.0 && k + 1 < h.len() {
            h[k] + fr * (h[k + 1] - h[k])
        } else {
            h[k.min(h.len() - 1)]
        }
    };
    cs.iter()
        .map(|&(n, soh, _, day)| {
            let in_service = day.map_or_else(
                || origin.days_in_service(s, n.ceil() as u64),
                |d| d + 1 - origin.day,
            );
            let root = f64::from(in_service).sqrt();
            // the calendar's nodes: √t = root (1 + x)/2, the pack's fade by the end of its
            // day in service ⌈t⌉, never beyond the check's own flights
            let calendar = GAUSS_8.map(|(x, w)| {
                let t = (0.5 * root * (1.0 + x)).powi(2).ceil().max(1.0) as u32;
                let flown = origin.flown_by(s, origin.day + t.min(in_service) - 1) as f64;
                (0.5 * root * w * g.calendar, h_at(flown.min(n)))
            });
            CheckPoint {
                h: h_at(n),
                soh0: origin.soh0,
                calendar,
                soh,
            }
        })
        .collect()
}

/// The warnings of [`learn`]: the tails whose checks contradict their prior, hardly move it,
/// or pass beyond their `[[fade]]`'s envelope.
fn learn_warnings(
    contradict: &[String],
    little: &[String],
    beyond_envelope: usize,
    warnings: &mut Vec<String>,
) {
    if !contradict.is_empty() {
        warnings.push(format!(
            "{} tail(s) whose checks contradict the fleet's prior (alpha_spread and the [[fade]]'s log_covariance): {}; their \
             bands span the prior's compromise and the checks' own fit (widened, not trusted)",
            contradict.len(),
            list(contradict)
        ));
    }
    if !little.is_empty() {
        warnings.push(format!(
            "{} tail(s) with too few or too early checks to move their prior (band still \
             {:.0} % or more of the prior's width): {}",
            little.len(),
            100.0 * LITTLE_MOVED,
            list(little)
        ));
    }
    if beyond_envelope > 0 {
        warnings.push(format!(
            "{beyond_envelope} tail(s) checked beyond the flights their [[fade]] block was \
             fitted on (envelope.flights): their h(n) is the law's extrapolation"
        ));
    }
}

/// Each group's tails' learned pack ordinals (1 without checks).
fn ordinals_of(plan: &Plan, learned_origin: &[Option<Origin>]) -> Vec<Vec<u32>> {
    plan.groups
        .iter()
        .map(|g| {
            (0..g.tails as usize)
                .map(|i| learned_origin[g.first_tail + i].map_or(1, |o| o.ordinal))
                .collect()
        })
        .collect()
}

/// One row per tail: its checks, its learned pack's factor band and its retirement band from
/// the band runs `runs`.
fn update_rows(
    plan: &Plan,
    fleet: &Fleet<'_>,
    per_tail: &[Vec<Check>],
    learned_origin: &[Option<Origin>],
    bands: &[[f64; 3]],
    runs: &[Vec<FirstRetirement>; 3],
    calendar: Option<&Calendar>,
) -> Vec<UpdateRow> {
    fleet
        .names
        .iter()
        .enumerate()
        .map(|(t, name)| {
            let last = per_tail[t].last();
            // the factor's P90 retires first: the band's P10
            let k = learned_origin[t].map_or(1, |o| o.ordinal);
            // a replacement retires on the plan's calendar: its install day and its flights
            // (module docs, "Replacement packs")
            let s = &fleet.schedules[fleet.group_of(t)];
            let r = |q: usize| match learned_origin[t] {
                Some(o) if o.ordinal > 1 => {
                    let (day, n) = runs[2 - q][t];
                    (day.and_then(|_| o.day_of(s, n + 1)), n)
                }
                _ => runs[2 - q][t],
            };
            UpdateRow {
                tail: name.clone(),
                group: plan.groups[fleet.group_of(t)].name.clone(),
                pack: format!("{name}#{k}"),
                checks: per_tail[t].len() as u32,
                last_check_flights: last.map(|c| c.0),
                last_check_soh: last.map(|c| c.1),
                factor_p10: bands[t][0],
                factor_p50: bands[t][1],
                factor_p90: bands[t][2],
                retire_flights_p10: r(0).1,
                retire_flights_p50: r(1).1,
                retire_flights_p90: r(2).1,
                retire_day_p10: r(0).0,
                retire_day_p50: r(1).0,
                retire_day_p90: r(2).0,
                dates: calendar.map(|c| {
                    let date = |d: Option<u32>| d.map(|d| c.date_of(d));
                    RetireDates {
                        retire_date_p10: date(r(0).0),
                        retire_date_p50: date(r(1).0),
                        retire_date_p90: date(r(2).0),
                    }
                }),
            }
        })
        .collect()
}

/// At most this many candidate swaps are evaluated (each one replan of the whole horizon).
pub const MAX_ROTATION_CANDIDATES: usize = 4;
/// A swap is proposed only when it saves more than this, USD (below: rounding of the books).
pub const MIN_ROTATION_SAVING_USD: f64 = 1.0;

/// A proposed rotation (module docs, "Rotation"): the first packs of two tails of one pack type
/// trade places, the faster-fading one onto the lower-stress group.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RotationRow {
    /// The tail of the higher-stress group whose (faster-fading, checked) first pack moves off.
    pub tail_from: String,
    /// Its group.
    pub group_from: String,
    /// Median factor of that pack.
    pub factor_from: f64,
    /// The tail of the lower-stress group whose first pack it trades with.
    pub tail_to: String,
    /// Its group.
    pub group_to: String,
    /// Median factor of that tail's pack.
    pub factor_to: f64,
    /// The higher-stress group's fade per calendar day at factor 1, SOH per day.
    pub stress_from_per_day: f64,
    /// The lower-stress group's, SOH per day.
    pub stress_to_per_day: f64,
    /// The fleet's battery cost without the swap (packs bought + swaps + lost flights −
    /// residual value, by `[cost]`), every first pack at its median factor, USD.
    pub battery_cost_usd: f64,
    /// The same with the two packs' factors swapped, USD.
    pub battery_cost_rotated_usd: f64,
    /// `battery_cost_usd − battery_cost_rotated_usd`, USD (> [`MIN_ROTATION_SAVING_USD`]).
    pub saving_usd: f64,
}

/// The fleet's battery cost of a report (module docs, "Rotation"), USD.
/// The standard deviation of the prior of a group's pack's log factor (module docs):
/// `√(alpha_spread² + v)`, `v` the α entry of its `[[fade]]`'s `log_covariance` (0 without).
pub(crate) fn prior_sd(spec: &FleetSpec, plan: &Plan, g: &GroupPlan) -> f64 {
    let name = &plan.fades[g.fade_index].name;
    let key = format!(
        "{}.log_covariance",
        ea_model::input::uncertainty::fade_table(name)
    );
    let v = match spec.uncertainty.get(&key) {
        Some(ea_model::input::uncertainty::Entry::Covariance(
            ea_model::input::Covariance::Log(m),
        )) => m.first().and_then(|r| r.first()).copied().unwrap_or(0.0),
        _ => 0.0,
    };
    if v > 0.0 && v.is_finite() {
        (g.alpha_spread * g.alpha_spread + v).sqrt()
    } else {
        g.alpha_spread
    }
}

fn battery_cost(r: &FleetReport) -> f64 {
    let c = &r.cost_split;
    c.battery_usd + c.swaps_usd + c.lost_usd - c.residual_value_usd
}

/// A group's fade per calendar day at factor 1 (module docs, "Rotation"), SOH per day:
/// `h(k)·days_per_week/7`, `k` its flights per flying day; infinite when its pack cannot fly
/// one day even at [`H_FACTOR`].
fn stress_per_day(g: &GroupPlan) -> f64 {
    let k = g.slots.len() as u64;
    if k == 0 || g.days_per_week == 0 {
        return 0.0;
    }
    nominal_loss(g, k, 0).map_or(f64::INFINITY, |h| {
        h[k as usize] * f64::from(g.days_per_week) / 7.0
    })
}

/// A candidate swap: (score, high tail, low tail, high group, low group).
type Candidate = (f64, usize, usize, usize, usize);

/// The candidate swaps the rule evaluates (module docs, "Rotation"), with the groups' stresses,
/// or the sentence that says why there are none.
fn rotation_candidates(
    plan: &Plan,
    names: &[String],
    bands: &[[f64; 3]],
    checked: &[bool],
) -> Result<(Vec<Candidate>, Vec<f64>), String> {
    let routes: std::collections::BTreeSet<usize> = plan
        .groups
        .iter()
        .flat_map(|g| g.leg_routes.iter().copied())
        .collect();
    if plan.groups.len() < 2 {
        return Err(
            "no rotation: the fleet has one group, so there is no lower-stress group to rotate \
             a pack onto"
                .into(),
        );
    }
    if routes.len() < 2 {
        return Err(
            "no rotation: every group flies the one route, so there is no shorter route to \
             rotate a pack onto"
                .into(),
        );
    }
    let stress: Vec<f64> = plan.groups.iter().map(stress_per_day).collect();
    // candidates: (score, high tail, low tail, high group, low group)
    let mut cand: Vec<Candidate> = Vec::new();
    let mut pairs = 0;
    for (gh, h) in plan.groups.iter().enumerate() {
        for (gl, l) in plan.groups.iter().enumerate() {
            if h.pack_type != l.pack_type || !stress[gh].is_finite() || stress[gh] <= stress[gl] {
                continue;
            }
            pairs += 1;
            let tails = |g: &GroupPlan| g.first_tail..g.first_tail + g.tails as usize;
            let mut highs: Vec<usize> = tails(h).filter(|&t| checked[t]).collect();
            highs.sort_by(|&a, &b| bands[b][1].total_cmp(&bands[a][1]).then(a.cmp(&b)));
            let mut lows: Vec<usize> = tails(l).collect();
            lows.sort_by(|&a, &b| bands[a][1].total_cmp(&bands[b][1]).then(a.cmp(&b)));
            for (&a, &b) in highs.iter().zip(&lows).take(MAX_ROTATION_CANDIDATES) {
                let (fa, fb) = (bands[a][1], bands[b][1]);
                if fa <= fb {
                    break;
                }
                cand.push(((fa / fb).ln() * (stress[gh] - stress[gl]), a, b, gh, gl));
            }
        }
    }
    if pairs == 0 {
        return Err(
            "no rotation: no two groups of one pack type fly schedules of different stress".into(),
        );
    }
    if cand.is_empty() {
        return Err(
            "no rotation: no checked pack of a higher-stress group fades faster than a pack of a \
             lower-stress group of its pack type"
                .into(),
        );
    }
    cand.sort_by(|a, b| b.0.total_cmp(&a.0).then((a.1, a.2).cmp(&(b.1, b.2))));
    let mut used = vec![false; names.len()];
    let mut chosen = Vec::new();
    for c in cand {
        if chosen.len() == MAX_ROTATION_CANDIDATES {
            break;
        }
        if !used[c.1] && !used[c.2] {
            used[c.1] = true;
            used[c.2] = true;
            chosen.push(c);
        }
    }
    if crate::work::check(
        crate::work::of_plan(plan),
        (4 + chosen.len()) as f64,
        "(the replan, the three band runs and the rotation runs)",
    )
    .is_err()
    {
        return Err(format!(
            "no rotation evaluated: {} candidate swap(s) would take more work than a run may \
             (each is one replan of the whole fleet)",
            chosen.len()
        ));
    }
    Ok((chosen, stress))
}

/// The rotations the rule proposes among `candidates` ([`rotation_candidates`]), and the
/// sentence that says what was found (module docs). `base`: the replan with every learned pack
/// at its median factor over the whole horizon (the P50 band run), flown here when `None`.
fn propose_rotations(
    plan: &Plan,
    names: &[String],
    bands: &[[f64; 3]],
    candidates: Result<(Vec<Candidate>, Vec<f64>), String>,
    base: Option<&FleetReport>,
) -> Result<(Vec<RotationRow>, String), Error> {
    let (chosen, stress) = match candidates {
        Ok(c) => c,
        Err(note) => return Ok((vec![], note)),
    };
    let run = |swap: Option<(usize, usize)>| {
        let factor = |t: usize| match swap {
            Some((a, b)) if t == a => bands[b][1],
            Some((a, b)) if t == b => bands[a][1],
            _ => bands[t][1],
        };
        at_fixed_factors(plan, plan.days, factor).map(|r| battery_cost(&r))
    };
    let base = match base {
        Some(r) => battery_cost(r),
        None => run(None)?,
    };
    let mut rows = Vec::new();
    for &(_, a, b, gh, gl) in &chosen {
        let rotated = run(Some((a, b)))?;
        let saving = base - rotated;
        if saving > MIN_ROTATION_SAVING_USD {
            rows.push(RotationRow {
                tail_from: names[a].clone(),
                group_from: plan.groups[gh].name.clone(),
                factor_from: bands[a][1],
                tail_to: names[b].clone(),
                group_to: plan.groups[gl].name.clone(),
                factor_to: bands[b][1],
                stress_from_per_day: stress[gh],
                stress_to_per_day: stress[gl],
                battery_cost_usd: base,
                battery_cost_rotated_usd: rotated,
                saving_usd: saving,
            });
        }
    }
    rows.sort_by(|x, y| y.saving_usd.total_cmp(&x.saving_usd));
    let note = if rows.is_empty() {
        format!(
            "no rotation: {} candidate swap(s) evaluated, none lowers the fleet's battery cost",
            chosen.len()
        )
    } else {
        format!(
            "{} of {} candidate swap(s) evaluated lower the fleet's battery cost",
            rows.len(),
            chosen.len()
        )
    };
    Ok((rows, note))
}

/// A check as learned: flights, SOH, its line, its fleet day when dated.
type Check = (f64, f64, u64, Option<u32>);

/// A check's date and what it is checked against.
struct DatedCheck<'a> {
    src: &'a str,
    line: u64,
    /// Its day number ([`ea_io::date`]).
    z: i64,
    calendar: Option<&'a Calendar>,
    tail: &'a str,
    group: &'a GroupPlan,
    /// The checked pack's origin (its installation day, for a replacement).
    origin: &'a Origin,
    today: Option<u32>,
    days: u32,
}

/// The fleet day of a dated check, within its group's service and no later than today (or the
/// horizon), or the `file:line: column date: …` refusal.
fn dated(c: DatedCheck<'_>) -> Result<u32, Error> {
    let date = ea_io::date::format_date(c.z);
    let fail = |m: String| -> Result<u32, Error> {
        Err(input_err(c.src, Some(c.line), Some("date"), m).into())
    };
    let Some(cal) = c.calendar else {
        return fail(format!(
            "{date}: a date needs the fleet's start date: add start_date = \"YYYY-MM-DD\" (the \
             date of day 1 of the horizon) to the fleet file's [fleet] table, or give flights \
             (the flights the pack had flown at the check) instead"
        ));
    };
    let d = cal.day_of(c.z);
    let first = c.origin.day;
    if c.origin.ordinal > 1 && d < i64::from(first) {
        return fail(format!(
            "{date} is before pack {}#{} is installed (fleet day {first}, {}, in the fleet's \
             plan: `fleet simulate`'s packs table); expected a date from {} on",
            c.tail,
            c.origin.ordinal,
            cal.date_of(first),
            cal.date_of(first)
        ));
    }
    if d < i64::from(first) {
        return fail(format!(
            "{date} is before tail {} enters service (group {} flies from {}, fleet day \
             {first}); expected a date from {} on",
            c.tail,
            c.group.name,
            cal.date_of(first),
            cal.date_of(first)
        ));
    }
    let (last, what) = match c.today {
        Some(t) => (t, "today"),
        None => (c.days, "the end of the horizon"),
    };
    if d > i64::from(last) {
        return fail(format!(
            "{date} (fleet day {d}) is after {what} ({}, fleet day {last}); expected a date \
             from {} to {}",
            cal.date_of(last),
            cal.date_of(first),
            cal.date_of(last)
        ));
    }
    Ok(d as u32)
}

/// Today's fleet day from its date `text`.
fn today_of_date(calendar: Option<&Calendar>, text: &str, days: u32) -> Result<u32, Error> {
    let invalid = |message: String| Error::Invalid {
        field: "today".into(),
        message,
    };
    let Some(cal) = calendar else {
        return Err(invalid(format!(
            "\"{}\": a date needs the fleet's start date: add start_date = \"YYYY-MM-DD\" (the \
             date of day 1 of the horizon) to the fleet file's [fleet] table, or give today as a \
             fleet day",
            ea_io::clip(text)
        )));
    };
    let d = cal.parse_day(text).map_err(invalid)?;
    if !(1..=i64::from(days)).contains(&d) {
        return Err(invalid(format!(
            "{} is fleet day {d}: expected a date from {} to {} (the horizon)",
            text.trim(),
            cal.date_of(1),
            cal.date_of(days)
        )));
    }
    Ok(d as u32)
}

/// Each tail's first pack `(retired day, flights)` at the factors `bands[tail][q]`, `q` = P10,
/// P50, P90 of the factor. The P10 run (the slowest fade, the latest retirements) flies the
/// whole horizon; with `truncate` the other two fly only whole years up to its latest
/// first-pack retirement (a faster fade retires every first pack no later; the first pack
/// flies before any pool decision, so its retirement does not depend on the later days). With
/// `full_p50` the P50 run flies the whole horizon and its report is returned too (the rotations'
/// baseline, [`propose_rotations`]).
fn band_runs(
    plan: &Plan,
    bands: &[[f64; 3]],
    names: &[String],
    truncate: bool,
    full_p50: bool,
) -> Result<BandRuns, Error> {
    let report = |q: usize, days: u32| at_fixed_factors(plan, days, |t| bands[t][q]);
    let run = |q: usize, days: u32| Ok::<_, Error>(first_packs(&report(q, days)?, plan, names));
    let slow = run(0, plan.days)?;
    let latest = slow
        .iter()
        .map(|r| r.0)
        .try_fold(0, |m, d| d.map(|d| m.max(d)));
    let days = match latest {
        Some(d) if truncate && plan.groups.iter().all(|g| g.start_day <= d) => {
            (d.div_ceil(365) * 365).min(plan.days)
        }
        _ => plan.days,
    };
    let (mid, p50) = if full_p50 {
        let r = report(1, plan.days)?;
        (first_packs(&r, plan, names), Some(r))
    } else {
        (run(1, days)?, None)
    };
    Ok(([slow, mid, run(2, days)?], p50))
}

/// Each band run's learned-pack retirements (P10, P50, P90 of the factor), and the P50 run's
/// report when it flew the whole horizon.
type BandRuns = ([Vec<FirstRetirement>; 3], Option<FleetReport>);

/// The fleet of `plan` flown for `days` with every tail's first pack at the fixed factor
/// `factor(tail)` (tails in fleet order): the band runs' and the rotation runs' replan.
fn at_fixed_factors(
    plan: &Plan,
    days: u32,
    factor: impl Fn(usize) -> f64,
) -> Result<FleetReport, Error> {
    let mut p: Plan = plan.clone();
    p.days = days;
    for g in &mut p.groups {
        g.first_pack = (0..g.tails as usize)
            .map(|i| FirstPack::Fixed(factor(g.first_tail + i)))
            .collect();
    }
    crate::sim::run(&p)
}

/// A first pack's `(retired day, flights)`: no day when it is in service at the end.
type FirstRetirement = (Option<u32>, u64);

/// Each tail's learned pack (`<tail>#<ordinal>`, [`GroupPlan::learned_ordinal`], 1 without)
/// `(retired day, flights)` in fleet order.
fn first_packs(r: &FleetReport, plan: &Plan, names: &[String]) -> Vec<FirstRetirement> {
    let mut out = vec![(None, 0); names.len()];
    let index: HashMap<&str, usize> = names
        .iter()
        .enumerate()
        .map(|(i, n)| (n.as_str(), i))
        .collect();
    let mut want = vec![1u32; names.len()];
    for g in &plan.groups {
        for (i, &k) in g.learned_ordinal.iter().enumerate() {
            want[g.first_tail + i] = k;
        }
    }
    for p in &r.packs {
        if let Some(&t) = index.get(p.tail.as_str())
            && p.pack
                .rsplit('#')
                .next()
                .and_then(|o| o.parse::<u32>().ok())
                == Some(want[t])
        {
            out[t] = (p.retired_day, p.flights);
        }
    }
    out
}

/// `tail <name>` for a first pack, `pack <name>#<k>` for a replacement (in messages).
fn who(name: &str, o: &Origin) -> String {
    if o.ordinal <= 1 {
        format!("tail {name}")
    } else {
        format!("pack {name}#{}", o.ordinal)
    }
}

/// At most 10 names, then how many more.
fn list(v: &[String]) -> String {
    if v.len() <= 10 {
        v.join(", ")
    } else {
        format!("{} and {} more", v[..10].join(", "), v.len() - 10)
    }
}

impl Update {
    /// The first packs' draws of this update, per group and local tail (for
    /// [`crate::montecarlo::simulate_draws_learned`]).
    pub fn first_packs(&self) -> &[Vec<FirstPack>] {
        &self.first
    }

    /// The ordinal of each tail's learned pack, per group and local tail (1: its first pack).
    pub fn learned_ordinals(&self) -> &[Vec<u32>] {
        &self.ordinals
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_schedule_counts_flying_days_from_its_groups_first_day() {
        let text = crate::EXAMPLE_TOML;
        let spec = FleetSpec::from_toml(text, "example").unwrap();
        let plan = spec.plan(None).unwrap();
        let g = &plan.groups[0];
        let s = Schedule::new(g, plan.days);
        let per_day = g.slots.len() as u64;
        // the first flying day's flights are on the group's first day, in service 1 day
        assert_eq!(s.day_of(1), Some(g.start_day));
        let o = Origin::first(g);
        assert_eq!(o.days_in_service(&s, per_day), 1);
        assert_eq!(o.days_in_service(&s, 0), 0);
        // by the end of the horizon: every flying day's flights
        let flying = (g.start_day..=plan.days)
            .filter(|&d| flies(g.days_per_week, d))
            .count() as u64;
        assert_eq!(s.by_day[plan.days as usize], flying * per_day);
        assert_eq!(s.day_of(flying * per_day + 1), None);
    }

    /// The SOH of a pack of group `g` at factor `f` flown by the engine ([`Life`], as the
    /// fleet's runs fly it: the group's slots on each flying day from its first day, calendar
    /// fade at the end of each day in service), at the end of every flying day `d ≤ days`:
    /// `(d, flights by then, SOH)`, until the pack stops.
    fn flown_by_the_engine(g: &GroupPlan, f: f64, days: u32) -> Vec<(u32, u64, f64)> {
        fn fly<L: FadeLaw>(g: &GroupPlan, law: &L, f: f64, days: u32) -> Vec<(u32, u64, f64)> {
            let mut life = Life::new(
                &g.battery,
                Factored {
                    inner: law.cursor(),
                    factor: f,
                },
            )
            .with_resistance(g.resistance);
            let sq = ea_model::lifetime::packs::calendar_steps(days);
            let (mut n, mut out) = (0u64, Vec::new());
            for d in g.start_day..=days {
                let flying = flies(g.days_per_week, d);
                if flying {
                    for &slot in &g.slots {
                        if let Step::Stopped(_) = life.step(&g.legs[slot], u64::MAX) {
                            return out;
                        }
                        n += 1;
                    }
                }
                life.lose_fraction(g.calendar * sq[(d + 1 - g.start_day) as usize]);
                if flying {
                    out.push((d, n, life.soh()));
                }
            }
            out
        }
        with_law!(g.fade, |law| fly(g, &law, f, days))
    }

    #[test]
    fn checks_flown_by_the_engine_at_a_known_factor_learn_it_back() {
        // a wide prior (alpha_spread 1), so that the factor is the checks'
        let text = crate::EXAMPLE_TOML.replace("alpha_spread = 0.1", "alpha_spread = 1.0");
        let spec = FleetSpec::from_toml(&text, "example").unwrap();
        let plan = spec.plan(None).unwrap();
        let names = spec.tail_names();
        for truth in [2.0, 0.7] {
            for g in &plan.groups {
                // ten noise-free checks evenly over the flying days to SOH 0.8
                let flown: Vec<_> = flown_by_the_engine(g, truth, plan.days)
                    .into_iter()
                    .take_while(|c| c.2 >= 0.8)
                    .collect();
                assert!(flown.len() >= 20, "{}: {} days", g.name, flown.len());
                let tail = &names[g.first_tail];
                let rows: Vec<(&str, f64, f64)> = (1..=10)
                    .map(|k| {
                        let (_, n, soh) = flown[k * (flown.len() - 1) / 10];
                        (tail.as_str(), n as f64, soh)
                    })
                    .collect();
                let u = update(&spec, &soh_checks(&rows), &UpdateOptions::default()).unwrap();
                let row = u.tails.iter().find(|r| &r.tail == tail).unwrap();
                // the posterior's standard error of ln f, from its P10–P90
                let se = (row.factor_p90 / row.factor_p10).ln() / (2.0 * Z[2]);
                let off = (row.factor_p50 / truth).ln();
                eprintln!(
                    "group {}: factor {truth} learned as {:.4} (ln off {off:+.4}, se {se:.4})",
                    g.name, row.factor_p50
                );
                assert!(
                    off.abs() < se,
                    "group {}: factor {truth} learned as {:.4} (P10 {:.4}, P90 {:.4}): ln off by {off:.4}, se {se:.4}",
                    g.name,
                    row.factor_p50,
                    row.factor_p10,
                    row.factor_p90
                );
            }
        }
    }

    #[test]
    fn the_nominal_loss_grows_with_the_flights() {
        let spec = FleetSpec::from_toml(crate::EXAMPLE_TOML, "example").unwrap();
        let plan = spec.plan(None).unwrap();
        let h = nominal_loss(&plan.groups[0], 500, 0).unwrap();
        assert_eq!(h.len(), 501);
        assert_eq!(h[0], 0.0);
        assert!(h.windows(2).all(|w| w[1] > w[0]), "h(n) increases");
    }

    #[test]
    fn no_checks_is_the_simulation_and_a_tails_checks_move_only_that_tail() {
        let spec = FleetSpec::from_toml(crate::EXAMPLE_TOML, "example").unwrap();
        let none = FleetChecks {
            source: "k.csv".into(),
            checks: vec![],
        };
        let u = update(&spec, &none, &UpdateOptions::default()).unwrap();
        assert_eq!(u.report, crate::simulate(&spec).unwrap());
        let name = spec.tail_names()[0].clone();
        let check = |soh: f64| ea_io::fleet_checks::FleetCheck {
            tail: name.clone(),
            pack: 1,
            flights: Some(200.0),
            date: None,
            measured: Measured::Soh(soh),
            dcir_mohm: None,
            line: 2,
        };
        let fast = FleetChecks {
            source: "k.csv".into(),
            checks: vec![check(0.9)],
        };
        let v = update(&spec, &fast, &UpdateOptions::default()).unwrap();
        assert!(v.tails[0].factor_p50 > u.tails[0].factor_p50);
        assert!(v.tails[0].retire_flights_p50 < u.tails[0].retire_flights_p50);
        // The other tails keep their bands; their retirements within the jumps' ±1 flight
        // (a chunk of packs jumps together, so one tail's new factor can move which days its
        // chunk jumps, and the others' rounding with it).
        for (a, b) in v.tails[1..].iter().zip(&u.tails[1..]) {
            let near = |x: u64, y: u64| x.abs_diff(y) <= 1;
            let near_day = |x: Option<u32>, y: Option<u32>| match (x, y) {
                (Some(x), Some(y)) => x.abs_diff(y) <= 1,
                (x, y) => x == y,
            };
            assert!(
                near(a.retire_flights_p10, b.retire_flights_p10)
                    && near(a.retire_flights_p50, b.retire_flights_p50)
                    && near(a.retire_flights_p90, b.retire_flights_p90)
                    && near_day(a.retire_day_p10, b.retire_day_p10)
                    && near_day(a.retire_day_p50, b.retire_day_p50)
                    && near_day(a.retire_day_p90, b.retire_day_p90),
                "the other tails keep their bands: {a:?} vs {b:?}"
            );
            let same = UpdateRow {
                retire_flights_p10: b.retire_flights_p10,
                retire_flights_p50: b.retire_flights_p50,
                retire_flights_p90: b.retire_flights_p90,
                retire_day_p10: b.retire_day_p10,
                retire_day_p50: b.retire_day_p50,
                retire_day_p90: b.retire_day_p90,
                ..a.clone()
            };
            assert_eq!(&same, b, "the other tails keep their bands");
        }
    }

    #[test]
    fn a_dated_check_is_placed_at_its_days_flights_and_the_band_gets_dates() {
        let text =
            crate::EXAMPLE_TOML.replacen("[fleet]\n", "[fleet]\nstart_date = \"2027-03-01\"\n", 1);
        let spec = FleetSpec::from_toml(&text, "example").unwrap();
        let plan = spec.plan(None).unwrap();
        let g = &plan.groups[0];
        let s = Schedule::new(g, plan.days);
        let cal = Calendar::of(&spec).unwrap();
        let name = spec.tail_names()[0].clone();
        // a flying day some 200 flights in: the date alone gives that day's flights
        let d = s.day_of(200).unwrap();
        let z = ea_io::date::parse_date(&cal.date_of(d)).unwrap();
        let check = |flights: Option<f64>, date: Option<i64>| FleetChecks {
            source: "k.csv".into(),
            checks: vec![ea_io::fleet_checks::FleetCheck {
                tail: name.clone(),
                pack: 1,
                flights,
                date,
                measured: Measured::Soh(0.93),
                dcir_mohm: None,
                line: 2,
            }],
        };
        let o = UpdateOptions::default();
        let by_date = update(&spec, &check(None, Some(z)), &o).unwrap();
        let by_flights =
            update(&spec, &check(Some(s.by_day[d as usize] as f64), None), &o).unwrap();
        let row = &by_date.tails[0];
        assert_eq!(row.last_check_flights, Some(s.by_day[d as usize] as f64));
        assert_eq!(
            by_date.tails, by_flights.tails,
            "a flying day's date = its flights"
        );
        assert_eq!(by_date.today_day, d);
        assert_eq!(by_date.today_date.as_deref(), Some(cal.date_of(d).as_str()));
        // the band's days as dates
        let dates = row.dates.as_ref().unwrap();
        assert_eq!(
            dates.retire_date_p50,
            row.retire_day_p50.map(|d| cal.date_of(d))
        );
        // both given: within the day's flights, else refused naming the line and the column
        let lo = s.by_day[d as usize - 1] as f64;
        assert!(update(&spec, &check(Some(lo), Some(z)), &o).is_ok());
        let e = update(&spec, &check(Some(lo - 1.0), Some(z)), &o)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("k.csv:2: column flights:") && e.contains("that day"),
            "{e}"
        );
        // today as a date is that fleet day
        let t = UpdateOptions {
            today_date: Some(cal.date_of(d + 30)),
            ..UpdateOptions::default()
        };
        assert_eq!(
            update(&spec, &check(None, Some(z)), &t).unwrap().today_day,
            d + 30
        );
        // a date after today
        let t = UpdateOptions {
            today_day: Some(d - 1),
            ..UpdateOptions::default()
        };
        let e = update(&spec, &check(None, Some(z)), &t)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("column date:") && e.contains("is after today"),
            "{e}"
        );
        // without a start date: no dates in the rows, and a dated check is refused
        let plain = FleetSpec::from_toml(crate::EXAMPLE_TOML, "example").unwrap();
        let e = update(&plain, &check(None, Some(z)), &o)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("k.csv:2: column date:") && e.contains("add start_date"),
            "{e}"
        );
        assert!(by_flights.tails[0].dates.is_some());
        let none = FleetChecks {
            source: "k.csv".into(),
            checks: vec![],
        };
        assert!(update(&plain, &none, &o).unwrap().tails[0].dates.is_none());
    }

    fn air_taxi() -> FleetSpec {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples/fleet-air-taxi/fleet.toml");
        FleetSpec::from_file(&path).unwrap()
    }

    fn soh_checks(rows: &[(&str, f64, f64)]) -> FleetChecks {
        FleetChecks {
            source: "k.csv".into(),
            checks: rows
                .iter()
                .enumerate()
                .map(|(i, &(t, n, soh))| ea_io::fleet_checks::FleetCheck {
                    tail: t.into(),
                    pack: 1,
                    flights: Some(n),
                    date: None,
                    measured: Measured::Soh(soh),
                    dcir_mohm: None,
                    line: i as u64 + 2,
                })
                .collect(),
        }
    }

    #[test]
    fn a_replacement_packs_checks_count_from_its_install_and_learn_that_pack() {
        let text = std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../examples/fleet-air-taxi/fleet.toml"),
        )
        .unwrap()
        .replacen("[fleet]\n", "[fleet]\nstart_date = \"2027-03-01\"\n", 1);
        let spec = FleetSpec::from_toml(&text, "air").unwrap();
        let plan = spec.plan(None).unwrap();
        let names = spec.tail_names();
        let nominal = crate::sim::run(&plan).unwrap();
        let row = |r: &FleetReport, p: &str| r.packs.iter().find(|x| x.pack == p).cloned();
        let second = row(&nominal, "city-1#2").expect("city-1 gets a second pack");
        let d0 = second.installed_day;
        // the truth: city-1's second pack flies at factor 2 in the plan's run (its first pack
        // as in the plan, so it is installed on the same day); its SOH at retirement is a check
        let mut truth = plan.clone();
        let t = names.iter().position(|n| n == "city-1").unwrap();
        let g = &mut truth.groups[0];
        g.learned_ordinal = vec![1; g.tails as usize];
        g.learned_ordinal[t] = 2;
        g.first_pack = vec![FirstPack::Plain; g.tails as usize];
        g.first_pack[t] = FirstPack::Fixed(2.0);
        let tr = crate::sim::run(&truth).unwrap();
        let fast = row(&tr, "city-1#2").unwrap();
        assert_eq!(fast.installed_day, d0);
        let o = UpdateOptions {
            noise_soh: 0.002,
            ..UpdateOptions::default()
        };
        let check = |pack: u32, flights: Option<f64>, date: Option<i64>, soh: f64| FleetChecks {
            source: "k.csv".into(),
            checks: vec![ea_io::fleet_checks::FleetCheck {
                tail: "city-1".into(),
                pack,
                flights,
                date,
                measured: Measured::Soh(soh),
                dcir_mohm: None,
                line: 2,
            }],
        };
        let u = update(
            &spec,
            &check(2, Some(fast.flights as f64), None, fast.final_soh),
            &o,
        )
        .unwrap();
        let r = &u.tails[t];
        assert_eq!(r.pack, "city-1#2");
        // the same truth on the first pack: its check learns the same factor (flights, calendar
        // age and legs counted from the second pack's install, not from day 1)
        let mut first = plan.clone();
        let g = &mut first.groups[0];
        g.first_pack = vec![FirstPack::Plain; g.tails as usize];
        g.first_pack[t] = FirstPack::Fixed(2.0);
        let one = row(&crate::sim::run(&first).unwrap(), "city-1#1").unwrap();
        let u1 = update(
            &spec,
            &check(1, Some(one.flights as f64), None, one.final_soh),
            &o,
        )
        .unwrap();
        let r1 = &u1.tails[t];
        assert_eq!(r1.pack, "city-1#1");
        assert!(
            (r.factor_p50 / r1.factor_p50 - 1.0).abs() < 2e-3 && r.factor_p50 > 1.8,
            "the second pack's factor is learned as the first's: {r:?} vs {r1:?}"
        );
        assert!(
            r.retire_flights_p50.abs_diff(r1.retire_flights_p50) <= r1.retire_flights_p50 / 100
        );
        // (a calendar age counted from day 1 instead of the install, day > 100, would move the
        // factor by some 2 % here: a√d with a = 0.001 of the air taxi's battery)
        assert!(second.installed_day > 100);
        // its retirement days are on the plan's calendar, from the install, in order
        let days = [r.retire_day_p10, r.retire_day_p50, r.retire_day_p90].map(Option::unwrap);
        assert!(
            days[0] > d0 && days[0] <= days[1] && days[1] <= days[2],
            "{r:?}"
        );
        assert_eq!(
            Some(days[1]),
            replacement_origin(
                &nominal,
                "city-1",
                2,
                &Schedule::new(&plan.groups[0], plan.days)
            )
            .unwrap()
            .day_of(
                &Schedule::new(&plan.groups[0], plan.days),
                r.retire_flights_p50 + 1
            )
        );
        // the other tails keep their first packs' rows
        assert_eq!(u.tails[t + 1].pack, "city-2#1");
        // the first pack's checks beside it are set aside, with a warning
        let mut both = check(2, Some(fast.flights as f64), None, fast.final_soh);
        both.checks.push(ea_io::fleet_checks::FleetCheck {
            pack: 1,
            flights: Some(100.0),
            line: 3,
            ..both.checks[0].clone()
        });
        let v = update(&spec, &both, &o).unwrap();
        assert_eq!(v.tails[t], u.tails[t]);
        assert!(
            v.warnings
                .iter()
                .any(|w| w.contains("1 check(s) of packs a tail no longer flies")),
            "{:?}",
            v.warnings
        );
        // a dated check counts its flights from the install: on the install day itself at
        // most that day's flights after the old pack's
        let cal = Calendar::of(&spec).unwrap();
        let z = |d: u32| ea_io::date::parse_date(&cal.date_of(d)).unwrap();
        let s = Schedule::new(&plan.groups[0], plan.days);
        let later = d0 + 60;
        let by_date = update(&spec, &check(2, None, Some(z(later)), 0.97), &o).unwrap();
        let origin = replacement_origin(&nominal, "city-1", 2, &s).unwrap();
        assert_eq!(
            by_date.tails[t].last_check_flights,
            Some((s.by_day[later as usize] - origin.base) as f64)
        );
        assert!(origin.base >= s.by_day[d0 as usize - 1] && origin.base <= s.by_day[d0 as usize]);
        // refused: a date before its install, a pack the plan never installs, flights beyond
        // what it could have flown since its install
        let e = update(&spec, &check(2, None, Some(z(d0 - 1)), 0.97), &o)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("k.csv:2: column date:")
                && e.contains("is before pack city-1#2 is installed (fleet day")
                && e.contains("expected a date from"),
            "{e}"
        );
        let e = update(&spec, &check(40, Some(10.0), None, 0.97), &o)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("k.csv:2: column pack:")
                && e.contains("never installs pack #40 on tail city-1")
                && e.contains("expected a pack from #1 to #"),
            "{e}"
        );
        let today = d0 + 10;
        let o10 = UpdateOptions {
            today_day: Some(today),
            ..o.clone()
        };
        let most = s.by_day[today as usize] - origin.base;
        let e = update(&spec, &check(2, Some(most as f64 + 1.0), None, 0.97), &o10)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(&format!(
                "pack city-1#2 could have flown at most {most} flights by day {today}"
            )) && e.contains("from its installation on fleet day"),
            "{e}"
        );
        assert!(update(&spec, &check(2, Some(most as f64), None, 0.97), &o10).is_ok());
    }

    #[test]
    fn the_rotation_rule_swaps_a_fast_pack_onto_the_lower_stress_group_when_it_saves() {
        let spec = air_taxi();
        let plan = spec.plan(None).unwrap();
        let stress: Vec<f64> = plan.groups.iter().map(stress_per_day).collect();
        // city: 10 flights a day of 25-40 km; regional: 6 of 40-60 km; one pack type
        assert!(stress[0] > stress[1] && stress[1] > 0.0, "{stress:?}");
        assert_eq!(plan.groups[0].pack_type, plan.groups[1].pack_type);
        let c = soh_checks(&[
            ("city-2", 300.0, 0.90),
            ("city-5", 300.0, 0.88),
            ("regional-3", 200.0, 0.99),
        ]);
        crate::sim::RUNS.with(|n| n.set(0));
        let u = update(&spec, &c, &UpdateOptions::default()).unwrap();
        assert!(!u.rotations.is_empty(), "{}", u.rotations_note);
        assert!(
            u.rotations_note.contains("of 2 candidate swap(s)"),
            "{}",
            u.rotations_note
        );
        // the replan, the three band runs (the P50 one the rotations' baseline) and one run
        // per candidate: the baseline is not flown again
        assert_eq!(crate::sim::RUNS.with(|n| n.get()), 1 + 3 + 2);
        let names = spec.tail_names();
        let at = |t: &str| names.iter().position(|n| n == t).unwrap();
        // every row re-derived from the retirement rows' median factors, independently
        let cost = |swap: Option<(usize, usize)>| {
            let mut p = plan.clone();
            for g in &mut p.groups {
                g.first_pack = (0..g.tails as usize)
                    .map(|i| {
                        let mut t = g.first_tail + i;
                        if let Some((a, b)) = swap {
                            t = if t == a {
                                b
                            } else if t == b {
                                a
                            } else {
                                t
                            };
                        }
                        FirstPack::Fixed(u.tails[t].factor_p50)
                    })
                    .collect();
            }
            let r = crate::sim::run(&p).unwrap();
            let k = &r.cost_split;
            k.battery_usd + k.swaps_usd + k.lost_usd - k.residual_value_usd
        };
        let base = cost(None);
        let mut seen = std::collections::HashSet::new();
        for r in &u.rotations {
            let (a, b) = (at(&r.tail_from), at(&r.tail_to));
            assert!(seen.insert(a) && seen.insert(b), "a tail once");
            assert_eq!(
                (r.group_from.as_str(), r.group_to.as_str()),
                ("city", "regional")
            );
            assert!(r.factor_from > r.factor_to && r.stress_from_per_day > r.stress_to_per_day);
            assert_eq!(r.factor_from, u.tails[a].factor_p50);
            assert_eq!(r.battery_cost_usd, base);
            assert_eq!(r.battery_cost_rotated_usd, cost(Some((a, b))));
            assert!(r.saving_usd > MIN_ROTATION_SAVING_USD);
            assert_eq!(
                r.saving_usd,
                r.battery_cost_usd - r.battery_cost_rotated_usd
            );
        }
        // the fastest city pack with the slowest regional one is the rule's first candidate,
        // and it saves here
        assert!(
            u.rotations
                .iter()
                .any(|r| (r.tail_from.as_str(), r.tail_to.as_str()) == ("city-5", "regional-3")),
            "{:?}",
            u.rotations
        );
        assert!(
            u.rotations
                .windows(2)
                .all(|w| w[0].saving_usd >= w[1].saving_usd)
        );
        // the replan and the bands are those without the rule
        let plain = update(&spec, &soh_checks(&[]), &UpdateOptions::default()).unwrap();
        assert!(plain.rotations.is_empty());
        assert!(
            plain
                .rotations_note
                .contains("no checked pack of a higher-stress group"),
            "{}",
            plain.rotations_note
        );
    }

    #[test]
    fn the_rotation_table_is_empty_with_a_reason() {
        let o = UpdateOptions::default();
        // two pack types (the example's sqrt and linear batteries)
        let spec = FleetSpec::from_toml(crate::EXAMPLE_TOML, "example").unwrap();
        let c = soh_checks(&[("shuttle-1", 300.0, 0.9)]);
        let u = update(&spec, &c, &o).unwrap();
        assert!(u.rotations.is_empty());
        assert!(
            u.rotations_note.contains("no two groups of one pack type"),
            "{}",
            u.rotations_note
        );
        // one route
        let text = crate::EXAMPLE_TOML.replacen(
            "flights = [ { route = \"hop\", per_day = 4 }, { route = \"city\", per_day = 2 } ]",
            "flights = [ { route = \"city\", per_day = 2 } ]",
            1,
        );
        assert_ne!(text, crate::EXAMPLE_TOML);
        let one_route = FleetSpec::from_toml(&text, "example").unwrap();
        let u = update(&one_route, &c, &o).unwrap();
        assert!(
            u.rotations_note.contains("every group flies the one route"),
            "{}",
            u.rotations_note
        );
        // one group
        let mut plan = air_taxi().plan(None).unwrap();
        plan.groups.truncate(1);
        let names = air_taxi().tail_names();
        let bands = vec![[1.0; 3]; names.len()];
        let c = rotation_candidates(&plan, &names, &bands, &vec![true; names.len()]);
        let (rows, note) = propose_rotations(&plan, &names, &bands, c, None).unwrap();
        assert!(rows.is_empty() && note.contains("one group"), "{note}");
    }

    #[test]
    fn a_pooled_blocks_log_covariance_is_the_packs_prior() {
        // a fleet without [fade.uncertainty]: the prior is alpha_spread, as before
        let plain = air_taxi();
        let none = FleetChecks {
            source: "k.csv".into(),
            checks: vec![],
        };
        let o = UpdateOptions::default();
        let u = update(&plain, &none, &o).unwrap();
        let sd0 = plain.group[0].alpha_spread;
        assert!(sd0 > 0.0);
        assert_eq!(
            [
                u.tails[0].factor_p10,
                u.tails[0].factor_p50,
                u.tails[0].factor_p90
            ],
            Z.map(|z| (sd0 * z).exp())
        );
        assert!(!u.warnings.iter().any(|w| w.contains("log_covariance")));
        // the block of `fade fit --pooled --format toml` as written (σ² + se(μ)² = 0.3²) and
        // no alpha_spread: the prior's σ is the block's
        let mut pooled = air_taxi();
        for g in &mut pooled.group {
            g.alpha_spread = 0.0;
        }
        let plan = pooled.plan(None).unwrap();
        let fade = plan.fades[plan.groups[0].fade_index].name.clone();
        pooled
            .uncertainty
            .set_covariance(&fade, ea_model::input::Covariance::Log(vec![vec![0.09]]));
        let plan = pooled.plan(None).unwrap();
        assert!((prior_sd(&pooled, &plan, &plan.groups[0]) - 0.3).abs() < 1e-15);
        let p = update(&pooled, &none, &o).unwrap();
        let t = &p.tails[0];
        let want = Z.map(|z| (0.3 * z).exp());
        for (got, want) in [t.factor_p10, t.factor_p50, t.factor_p90].iter().zip(want) {
            assert!((got / want - 1.0).abs() < 1e-12, "{got} {want}");
        }
        assert!(
            p.warnings
                .iter()
                .any(|w| w.contains("log_covariance") && w.contains("sd = 0.3")),
            "{:?}",
            p.warnings
        );
        // edited for a fleet as its comment says (alpha_spread = σ, log_covariance = se²): the
        // same prior
        let mut edited = air_taxi();
        for g in &mut edited.group {
            g.alpha_spread = 0.28;
        }
        edited.uncertainty.set_covariance(
            &fade,
            ea_model::input::Covariance::Log(vec![vec![0.09 - 0.28 * 0.28]]),
        );
        let plan = edited.plan(None).unwrap();
        assert!((prior_sd(&edited, &plan, &plan.groups[0]) - 0.3).abs() < 1e-12);
        // a check learns against that prior: the posterior of the plain rule at sd 0.3
        let c = soh_checks(&[(&plain.tail_names()[0], 300.0, 0.93)]);
        let a = update(&pooled, &c, &o).unwrap();
        let mut flat = air_taxi();
        for g in &mut flat.group {
            g.alpha_spread = 0.3;
        }
        let b = update(&flat, &c, &o).unwrap();
        assert_eq!(a.tails[0].factor_p50, b.tails[0].factor_p50);
        assert_eq!(a.tails[0].factor_p90, b.tails[0].factor_p90);
    }

    #[test]
    fn the_shortened_band_runs_give_the_full_horizons_retirements() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples/fleet-air-taxi/fleet.toml");
        let spec = FleetSpec::from_file(&path).unwrap();
        let plan = spec.plan(None).unwrap();
        let names = spec.tail_names();
        let sd = plan.groups[0].alpha_spread.max(0.1);
        let bands: Vec<[f64; 3]> = (0..names.len())
            .map(|t| Z.map(|z| (sd * z).exp() * (1.0 + 0.01 * t as f64)))
            .collect();
        let short = band_runs(&plan, &bands, &names, true, false).unwrap().0;
        let full = band_runs(&plan, &bands, &names, false, false).unwrap().0;
        let (with_p50, p50) = band_runs(&plan, &bands, &names, true, true).unwrap();
        assert_eq!(with_p50, full);
        assert_eq!(
            p50.unwrap(),
            at_fixed_factors(&plan, plan.days, |t| bands[t][1]).unwrap(),
            "the P50 run of the whole horizon"
        );
        assert_eq!(short, full);
        assert!(
            short[0].iter().all(|r| r.0.is_some()),
            "every first pack retires"
        );
        let latest = short[0].iter().filter_map(|r| r.0).max().unwrap();
        assert!(
            latest.div_ceil(365) * 365 < plan.days,
            "the runs were shortened: {latest}"
        );
    }
}
