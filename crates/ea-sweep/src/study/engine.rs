//! The engine room of every study, over any mission: the missions of a scenario at a list of
//! speeds ([`missions`]), and the lives of every fade scenario on them ([`lives`]).
//! [`crate::sweep`], [`crate::lifetime`], [`crate::optimize`] and [`crate::uam`] are all built on
//! these two functions, so nominal voltage vs pack, full discharge vs fixed leg, and the
//! lane-interleaved engine are decided in one place; the checks and warnings every study's
//! lives call for are here too.
//!
//! A full discharge has constant stress, so its life has an exact closed form
//! ([`ea_model::closed_form`]): [`lives`] and [`life`] use it there, and the step engine
//! everywhere else.
//!
//! Limits (refused with [`crate::Error::Invalid`] beyond them): at most [`MAX_SPEEDS`] speeds
//! per request, speeds within [`MIN_SPEED_KMH`]`..=`[`MAX_SPEED_KMH`] km/h, and histories of at
//! most [`MAX_HISTORY_FLIGHTS`] flights per life.

use ea_model::lifetime::{
    CycleRecord, Engine, LANES, LifetimeOptions, LifetimeSummary, simulate_with,
};
use ea_model::mission::{AnyMission, MissionSpec};
use ea_model::params::{NamedFade, Scenario};
use ea_model::units::kmh_to_ms;
use ea_model::with_law;
use rayon::prelude::*;

use crate::Error;

/// Most speeds one request may evaluate.
pub const MAX_SPEEDS: usize = 100_000;
/// Lowest cruise speed accepted, km/h.
pub const MIN_SPEED_KMH: f64 = 0.1;
/// Highest cruise speed accepted, km/h.
pub const MAX_SPEED_KMH: f64 = 5000.0;
/// Longest per-flight history one life may record (one row per flight).
pub const MAX_HISTORY_FLIGHTS: u64 = 1_000_000;

/// Checks a speed, km/h.
///
/// # Errors
/// Not finite, or outside [`MIN_SPEED_KMH`]`..=`[`MAX_SPEED_KMH`].
pub fn check_speed(field: &str, speed_kmh: f64) -> Result<f64, Error> {
    Ok(ea_model::error::in_range(
        field,
        speed_kmh,
        "km/h",
        MIN_SPEED_KMH,
        MAX_SPEED_KMH,
    )?)
}

/// Checks a list of speeds: not empty, at most [`MAX_SPEEDS`], each valid.
///
/// # Errors
/// As [`check_speed`], or an empty or too long list.
pub fn check_speeds(speeds_kmh: &[f64]) -> Result<(), Error> {
    if speeds_kmh.is_empty() {
        return Err(Error::invalid(
            "speed",
            "no speeds to evaluate: give at least one speed in km/h",
        ));
    }
    if speeds_kmh.len() > MAX_SPEEDS {
        return Err(Error::invalid(
            "speed",
            format!(
                "{} speeds: at most {MAX_SPEEDS} are accepted",
                speeds_kmh.len()
            ),
        ));
    }
    speeds_kmh
        .iter()
        .try_for_each(|&v| check_speed("speed", v).map(|_| ()))
}

