//! `--mission uam` of `eaplan optimize` and `eaplan lifetime`: the fixed leg flown within a DOD
//! limit (Paek, Kim & Raj, Section 4, Fig. 6).
//!
//! `optimize --mission uam` answers which battery gives the most flights at which cruise speed,
//! and where the preferred battery changes with speed; `lifetime --mission uam` prints the
//! per-flight history of one speed (the data of Fig. 6(b)). When no speed can fly the leg the
//! command exits with [`EXIT_INFEASIBLE`] (3) and a one-line message.

use ea_model::lifetime::StopReason;
use ea_model::mission::{DodRef, FixedLegSpec as UamMission};
use ea_sweep::request::Resolved;
use ea_sweep::request::defaults::Study;
use ea_sweep::uam::{UamBest, UamCrossover, UamHistory, UamOptimum, optimize_uam, uam_history};
use serde::Serialize;
use serde_json::{Map, Value, json};

use crate::error::CliError;
use crate::figures;
use crate::output::{self, Format};
use crate::plot::{Figure, Layout, Marker, Panel, Series};

/// A fraction as a percentage with one decimal, `.0` dropped: `50 %`, `38.3 %`.
fn pct(x: f64) -> String {
    let p = (1000.0 * x).round() / 10.0;
    if p == p.trunc() {
        format!("{p:.0} %")
    } else {
        format!("{p:.1} %")
    }
}

fn kmh(x: f64) -> String {
    output::human_number(x)
}

fn reading(m: &UamMission) -> String {
    match m.dod_ref {
        DodRef::Design => format!(
            "fade stress = C-rate × DOD/{} (--dod-ref design; --dod-ref first-flight is the other \
             reading of the paper)",
            pct(m.dod_max)
        ),
        DodRef::FirstFlight => "fade stress = C-rate × DOD/DOD of the first flight \
                                (--dod-ref first-flight; --dod-ref design is the default)"
            .to_string(),
    }
}

fn mission_json(m: &UamMission) -> Value {
    json!({ "leg_km": m.leg_km, "dod_max": m.dod_max, "dod_ref": m.dod_ref.as_str() })
}

/// The wide per-speed row of the table: flights per scenario as columns.
#[derive(Serialize)]
struct WideRow {
    speed_kmh: f64,
    feasible: bool,
    #[serde(flatten)]
    flights: Map<String, Value>,
    best_scenario: String,
    end: String,
}

/// Row of the best-speed-per-scenario table.
#[derive(Serialize)]
struct BestRow<'a> {
    scenario: &'a str,
    speed_kmh: f64,
    flights: u64,
    distance_km: f64,
}

impl<'a> From<&'a UamBest> for BestRow<'a> {
    fn from(b: &'a UamBest) -> Self {
        Self {
            scenario: &b.scenario,
            speed_kmh: b.speed_kmh,
            flights: b.flights,
            distance_km: b.distance_km,
        }
    }
}

/// Row of the crossover table.
#[derive(Serialize)]
struct CrossoverRow<'a> {
    between_kmh: String,
    from: &'a str,
    to: &'a str,
}

impl<'a> From<&'a UamCrossover> for CrossoverRow<'a> {
    fn from(c: &'a UamCrossover) -> Self {
        Self {
            between_kmh: format!("{}..{}", kmh(c.previous_speed_kmh), kmh(c.speed_kmh)),
            from: &c.from,
            to: &c.to,
        }
    }
}

/// How a life that gave `flights` flights ended, in words for the headline (audit F3: a cap or
/// a DOD limit is not "end of life").
fn ending(reason: StopReason, m: &UamMission, max_cycles: u64) -> String {
    match reason {
        StopReason::EndOfLife => "before end of life".into(),
        StopReason::DodLimit => format!(
            "before the faded pack needed more than DOD {} for the leg (SOH still above end of \
             life)",
            pct(m.dod_max)
        ),
        StopReason::CycleCap => format!(
            "when the cycle cap of {max_cycles} stopped the count (end of life not reached: \
             raise --max-cycles)"
        ),
        StopReason::Infeasible => "(infeasible)".into(),
        StopReason::VoltageCutoff { .. } => "before a flight reached the cutoff voltage".into(),
    }
}

