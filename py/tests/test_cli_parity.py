"""eaplan.lifetime / sweep / optimize give exactly the CLI's JSON results for the same inputs."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import eaplan


def assert_same_rows(cols: dict[str, np.ndarray], rows: list[dict[str, Any]]) -> None:
    """Python's columns equal the CLI's rows: same names in the same order, same values."""
    assert rows, "the CLI returned no rows"
    assert list(cols) == list(rows[0]), (list(cols), list(rows[0]))
    n = {len(v) for v in cols.values()}
    assert n == {len(rows)}, (n, len(rows))
    for name, values in cols.items():
        want = [r[name] for r in rows]
        got = values.tolist()
        # serde_json writes the shortest round-trip form: floats compare exactly.
        assert got == want, f"column {name} differs"


def test_sweep_default_grid_matches_cli(cli):
    doc = cli.json("sweep", "--speed", "50..150:1", "--scenario", "all")
    assert doc["command"] == "sweep"
    cols = eaplan.sweep(speed_kmh=np.arange(50.0, 151.0))
    assert_same_rows(cols, doc["results"])
    assert len(cols["speed_kmh"]) == 303
    # The default speeds are the CLI's default range.
    assert_same_rows(eaplan.sweep(), doc["results"])


def test_sweep_capacity_and_selection_match_cli(cli):
    doc = cli.json(
        "sweep", "--speed", "60..70:0.5", "--scenario", "sqrt-exp,linear", "--capacity", "69.3Ah"
    )
    speeds = [60 + 0.5 * i for i in range(21)]
    cols = eaplan.sweep(speed_kmh=speeds, scenario=["sqrt-exp", "linear"], capacity_ah=69.3)
    assert_same_rows(cols, doc["results"])
    assert cols["scenario"][0] == "sqrt-exp"
    # The CLI's comma-separated form is accepted too.
    cols2 = eaplan.sweep(speed_kmh=speeds, scenario="sqrt-exp,linear", capacity_ah=69.3)
    assert_same_rows(cols2, doc["results"])


def test_lifetime_history_matches_cli(cli):
    doc = cli.json("lifetime", "--speed", "100kmh", "--scenario", "sqrt")
    cols = eaplan.lifetime(speed_kmh=100, scenario="sqrt")
    assert_same_rows(cols, doc["results"])
    assert cols["cycle"][-1] == doc["summary"][0]["cycles"] == 9312


def test_lifetime_all_scenarios_and_cycle_cap_match_cli(cli):
    doc = cli.json("lifetime", "--speed", "27.8m/s", "--max-cycles", "250")
    cols = eaplan.lifetime(speed_kmh=27.8 * 3.6, max_cycles=250)
    assert_same_rows(cols, doc["results"])
    assert len(cols["cycle"]) == 3 * 250


@pytest.mark.parametrize(
    ("args", "kwargs"),
    [
        ((), {}),
        (
            ("--objective", "endurance", "--capacity", "69.3Ah"),
            {"objective": "endurance", "capacity_ah": 69.3},
        ),
        (
            ("--objective", "range", "--speed", "60..90:1", "--scenario", "sqrt"),
            {"objective": "range", "speed_kmh": (60, 90), "scenario": "sqrt"},
        ),
    ],
)
def test_optimize_matches_cli(cli, args, kwargs):
    doc = cli.json("optimize", *args)
    cols = eaplan.optimize(**kwargs)
    assert_same_rows(cols, doc["results"])
    assert cols["at_bound"].dtype == np.bool_


def test_config_file_and_dict_match_cli(cli, tmp_path: Path):
    cfg = eaplan.default_config()
    cfg["aircraft"]["mass_kg"] = 650.0
    cfg["battery"]["one_c_current_a"] = 75.0
    cfg["fade"] = [
        {"name": "fast", "law": "sqrt", "alpha": 3.0e-3},
        {"name": "knee", "law": "sqrt-exp", "alpha": 1.5e-3, "alpha_exp": 4e-5, "beta": 900},
    ]
    path = tmp_path / "s.toml"
    path.write_text(eaplan.to_toml(cfg))
    doc = cli.json("sweep", "--speed", "80..120:10", "--config", str(path))
    speeds = [80, 90, 100, 110, 120]
    assert_same_rows(eaplan.sweep(speed_kmh=speeds, config=cfg), doc["results"])
    assert_same_rows(eaplan.sweep(speed_kmh=speeds, config=path), doc["results"])
    assert_same_rows(eaplan.sweep(speed_kmh=speeds, config=str(path)), doc["results"])
    assert doc["inputs"]["scenario"] == cfg


def test_default_config_is_the_cli_default(cli):
    p = cli.run("config", "--default")
    assert p.returncode == 0
    assert tomllib.loads(p.stdout) == eaplan.default_config()


def test_presets():
    assert eaplan.presets() == {
        "aircraft": ["efan"],
        "battery": ["efan-80ah"],
        "fade": ["linear", "sqrt", "sqrt-exp"],
    }


def test_dataframe_of_a_sweep():
    pd = pytest.importorskip("pandas")
    df = pd.DataFrame(eaplan.sweep(speed_kmh=[90, 100]))
    assert list(df.columns[:3]) == ["scenario", "capacity_ah", "speed_kmh"]
    assert df.shape == (6, 9)
    best = df.loc[df.total_endurance_h.idxmax()]
    assert best.scenario == "sqrt" and best.speed_kmh == 100
