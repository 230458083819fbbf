//! The constant-current reader, the fit and the cell file: bad input, synthetic recoveries.

use ea_model::discharge::{CellSpec, CurveSpec, MarchOptions, presets, simulate};
use ea_sweep::discharge::{
    CcCurve, CcData, DischargeError, FitOptions, ModelChoice, fit_cell, read_cc_curves,
    read_cell_spec, write_cell_spec,
};
use proptest::prelude::*;

fn read(text: &str) -> Result<CcData, DischargeError> {
    read_cc_curves(text.as_bytes(), "curves.csv")
}

fn err(text: &str) -> String {
    read(text).unwrap_err().to_string()
}

#[test]
fn reads_header_variants_comments_and_ah() {
    let text = "# provenance\n# more\nSET_CURRENT_A, Time_s ,Current_A,Discharged_Ah,VOLTAGE_V\n\
                1,0,1.01,0.0,4.1\n1,10,0.99,0.5,3.9\n2,0,2,0,4.0\n2,10,2,0.25,3.8\n";
    let d = read(text).unwrap();
    assert_eq!(d.curves.len(), 2);
    assert_eq!(d.curves[0].current_a, 1.0); // set current preferred over the measured one
    assert_eq!(d.curves[0].d_mah, vec![0.0, 500.0]);
    assert_eq!(d.curves[1].first_line, 6);
    // only a measured current: rows within 1 % are one curve, current = mean
    let d = read("current_a,discharged_mah,voltage_v\n1.0,0,4\n1.004,5,3.9\n3,0,3.8\n3,4,3.7\n")
        .unwrap();
    assert_eq!(d.curves.len(), 2);
    assert!((d.curves[0].current_a - 1.002).abs() < 1e-12);
}

#[test]
fn shared_file_loads_as_is() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/pybamm-chen2020/constant_current.csv"
    );
    let text = std::fs::read_to_string(path).unwrap();
    // our copy has the provenance line; the shared original has none
    let original: String = text.lines().skip(1).map(|l| format!("{l}\n")).collect();
    for t in [text.as_str(), original.as_str()] {
        let d = read(t).unwrap();
        let currents: Vec<f64> = d.curves.iter().map(|c| c.current_a).collect();
        assert_eq!(currents, vec![1.0, 2.5, 5.0, 10.0]);
        assert!((d.curves[3].end_mah() - 4730.9946).abs() < 1e-6);
    }
}

#[test]
fn bad_input_names_file_line_and_column() {
    let h = "set_current_a,discharged_mah,voltage_v\n";
    let cases = [
        (
            "current_a,discharged_mah\n1,0\n",
            "curves.csv: missing column voltage_v",
        ),
        (
            "amps,discharged_mah,voltage_v\n1,0,4\n",
            "missing current column: expected set_current_a or current_a; found amps",
        ),
        (
            "set_current_a,capacity,voltage_v\n",
            "missing discharged-capacity column",
        ),
        (
            &format!("{h}1,0,4\n1,x,3.9\n"),
            "curves.csv:3: column discharged_mah: \"x\" is not a number",
        ),
        (
            &format!("{h}1,0,4\n1,1,NaN\n"),
            "curves.csv:3: column voltage_v: NaN is not a finite number",
        ),
        (
            &format!("{h}1,0,4\n1,1,\n"),
            "curves.csv:3: column voltage_v: empty cell",
        ),
        (
            &format!("{h}-1,0,4\n"),
            "curves.csv:2: column set_current_a: current -1 A must be > 0",
        ),
        (
            &format!("{h}0,0,4\n"),
            "curves.csv:2: column set_current_a: current 0 A must be > 0",
        ),
        (
            &format!("{h}1,0,4\n1,5,3.9\n1,4,3.8\n"),
            "curves.csv:4: column discharged_mah: discharged capacity decreases within the 1 A curve: 4 after 5",
        ),
        (
            &format!("{h}1,0,4\n1,5,3.9\n2,0,4\n2,5,3.9\n1,6,3.8\n"),
            "curves.csv:6: column set_current_a: the 1 A curve starts again (it began at line 2)",
        ),
        (
            &format!("{h}1,0,4\n"),
            "curves.csv:2: the 1 A curve needs at least two samples",
        ),
        (h, "curves.csv: no data rows"),
        ("", "curves.csv: no header row"),
        (
            &format!("# c\n{h}# mid comment\n1,0,4\n1,2,-3\n"),
            "curves.csv:5: column voltage_v: voltage -3 V must be > 0",
        ),
        (
            "voltage_v,voltage_v,current_a,discharged_mah\n",
            "curves.csv:1: column voltage_v: column appears twice",
        ),
    ];
    for (text, want) in cases {
        let e = err(text);
        assert!(e.contains(want), "input {text:?}\n got: {e}\nwant: {want}");
        assert!(!e.contains('\n'), "one line: {e}");
    }
}

