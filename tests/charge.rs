//! The charge of issue 20 on the VTC6 example (`examples/evtol-vtc6/scenario.toml`): the energy
//! window of a lower CV ceiling, the charge stress term and, against PyBaMM's LG M50 charges
//! (`tests/data/pybamm-chen2020/cc_cv_charge.csv`), the charge time. The figures the README
//! quotes are held here with explicit tolerances.

use std::path::Path;

use ea_sweep::lifetime::segments_histories;
use ea_sweep::request::{Request, ScenarioSource};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn example_text() -> String {
    std::fs::read_to_string(root().join("examples/evtol-vtc6/scenario.toml")).unwrap()
}

/// The example with its `[mission.charge]` replaced by `charge` (TOML lines; empty: none).
fn with_charge(charge: &str) -> toml::Value {
    let text = example_text();
    let head = text.split("\n[mission.charge]").next().unwrap();
    let mut v: toml::Value = toml::from_str(head).unwrap();
    if !charge.is_empty() {
        let c: toml::Value = toml::from_str(charge).unwrap();
        v["mission"]
            .as_table_mut()
            .unwrap()
            .insert("charge".into(), c);
    }
    v
}

/// The example resolved under `charge`.
fn resolved(charge: &str) -> ea_sweep::request::Resolved {
    Request {
        source: ScenarioSource::Value(with_charge(charge)),
        ..Request::default()
    }
    .resolve()
    .unwrap()
}

/// The example's life under `charge`: its summary and flights.
fn history(
    charge: &str,
) -> (
    ea_sweep::sweep::SegmentsRow,
    Vec<ea_sweep::lifetime::SegmentFlightRow>,
) {
    let req = resolved(charge);
    segments_histories(&req.scenario, &req.mission, None, &req.options)
        .unwrap()
        .pop()
        .unwrap()
}

/// Flights to the landing cutoff and the final SOH of the example under `charge`.
fn life(charge: &str) -> (u64, f64) {
    let (row, hist) = history(charge);
    assert_eq!(row.end_reason, "voltage-cutoff");
    (row.flights, hist.last().unwrap().soh)
}

#[test]
fn the_vah01_charge_flies_the_example_s_life_exactly() {
    // A full charge to the full voltage starts every flight at depth 0: today's life, to the
    // flight and the SOH bit.
    let none = life("");
    let full = life("c_rate = 1.0\ncv_voltage_v = 4.2");
    assert_eq!(none, full);
    assert!(none.0.abs_diff(875) <= 5, "{none:?}");
}

#[test]
fn a_lower_ceiling_ends_the_life_sooner_at_a_higher_capacity() {
    // Measured (CMU eVTOL, cells not given here): 4.1 V ended after 682 missions at 86 %, 4.0 V
    // after 268 at 93 %. The model, with no new fade parameter: 743 at 82.4 %, 166 at 91.5 %.
    let (n42, soh42) = life("c_rate = 1.0\ncv_voltage_v = 4.2");
    let (n41, soh41) = life("c_rate = 1.0\ncv_voltage_v = 4.1");
    let (n40, soh40) = life("c_rate = 1.0\ncv_voltage_v = 4.0");
    assert!(n40 < n41 && n41 < n42 && soh40 > soh41 && soh41 > soh42);
    assert!(n41.abs_diff(743) <= 5, "4.1 V: {n41}");
    assert!(n40.abs_diff(166) <= 5, "4.0 V: {n40}");
    assert!((soh41 - 0.824).abs() < 0.005 && (soh40 - 0.915).abs() < 0.005);
}

#[test]
fn a_lower_ceiling_never_lengthens_the_headroom() {
    // The headroom above the cutoff: the first flight's lowest voltage and the life, both
    // non-increasing as the ceiling falls from 4.2 to 3.95 V.
    let mut last: Option<(u64, f64)> = None;
    for k in 0..6 {
        let v = 4.2 - 0.05 * f64::from(k);
        let (row, hist) = history(&format!("c_rate = 1.0\ncv_voltage_v = {v}"));
        let now = (row.flights, hist[0].min_voltage_v.unwrap());
        if let Some(prev) = last {
            assert!(
                now.0 <= prev.0 && now.1 <= prev.1,
                "{v} V: {now:?} after {prev:?}"
            );
        }
        last = Some(now);
    }
}

#[test]
fn a_charge_without_a_full_voltage_or_a_pack_is_refused_in_one_line() {
    let mut v = with_charge("c_rate = 1.0\ncv_voltage_v = 4.1");
    v["pack"].as_table_mut().unwrap().remove("full_voltage_v");
    let e = Request {
        source: ScenarioSource::Value(v),
        ..Request::default()
    }
    .resolve()
    .and_then(|r| segments_histories(&r.scenario, &r.mission, None, &r.options).map(|_| ()))
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("pack.full_voltage_v: is required by [mission.charge]"),
        "{e}"
    );
    assert!(!e.contains('\n'));
}

