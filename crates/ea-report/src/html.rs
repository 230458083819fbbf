//! The page: sections of the [crate docs](crate).

use std::fmt::Write as _;

use ea_fleet::report::FleetReport;
use serde_json::Value;

use crate::chart::{BLACK, BLUE, Chart, GREEN, ORANGE, PURPLE, SKY, Swatch, VERMILLION, esc};
use crate::{PlanRun, Report, VERSION};

/// `n` with thin-space thousands separators.
pub fn thousands(n: i64) -> String {
    let s = n.unsigned_abs().to_string();
    let mut o = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            o.push('\u{2009}');
        }
        o.push(c);
    }
    if n < 0 { format!("−{o}") } else { o }
}

/// A number for people: four significant digits below 1000, whole with separators above.
pub fn num(x: f64) -> String {
    if !x.is_finite() {
        return "—".into();
    }
    if x.abs() >= 1000.0 {
        return thousands(x.round() as i64);
    }
    if x == 0.0 {
        return "0".into();
    }
    let digits = (3 - x.abs().log10().floor() as i32).clamp(0, 6) as usize;
    let s = format!("{x:.digits$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    s.replace('-', "−")
}

/// `<span data-key data-value>text</span>`: a number the JSON also has.
fn keyed(key: &str, value: f64, text: &str) -> String {
    format!(
        "<span data-key=\"{}\" data-value=\"{value}\">{}</span>",
        esc(key),
        esc(text)
    )
}

/// The fill of the blocks in which some pack flew beyond its `[[fade]]` data (light grey: it
/// reads in greyscale and under every colour blindness, behind the data).
const ENVELOPE_FILL: &str = "#e4e4e4";

const PALETTE: [(&str, &str); 6] = [
    (BLUE, ""),
    (VERMILLION, "7 3"),
    (GREEN, "2 2"),
    (PURPLE, "9 3 2 3"),
    (ORANGE, "4 4"),
    (SKY, "1 3"),
];

/// The answer in one sentence.
pub fn headline(p: &PlanRun) -> String {
    let s = &p.report.summary;
    let years = s.days / 365;
    let cost = match s.cost_per_km_usd {
        Some(k) => format!("a flight-km costs {} USD", num(k)),
        None => format!(
            "a flight costs {} USD (no cost per km: the fleet flies 0 km)",
            num(s.cost_per_flight_usd)
        ),
    };
    let lost = if s.flights_lost == 0 {
        "no flight is lost to a stock-out".to_string()
    } else {
        format!(
            "{} flights ({} %) are lost to stock-outs",
            thousands(s.flights_lost as i64),
            num(100.0 * s.flights_lost as f64 / (s.flights + s.flights_lost) as f64)
        )
    };
    format!(
        "Over {years} years the {} tails fly {} flights and the fleet buys {} packs; {cost}; {lost}.",
        thousands(s.tails as i64),
        thousands(s.flights as i64),
        thousands(s.packs_bought as i64),
    )
}

const STYLE: &str = "\
:root{color-scheme:light}\
body{font:15px/1.45 system-ui,-apple-system,'Segoe UI',Roboto,'Helvetica Neue',Arial,sans-serif;\
color:#111;background:#fff;margin:0 auto;max-width:1040px;padding:16px 24px}\
h1{font-size:24px;margin:4px 0 8px}h2{font-size:19px;margin:22px 0 6px;border-bottom:2px solid #333}\
h3{font-size:16px;margin:12px 0 4px}\
#headline{font-size:18px;font-weight:600;margin:6px 0 12px}\
.cards{display:flex;flex-wrap:wrap;gap:10px;margin:8px 0}\
.card{border:1px solid #888;border-radius:6px;padding:8px 12px;min-width:150px}\
.card .v{font-size:21px;font-weight:700}.card .k,.card .b{font-size:13px;color:#333}\
.warnings{border:2px solid #D55E00;background:#fff4ec;padding:8px 14px;border-radius:6px}\
.warnings.none{border-color:#009E73;background:#eefaf5}\
.warnings ul{margin:4px 0;padding-left:20px}\
table{border-collapse:collapse;margin:6px 0;font-size:13px}\
th,td{border:1px solid #bbb;padding:3px 7px;text-align:left;vertical-align:top}\
td.n{text-align:right;font-variant-numeric:tabular-nums}th{background:#eee}\
.up{background:#fde0cc;font-weight:700}.down{background:#d8efe6;font-weight:700}\
svg.chart{width:100%;height:auto;display:block;margin:4px 0 10px}\
svg text{font-family:inherit}.tick{font-size:12px;fill:#222}.label{font-size:13px;fill:#111}\
.legend{font-size:13px;fill:#111}.note{font-size:12px;fill:#111}\
.grid{stroke:#ddd;stroke-width:1}.axis{stroke:#333;stroke-width:1}\
.small{font-size:13px;color:#333}section{break-inside:avoid-page}\
.chartbox{break-inside:avoid}\
@page{size:A4;margin:12mm}\
@media print{body{max-width:none;padding:0;font-size:11pt}h2{break-after:avoid}}";

/// The page.
pub fn page(r: &Report) -> String {
    let mut o = String::with_capacity(64 * 1024);
    let title = format!("eaplan fleet report: {}", r.a.file.name);
    let _ = write!(
        o,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"/>\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"/>\
         <meta name=\"generator\" content=\"eaplan {VERSION}\"/>\
         <title>{}</title><style>{STYLE}</style></head><body>\n",
        esc(&title)
    );
    let _ = writeln!(o, "<h1>Fleet report: {}</h1>", esc(&r.a.file.name));
    answer(&mut o, r);
    soh(&mut o, &r.a);
    calendar(&mut o, &r.a);
    costs(&mut o, &r.a);
    inputs(&mut o, r);
    if let Some((b, c)) = &r.b {
        compare(&mut o, &r.a, b, c);
    }
    o.push_str("</body></html>\n");
    o
}

fn answer(o: &mut String, r: &Report) {
    let p = &r.a;
    let s = &p.report.summary;
    let _ = write!(
        o,
        "<section id=\"answer\"><h2>1. The answer</h2><p id=\"headline\">{}</p><div class=\"cards\">",
        esc(&headline(p))
    );
    let band = |metric: &str, unit: &str| -> String {
        match p.bands.as_ref().and_then(|b| b.bands("fleet", metric)) {
            Some(b) => format!(
                "<div class=\"b\">P10–P90 over {} draws: {}–{} {unit}</div>",
                p.bands.as_ref().map_or(0, |b| b.draws),
                keyed(&format!("bands.{metric}.p10"), b.p10, &num(b.p10)),
                keyed(&format!("bands.{metric}.p90"), b.p90, &num(b.p90)),
            ),
            None => String::new(),
        }
    };
    let mut card = |label: &str, key: &str, v: f64, unit: &str, metric: Option<&str>| {
        let unit = if v == 1.0 && unit.ends_with('s') {
            &unit[..unit.len() - 1]
        } else {
            unit
        };
        let _ = write!(
            o,
            "<div class=\"card\"><div class=\"k\">{}</div><div class=\"v\">{} {}</div>{}</div>",
            esc(label),
            keyed(key, v, &num(v)),
            esc(unit),
            metric.map(|m| band(m, unit)).unwrap_or_default()
        );
    };
    card(
        "Packs bought",
        "summary.packs_bought",
        s.packs_bought as f64,
        "packs",
        Some("packs_bought"),
    );
    let spares = p.file.spec.spares.as_ref().map_or(0, |sp| sp.initial);
    card(
        "Initial spares per pack type",
        "inputs.spares.initial",
        f64::from(spares),
        "packs",
        None,
    );
    match s.cost_per_km_usd {
        Some(k) => card(
            "Cost per km",
            "summary.cost_per_km_usd",
            k,
            "USD/km",
            Some("cost_per_km_usd"),
        ),
        None => card(
            "Cost per flight",
            "summary.cost_per_flight_usd",
            s.cost_per_flight_usd,
            "USD",
            Some("cost_per_flight_usd"),
        ),
    }
    card(
        "Flights lost to stock-outs",
        "summary.flights_lost",
        s.flights_lost as f64,
        "flights",
        Some("flights_lost"),
    );
    if p.file.spec.cost.discount_rate > 0.0 {
        card(
            &format!(
                "NPV at {} %/year",
                num(100.0 * p.file.spec.cost.discount_rate)
            ),
            "summary.npv_usd",
            s.npv_usd,
            "USD",
            None,
        );
    }
    card(
        "Total cost (undiscounted)",
        "summary.cost_usd",
        s.cost_usd,
        "USD",
        None,
    );
    o.push_str("</div>");
    if let Some(d) = &r.draws {
        let _ = write!(
            o,
            "<p class=\"small\">Bands: {} Monte Carlo draws of the file's uncertainty tables \
             and pack-to-pack variation, seed {}; P(no flight lost) = {}.</p>",
            d.count,
            d.seed,
            p.bands
                .as_ref()
                .and_then(|b| b.probability("no_flight_lost"))
                .map_or("—".into(), num)
        );
    }
    let w = r.warnings();
    if w.is_empty() {
        o.push_str(
            "<div class=\"warnings none\" id=\"warnings\"><strong>Warnings:</strong> none: no \
             cap, bound or validity envelope was hit.</div>",
        );
    } else {
        let _ = write!(
            o,
            "<div class=\"warnings\" id=\"warnings\"><strong>Warnings ({}):</strong><ul>",
            w.len()
        );
        for x in &w {
            let _ = write!(o, "<li>{}</li>", esc(x));
        }
        o.push_str("</ul></div>");
    }
    o.push_str("</section>\n");
}

fn soh(o: &mut String, p: &PlanRun) {
    let r = &p.report;
    let years = f64::from(r.summary.days) / 365.0;
    o.push_str(
        "<section id=\"soh\"><h2>2. State of health over time, per group</h2><p class=\"small\">\
         Median SOH over the group's tails with a pack in service, at the end of every 73-day \
         block (the chart's solid or dashed line); the shaded band spans P10–P90 across those \
         tails, the thin dotted lines the \
         lowest and the highest tail. A pack retires below the dashed \
         line (its end-of-life SOH, or higher where a route's charge would exceed dod_max). \
         A grey span marks the blocks in which some tail flew a pack past the last flight of the \
         data its [[fade]] block was fitted on (envelope.flights): there the SOH is the law's \
         extrapolation.</p>",
    );
    let lo = r
        .soh_samples
        .iter()
        .map(|s| s.min_soh)
        .chain(p.timeline.eol_soh.iter().map(|e| e.1))
        .fold(1.0f64, f64::min);
    let y0 = ((lo - 0.05) * 20.0).floor() / 20.0;
    for (gi, (g, eol)) in p.timeline.eol_soh.iter().enumerate() {
        let s: Vec<_> = r.soh_samples.iter().filter(|s| &s.group == g).collect();
        let xs: Vec<f64> = s.iter().map(|s| f64::from(s.day) / 365.0).collect();
        let pct = |v: f64| 100.0 * v;
        let mut c = Chart::new(
            &format!("soh {g}"),
            230.0,
            (0.0, years),
            (pct(y0.max(0.0)), 100.0),
            "time, years",
            "SOH, %",
        );
        let (colour, dash) = PALETTE[gi % PALETTE.len()];
        // the blocks in which some pack flew beyond its [[fade]] data: the law's extrapolation
        let last = p.timeline.last_data_flight.get(gi).copied().flatten();
        let mut spans: Vec<(f64, f64, u64)> = Vec::new();
        let mut prev = 0.0;
        for (x, n) in xs
            .iter()
            .zip(s.iter().map(|s| s.packs_beyond_data.unwrap_or(0)))
        {
            if n > 0 {
                match spans.last_mut() {
                    Some(sp) if sp.1 == prev => {
                        sp.1 = *x;
                        sp.2 = sp.2.max(n);
                    }
                    _ => spans.push((prev, *x, n)),
                }
            }
            prev = *x;
        }
        if let (Some(hi), false) = (last, spans.is_empty()) {
            let what = format!("beyond the fitted data ({} flights)", num(hi));
            c.legend(
                "beyond fit data",
                Swatch::Fill {
                    fill: ENVELOPE_FILL,
                    stroke: "none",
                },
            );
            for &(a, b, n) in &spans {
                c.vspan(
                    a,
                    b,
                    ENVELOPE_FILL,
                    &format!("{g}: up to {n} tails fly a pack {what}"),
                );
            }
        }
        c.legend("median", Swatch::Line { colour, dash });
        c.legend(
            "P10–P90",
            Swatch::Fill {
                fill: colour,
                stroke: "none",
            },
        );
        c.legend(
            "lowest / highest",
            Swatch::Line {
                colour: "#555555",
                dash: "1 2",
            },
        );
        c.legend(
            "retirement SOH",
            Swatch::Line {
                colour: BLACK,
                dash: "2 3",
            },
        );
        c.band(
            &xs,
            &s.iter().map(|s| pct(s.p10_soh)).collect::<Vec<_>>(),
            &s.iter().map(|s| pct(s.p90_soh)).collect::<Vec<_>>(),
            colour,
            &format!("{g}: P10–P90 SOH across tails"),
        );
        type Of = fn(&ea_fleet::report::SohSample) -> f64;
        let lowest: Of = |s| s.min_soh;
        let highest: Of = |s| s.max_soh;
        for (f, what) in [(lowest, "lowest"), (highest, "highest")] {
            let pts: Vec<(f64, f64)> = xs.iter().zip(&s).map(|(&x, s)| (x, pct(f(s)))).collect();
            c.line_thin(&pts, "#555555", "1 2", &format!("{g}: {what} SOH"));
        }
        let med: Vec<(f64, f64)> = xs
            .iter()
            .zip(&s)
            .map(|(&x, s)| (x, pct(s.median_soh)))
            .collect();
        c.line(&med, colour, dash, &format!("{g}: median SOH"));
        c.hline(
            pct(*eol),
            BLACK,
            &format!("retires below {} %", num(pct(*eol))),
        );
        let _ = write!(
            o,
            "<div class=\"chartbox\"><h3>Group {}</h3>{}</div>",
            esc(g),
            c.finish()
        );
    }
    let env: Vec<&String> = r
        .warnings
        .iter()
        // the wording of ea_sweep's envelope warnings (a law's or a charge term's data range)
        .filter(|w| w.contains("was fitted on"))
        .collect();
    if env.is_empty() {
        o.push_str(
            "<p class=\"small\">Validity envelope: every pack and route stayed inside the data \
             range of its [[fade]] block (or the block gives none).</p>",
        );
    } else {
        o.push_str("<p class=\"small\"><strong>Outside the validity envelope:</strong> ");
        for w in env {
            let _ = write!(o, "{} ", esc(w));
        }
        o.push_str("</p>");
    }
    o.push_str("</section>\n");
}

fn calendar(o: &mut String, p: &PlanRun) {
    let t = &p.timeline;
    let years = f64::from(t.days) / 365.0;
    o.push_str("<section id=\"calendar\"><h2>3. Replacement and purchase calendar</h2>");
    let lead = match t.lead_time_days {
        Some(l) => format!("lead time {l} days"),
        None => "no [spares]: a new pack is there the moment it is needed".into(),
    };
    let _ = write!(
        o,
        "<p class=\"small\">Packs per quarter (91.25 days), policy {}; {}. Quarter 1 holds \
         the day-1 purchases (one pack per tail and the initial spares).</p>",
        esc(t.policy),
        esc(&lead)
    );
    type Get = fn(&ea_fleet::timeline::Quarter) -> u64;
    let series: Vec<(&str, Get, &str, &str)> = vec![
        ("orders", |q| q.orders, BLUE, BLUE),
        ("deliveries", |q| q.deliveries, "url(#hatch)", ORANGE),
        ("retirements", |q| q.retirements, "#333333", BLACK),
    ];
    let ymax = t
        .quarters
        .iter()
        .flat_map(|q| series.iter().map(move |s| (s.1)(q)))
        .max()
        .unwrap_or(0)
        .max(1) as f64;
    let mut c = Chart::new(
        "calendar bars",
        250.0,
        (0.0, years),
        (0.0, ymax * 1.15),
        "time, years (quarters)",
        "packs per quarter",
    );
    for (label, _, fill, stroke) in &series {
        c.legend(label, Swatch::Fill { fill, stroke });
    }
    let qw = 0.25;
    let bw = qw * 0.8 / series.len() as f64;
    for (qi, q) in t.quarters.iter().enumerate() {
        let x = qi as f64 * qw + qw * 0.1;
        for (k, (label, get, fill, stroke)) in series.iter().enumerate() {
            let v = get(q) as f64;
            if v > 0.0 {
                c.bar(
                    x + k as f64 * bw,
                    x + (k as f64 + 1.0) * bw,
                    0.0,
                    v,
                    fill,
                    stroke,
                    &format!("quarter {}: {} {label}", q.quarter, v),
                );
            }
        }
    }
    if let Some(l) = t.lead_time_days.filter(|&l| l > 0) {
        let (x0, x1) = (c.px(0.0), c.px(f64::from(l) / 365.0));
        let y = c.top() + 6.0;
        c.raw(&format!(
            "<path class=\"mark\" d=\"M{x0:.1},{:.1}V{:.1}M{x0:.1},{y:.1}H{x1:.1}M{x1:.1},{:.1}V{:.1}\" \
             stroke=\"#000\" stroke-width=\"1.5\" fill=\"none\"><title>lead time</title></path>\
             <text class=\"note\" x=\"{:.1}\" y=\"{:.1}\">lead time {l} d (order → delivery)</text>",
            y - 4.0,
            y + 4.0,
            y - 4.0,
            y + 4.0,
            x1 + 4.0,
            y + 4.0
        ));
    }
    let _ = write!(o, "<div class=\"chartbox\">{}</div>", c.finish());
    calendar_lines(o, p, years);
    year_table(o, p);
    o.push_str("</section>\n");
}

/// The chart of spares on the shelf and grounded tails over the horizon, block by block.
fn calendar_lines(o: &mut String, p: &PlanRun, years: f64) {
    let t = &p.timeline;
    let shelf: Vec<(f64, f64)> = t
        .blocks
        .iter()
        .filter_map(|b| {
            b.spares_on_shelf
                .map(|s| (f64::from(b.day) / 365.0, s as f64))
        })
        .collect();
    let grounded: Vec<(f64, f64)> = t
        .blocks
        .iter()
        .map(|b| {
            (
                f64::from(b.day) / 365.0,
                b.grounded_tail_days as f64 / f64::from(b.block_days.max(1)),
            )
        })
        .collect();
    let ymax = shelf
        .iter()
        .chain(&grounded)
        .map(|p| p.1)
        .fold(1.0f64, f64::max);
    let mut c = Chart::new(
        "calendar lines",
        230.0,
        (0.0, years),
        (0.0, ymax * 1.15),
        "time, years",
        "packs / tails",
    );
    if !shelf.is_empty() {
        c.legend(
            "spares on the shelf (end of block), packs",
            Swatch::Line {
                colour: BLUE,
                dash: "",
            },
        );
    }
    c.legend(
        "tails grounded (block mean), tails",
        Swatch::Line {
            colour: VERMILLION,
            dash: "7 3",
        },
    );
    // steps: a block's value holds over the block
    let steps = |pts: &[(f64, f64)]| -> Vec<(f64, f64)> {
        let mut v = Vec::new();
        let mut x0 = 0.0;
        for &(x, y) in pts {
            v.push((x0, y));
            v.push((x, y));
            x0 = x;
        }
        v
    };
    c.line(&steps(&shelf), BLUE, "", "spares on the shelf");
    c.line(&steps(&grounded), VERMILLION, "7 3", "tails grounded");
    let _ = write!(o, "<div class=\"chartbox\">{}</div>", c.finish());
}

/// The table of orders, deliveries, installs, retirements, lost flights and cost per year.
fn year_table(o: &mut String, p: &PlanRun) {
    o.push_str(
        "<table id=\"years\"><tr><th>year</th><th>orders, packs</th><th>deliveries, packs</th>\
                <th>installs, packs</th><th>retirements, packs</th><th>flights lost</th>\
                <th>cost, USD</th></tr>",
    );
    for (i, y) in p.report.per_year.iter().enumerate() {
        let k = |f: &str, v: f64| {
            format!(
                "<td class=\"n\">{}</td>",
                keyed(&format!("per_year[{i}].{f}"), v, &num(v))
            )
        };
        let _ = write!(
            o,
            "<tr><td>{}</td>{}{}{}{}{}{}</tr>",
            y.year,
            k("orders", y.orders as f64),
            k("deliveries", y.deliveries as f64),
            k("replacements", y.replacements as f64),
            k("retirements", y.retirements as f64),
            k("flights_lost", y.flights_lost as f64),
            k("cost_usd", y.cost_usd)
        );
    }
    o.push_str("</table>");
}

fn costs(o: &mut String, p: &PlanRun) {
    let r: &FleetReport = &p.report;
    let s = &r.summary;
    let c = &r.cost_split;
    let (per, unit, key) = match s.cost_per_km_usd {
        Some(_) => (s.distance_km, "USD/km", "summary.cost_per_km_usd"),
        None => (
            s.flights as f64,
            "USD per flight",
            "summary.cost_per_flight_usd",
        ),
    };
    o.push_str("<section id=\"costs\"><h2>4. Where the money goes</h2>");
    let mut steps: Vec<(&str, &str, f64)> = vec![
        ("battery", "cost_split.battery_usd", c.battery_usd),
        ("energy", "cost_split.energy_usd", c.energy_usd),
        ("aircraft time", "cost_split.time_usd", c.time_usd),
        ("swaps", "cost_split.swaps_usd", c.swaps_usd),
    ];
    if c.lost_usd > 0.0 {
        steps.push(("lost flights", "cost_split.lost_usd", c.lost_usd));
    }
    steps.push((
        "less residual value",
        "cost_split.residual_value_usd",
        -c.residual_value_usd,
    ));
    let total = steps.iter().map(|x| x.2).sum::<f64>() / per;
    let top = steps
        .iter()
        .scan(0.0, |acc, x| {
            *acc += x.2 / per;
            Some(*acc)
        })
        .fold(0.0f64, f64::max);
    let n = steps.len() as f64 + 1.0;
    let mut ch = Chart::new(
        "cost waterfall",
        260.0,
        (0.0, n),
        (0.0, top * 1.18),
        "cost element",
        unit,
    );
    ch.legend(
        "adds to the cost",
        Swatch::Fill {
            fill: BLUE,
            stroke: BLUE,
        },
    );
    ch.legend(
        "credited (residual value)",
        Swatch::Fill {
            fill: "url(#hatch)",
            stroke: ORANGE,
        },
    );
    ch.legend(
        "net cost",
        Swatch::Fill {
            fill: "#333333",
            stroke: BLACK,
        },
    );
    let mut acc = 0.0;
    for (i, (label, _, v)) in steps.iter().enumerate() {
        let v = v / per;
        let (fill, stroke) = if v < 0.0 {
            ("url(#hatch)", ORANGE)
        } else {
            (BLUE, BLUE)
        };
        let x = i as f64;
        ch.bar(
            x + 0.15,
            x + 0.85,
            acc,
            acc + v,
            fill,
            stroke,
            &format!("{label}: {} {unit}", num(v)),
        );
        ch.text(x + 0.5, acc.max(acc + v), 4.0, "middle", &num(v));
        ch.text(x + 0.5, 0.0, -30.0, "middle", label);
        acc += v;
    }
    let x = n - 1.0;
    ch.bar(
        x + 0.15,
        x + 0.85,
        0.0,
        total,
        "#333333",
        BLACK,
        &format!("net: {} {unit}", num(total)),
    );
    ch.text(x + 0.5, total, 4.0, "middle", &num(total));
    ch.text(x + 0.5, 0.0, -30.0, "middle", "= net cost");
    let net = match s.cost_per_km_usd {
        Some(k) => k,
        None => s.cost_per_flight_usd,
    };
    let _ = write!(
        o,
        "<p>Net cost {} {unit}: the cost of the horizon less the value left at its end, over \
         {} {}.</p><div class=\"chartbox\">{}</div>",
        keyed(key, net, &num(net)),
        num(per),
        if s.cost_per_km_usd.is_some() {
            "km flown"
        } else {
            "flights flown"
        },
        ch.finish()
    );
    o.push_str("<table id=\"split\"><tr><th>element</th><th>USD</th></tr>");
    for (label, key, v) in &steps {
        let v = if key.ends_with("residual_value_usd") {
            -v
        } else {
            *v
        };
        let _ = write!(
            o,
            "<tr><td>{}</td><td class=\"n\">{}</td></tr>",
            esc(label),
            keyed(key, v, &num(v))
        );
    }
    o.push_str("</table>");
    group_and_route_tables(o, r);
    o.push_str("</section>\n");
}

/// The tables of cost per group and per route, each value keyed to its JSON path.
fn group_and_route_tables(o: &mut String, r: &FleetReport) {
    let opt = |key: String, v: Option<f64>| match v {
        Some(x) => format!("<td class=\"n\">{}</td>", keyed(&key, x, &num(x))),
        None => "<td>none (0 km)</td>".into(),
    };
    o.push_str(
        "<h3>Per group</h3><table id=\"groups\"><tr><th>group</th><th>battery</th>\
                <th>tails</th><th>flights</th><th>packs bought</th><th>cost, USD</th>\
                <th>cost per km, USD/km</th></tr>",
    );
    for (i, g) in r.groups.iter().enumerate() {
        let _ = write!(
            o,
            "<tr><td>{}</td><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td>\
             <td class=\"n\">{}</td><td class=\"n\">{}</td>{}</tr>",
            esc(&g.group),
            esc(&g.battery),
            g.tails,
            keyed(
                &format!("groups[{i}].flights"),
                g.flights as f64,
                &num(g.flights as f64)
            ),
            keyed(
                &format!("groups[{i}].packs_bought"),
                g.packs_bought as f64,
                &num(g.packs_bought as f64)
            ),
            keyed(
                &format!("groups[{i}].cost_usd"),
                g.cost_usd,
                &num(g.cost_usd)
            ),
            opt(format!("groups[{i}].cost_per_km_usd"), g.cost_per_km_usd)
        );
    }
    o.push_str(
        "</table><h3>Per route</h3><table id=\"routes\"><tr><th>route</th><th>flights</th>\
                <th>distance, km</th><th>net cost, USD</th><th>cost per km, USD/km</th></tr>",
    );
    for (i, x) in r.routes.iter().enumerate() {
        let _ = write!(
            o,
            "<tr><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td>{}</tr>",
            esc(&x.route),
            keyed(
                &format!("routes[{i}].flights"),
                x.flights as f64,
                &num(x.flights as f64)
            ),
            keyed(
                &format!("routes[{i}].distance_km"),
                x.distance_km,
                &num(x.distance_km)
            ),
            keyed(
                &format!("routes[{i}].net_cost_usd"),
                x.net_cost_usd,
                &num(x.net_cost_usd)
            ),
            opt(format!("routes[{i}].cost_per_km_usd"), x.cost_per_km_usd)
        );
    }
    o.push_str("</table>");
}

/// The row class of a B − A difference: `up` for a rise, `down` for a fall, none for no change
/// or none defined.
fn change_class(difference: Option<f64>) -> &'static str {
    match difference {
        Some(d) if d > 0.0 => " class=\"up\"",
        Some(d) if d < 0.0 => " class=\"down\"",
        _ => "",
    }
}

