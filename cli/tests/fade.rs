//! `eaplan fade fit` against the real binary: synthetic capacity checks with a known truth, the
//! real VAH01 checks (skipped when the shared data are absent), the TOML block read back by
//! `--config`, and bad input.

mod common;
use common::{eaplan, refused_with, usage_error, usage_error_of};

struct Scratch(std::path::PathBuf);

impl Scratch {
    fn new(tag: &str) -> Self {
        let d = std::env::temp_dir().join(format!("eaplan-fade-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        Scratch(d)
    }
    fn write(&self, name: &str, text: &str) -> String {
        let p = self.0.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Q = 3 (1 − 0.002 √n) with ±2 mAh of deterministic noise, a check every 50 flights.
fn synthetic() -> String {
    let mut s = String::from("flights,capacity_ah\n");
    for k in 0..=20 {
        let n = 50.0 * k as f64;
        let e = ((k * 7919 + 13) % 101) as f64 / 50.0 - 1.0;
        s.push_str(&format!(
            "{n},{}\n",
            3.0 * (1.0 - 0.002 * n.sqrt()) + 0.002 * e
        ));
    }
    s
}

#[test]
fn synthetic_truth_is_recovered_in_json() {
    let s = Scratch::new("syn");
    let f = s.write("syn.csv", &synthetic());
    let o = eaplan(&[
        "fade",
        "fit",
        "--capacity",
        &f,
        "--x",
        "flights",
        "--y",
        "capacity_ah",
        "--format",
        "json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["command"], "fade fit");
    assert_eq!(v["chosen"], "sqrt");
    let laws = v["laws"].as_array().unwrap();
    assert_eq!(laws.len(), 4);
    let sqrt = laws.iter().find(|l| l["law"] == "sqrt").unwrap();
    let a = sqrt["params"]["alpha"].as_f64().unwrap();
    let se = sqrt["stderr"]["alpha"].as_f64().unwrap();
    assert!((a - 0.002).abs() < 4.0 * se, "{a} ± {se}");
    for k in ["rmse", "aic", "bic"] {
        assert!(sqrt[k].as_f64().unwrap().is_finite());
    }
    let p = &v["prediction"];
    let (p10, p50, p90) = (
        p["flights_p10"].as_f64().unwrap(),
        p["flights_p50"].as_f64().unwrap(),
        p["flights_p90"].as_f64().unwrap(),
    );
    // truth: ((1 − 0.8)/0.002)² = 10 000 flights
    assert!(p10 <= p50 && p50 <= p90 && (p50 - 1e4).abs() < 500.0, "{p}");
    assert_eq!(v["envelope"]["points"], 21);
    // warnings are in the JSON and on stderr, never on stdout
    let err = String::from_utf8(o.stderr).unwrap();
    let w = v["warnings"].as_array().unwrap();
    assert!(!w.is_empty());
    assert_eq!(err.lines().count(), w.len(), "{err}");
    assert!(err.lines().all(|l| l.starts_with("warning: ")));
}

#[test]
fn toml_block_is_accepted_by_config() {
    let s = Scratch::new("toml");
    let f = s.write("syn.csv", &synthetic());
    let o = eaplan(&[
        "fade",
        "fit",
        "--capacity",
        &f,
        "--x",
        "flights",
        "--y",
        "capacity_ah",
        "--format",
        "toml",
        "--stress",
        "2",
    ]);
    assert!(o.status.success());
    let block = String::from_utf8(o.stdout).unwrap();
    assert!(
        block.contains("[[fade]]") && block.contains("law = \"sqrt\""),
        "{block}"
    );
    assert!(block.contains("unit stress"), "{block}");
    assert!(
        block.contains("[fade.uncertainty]") && block.contains("covariance = [["),
        "{block}"
    );
    // α at unit stress: half the fitted 0.002
    let alpha: f64 = block
        .lines()
        .find_map(|l| l.strip_prefix("alpha = "))
        .unwrap()
        .parse()
        .unwrap();
    assert!((alpha - 0.001).abs() < 1e-4, "{alpha}");
    let base = String::from_utf8(eaplan(&["config", "--default"]).stdout).unwrap();
    let head = &base[..base.find("[[fade]]").unwrap()];
    let cfg = s.write("scenario.toml", &format!("{head}{block}"));
    let o = eaplan(&[
        "sweep", "--config", &cfg, "--speed", "100..100", "--format", "json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v.to_string().contains("fitted-sqrt"), "{v}");
}

#[test]
fn vah01_capacity_checks_table() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../shared/data/cmu-evtol-vah01/rpt_capacity_VAH01.csv"
    );
    if !std::path::Path::new(path).exists() {
        eprintln!("skipped: {path} is absent (the shared CMU eVTOL data)");
        return;
    }
    let o = eaplan(&["fade", "fit", "--capacity", path]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8(o.stdout).unwrap();
    let first = out.lines().next().unwrap();
    assert!(first.starts_with("Capacity law "), "{out}");
    assert!(first.contains("18 checks over flights 0 to 829"), "{first}");
    for law in ["linear", "sqrt", "sqrt-exp", "power"] {
        assert!(out.lines().any(|l| l.starts_with(law)), "{out}");
    }
    let o = eaplan(&["fade", "fit", "--capacity", path, "--format", "json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let p50 = v["prediction"]["flights_p50"].as_f64().unwrap();
    // measured: 81.5 % of the first RPT after 829 missions, so 80 % comes after it
    assert!(p50 > 829.0 && p50 < 1500.0, "{p50}");
    assert_ne!(v["chosen"], "linear");
}

#[test]
fn bad_capacity_files_exit_2_with_one_line() {
    let s = Scratch::new("bad");
    let rising = s.write(
        "rising.csv",
        "missions_before_rpt,rpt_capacity_Ah\n0,3.0\n50,2.9\n100,3.2\n",
    );
    usage_error(
        &["fade", "fit", "--capacity", &rising],
        "rising.csv:4: column rpt_capacity_ah: capacity 3.2 Ah rises",
    );
    let order = s.write(
        "order.csv",
        "missions_before_rpt,rpt_capacity_Ah\n0,3.0\n50,2.9\n50,2.8\n",
    );
    usage_error(
        &["fade", "fit", "--capacity", &order],
        "order.csv:4: column missions_before_rpt: flights 50 after 50",
    );
    let few = s.write(
        "few.csv",
        "missions_before_rpt,rpt_capacity_Ah\n0,3.0\n50,2.9\n",
    );
    usage_error(
        &["fade", "fit", "--capacity", &few],
        "at least 3 are needed",
    );
    let nan = s.write(
        "nan.csv",
        "missions_before_rpt,rpt_capacity_Ah\n0,3.0\n50,NaN\n",
    );
    usage_error(
        &["fade", "fit", "--capacity", &nan],
        "nan.csv:3: column rpt_capacity_ah: NaN is not a finite number",
    );
    usage_error(
        &["fade", "fit", "--capacity", &few, "--x", "cycles"],
        "no column \"cycles\" (--x)",
    );
    usage_error(
        &["fade", "fit", "--capacity", &rising, "--eol", "1.5"],
        "invalid value '1.5' for '--eol <SOH>': expected a value in (0%, 100%]",
    );
    usage_error(
        &["fade", "fit", "--capacity", &rising, "--eol", "1"],
        "invalid --eol 1: expected a fraction of the first capacity in (0, 1)",
    );
    // a percentage is a fraction (audit G11)
    let o = eaplan(&[
        "fade",
        "fit",
        "--capacity",
        &few,
        "--eol",
        "80%",
        "--format",
        "json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap_or_default();
    assert!(
        v["inputs"]["eol_soh"] == 0.8 || String::from_utf8_lossy(&o.stderr).contains("at least 3"),
        "{v}"
    );
    let dir = s.0.to_str().unwrap().to_string();
    usage_error(&["fade", "fit", "--capacity", &dir], "is a directory");
    usage_error(
        &["fade", "fit", "--capacity", "/nonexistent/c.csv"],
        "cannot read /nonexistent/c.csv: no such file",
    );
}

/// R = 0.03 (1 + 4e-4 n) with ±0.2 mΩ of deterministic noise, a measurement every 50 flights.
fn synthetic_resistance() -> String {
    let mut s = String::from("flights,r_ohm,other\n");
    for k in 0..=16 {
        let n = 50.0 * k as f64;
        let e = ((k * 7919 + 13) % 101) as f64 / 50.0 - 1.0;
        s.push_str(&format!("{n},{},x\n", 0.03 * (1.0 + 4e-4 * n) + 2e-4 * e));
    }
    s
}

#[test]
fn resistance_fit_recovers_synthetic_truth_in_json_and_toml() {
    let s = Scratch::new("res");
    let f = s.write("r.csv", &synthetic_resistance());
    let args = [
        "fade",
        "fit",
        "--resistance",
        &f,
        "--x",
        "flights",
        "--y",
        "r_ohm",
    ];
    let o = eaplan(&[&args[..], &["--format", "json"]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let r = &v["resistance"];
    assert_eq!(r["chosen"], "linear", "{r}");
    let lin = &r["laws"][0];
    assert_eq!(lin["law"], "linear");
    let (a, se) = (
        lin["params"]["alpha"].as_f64().unwrap(),
        lin["stderr"]["alpha"].as_f64().unwrap(),
    );
    assert!((a - 4e-4).abs() < 4.0 * se && se < 4e-5, "{lin}");
    let r0 = lin["params"]["r0_ohm"].as_f64().unwrap();
    assert!((r0 - 0.03).abs() < 5e-4, "{lin}");
    assert!(lin["rmse"].as_f64().unwrap() < 3e-4);
    assert!(lin["aic"].is_number() && lin["bic"].is_number());
    assert_eq!(r["envelope"]["flights_to"], 800.0);
    assert!(v.get("laws").is_none(), "no capacity fit was asked: {v}");
    // TOML at unit stress: α / 2
    let o = eaplan(&[&args[..], &["--format", "toml", "--stress", "2"]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t = String::from_utf8(o.stdout).unwrap();
    let line = t
        .lines()
        .find(|l| l.starts_with("resistance = { law = \"linear\", alpha = "))
        .unwrap_or_else(|| panic!("{t}"));
    let alpha: f64 = line
        .trim_end_matches(" }")
        .rsplit("= ")
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((alpha - 2e-4).abs() < 2e-5, "{alpha}");
    assert!(t.contains("R0 = 3.0"), "{t}");
}

#[test]
fn vah01_dcir_resistance_fit() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../shared/data/cmu-evtol-vah01/dcir_VAH01.csv"
    );
    if !std::path::Path::new(path).exists() {
        eprintln!("skipped: {path} is absent (the shared CMU eVTOL data)");
        return;
    }
    let o = eaplan(&[
        "fade",
        "fit",
        "--resistance",
        path,
        "--x",
        "missions_before_rpt",
        "--y",
        "dcir_60pct_30s_ohm",
        "--format",
        "json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let r = &v["resistance"];
    let chosen = r["laws"]
        .as_array()
        .unwrap()
        .iter()
        .find(|l| l["law"] == r["chosen"])
        .unwrap();
    // the measured 30 s DCIR at 60 % SOC grows from 35 mΩ to 46 mΩ over 800 missions
    let r0 = chosen["params"]["r0_ohm"].as_f64().unwrap();
    assert!((0.028..0.036).contains(&r0), "{chosen}");
    let alpha = chosen["params"]["alpha"].as_f64().unwrap();
    let growth = match r["chosen"].as_str().unwrap() {
        "linear" => alpha * 800.0,
        "sqrt" => alpha * 800f64.sqrt(),
        _ => alpha * 800f64.powf(chosen["params"]["z"].as_f64().unwrap()),
    };
    // The growth is convex (5 % over the first 400 missions, 25 % over the next 400): the
    // power law fits it best, with z near 2.
    assert_eq!(r["chosen"], "power", "{r}");
    let z = chosen["params"]["z"].as_f64().unwrap();
    assert!((1.5..2.5).contains(&z), "{chosen}");
    assert!((0.2..0.5).contains(&growth), "{chosen}");
    assert!(chosen["rmse"].as_f64().unwrap() < 3e-3, "{chosen}");
    assert_eq!(r["envelope"]["points"], 17);
}

#[test]
fn bad_resistance_files_exit_2_with_one_line() {
    let s = Scratch::new("badres");
    let few = s.write("few.csv", "n,r\n0,0.03\n50,0.031\n");
    let order = s.write("order.csv", "n,r\n0,0.03\n50,0.031\n40,0.032\n");
    let nan = s.write("nan.csv", "n,r\n0,0.03\n50,NaN\n100,0.032\n");
    let run = |f: &str| eaplan(&["fade", "fit", "--resistance", f, "--x", "n", "--y", "r"]);
    refused_with(&run(&few), &few, 2, "2 resistance measurements: at least 3");
    refused_with(&run(&order), &order, 2, "flights 40 after 50");
    refused_with(&run(&nan), &nan, 2, "NaN is not a finite number");
    usage_error(
        &["fade", "fit", "--resistance", &few, "--x", "n"],
        "no column \"dcir_60pct_30s_ohm\"",
    );
}

/// The fitted synthetic block with `envelope` replaced, appended to the default scenario.
fn scenario_with_envelope(s: &Scratch, envelope: &str) -> String {
    let f = s.write("syn.csv", &synthetic());
    let o = eaplan(&[
        "fade",
        "fit",
        "--capacity",
        &f,
        "--x",
        "flights",
        "--y",
        "capacity_ah",
        "--format",
        "toml",
        "--c-rate",
        "0.5..2",
        "--dod",
        "0.5..1",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let block = String::from_utf8(o.stdout).unwrap();
    let table = "[fade.envelope]\nflights = [0.0, 1000.0]\nc_rate = [0.5, 2.0]\ndod = [0.5, 1.0]\n";
    assert!(block.contains(table), "{block}");
    // the block's own envelope replaced by `envelope`, written among the block's keys
    let block = block
        .replace(table, "")
        .replace("[[fade]]\n", &format!("[[fade]]\n{envelope}\n"));
    let base = String::from_utf8(eaplan(&["config", "--default"]).stdout).unwrap();
    let head = &base[..base.find("[[fade]]").unwrap()];
    s.write("scenario.toml", &format!("{head}{block}\n"))
}

fn lifetime_warnings(cfg: &str) -> Vec<String> {
    let o = eaplan(&[
        "lifetime", "--config", cfg, "--speed", "100kmh", "--format", "json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let w: Vec<String> = v["warnings"]
        .as_array()
        .map(|a| a.iter().map(|x| x.as_str().unwrap().to_string()).collect())
        .unwrap_or_default();
    // the same warnings on stderr
    let err = String::from_utf8_lossy(&o.stderr);
    for x in &w {
        assert!(err.contains(x.as_str()), "{err}");
    }
    w
}

#[test]
fn a_block_flown_inside_its_envelope_warns_nothing_outside_names_it() {
    // The default scenario at 100 km/h: 13 453 flights at 0.87 C, first DOD 1 (full discharge).
    let s = Scratch::new("env");
    let inside = scenario_with_envelope(
        &s,
        "envelope = { flights = [0.0, 12500.0], c_rate = [0.5, 2.0], dod = [0.5, 1.0] }",
    );
    let w = lifetime_warnings(&inside);
    assert!(w.iter().all(|w| !w.contains("fade[")), "{w:?}");
    let cases = [
        (
            "envelope = { flights = [0.0, 1000.0] }",
            "fade[fitted-sqrt]: 1 of 1 lives fly a life of 13453 flights, outside the range [0, 1000] flights",
        ),
        (
            "envelope = { c_rate = [1.5, 3.0] }",
            "fade[fitted-sqrt]: 1 of 1 lives fly a first-flight C-rate of 0.866543 C, outside the range [1.5, 3] C",
        ),
        (
            "envelope = { dod = [0.2, 0.6] }",
            "fade[fitted-sqrt]: 1 of 1 lives fly a first-flight DOD of 1, outside the range [0.2, 0.6]",
        ),
    ];
    for (env, want) in cases {
        let w = lifetime_warnings(&scenario_with_envelope(&s, env));
        assert_eq!(w.iter().filter(|w| w.contains("fade[")).count(), 1, "{w:?}");
        assert!(w.iter().any(|w| w.contains(want)), "{want}: {w:?}");
    }
    // the sweep warns too, counting its lives
    let cfg = scenario_with_envelope(&s, "envelope = { flights = [0.0, 1000.0] }");
    let o = eaplan(&[
        "sweep",
        "--config",
        &cfg,
        "--speed",
        "100kmh..120kmh:20kmh",
        "--format",
        "json",
    ]);
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("fade[fitted-sqrt]: 2 of 2 lives fly a life of"),
        "{err}"
    );
}

#[test]
fn bad_envelopes_exit_2_naming_the_key() {
    let s = Scratch::new("badenv");
    for (env, want) in [
        (
            "envelope = { flights = [100.0, 10.0] }",
            "fade[fitted-sqrt].envelope.flights",
        ),
        (
            "envelope = { dod = [0.5, 1.5] }",
            "fade[fitted-sqrt].envelope.dod",
        ),
        ("envelope = { c_rate = [-1.0, 1.0] }", "[-1, 1] 1/h"),
        ("envelope = { flight = [0.0, 1.0] }", "unknown field"),
    ] {
        let cfg = scenario_with_envelope(&s, env);
        usage_error(&["lifetime", "--config", &cfg, "--speed", "100kmh"], want);
    }
    let f = s.write("syn2.csv", &synthetic());
    for (flag, v, want) in [
        ("--c-rate", "2..1", "0 <= LO <= HI"),
        (
            "--dod",
            "0.5..1.2",
            "a depth of discharge is a fraction in [0, 1]",
        ),
        ("--c-rate", "abc", "expected LO..HI"),
    ] {
        usage_error_of(
            &eaplan(&[
                "fade",
                "fit",
                "--capacity",
                &f,
                "--x",
                "flights",
                "--y",
                "capacity_ah",
                flag,
                v,
            ]),
            want,
        );
    }
}

#[test]
fn a_segment_life_beyond_its_envelope_warns() {
    // examples/evtol-vtc6: 875 flights at a mean 2.13 C and first DOD ≈ 0.56.
    let t = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/evtol-vtc6/scenario.toml"
    ))
    .unwrap();
    // The committed block records the data's envelope; each case replaces it.
    let own = t.lines().find(|l| l.starts_with("envelope = ")).unwrap();
    let s = Scratch::new("segenv");
    let run = |env: &str| {
        let cfg = s.write("v.toml", &t.replace(own, env));
        let o = eaplan(&["lifetime", "--config", &cfg, "--format", "json"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let w: Vec<String> = v["warnings"]
            .as_array()
            .map(|a| a.iter().map(|x| x.as_str().unwrap().to_string()).collect())
            .unwrap_or_default();
        // The example's charge time is uncalibrated (issue 20): said in its own warning,
        // whatever the envelope.
        w.into_iter()
            .filter(|w| !w.starts_with("the charge time (charge_min)"))
            .collect::<Vec<_>>()
    };
    let inside =
        run("envelope = { flights = [0.0, 829.0], c_rate = [1.0, 3.0], dod = [0.5, 0.6] }");
    assert!(
        inside.iter().all(|w| !w.contains("fade[vah01]")),
        "{inside:?}"
    );
    let outside =
        run("envelope = { flights = [0.0, 700.0], c_rate = [1.0, 3.0], dod = [0.5, 0.6] }");
    assert_eq!(
        outside,
        [
            "fade[vah01]: 1 of 1 lives fly a life of 875 flights, outside the range [0, 700] flights its law was fitted on (by more than 10 %): an extrapolation"
        ]
    );
}

/// `Q = 3 (1 − 0.002 √n − 0.01 e^{n/600})`, a knee, with ±1 mAh of deterministic noise, a
/// check every 40 flights to 1000.
fn synthetic_knee() -> String {
    let mut s = String::from("flights,capacity_ah\n");
    for k in 0..=25 {
        let n = 40.0 * k as f64;
        let e = ((k * 7919 + 13) % 101) as f64 / 50.0 - 1.0;
        let q = 3.0 * (1.0 - 0.002 * n.sqrt() - 0.01 * (n / 600.0).exp()) + 0.001 * e;
        s.push_str(&format!("{n},{q}\n"));
    }
    s
}

fn fit_args<'a>(f: &'a str, format: &'a str) -> Vec<&'a str> {
    vec![
        "fade",
        "fit",
        "--capacity",
        f,
        "--x",
        "flights",
        "--y",
        "capacity_ah",
        "--format",
        format,
    ]
}

/// The cycles of every scenario of `cfg` at 100 km/h.
fn lives(cfg: &str) -> Vec<u64> {
    let o = eaplan(&[
        "lifetime", "--config", cfg, "--speed", "100kmh", "--format", "json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    v["summary"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["cycles"].as_u64().unwrap())
        .collect()
}

#[test]
fn the_serialised_block_flies_the_lives_of_the_fitted_law() {
    let s = Scratch::new("lives");
    for (name, data, law) in [
        ("sqrt.csv", synthetic(), "sqrt"),
        ("knee.csv", synthetic_knee(), "sqrt-exp"),
    ] {
        let f = s.write(name, &data);
        let o = eaplan(&fit_args(&f, "json"));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["chosen"], law, "{v}");
        let chosen = v["laws"]
            .as_array()
            .unwrap()
            .iter()
            .find(|l| l["law"] == law)
            .unwrap();
        // the block as the CLI wrote it by hand before it was serialised from a FadeSpec
        let p = &chosen["params"];
        let mut by_hand = format!(
            "[[fade]]\nname = \"fitted-{law}\"\nlaw = \"{law}\"\nalpha = {:?}\n",
            p["alpha"].as_f64().unwrap()
        );
        if law == "sqrt-exp" {
            by_hand.push_str(&format!(
                "alpha_exp = {:?}\nbeta = {:?}\n",
                p["alpha_exp"].as_f64().unwrap(),
                p["beta"].as_f64().unwrap()
            ));
        }
        let o = eaplan(&fit_args(&f, "toml"));
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let block = String::from_utf8(o.stdout).unwrap();
        let serialised = s.write(&format!("{name}.toml"), &block);
        let hand = s.write(&format!("{name}.hand.toml"), &by_hand);
        let (a, b) = (lives(&serialised), lives(&hand));
        assert_eq!(a, b, "{block}\n{by_hand}");
        assert!(a[0] > 100, "{a:?}");
    }
}

#[test]
fn newcomer_a_fitted_block_with_a_parameter_on_its_bound_flies_with_draws() {
    // The newcomer review (issue 18): the VAH01 block failed on draw 2 with a negative
    // alpha_exp (beta on its bound, its standard error 1.7 times beta). The block now draws in
    // log space and holds a parameter the data do not pin.
    let s = Scratch::new("draws");
    let vah01 = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../shared/data/cmu-evtol-vah01/rpt_capacity_VAH01.csv"
    );
    let knee = s.write("knee.csv", &synthetic_knee());
    let mut files = vec![(knee, "flights", "capacity_ah")];
    if std::path::Path::new(vah01).exists() {
        files.push((vah01.to_string(), "missions_before_rpt", "rpt_capacity_Ah"));
    } else {
        eprintln!("skipped the VAH01 case: {vah01} is absent (the shared CMU eVTOL data)");
    }
    for (f, x, y) in &files {
        let o = eaplan(&[
            "fade",
            "fit",
            "--capacity",
            f,
            "--x",
            x,
            "--y",
            y,
            "--format",
            "toml",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let block = String::from_utf8(o.stdout).unwrap();
        assert!(block.contains("log_covariance = [["), "{block}");
        let err = String::from_utf8(o.stderr).unwrap();
        if block.contains("is fixed in the draws") {
            assert!(
                err.contains("hold it fixed and draw the others given it"),
                "{err}"
            );
        }
        let cfg = s.write("block.toml", &block);
        let o = eaplan(&[
            "lifetime", "--config", &cfg, "--speed", "100kmh", "--draws", "200", "--format", "json",
        ]);
        assert!(
            o.status.success(),
            "{f}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let b = &v["results"][0]["bands"]["cycles"];
        let (p10, p90) = (b["p10"].as_f64().unwrap(), b["p90"].as_f64().unwrap());
        assert!(p10 < p90, "{f}: {b}");
    }
    if files.len() == 2 {
        let o = eaplan(&[
            "fade",
            "fit",
            "--capacity",
            vah01,
            "--x",
            "missions_before_rpt",
            "--y",
            "rpt_capacity_Ah",
            "--format",
            "toml",
        ]);
        let block = String::from_utf8(o.stdout).unwrap();
        assert!(
            block.contains("# beta = 1658 is fixed in the draws: it sits on a bound of the fit"),
            "{block}"
        );
    }
}

#[test]
fn the_prediction_always_carries_p10_p50_p90() {
    // A slow fade under noise: some parameter draws never fade to 0.8 within the horizon, so
    // P90 is a lower bound, stated, never an omitted key.
    let mut t = String::from("flights,capacity_ah\n");
    for k in 0..=10 {
        let e = ((k * 7919 + 13) % 101) as f64 / 50.0 - 1.0;
        t.push_str(&format!(
            "{},{}\n",
            10 * k,
            3.0 * (1.0 - 1e-5 * f64::from(k * 10)) + 0.006 * e
        ));
    }
    let s = Scratch::new("p90");
    for (name, text) in [("slow.csv", t), ("sqrt.csv", synthetic())] {
        let f = s.write(name, &text);
        let o = eaplan(&fit_args(&f, "json"));
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let p = v["prediction"].as_object().unwrap();
        let keys: Vec<&str> = p.keys().map(String::as_str).collect();
        assert_eq!(
            keys,
            [
                "eol_soh",
                "flights_p10",
                "flights_p50",
                "flights_p90",
                "flights_p10_is_lower_bound",
                "flights_p50_is_lower_bound",
                "flights_p90_is_lower_bound",
                "band",
                "horizon_flights",
                "evidence",
                "per_law"
            ],
            "{name}"
        );
        assert_eq!(p["evidence"], "akaike-weights");
        let per_law = p["per_law"].as_array().unwrap();
        assert_eq!(per_law.len(), v["laws"].as_array().unwrap().len());
        let total: f64 = per_law.iter().map(|l| l["weight"].as_f64().unwrap()).sum();
        assert!((total - 1.0).abs() < 1e-12, "{total}");
        for l in per_law {
            for k in [
                "flights_at_optimum",
                "flights_p10",
                "flights_p50",
                "flights_p90",
            ] {
                assert!(l[k].as_f64().unwrap() >= 0.0, "{name}: {l}");
            }
        }
        for k in ["flights_p10", "flights_p50", "flights_p90"] {
            assert!(p[k].as_f64().unwrap() > 0.0, "{name}: {k}");
        }
        let lb = p["flights_p90_is_lower_bound"].as_bool().unwrap();
        let warned = v["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w.as_str().unwrap().contains("P90 flights to SOH 0.8 are beyond the search horizon of 1e8 flights: 1e8 is given as a lower bound"));
        assert_eq!(lb, warned, "{name}: {v}");
        assert_eq!(lb, name == "slow.csv", "{name}: {p:?}");
        if lb {
            assert_eq!(p["flights_p90"], 1e8);
            assert_eq!(p["horizon_flights"], 1e8);
        }
    }
}