/// The one-to-two-sentence answer that leads the table.
fn optimum_answer(r: &UamOptimum, max_cycles: u64) -> String {
    let m = &r.mission;
    let b = &r.best;
    let best_row = r.row_near(b.speed_kmh, 0.0);
    let best_reason = best_row
        .and_then(|row| row.scenarios.iter().find(|o| o.scenario == b.scenario))
        .map_or(StopReason::EndOfLife, |o| o.end_reason);
    let tied: Vec<&str> = best_row
        .map(|row| {
            row.scenarios
                .iter()
                .filter(|o| o.flights == b.flights && o.scenario != b.scenario)
                .map(|o| o.scenario.as_str())
                .collect()
        })
        .unwrap_or_default();
    let mut s = if tied.is_empty() {
        format!(
            "Most flights on the {} km leg within DOD {}: {} at {} km/h, {} flights ({} km) {}.",
            output::human_number(m.leg_km),
            pct(m.dod_max),
            b.scenario,
            kmh(b.speed_kmh),
            b.flights,
            output::human_number(b.distance_km),
            ending(best_reason, m, max_cycles),
        )
    } else {
        format!(
            "No ranking on the {} km leg within DOD {}: at {} km/h {} and {} tie at {} flights \
             ({} km) {}.",
            output::human_number(m.leg_km),
            pct(m.dod_max),
            kmh(b.speed_kmh),
            b.scenario,
            tied.join(", "),
            b.flights,
            output::human_number(b.distance_km),
            ending(best_reason, m, max_cycles),
        )
    };
    // Runs of the same best scenario along the feasible speeds, in speed-list order.
    let mut bands: Vec<(&str, f64, f64)> = Vec::new();
    for row in &r.per_speed {
        let Some(best) = row.best_scenario.as_deref() else {
            continue;
        };
        match bands.last_mut() {
            Some((name, _, end)) if *name == best => *end = row.speed_kmh,
            _ => bands.push((best, row.speed_kmh, row.speed_kmh)),
        }
    }
    if !tied.is_empty() {
        // A tie is not a ranking: no best battery to name.
    } else if bands.len() == 1 {
        s.push_str(&format!(
            " {} is the best battery at every feasible speed (ties go to the first scenario).",
            b.scenario
        ));
    } else {
        let list: Vec<String> = bands
            .iter()
            .map(|(name, a, z)| {
                if a == z {
                    format!("{name} at {} km/h", kmh(*a))
                } else {
                    format!("{name} {}–{} km/h", kmh(*a), kmh(*z))
                }
            })
            .collect();
        s.push_str(&format!(" Best battery by speed: {}.", list.join(", ")));
    }
    s.push('\n');
    let (feasible, total) = (
        r.per_speed.iter().filter(|x| x.feasible).count(),
        r.per_speed.len(),
    );
    if feasible < total {
        let f: Vec<f64> = r
            .per_speed
            .iter()
            .filter(|x| x.feasible)
            .map(|x| x.speed_kmh)
            .collect();
        s.push_str(&format!(
            "{} of {} speeds can fly the leg on a new pack (feasible {}..{} km/h); ",
            feasible,
            total,
            kmh(f[0]),
            kmh(f[f.len() - 1])
        ));
    }
    s.push_str(&reading(m));
    s.push_str(".\n");
    s
}

/// At most this many points per line of a history plot (first and last kept).
const MAX_POINTS: usize = 2000;

fn thin(points: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    if points.len() <= MAX_POINTS {
        return points;
    }
    let step = points.len().div_ceil(MAX_POINTS);
    let last = points[points.len() - 1];
    let mut out: Vec<(f64, f64)> = points.into_iter().step_by(step).collect();
    if out.last() != Some(&last) {
        out.push(last);
    }
    out
}

