//! Fixtures shared by the fleet's integration tests (ea-fleet's, and the CLI's
//! `cli/tests/fleet.rs` by `#[path]`).

/// The VAH01 protocol of `examples/evtol-vtc6/scenario.toml` (its cell, capacity and
/// resistance laws) as a one-tail fleet of `years` flying `route` (a `[[route]]` table named
/// `vah01`, e.g. [`vah01_route`]) once a day: the scenario's `[mission]` replaced by the fleet
/// tables.
pub fn vah01_fleet(years: u32, route: &str) -> String {
    // by path from this file, so that the CLI's tests can include this module too
    let text = include_str!("../../../../examples/evtol-vtc6/scenario.toml");
    let head = &text[..text.find("\n[mission]").unwrap()];
    format!(
        r#"{head}

[fleet]
years = {years}
dod_max = 0.9

{route}

[[group]]
name = "solo"
tails = 1
battery = "vah01"
flights = [ {{ route = "vah01", per_day = 1 }} ]
"#
    )
}

/// The VAH01 mission's three power segments as the route `vah01`, with `extra` (e.g.
/// `charge = {...}`, or nothing) on the line after its name.
pub fn vah01_route(extra: &str) -> String {
    format!(
        r#"[[route]]
name = "vah01"
{extra}
mission = {{ kind = "segments", segment = [
  {{ name = "takeoff", power_w = 54.0, duration_s = 75.0 }},
  {{ name = "cruise", power_w = 16.0, duration_s = 800.0 }},
  {{ name = "landing", power_w = 54.0, duration_s = 105.0 }},
] }}"#
    )
}
