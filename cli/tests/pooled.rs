//! `eaplan fade fit --pooled --cell-col NAME` through the binary (issue 21 §2): the table, the
//! JSON (per-cell rows and the population), the `[[fade]]` block whose `[fade.uncertainty]`
//! carries the population's spread and that `--config` accepts with `--draws`, and bad input
//! (exit 2, one line).

mod common;
use common::{eaplan, usage_error};

const FILE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../tests/data/fade/pooled_sqrt.csv"
);

fn pooled(extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "fade",
        "fit",
        "--capacity",
        FILE,
        "--x",
        "flights",
        "--y",
        "capacity_ah",
        "--pooled",
    ];
    args.extend(extra);
    eaplan(&args)
}

fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("eaplan-pooled-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn the_table_has_a_row_per_cell_and_the_population() {
    let o = pooled(&[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t = String::from_utf8(o.stdout).unwrap();
    assert!(
        t.starts_with("Pooled capacity law sqrt (lowest BIC of 4 laws, 4 cells, 48 checks"),
        "{t}"
    );
    for c in ["c1 ", "c2 ", "c3 ", "c4 ", "population (a new pack)"] {
        assert!(t.lines().any(|l| l.starts_with(c)), "{c}: {t}");
    }
}

#[test]
fn json_gives_each_cells_factor_and_the_population_spread() {
    let o = pooled(&["--format", "json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["chosen"], "sqrt");
    assert_eq!(v["inputs"]["cell_col"], "cell");
    let packs = v["packs"].as_array().unwrap();
    assert_eq!(packs.len(), 4);
    // the known factors 0.8, 0.9, 1.1, 1.25 about their geometric mean 1.0
    let g = [0.8f64, 0.9, 1.1, 1.25].iter().map(|f| f.ln()).sum::<f64>() / 4.0;
    for (p, f) in packs.iter().zip([0.8f64, 0.9, 1.1, 1.25]) {
        let fac = &p["factor"];
        let want = (f.ln() - g).exp();
        let p50 = fac["p50"].as_f64().unwrap();
        assert!((p50 / want - 1.0).abs() < 0.02, "{p}: want {want}");
        assert!(fac["p10"].as_f64().unwrap() < p50 && p50 < fac["p90"].as_f64().unwrap());
        for k in ["flights_p10", "flights_p50", "flights_p90"] {
            assert!(p["prediction"][k].as_f64().is_some(), "{k}: {p}");
        }
    }
    let pop = &v["population"];
    let sigma = pop["alpha_spread"].as_f64().unwrap();
    let sd = {
        let l: Vec<f64> = [0.8f64, 0.9, 1.1, 1.25]
            .iter()
            .map(|f| f.ln() - g)
            .collect();
        (l.iter().map(|x| x * x).sum::<f64>() / 4.0).sqrt()
    };
    // the ML spread of four nearly noise-free factors is their own spread
    assert!((sigma / sd - 1.0).abs() < 0.05, "{sigma} vs {sd}");
    assert!(pop["alpha_spread_se"].as_f64().unwrap() > 0.0);
    let b = &pop["prediction"];
    assert!(b["flights_p10"].as_f64() < b["flights_p50"].as_f64());
    assert_eq!(v["envelope"]["cells"], 4);
}

#[test]
fn the_toml_block_carries_the_spread_and_draws_from_it() {
    let o = pooled(&["--format", "toml"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let block = String::from_utf8(o.stdout).unwrap();
    assert!(
        block.contains("name = \"pooled-sqrt\"") && block.contains("law = \"sqrt\""),
        "{block}"
    );
    assert!(block.contains("alpha_spread = "), "{block}");
    let log: f64 = block
        .lines()
        .find_map(|l| l.strip_prefix("log_covariance = [["))
        .and_then(|l| l.strip_suffix("]]"))
        .unwrap()
        .parse()
        .unwrap();
    let v: serde_json::Value =
        serde_json::from_slice(&pooled(&["--format", "json"]).stdout).unwrap();
    let l = &v["laws"][1];
    let (s, se) = (l["sigma"].as_f64().unwrap(), l["mu_se"].as_f64().unwrap());
    assert!((log - (s * s + se * se)).abs() < 1e-12 * log, "{log}");
    let cfg = scratch("toml").join("block.toml");
    std::fs::write(&cfg, &block).unwrap();
    let cfg = cfg.display().to_string();
    let o = eaplan(&[
        "lifetime", "--config", &cfg, "--speed", "100kmh", "--draws", "200", "--format", "json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let b = &v["results"][0]["bands"]["cycles"];
    assert!(
        b["p10"].as_f64().unwrap() < b["p90"].as_f64().unwrap(),
        "{b}"
    );
}

#[test]
fn bad_pooled_input_is_one_line_exit_2() {
    let d = scratch("bad");
    let write = |name: &str, text: &str| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    };
    let one = write(
        "one.csv",
        "cell,flights,capacity_ah\na,0,3\na,50,2.9\na,100,2.85\n",
    );
    let short = write(
        "short.csv",
        "cell,flights,capacity_ah\na,0,3\na,50,2.9\na,100,2.85\nb,0,3\nb,50,2.95\n",
    );
    let bad = write(
        "bad.csv",
        "cell,flights,capacity_ah\na,0,3\na,50,2.9\na,100,2.85\nb,0,3\nb,50,NaN\nb,100,2.8\n",
    );
    let base = |f: &str, extra: &[&str]| {
        let mut a = vec![
            "fade".to_string(),
            "fit".into(),
            "--capacity".into(),
            f.into(),
            "--x".into(),
            "flights".into(),
            "--y".into(),
            "capacity_ah".into(),
            "--pooled".into(),
        ];
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let run = |a: Vec<String>, needle: &str| {
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        usage_error(&a, needle)
    };
    run(
        base(&one, &[]),
        "one.csv: 1 cell: a pooled fit needs at least 2 cells or packs",
    );
    run(
        base(&short, &[]),
        "short.csv: cell b: 2 capacity checks: a pooled fit needs at least 3 per cell",
    );
    run(
        base(&bad, &[]),
        "bad.csv:6: column capacity_ah: NaN is not a finite number",
    );
    run(
        base(&one, &["--cell-col", "pack"]),
        "one.csv:1: no column \"pack\" (--cell-col); found cell, flights, capacity_ah",
    );
    // --cell-col without --pooled is a usage error of clap (exit 2)
    let o = eaplan(&["fade", "fit", "--capacity", FILE, "--cell-col", "cell"]);
    assert_eq!(o.status.code(), Some(2));
}

const LOAD: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../tests/data/fade/pooled_load.csv"
);

fn pooled_load(extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "fade",
        "fit",
        "--capacity",
        LOAD,
        "--x",
        "flights",
        "--y",
        "capacity_ah",
        "--pooled",
    ];
    args.extend(extra);
    eaplan(&args)
}

#[test]
fn a_covariate_takes_its_share_of_the_spread() {
    // six cells, factor e^(0.1 (load_a − 14)) times residuals of about 4 %
    let json = |extra: &[&str]| {
        let mut a = vec!["--format", "json"];
        a.extend(extra);
        let o = pooled_load(&a);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    let plain = json(&[]);
    let v = json(&["--covariate", "load_a", "--covariate-at", "load_a=14"]);
    assert!(plain["laws"][0].get("covariates").is_none());
    assert!(plain["packs"][0].get("covariates").is_none());
    assert_eq!(v["inputs"]["covariates"], serde_json::json!(["load_a"]));
    let law = v["laws"]
        .as_array()
        .unwrap()
        .iter()
        .find(|l| l["law"] == v["chosen"])
        .unwrap();
    let c = &law["covariates"][0];
    assert_eq!(c["name"], "load_a");
    assert_eq!(c["reference"], 14.0);
    let (slope, se) = (
        c["slope"].as_f64().unwrap(),
        c["slope_se"].as_f64().unwrap(),
    );
    assert!((slope - 0.1).abs() < 2.0 * se, "{c}");
    let s = v["population"]["alpha_spread"].as_f64().unwrap();
    let s_plain = plain["population"]["alpha_spread"].as_f64().unwrap();
    assert!(s < 0.08 && s_plain > 0.2, "{s} {s_plain}");
    assert_eq!(v["population"]["covariates"]["load_a"], 14.0);
    assert_eq!(v["packs"][5]["covariates"]["load_a"], 18.0);
    // the block at load_a = 14 says so, its log_covariance the residual spread's
    let o = pooled_load(&[
        "--covariate",
        "load_a",
        "--covariate-at",
        "load_a=14",
        "--format",
        "toml",
    ]);
    assert!(o.status.success());
    let t = String::from_utf8(o.stdout).unwrap();
    assert!(
        t.contains("covariates of ln alpha (slope per unit, se): load_a 0.09")
            && t.contains("this block is the population at load_a = 14"),
        "{t}"
    );
    // the table names the slope
    let o = pooled_load(&["--covariate", "load_a"]);
    let t = String::from_utf8(o.stdout).unwrap();
    assert!(
        t.contains("Covariates of ln alpha") && t.contains("load_a slope 0.09"),
        "{t}"
    );
}

#[test]
fn bad_covariates_are_one_line_exit_2() {
    let d = scratch("cov");
    let write = |name: &str, text: &str| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    };
    let rows = |f: &dyn Fn(usize, usize) -> String| {
        let mut s = String::from("cell,load,flights,capacity_ah\n");
        for c in 0..4 {
            for k in 0..3 {
                s.push_str(&format!(
                    "c{c},{},{},{}\n",
                    f(c, k),
                    50 * k,
                    3.0 - 0.01 * (k * (c + 1)) as f64
                ));
            }
        }
        s
    };
    let good = |c: usize, _| format!("{}", 10 + 2 * c);
    let varying = write(
        "varying.csv",
        &rows(&|c, k| {
            if c == 1 && k == 2 {
                "13".into()
            } else {
                good(c, k)
            }
        }),
    );
    let missing = write(
        "missing.csv",
        &rows(&|c, k| {
            if c == 2 && k == 0 {
                String::new()
            } else {
                good(c, k)
            }
        }),
    );
    let inf = write(
        "inf.csv",
        &rows(&|c, k| if c == 3 { "inf".into() } else { good(c, k) }),
    );
    let constant = write("constant.csv", &rows(&|_, _| "7".into()));
    let fine = write("fine.csv", &rows(&good));
    let run = |f: &str, extra: &[&str], needle: &str| {
        let mut a = vec![
            "fade",
            "fit",
            "--capacity",
            f,
            "--x",
            "flights",
            "--y",
            "capacity_ah",
            "--pooled",
        ];
        a.extend(extra);
        usage_error(&a, needle)
    };
    run(
        &varying,
        &["--covariate", "load"],
        "varying.csv:7: column load: 13 differs from cell c1's 12 on line 5: a covariate is one value per cell",
    );
    run(
        &missing,
        &["--covariate", "load"],
        "missing.csv:8: column load: empty cell: the covariate --covariate load needs a value on every row of cell c2",
    );
    run(
        &inf,
        &["--covariate", "load"],
        "inf.csv:11: column load: inf is not a finite number",
    );
    run(
        &constant,
        &["--covariate", "load"],
        "covariate load is 7 for every cell: a constant says nothing of the spread (drop it)",
    );
    run(
        &fine,
        &["--covariate", "temp_c"],
        "fine.csv:1: column temp_c: no column \"temp_c\" (--covariate)",
    );
    run(
        &fine,
        &["--covariate", "load", "--covariate-at", "temp_c=3"],
        "invalid --covariate-at: temp_c is not one of --covariate (load)",
    );
    run(
        &fine,
        &["--covariate", "load", "--covariate-at", "load=x"],
        "the value is not a finite number",
    );
    // --covariate without --pooled: clap's usage error
    let o = eaplan(&["fade", "fit", "--capacity", FILE, "--covariate", "load"]);
    assert_eq!(o.status.code(), Some(2));
}
