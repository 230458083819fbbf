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
