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

use std::path::Path;

use ea_fit::pooled::{PoolPack, PooledOptions, fit_pooled};

const EOL: f64 = 0.9;

fn packs(dir: &Path) -> Vec<PoolPack> {
    let text = std::fs::read_to_string(dir.join("pack_discharges.csv")).unwrap();
    let mut out: Vec<PoolPack> = Vec::new();
    for line in text.lines().skip(1) {
        // the nominal_load field may be quoted with commas inside: split from both ends
        let cells: Vec<&str> = line.split(',').collect();
        let k = cells.len();
        let (name, kind) = (cells[0], cells[k - 7]);
        if kind != "reference_2.5A" {
            continue;
        }
        let x: f64 = cells[k - 6].parse().unwrap();
        let y: f64 = cells[k - 3].parse().unwrap();
        if out.last().is_none_or(|p| p.name != name) {
            out.push(PoolPack {
                name: name.into(),
                flights: vec![],
                capacity_ah: vec![],
            });
        }
        let p = out.last_mut().unwrap();
        if p.flights.last().is_some_and(|&l| x <= l) {
            continue; // a repeated reference at the same mission count: the first kept
        }
        p.flights.push(x);
        p.capacity_ah.push(y);
    }
    out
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

fn lopo(all: &[PoolPack], frac: f64) -> Vec<Row> {
    let options = PooledOptions {
        eol_soh: EOL,
        ..PooledOptions::default()
    };
    all.iter()
        .enumerate()
        .filter_map(|(k, p)| life(p).map(|t| (k, p, t)))
        .map(|(k, p, truth)| {
            let others: Vec<PoolPack> = all
                .iter()
                .enumerate()
                .filter(|(j, q)| *j != k && q.flights.len() >= 3)
                .map(|(_, q)| q.clone())
                .collect();
            let fit = fit_pooled(&others, &options).unwrap();
            let n = p.flights.iter().take_while(|&&x| x <= frac * truth).count();
            let post = fit
                .posterior(&p.name, &p.flights[..n], &p.capacity_ah[..n])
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
    let all = packs(&dir);
    assert_eq!(all.len(), 15);
    for frac in [0.3, 0.5] {
        let rows = lopo(&all, frac);
        assert_eq!(rows.len(), 13);
        for r in &rows {
            eprintln!(
                "{frac}: {} true {:.0} checks {} P10 {:.0} P50 {:.0} P90 {:.0}",
                r.name, r.truth, r.checks, r.band[0], r.band[1], r.band[2]
            );
        }
        let (median, covered) = summary(&rows);
        eprintln!(
            "{frac}: median |ln| {median:.3}, covered {covered} of {}",
            rows.len()
        );
        let label = format!("| {:.0} % of its life |", 100.0 * frac);
        let row = table
            .lines()
            .find(|l| l.starts_with(&label))
            .unwrap_or_else(|| panic!("no README row {label}"));
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        assert_eq!(cells[2], format!("{}", rows.len()), "{label}: packs");
        assert_eq!(cells[3], format!("{median:.2}"), "{label}: median |ln|");
        assert_eq!(
            cells[4],
            format!("{covered} of {}", rows.len()),
            "{label}: coverage"
        );
    }
}
