//! The paper's figures built from command results (Paek, Kim & Raj, Figs. 2–5), for `--plot`.
//!
//! # Writing a figure (F9)
//!
//! A command renders everything before it writes anything, in two phases:
//!
//! 1. [`render`] the figure to an SVG string right after the results are computed, next to
//!    rendering the table, CSV or JSON text;
//! 2. [`commit`] it (or [`finish`] with the text output) once all output rendered without
//!    error. The file is written to a temporary file in the same directory and renamed into
//!    place, so a failure never leaves a partial, stale or orphan file, and a failed command
//!    leaves an existing figure untouched.
//!
//! Only SVG is written: [`svg_path`], the `--plot` value parser, refuses any other extension
//! (exit 2) rather than writing SVG into a `.png`.

use std::path::{Path, PathBuf};

use ea_sweep::lifetime::CycleRow;
use ea_sweep::optimize::{Objective, OptimumRow};
use ea_sweep::study::Figure as Data;
use ea_sweep::sweep::SweepRow;
use ea_sweep::uam::{GridOptimum, UamHistory};
use ea_sweep::words::{fraction_percent as pct, human_number as num};

use crate::error::CliError;
use crate::plot::{
    Figure, Layout, LegendPos, Marker, PALETTE_LEN, Panel, Series, render_svg, write_atomic,
};

/// At most this many points per line: long histories are thinned evenly (first and last kept).
const MAX_POINTS: usize = 2000;

fn thin(points: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    if points.len() <= MAX_POINTS {
        return points;
    }
    let step = points.len().div_ceil(MAX_POINTS);
    let last = *points.last().unwrap_or(&(0.0, 0.0));
    let mut out: Vec<(f64, f64)> = points.into_iter().step_by(step).collect();
    if out.last() != Some(&last) {
        out.push(last);
    }
    out
}

/// Scenario names in first-seen order.
fn names<'a>(it: impl Iterator<Item = &'a str>) -> Vec<&'a str> {
    let mut v: Vec<&str> = Vec::new();
    for n in it {
        if !v.contains(&n) {
            v.push(n);
        }
    }
    v
}

/// `--plot FILE.svg`: a path whose extension is `.svg` (any case). A raster name such as
/// `out.png` is refused: eaplan writes SVG only (convert with e.g. `rsvg-convert`).
pub fn svg_path(s: &str) -> Result<PathBuf, String> {
    let path = PathBuf::from(s);
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("svg") => Ok(path),
        _ => Err(format!(
            "eaplan writes SVG figures only: name the file FILE.svg (got \"{}\"; convert to PNG \
             with e.g. rsvg-convert)",
            crate::units::echo(s)
        )),
    }
}

/// Phase 1: renders `fig` to an SVG document (exit 2 naming `--plot` on failure).
pub fn render(fig: &Figure) -> Result<String, CliError> {
    render_svg(fig).map_err(|e| CliError::usage(format!("--plot: {e}")))
}

/// Phase 2: writes a rendered SVG to `path` atomically (temporary file + rename; exit 2 naming
/// `--plot` and the path on failure). Checks the extension again, for callers that did not
/// parse the path with [`svg_path`].
pub fn commit(svg: String, path: &Path) -> Result<(), CliError> {
    svg_path(&path.to_string_lossy()).map_err(|e| CliError::usage(format!("--plot: {e}")))?;
    write_atomic(path, svg.as_bytes()).map_err(|e| CliError::usage(format!("--plot: {e}")))
}

/// A command's last step: when its text output `out` rendered, commits the rendered `plot` (if
/// any) and returns the text for stdout; when `out` failed, writes nothing.
pub fn finish(
    out: Result<String, CliError>,
    plot: Option<(String, &Path)>,
) -> Result<String, CliError> {
    let out = out?;
    if let Some((svg, path)) = plot {
        commit(svg, path)?;
    }
    Ok(out)
}

