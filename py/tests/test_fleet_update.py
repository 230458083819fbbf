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
