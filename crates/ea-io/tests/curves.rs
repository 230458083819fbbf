//! The hardened curves reader: ranges, rising curves, clipped echoes, bounded input.

use ea_io::read_cc_curves;
use proptest::prelude::*;

const H: &str = "set_current_a,discharged_mah,voltage_v\n";

fn err(body: &str) -> String {
    read_cc_curves(format!("{H}{body}").as_bytes(), "c.csv")
        .unwrap_err()
        .to_string()
}

#[test]
fn values_out_of_physical_range_name_line_and_column() {
    let cases = [
        (
            "1,0,4\n1,1,1e308\n",
            "c.csv:3: column voltage_v: voltage 1e308 V is outside the accepted range [0.1, 100] V",
        ),
        (
            "1,0,4\n1,1,1e-300\n",
            "c.csv:3: column voltage_v: voltage 1e-300 V is outside",
        ),
        (
            "1,0,4\n1,1e300,3.9\n",
            "c.csv:3: column discharged_mah: discharged capacity 1e300 is above the accepted",
        ),
        (
            "1e9,0,4\n1e9,1,3.9\n",
            "c.csv:2: column set_current_a: current 1000000000 A is above the accepted 10000 A",
        ),
    ];
    for (body, want) in cases {
        let e = err(body);
        assert!(e.contains(want), "got {e}\nwant {want}");
    }
}

#[test]
fn a_rising_curve_is_refused_naming_it() {
    let e = err("1,0,3.0\n1,10,3.5\n1,20,4.0\n2,0,4.0\n2,10,3.0\n");
    assert!(
        e.contains("c.csv:2: column voltage_v: the 1 A curve's voltage rises by 1.0000 V"),
        "{e}"
    );
    // noise below the tolerance (50 mV for a 4 V cell) passes
    let d = read_cc_curves(
        format!("{H}1,0,4.0\n1,10,3.90\n1,20,3.93\n1,30,3.5\n").as_bytes(),
        "c",
    )
    .unwrap();
    assert_eq!(d.curves.len(), 1);
    // 60 mV is refused
    let e = err("1,0,4.0\n1,10,3.90\n1,20,3.96\n1,30,3.5\n");
    assert!(e.contains("rises by 0.0600 V"), "{e}");
}

#[test]
fn echoed_values_and_headers_are_clipped() {
    let long = "7".repeat(5000);
    let e = err(&format!("1,0,4\n1,{long}x,3.9\n"));
    assert!(e.len() < 200 && e.contains('…'), "{} bytes: {e}", e.len());
    let hdr = format!("{},b,c\n1,2,3\n", "h".repeat(5000));
    let e = read_cc_curves(hdr.as_bytes(), "c.csv")
        .unwrap_err()
        .to_string();
    assert!(e.len() < 300, "{} bytes", e.len());
}

#[test]
fn loaders_refuse_what_is_not_a_regular_file() {
    let d = std::env::temp_dir();
    let e = ea_io::load_cc_curves_file(&d).unwrap_err().to_string();
    assert!(e.contains("is a directory"), "{e}");
    let e = ea_io::load_cell_file(&d).unwrap_err().to_string();
    assert!(e.contains("is a directory, not a cell file"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]
    /// Any accepted curve set is physical: currents, capacities and voltages in range, each
    /// curve falling within the noise tolerance.
    #[test]
    fn accepted_files_are_physical(rows in prop::collection::vec(
        (prop::sample::select(vec!["1", "2", "1e5", "-1", "0.5"]),
         prop::sample::select(vec!["0", "5", "10", "1e8", "-1"]),
         prop::sample::select(vec!["4.1", "3.9", "3.0", "0.01", "150", "1e-300"])), 0..12)) {
        let mut text = String::from(H);
        for (a, b, c) in rows {
            text.push_str(&format!("{a},{b},{c}\n"));
        }
        if let Ok(d) = read_cc_curves(text.as_bytes(), "p") {
            for c in &d.curves {
                prop_assert!(c.current_a > 0.0 && c.current_a <= 1e4);
                prop_assert!(c.d_mah.iter().all(|&x| (0.0..=1e7).contains(&x)));
                prop_assert!(c.voltage_v.iter().all(|&v| (0.1..=100.0).contains(&v)));
                let mut vmin = f64::INFINITY;
                for &v in &c.voltage_v {
                    vmin = vmin.min(v);
                    prop_assert!(v - vmin <= 0.05_f64.max(0.01 * c.voltage_v[0]) + 1e-12);
                }
            }
        }
    }
}