/// Totals vs speed with each scenario's best grid speed marked (Figs. 2 and 4).
fn totals_panel(rows: &[SweepRow], objective: Objective, optima: Option<&[OptimumRow]>) -> Panel {
    let (title, y_label) = match objective {
        Objective::Endurance => ("Total lifetime endurance (Fig. 2)", "total endurance (h)"),
        Objective::Range | Objective::Flights => {
            ("Total lifetime range (Fig. 4)", "total range (km)")
        }
    };
    let value = |r: &SweepRow| match objective {
        Objective::Endurance => r.total_endurance_h,
        Objective::Range | Objective::Flights => r.total_range_km,
    };
    let mut p = Panel::new(title, "cruise speed (km/h)", y_label);
    let multi_cap = rows.iter().any(|r| r.capacity_ah != rows[0].capacity_ah);
    for name in names(rows.iter().map(|r| r.scenario.as_str())) {
        let caps: Vec<f64> = {
            let mut c: Vec<f64> = Vec::new();
            for r in rows.iter().filter(|r| r.scenario == name) {
                if !c.contains(&r.capacity_ah) {
                    c.push(r.capacity_ah);
                }
            }
            c
        };
        for cap in caps {
            let pts: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r.scenario == name && r.capacity_ah == cap)
                .map(|r| (r.speed_kmh, value(r)))
                .collect();
            let label = if multi_cap {
                format!("{name} {cap} Ah")
            } else {
                name.to_string()
            };
            match optima {
                Some(opt) => {
                    if let Some(o) = opt
                        .iter()
                        .find(|o| o.scenario == name && o.capacity_ah == cap)
                    {
                        let y = match objective {
                            Objective::Endurance => o.total_endurance_h,
                            Objective::Range | Objective::Flights => o.total_range_km,
                        };
                        p.markers.push(Marker::new(
                            o.speed_kmh,
                            y,
                            format!("{:.1} km/h", o.speed_kmh),
                        ));
                    }
                }
                None => {
                    if let Some(best) = pts.iter().copied().max_by(|a, b| a.1.total_cmp(&b.1)) {
                        p.markers
                            .push(Marker::new(best.0, best.1, format!("{:.0} km/h", best.0)));
                    }
                }
            }
            p.series.push(Series::new(label, pts));
        }
    }
    p
}

/// The figure of a study's answer (`--plot` on `lifetime`, `sweep`, `optimize`).
pub fn figure(data: &Data) -> Figure {
    match data {
        Data::Sweep(rows) => sweep_figure(rows),
        Data::Optimum {
            scan,
            optima,
            objective,
        } => optimize_figure(scan, optima, *objective),
        Data::Cycles { rows, speed_kmh } => lifetime_figure(rows, *speed_kmh),
        Data::FixedLegOptimum { optimum, history } => Figure {
            panels: vec![flights_panel(optimum), dod_panel(history, "(b) ", false)],
            layout: Layout::SideBySide,
        },
        Data::FixedLegHistory(h) => Figure::single(dod_panel(h, "", true)),
    }
}

