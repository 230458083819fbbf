//! `eaplan fleet report` against the real binary: the page's structure (sections, charts with
//! drawn marks, provenance), every keyed number equal to the JSON of the same run, and the
//! refusals (one line, exit 2, no file left behind).

mod common;
use common::{ok, usage_error};
use std::path::{Path, PathBuf};

use serde_json::Value;

/// `eaplan fleet report ARGS --out OUT` and `eaplan JSON_ARGS --format json`: the CLI's
/// stdout, the page and the JSON.
fn report_and_json(args: &[&str], out: &Path, json_args: &[&str]) -> (String, String, Value) {
    let mut r = vec!["fleet", "report"];
    r.extend_from_slice(args);
    r.extend_from_slice(&["--out", s(out)]);
    let stdout = ok(&r);
    let html = std::fs::read_to_string(out).unwrap();
    let mut j = json_args.to_vec();
    j.extend_from_slice(&["--format", "json"]);
    (stdout, html, serde_json::from_str(&ok(&j)).unwrap())
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("eaplan-report-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn init(d: &Path) -> PathBuf {
    let p = d.join("fleet.toml");
    std::fs::write(&p, ok(&["fleet", "init"])).unwrap();
    p
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The value at `path` (`a.b[2].c`) of `v`.
fn at<'a>(v: &'a Value, path: &str) -> Option<&'a Value> {
    let mut cur = v;
    for part in path.split('.') {
        let (name, index) = match part.split_once('[') {
            Some((n, i)) => (n, Some(i.trim_end_matches(']').parse::<usize>().unwrap())),
            None => (part, None),
        };
        cur = cur.get(name)?;
        if let Some(i) = index {
            cur = cur.get(i)?;
        }
    }
    Some(cur)
}

/// Every `(data-key, data-value)` of the page.
fn keyed(doc: &roxmltree::Document) -> Vec<(String, f64)> {
    doc.descendants()
        .filter_map(|n| {
            Some((
                n.attribute("data-key")?.to_string(),
                n.attribute("data-value")?.parse::<f64>().unwrap(),
            ))
        })
        .collect()
}

fn text_of(doc: &roxmltree::Document, id: &str) -> String {
    let n = doc
        .descendants()
        .find(|n| n.attribute("id") == Some(id))
        .unwrap_or_else(|| panic!("no element #{id}"));
    n.descendants()
        .filter(|n| n.is_text())
        .map(|n| n.text().unwrap())
        .collect()
}

fn parse(html: &str) -> roxmltree::Document<'_> {
    let opt = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..Default::default()
    };
    roxmltree::Document::parse_with_options(html, opt).expect("the page is well-formed")
}

#[test]
fn the_page_has_every_section_and_the_numbers_of_the_json() {
    let d = dir("golden");
    let fleet = init(&d);
    let out = d.join("report.html");
    let fs = s(&fleet);
    let (stdout, html, json) = report_and_json(
        &["--fleet", fs],
        &out,
        &["fleet", "simulate", "--fleet", fs],
    );
    let doc = parse(&html);
    for id in [
        "answer", "headline", "warnings", "soh", "calendar", "costs", "inputs",
    ] {
        assert!(
            doc.descendants().any(|n| n.attribute("id") == Some(id)),
            "no #{id}"
        );
    }
    assert!(
        !doc.descendants()
            .any(|n| n.attribute("id") == Some("compare"))
    );
    // the headline is the CLI's first line
    assert_eq!(text_of(&doc, "headline"), stdout.lines().next().unwrap());
    // self-contained: no script, no external reference
    for n in doc.descendants().filter(|n| n.is_element()) {
        assert_ne!(n.tag_name().name(), "script");
        for a in ["src", "href"] {
            assert!(n.attribute(a).is_none(), "{} has {a}", n.tag_name().name());
        }
    }
    assert!(
        !html.contains("http://")
            || html.matches("http://").count()
                == html.matches("xmlns=\"http://www.w3.org/2000/svg\"").count()
    );
    assert!(!html.contains("https://") && !html.contains("url(http") && !html.contains("@import"));
    // every chart drew marks: one SOH chart per group, two calendar panels, the waterfall
    let charts: Vec<_> = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("chart"))
        .collect();
    let groups = json["groups"].as_array().unwrap().len();
    assert_eq!(charts.len(), groups + 3);
    for c in &charts {
        let marks = c
            .descendants()
            .filter(|n| n.attribute("class") == Some("mark"))
            .count();
        assert!(marks > 0, "{:?} has no marks", c.attribute("data-chart"));
    }
    // numbers: each keyed value equals the JSON's
    let keys = keyed(&doc);
    assert!(keys.len() > 40, "{} keyed numbers", keys.len());
    for (k, v) in &keys {
        let j = at(&json, k).unwrap_or_else(|| panic!("{k} not in the JSON"));
        assert_eq!(j.as_f64(), Some(*v), "{k}");
    }
    for k in [
        "summary.cost_per_km_usd",
        "summary.packs_bought",
        "summary.flights_lost",
        "cost_split.residual_value_usd",
        "per_year[7].cost_usd",
    ] {
        assert!(keys.iter().any(|(x, _)| x == k), "{k} not shown");
    }
    // provenance: the file's SHA-256 and the version
    let sha = std::process::Command::new("sha256sum").arg(&fleet).output();
    if let Some(o) = sha.ok().filter(|o| o.status.success()) {
        let want = String::from_utf8(o.stdout).unwrap();
        let want = want.split_whitespace().next().unwrap();
        assert!(
            html.contains(&format!("<code class=\"sha256\">{want}</code>")),
            "sha256 {want}"
        );
    }
    assert!(html.contains(&format!(
        "<td class=\"version\">{}</td>",
        env!("CARGO_PKG_VERSION")
    )));
    // the inputs show the routes and groups of the file
    for name in ["hop", "city", "shuttle", "charter"] {
        assert!(text_of(&doc, "inputs").contains(name), "{name}");
    }
    // the same run writes the same bytes
    let again = d.join("again.html");
    ok(&["fleet", "report", "--fleet", s(&fleet), "--out", s(&again)]);
    assert_eq!(std::fs::read(&again).unwrap(), html.as_bytes());
}