/// Fig. 6(a): flights to end of life vs cruise speed, one line per scenario over the feasible
/// speeds, the crossovers as dashed lines and the best (scenario, speed) marked.
fn flights_panel(r: &UamOptimum) -> Panel {
    let m = &r.mission;
    let mut p = Panel::new(
        format!(
            "(a) Flights to end of life, {} km leg, DOD ≤ {} (Fig. 6a)",
            output::human_number(m.leg_km),
            pct(m.dod_max)
        ),
        "cruise speed (km/h)",
        "flights to end of life",
    );
    for (j, name) in r.scenario_names.iter().enumerate() {
        let pts: Vec<(f64, f64)> = r
            .per_speed
            .iter()
            .filter(|row| row.scenarios[j].feasible())
            .map(|row| (row.speed_kmh, row.scenarios[j].flights as f64))
            .collect();
        if !pts.is_empty() {
            p.series.push(Series::new(name.as_str(), pts));
        }
    }
    // The crossovers into and out of the overall best scenario (labels of all of them would
    // overlap where the band edges change within a few km/h).
    for c in r
        .crossovers
        .iter()
        .filter(|c| c.from == r.best.scenario || c.to == r.best.scenario)
    {
        // The dashed line marks the speed; the label goes on a marker where the lines cross,
        // placed clear of the legend and the other labels.
        p.vlines.push((c.speed_kmh, String::new()));
        if let Some(row) = r.row_near(c.speed_kmh, 0.0) {
            let at = row.scenarios.iter().map(|o| o.flights).max().unwrap_or(0);
            p.markers.push(Marker::new(
                c.speed_kmh,
                at as f64,
                format!("{} → {} at {} km/h", c.from, c.to, kmh(c.speed_kmh)),
            ));
        }
    }
    p.markers.push(Marker::new(
        r.best.speed_kmh,
        r.best.flights as f64,
        format!(
            "most flights: {} at {} km/h",
            r.best.scenario,
            kmh(r.best.speed_kmh)
        ),
    ));
    p
}

/// Fig. 6(b): DOD of every flight, one line per scenario; with `mark_ends`, the last flight of
/// each is marked with its count.
fn dod_panel(h: &UamHistory, tag: &str, mark_ends: bool) -> Panel {
    let mut p = Panel::new(
        format!(
            "{tag}DOD history at {} km/h, {} km leg (Fig. 6b)",
            kmh(h.speed_kmh),
            output::human_number(h.mission.leg_km)
        ),
        "flight",
        "depth of discharge (%)",
    );
    for sh in &h.scenarios {
        let pts = thin(
            sh.flights
                .iter()
                .map(|f| (f.flight as f64, 100.0 * f.dod))
                .collect(),
        );
        if let Some(&(x, y)) = pts.last().filter(|_| mark_ends) {
            p.markers.push(Marker::new(
                x,
                y,
                format!("{}: {} flights", sh.outcome.scenario, sh.outcome.flights),
            ));
        }
        if !pts.is_empty() {
            p.series
                .push(Series::new(sh.outcome.scenario.as_str(), pts));
        }
    }
    p
}

/// The speed whose DOD history `optimize --plot` shows next to Fig. 6(a): the first crossover
/// above the best speed away from the best scenario (the paper's 146 km/h), else the best speed.
fn history_speed(r: &UamOptimum) -> f64 {
    r.crossovers
        .iter()
        .find(|c| c.from == r.best.scenario && c.speed_kmh > r.best.speed_kmh)
        .map_or(r.best.speed_kmh, |c| c.speed_kmh)
}

/// The wide per-speed table: flights per scenario as columns, and the end reasons.
fn wide_rows(r: &UamOptimum) -> Vec<WideRow> {
    r.per_speed
        .iter()
        .map(|row| WideRow {
            speed_kmh: row.speed_kmh,
            feasible: row.feasible,
            flights: row
                .scenarios
                .iter()
                .map(|o| (o.scenario.clone(), Value::from(o.flights)))
                .collect(),
            best_scenario: row.best_scenario.clone().unwrap_or_else(|| "-".into()),
            end: row
                .scenarios
                .iter()
                .map(|o| o.end_reason.as_str())
                .collect::<Vec<_>>()
                .join("/"),
        })
        .collect()
}