/// Fig. 6(a): flights to end of life vs cruise speed, one line per scenario over the feasible
/// speeds, the crossovers as dashed lines and the best (scenario, speed) marked.
fn flights_panel(r: &GridOptimum) -> Panel {
    let title = match &r.mission {
        ea_model::mission::MissionSpec::FixedLeg(m) => format!(
            "(a) Flights to end of life, {} km leg, DOD ≤ {} (Fig. 6a)",
            num(m.leg_km),
            pct(m.dod_max)
        ),
        other => format!("(a) Flights to end of life, {} mission", other.kind_name()),
    };
    let mut p = Panel::new(title, "cruise speed (km/h)", "flights to end of life");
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
                format!("{} → {} at {} km/h", c.from, c.to, num(c.speed_kmh)),
            ));
        }
    }
    p.markers.push(Marker::new(
        r.best.speed_kmh,
        r.best.flights as f64,
        format!(
            "most flights: {} at {} km/h",
            r.best.scenario,
            num(r.best.speed_kmh)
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
            num(h.speed_kmh),
            num(h.mission.leg_km)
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

/// `eaplan sweep --plot`: Figs. 2 and 4 side by side.
pub fn sweep_figure(rows: &[SweepRow]) -> Figure {
    Figure {
        panels: vec![
            totals_panel(rows, Objective::Endurance, None),
            totals_panel(rows, Objective::Range, None),
        ],
        layout: Layout::SideBySide,
    }
}

/// `eaplan optimize --plot`: the objective vs speed with the optima marked.
pub fn optimize_figure(scan: &[SweepRow], optima: &[OptimumRow], objective: Objective) -> Figure {
    Figure::single(totals_panel(scan, objective, Some(optima)))
}

/// `eaplan lifetime --plot`: capacity, endurance and range history (Figs. 3 and 5), stacked.
pub fn lifetime_figure(rows: &[CycleRow], speed_kmh: f64) -> Figure {
    let mut panels = vec![
        Panel::new(
            format!("Capacity history at {speed_kmh} km/h"),
            "cycle",
            "capacity (Ah)",
        ),
        Panel::new(
            format!("Endurance history at {speed_kmh} km/h (Fig. 3)"),
            "cycle",
            "endurance per cycle (h)",
        ),
        Panel::new(
            format!("Range history at {speed_kmh} km/h (Fig. 5)"),
            "cycle",
            "range per cycle (km)",
        ),
    ];
    for name in names(rows.iter().map(|r| r.scenario.as_str())) {
        let of = |f: fn(&CycleRow) -> f64| {
            thin(
                rows.iter()
                    .filter(|r| r.scenario == name)
                    .map(|r| (r.cycle as f64, f(r)))
                    .collect(),
            )
        };
        let last = rows.iter().rfind(|r| r.scenario == name);
        panels[0]
            .series
            .push(Series::new(name, of(|r| r.capacity_ah)));
        panels[1]
            .series
            .push(Series::new(name, of(|r| r.endurance_h)));
        panels[2].series.push(Series::new(name, of(|r| r.range_km)));
        if let Some(l) = last {
            panels[0].markers.push(Marker::new(
                l.cycle as f64,
                l.capacity_ah,
                format!("{name}: {} cycles", l.cycle),
            ));
        }
    }
    Figure {
        panels,
        layout: Layout::Stacked,
    }
}

/// `eaplan discharge simulate --plot`: voltage and current vs discharged capacity (Traub Fig. 5c).
pub fn discharge_figure(rows: &[ea_model::discharge::DischargeRow], power_w: f64) -> Figure {
    let mut v = Panel::new(
        format!("Constant-power discharge at {power_w} W"),
        "discharged capacity (mAh)",
        "voltage (V)",
    );
    let mut i = Panel::new(
        format!("Current at {power_w} W"),
        "discharged capacity (mAh)",
        "current (A)",
    );
    let against_capacity = |y: fn(&ea_model::discharge::DischargeRow) -> f64| {
        thin(rows.iter().map(|r| (r.discharged_mah, y(r))).collect())
    };
    v.series
        .push(Series::new("voltage", against_capacity(|r| r.voltage_v)));
    i.series
        .push(Series::new("current", against_capacity(|r| r.current_a)));
    Figure {
        panels: vec![v, i],
        layout: Layout::SideBySide,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_svg_names_are_accepted() {
        assert!(svg_path("out.svg").is_ok());
        assert!(svg_path("dir/OUT.SVG").is_ok());
        for bad in ["out.png", "out", "out.svg.png", ".svg", "svg"] {
            let e = svg_path(bad).unwrap_err();
            assert!(e.contains("FILE.svg"), "{bad}: {e}");
        }
    }

    #[test]
    fn finish_writes_nothing_when_the_output_failed() {
        let dir = std::env::temp_dir().join(format!("eaplan-finish-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("fig.svg");
        let e = finish(
            Err(CliError::internal("table failed")),
            Some(("<svg/>".into(), &path)),
        )
        .unwrap_err();
        assert_eq!(e.code, 1);
        assert!(!path.exists());
        assert_eq!(
            finish(Ok("text".into()), Some(("<svg/>".into(), &path))).unwrap(),
            "text"
        );
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "<svg/>");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

/// The `fleet simulate --plot` figure: (a) SOH per group, one colour per group (median solid,
/// P10 and P90 across its tails dashed) and the retirement SOH in black; (b) orders,
/// deliveries and retirements per quarter ([`ea_fleet::timeline`]; installs under the
/// forecast policy, whose orders the report does not date); (c) spares on the shelf and tails
/// grounded (block mean). Every legend sits in headroom above the data.
pub fn fleet(r: &ea_fleet::FleetReport, t: &ea_fleet::timeline::Timeline) -> Figure {
    let headroom = |n: usize| 0.12 * n as f64 + 0.08;
    let mut soh = Panel::new(
        "(a) State of health per group: median, dashed P10 and P90 across its tails",
        "time (years)",
        "SOH",
    );
    let year = |d: u32| f64::from(d) / 365.0;
    for (gi, (g, _)) in t.eol_soh.iter().enumerate() {
        let pts = |f: &dyn Fn(&ea_fleet::report::SohSample) -> f64| -> Vec<(f64, f64)> {
            std::iter::once((0.0, 1.0))
                .chain(
                    r.soh_samples
                        .iter()
                        .filter(|s| &s.group == g)
                        .map(|s| (year(s.day), f(s))),
                )
                .collect()
        };
        // black (the last colour) is the threshold's
        let c = gi % (PALETTE_LEN - 1);
        soh.series
            .push(Series::new(format!("{g} median"), pts(&|s| s.median_soh)).colour(c));
        soh.series.push(
            Series::new(format!("{g} P10"), pts(&|s| s.p10_soh))
                .colour(c)
                .dashed()
                .unlabelled(),
        );
        soh.series.push(
            Series::new(format!("{g} P90"), pts(&|s| s.p90_soh))
                .colour(c)
                .dashed()
                .unlabelled(),
        );
    }
    let mut eols: Vec<f64> = t.eol_soh.iter().map(|e| e.1).collect();
    eols.sort_by(f64::total_cmp);
    eols.dedup();
    for e in eols {
        soh.series.push(
            Series::new(
                format!("retirement SOH {e:.2}"),
                vec![(0.0, e), (year(t.days), e)],
            )
            .colour(PALETTE_LEN - 1)
            .dashed(),
        );
    }
    let labelled = soh.series.iter().filter(|s| !s.unlabelled).count();
    soh.legend = LegendPos::UpperRight;
    soh.legend_headroom = headroom(labelled);
    let steps = |v: &[(u32, u64)]| -> Vec<(f64, f64)> {
        let mut pts = Vec::new();
        for (q, &(_, k)) in v.iter().enumerate() {
            pts.push((q as f64 / 4.0, k as f64));
            pts.push(((q as f64 + 1.0) / 4.0, k as f64));
        }
        pts
    };
    let mut cal = Panel::new(
        format!(
            "(b) Packs per quarter ({}{})",
            t.policy,
            t.lead_time_days
                .map(|l| format!(", lead time {l} days"))
                .unwrap_or_default()
        ),
        "time (years)",
        "packs per quarter",
    );
    let q: Vec<_> = t.quarters.iter().collect();
    type Get = fn(&ea_fleet::timeline::Quarter) -> u64;
    let per: [(&str, Get); 3] = [
        ("orders", |q| q.orders),
        ("deliveries", |q| q.deliveries),
        ("retirements", |q| q.retirements),
    ];
    let series: Vec<(&str, Vec<(u32, u64)>)> = per
        .iter()
        .map(|(name, f)| (*name, q.iter().map(|q| (q.quarter, f(q))).collect()))
        .collect();
    for (i, (name, v)) in series.iter().enumerate() {
        let s = Series::new(*name, steps(v)).colour(i);
        cal.series.push(if i == 1 { s.dashed() } else { s });
    }
    cal.legend = LegendPos::UpperRight;
    cal.legend_headroom = headroom(series.len());
    let mut pool = Panel::new(
        "(c) Spares on the shelf and tails grounded",
        "time (years)",
        "packs / tails",
    );
    let block = |f: &dyn Fn(&ea_fleet::timeline::BlockSample) -> f64| -> Vec<(f64, f64)> {
        let mut pts = Vec::new();
        let mut x0 = 0.0;
        for b in &t.blocks {
            pts.push((x0, f(b)));
            pts.push((year(b.day), f(b)));
            x0 = year(b.day);
        }
        pts
    };
    if t.blocks.iter().all(|b| b.spares_on_shelf.is_some()) && !t.blocks.is_empty() {
        pool.series.push(
            Series::new(
                "spares on the shelf (packs)",
                block(&|b| b.spares_on_shelf.unwrap_or(0) as f64),
            )
            .colour(0),
        );
    }
    pool.series.push(
        Series::new(
            "tails grounded (block mean)",
            block(&|b| b.grounded_tail_days as f64 / f64::from(b.block_days.max(1))),
        )
        .colour(1)
        .dashed(),
    );
    pool.legend = LegendPos::UpperRight;
    pool.legend_headroom = headroom(pool.series.len());
    Figure {
        panels: vec![soh, cal, pool],
        layout: Layout::Stacked,
    }
}

#[cfg(test)]
mod fleet_tests {
    use super::*;

    /// The faults of the old figure, each a check: nine groups' lines in as many colours (a
    /// group's P10/P90 in its median's, out of the legend), the retirement SOH drawn, legends
    /// in headroom above the data, and a panel with the tails grounded.
    #[test]
    fn the_fleet_figure_tells_groups_apart_and_shows_the_grounded_tails() {
        let mut text = ea_fleet::EXAMPLE_TOML.to_string();
        // six more groups: eight in all, each its own colour
        for i in 0..6 {
            text.push_str(&format!(
                "\n[[group]]\nname = \"extra{i}\"\ntails = 1\nbattery = \"linear\"\nflights = [{{ route = \"hop\", per_day = 2 }}]\n"
            ));
        }
        let spec = ea_fleet::FleetSpec::from_toml(&text, "t.toml").unwrap();
        let r = ea_fleet::simulate(&spec).unwrap();
        let t = ea_fleet::timeline::timeline(&spec, &r).unwrap();
        let f = fleet(&r, &t);
        assert_eq!(f.panels.len(), 3);
        let soh = &f.panels[0];
        let medians: Vec<_> = soh
            .series
            .iter()
            .filter(|s| s.name.ends_with(" median"))
            .collect();
        assert_eq!(medians.len(), 8);
        let mut colours: Vec<usize> = medians.iter().map(|s| s.colour.unwrap()).collect();
        colours.sort();
        colours.dedup();
        // six colours besides black: eight groups share no colour with their neighbours
        assert_eq!(colours.len(), PALETTE_LEN - 1);
        for w in medians.windows(2) {
            assert_ne!(w[0].colour, w[1].colour);
        }
        for s in soh
            .series
            .iter()
            .filter(|s| s.name.ends_with("P10") || s.name.ends_with("P90"))
        {
            assert!(s.unlabelled && s.dashed);
            let g = s.name.rsplit_once(' ').unwrap().0;
            let m = medians
                .iter()
                .find(|m| m.name == format!("{g} median"))
                .unwrap();
            assert_eq!(s.colour, m.colour);
        }
        assert!(
            soh.series
                .iter()
                .any(|s| s.name.starts_with("retirement SOH"))
        );
        for p in &f.panels {
            assert!(
                p.legend_headroom > 0.0 && p.legend == LegendPos::UpperRight,
                "{}",
                p.title
            );
        }
        assert!(
            f.panels[2]
                .series
                .iter()
                .any(|s| s.name.starts_with("tails grounded"))
        );
        // the whole figure renders
        let svg = render_svg(&f).unwrap();
        assert!(svg.contains("tails grounded"));
    }
}