#[test]
fn draws_band_the_key_numbers_as_the_json_does() {
    let d = dir("draws");
    let fleet = init(&d);
    let out = d.join("report.html");
    let fs = s(&fleet);
    let draws = ["--draws", "6", "--seed", "3"];
    let (_, html, json) = report_and_json(
        &[&["--fleet", fs][..], &draws].concat(),
        &out,
        &[&["fleet", "simulate", "--fleet", fs][..], &draws].concat(),
    );
    let row = &json["results"][0];
    let doc = parse(&html);
    let bands: Vec<_> = keyed(&doc)
        .into_iter()
        .filter(|(k, _)| k.starts_with("bands."))
        .collect();
    assert_eq!(bands.len(), 6, "{bands:?}");
    for (k, v) in bands {
        let j = at(row, &k).unwrap_or_else(|| panic!("{k}"));
        assert_eq!(j.as_f64(), Some(v), "{k}");
    }
    assert!(html.contains("6 (seed 3)"));
}

#[test]
fn compare_shows_both_plans_with_the_numbers_of_fleet_compare() {
    let d = dir("compare");
    let a = init(&d);
    let b = d.join("b.toml");
    let text = std::fs::read_to_string(&a).unwrap();
    let changed = text.replace("initial = 1 ", "initial = 3 ");
    assert_ne!(changed, text);
    std::fs::write(&b, changed).unwrap();
    let out = d.join("report.html");
    let (_, html, json) = report_and_json(
        &["--fleet", s(&a), "--compare", s(&b)],
        &out,
        &["fleet", "compare", "--fleet", s(&a), "--fleet", s(&b)],
    );
    let doc = parse(&html);
    assert!(
        doc.descendants()
            .any(|n| n.attribute("id") == Some("compare"))
    );
    let ks: Vec<_> = keyed(&doc)
        .into_iter()
        .filter(|(k, _)| {
            k.starts_with("headline[")
                || k.contains(".a_")
                || k.contains(".b_")
                || k.contains("cost_difference")
        })
        .collect();
    assert!(ks.len() > 20, "{}", ks.len());
    for (k, v) in ks {
        let j = at(&json, &k).unwrap_or_else(|| panic!("{k}"));
        assert_eq!(j.as_f64(), Some(v), "{k}");
    }
    // differences are highlighted: B keeps more spares, so it buys more packs
    assert!(html.contains("class=\"up\""));
    assert_eq!(html.matches("class=\"sha256\"").count(), 2);
}

fn leftovers(d: &Path) -> Vec<String> {
    std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".html") || n.ends_with(".tmp"))
        .collect()
}

