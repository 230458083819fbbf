"""Monte Carlo from Python equals the CLI's ``--draws``: the same bands from the same seed,
the same warnings, the same spares answer; reproducible on any thread count; Ctrl-C stops a
run."""

from __future__ import annotations

import _thread
import os
import signal
import subprocess
import sys
import threading
import time
import warnings
from pathlib import Path

import pytest

import eaplan
from conftest import ROOT

UNCERTAIN = ROOT / "tests" / "data" / "uncertain.toml"


def _cli_bands(doc):
    """``{row index: bands}`` of a CLI ``--draws`` JSON, in row order."""
    return [r["bands"] for r in doc["results"]]


def _py_bands(report):
    """The same from a Python report (rows in the study's order)."""
    return [
        {m: b for m, b in row.items()} for row in report["bands"].values()
    ]


def _quiet(f, *args, **kwargs):
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        out = f(*args, **kwargs)
    return out, [str(x.message) for x in w if issubclass(x.category, eaplan.EaplanWarning)]


def test_sweep_draws_equal_the_cli(cli):
    doc = cli.json("sweep", "--config", str(UNCERTAIN), "--speed", "90..110:10", "--draws",
                   "200", "--seed", "4")
    r, warned = _quiet(eaplan.sweep, config=UNCERTAIN, speed_kmh=[90.0, 100.0, 110.0],
                       draws=200, seed=4)
    assert r["study"] == "sweep" and r["draws"] == 200
    assert list(r["bands"]) == [f"{s}@{v}" for s in ("linear", "sqrt", "sqrt-exp")
                                for v in (90, 100, 110)]
    assert _py_bands(r) == _cli_bands(doc)
    for row, res in zip(r["bands"], doc["results"]):
        assert r["probabilities"][f"cycle_cap:{row}"] == res["p_cycle_cap"]
    assert r["warnings"] == doc["warnings"] == warned
    # The fixed leg too.
    doc = cli.json("sweep", "--mission", "uam", "--leg", "50km", "--config", str(UNCERTAIN),
                   "--speed", "100..200:50", "--draws", "20", "--seed", "1")
    r, _ = _quiet(eaplan.sweep, mission={"kind": "fixed-leg", "leg_km": 50.0},
                  config=UNCERTAIN, speed_kmh=[100.0, 150.0, 200.0], draws=20, seed=1)
    # The CLI writes a band with no finite value as a sentence, Python as None.
    cli_b = [{m: (b if isinstance(b, dict) else None) for m, b in row.items()}
             for row in _cli_bands(doc)]
    assert _py_bands(r) == cli_b


def test_segments_lifetime_draws_equal_the_cli(cli):
    vtc6 = ROOT / "examples" / "evtol-vtc6" / "scenario.toml"
    doc = cli.json("lifetime", "--config", str(vtc6), "--draws", "40", "--seed", "3")
    # The segments are powers: the speed is not used (the CLI needs none).
    r, warned = _quiet(eaplan.lifetime, config=vtc6, speed_kmh=100.0, draws=40, seed=3)
    assert r["draws"] == 40 and list(r["bands"]) == ["vah01"]
    assert _py_bands(r) == _cli_bands(doc)
    # The one warning is the example's uncalibrated charge time (no charge records of the VTC6).
    assert r["warnings"] == doc["warnings"] == warned
    assert len(warned) == 1 and "the time is uncalibrated" in warned[0], warned
    ends = [v for k, v in r["probabilities"].items() if k == "end_voltage_cutoff:vah01"]
    assert ends == [doc["results"][0]["p_end_voltage_cutoff"]] == [1.0]


