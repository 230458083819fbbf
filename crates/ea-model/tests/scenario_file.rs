//! The scenario file format across the one uncertainty table: a file whose `[aircraft]`,
//! `[battery]`, `[pack]` and `[[fade]]` tables carry `uncertainty` tables reads into the keyed
//! [`Uncertainty`] table and writes back exactly as the specs with a field per table wrote it.
//!
//! `data/scenario_as_written.out.{toml,json}` are the `toml::to_string` and
//! `serde_json::to_string` of `data/scenario_as_written.toml` by eaplan at e383a77, the last
//! commit with an `uncertainty` field in each spec.

use ea_model::input::{Entry, ScenarioSampler, ScenarioSpec};
use ea_model::uncertainty::Distribution;

const FILE: &str = include_str!("data/scenario_as_written.toml");
const WRITTEN_TOML: &str = include_str!("data/scenario_as_written.out.toml");
const WRITTEN_JSON: &str = include_str!("data/scenario_as_written.out.json");

fn spec() -> ScenarioSpec {
    toml::from_str(FILE).unwrap()
}

#[test]
fn every_table_s_uncertainty_lands_in_the_one_table_by_path() {
    let s = spec();
    let paths: Vec<&str> = s.uncertainty.iter().map(|(k, _)| k).collect();
    assert_eq!(
        paths,
        [
            "aircraft.cd0",
            "aircraft.mass_kg",
            "battery.one_c_current_a",
            "battery.voltage_v",
            "fade[fitted].calendar_per_sqrt_day",
            "fade[fitted].covariance",
            "fade[fitted].resistance_alpha",
            "fade[plain].alpha",
            "pack.cell_resistance_ohm",
            "pack.cutoff_voltage_v",
        ]
    );
    assert_eq!(
        s.uncertainty.get("fade[plain].alpha"),
        Some(&Entry::Distribution(Distribution::Lognormal { sigma: 0.1 }))
    );
    assert!(matches!(
        s.uncertainty.get("fade[fitted].covariance"),
        Some(Entry::Covariance(c)) if c.matrix().len() == 3
    ));
    // The draw order is the tables' (aircraft, battery, pack, fades; covariance first).
    let sampler = ScenarioSampler::new(&s).unwrap();
    assert_eq!(
        sampler.parameters(),
        [
            "aircraft.mass_kg",
            "aircraft.cd0",
            "battery.voltage_v",
            "battery.one_c_current_a",
            "pack.cell_resistance_ohm",
            "pack.cutoff_voltage_v",
            "fade[fitted].alpha",
            "fade[fitted].alpha_exp",
            "fade[fitted].beta",
            "fade[fitted].calendar_per_sqrt_day",
            "fade[fitted].resistance_alpha",
            "fade[plain].alpha",
        ]
    );
    s.validate().unwrap();
}

#[test]
fn it_writes_back_as_the_specs_with_a_field_per_table_wrote_it() {
    let s = spec();
    assert_eq!(toml::to_string(&s).unwrap(), WRITTEN_TOML);
    assert_eq!(serde_json::to_string(&s).unwrap(), WRITTEN_JSON.trim_end());
    // And reads back to the same spec, from either.
    assert_eq!(toml::from_str::<ScenarioSpec>(WRITTEN_TOML).unwrap(), s);
    assert_eq!(
        serde_json::from_str::<ScenarioSpec>(WRITTEN_JSON).unwrap(),
        s
    );
}

#[test]
fn the_default_scenario_writes_as_before() {
    // `eaplan config --default`: no uncertainty anywhere, every table as before.
    let text = toml::to_string(&ScenarioSpec::default()).unwrap();
    assert!(!text.contains("uncertainty"), "{text}");
    assert!(text.starts_with("[aircraft]\nmass_kg = 600.0\n"), "{text}");
    assert_eq!(
        toml::from_str::<ScenarioSpec>(&text).unwrap(),
        ScenarioSpec::default()
    );
}

