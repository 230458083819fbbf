//! Property tests of every file parser (issue 9): scenario TOML, constant-current CSV, capacity
//! checks CSV and cell JSON, fed random and mutated inputs. Whatever the bytes, a parser returns
//! `Ok` or a bad-input error with a short one-line message; it never panics, and it answers in
//! bounded time. Accepted inputs validate or fail validation the same way.

use std::time::{Duration, Instant};

use ea_model::discharge::presets;
use ea_model::params::ScenarioSpec;
use ea_sweep::ErrorKind;
use proptest::prelude::*;

fn default_toml() -> String {
    ea_sweep::config::to_toml(&ScenarioSpec::default())
}

fn curves_csv() -> String {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/pybamm-chen2020/constant_current.csv"
    );
    let text = std::fs::read_to_string(path).unwrap();
    // The first 120 rows: both the 1 A and the 2.5 A curve would be too long; one curve is
    // enough to exercise the reader.
    text.lines().take(120).map(|l| format!("{l}\n")).collect()
}

fn cell_json() -> String {
    ea_io::write_cell_spec(&presets::electrify_1300()).unwrap()
}

const CHECKS: &str = "flights,capacity_ah\n0,3.0\n100,2.95\n200,2.93\n300,2.91\n400,2.90\n";

/// One mutation of `text`: replace, insert or delete a byte, or splice a hostile token.
#[derive(Debug, Clone)]
enum Edit {
    Replace(usize, u8),
    Insert(usize, u8),
    Delete(usize),
    Token(usize, usize),
}

const TOKENS: &[&str] = &[
    "NaN",
    "inf",
    "-1",
    "0",
    "1e308",
    "1e-320",
    "\"",
    "\n",
    "[",
    "]",
    "=",
    ",",
    "#",
    "\u{0}",
    "99999999999999999999",
    "-0",
    "{",
    "}",
    "null",
    "true",
    "é",
    "\r\n",
    "[[fade]]",
    "[pack]",
];

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    prop::collection::vec(
        prop_oneof![
            (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Replace(i, b)),
            (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Insert(i, b)),
            any::<usize>().prop_map(Edit::Delete),
            (any::<usize>(), 0..TOKENS.len()).prop_map(|(i, t)| Edit::Token(i, t)),
        ],
        1..6,
    )
}

fn mutate(text: &str, edits: &[Edit]) -> Vec<u8> {
    let mut b = text.as_bytes().to_vec();
    for e in edits {
        let n = b.len().max(1);
        match *e {
            Edit::Replace(i, x) if !b.is_empty() => b[i % n] = x,
            Edit::Insert(i, x) => b.insert(i % (b.len() + 1), x),
            Edit::Delete(i) if !b.is_empty() => {
                b.remove(i % n);
            }
            Edit::Token(i, t) => {
                let at = i % (b.len() + 1);
                b.splice(at..at, TOKENS[t].bytes());
            }
            _ => {}
        }
    }
    b
}

fn one_short_line(message: &str) {
    assert!(!message.contains('\n'), "{message}");
    assert!(message.len() <= 600, "{} bytes: {message}", message.len());
}

fn quick<T>(f: impl FnOnce() -> T) -> T {
    let t = Instant::now();
    let r = f();
    assert!(
        t.elapsed() < Duration::from_secs(5),
        "took {:?}",
        t.elapsed()
    );
    r
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn scenario_toml_never_panics(e in edits()) {
        let bytes = mutate(&default_toml(), &e);
        let text = String::from_utf8_lossy(&bytes);
        match quick(|| ea_sweep::config::parse_toml(&text, "p.toml")) {
            Ok(spec) => { spec.validate().unwrap(); }
            Err(err) => {
                prop_assert_eq!(err.kind(), ErrorKind::BadInput);
                one_short_line(&err.to_string());
            }
        }
    }

    #[test]
    fn random_text_is_never_a_panic(s in "\\PC{0,200}") {
        if let Err(e) = ea_sweep::config::parse_toml(&s, "r.toml") {
            one_short_line(&e.to_string());
        }
        if let Err(e) = ea_io::read_cc_curves(s.as_bytes(), "r.csv") {
            one_short_line(&e.to_string());
        }
        if let Err(e) = ea_io::read_cell_spec(s.as_bytes(), "r.json") {
            one_short_line(&e.to_string());
        }
    }

    #[test]
    fn curves_csv_never_panics(e in edits()) {
        let bytes = mutate(&curves_csv(), &e);
        match quick(|| ea_io::read_cc_curves(&bytes[..], "c.csv")) {
            Ok(data) => prop_assert!(!data.curves.is_empty()),
            Err(err) => one_short_line(&err.to_string()),
        }
    }

    #[test]
    fn capacity_checks_csv_never_panics(e in edits()) {
        let bytes = mutate(CHECKS, &e);
        if let Err(err) = quick(|| {
            ea_io::read_capacity_checks(&bytes[..], "k.csv", "flights", "capacity_ah")
        }) {
            one_short_line(&err.to_string());
        }
    }

    #[test]
    fn cell_json_never_panics_and_an_accepted_cell_marches(e in edits()) {
        let bytes = mutate(&cell_json(), &e);
        match quick(|| ea_io::read_cell_spec(&bytes[..], "cell.json")) {
            Ok(spec) => {
                if let Ok(cell) = spec.validate() {
                    // A cell that validates marches within its step budget or says why not.
                    let opts = ea_model::discharge::MarchOptions::default();
                    let r = quick(|| ea_model::discharge::simulate(&cell, 9.0, &opts, None));
                    if let Err(e) = r {
                        one_short_line(&e.to_string());
                    }
                }
            }
            Err(err) => one_short_line(&err.to_string()),
        }
    }
}
