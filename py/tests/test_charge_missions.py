"""A charge on a fixed-leg mission (issue 20, item 1): Python's sweep is the CLI's."""

from __future__ import annotations

from pathlib import Path

import eaplan
from test_cli_parity import assert_same_rows, leg


def test_sweep_fixed_leg_with_a_charge_matches_cli(cli, tmp_path: Path):
    cfg = eaplan.default_config()
    for f in cfg["fade"]:
        f["charge"] = {"k": 0.3, "c_ref": 1.0}
    charge = {"c_rate": 2.0, "cv_voltage_v": 4.2, "to_soc": 0.7}
    cfg["mission"] = leg(50.0, dod_max=0.8, charge=charge)
    path = tmp_path / "charged.toml"
    path.write_text(eaplan.to_toml(cfg))
    doc = cli.json("sweep", "--speed", "100..140:20", "--config", str(path))
    speeds = [100, 120, 140]
    cols = eaplan.sweep(speed_kmh=speeds, config=path)
    assert_same_rows(cols, doc["results"])
    assert_same_rows(eaplan.sweep(speed_kmh=speeds, config=cfg), doc["results"])
    # no [pack]: the answer says why there is no charge time, and there is no such column
    assert any("no charge time (charge_min)" in w for w in doc["warnings"])
    assert "charge_min" not in cols
    # the charge is flown (its window and its stress): not the life without it
    plain = dict(cfg, mission=leg(50.0, dod_max=0.8))
    assert list(eaplan.sweep(speed_kmh=speeds, config=plain)["flights"]) != list(cols["flights"])