def test_cycle_cap_warnings_are_the_cli_text(cli):
    p = cli.run("sweep", "--config", str(UNCERTAIN), "--speed", "100..101", "--draws", "10",
                "--max-cycles", "100")
    assert p.returncode == 0, p.stderr
    cli_warnings = [l.removeprefix("warning: ") for l in p.stderr.splitlines()
                    if l.startswith("warning: ")]
    r, warned = _quiet(eaplan.sweep, config=UNCERTAIN, speed_kmh=[100.0, 101.0], draws=10,
                       max_cycles=100)
    assert cli_warnings and r["warnings"] == cli_warnings == warned
    assert "reached the cycle cap (100 flights" in warned[-1]


def test_draw_window_equals_the_cli(cli):
    args = ["optimize", "--mission", "uam", "--leg", "50km", "--speed", "100..150:5",
            "--config", str(UNCERTAIN), "--draws", "20", "--seed", "2", "--draw-window", "5kmh"]
    doc = cli.json(*args)
    mission = {"kind": "fixed-leg", "leg_km": 50.0}
    r, warned = _quiet(eaplan.optimize, mission=mission, speed_kmh=(100.0, 150.0, 5.0),
                       config=UNCERTAIN, draws=20, seed=2, draw_window_kmh=5.0)
    assert _py_bands(r) == _cli_bands(doc)
    assert r["probabilities"]["best_on_grid_edge"] == doc["results"][0]["p_best_on_grid_edge"]
    assert r["warnings"] == doc["warnings"] == warned
    with pytest.raises(ValueError, match="draw_window"):
        eaplan.optimize(config=UNCERTAIN, draws=5, draw_window_kmh=5.0)
    with pytest.raises(ValueError, match="it narrows the speeds of the draws, so it needs draws"):
        eaplan.optimize(mission=mission, config=UNCERTAIN, draw_window_kmh=5.0)
    with pytest.raises(ValueError, match="invalid draw_window"):
        eaplan.optimize(mission=mission, config=UNCERTAIN, draws=5, draw_window_kmh=0.0)


@pytest.fixture(scope="module")
def fleet_file(cli, tmp_path_factory):
    text = cli.run("fleet", "init").stdout
    text = "\n".join("lead_time_days = 120" if l.startswith("lead_time_days") else l
                     for l in text.splitlines())
    path = tmp_path_factory.mktemp("mc-fleet") / "fleet.toml"
    path.write_text(text)
    return path


def test_fleet_simulate_draws_equal_the_cli(cli, fleet_file):
    doc = cli.json("fleet", "simulate", "--fleet", str(fleet_file), "--draws", "8", "--seed", "3")
    r = eaplan.fleet_simulate(fleet_file, draws=8, seed=3)
    assert r["study"] == "fleet-simulate" and r["draws"] == 8 and r["warnings"] == []
    assert list(r["bands"])[:2] == ["fleet", "year 1"]
    assert _py_bands(r) == _cli_bands(doc)
    assert r["probabilities"]["no_flight_lost"] == doc["results"][0]["p_no_flight_lost"]
    # Deterministic: the same seed, the same statistics; another seed, others.
    assert eaplan.fleet_simulate(fleet_file, draws=8, seed=3) == r
    assert eaplan.fleet_simulate(fleet_file, draws=8, seed=4) != r
    with pytest.raises(ValueError, match="invalid draws = 0: expected 1 to 10000000"):
        eaplan.fleet_simulate(fleet_file, draws=0)


def test_fleet_spares_for_equals_the_cli(cli, fleet_file):
    doc = cli.json("fleet", "optimize", "--fleet", str(fleet_file), "--spares-for", "0.9",
                   "--draws", "8", "--seed", "1")
    r = eaplan.fleet_optimize(fleet_file, spares_for=0.9, draws=8, seed=1)
    assert {k: r[k] for k in doc["spares"]} == doc["spares"]
    assert r["draws"] == 8 and r["seed"] == 1 and r["warnings"] == []
    assert r["probability"] >= 0.9 and r["spares"] >= 1
    with pytest.raises(ValueError, match=r"expected a probability in \(0, 1\]"):
        eaplan.fleet_optimize(fleet_file, spares_for=2.0, draws=2)
    with pytest.raises(ValueError, match="only with spares_for"):
        eaplan.fleet_optimize(fleet_file, draws=2)