/// Synthetic curves `V_k(D) = F(D)/i_kⁿ` of a monotone `F` (linear fall, then an exponential knee)
fn synthetic(n: f64, currents: &[f64], caps: &[f64], points: usize) -> CcData {
    let f = |d: f64| 4.1 - 0.00012 * d - 0.4 * ((d - 5000.0) / 250.0).exp();
    let curves = currents
        .iter()
        .zip(caps)
        .map(|(&i, &c)| {
            let d: Vec<f64> = (0..points)
                .map(|k| c * k as f64 / (points - 1) as f64)
                .collect();
            let v = d.iter().map(|&x| f(x) / i.powf(n)).collect();
            CcCurve {
                current_a: i,
                d_mah: d,
                voltage_v: v,
                first_line: 2,
            }
        })
        .collect();
    CcData {
        source: "synthetic".into(),
        curves,
    }
}

#[test]
fn single_current_needs_fixed_n() {
    let d = synthetic(0.05, &[2.0], &[5000.0], 50);
    let e = fit_cell(&d, &FitOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("single constant-current curve cannot determine n: give it with --n VALUE"),
        "{e}"
    );
    let spec = fit_cell(
        &d,
        &FitOptions {
            n: Some(0.05),
            ..FitOptions::default()
        },
    )
    .unwrap();
    assert_eq!(spec.n, 0.05);
    assert!(spec.rate_curves.is_empty());
    assert!(
        fit_cell(
            &d,
            &FitOptions {
                n: Some(1.5),
                ..FitOptions::default()
            }
        )
        .is_err()
    );
}

#[test]
fn rational_recovers_traub_cell() {
    // curves generated from the electrify-1300 preset at Traub's three currents
    let cell = presets::electrify_1300().validate().unwrap();
    let curves = [1.45, 4.8, 7.5]
        .iter()
        .map(|&i: &f64| {
            let d: Vec<f64> = (0..=130).map(|k| 10.0 * k as f64).collect();
            let v = d
                .iter()
                .map(|&x| cell.curve().eval(x) / i.powf(0.05))
                .collect();
            CcCurve {
                current_a: i,
                d_mah: d,
                voltage_v: v,
                first_line: 2,
            }
        })
        .collect();
    let data = CcData {
        source: "traub".into(),
        curves,
    };
    let spec = fit_cell(&data, &FitOptions::default()).unwrap();
    assert!((spec.n - 0.05).abs() < 1e-4, "{}", spec.n);
    assert!(
        matches!(spec.curve, CurveSpec::Rational { .. }),
        "{:?}",
        spec.warnings
    );
    let fit = spec.fit.as_ref().unwrap();
    assert!(fit.fit_rms < 1e-3, "{fit:?}");
    let fitted = spec.validate().unwrap();
    let a = simulate(&cell, 34.0, &MarchOptions::default(), None).unwrap();
    let b = simulate(&fitted, 34.0, &MarchOptions::default(), None).unwrap();
    assert!(
        (a.endurance_h - b.endurance_h).abs() / a.endurance_h < 1e-3,
        "{a:?} {b:?}"
    );
}