/// The PyBaMM charges: `(rate, total time s, charge returned mAh)` per rate.
fn pybamm_charges() -> Vec<(f64, f64, f64)> {
    let text = std::fs::read_to_string(root().join("tests/data/pybamm-chen2020/cc_cv_charge.csv"))
        .unwrap();
    let mut out: Vec<(f64, f64, f64)> = Vec::new();
    for line in text.lines().skip(2) {
        let f: Vec<f64> = line
            .split(',')
            .take(5)
            .map(|x| x.parse().unwrap())
            .collect();
        match out.last_mut() {
            Some(last) if last.0 == f[0] => *last = (f[0], f[1], f[3]),
            _ => out.push((f[0], f[1], f[3])),
        }
    }
    out
}

/// The LG M50 of the PyBaMM data as the cell model has it: the Traub fit of the constant-current
/// discharges (`tests/data/pybamm-chen2020/constant_current.csv`), monotone curve.
fn m50() -> ea_model::discharge::Cell {
    use ea_sweep::discharge::{FitOptions, ModelChoice, fit_cell, read_cc_curves};
    let f = std::fs::File::open(root().join("tests/data/pybamm-chen2020/constant_current.csv"))
        .unwrap();
    let cc = read_cc_curves(f, "constant_current.csv").unwrap();
    let opts = FitOptions {
        model: ModelChoice::Monotone,
        ..FitOptions::default()
    };
    fit_cell(&cc, &opts).unwrap().validate().unwrap()
}

fn record(rate: f64, time_s: f64, start_mah: f64) -> ea_sweep::charge_fit::ChargeRecord {
    ea_sweep::charge_fit::ChargeRecord {
        charge: ea_model::charge::ChargeSpec {
            c_rate: rate,
            cv_voltage_v: 4.2,
            cv_cutoff_c: 1.0 / 30.0,
            rest_before_min: 0.0,
            rest_after_min: 0.0,
            to_soc: None,
        },
        start_depth_mah: start_mah,
        time_s,
    }
}

#[test]
fn charge_time_against_pybamm_fitted_at_1c() {
    // R_ch fitted to the 1C charge alone; the 0.5, 2 and 3C charges are predictions. Each from
    // the empty cell (the PyBaMM charges start at a 2.5 V rest).
    let cell = m50();
    let cap = cell.capacity_mah();
    let charges = pybamm_charges();
    let one_c = charges.iter().find(|c| c.0 == 1.0).unwrap();
    let fit =
        ea_sweep::charge_fit::fit_charge_resistance(&cell, 4.2, 5.0, &[record(1.0, one_c.1, cap)])
            .unwrap();
    let all: Vec<_> = charges.iter().map(|c| record(c.0, c.1, cap)).collect();
    let r = fit.resistance_ohm;
    let check = ea_sweep::charge_fit::fit_charge_resistance(&cell, 4.2, 5.0, &all).unwrap();
    let errs: Vec<f64> = charges
        .iter()
        .map(|c| {
            let ch = ea_model::charge::CellCharge::new(
                &cell,
                4.2,
                &record(c.0, c.1, cap).charge.validate().unwrap(),
                5.0,
                Some(r),
            )
            .unwrap();
            let t = ch.time(cap, 1.0, 0.0).unwrap();
            (t.cc_s + t.cv_s) / c.1 - 1.0
        })
        .collect();
    println!(
        "R_ch = {r:.5} ohm (all four: {:.5}, errors {:?}); errors at 0.5/1/2/3C: {errs:?}",
        check.resistance_ohm, check.rel_error
    );
    // The figures of the README ("Charging"), each to ±0.5 percentage points.
    assert!((r - 0.1198).abs() < 0.002, "R_ch = {r}");
    assert!(errs[1].abs() < 1e-6, "1C is fitted: {errs:?}");
    for (got, want) in errs.iter().zip([-0.040, 0.0, 0.084, 0.101]) {
        assert!((got - want).abs() < 0.005, "{errs:?}");
    }
    // The charge-time error of the model, predicted from one charge: within 11 %.
    assert!(errs.iter().all(|e| e.abs() < 0.11), "{errs:?}");
    // Faster charges are shorter, in the model as in PyBaMM (9258 > 6498 > 5575 > 5475 s).
    let times: Vec<f64> = errs
        .iter()
        .zip(&charges)
        .map(|(e, c)| (1.0 + e) * c.1)
        .collect();
    assert!(times.windows(2).all(|w| w[1] < w[0]), "{times:?}");
}