/// The mission of `scenario` at every speed of `speeds_kmh`, in order (pack marches in
/// parallel, nominal missions on the calling thread).
///
/// # Errors
/// Invalid mission parameters or speeds, or a voltage-aware pack that cannot start at any of
/// the speeds: its cutoff voltage is above what the fresh cells give at that power, or the
/// cells cannot deliver it at all (bad input, not an infeasible mission: audit finding F14).
pub fn missions(
    scenario: &Scenario,
    mission: &MissionSpec,
    speeds_kmh: &[f64],
) -> Result<Vec<AnyMission>, Error> {
    // The mission's own values are checked once, not once per speed.
    let checked = mission.check()?;
    check_resistance(scenario, mission)?;
    check_speeds(speeds_kmh)?;
    let build = |&v: &f64| checked.build(scenario, kmh_to_ms(v));
    // Only a pack marches when a mission is built (milliseconds each); a nominal-voltage
    // mission is a few arithmetic operations, done before another thread would wake.
    let built: Vec<AnyMission> = if scenario.pack.is_some() {
        speeds_kmh.par_iter().map(build).collect::<Result<_, _>>()?
    } else {
        speeds_kmh.iter().map(build).collect::<Result<_, _>>()?
    };
    if let Some(first) = built.first()
        && built.iter().all(|m| !m.can_start())
    {
        check_first_flight(first)?;
    }
    if scenario.pack.is_some() && !built.iter().any(AnyMission::can_start) {
        let why = built
            .iter()
            .find_map(AnyMission::start_problem)
            .unwrap_or("it cannot deliver the power");
        let (lo, hi) = span(speeds_kmh);
        return Err(Error::invalid(
            "pack",
            format!(
                "the fresh pack cannot start a flight at any speed in {}..{} km/h: {why}",
                ea_model::error::fmt_short(lo),
                ea_model::error::fmt_short(hi)
            ),
        ));
    }
    Ok(built)
}

/// Lowest and highest of a list of speeds.
pub fn span(speeds_kmh: &[f64]) -> (f64, f64) {
    speeds_kmh
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        })
}

/// The life of every fade scenario of `scenario` on every mission of `missions`: speed-major,
/// then scenario order; the result does not depend on the thread count. Each piece of missions
/// is flown by [`ea_model::lifetime::fly`], which picks the engine ([`Engine::for_missions`]:
/// the exact closed form for full discharges, the vector lanes sharing one fade cursor for
/// nominal-voltage fixed legs, interleaved [`LANES`] of `Life::step` otherwise); this function
/// only cuts the batch into (scenario, piece) tasks for the thread pool, sized for that engine.
pub fn lives(
    scenario: &Scenario,
    missions: &[AnyMission],
    options: &LifetimeOptions,
) -> Vec<LifetimeSummary> {
    let fly = |f: &NamedFade, part: &[AnyMission]| {
        ea_model::lifetime::fly(&scenario.battery, f, part, options)
    };
    match Engine::for_missions(missions, None) {
        // Constant stress: O(1) per life (≈ 0.1 µs). A study of a few hundred lives (the
        // paper's 303: ≈ 50 µs) is done before another thread would have woken up; larger ones
        // go in tasks of at least `CLOSED_FORMS_PER_TASK` lives.
        Engine::ClosedForm if missions.len() * scenario.fades.len() <= SEQUENTIAL_CLOSED_FORMS => {
            in_pieces(scenario, missions, missions.len(), false, fly)
        }
        Engine::ClosedForm => in_pieces(scenario, missions, CLOSED_FORMS_PER_TASK, true, fly),
        Engine::NominalLanes => {
            // Pieces of equal size (151 legs: 4 × 38, not 3 × 48 + 7).
            let pieces = missions.len().div_ceil(LEGS_PER_TASK).max(1);
            in_pieces(
                scenario,
                missions,
                missions.len().div_ceil(pieces),
                true,
                fly,
            )
        }
        Engine::Steps => in_pieces(scenario, missions, LANES, true, fly),
    }
}

/// The lives of every fade scenario on `missions`, flown by `fly(fade, piece)` over pieces of
/// `size` consecutive missions, (scenario, piece) tasks in parallel (`parallel`) or in turn,
/// returned speed-major then scenario order as [`lives`] returns them.
fn in_pieces<M: Sync>(
    scenario: &Scenario,
    missions: &[M],
    size: usize,
    parallel: bool,
    fly: impl Fn(&NamedFade, &[M]) -> Vec<LifetimeSummary> + Sync,
) -> Vec<LifetimeSummary> {
    let nf = scenario.fades.len();
    let size = size.max(1);
    let pieces = missions.len().div_ceil(size);
    let task = |t: usize| {
        let (fade, piece) = (t / pieces, t % pieces);
        let part = &missions[piece * size..missions.len().min((piece + 1) * size)];
        fly(&scenario.fades[fade], part)
    };
    let per_task: Vec<Vec<LifetimeSummary>> = if parallel {
        (0..nf * pieces).into_par_iter().map(task).collect()
    } else {
        (0..nf * pieces).map(task).collect()
    };
    let mut out = Vec::with_capacity(missions.len() * nf);
    for speed in 0..missions.len() {
        for fade in 0..nf {
            out.push(per_task[fade * pieces + speed / size][speed % size]);
        }
    }
    out
}

