//! Leave-one-pack-out validation of the pooled fit (`ea_fit::pooled`, issue 21) on the real
//! UCF/NASA accelerated-life packs, `../shared/data/ucf_nasa_alt_18650_packs/` (skipped with a
//! message when the data are absent), pinning the README's table (`<!-- lopo -->`).
//!
//! Checks: the 2.5 A reference discharges (`mission_type = reference_2.5A`), capacity
//! `discharged_Ah` after `regular_missions_completed_before` missions. Threshold: SOH 0.9 of
//! the pack's first reference capacity (13 of the 15 packs reach it; SOH 0.8 only 4), the true
//! life the first crossing, interpolated linearly between checks. For each of the 13: the
//! population of the other packs with at least 3 checks (battery20 has 2), every law, then the
//! pack's posterior given its own checks up to 30 % (50 %) of its true life; the measure is
//! `|ln(P50/true)|` and whether P10 ≤ true ≤ P90.
//!
//! The rows "with the load as covariate" repeat it with each pack's nominal mission load in A
//! (`nominal_load`: 9.3, 12.9, 14.3, 16 or 19 A constant; for the variable packs their stated
//! average, 14.3 or 17 A) as a covariate of the log fade rate (`ea_fit::pooled`, "Covariates"):
//! the others' fit regresses on their loads and the held-out pack's prior is taken at its own.

use std::path::Path;

use ea_fit::pooled::{Covariate, PoolPack, PooledOptions, fit_pooled};

const EOL: f64 = 0.9;

/// The nominal load in A of a `nominal_load` field: the first number followed by `A`
/// (`16.0 A CC` → 16; `"variable, 17.0 A avg (16-19 A)"` → 17).
fn load_a(field: &str) -> f64 {
    let t: Vec<&str> = field.split_whitespace().collect();
    (0..t.len() - 1)
        .find(|&i| t[i + 1] == "A")
        .map(|i| t[i].parse().unwrap())
        .unwrap_or_else(|| panic!("no load in {field}"))
}

fn packs_and_loads(dir: &Path) -> Vec<(PoolPack, f64)> {
    let text = std::fs::read_to_string(dir.join("pack_discharges.csv")).unwrap();
    let mut out: Vec<PoolPack> = Vec::new();
    let mut loads: Vec<f64> = Vec::new();
    for line in text.lines().skip(1) {
        // the nominal_load field may be quoted with commas inside: split from both ends
        let cells: Vec<&str> = line.split(',').collect();
        let k = cells.len();
        let (name, kind) = (cells[0], cells[k - 7]);
        if kind != "reference_2.5A" {
            continue;
        }
        let load = load_a(&cells[1..k - 8].join(","));
        let x: f64 = cells[k - 6].parse().unwrap();
        let y: f64 = cells[k - 3].parse().unwrap();
        if out.last().is_none_or(|p| p.name != name) {
            out.push(PoolPack {
                name: name.into(),
                flights: vec![],
                capacity_ah: vec![],
            });
            loads.push(load);
        }
        let p = out.last_mut().unwrap();
        if p.flights.last().is_some_and(|&l| x <= l) {
            continue; // a repeated reference at the same mission count: the first kept
        }
        p.flights.push(x);
        p.capacity_ah.push(y);
    }
    out.into_iter().zip(loads).collect()
}

/// The first crossing of `eol` × the first capacity, linearly interpolated.
fn life(p: &PoolPack) -> Option<f64> {
    let t = EOL * p.capacity_ah[0];
    (1..p.flights.len()).find_map(|i| {
        let (y0, y1) = (p.capacity_ah[i - 1], p.capacity_ah[i]);
        (y1 <= t)
            .then(|| p.flights[i - 1] + (y0 - t) / (y0 - y1) * (p.flights[i] - p.flights[i - 1]))
    })
}

struct Row {
    name: String,
    truth: f64,
    checks: usize,
    band: [f64; 3],
}

/// Leave one pack out; with `loads`, the load (A) of each pack as a covariate.
fn lopo(all: &[PoolPack], frac: f64, loads: Option<&[f64]>) -> Vec<Row> {
    all.iter()
        .enumerate()
        .filter_map(|(k, p)| life(p).map(|t| (k, p, t)))
        .map(|(k, p, truth)| {
            let keep: Vec<usize> = (0..all.len())
                .filter(|&j| j != k && all[j].flights.len() >= 3)
                .collect();
            let others: Vec<PoolPack> = keep.iter().map(|&j| all[j].clone()).collect();
            let options = PooledOptions {
                eol_soh: EOL,
                covariates: loads
                    .map(|l| Covariate {
                        name: "load_a".into(),
                        values: keep.iter().map(|&j| l[j]).collect(),
                        reference: None,
                    })
                    .into_iter()
                    .collect(),
                ..PooledOptions::default()
            };
            let fit = fit_pooled(&others, &options).unwrap();
            let n = p.flights.iter().take_while(|&&x| x <= frac * truth).count();
            let (fl, cap) = (&p.flights[..n], &p.capacity_ah[..n]);
            let post = match loads {
                Some(l) => fit.posterior_at(&p.name, fl, cap, &[l[k]]),
                None => fit.posterior(&p.name, fl, cap),
            }
            .unwrap();
            Row {
                name: p.name.clone(),
                truth,
                checks: n,
                band: post.prediction.flights,
            }
        })
        .collect()
}

