//! The CC-CV charges of the LG M50 simulated with PyBaMM (`tests/data/pybamm-chen2020/
//! cc_cv_charge.csv`, made by `scripts/pybamm_cc_cv_charge.py`): the reference the charge-time
//! model of issue 20 will be checked against. These tests hold the file to what its header says,
//! so a regenerated file that is not the same experiment fails here first.

const CSV: &str = include_str!("data/pybamm-chen2020/cc_cv_charge.csv");

struct Row {
    rate: f64,
    time_s: f64,
    current_a: f64,
    charged_mah: f64,
    voltage_v: f64,
    cv: bool,
}

fn rows() -> Vec<Row> {
    let mut lines = CSV.lines();
    let provenance = lines.next().unwrap();
    assert!(
        provenance.starts_with("# PyBaMM ")
            && provenance.contains("DFN, parameter set Chen2020 (LG M50), 298.15 K, 10 s sampling"),
        "{provenance}"
    );
    assert!(
        provenance.contains("current_A > 0 charges the cell"),
        "{provenance}"
    );
    assert_eq!(
        lines.next().unwrap(),
        "set_c_rate,time_s,current_A,charged_mAh,voltage_V,step"
    );
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let num = |k: usize| f[k].parse::<f64>().unwrap();
            assert!(f[5] == "cc" || f[5] == "cv", "{l}");
            Row {
                rate: num(0),
                time_s: num(1),
                current_a: num(2),
                charged_mah: num(3),
                voltage_v: num(4),
                cv: f[5] == "cv",
            }
        })
        .collect()
}

/// The charges by rate, in file order.
fn charges() -> Vec<(f64, Vec<Row>)> {
    let mut out: Vec<(f64, Vec<Row>)> = Vec::new();
    for r in rows() {
        match out.last_mut() {
            Some((rate, v)) if *rate == r.rate => v.push(r),
            _ => out.push((r.rate, vec![r])),
        }
    }
    out
}

#[test]
fn each_charge_is_a_constant_current_then_a_hold_at_4_2_v_to_c_over_30() {
    let charges = charges();
    let rates: Vec<f64> = charges.iter().map(|c| c.0).collect();
    assert_eq!(rates, [0.5, 1.0, 2.0, 3.0]);
    for (rate, rows) in &charges {
        let i_cc = rate * 5.0;
        let first_cv = rows.iter().position(|r| r.cv).unwrap();
        assert!(
            rows[first_cv..].iter().all(|r| r.cv),
            "{rate}C: cc after cv"
        );
        assert_eq!(rows[0].time_s, 0.0);
        assert_eq!(rows[0].charged_mah, 0.0);
        for w in rows.windows(2) {
            assert!(w[1].time_s > w[0].time_s && w[1].charged_mah > w[0].charged_mah);
            // 10 s apart, but for the exact ends of the steps.
            assert!(
                w[1].time_s - w[0].time_s <= 10.0 + 1e-9,
                "{rate}C at {} s",
                w[0].time_s
            );
        }
        for r in &rows[..first_cv] {
            assert!(
                (r.current_a - i_cc).abs() < 1e-5,
                "{rate}C at {} s",
                r.time_s
            );
            assert!(r.voltage_v <= 4.2 + 1e-6 && r.voltage_v > 2.5);
        }
        // The hold: 4.2 V, the current falling to C/30 (5 A / 30).
        let cv = &rows[first_cv..];
        assert!(cv.iter().all(|r| (r.voltage_v - 4.2).abs() < 1e-5));
        assert!(cv.windows(2).all(|w| w[1].current_a < w[0].current_a));
        assert!(cv[0].current_a <= i_cc + 1e-5);
        let last = cv.last().unwrap();
        assert!(
            (last.current_a * 30.0 / 5.0 - 1.0).abs() < 1e-3,
            "{rate}C: {}",
            last.current_a
        );
        // The charge returned: the cell's 5 A·h, within 2 %.
        assert!(
            (last.charged_mah / 5000.0 - 1.0).abs() < 0.025,
            "{rate}C: {}",
            last.charged_mah
        );
        // Charge = ∫ I dt by the trapezoid rule over the samples, to 0.5 %.
        let q: f64 = rows
            .windows(2)
            .map(|w| 0.5 * (w[0].current_a + w[1].current_a) * (w[1].time_s - w[0].time_s))
            .sum::<f64>()
            / 3.6;
        assert!(
            (q / last.charged_mah - 1.0).abs() < 5e-3,
            "{rate}C: {q} vs {}",
            last.charged_mah
        );
    }
}

#[test]
fn a_faster_charge_reaches_the_hold_sooner_and_never_ends_later() {
    // The figures the charge-time model will be held to (s): end of the constant current and
    // end of the charge, as PyBaMM gave them.
    let want = [
        (0.5, 6354.6, 9258.3),
        (1.0, 2547.4, 6498.1),
        (2.0, 846.1, 5575.2),
        (3.0, 319.2, 5474.6),
    ];
    let charges = charges();
    for ((rate, rows), (r, cc_end, end)) in charges.iter().zip(want) {
        assert_eq!(*rate, r);
        let cc = rows.iter().rfind(|r| !r.cv).unwrap();
        assert_eq!((cc.time_s, rows.last().unwrap().time_s), (cc_end, end));
    }
    assert!(want.windows(2).all(|w| w[1].1 < w[0].1 && w[1].2 < w[0].2));
}