fn compare(o: &mut String, a: &PlanRun, b: &PlanRun, c: &ea_fleet::compare::Comparison) {
    let _ = write!(
        o,
        "<section id=\"compare\"><h2>6. Plan A and plan B</h2><p>Plan A: {}<br/>Plan B: {}</p>\
         <p class=\"small\">Plan B: {}</p>\
         <table id=\"compare-headline\"><tr><th>figure</th><th>plan A</th><th>plan B</th>\
         <th>B − A</th><th>change</th></tr>",
        esc(&a.file.name),
        esc(&b.file.name),
        esc(&headline(b))
    );
    let cell = |key: String, v: Option<f64>| match v {
        Some(x) => format!("<td class=\"n\">{}</td>", keyed(&key, x, &num(x))),
        None => "<td>not defined</td>".into(),
    };
    for (i, h) in c.headline.iter().enumerate() {
        let class = change_class(h.difference);
        let _ = write!(
            o,
            "<tr{class}><td>{}</td>{}{}{}<td class=\"n\">{}</td></tr>",
            esc(h.metric),
            cell(format!("headline[{i}].a"), h.a),
            cell(format!("headline[{i}].b"), h.b),
            cell(format!("headline[{i}].difference"), h.difference),
            h.change_pct
                .map(|p| format!("{}{} %", if p > 0.0 { "+" } else { "" }, num(p)))
                .unwrap_or_default()
        );
    }
    o.push_str(
        "</table><p class=\"small\">Shaded: B is higher (orange) or lower (green) than A.</p>",
    );
    let years = c.per_year.len() as f64;
    let ymax = c
        .per_year
        .iter()
        .flat_map(|y| [y.a_cost_usd, y.b_cost_usd])
        .flatten()
        .fold(1.0f64, f64::max);
    let mut ch = Chart::new(
        "compare years",
        240.0,
        (0.5, years + 0.5),
        (0.0, ymax * 1.15 / 1000.0),
        "year",
        "cost per year, thousand USD",
    );
    ch.legend(
        "plan A",
        Swatch::Fill {
            fill: BLUE,
            stroke: BLUE,
        },
    );
    ch.legend(
        "plan B",
        Swatch::Fill {
            fill: "url(#hatch)",
            stroke: ORANGE,
        },
    );
    for y in &c.per_year {
        let x = f64::from(y.year);
        if let Some(v) = y.a_cost_usd {
            ch.bar(
                x - 0.38,
                x,
                0.0,
                v / 1000.0,
                BLUE,
                BLUE,
                &format!("year {}: A {} USD", y.year, num(v)),
            );
        }
        if let Some(v) = y.b_cost_usd {
            ch.bar(
                x,
                x + 0.38,
                0.0,
                v / 1000.0,
                "url(#hatch)",
                ORANGE,
                &format!("year {}: B {} USD", y.year, num(v)),
            );
        }
    }
    let _ = write!(o, "<div class=\"chartbox\">{}</div>", ch.finish());
    o.push_str(
        "<table id=\"compare-years\"><tr><th>year</th><th>A cost, USD</th><th>B cost, USD</th>\
                <th>B − A, USD</th><th>A orders, packs</th><th>B orders, packs</th></tr>",
    );
    for (i, y) in c.per_year.iter().enumerate() {
        let class = change_class(y.cost_difference_usd);
        let _ = write!(
            o,
            "<tr{class}><td>{}</td>{}{}{}{}{}</tr>",
            y.year,
            cell(format!("per_year[{i}].a_cost_usd"), y.a_cost_usd),
            cell(format!("per_year[{i}].b_cost_usd"), y.b_cost_usd),
            cell(
                format!("per_year[{i}].cost_difference_usd"),
                y.cost_difference_usd
            ),
            cell(
                format!("per_year[{i}].a_orders"),
                y.a_orders.map(|v| v as f64)
            ),
            cell(
                format!("per_year[{i}].b_orders"),
                y.b_orders.map(|v| v as f64)
            ),
        );
    }
    o.push_str("</table></section>\n");
}

