//! Honest answers on the real binary: every command that flies a fitted `[[fade]]` block with a
//! validity envelope says when it flies outside it (a `warning:` line on stderr and the same
//! sentence in the JSON `warnings`), and a study of which no life can fly says so instead of
//! printing rows of zeros in silence (issue 11 §3, audit follow-ups).

mod common;
use common::{eaplan, fails};
use std::path::{Path, PathBuf};

use serde_json::Value;

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("eaplan-warnings-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Runs a JSON command that must succeed; returns its `warnings` after checking that each is
/// also on stderr as a `warning:` line.
fn warnings(args: &[&str]) -> Vec<String> {
    let o = eaplan(args);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "{args:?}: {err}");
    let v: Value = serde_json::from_slice(&o.stdout).expect("JSON on stdout");
    let w: Vec<String> = v["warnings"]
        .as_array()
        .unwrap_or_else(|| panic!("{args:?}: no warnings list in {v}"))
        .iter()
        .map(|x| x.as_str().unwrap().to_string())
        .collect();
    for x in &w {
        assert!(
            err.contains(&format!("warning: {x}")),
            "{x} not on stderr: {err}"
        );
    }
    w
}

fn with_fade(w: &[String], needle: &str) -> usize {
    w.iter()
        .filter(|w| w.starts_with("fade[") && w.contains(needle))
        .count()
}

/// The VTC6 example scenario with `envelope` in place of its `[[fade]]` block's own.
fn vtc6_with(name: &str, envelope: &str) -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/evtol-vtc6/scenario.toml");
    let text = std::fs::read_to_string(p).unwrap();
    // The committed block records the data's envelope: replace it.
    let own = text.lines().find(|l| l.starts_with("envelope = ")).unwrap();
    let text = text.replacen(own, envelope, 1);
    let out = tmp(name);
    std::fs::write(&out, text).unwrap();
    out
}

#[test]
fn segment_lifetime_and_power_scale_sweep_warn_outside_the_envelope() {
    // An envelope that ends at mission 700; the model flies the cell to about 875 flights.
    let cfg = vtc6_with("vtc6-env.toml", "envelope = { flights = [0.0, 700.0] }");
    let cfg = cfg.to_str().unwrap();
    let life = warnings(&["lifetime", "--config", cfg, "--format", "json"]);
    assert_eq!(
        with_fade(&life, "fade[vah01]: 1 of 1 lives fly a life of "),
        1,
        "{life:?}"
    );
    assert!(
        life.iter()
            .any(|w| w.contains("outside the range [0, 700] flights")),
        "{life:?}"
    );
    let scale = [
        "sweep",
        "--config",
        cfg,
        "--power-scale",
        "0.9..1.1:0.1",
        "--format",
        "json",
    ];
    let w = warnings(&scale);
    // the three scales all outlive 700 × 1.1 flights? at least the gentlest does: one warning
    // for the block, counting the lives outside among the three
    assert_eq!(with_fade(&w, "lives fly a life of "), 1, "{w:?}");
    assert!(
        w.iter().any(|w| w.contains(" of 3 lives fly a life of ")),
        "{w:?}"
    );
    // a C-rate range the missions miss: said too
    let hot = vtc6_with("vtc6-hot.toml", "envelope = { c_rate = [5.0, 6.0] }");
    let w = warnings(&[
        "sweep",
        "--config",
        hot.to_str().unwrap(),
        "--power-scale",
        "0.9..1.1:0.1",
        "--format",
        "json",
    ]);
    assert!(
        w.iter().any(
            |w| w.starts_with("fade[vah01]: 3 of 3 lives fly a first-flight C-rate of ")
                && w.contains("[5, 6] C")
        ),
        "{w:?}"
    );
    // inside a wide envelope: silence about the block
    let wide = vtc6_with(
        "vtc6-wide.toml",
        "envelope = { flights = [0.0, 5000.0], c_rate = [0.1, 10.0], dod = [0.0, 1.0] }",
    );
    let w = warnings(&[
        "sweep",
        "--config",
        wide.to_str().unwrap(),
        "--power-scale",
        "0.9..1.1:0.1",
        "--format",
        "json",
    ]);
    assert_eq!(with_fade(&w, ""), 0, "{w:?}");
}