/// Closed-form lives per parallel task of [`lives`] (≈ 20 µs of work).
const CLOSED_FORMS_PER_TASK: usize = 128;

/// Up to this many closed-form lives [`lives`] runs on the calling thread (≈ 0.2 ms of work):
/// waking the pool would cost more than it saves.
const SEQUENTIAL_CLOSED_FORMS: usize = 1024;

/// Legs per task of [`nominal_lives`]: enough for the vector lanes to stay full as lives end,
/// few enough that a 151-speed study gives both cores work.
const LEGS_PER_TASK: usize = 48;

/// One life of `fade` on `mission`, with its per-flight history when `history` is given.
///
/// # Errors
/// A history requested with a cycle cap above [`MAX_HISTORY_FLIGHTS`].
pub fn life(
    scenario: &Scenario,
    fade: &NamedFade,
    mission: &AnyMission,
    options: &LifetimeOptions,
    history: Option<&mut Vec<CycleRecord>>,
) -> Result<LifetimeSummary, Error> {
    if history.is_some() {
        check_history_cap(options)?;
    } else if let AnyMission::FullDischarge(_) = mission {
        return Ok(closed_or_loop(scenario, fade, mission, options));
    }
    Ok(with_law!(&fade.fade, |law| simulate_with(
        &scenario.battery,
        law,
        fade.resistance,
        mission,
        options,
        history
    )))
}

/// The life of `fade` on `mission` without a history: the closed form for a full discharge
/// (constant stress, exact: identical cycle counts, totals to 1e-12), the engine otherwise.
fn closed_or_loop(
    scenario: &Scenario,
    fade: &NamedFade,
    mission: &AnyMission,
    options: &LifetimeOptions,
) -> LifetimeSummary {
    match mission {
        AnyMission::FullDischarge(m) => {
            ea_model::closed_form::full_discharge(&scenario.battery, &fade.fade, m, options)
        }
        _ => with_law!(&fade.fade, |law| simulate_with(
            &scenario.battery,
            law,
            fade.resistance,
            mission,
            options,
            None
        )),
    }
}

/// Refuses a resistance-growth law on a mission that would not fly it: only segment missions
/// march the aged resistance, and silence would be worse than an error.
///
/// # Errors
/// A `[[fade]]` with `resistance` flown on another mission.
pub fn check_resistance(scenario: &Scenario, mission: &MissionSpec) -> Result<(), Error> {
    if let Some(f) = scenario.fades.iter().find(|f| f.resistance.is_some())
        && !matches!(mission, MissionSpec::Segments(_))
    {
        return Err(Error::invalid(
            format!("fade[{}].resistance", f.name),
            format!(
                "resistance growth is flown only by segment missions ([mission] kind = \
                 \"segments\"), not by the {} mission",
                mission.kind_name()
            ),
        ));
    }
    Ok(())
}

/// Refuses a segments mission whose first flight cannot be flown on a new pack (exit 3): the
/// message names the segment.
///
/// # Errors
/// [`Error::FirstFlight`] when the fresh pack cannot fly it.
pub fn check_first_flight(mission: &AnyMission) -> Result<(), Error> {
    if let AnyMission::Segments(m) = mission
        && let Some(why) = m.start_problem()
    {
        return Err(Error::FirstFlight {
            message: format!("the segments mission cannot be flown: {why}"),
        });
    }
    Ok(())
}

/// Refuses a per-flight history whose cycle cap could exceed [`MAX_HISTORY_FLIGHTS`] rows.
///
/// # Errors
/// `options.max_cycles > MAX_HISTORY_FLIGHTS`.
pub fn check_history_cap(options: &LifetimeOptions) -> Result<(), Error> {
    if options.max_cycles > MAX_HISTORY_FLIGHTS {
        return Err(Error::invalid(
            "max_cycles",
            format!(
                "{} with a per-flight history: a history keeps one row per flight, at most \
                 {MAX_HISTORY_FLIGHTS} (lower --max-cycles)",
                options.max_cycles
            ),
        ));
    }
    Ok(())
}