#[test]
fn a_failed_run_leaves_no_file_and_says_why_in_one_line() {
    let d = dir("fail");
    let fleet = init(&d);
    let out = d.join("report.html");
    // a fleet file that does not exist
    let missing = d.join("missing.toml");
    usage_error(
        &["fleet", "report", "--fleet", s(&missing), "--out", s(&out)],
        "missing.toml",
    );
    // a fleet file with a bad value: file:line named
    let bad = d.join("bad.toml");
    std::fs::write(
        &bad,
        std::fs::read_to_string(&fleet)
            .unwrap()
            .replace("years = 8", "years = -8"),
    )
    .unwrap();
    usage_error(
        &["fleet", "report", "--fleet", s(&bad), "--out", s(&out)],
        "bad.toml:",
    );
    // a bad plan B
    usage_error(
        &[
            "fleet",
            "report",
            "--fleet",
            s(&fleet),
            "--compare",
            s(&missing),
            "--out",
            s(&out),
        ],
        "missing.toml",
    );
    // bad draws
    usage_error(
        &[
            "fleet",
            "report",
            "--fleet",
            s(&fleet),
            "--draws",
            "0",
            "--out",
            s(&out),
        ],
        "draws",
    );
    assert!(leftovers(&d).is_empty(), "{:?}", leftovers(&d));
    // an --out folder that does not exist
    let nowhere = d.join("no-such-folder").join("report.html");
    usage_error(
        &[
            "fleet",
            "report",
            "--fleet",
            s(&fleet),
            "--out",
            s(&nowhere),
        ],
        "cannot write the report",
    );
    assert!(!nowhere.exists());
    assert!(leftovers(&d).is_empty(), "{:?}", leftovers(&d));
    // a failed run leaves an existing report as it was
    std::fs::write(&out, "old").unwrap();
    usage_error(
        &["fleet", "report", "--fleet", s(&bad), "--out", s(&out)],
        "bad.toml:",
    );
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "old");
}

/// Titles of the `class` elements of the chart `data-chart = chart`.
fn titles(doc: &roxmltree::Document, chart: &str, class: &str) -> Vec<String> {
    doc.descendants()
        .filter(|n| n.attribute("data-chart") == Some(chart))
        .flat_map(|c| c.descendants())
        .filter(|n| n.attribute("class") == Some(class))
        .map(|n| {
            n.children()
                .find(|t| t.tag_name().name() == "title")
                .and_then(|t| t.text())
                .unwrap_or_default()
                .to_string()
        })
        .collect()
}

#[test]
fn forecast_orders_show_per_quarter_and_the_soh_chart_marks_the_extrapolation() {
    let d = dir("forecast");
    let fleet = init(&d);
    let text = std::fs::read_to_string(&fleet).unwrap();
    let text = text
        .replacen("[spares]\n", "[spares]\npolicy = \"forecast\"\n", 1)
        .replacen(
            "alpha = 2.41e-3\n",
            "alpha = 2.41e-3\nenvelope = { flights = [0.0, 1500.0] }\n",
            1,
        );
    std::fs::write(&fleet, &text).unwrap();
    let out = d.join("report.html");
    let fs = s(&fleet);
    let (_, html, json) = report_and_json(
        &["--fleet", fs],
        &out,
        &["fleet", "simulate", "--fleet", fs],
    );
    let doc = parse(&html);
    // the calendar's order bars under the forecast policy add up to the year rows' orders
    let orders: u64 = titles(&doc, "calendar bars", "mark")
        .iter()
        .filter(|t| t.ends_with(" orders"))
        .map(|t| t.split_whitespace().nth(2).unwrap().parse::<u64>().unwrap())
        .sum();
    let want: u64 = json["per_year"]
        .as_array()
        .unwrap()
        .iter()
        .map(|y| y["orders"].as_u64().unwrap())
        .sum();
    assert!(want > 0);
    assert_eq!(orders, want);
    // the shuttle group's battery states its data's flights: grey spans where packs fly past
    // them (the run warns of it), none for the charter, whose battery states none
    assert!(json["warnings"].as_array().unwrap().iter().any(|w| {
        w.as_str()
            .unwrap()
            .contains("outside the range [0, 1500] flights")
    }));
    let spans = titles(&doc, "soh shuttle", "span");
    assert!(!spans.is_empty());
    for t in &spans {
        assert!(t.starts_with("shuttle: up to "), "{t}");
        assert!(
            t.ends_with("beyond the fitted data (1\u{2009}500 flights)"),
            "{t}"
        );
        let n: u32 = t.split_whitespace().nth(3).unwrap().parse().unwrap();
        assert!((1..=12).contains(&n), "{t}");
    }
    assert!(titles(&doc, "soh charter", "span").is_empty());
}
