"""Config dicts round-trip: dict -> TOML -> dict, and a dict gives the same results as the file."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np

import eaplan


def test_default_config_round_trips_through_toml():
    cfg = eaplan.default_config()
    assert tomllib.loads(eaplan.to_toml(cfg)) == cfg
    assert eaplan.to_toml(cfg) == eaplan.to_toml()


def test_modified_config_round_trips(tmp_path: Path):
    cfg = eaplan.default_config()
    cfg["battery"]["one_c_current_a"] = 70.0
    cfg["aircraft"]["k"] = 0.041
    cfg["fade"] = cfg["fade"][1:]
    text = eaplan.to_toml(cfg)
    assert tomllib.loads(text) == cfg
    path = tmp_path / "c.toml"
    path.write_text(text)
    assert eaplan.to_toml(path) == text
    a = eaplan.sweep(speed_kmh=[90, 110], config=cfg)
    b = eaplan.sweep(speed_kmh=[90, 110], config=path)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert a["scenario"].tolist() == ["sqrt", "sqrt", "sqrt-exp", "sqrt-exp"]


def test_default_dict_equals_no_config():
    a = eaplan.sweep(speed_kmh=[70, 100, 130])
    b = eaplan.sweep(speed_kmh=[70, 100, 130], config=eaplan.default_config())
    assert all(np.array_equal(a[k], b[k]) for k in a)


def test_default_config_is_a_fresh_copy():
    cfg = eaplan.default_config()
    cfg["battery"]["capacity_ah"] = 1.0
    assert eaplan.default_config()["battery"]["capacity_ah"] == 80.0
