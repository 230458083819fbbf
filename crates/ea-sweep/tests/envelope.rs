//! `ea_sweep::study::envelope_warnings`: silent inside a block's envelope, one warning per block
//! and quantity outside, none for a block without an envelope.

use ea_model::lifetime::LifetimeOptions;
use ea_model::mission::MissionSpec;
use ea_model::params::{Envelope, ScenarioSpec};
use ea_sweep::study::{envelope_check, envelope_warnings, lives, missions};

fn scenario(envelope: Option<Envelope>) -> ea_model::params::Scenario {
    let mut spec = ScenarioSpec::default();
    spec.fade[0].envelope = envelope;
    spec.validate().unwrap()
}

#[test]
fn inside_is_silent_outside_names_block_quantity_value_and_range() {
    let opts = LifetimeOptions::default();
    let speeds = [100.0, 120.0];
    let wide = Envelope {
        flights: Some([0.0, 1e7]),
        c_rate: Some([0.0, 100.0]),
        dod: Some([0.0, 1.0]),
    };
    let sc = scenario(Some(wide));
    let m = missions(&sc, &MissionSpec::FullDischarge, &speeds).unwrap();
    let l = lives(&sc, &m, &opts);
    assert_eq!(l.len(), speeds.len() * sc.fades.len());
    assert!(envelope_warnings(&sc, &m, &l).is_empty());
    // the first block's life is far beyond 10 flights
    let narrow = Envelope {
        flights: Some([0.0, 10.0]),
        c_rate: Some([0.0, 100.0]),
        dod: Some([0.0, 1.0]),
    };
    let sc = scenario(Some(narrow));
    let w = envelope_warnings(&sc, &m, &l);
    assert_eq!(w.len(), 1, "{w:?}");
    let name = &sc.fades[0].name;
    assert!(
        w[0].starts_with(&format!("fade[{name}]: 2 of 2 lives fly a life of ")),
        "{w:?}"
    );
    assert!(w[0].contains("outside the range [0, 10] flights"), "{w:?}");
    // a C-rate range the missions miss
    let hot = Envelope {
        c_rate: Some([5.0, 6.0]),
        ..Envelope::default()
    };
    let w = envelope_check(
        &scenario(Some(hot)),
        &MissionSpec::FullDischarge,
        Some(&speeds),
        &opts,
    )
    .unwrap();
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].contains("first-flight C-rate") && w[0].contains("[5, 6] C"),
        "{w:?}"
    );
    // no envelope: nothing, and nothing is computed
    assert!(
        envelope_check(
            &scenario(None),
            &MissionSpec::FullDischarge,
            Some(&speeds),
            &opts
        )
        .unwrap()
        .is_empty()
    );
}