/// Highest lift coefficient taken as plausible for the drag polar of Eq. 1 (a light aircraft
/// stalls near `C_L ≈ 1.5–2`); below the matching speed the aircraft cannot fly level.
pub const MAX_PLAUSIBLE_CL: f64 = 2.0;
/// Highest C-rate taken as plausible for a Li-ion pack in flight (power cells reach 20–50 C in
/// bursts).
pub const MAX_PLAUSIBLE_C_RATE: f64 = 50.0;

/// Warnings for speeds where the model is used outside its validity (audit finding F21): a lift
/// coefficient above [`MAX_PLAUSIBLE_CL`] (slower than the stall speed) or a first-flight C-rate
/// above [`MAX_PLAUSIBLE_C_RATE`]. One sentence per kind, naming the speeds; empty when every
/// speed is plausible. The C-rates are those of `missions` (one per speed).
pub fn plausibility_warnings(
    scenario: &Scenario,
    missions: &[AnyMission],
    speeds_kmh: &[f64],
) -> Vec<String> {
    let points: Vec<(f64, f64)> = speeds_kmh
        .iter()
        .zip(missions)
        .map(|(&v, m)| (v, m.c_rate()))
        .collect();
    plausibility_warnings_at(scenario, &points)
}

/// [`plausibility_warnings`] from `(speed km/h, first-flight C-rate)` pairs a study already
/// has (its rows), so no mission is built again: [`stall_warning`], then the C-rate's.
pub fn plausibility_warnings_at(scenario: &Scenario, points: &[(f64, f64)]) -> Vec<String> {
    let speeds: Vec<f64> = points.iter().map(|p| p.0).collect();
    let mut out: Vec<String> = stall_warning(scenario, &speeds).into_iter().collect();
    let fmt = ea_model::error::fmt_short;
    let hot: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|&(_, c)| c > MAX_PLAUSIBLE_C_RATE)
        .collect();
    if let Some(&(v, c)) = hot.iter().max_by(|x, y| x.1.total_cmp(&y.1)) {
        out.push(format!(
            "{} of {} speeds draw more than {MAX_PLAUSIBLE_C_RATE} C from the pack (up to {} C at \
             {} km/h): beyond what Li-ion cells deliver; the pack is too small for this aircraft",
            hot.len(),
            points.len(),
            fmt(c.round()),
            fmt(v)
        ));
    }
    out
}

/// The speeds of `speeds_kmh` below the stall speed of `scenario`'s aircraft (lift coefficient
/// above [`MAX_PLAUSIBLE_CL`]), in one sentence; `None` when there are none. It depends on the
/// aircraft and the speeds only.
pub fn stall_warning(scenario: &Scenario, speeds_kmh: &[f64]) -> Option<String> {
    let a = &scenario.aircraft;
    let cl = |v_kmh: f64| {
        let v = kmh_to_ms(v_kmh);
        a.weight_n() / (0.5 * a.air_density_kg_m3() * v * v * a.wing_area_m2())
    };
    let stall_kmh = ea_model::units::ms_to_kmh(
        (2.0 * a.weight_n() / (a.air_density_kg_m3() * a.wing_area_m2() * MAX_PLAUSIBLE_CL)).sqrt(),
    );
    let fmt = ea_model::error::fmt_short;
    let slow: Vec<f64> = speeds_kmh
        .iter()
        .copied()
        .filter(|&v| cl(v) > MAX_PLAUSIBLE_CL)
        .collect();
    let &lo = slow.first()?;
    Some(format!(
        "{} of {} speeds (from {} km/h) are below the stall speed of about {} km/h: the lift \
         coefficient there reaches {} (> {MAX_PLAUSIBLE_CL}), where the drag polar of Eq. 1 does \
         not hold; read those rows as outside the model",
        slow.len(),
        speeds_kmh.len(),
        fmt(lo),
        fmt(stall_kmh.round()),
        fmt(cl(lo).round())
    ))
}