/// The capacity checks of the three CMU cells (VAH01 1C, VAH06 C/2, VAH16 1.5C), when the
/// shared data are present.
fn cmu_cells() -> Option<Vec<ea_sweep::charge_fit::ChargedCell>> {
    let dir = root().join("../shared/data/cmu-evtol-charge");
    let Ok(text) = std::fs::read_to_string(dir.join("rpt_capacity.csv")) else {
        eprintln!(
            "SKIPPED: {} not found (the CMU eVTOL charge-rate cells); the charge exponent was \
             not fitted",
            dir.display()
        );
        return None;
    };
    Some(ea_sweep::charge_fit::cmu_charged_cells(&text).unwrap())
}

#[test]
fn the_charge_exponent_of_the_three_cmu_cells() {
    let Some(cells) = cmu_cells() else { return };
    let names: Vec<(&str, f64, usize)> = cells
        .iter()
        .map(|c| (c.name.as_str(), c.c_rate, c.checks.len()))
        .collect();
    assert_eq!(
        names,
        [("VAH01", 1.0, 18), ("VAH06", 0.5, 20), ("VAH16", 1.5, 11)]
    );
    let f = ea_sweep::charge_fit::fit_charge_exponent(&cells, 1.0).unwrap();
    println!("{f:?}");
    // The README's figures: k = 0.006 ± 0.024 on 46 checks; both criteria prefer no term.
    assert_eq!(f.points, 46);
    assert!(
        (f.k - 0.0057).abs() < 0.001 && (f.k_se - 0.0238).abs() < 0.001,
        "{f:?}"
    );
    assert!(f.aic.0 > f.aic.1 && f.bic.0 > f.bic.1, "{f:?}");
    assert!((f.rmse - 0.0083).abs() < 0.0005);
    // The committed example carries the term it was fitted to, and the rates seen.
    let text = example_text();
    assert!(
        text.contains(&format!(
            "charge = {{ k = {:.4}, c_ref = 1.0, c_rate = [0.5, 1.5] }}",
            f.k
        )),
        "examples/evtol-vtc6/scenario.toml does not carry k = {:.4}",
        f.k
    );
}

#[test]
fn the_ceilings_start_the_vtc6_flights_where_the_readme_says() {
    // 4.1 V: 5.7 % of the capacity down the curve; 4.0 V: 19 %.
    for (v, want) in [(4.2, 0.0), (4.1, 0.057), (4.0, 0.19)] {
        let req = resolved(&format!("c_rate = 1.0\ncv_voltage_v = {v}"));
        let ea_model::mission::AnyMission::Segments(m) =
            req.mission.build_without_speed(&req.scenario).unwrap()
        else {
            panic!("a segments mission")
        };
        let c = m.charge().unwrap();
        let frac = c.cell.start_depth_mah() / 3089.338;
        assert!((frac - want).abs() < 0.005, "{v} V: {frac}");
    }
}

#[test]
fn k_zero_and_no_charge_term_fly_the_same_life_bit_for_bit() {
    // k = 0: the factor is 1 exactly, at any charge rate; with a full charge the life is
    // today's (no charge at all), to the flight and the SOH bit.
    let text = example_text();
    let own = text
        .lines()
        .find(|l| l.starts_with("charge = { k = "))
        .unwrap();
    let life_of = |fade_line: &str, charge: &str| {
        let t = text.replace(own, fade_line);
        let head = t.split("\n[mission.charge]").next().unwrap();
        let mut v: toml::Value = toml::from_str(head).unwrap();
        if !charge.is_empty() {
            let c: toml::Value = toml::from_str(charge).unwrap();
            v["mission"]
                .as_table_mut()
                .unwrap()
                .insert("charge".into(), c);
        }
        let req = Request {
            source: ScenarioSource::Value(v),
            ..Request::default()
        }
        .resolve()
        .unwrap();
        let (row, hist) = segments_histories(&req.scenario, &req.mission, None, &req.options)
            .unwrap()
            .pop()
            .unwrap();
        (row.flights, hist.last().unwrap().soh.to_bits())
    };
    let today = life_of("", "");
    for rate in ["0.5", "1.0", "3.0"] {
        let charge = format!("c_rate = {rate}\ncv_voltage_v = 4.2");
        assert_eq!(
            life_of("charge = { k = 0.0, c_ref = 1.0 }", &charge),
            today,
            "{rate}C, k = 0"
        );
        assert_eq!(life_of("", &charge), today, "{rate}C, no term");
    }
    // And a term with k != 0 does move the life off the reference rate (the test can fail).
    assert_ne!(
        life_of(
            "charge = { k = 1.0, c_ref = 1.0 }",
            "c_rate = 2.0\ncv_voltage_v = 4.2"
        ),
        today
    );
}
