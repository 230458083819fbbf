//! `eaplan fleet simulate` with `[[base]]` chargers (issue 20, item 4) against the real
//! binary: the `bases` table and JSON rows on `examples/fleet-chargers`, chargers enough equal
//! to no base on `examples/fleet-air-taxi`, and every bad base refused with exit 2 and one line
//! naming the file:line, key, value and range.

mod common;
use common::{eaplan, usage_error};
use std::path::PathBuf;

use serde_json::Value;

fn example(name: &str) -> String {
    std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../examples/{name}/fleet.toml")),
    )
    .unwrap()
}

fn write(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("eaplan-chargers-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn json(path: &std::path::Path) -> (Value, String) {
    let o = eaplan(&[
        "fleet",
        "simulate",
        "--fleet",
        path.to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (
        serde_json::from_slice(&o.stdout).unwrap(),
        String::from_utf8(o.stderr).unwrap(),
    )
}

#[test]
fn the_example_loses_flights_with_two_chargers_and_none_with_three() {
    let two = write("two.toml", &example("fleet-chargers"));
    let (v, err) = json(&two);
    let b = &v["bases"][0];
    assert_eq!(b["base"], "vertiport");
    assert_eq!(b["chargers"], 2);
    assert_eq!(b["charger_power_kw"], 150.0);
    assert_eq!(b["charger_h_per_day"], 24.0);
    let lost_day = b["flights_lost_per_day"].as_u64().unwrap();
    let lost = b["flights_lost"].as_u64().unwrap();
    assert!(lost_day > 0 && lost > 0, "{b}");
    assert!(v["summary"]["flights_lost"].as_u64().unwrap() >= lost);
    assert!(err.contains("base \"vertiport\": with 2 chargers"), "{err}");
    assert!(v["warnings"].to_string().contains("for a free charger"));
    // the queue's waits, and its own count tail by tail beside what the group books
    assert!(b["max_wait_min"].as_f64().unwrap() >= b["mean_wait_min"].as_f64().unwrap());
    assert!(b["mean_wait_min"].as_f64().unwrap() > 0.0, "{b}");
    assert!(b["queue_flights_lost_per_day"].as_u64().unwrap() <= lost_day);
    assert_eq!(b["chargers_used"], 2);
    // the power limit: 150 kW of the 316 kW a 2C charge asks of a 158 kWh pack
    let c = v["turnaround"][0]["charge_c_rate"].as_f64().unwrap();
    assert!((c - 150.0 / (225.7 * 0.7)).abs() < 1e-9, "{c}");
    let three = write(
        "three.toml",
        &example("fleet-chargers").replace("chargers = 2\n", "chargers = 3\n"),
    );
    let (v3, err3) = json(&three);
    assert_eq!(v3["bases"][0]["flights_lost"], 0);
    assert!(!err3.contains("for a free charger"), "{err3}");
    // the table
    let o = eaplan(&[
        "fleet",
        "simulate",
        "--fleet",
        two.to_str().unwrap(),
        "--table",
        "bases",
    ]);
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(out.contains("flights_lost_per_day") && out.contains("vertiport"));
    assert!(
        out.contains("mean_wait_min") && out.contains("max_wait_min"),
        "{out}"
    );
    assert!(out.contains("lost to the chargers of their base"), "{out}");
}

#[test]
fn chargers_enough_fly_the_air_taxi_as_without_a_base() {
    let taxi = example("fleet-air-taxi");
    let none = write("none.toml", &taxi);
    let with = taxi
        .replace("name = \"city\"\n", "name = \"city\"\nbase = \"hub\"\n")
        .replace(
            "name = \"regional\"\n",
            "name = \"regional\"\nbase = \"hub\"\n",
        );
    let enough = write(
        "enough.toml",
        &format!("{with}\n[[base]]\nname = \"hub\"\nchargers = 40\n"),
    );
    let (mut a, _) = json(&none);
    let (mut b, _) = json(&enough);
    assert!(a.get("bases").is_none(), "no bases key without [[base]]");
    assert_eq!(b["bases"][0]["flights_lost"], 0);
    for v in [&mut a, &mut b] {
        let m = v.as_object_mut().unwrap();
        m.remove("inputs");
        m.remove("bases");
    }
    assert_eq!(
        serde_json::to_string_pretty(&a).unwrap(),
        serde_json::to_string_pretty(&b).unwrap()
    );
}

#[test]
fn bad_bases_exit_2_in_one_line() {
    let f = example("fleet-chargers");
    let sub = |from: &str, to: &str| {
        assert!(f.contains(from), "{from}");
        f.replacen(from, to, 1)
    };
    let cases = [
        (
            sub("base = \"vertiport\"", "base = \"nowhere\""),
            "group[0].base = \"nowhere\": unknown base; expected one of vertiport",
        ),
        (
            sub(
                "[[group]]",
                "[[base]]\nname = \"vertiport\"\nchargers = 1\n\n[[group]]",
            ),
            "base[1].name: duplicate base name \"vertiport\"",
        ),
        (
            sub("chargers = 2\n", "chargers = 0\n"),
            "base[0].chargers = 0: expected a whole number of chargers in 1..=1000000",
        ),
        (
            sub("chargers = 2\n", "chargers = 1.5\n"),
            "base[0].chargers: invalid value: floating point `1.5`, expected a whole number of \
             chargers in 1..=1000000",
        ),
        (
            sub("chargers = 2\n", "chargers = -1\n"),
            "base[0].chargers: invalid value: integer `-1`, expected a whole number",
        ),
        (
            sub("charger_power_kw = 150.0", "charger_power_kw = 0.0"),
            "base[0].charger_power_kw = 0 kW: expected a finite number > 0",
        ),
        (
            sub("charger_power_kw = 150.0", "charger_power_kw = -5.0"),
            "base[0].charger_power_kw = -5 kW",
        ),
        (
            sub("charger_power_kw = 150.0", "charger_power_kw = nan"),
            "base[0].charger_power_kw = NaN kW",
        ),
        (
            sub("charger_power_kw = 150.0", "charger_power_kw = inf"),
            "base[0].charger_power_kw = inf kW",
        ),
        (
            sub("chargers = 2\n", "chargers = 2\nqueue = \"fifo\"\n"),
            "base[0].queue: unknown field `queue`",
        ),
    ];
    for (i, (text, want)) in cases.iter().enumerate() {
        let p = write(&format!("bad{i}.toml"), text);
        let e = usage_error(&["fleet", "simulate", "--fleet", p.to_str().unwrap()], want);
        assert!(e.contains(&format!("bad{i}.toml:")), "{e}");
    }
}