/// How far past the last flight of its data a fitted law may be flown before
/// [`envelope_warnings`] says so: `hi × 1.1`.
pub const ENVELOPE_FLIGHTS_SLACK: f64 = 1.1;

/// What the envelope check reads of one life (or one flight kind): the index of its `[[fade]]`
/// block in the scenario's list, and those of its flights, first-flight C-rate and first-flight
/// DOD that are known (`None`: not checked).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvelopeSample {
    /// Index of the block (into `Scenario::fades`, or the fleet file's `[[fade]]` list).
    pub fade: usize,
    /// Flights of the life.
    pub flights: Option<f64>,
    /// C-rate of its first flight, 1/h.
    pub c_rate: Option<f64>,
    /// DOD of its first flight, fraction.
    pub first_dod: Option<f64>,
}

/// Warnings for samples outside the validity envelope of their `[[fade]]` block
/// (`envelope = { flights, c_rate, dod }`, [`ea_model::params::Envelope`]): more flights than
/// the data's last × [`ENVELOPE_FLIGHTS_SLACK`], or a C-rate or DOD outside the data's range.
/// One warning per block and quantity — `fade[NAME]: K of N <noun> fly a … of VALUE, outside
/// the range [LO, HI] …` — naming the block, the count, the value farthest outside and the
/// range. Blocks without an envelope, and samples out of `fades`' range, give none.
pub fn envelope_warnings_of(
    fades: &[NamedFade],
    noun: &str,
    samples: &[EnvelopeSample],
) -> Vec<String> {
    let fmt = ea_model::error::fmt_short;
    let mut out = Vec::new();
    for (fi, f) in fades.iter().enumerate() {
        let Some(env) = f.envelope else { continue };
        let mine = || samples.iter().filter(move |s| s.fade == fi);
        let mut report = |what: &str,
                          unit: &str,
                          [lo, hi]: [f64; 2],
                          values: Vec<f64>,
                          slack: f64| {
            let total = values.len();
            let outside: Vec<f64> = values
                .into_iter()
                .filter(|&v| v.is_finite() && (v < lo || v > hi * slack))
                .collect();
            let Some(worst) = outside.iter().copied().max_by(|a, b| {
                let d = |v: f64| if v < lo { lo - v } else { v - hi };
                d(*a).total_cmp(&d(*b))
            }) else {
                return;
            };
            out.push(format!(
                "fade[{}]: {} of {total} {noun} fly a {what} of {}{unit}, outside the range [{}, {}]{unit} its law was fitted on{}: an extrapolation",
                f.name,
                outside.len(),
                fmt(worst),
                fmt(lo),
                fmt(hi),
                if slack > 1.0 {
                    format!(" (by more than {} %)", fmt(100.0 * (slack - 1.0)))
                } else {
                    String::new()
                }
            ));
        };
        if let Some(r) = env.flights {
            let v = mine().filter_map(|s| s.flights).collect();
            report("life", " flights", r, v, ENVELOPE_FLIGHTS_SLACK);
        }
        if let Some(r) = env.c_rate {
            let v = mine().filter_map(|s| s.c_rate).collect();
            report("first-flight C-rate", " C", r, v, 1.0);
        }
        if let Some(r) = env.dod {
            let v = mine().filter_map(|s| s.first_dod).collect();
            report("first-flight DOD", "", r, v, 1.0);
        }
    }
    out
}

