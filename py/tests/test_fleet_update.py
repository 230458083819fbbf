"""eaplan.fleet_update gives exactly the CLI's `eaplan fleet update` JSON (issue 21 §3)."""

from __future__ import annotations

import math
from pathlib import Path

import eaplan
from test_cli_parity import assert_same_rows

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "fleet-air-taxi"


def _nan_for_null(rows):
    return [{k: (math.nan if v is None else v) for k, v in r.items()} for r in rows]


def test_fleet_update_matches_cli(cli):
    fleet, checks = EXAMPLE / "fleet.toml", EXAMPLE / "checks.csv"
    doc = cli.json("fleet", "update", "--fleet", str(fleet), "--checks", str(checks))
    r = eaplan.fleet_update(fleet, checks)
    assert r["summary"] == doc["summary"]
    assert_same_rows(r["per_year"], doc["per_year"])
    assert_same_rows(r["tails"], doc["tails"])
    assert_same_rows(r["retirement"], _nan_for_null(doc["retirement"]))
    assert r["update"] == doc["update"]
    assert r["warnings"] == doc["warnings"]
    assert r["update"]["checks"] == 9


def test_fleet_update_dates_and_rotations_match_cli(cli, tmp_path):
    text = (EXAMPLE / "fleet.toml").read_text()
    fleet = tmp_path / "fleet.toml"
    fleet.write_text(text.replace("[fleet]\n", '[fleet]\nstart_date = "2027-03-01"\n', 1))
    checks = tmp_path / "checks.csv"
    checks.write_text(
        "tail,flights,date,soh\n"
        "city-2,300,,0.90\ncity-5,300,,0.88\nregional-3,200,,0.99\ncity-7,,2027-03-20,0.975\n"
    )
    doc = cli.json(
        "fleet", "update", "--fleet", str(fleet), "--checks", str(checks),
        "--today", "2028-05-01",
    )
    r = eaplan.fleet_update(fleet, checks, today="2028-05-01")
    assert r["update"] == doc["update"]
    assert r["update"]["today_date"] == "2028-05-01"
    # null in the CLI's JSON: None (a date) or NaN (a number) in Python
    assert_same_rows(r["retirement"], doc["retirement"])
    assert "retire_date_p50" in r["retirement"]
    assert_same_rows(r["rotations"], doc["rotations"])
    assert r["rotations_note"] == doc["rotations_note"]
    assert r["warnings"] == doc["warnings"]