/// `eaplan optimize --mission uam`.
pub fn optimize(
    req: &Resolved,
    mission: &UamMission,
    speed: Option<(f64, f64, f64)>,
    format: Format,
    all: bool,
    plot: Option<&std::path::Path>,
    draws: Option<(ea_sweep::montecarlo::Draws, Option<f64>)>,
) -> Result<String, CliError> {
    let (lo, hi, step) = speed.unwrap_or(ea_sweep::request::defaults::speeds(
        Study::Optimize,
        req.kind(),
    ));
    let speeds = req.speeds(Study::Optimize, Some((lo, hi, step)))?;
    let (spec, scenario, opts) = (&req.spec, &req.scenario, &req.options);
    let r = optimize_uam(scenario, mission, &speeds, opts)?;
    ea_sweep::study::uam_optimum_warnings(scenario, &r)?
        .into_iter()
        .for_each(output::warn);
    if let Some(w) = ea_sweep::warnings::uam_cycle_cap(&r, opts.max_cycles) {
        output::warn(w);
    }
    if let Some((d, window)) = draws {
        let grid = match window {
            Some(w) => ea_sweep::montecarlo::window(&speeds, r.best.speed_kmh, w)?,
            None => speeds.clone(),
        };
        let inputs = json!({
            "scenario": output::to_value(spec, "inputs.scenario")?,
            "mission": output::to_value(&req.mission, "inputs.mission")?,
            "speed_kmh": { "start": lo, "end": hi, "step": step },
            "max_cycles": opts.max_cycles,
        });
        return crate::montecarlo::optimize_uam(req, mission, &grid, &r, inputs, d, format);
    }
    let mut svg = None;
    if let Some(path) = plot {
        let h = uam_history(scenario, mission, history_speed(&r), opts)?;
        let fig = Figure {
            panels: vec![flights_panel(&r), dod_panel(&h, "(b) ", false)],
            layout: Layout::SideBySide,
        };
        svg = Some((figures::render(&fig)?, path));
    }
    let out = match format {
        Format::Table => {
            let mut s = optimum_answer(&r, opts.max_cycles);
            s.push_str("\nBest speed per scenario\n");
            let best: Vec<BestRow> = r.best_per_scenario.iter().map(BestRow::from).collect();
            s.push_str(&output::table(&best)?);
            if !r.crossovers.is_empty() {
                s.push_str("\nCrossovers (best scenario changes between adjacent speeds)\n");
                let c: Vec<CrossoverRow> = r.crossovers.iter().map(CrossoverRow::from).collect();
                s.push_str(&output::table(&c)?);
            }
            if !all {
                s.push_str(&format!(
                    "\n(the per-speed table of {} speeds: --all; every row: --format csv)\n",
                    r.per_speed.len()
                ));
            } else {
                s.push_str("\nFlights to end of life per speed (end: why each life ended)\n");
                s.push_str(&output::table(&wide_rows(&r))?);
            }
            Ok(s)
        }
        Format::Csv => output::csv(&r.flat_rows()),
        Format::Json => output::json_document(
            "optimize",
            json!({
                "scenario": output::to_value(spec, "inputs.scenario")?,
                "mission": output::to_value(&req.mission, "inputs.mission")?,
                "speed_kmh": { "start": lo, "end": hi, "step": step },
                "max_cycles": opts.max_cycles,
            }),
            vec![
                ("mission", mission_json(mission)),
                ("per_speed", output::to_value(&r.per_speed, "per_speed")?),
                ("results", output::to_value(&r.flat_rows(), "results")?),
                ("crossovers", output::to_value(&r.crossovers, "crossovers")?),
                ("best", output::to_value(&r.best, "best")?),
                (
                    "best_per_scenario",
                    output::to_value(&r.best_per_scenario, "best_per_scenario")?,
                ),
            ],
        ),
    };
    figures::finish(out, svg)
}

