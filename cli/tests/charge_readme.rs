//! The charge of issue 20 through the binary: the README's table of lives under a changed
//! `[mission.charge]` is what `eaplan lifetime` prints for the edited example; the charge time
//! columns of the answers; `[mission.charge]` on full-discharge and fixed-leg missions;
//! `eaplan charge fit` and `eaplan fade fit --stress-charge`.

mod common;

use std::path::{Path, PathBuf};

use common::{eaplan, stderr, stdout};
use serde_json::Value;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn example() -> String {
    std::fs::read_to_string(root().join("examples/evtol-vtc6/scenario.toml")).unwrap()
}

fn scratch(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("eaplan-charge-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The example with its `[mission.charge]` table's `key = …` line set to `value`.
fn with(key: &str, value: &str) -> String {
    let text = example();
    let (head, charge) = text.split_once("\n[mission.charge]\n").unwrap();
    let mut lines: Vec<String> = charge.lines().map(str::to_string).collect();
    let line = format!("{key} = {value}");
    match lines
        .iter()
        .position(|l| l.starts_with(&format!("{key} =")))
    {
        Some(k) => lines[k] = line,
        None => lines.push(line),
    }
    format!("{head}\n[mission.charge]\n{}\n", lines.join("\n"))
}

/// `eaplan lifetime --format json` on `text`: the summary row.
fn summary(name: &str, text: &str) -> Value {
    let p = scratch(name, text);
    let o = eaplan(&[
        "lifetime",
        "--config",
        p.to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    v["summary"][0].clone()
}

/// A percentage as the README writes it: sign, true minus, no decimals.
fn pct(e: f64) -> String {
    let r = (100.0 * e).round();
    if r < 0.0 {
        format!("−{} %", -r)
    } else {
        format!("+{r} %")
    }
}

#[test]
fn the_readme_table_of_charge_lives_is_what_the_binary_prints() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let table = readme
        .split("<!-- charge-lives -->")
        .nth(1)
        .and_then(|t| t.split("<!-- /charge-lives -->").next())
        .expect("README.md has the charge-lives table");
    // (edit, the measured missions the README compares with)
    let cases = [
        (
            ("c_rate", "1.0"),
            "`c_rate = 1.0`, `cv_voltage_v = 4.2`",
            829.0,
        ),
        (("c_rate", "0.5"), "`c_rate = 0.5`", 941.0),
        (("c_rate", "1.5"), "`c_rate = 1.5`", 548.0),
        (("cv_voltage_v", "4.1"), "`cv_voltage_v = 4.1`", 682.0),
        (("cv_voltage_v", "4.0"), "`cv_voltage_v = 4.0`", 268.0),
    ];
    for (k, ((key, value), label, measured)) in cases.into_iter().enumerate() {
        let s = summary(&format!("c{k}.toml"), &with(key, value));
        let flights = s["flights"].as_f64().unwrap();
        let soh = s["final_soh"].as_f64().unwrap();
        let row = table
            .lines()
            .find(|l| l.starts_with(&format!("| {label} |")))
            .unwrap_or_else(|| panic!("no README row for {label}"));
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        assert_eq!(cells[2], format!("{flights}"), "{label}: flights");
        assert_eq!(cells[3], format!("{soh:.3}"), "{label}: final SOH");
        assert_eq!(cells[5], format!("{measured}"), "{label}: measured");
        assert_eq!(cells[7], pct(flights / measured - 1.0), "{label}: error");
        let charge = s["charge_min"].as_f64().unwrap();
        assert_eq!(cells[8], format!("{charge:.1}"), "{label}: charge time");
    }
    // The Done-when of issue 20: the committed example flies the VAH01 charge to 875 ± 5.
    let s = summary("as-is.toml", &example());
    assert!((s["flights"].as_f64().unwrap() - 875.0).abs() <= 5.0, "{s}");
}

#[test]
fn the_shared_cells_are_the_ones_the_table_quotes() {
    let dir = root().join("../shared/data/cmu-evtol-charge");
    let Ok(cells) = std::fs::read_to_string(dir.join("cells.csv")) else {
        eprintln!(
            "SKIPPED: {} not found (the CMU eVTOL charge-rate cells): the measured VAH06 and \
             VAH16 lives of the README were not checked",
            dir.display()
        );
        return;
    };
    for (cell, missions, fraction) in [
        ("VAH01", "829", "0.8148"),
        ("VAH06", "941", "0.8077"),
        ("VAH16", "548", "0.8507"),
    ] {
        let row = cells.lines().find(|l| l.starts_with(cell)).unwrap();
        assert!(
            row.contains(&format!(",{fraction},")) && row.contains(&format!(",{missions},")),
            "{row}"
        );
    }
}

#[test]
fn answers_carry_the_charge_time_and_its_split() {
    let s = summary("time.toml", &example());
    let (t, cc, cv) = (
        s["charge_min"].as_f64().unwrap(),
        s["charge_cc_min"].as_f64().unwrap(),
        s["charge_cv_min"].as_f64().unwrap(),
    );
    assert!((t - (cc + cv)).abs() < 1e-9, "{s}");
    // The README's figures: 40.1 min, 30.8 CC, 9.3 CV.
    assert!(
        (t - 40.1).abs() < 0.05 && (cc - 30.8).abs() < 0.05 && (cv - 9.3).abs() < 0.05,
        "{s}"
    );
    // A faster charge is shorter in the answer too.
    let fast = summary("fast.toml", &with("c_rate", "2.0"));
    assert!(fast["charge_min"].as_f64().unwrap() < t, "{fast}");
    // Without a charge: no charge columns.
    let text = example();
    let none = text.split("\n[mission.charge]").next().unwrap();
    let s = summary("none.toml", none);
    assert!(s.get("charge_min").is_none(), "{s}");
}

/// The example's pack and laws flying `mission` (the `[mission]` lines after `kind`) with the
/// charge `charge` (the `[mission.charge]` lines), on a small UAV, ending at 80 % SOH.
fn uav(mission: &str, charge: &str) -> String {
    let text = example()
        .replace("mass_kg = 600.0", "mass_kg = 0.6")
        .replace("wing_area_m2 = 10.0", "wing_area_m2 = 0.3")
        .replace(
            "capacity_ah = 3.089338",
            "capacity_ah = 3.089338\neol_soh = 0.8",
        )
        // resistance growth is flown by segment missions only
        .replace(
            "resistance = { law = \"power\", alpha = 1.229610e-8, z = 2.48 }\n",
            "",
        )
        .replace("resistance_alpha = { normal = 6.617224e-10 }\n", "");
    let head = &text[..text.find("\n[mission]").unwrap()];
    format!("{head}\n[mission]\n{mission}\n[mission.charge]\n{charge}\n")
}

fn lifetime_at(name: &str, text: &str, format: &str) -> std::process::Output {
    let p = scratch(name, text);
    eaplan(&[
        "lifetime",
        "--config",
        p.to_str().unwrap(),
        "--speed",
        "50kmh",
        "--format",
        format,
    ])
}

#[test]
fn a_charge_on_a_full_discharge_or_fixed_leg_is_flown_and_timed() {
    for (kind, mission) in [
        ("full", "kind = \"full-discharge\""),
        ("leg", "kind = \"fixed-leg\"\nleg_km = 10.0\ndod_max = 0.9"),
    ] {
        let run = |tag: &str, charge: &str| {
            let o = lifetime_at(&format!("{kind}-{tag}.toml"), &uav(mission, charge), "json");
            assert!(o.status.success(), "{kind} {charge}: {}", stderr(&o));
            serde_json::from_str::<Value>(&stdout(&o)).unwrap()
        };
        let full = run("full", "c_rate = 1.0\ncv_voltage_v = 4.2");
        let text = serde_json::to_string(&full).unwrap();
        // the charge time of the first flight, as a segments mission gives it
        assert!(text.contains("\"charge_min\""), "{kind}: {text}");
        assert!(text.contains("\"charge_cv_min\""), "{kind}: {text}");
        // a lower ceiling never lengthens the headroom: on the fixed leg, fewer flights
        let low = run("low", "c_rate = 1.0\ncv_voltage_v = 4.0");
        if kind == "leg" {
            let flights = |v: &Value| {
                v["summary"][0]["flights"]
                    .as_u64()
                    .or_else(|| v["results"][0]["flights"].as_u64())
            };
            assert!(flights(&low) <= flights(&full), "{low}\n{full}");
        }
    }
}

#[test]
fn bad_charges_on_every_mission_kind_exit_2_in_one_line() {
    let cases = [
        (
            "kind = \"full-discharge\"",
            "c_rate = 1.0\ncv_voltage_v = 4.3",
            "mission.charge.cv_voltage_v: 4.3 V is above the pack's full_voltage_v = 4.2 V",
        ),
        (
            "kind = \"fixed-leg\"\nleg_km = 1.0",
            "c_rate = 1.0\ncv_voltage_v = 4.2\nto_soc = 1.5",
            "invalid mission.charge.to_soc = 1.5: expected a finite number in (0, 1]",
        ),
        (
            "kind = \"fixed-leg\"\nleg_km = 1.0",
            "c_rate = 1e308\ncv_voltage_v = 4.2",
            "invalid mission.charge.c_rate = 1e308 C: expected a finite number from 0.01 to 20",
        ),
        (
            "kind = \"full-discharge\"",
            "c_rate = 1.0\ncv_voltage_v = 2.0",
            "at or below the rest voltage of the empty cell",
        ),
    ];
    for (mission, charge, want) in cases {
        let o = lifetime_at("bad.toml", &uav(mission, charge), "table");
        assert_eq!(
            o.status.code(),
            Some(2),
            "{mission} {charge}: {}",
            stderr(&o)
        );
        let e = stderr(&o);
        assert_eq!(e.trim_end().lines().count(), 1, "{e}");
        assert!(e.contains(want), "want {want}\n got {e}");
    }
}

#[test]
fn without_a_pack_the_window_is_to_soc_and_the_answer_says_why_there_is_no_time() {
    let p = scratch(
        "nominal.toml",
        "[mission]\nkind = \"fixed-leg\"\nleg_km = 50.0\n[mission.charge]\nc_rate = 1.5\n\
         cv_voltage_v = 4.0\nto_soc = 0.9\n",
    );
    let o = eaplan(&["sweep", "--config", p.to_str().unwrap(), "--format", "json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    let w = v["warnings"].to_string();
    assert!(
        w.contains("no charge time (charge_min) and no CV window")
            && w.contains("cv_voltage_v = 4 V"),
        "{w}"
    );
    assert!(!stdout(&o).contains("\"charge_min\""), "{}", stdout(&o));
}

#[test]
fn charge_fit_records_recovers_a_known_resistance() {
    // Records made by the model itself at R_ch = 0.05 ohm on the example's cell: the fit
    // returns it, with a standard error near zero and each time matched.
    let cell_path = scratch("cell.json", &cell_json());
    let o = eaplan(&[
        "charge",
        "fit",
        "--records",
        scratch("rec.csv", &records_at(0.05)).to_str().unwrap(),
        "--cell",
        cell_path.to_str().unwrap(),
        "--one-c-a",
        "3",
        "--format",
        "json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    let r = v["fit"]["resistance_ohm"].as_f64().unwrap();
    assert!((r / 0.05 - 1.0).abs() < 1e-4, "{v}");
    assert!(
        v["fit"]["resistance_se_ohm"].as_f64().unwrap() < 1e-4,
        "{v}"
    );
    assert!(v["fit"]["aic"].is_number() && v["fit"]["bic"].is_number());
    for row in v["results"].as_array().unwrap() {
        assert!(row["error_pct"].as_f64().unwrap().abs() < 0.01, "{row}");
    }
    // A bad cell names the file and its line.
    let bad = scratch(
        "bad.csv",
        "c_rate,start_depth_mah,time_s\n1.0,1500,3000\n1.0,1500,abc\n",
    );
    let o = eaplan(&[
        "charge",
        "fit",
        "--records",
        bad.to_str().unwrap(),
        "--cell",
        cell_path.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("bad.csv:3") && e.contains("time_s = \"abc\""),
        "{e}"
    );
    assert_eq!(e.lines().count(), 1, "{e}");
}

#[test]
fn fade_fit_stress_charge_fits_the_exponent_of_the_cmu_cells() {
    let path = root().join("../shared/data/cmu-evtol-charge/rpt_capacity.csv");
    if !path.exists() {
        eprintln!(
            "SKIPPED: {} not found (the CMU eVTOL charge-rate cells): fade fit --stress-charge \
             not run on them",
            path.display()
        );
        return;
    }
    let o = eaplan(&[
        "fade",
        "fit",
        "--stress-charge",
        path.to_str().unwrap(),
        "--format",
        "toml",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The line the example carries, and the warnings of a k within its error of 0.
    assert!(
        stdout(&o).contains("charge = { k = 0.0057, c_ref = 1, c_rate = [0.5, 1.5] }"),
        "{}",
        stdout(&o)
    );
    assert!(
        stderr(&o).contains("within two standard errors"),
        "{}",
        stderr(&o)
    );
    let o = eaplan(&["charge", "fit", "--cells", path.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("k = 0.0057 ± 0.0238")
            && stdout(&o).contains("both criteria prefer no charge term"),
        "{}",
        stdout(&o)
    );
}

/// The example's cell as a cell file.
fn cell_json() -> String {
    let v: toml::Value = toml::from_str(&example()).unwrap();
    serde_json::to_string(&v["pack"]["cell"]).unwrap()
}

/// Charges of the example's cell timed by the model at `r` ohm, as a records CSV.
fn records_at(r: f64) -> String {
    let v: toml::Value = toml::from_str(&example()).unwrap();
    let spec: ea_model::discharge::CellSpec = v["pack"]["cell"].clone().try_into().unwrap();
    let cell = spec.validate().unwrap();
    let mut out = String::from("# made by the model\nc_rate,start_depth_mah,time_s\n");
    for (c, x) in [(0.5, 2500.0), (1.0, 1700.0), (2.0, 3000.0)] {
        let ch = ea_model::charge::ChargeSpec::cc_cv(c, 4.2)
            .validate()
            .unwrap();
        let t = ea_model::charge::CellCharge::new(&cell, 4.2, &ch, 3.0, Some(r))
            .unwrap()
            .time(x, 1.0, 0.0)
            .unwrap();
        out.push_str(&format!("{c},{x},{}\n", t.cc_s + t.cv_s));
    }
    out
}
