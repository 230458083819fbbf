//! Fixtures shared by the fleet's integration tests (ea-fleet's, and the CLI's
//! `cli/tests/fleet.rs`, `charge_rates.rs` and `turnaround.rs` by `#[path]`). Each test crate
//! uses a part of them.
#![allow(dead_code)]

/// The air-taxi example, `examples/fleet-air-taxi/fleet.toml`, as text.
pub fn air_taxi() -> String {
    // by path from this file, so that the CLI's tests can include this module too
    include_str!("../../../../examples/fleet-air-taxi/fleet.toml").to_string()
}

/// The air-taxi example with `fleet_extra` in `[fleet]` (a line after `seed = 19`) and
/// `route_extra` in every route ([`with_route_keys`]).
pub fn taxi_with(fleet_extra: &str, route_extra: &str) -> String {
    let t = air_taxi().replace("seed = 19\n", &format!("seed = 19\n{fleet_extra}\n"));
    with_route_keys(&t, route_extra)
}

/// `text` (an air-taxi fleet) with `route_extra` on the line after each route's name line
/// (`name = "short"`, `"medium"`, `"long"`).
pub fn with_route_keys(text: &str, route_extra: &str) -> String {
    let mut t = text.to_string();
    for r in ["short", "medium", "long"] {
        t = t.replace(
            &format!("name = \"{r}\"\n"),
            &format!("name = \"{r}\"\n{route_extra}\n"),
        );
    }
    t
}

/// `text` (an air-taxi fleet) made smaller to keep the debug tests short: 2 years instead of
/// 6, 4 + 3 tails instead of 24 + 16.
pub fn small_taxi(text: &str) -> String {
    text.replace("years = 6", "years = 2")
        .replace("tails = 24", "tails = 4")
        .replace("tails = 16", "tails = 3")
}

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