/// `fleet init`'s example with `envelope` added to its `sqrt` battery (flown by the shuttle
/// group, 6 flights a day for 8 years).
fn fleet_with(name: &str, envelope: &str) -> PathBuf {
    let o = eaplan(&["fleet", "init"]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    let anchor = "alpha = 2.41e-3\n";
    assert!(text.contains(anchor), "{text}");
    let text = text.replacen(anchor, &format!("{anchor}{envelope}\n"), 1);
    let p = tmp(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn fleet_simulate_and_optimize_warn_outside_the_envelope() {
    let short = fleet_with("fleet-short.toml", "envelope = { flights = [0.0, 100.0] }");
    let short = short.to_str().unwrap();
    let w = warnings(&["fleet", "simulate", "--fleet", short, "--format", "json"]);
    assert_eq!(with_fade(&w, "fade[sqrt]: "), 1, "{w:?}");
    assert!(
        w.iter().any(|w| w.contains(" packs fly a life of ")
            && w.contains("outside the range [0, 100] flights")),
        "{w:?}"
    );
    // the table format says it on stderr too
    let o = eaplan(&["fleet", "simulate", "--fleet", short]);
    assert!(o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("warning: fade[sqrt]: "),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // route legs outside the C-rate range of the data
    let hot = fleet_with("fleet-hot.toml", "envelope = { c_rate = [5.0, 6.0] }");
    let w = warnings(&[
        "fleet",
        "simulate",
        "--fleet",
        hot.to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert!(
        w.iter()
            .any(|w| w.starts_with("fade[sqrt]: 2 of 2 group routes fly a first-flight C-rate")),
        "{w:?}"
    );
    // inside a wide envelope: nothing about the block, and an empty list in the JSON
    let wide = fleet_with(
        "fleet-wide.toml",
        "envelope = { flights = [0.0, 1e6], c_rate = [0.0, 100.0], dod = [0.0, 1.0] }",
    );
    let w = warnings(&[
        "fleet",
        "simulate",
        "--fleet",
        wide.to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert_eq!(with_fade(&w, ""), 0, "{w:?}");
    // fleet optimize checks the fleet it chose
    let w = warnings(&[
        "fleet",
        "optimize",
        "--fleet",
        short,
        "--speed",
        "100..120:10",
        "--batteries",
        "sqrt",
        "--format",
        "json",
    ]);
    assert_eq!(with_fade(&w, "fade[sqrt]: "), 1, "{w:?}");
    assert!(
        w.iter().any(|w| w.contains(" packs fly a life of ")),
        "{w:?}"
    );
    // and the spares search over draws, from its nominal fleet
    let w = warnings(&[
        "fleet",
        "optimize",
        "--fleet",
        short,
        "--spares-for",
        "0.5",
        "--draws",
        "20",
        "--format",
        "json",
    ]);
    assert_eq!(with_fade(&w, "fade[sqrt]: "), 1, "{w:?}");
}

#[test]
fn a_sweep_of_which_no_life_flies_says_so() {
    let w = warnings(&[
        "sweep",
        "--mission",
        "uam",
        "--leg",
        "5000nmi",
        "--speed",
        "100..120:10",
        "--format",
        "json",
    ]);
    let all: Vec<&String> = w
        .iter()
        .filter(|w| w.starts_with("none of the 9 lives can fly its first flight"))
        .collect();
    assert_eq!(all.len(), 1, "{w:?}");
    assert!(all[0].contains("against the limit of 50 %"), "{w:?}");
    // one feasible speed is enough to be an answer: no such warning
    let w = warnings(&[
        "sweep",
        "--mission",
        "uam",
        "--leg",
        "50km",
        "--speed",
        "100..120:10",
        "--format",
        "json",
    ]);
    assert!(w.iter().all(|w| !w.contains("infeasible")), "{w:?}");
}

#[test]
fn commands_answering_one_life_or_the_best_refuse_when_nothing_flies() {
    // lifetime and optimize have no rows to fill with zeros: an infeasible mission is exit 3,
    // naming why (the sweep above, with rows, warns instead).
    let (code, err) = fails(&[
        "lifetime",
        "--mission",
        "uam",
        "--leg",
        "5000nmi",
        "--speed",
        "100kmh",
    ]);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("cannot fly the 9260 km leg"), "{err}");
    let (code, err) = fails(&[
        "optimize",
        "--mission",
        "uam",
        "--leg",
        "5000nmi",
        "--speed",
        "100..120:10",
    ]);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("no speed in 100..120 km/h can fly"), "{err}");
    // a segments mission whose first flight is deeper than dod_max: exit 3, naming it
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/evtol-vtc6/scenario.toml");
    let text = std::fs::read_to_string(p).unwrap().replacen(
        "kind = \"segments\"",
        "kind = \"segments\"\ndod_max = 0.01",
        1,
    );
    let cfg = tmp("vtc6-shallow.toml");
    std::fs::write(&cfg, text).unwrap();
    let cfg = cfg.to_str().unwrap();
    for args in [
        vec!["lifetime", "--config", cfg],
        vec!["sweep", "--config", cfg, "--power-scale", "0.9..1.1:0.1"],
    ] {
        let (code, err) = fails(&args);
        assert_eq!(code, 3, "{err}");
        assert!(err.contains("above dod_max = 0.01"), "{err}");
    }
}

#[test]
fn the_vtc6_example_flies_inside_the_envelope_it_records() {
    // The fitted block records its data (missions 0–829, C-rate 2.12–2.32, DOD 0.56–0.75);
    // the model's 875 flights of the same protocol are within 10 % of it: no warning.
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/evtol-vtc6/scenario.toml");
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(
        text.contains("envelope = { flights = [0.0, 829.0]"),
        "{text}"
    );
    let w = warnings(&[
        "lifetime",
        "--config",
        p.to_str().unwrap(),
        "--format",
        "json",
    ]);
    // Only the charge time's own warning: its resistance is the DC one (issue 20).
    assert!(
        w.len() == 1
            && w[0]
                .starts_with("the charge time (charge_min) takes the pack's cell_resistance_ohm"),
        "{w:?}"
    );
}