#[test]
fn cell_file_roundtrip_and_schema_errors() {
    let d = synthetic(0.04, &[1.0, 3.0, 9.0], &[5100.0, 5000.0, 4800.0], 120);
    let spec = fit_cell(&d, &FitOptions::default()).unwrap();
    let text = write_cell_spec(&spec).unwrap();
    let back = read_cell_spec(text.as_bytes(), "cell.json").unwrap();
    assert_eq!(back, spec);
    assert_eq!(back.rate_curves.len(), 3);
    let newer = text.replacen("\"schema_version\": 1", "\"schema_version\": 7", 1);
    let e = read_cell_spec(newer.as_bytes(), "cell.json")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("cell.json: column schema_version") || e.contains("cell.json"),
        "{e}"
    );
    assert!(
        e.contains("7 is newer than this eaplan understands (1)"),
        "{e}"
    );
    // a newer file with fields we do not know still gets the version message
    let newer_fields = newer.replacen('{', "{\"future\": 1,", 1);
    let e = read_cell_spec(newer_fields.as_bytes(), "cell.json")
        .unwrap_err()
        .to_string();
    assert!(e.contains("is newer"), "{e}");
    let e = read_cell_spec("{\"n\": 0.05}".as_bytes(), "c.json")
        .unwrap_err()
        .to_string();
    assert!(e.contains("schema_version") && e.contains("missing"), "{e}");
    let e = read_cell_spec("{ nope".as_bytes(), "c.json")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("c.json:1: not a valid cell file"), "{e}");
    let mut bad: CellSpec = spec.clone();
    bad.n = -0.1;
    let e = read_cell_spec(write_cell_spec(&bad).unwrap().as_bytes(), "c.json").unwrap_err();
    assert!(e.to_string().contains("invalid n = -0.1"), "{e}");
    // the preset serialises and reads back
    let p = presets::electrify_1300();
    assert_eq!(
        read_cell_spec(write_cell_spec(&p).unwrap().as_bytes(), "p").unwrap(),
        p
    );
}

#[test]
fn forced_models() {
    let d = synthetic(0.05, &[1.0, 4.0], &[5100.0, 5100.0], 200);
    let m = fit_cell(
        &d,
        &FitOptions {
            model: ModelChoice::Monotone,
            ..FitOptions::default()
        },
    )
    .unwrap();
    assert_eq!(m.curve.model_name(), "monotone");
    match m.curve {
        CurveSpec::Monotone { ref d_mah, .. } => assert!(d_mah.len() <= 400),
        _ => unreachable!(),
    }
    assert!("bogus".parse::<ModelChoice>().is_err());
    assert_eq!("auto".parse::<ModelChoice>(), Ok(ModelChoice::Auto));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn reader_never_panics_on_random_text(text in "[ -~\n#,]{0,300}") {
        let _ = read(&text);
    }

    #[test]
    fn reader_never_panics_on_random_cells(
        rows in prop::collection::vec(
            (prop::sample::select(vec!["1", "2.5", "-1", "0", "x", "", "NaN", "inf", "1e400"]),
             prop::sample::select(vec!["0", "1", "2", "3", "-1", "abc", "", "nan"]),
             prop::sample::select(vec!["4.1", "3.0", "0", "-2", "q", "", "NaN"])),
            0..20),
        header in prop::sample::select(vec![
            "set_current_a,discharged_mah,voltage_v",
            "current_a,discharged_ah,voltage_v",
            "Current_A,Discharged_mAh",
            "set_current_a,current_a,discharged_mah,voltage_v,extra",
        ]),
    ) {
        let mut text = format!("#c\n{header}\n");
        for (a, b, c) in rows {
            text.push_str(&format!("{a},{b},{c}\n"));
        }
        if let Ok(d) = read(&text) {
            for c in &d.curves {
                prop_assert!(c.current_a > 0.0);
                prop_assert!(c.d_mah.windows(2).all(|w| w[1] >= w[0]));
                prop_assert!(c.voltage_v.iter().all(|v| v.is_finite() && *v > 0.0));
            }
        }
    }

    #[test]
    fn fit_recovers_n_of_synthetic_curves(
        n in 0.0f64..0.3,
        currents in prop::collection::btree_set(1u32..200, 2..5),
        cap_loss in 0.0f64..0.08,
    ) {
        let currents: Vec<f64> = currents.into_iter().map(|c| f64::from(c) / 10.0).collect();
        let imax = currents.iter().cloned().fold(0.0, f64::max);
        // curves of different lengths: higher current, less capacity
        let caps: Vec<f64> = currents.iter().map(|i| 5200.0 * (1.0 - cap_loss * i / imax)).collect();
        let d = synthetic(n, &currents, &caps, 150);
        let spec = fit_cell(&d, &FitOptions::default()).unwrap();
        prop_assert!((spec.n - n).abs() < 2e-3, "n = {} vs {}", spec.n, n);
        prop_assert!(spec.validate().is_ok());
    }
}