/// [`envelope_warnings_of`] for the lives of a study, in [`lives`]' order (mission-major, then
/// scenario order; `missions.len() × scenario.fades.len()` of them): each life's flights and
/// first DOD, its mission's C-rate. Other lengths check only the C-rate. A life that could not
/// fly its first flight (`infeasible`) flew nothing outside any range and is left out.
pub fn envelope_warnings(
    scenario: &Scenario,
    missions: &[AnyMission],
    lives: &[LifetimeSummary],
) -> Vec<String> {
    if scenario.fades.iter().all(|f| f.envelope.is_none()) {
        return Vec::new();
    }
    let nf = scenario.fades.len();
    let paired = nf > 0 && lives.len() == missions.len() * nf;
    let mut samples = Vec::with_capacity(missions.len() * nf);
    for (i, m) in missions.iter().enumerate() {
        for fi in 0..nf {
            if paired {
                let l = &lives[i * nf + fi];
                if l.stop == ea_model::lifetime::StopReason::Infeasible {
                    continue;
                }
                samples.push(EnvelopeSample {
                    fade: fi,
                    flights: Some(l.cycles as f64),
                    c_rate: Some(m.c_rate()),
                    first_dod: Some(l.first_dod),
                });
            } else {
                samples.push(EnvelopeSample {
                    fade: fi,
                    flights: None,
                    c_rate: Some(m.c_rate()),
                    first_dod: None,
                });
            }
        }
    }
    envelope_warnings_of(&scenario.fades, "lives", &samples)
}

/// A warning when not one life of a study could fly its first flight: every row is
/// `infeasible` (zero flights), which without a word would read as an answer. It names the
/// count and why: the shallowest first flight against the mission's DOD limit, or the march's
/// own words when the fresh pack cannot deliver the power. `None` when any life flies (or there
/// are none).
pub fn infeasible_warning(
    scenario: &Scenario,
    mission: &MissionSpec,
    missions: &[AnyMission],
    lives: &[LifetimeSummary],
) -> Option<String> {
    use ea_model::lifetime::StopReason;
    if lives.is_empty() || lives.iter().any(|l| l.stop != StopReason::Infeasible) {
        return None;
    }
    let fmt = ea_model::error::fmt_short;
    let q0 = scenario.battery.capacity_c();
    let shallowest = missions
        .iter()
        .map(|m| m.first_dod(q0))
        .fold(f64::INFINITY, f64::min);
    let limit = match mission {
        MissionSpec::FixedLeg(l) => Some(l.dod_max),
        MissionSpec::Segments(s) => Some(s.dod_max),
        MissionSpec::FullDischarge(_) => None,
    };
    let why = match (limit, missions.iter().find_map(AnyMission::start_problem)) {
        (Some(lim), _) if shallowest.is_finite() && shallowest > lim => format!(
            "the shallowest first flight needs DOD {} % against the limit of {} %",
            fmt((1000.0 * shallowest).round() / 10.0),
            fmt(100.0 * lim)
        ),
        (_, Some(p)) => format!("a new pack cannot fly it: {p}"),
        _ => "a new pack cannot fly its first flight".to_string(),
    };
    let who = match lives.len() {
        1 => "the life cannot fly its first flight".to_string(),
        n => format!("none of the {n} lives can fly its first flight"),
    };
    Some(format!(
        "{who} ({why}): every row is infeasible with zero flights, not an answer; shorten the \
         mission, raise the DOD limit or take a larger pack"
    ))
}

/// A warning when `capped` of `total` lives stopped at the cycle cap of `max_cycles` before end
/// of life: their counts are lower bounds, not answers. `None` when none did.
pub fn cycle_cap_warning(capped: usize, total: usize, max_cycles: u64) -> Option<String> {
    (capped > 0).then(|| {
        format!(
            "{capped} of {total} lives stopped at the cycle cap of {max_cycles} before end of \
             life; their flight counts are lower bounds (raise --max-cycles)"
        )
    })
}

