//! Every cell of the (question × mission × draws) table answers, or is refused by the library
//! with one line (exit 2) before any work: the table README's "Questions and missions" shows.
//! Python asks the same `Study` (py/tests/test_questions.py holds it equal to these answers).

mod common;

use common::{eaplan, refused_with};
use serde_json::Value;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

fn path(p: &str) -> String {
    format!("{ROOT}/{p}")
}

/// The four missions: the flags that select them, and the scenario with uncertainty tables for
/// their draws.
fn missions() -> Vec<(&'static str, Vec<String>)> {
    let uncertain = path("tests/data/uncertain.toml");
    vec![
        ("full-discharge", vec!["--config".into(), uncertain.clone()]),
        (
            "fixed-leg",
            vec![
                "--config".into(),
                uncertain,
                "--mission".into(),
                "uam".into(),
                "--leg".into(),
                "50km".into(),
            ],
        ),
        (
            "segments (power)",
            vec!["--config".into(), path("examples/evtol-vtc6/scenario.toml")],
        ),
        (
            "segments (cruise)",
            vec!["--config".into(), path("tests/data/segments_cruise.toml")],
        ),
    ]
}

/// What a cell does: answer (with the JSON `results` rows it must have), or refuse (with the
/// words of the line).
enum Cell {
    Answers,
    Refused(&'static str),
}

fn run(question: &[&str], mission: &[String], draws: bool) -> std::process::Output {
    let mut a: Vec<&str> = question.to_vec();
    a.extend(mission.iter().map(String::as_str));
    a.extend(["--format", "json"]);
    if draws {
        a.extend(["--draws", "3", "--seed", "7"]);
    }
    eaplan(&a)
}

#[test]
fn every_question_on_every_mission_answers_or_is_refused_in_one_line() {
    use Cell::{Answers, Refused};
    // Coarse grids keep the debug build fast; the defaults are the README's.
    let lifetime: &[&str] = &["lifetime", "--speed", "110kmh", "--max-cycles", "3000"];
    let sweep: &[&str] = &["sweep", "--speed", "100..120:10", "--max-cycles", "3000"];
    // The study speed serves the cruise segment of a hop; power segments do not take one.
    let power: &[&str] = &[
        "sweep",
        "--power-scale",
        "0.9..1.1:0.1",
        "--speed",
        "110..110",
        "--max-cycles",
        "3000",
    ];
    let optimize: &[&str] = &["optimize", "--speed", "100..130:10", "--max-cycles", "3000"];
    let no_speed = "no cruise segment of the segments mission takes the study speed";
    let power_only = "a power-scale sweep applies only to a segments mission";
    #[rustfmt::skip]
    let table: [(&[&str], [Cell; 4]); 4] = [
        (lifetime, [Answers, Answers, Answers, Answers]),
        (sweep, [Answers, Answers, Refused(no_speed), Answers]),
        (power, [Refused(power_only), Refused(power_only), Answers, Answers]),
        (optimize, [Answers, Answers, Refused(no_speed), Answers]),
    ];
    let missions = missions();
    for (question, cells) in &table {
        for ((name, mission), cell) in missions.iter().zip(cells) {
            for draws in [false, true] {
                let o = run(question, mission, draws);
                let what = format!("{question:?} on {name}, draws {draws}");
                match cell {
                    Refused(words) => {
                        refused_with(&o, &what, 2, words);
                    }
                    Answers => {
                        assert!(
                            o.status.success(),
                            "{what}: {}",
                            String::from_utf8_lossy(&o.stderr)
                        );
                        let v: Value = serde_json::from_slice(&o.stdout).unwrap();
                        assert_eq!(v["command"], question[0], "{what}");
                        assert!(v["warnings"].is_array(), "{what}");
                        let rows = v["results"].as_array().expect("results rows");
                        assert!(!rows.is_empty(), "{what}");
                        if draws {
                            assert_eq!(v["montecarlo"]["draws"], 3, "{what}");
                            assert!(rows[0]["bands"].is_object(), "{what}: {}", rows[0]);
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn the_best_cruise_speed_of_a_segments_mission_is_found_on_its_grid() {
    let cfg = path("tests/data/segments_cruise.toml");
    let o = eaplan(&[
        "optimize",
        "--config",
        &cfg,
        "--speed",
        "60..200:10",
        "--format",
        "json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let best = &v["best"];
    let speed = best["speed_kmh"].as_f64().unwrap();
    // The drag polar's range-optimal speed of the E-Fan (Eq. 9) is near 111 km/h; the hops are
    // dominated by the cruise, so the most flights sit on the grid points around it.
    assert!((100.0..=130.0).contains(&speed), "{best}");
    // The answer is the grid's own maximum: no row flies more.
    let rows = v["results"].as_array().unwrap();
    let most = rows
        .iter()
        .map(|r| r["flights"].as_u64().unwrap())
        .max()
        .unwrap();
    assert_eq!(best["flights"].as_u64().unwrap(), most);
    assert_eq!(v["inputs"]["mission"]["kind"], "segments");
    // Text output leads with the answer in words.
    let t = eaplan(&["optimize", "--config", &cfg, "--speed", "60..200:10"]);
    let text = String::from_utf8(t.stdout).unwrap();
    assert!(
        text.starts_with("Most flights on the takeoff + cruise + landing mission"),
        "{text}"
    );
}

#[test]
fn battery_is_the_word_and_scenario_its_older_spelling() {
    let ask = |flag: &str| {
        let out = eaplan(&[
            "sweep",
            "--speed",
            "100..120:10",
            flag,
            "sqrt",
            "--format",
            "json",
        ]);
        assert!(out.status.success(), "{out:?}");
        let v: Value = serde_json::from_slice(&out.stdout).unwrap();
        v["results"].clone()
    };
    let by_battery = ask("--battery");
    assert_eq!(by_battery, ask("--scenario"));
    let rows = by_battery.as_array().unwrap();
    assert_eq!(rows.len(), 3);
    assert!(rows.iter().all(|r| r["scenario"] == "sqrt"), "{by_battery}");
}