fn summary(rows: &[Row]) -> (f64, usize) {
    let mut e: Vec<f64> = rows
        .iter()
        .map(|r| (r.band[1] / r.truth).ln().abs())
        .collect();
    e.sort_by(f64::total_cmp);
    let m = e.len();
    let median = if m % 2 == 1 {
        e[m / 2]
    } else {
        0.5 * (e[m / 2 - 1] + e[m / 2])
    };
    let covered = rows
        .iter()
        .filter(|r| r.band[0] <= r.truth && r.truth <= r.band[2])
        .count();
    (median, covered)
}

#[test]
fn leave_one_pack_out_on_the_alt_packs_is_the_readmes_table() {
    let dir =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/ucf_nasa_alt_18650_packs");
    if !dir.join("pack_discharges.csv").exists() {
        eprintln!(
            "skipped: {} is absent, the README's leave-one-pack-out table was not checked",
            dir.display()
        );
        return;
    }
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../README.md"))
            .unwrap();
    let table = readme
        .split("<!-- lopo -->")
        .nth(1)
        .and_then(|t| t.split("<!-- /lopo -->").next())
        .expect("README.md has the leave-one-pack-out table");
    let with_loads = packs_and_loads(&dir);
    let all: Vec<PoolPack> = with_loads.iter().map(|(p, _)| p.clone()).collect();
    let loads: Vec<f64> = with_loads.iter().map(|(_, l)| *l).collect();
    assert_eq!(all.len(), 15);
    assert_eq!(
        loads,
        [
            16.0, 9.3, 16.0, 9.3, 19.0, 19.0, 12.9, 14.3, 19.0, 12.9, 17.0, 14.3, 17.0, 14.3, 14.3
        ]
    );
    // the whole population, for the README's sentence: σ without and with the load
    let fitted: Vec<usize> = (0..all.len())
        .filter(|&j| all[j].flights.len() >= 3)
        .collect();
    let pop: Vec<PoolPack> = fitted.iter().map(|&j| all[j].clone()).collect();
    let plain = fit_pooled(
        &pop,
        &PooledOptions {
            eol_soh: EOL,
            ..PooledOptions::default()
        },
    )
    .unwrap();
    let with = fit_pooled(
        &pop,
        &PooledOptions {
            eol_soh: EOL,
            covariates: vec![Covariate {
                name: "load_a".into(),
                values: fitted.iter().map(|&j| loads[j]).collect(),
                reference: None,
            }],
            ..PooledOptions::default()
        },
    )
    .unwrap();
    let (lp, lw) = (&plain.laws[plain.chosen], &with.laws[with.chosen]);
    let c = &lw.covariates[0];
    eprintln!(
        "all {} packs: {:?} sigma {:.3} (se {:?}); with the load: sigma {:.3} (se {:?}), slope {:.4} (se {:?}) per A at {:.2} A",
        pop.len(),
        lp.law,
        lp.sigma,
        lp.sigma_se,
        lw.sigma,
        lw.sigma_se,
        c.slope,
        c.slope_se,
        c.reference
    );
    let mut wrong = Vec::new();
    for (frac, covariate) in [(0.3, false), (0.5, false), (0.3, true), (0.5, true)] {
        let rows = lopo(&all, frac, covariate.then_some(&loads[..]));
        assert_eq!(rows.len(), 13);
        for r in &rows {
            eprintln!(
                "{frac} {covariate}: {} true {:.0} checks {} P10 {:.0} P50 {:.0} P90 {:.0}",
                r.name, r.truth, r.checks, r.band[0], r.band[1], r.band[2]
            );
        }
        let (median, covered) = summary(&rows);
        eprintln!(
            "{frac} {covariate}: median |ln| {median:.3}, covered {covered} of {}",
            rows.len()
        );
        let label = format!(
            "| {:.0} % of its life{} |",
            100.0 * frac,
            if covariate {
                ", with the load as covariate"
            } else {
                ""
            }
        );
        let want = format!(
            "{label} {} | {median:.2} | {covered} of {} |",
            rows.len(),
            rows.len()
        );
        if !table.lines().any(|l| l == want) {
            wrong.push(want);
        }
    }
    assert!(
        wrong.is_empty(),
        "README rows should read:\n{}",
        wrong.join("\n")
    );
}
