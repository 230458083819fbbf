//! A fleet split by group into sub-fleets (`[fleet] tail_offset` = the tails before the
//! group's first) flies the same packs and tails as the whole fleet when its groups share no
//! pack type: each spares pool serves one pack type, and the pack-to-pack variation is keyed by
//! the tail's place in the whole fleet. This is what `eaplan.dask.run_fleet` relies on.

use ea_fleet::{EXAMPLE_TOML, FleetSpec, simulate};

#[test]
fn groups_with_their_own_pack_types_split_exactly() {
    let whole = FleetSpec::from_toml(EXAMPLE_TOML, "example").unwrap();
    let all = simulate(&whole).unwrap();
    let mut offset = 0u64;
    let mut tails = Vec::new();
    let mut packs = Vec::new();
    let mut flights = 0;
    for g in &whole.group {
        let mut part = whole.clone();
        part.group = vec![g.clone()];
        part.fleet.tail_offset = offset;
        offset += u64::from(g.tails);
        let r = simulate(&part).unwrap();
        flights += r.summary.flights;
        tails.extend(r.tails);
        packs.extend(r.packs);
    }
    assert_eq!(tails, all.tails);
    assert_eq!(packs, all.packs);
    assert_eq!(flights, all.summary.flights);
    // Without the offset, the second group would draw other packs: the key matters.
    let mut part = whole.clone();
    part.group = vec![whole.group[1].clone()];
    let r = simulate(&part).unwrap();
    assert_ne!(r.packs, all.packs[all.packs.len() - r.packs.len()..]);
}