/// Row of the per-scenario summary of `lifetime --mission uam`.
#[derive(Serialize)]
struct SummaryRow<'a> {
    scenario: &'a str,
    speed_kmh: f64,
    flights: u64,
    distance_km: f64,
    end_reason: &'static str,
    first_dod: f64,
    last_dod: f64,
}

fn summaries(h: &UamHistory) -> Vec<SummaryRow<'_>> {
    h.scenarios
        .iter()
        .map(|s| SummaryRow {
            scenario: &s.outcome.scenario,
            speed_kmh: h.speed_kmh,
            flights: s.outcome.flights,
            distance_km: s.outcome.distance_km,
            end_reason: s.outcome.end_reason.as_str(),
            first_dod: s.outcome.first_dod,
            last_dod: s.outcome.last_dod,
        })
        .collect()
}

fn history_answer(h: &UamHistory) -> String {
    let m = &h.mission;
    let mut order: Vec<_> = h.scenarios.iter().map(|s| &s.outcome).collect();
    // Most flights first; ties keep scenario order (stable sort).
    order.sort_by_key(|o| std::cmp::Reverse(o.flights));
    let top = order[0];
    let others: Vec<String> = order[1..]
        .iter()
        .map(|o| format!("{} {}", o.scenario, o.flights))
        .collect();
    let mut s = format!(
        "At {} km/h on the {} km leg, {} flies the most: {} flights ({} km){}.",
        kmh(h.speed_kmh),
        output::human_number(m.leg_km),
        top.scenario,
        top.flights,
        output::human_number(top.distance_km),
        if others.is_empty() {
            String::new()
        } else {
            format!(", against {}", others.join(", "))
        },
    );
    s.push_str(&format!(
        " Each flight draws {} Ah at {} C; the DOD grows from {} on the new pack to {} ({}) \
         when its life ends ({}).\n",
        output::human_number(h.charge_ah),
        output::human_number(h.c_rate),
        pct(h.first_dod),
        pct(top.last_dod),
        top.scenario,
        top.end_reason.as_str(),
    ));
    s.push_str(&reading(m));
    s.push_str(".\n");
    s
}

/// `eaplan lifetime --mission uam`.
pub fn lifetime(
    req: &Resolved,
    mission: &UamMission,
    speed_kmh: f64,
    format: Format,
    plot: Option<&std::path::Path>,
) -> Result<String, CliError> {
    let (spec, opts) = (&req.spec, &req.options);
    let h = uam_history(&req.scenario, mission, speed_kmh, opts)?.require_feasible()?;
    ea_sweep::study::uam_history_warnings(&req.scenario, &h)
        .into_iter()
        .for_each(output::warn);
    let svg = match plot {
        Some(path) => Some((
            figures::render(&Figure::single(dod_panel(&h, "", true)))?,
            path,
        )),
        None => None,
    };
    let rows: Vec<_> = h.rows().collect();
    let out = match format {
        Format::Table => {
            let mut s = history_answer(&h);
            s.push('\n');
            s.push_str(&output::table(&summaries(&h))?);
            s.push('\n');
            s.push_str(&output::table(&rows)?);
            Ok(s)
        }
        Format::Csv => output::csv(&rows),
        Format::Json => output::json_document(
            "lifetime",
            json!({
                "scenario": output::to_value(spec, "inputs.scenario")?,
                "mission": output::to_value(&req.mission, "inputs.mission")?,
                "speed_kmh": speed_kmh,
                "max_cycles": opts.max_cycles,
            }),
            vec![
                ("mission", mission_json(mission)),
                (
                    "flight",
                    json!({
                        "speed_kmh": h.speed_kmh,
                        "charge_ah": h.charge_ah,
                        "c_rate": h.c_rate,
                        "first_dod": h.first_dod,
                    }),
                ),
                ("summary", output::to_value(&summaries(&h), "summary")?),
                ("results", output::to_value(&rows, "results")?),
            ],
        ),
    };
    figures::finish(out, svg)
}
