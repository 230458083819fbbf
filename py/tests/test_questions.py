"""Every cell of the (question x mission x draws) table gives Python the CLI's answer: the same
rows, the same bands, the same refusal word for word. Both front ends ask the library's one
``Study`` (cli/tests/questions.rs runs the same table against the binary alone)."""

from __future__ import annotations

import json
import warnings
from typing import Any

import pytest

import eaplan
from conftest import ROOT
from test_cli_parity import assert_same_rows

UNCERTAIN = str(ROOT / "tests" / "data" / "uncertain.toml")
VTC6 = str(ROOT / "examples" / "evtol-vtc6" / "scenario.toml")
HOP = str(ROOT / "tests" / "data" / "segments_cruise.toml")
LEG = {"kind": "fixed-leg", "leg_km": 50.0}

# (name, CLI flags, Python keyword arguments) of each mission.
MISSIONS = [
    ("full-discharge", ["--config", UNCERTAIN], {"config": UNCERTAIN}),
    (
        "fixed-leg",
        ["--config", UNCERTAIN, "--mission", "uam", "--leg", "50km"],
        {"config": UNCERTAIN, "mission": LEG},
    ),
    ("segments-power", ["--config", VTC6], {"config": VTC6}),
    ("segments-cruise", ["--config", HOP], {"config": HOP}),
]

# (question, CLI flags, the Python function and its arguments).
QUESTIONS = [
    ("lifetime", ["lifetime", "--speed", "110kmh", "--max-cycles", "3000"],
     eaplan.lifetime, {"speed_kmh": 110.0, "max_cycles": 3000}),
    ("sweep", ["sweep", "--speed", "100..120:10", "--max-cycles", "3000"],
     eaplan.sweep, {"speed_kmh": (100.0, 120.0, 10.0), "max_cycles": 3000}),
    ("power", ["sweep", "--power-scale", "0.9..1.1:0.1", "--speed", "110..110",
               "--max-cycles", "3000"],
     eaplan.sweep, {"power_scale": (0.9, 1.1, 0.1), "speed_kmh": 110.0, "max_cycles": 3000}),
    ("optimize", ["optimize", "--speed", "100..130:10", "--max-cycles", "3000"],
     eaplan.optimize, {"speed_kmh": (100.0, 130.0, 10.0), "max_cycles": 3000}),
]


def _quiet(f: Any, **kwargs: Any) -> tuple[Any, list[str]]:
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        out = f(**kwargs)
    return out, [str(x.message) for x in w if issubclass(x.category, eaplan.EaplanWarning)]


def _sorted_bands(rows: list[dict[str, Any]]) -> list[str]:
    return sorted(json.dumps(r, sort_keys=True) for r in rows)


@pytest.mark.parametrize("draws", [False, True], ids=["nominal", "draws"])
@pytest.mark.parametrize(("mission", "mflags", "mkw"), MISSIONS, ids=[m[0] for m in MISSIONS])
@pytest.mark.parametrize(("question", "qflags", "f", "qkw"), QUESTIONS,
                         ids=[q[0] for q in QUESTIONS])
def test_each_cell_equals_the_cli(cli, question, qflags, f, qkw, mission, mflags, mkw, draws):
    flags = [*qflags, *mflags] + (["--draws", "3", "--seed", "7"] if draws else [])
    kwargs = dict(qkw, **mkw, **({"draws": 3, "seed": 7} if draws else {}))
    p = cli.run(*flags, "--format", "json")
    if p.returncode != 0:
        # A refused cell: the same class and the same words.
        assert p.returncode == 2, p.stderr
        with pytest.raises(ValueError) as e:
            _quiet(f, **kwargs)
        assert p.stderr.strip() == f"error: {e.value}"
        return
    doc = json.loads(p.stdout)
    got, warned = _quiet(f, **kwargs)
    assert warned == doc["warnings"]
    if draws:
        assert got["draws"] == 3
        assert got["warnings"] == doc["warnings"]
        py = [{m: b for m, b in row.items()} for row in got["bands"].values()]
        cli_rows = [r["bands"] for r in doc["results"]]
        assert _sorted_bands(py) == _sorted_bands(cli_rows)
    elif "crossovers" in doc:
        # A grid optimum: its sections.
        assert_same_rows(got["per_speed"], doc["results"])
        assert got["best"] == doc["best"]
        assert got["mission"] == doc["mission"]
        assert_same_rows(got["best_per_scenario"], doc["best_per_scenario"])
    else:
        assert_same_rows(got, doc["results"])


def test_battery_is_the_word_and_scenario_its_older_spelling():
    a = eaplan.sweep(speed_kmh=(100.0, 120.0, 10.0), battery="sqrt")
    b = eaplan.sweep(speed_kmh=(100.0, 120.0, 10.0), scenario="sqrt")
    assert list(a["scenario"]) == ["sqrt"] * 3
    assert list(a["cycles"]) == list(b["cycles"])
    with pytest.raises(ValueError, match="give battery= or scenario="):
        eaplan.lifetime(speed_kmh=100.0, battery="sqrt", scenario="linear")


def test_exact_is_the_clis_exact(cli):
    """``exact=True`` flies the VTC6 segments life without its table of flights, as the CLI's
    ``--exact`` does: the same rows; within one flight of the default (the table's bound); a
    non-bool refused."""
    p = cli.run("lifetime", "--config", VTC6, "--exact", "--format", "json")
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout)
    exact, _ = _quiet(eaplan.lifetime, config=VTC6, exact=True)
    assert_same_rows(exact, doc["results"])
    table, _ = _quiet(eaplan.lifetime, config=VTC6)
    assert abs(len(table["flight"]) - len(exact["flight"])) <= 1
    with pytest.raises(TypeError, match="exact must be a bool"):
        eaplan.lifetime(config=VTC6, exact="yes")