/// A JSON value in a cell: a scalar as it is, a table as compact JSON.
fn cell_text(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        Value::Null => String::new(),
        Value::Number(n) => n.to_string(),
        Value::Bool(b) => b.to_string(),
        other => other.to_string(),
    }
}

fn inputs(o: &mut String, r: &Report) {
    o.push_str("<section id=\"inputs\"><h2>5. Inputs</h2>");
    let plans: Vec<(&str, &PlanRun)> = match &r.b {
        Some((b, _)) => vec![("Plan A", &r.a), ("Plan B", b)],
        None => vec![("", &r.a)],
    };
    for (label, p) in plans {
        let _ = write!(
            o,
            "<h3>{}{}</h3><table class=\"provenance\"><tr><th>fleet file</th><td>{}</td></tr>\
             <tr><th>SHA-256</th><td><code class=\"sha256\">{}</code></td></tr>\
             <tr><th>eaplan</th><td class=\"version\">{VERSION}</td></tr>{}</table>",
            if label.is_empty() { "" } else { label },
            if label.is_empty() {
                "The fleet file"
            } else {
                ": the fleet file"
            },
            esc(&p.file.name),
            p.file.sha256(),
            match &r.draws {
                Some(d) => format!(
                    "<tr><th>draws</th><td>{} (seed {})</td></tr>",
                    d.count, d.seed
                ),
                None => "<tr><th>draws</th><td>none (the nominal fleet only)</td></tr>".into(),
            }
        );
        let Ok(Value::Object(spec)) = serde_json::to_value(&p.file.spec) else {
            continue;
        };
        for (name, v) in &spec {
            match v {
                Value::Object(m) => {
                    let _ = write!(
                        o,
                        "<table class=\"input\"><tr><th colspan=\"2\">[{}]</th></tr>",
                        esc(name)
                    );
                    for (k, x) in m {
                        let _ = write!(
                            o,
                            "<tr><td>{}</td><td>{}</td></tr>",
                            esc(k),
                            esc(&cell_text(x))
                        );
                    }
                    o.push_str("</table>");
                }
                Value::Array(rows) if !rows.is_empty() => {
                    let mut cols: Vec<&String> = Vec::new();
                    for row in rows {
                        if let Value::Object(m) = row {
                            for k in m.keys() {
                                if !cols.contains(&k) {
                                    cols.push(k);
                                }
                            }
                        }
                    }
                    let _ = write!(
                        o,
                        "<table class=\"input\"><tr><th colspan=\"{}\">[[{}]]</th></tr><tr>",
                        cols.len().max(1),
                        esc(name)
                    );
                    for k in &cols {
                        let _ = write!(o, "<th>{}</th>", esc(k));
                    }
                    o.push_str("</tr>");
                    for row in rows {
                        o.push_str("<tr>");
                        for k in &cols {
                            let x = row.get(k.as_str()).map(cell_text).unwrap_or_default();
                            let _ = write!(o, "<td>{}</td>", esc(&x));
                        }
                        o.push_str("</tr>");
                    }
                    o.push_str("</table>");
                }
                Value::Array(_) => {}
                x => {
                    let _ = write!(
                        o,
                        "<table class=\"input\"><tr><th>{}</th><td>{}</td></tr></table>",
                        esc(name),
                        esc(&cell_text(x))
                    );
                }
            }
        }
    }
    o.push_str("</section>\n");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_for_people() {
        assert_eq!(num(0.34843302308534724), "0.3484");
        assert_eq!(num(12.0), "12");
        assert_eq!(num(3641598.86), "3\u{2009}641\u{2009}599");
        assert_eq!(num(-2.5), "−2.5");
        assert_eq!(num(f64::NAN), "—");
        assert_eq!(thousands(1098), "1\u{2009}098");
    }
}