#[test]
fn errors_name_the_line_of_the_key_or_value_as_before() {
    // (edit, byte span of the error, message) as eaplan at e383a77 reported them.
    let cases = [
        (
            ("voltage_v = 3.6\n", "voltage_v = 3.6\ncapacity = 2\n"),
            235..243,
            "unknown field `capacity`, expected one of `capacity_ah`, `voltage_v`, `eol_soh`, \
             `one_c_current_a`, `uncertainty`",
        ),
        (
            ("series = 1\n", "series = \"x\"\n"),
            1002..1005,
            "invalid type: string \"x\", expected u32",
        ),
        (
            (
                "alpha = { lognormal = 0.1 }",
                "alpha = { lognormal = \"x\" }",
            ),
            886..889,
            "invalid type: string \"x\", expected a number, a list [lo, hi] or a table of numbers",
        ),
        (
            ("cell_preset = ", "cell_presets = "),
            1017..1029,
            "unknown field `cell_presets`, expected one of `series`, `parallel`, \
             `cell_preset`, `cell_file`, `cell`, `cutoff_voltage_v`, `steps_per_hour`, `rate`, \
             `cell_resistance_ohm`, `full_voltage_v`, `charge_resistance_ohm`, `uncertainty`",
        ),
    ];
    for ((from, to), span, message) in cases {
        assert!(FILE.contains(from), "{from}");
        let text = FILE.replacen(from, to, 1);
        let e = toml::from_str::<ScenarioSpec>(&text).unwrap_err();
        assert_eq!(e.message(), message);
        assert_eq!(e.span(), Some(span), "{message}");
    }
}

#[test]
fn a_table_read_alone_checks_and_drops_its_uncertainty_and_as_written_keeps_it() {
    // A spec holds no uncertainty of its own: read alone (a fleet file's table), a well-formed
    // `uncertainty` is dropped and a malformed one refused where it is.
    let battery =
        "capacity_ah = 3.0\nvoltage_v = 3.6\nuncertainty = { voltage_v = { normal = 0.1 } }\n";
    let alone: ea_model::input::BatterySpec = toml::from_str(battery).unwrap();
    assert_eq!(alone.voltage_v, 3.6);
    let bad = battery.replace("normal = 0.1", "normal = \"x\"");
    let e = toml::from_str::<ea_model::input::BatterySpec>(&bad).unwrap_err();
    assert_eq!(e.span(), Some(73..76), "{e}"); // the "x"
    let e = toml::from_str::<ea_model::input::BatterySpec>("capacity_ah = 3.0\ncapacity = 2\n")
        .unwrap_err();
    assert!(
        e.message().ends_with("`one_c_current_a`, `uncertainty`"),
        "{e}"
    );
    let t: ea_model::input::BatteryTable = toml::from_str(battery).unwrap();
    assert_eq!(t.voltage_v, 3.6);
    let map = t.uncertainty.clone().unwrap();
    assert_eq!(map["voltage_v"], Distribution::Normal { sd: 0.1 });
    let text = toml::to_string(&t).unwrap();
    assert!(
        text.contains("[uncertainty.voltage_v.normal]\nsd = 0.1"),
        "{text}"
    );
    let back: ea_model::input::BatteryTable = toml::from_str(&text).unwrap();
    assert_eq!(back, t);
}

#[test]
fn selecting_fades_drops_the_uncertainty_of_the_others() {
    let mut s = spec();
    s.select_fades(&["plain".into()]).unwrap();
    assert!(
        s.uncertainty
            .iter()
            .all(|(k, _)| !k.starts_with("fade[fitted]"))
    );
    assert!(s.uncertainty.get("fade[plain].alpha").is_some());
    assert_eq!(
        ScenarioSampler::new(&s)
            .unwrap()
            .parameters()
            .last()
            .unwrap(),
        "fade[plain].alpha"
    );
}