/// Every warning a study's own missions and lives call for, without flying anything again:
/// the model's plausibility at `speeds_kmh` (one per mission; `None`: a study over something
/// other than speed, not checked), each block's validity envelope ([`envelope_warnings`]), a
/// study of which no life could fly ([`infeasible_warning`]) and lives stopped by the cycle cap
/// ([`cycle_cap_warning`]). `lives` in [`lives`]' order.
pub fn study_warnings(
    scenario: &Scenario,
    mission: &MissionSpec,
    speeds_kmh: Option<&[f64]>,
    missions: &[AnyMission],
    lives: &[LifetimeSummary],
) -> Vec<String> {
    let mut out = match speeds_kmh {
        Some(v) => plausibility_warnings(scenario, missions, v),
        None => Vec::new(),
    };
    out.extend(envelope_warnings(scenario, missions, lives));
    out.extend(crate::warnings::charge_warnings(scenario, mission));
    out.extend(infeasible_warning(scenario, mission, missions, lives));
    let capped: Vec<u64> = lives
        .iter()
        .filter(|l| l.stop == ea_model::lifetime::StopReason::CycleCap)
        .map(|l| l.cycles)
        .collect();
    if let Some(&cap) = capped.first() {
        out.extend(cycle_cap_warning(capped.len(), lives.len(), cap));
    }
    out
}

/// [`envelope_warnings`] of `mission` at `speeds_kmh` (a segments mission may have none: it
/// is then built without a speed), computing the lives it needs; nothing is computed when no
/// block of `scenario` has an envelope. A study that has its own missions and lives passes them
/// to [`study_warnings`] instead (every command of the CLI does): this function flies them a
/// second time.
///
/// # Errors
/// The missions cannot be built (the same error the study itself gives).
pub fn envelope_check(
    scenario: &Scenario,
    mission: &MissionSpec,
    speeds_kmh: Option<&[f64]>,
    options: &LifetimeOptions,
) -> Result<Vec<String>, Error> {
    if scenario.fades.iter().all(|f| f.envelope.is_none()) {
        return Ok(Vec::new());
    }
    let built = match speeds_kmh {
        Some(v) => missions(scenario, mission, v)?,
        None => vec![mission.build_without_speed(scenario)?],
    };
    let l = lives(scenario, &built, options);
    Ok(envelope_warnings(scenario, &built, &l))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use ea_model::mission::{SegmentSpec, SegmentsSpec};
    use ea_model::pack::PackSpec;
    use ea_model::params::ScenarioSpec;

    /// Traub's cell as a 1S1P pack with a 9 V cutoff on a 1 kg, 0.3 m² aircraft: marched
    /// missions that fly for a while.
    pub(crate) fn small_pack() -> ScenarioSpec {
        let mut spec = ScenarioSpec {
            pack: Some(PackSpec {
                cutoff_voltage_v: Some(9.0),
                ..PackSpec::with_cell(1, 1, ea_model::discharge::presets::electrify_1300())
            }),
            ..ScenarioSpec::default()
        };
        spec.aircraft.mass_kg = 1.0;
        spec.aircraft.wing_area_m2 = 0.3;
        spec
    }

    /// A short chunk of marched missions is flown one life at a time: the same lives as the
    /// lanes and as one `life` each, for chunks of 1 to LANES + 1 missions.
    #[test]
    fn short_chunks_of_marched_missions_equal_the_engine() {
        let s = small_pack().validate().unwrap();
        let opts = LifetimeOptions::with_max_cycles(1500).unwrap();
        let built: Vec<AnyMission> = (0..=LANES)
            .map(|k| {
                MissionSpec::Segments(SegmentsSpec {
                    segment: vec![
                        SegmentSpec::power("takeoff", 30.0 + 2.0 * k as f64, 60.0),
                        SegmentSpec::power("landing", 30.0, 60.0),
                    ],
                    dod_max: 1.0,
                    dod_ref: ea_model::mission::DodRef::Design,
                    power_scale: 1.0,
                    charge: None,
                    exact_flights: false,
                })
                .build_without_speed(&s)
                .unwrap()
            })
            .collect();
        for n in 1..=built.len() {
            let got = lives(&s, &built[..n], &opts);
            assert_eq!(got.len(), n * s.fades.len());
            for (i, m) in built[..n].iter().enumerate() {
                for (fi, f) in s.fades.iter().enumerate() {
                    let one = life(&s, f, m, &opts, None).unwrap();
                    assert_eq!(
                        got[i * s.fades.len() + fi],
                        one,
                        "{n} missions, #{i}, {}",
                        f.name
                    );
                    assert!(one.cycles > 10, "{one:?}");
                }
            }
        }
    }
}