def test_the_same_seed_gives_the_same_bands_on_one_and_two_threads():
    code = (
        "import json, eaplan\n"
        f"r = eaplan.sweep(config={str(UNCERTAIN)!r}, speed_kmh=[95.0, 105.0], draws=300, seed=9)\n"
        "print(json.dumps(r, sort_keys=True))\n"
    )
    out = []
    for threads in ("1", "2"):
        env = dict(os.environ, RAYON_NUM_THREADS=threads)
        p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           env=env, check=True)
        out.append(p.stdout)
    assert out[0] == out[1]
    again = eaplan.sweep(config=UNCERTAIN, speed_kmh=[95.0, 105.0], draws=300, seed=9)
    assert again == eaplan.sweep(config=UNCERTAIN, speed_kmh=[95.0, 105.0], draws=300, seed=9)


@pytest.mark.parametrize("call", ["lifetime", "sweep", "optimize-leg", "fleet", "spares"])
def test_ctrl_c_stops_a_run(call, fleet_file):
    runs = {
        "lifetime": lambda: eaplan.lifetime(speed_kmh=100.0, config=UNCERTAIN,
                                            mission={"kind": "fixed-leg", "leg_km": 50.0},
                                            draws=10_000_000),
        # Within the work limit (flights × draws), and still minutes of work.
        "sweep": lambda: eaplan.sweep(config=UNCERTAIN, draws=1_000_000),
        "optimize-leg": lambda: eaplan.optimize(mission={"kind": "fixed-leg", "leg_km": 50.0},
                                                config=UNCERTAIN, draws=100_000),
        "fleet": lambda: eaplan.fleet_simulate(fleet_file, draws=20_000),
        "spares": lambda: eaplan.fleet_optimize(fleet_file, spares_for=0.99, draws=10_000),
    }
    # Ctrl-C as an interactive session has it: Python's own SIGINT handler. A process started in
    # the background by a non-interactive shell (`cmd &`) inherits SIGINT ignored, and then
    # `interrupt_main` does nothing (the run would go on for minutes: the hang this guards).
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(0.5, _thread.interrupt_main)
    start = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                runs[call]()
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    assert time.monotonic() - start < 20
    # The library is usable again at once.
    assert eaplan.lifetime(speed_kmh=100.0, config=UNCERTAIN, draws=10)["draws"] == 10


def test_library_warnings_reach_python(cli):
    # Below the stall speed: the plausibility warning of the CLI, word for word.
    p = cli.run("lifetime", "--speed", "60kmh", "--max-cycles", "3")
    cli_warnings = [l.removeprefix("warning: ") for l in p.stderr.splitlines()
                    if l.startswith("warning: ")]
    assert cli_warnings
    _, warned = _quiet(eaplan.lifetime, speed_kmh=60.0, max_cycles=3)
    assert warned == cli_warnings
    r, warned = _quiet(eaplan.lifetime, speed_kmh=60.0, config=UNCERTAIN, draws=10)
    assert r["warnings"] == warned and warned
    # An optimum on a bound.
    p = cli.run("optimize", "--speed", "50..60:1")
    cli_warnings = [l.removeprefix("warning: ") for l in p.stderr.splitlines()
                    if l.startswith("warning: ")]
    _, warned = _quiet(eaplan.optimize, speed_kmh=(50.0, 60.0, 1.0))
    assert warned == cli_warnings and any("sits on the speed bound" in w for w in warned)


def test_warnings_are_eaplan_warnings():
    assert issubclass(eaplan.EaplanWarning, UserWarning)
    with pytest.warns(eaplan.EaplanWarning, match="below the stall speed"):
        eaplan.sweep(speed_kmh=[60.0, 100.0])


def test_uncertain_file_exists():
    assert Path(UNCERTAIN).is_file()
