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
    let m = missions(&sc, &MissionSpec::full_discharge(), &speeds).unwrap();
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
        &MissionSpec::full_discharge(),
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
            &MissionSpec::full_discharge(),
            Some(&speeds),
            &opts
        )
        .unwrap()
        .is_empty()
    );
}

/// The warnings a study finds on its own lives equal those of flying them again
/// (`envelope_check`, the old path) plus the plausibility of its speeds: reuse changes the cost,
/// not the answer.
#[test]
fn a_study_s_own_lives_give_the_warnings_of_flying_them_again() {
    let opts = LifetimeOptions::default();
    let narrow = Envelope {
        flights: Some([0.0, 1000.0]),
        c_rate: Some([0.0, 0.9]),
        dod: Some([0.2, 0.4]),
    };
    let mut spec = ScenarioSpec::default();
    spec.fade[1].envelope = Some(narrow);
    let sc = spec.validate().unwrap();
    let speeds = [60.0, 100.0, 140.0];
    for mission in [
        MissionSpec::full_discharge(),
        MissionSpec::FixedLeg(ea_model::mission::FixedLegSpec {
            leg_km: 50.0,
            ..Default::default()
        }),
    ] {
        let (_, got) =
            ea_sweep::sweep::sweep_mission_checked(&spec, &mission, &speeds, &[], &opts).unwrap();
        let m = missions(&sc, &mission, &speeds).unwrap();
        let mut want = ea_sweep::study::plausibility_warnings(&sc, &m, &speeds);
        want.extend(envelope_check(&sc, &mission, Some(&speeds), &opts).unwrap());
        assert_eq!(got, want, "{}", mission.kind_name());
        assert!(got.iter().any(|w| w.starts_with("fade[sqrt]: ")), "{got:?}");
    }
    // the optimum: the same sentences as the old path at the optimal speeds
    let b = ea_sweep::optimize::SpeedBounds::default();
    let obj = ea_sweep::optimize::Objective::Range;
    let (rows, got) = ea_sweep::optimize::optimize_checked(&spec, obj, &b, &[], &opts).unwrap();
    assert_eq!(
        rows,
        ea_sweep::optimize::optimize(&spec, obj, &b, &[], &opts).unwrap()
    );
    assert!(
        got.iter()
            .any(|w| w.starts_with("fade[sqrt]: 1 of 1 lives fly a life of ")),
        "{got:?}"
    );
}

#[test]
fn only_a_study_of_which_no_life_flies_is_called_infeasible() {
    let opts = LifetimeOptions::default();
    let sc = ScenarioSpec::default().validate().unwrap();
    let leg = |leg_km: f64| {
        MissionSpec::FixedLeg(ea_model::mission::FixedLegSpec {
            leg_km,
            ..Default::default()
        })
    };
    let speeds = [100.0, 150.0];
    let far = leg(9260.0);
    let m = missions(&sc, &far, &speeds).unwrap();
    let l = lives(&sc, &m, &opts);
    let w = ea_sweep::study::infeasible_warning(&sc, &far, &m, &l).unwrap();
    assert!(
        w.starts_with("none of the 6 lives can fly its first flight (the shallowest"),
        "{w}"
    );
    assert!(w.contains("against the limit of 50 %"), "{w}");
    // nothing flown outside an envelope either: an infeasible life flew no flight
    let mut spec = ScenarioSpec::default();
    spec.fade[0].envelope = Some(Envelope {
        dod: Some([0.2, 0.4]),
        ..Envelope::default()
    });
    let sc2 = spec.validate().unwrap();
    assert!(ea_sweep::study::envelope_warnings(&sc2, &m, &l).is_empty());
    // the 50 km leg flies: no such warning
    let near = leg(50.0);
    let m = missions(&sc, &near, &speeds).unwrap();
    let l = lives(&sc, &m, &opts);
    assert_eq!(
        ea_sweep::study::infeasible_warning(&sc, &near, &m, &l),
        None
    );
}
