"""eaplan.fleet_simulate / fleet_optimize give exactly the CLI's `eaplan fleet` JSON."""

from __future__ import annotations

import tomllib

import pytest

import eaplan
from test_cli_parity import assert_same_rows


@pytest.fixture(scope="module")
def fleet_file(cli, tmp_path_factory):
    path = tmp_path_factory.mktemp("fleet") / "fleet.toml"
    out = cli.run("fleet", "init")
    assert out.returncode == 0, out.stderr
    path.write_text(out.stdout)
    return path


def test_fleet_simulate_matches_cli(cli, fleet_file):
    doc = cli.json("fleet", "simulate", "--fleet", str(fleet_file))
    for config in (None, fleet_file, str(fleet_file)):
        r = eaplan.fleet_simulate(config)
        assert r["summary"] == doc["summary"]
        assert r["cost_split"] == doc["cost_split"]
        assert_same_rows(r["per_year"], doc["per_year"])
        assert_same_rows(r["tails"], doc["tails"])
        # `retired_day` is 0 in the columns where the JSON has null (a pack still in service).
        packs = [dict(p, retired_day=p["retired_day"] or 0) for p in doc["packs"]]
        assert_same_rows(r["packs"], packs)


def test_fleet_simulate_takes_a_dict(cli, fleet_file):
    config = tomllib.loads(fleet_file.read_text())
    r = eaplan.fleet_simulate(config)
    assert r["summary"] == eaplan.fleet_simulate(fleet_file)["summary"]


def test_fleet_optimize_matches_cli(cli, fleet_file):
    doc = cli.json("fleet", "optimize", "--fleet", str(fleet_file), "--speed", "100..180:10")
    r = eaplan.fleet_optimize(fleet_file, speed_kmh=(100.0, 180.0, 10.0))
    assert_same_rows(r["routes"], doc["routes"])
    assert_same_rows(r["groups"], doc["groups"])
    assert r["saving_usd_per_km"] == doc["saving_usd_per_km"]


def test_fleet_bad_input_is_value_error(fleet_file, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(fleet_file.read_text() + "\n[fleet2]\nyears = 3\n")
    with pytest.raises(ValueError, match="fleet2"):
        eaplan.fleet_simulate(bad)
    with pytest.raises(ValueError, match="speed"):
        eaplan.fleet_optimize(fleet_file, speed_kmh=(200.0, 100.0, 1.0))
