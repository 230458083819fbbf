"""eaplan.lifetime / sweep / optimize give exactly the CLI's JSON results for the same inputs,
on either mission."""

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
    # The same columns in the same order; an optional one the CLI leaves out of a row where it
    # has no value (e.g. the segment of a voltage cutoff) is still a column in Python.
    for r in rows:
        keys = [k for k in cols if k in r]
        assert keys == list(r), (list(cols), list(r))
    n = {len(v) for v in cols.values()}
    assert n == {len(rows)}, (n, len(rows))
    for name, values in cols.items():
        want = [r.get(name) for r in rows]
        got = values.tolist()
        # serde_json writes the shortest round-trip form: floats compare exactly. No value (the
        # JSON's null or a left-out key) is NaN or None in Python, never 0 or "".
        same = [
            g == w or (g != g and w != w) or (w is None and (g is None or g != g))
            for g, w in zip(got, want)
        ]
        assert all(same), f"column {name} differs"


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
        "cell": ["electrify-1300"],
    }


def test_dataframe_of_a_sweep():
    pd = pytest.importorskip("pandas")
    df = pd.DataFrame(eaplan.sweep(speed_kmh=[90, 100]))
    assert list(df.columns[:3]) == ["scenario", "capacity_ah", "speed_kmh"]
    assert df.shape == (6, 9)
    best = df.loc[df.total_endurance_h.idxmax()]
    assert best.scenario == "sqrt" and best.speed_kmh == 100


def flat_per_speed(doc: dict[str, Any]) -> list[dict[str, Any]]:
    """The CLI's nested per-speed JSON as the flat rows of its CSV (one per speed and scenario)."""
    return [
        {
            "speed_kmh": r["speed_kmh"],
            **{k: o[k] for k in ("scenario", "flights", "distance_km", "end_reason")},
            # An infeasible life has the DOD its first flight would need and no last one.
            **{k: o[k] for k in ("first_dod", "last_dod") if k in o},
            "best": r.get("best_scenario") == o["scenario"],
        }
        for r in doc["per_speed"]
        for o in r["scenarios"]
    ]


def leg(leg_km: float, **kw: Any) -> dict[str, Any]:
    """The fixed-leg mission as a dict (the MissionSpec serde schema)."""
    return {"kind": "fixed-leg", "leg_km": leg_km, **kw}


@pytest.mark.parametrize(
    ("args", "kwargs"),
    [
        (("--leg", "50km"), {"mission": leg(50)}),
        (
            ("--leg", "30km", "--dod-max", "40%", "--dod-ref", "first-flight",
             "--speed", "60..180:2", "--capacity", "90Ah"),
            {"mission": leg(30, dod_max=0.4, dod_ref="first-flight"),
             "speed_kmh": np.arange(60.0, 181.0, 2.0), "capacity_ah": 90},
        ),
    ],
)
def test_optimize_fixed_leg_matches_cli(cli, args, kwargs):
    doc = cli.json("optimize", "--mission", "uam", *args)
    r = eaplan.optimize(**kwargs)
    assert r["mission"] == doc["mission"]
    assert_same_rows(r["per_speed"], flat_per_speed(doc))
    assert r["best"] == doc["best"]
    assert_same_rows(r["best_per_scenario"], doc["best_per_scenario"])
    if doc["crossovers"]:
        assert_same_rows(r["crossovers"], doc["crossovers"])
    else:
        assert all(len(v) == 0 for v in r["crossovers"].values())


def test_optimize_fixed_leg_speed_range_is_the_cli_range(cli):
    """A tuple is a range (min, max[, step]), as --speed MIN..MAX:STEP; a list, the speeds."""
    doc = cli.json("optimize", "--mission", "uam", "--leg", "50km", "--speed", "100..160:5")
    flat = flat_per_speed(doc)
    by_range = eaplan.optimize(mission=leg(50), speed_kmh=(100, 160, 5))
    assert_same_rows(by_range["per_speed"], flat)
    by_list = eaplan.optimize(mission=leg(50), speed_kmh=list(range(100, 161, 5)))
    assert_same_rows(by_list["per_speed"], flat)
    # (min, max) steps by the library's default (1 km/h).
    two = eaplan.optimize(mission=leg(50), speed_kmh=(100, 110))
    assert two["per_speed"]["speed_kmh"].tolist() == [float(v) for v in range(100, 111)
                                                      for _ in range(3)]


def test_uam_alias_is_deprecated_and_equal(cli):
    doc = cli.json("optimize", "--mission", "uam", "--leg", "30km", "--dod-max", "40%",
                   "--speed", "80..160:10")
    with pytest.warns(DeprecationWarning, match="eaplan.optimize"):
        r = eaplan.uam(leg_km=30, dod_max=0.4, speed_kmh=np.arange(80.0, 161.0, 10.0))
    assert r["mission"] == doc["mission"]
    assert_same_rows(r["per_speed"], flat_per_speed(doc))
    assert r["best"] == doc["best"]
    doc = cli.json("lifetime", "--mission", "uam", "--leg", "50km", "--speed", "146kmh",
                   "--scenario", "sqrt")
    with pytest.warns(DeprecationWarning, match="eaplan.lifetime"):
        cols = eaplan.uam_lifetime(leg_km=50, speed_kmh=146, scenario="sqrt")
    assert_same_rows(cols, doc["results"])


def test_fixed_leg_default_has_the_papers_crossover():
    r = eaplan.optimize(mission=leg(50))
    cross = r["crossovers"]
    i = list(cross["from"]).index("sqrt")
    assert 140 <= cross["speed_kmh"][i] <= 155


def test_lifetime_fixed_leg_matches_cli(cli):
    doc = cli.json("lifetime", "--mission", "uam", "--leg", "50km", "--speed", "146kmh")
    cols = eaplan.lifetime(mission=leg(50), speed_kmh=146)
    assert_same_rows(cols, doc["results"])
    assert list(cols) == ["scenario", "flight", "capacity_ah", "soh", "dod", "stress"]


@pytest.mark.parametrize(
    ("args", "kwargs"),
    [
        (("--leg", "50km", "--speed", "100..150:10"),
         {"mission": leg(50), "speed_kmh": range(100, 151, 10)}),
        (
            ("--leg", "45000m", "--dod-max", "45%", "--dod-ref", "first-flight",
             "--speed", "90..170:20", "--capacity", "90Ah", "--scenario", "sqrt-exp,linear",
             "--max-cycles", "3000"),
            {"mission": leg(45, dod_max=0.45, dod_ref="first-flight"),
             "speed_kmh": [90, 110, 130, 150, 170], "capacity_ah": 90,
             "scenario": ["sqrt-exp", "linear"], "max_cycles": 3000},
        ),
    ],
)
def test_sweep_fixed_leg_matches_cli(cli, args, kwargs):
    doc = cli.json("sweep", "--mission", "uam", *args)
    cols = eaplan.sweep(**kwargs)
    assert_same_rows(cols, doc["results"])
    assert list(cols) == [
        "scenario", "capacity_ah", "speed_kmh", "leg_km", "dod_max", "flights", "distance_km",
        "end_reason", "first_dod", "last_dod",
    ]
    # The dict is the CLI's own mission value (the serde schema), defaults filled in.
    want = {"dod_max": 0.5, "dod_ref": "design", **kwargs["mission"]}
    assert doc["inputs"]["mission"] == want


def test_sweep_fixed_leg_default_speeds_are_the_cli_default(cli):
    doc = cli.json("sweep", "--mission", "uam", "--leg", "50km", "--scenario", "sqrt")
    cols = eaplan.sweep(mission=leg(50), scenario="sqrt")
    assert_same_rows(cols, doc["results"])
    assert cols["speed_kmh"][0] == 50 and cols["speed_kmh"][-1] == 200


def test_full_discharge_mission_spellings_are_the_default():
    a = eaplan.sweep(speed_kmh=[80, 120])
    for m in ("full-discharge", {"kind": "full-discharge"}):
        b = eaplan.sweep(speed_kmh=[80, 120], mission=m)
        assert all(np.array_equal(a[k], b[k]) for k in a)
    a = eaplan.lifetime(speed_kmh=100, scenario="sqrt", max_cycles=50)
    b = eaplan.lifetime(speed_kmh=100, scenario="sqrt", max_cycles=50, mission="full-discharge")
    assert all(np.array_equal(a[k], b[k]) for k in a)


def test_fixed_leg_infeasible_is_the_cli_message(cli):
    p = cli.run("optimize", "--mission", "uam", "--leg", "500km")
    assert p.returncode == 3 and p.stdout == ""
    with pytest.raises(eaplan.InfeasibleMissionError) as e:
        eaplan.optimize(mission=leg(500))
    assert isinstance(e.value, ValueError)
    assert p.stderr.strip() == f"error: {e.value}"


DATA = Path(__file__).resolve().parents[2] / "tests" / "data" / "pybamm-chen2020"


def test_discharge_fit_and_simulate_match_cli(cli, tmp_path: Path):
    import json

    curves = DATA / "constant_current.csv"
    p = cli.run("discharge", "fit", "--curves", str(curves))
    assert p.returncode == 0, p.stderr
    cell = eaplan.discharge_fit(curves=curves)
    assert cell == json.loads(p.stdout)
    cell_file = tmp_path / "cell.json"
    cell_file.write_text(p.stdout)
    doc = cli.json("discharge", "simulate", "--cell", str(cell_file), "--power", "9W",
                   "--cutoff-voltage", "2.5V")
    for c in (cell, cell_file, str(cell_file)):
        r = eaplan.discharge_simulate(cell=c, power_w=9, cutoff_voltage_v=2.5)
        assert r["summary"] == doc["summary"]
        assert_same_rows(r["results"], doc["results"])


def test_discharge_preset_matches_cli(cli):
    doc = cli.json("discharge", "simulate", "--preset", "electrify-1300", "--power", "34W",
                   "--steps-per-hour", "360", "--rate", "plain")
    r = eaplan.discharge_simulate(preset="electrify-1300", power_w=34, steps_per_hour=360,
                                  rate="plain")
    assert r["summary"] == doc["summary"]
    assert_same_rows(r["results"], doc["results"])


def test_discharge_beyond_a_plausible_c_rate_warns_as_the_cli_does(cli):
    """A march drawing more than 50 C: the library's one warning, on the CLI's stderr and as
    an EaplanWarning, with the same summary."""
    doc = cli.json("discharge", "simulate", "--preset", "electrify-1300", "--power", "900W")
    with pytest.warns(eaplan.EaplanWarning) as caught:
        r = eaplan.discharge_simulate(preset="electrify-1300", power_w=900)
    words = [str(w.message) for w in caught]
    assert len(words) == 1 and "beyond what Li-ion cells deliver (> 50 C)" in words[0]
    assert words == doc["warnings"]
    assert r["summary"] == doc["summary"]


def test_voltage_aware_pack_matches_cli(cli, tmp_path: Path):
    """A [pack] table in the config dict gives the CLI's --pack --cell results."""
    cfg = eaplan.default_config()
    cfg["pack"] = {"series": 68, "parallel": 16, "cell_preset": "electrify-1300"}
    doc = cli.json("sweep", "--speed", "90..110:10", "--pack", "68s16p", "--cell",
                   "electrify-1300")
    assert_same_rows(eaplan.sweep(speed_kmh=[90, 100, 110], config=cfg), doc["results"])
    path = tmp_path / "pack.toml"
    path.write_text(eaplan.to_toml(cfg))
    doc = cli.json("optimize", "--mission", "uam", "--leg", "30km", "--speed", "80..160:5",
                   "--config", str(path))
    r = eaplan.optimize(mission=leg(30), speed_kmh=(80, 160, 5), config=path)
    assert_same_rows(r["per_speed"], flat_per_speed(doc))
    want = cli.error("sweep", "--config", str(path), "--capacity", "70Ah")
    assert want.startswith("invalid capacity_ah: cannot be combined with a pack")
    with pytest.raises(ValueError) as e:
        eaplan.sweep(config=cfg, capacity_ah=70)
    assert str(e.value) == want


FADE = Path(__file__).resolve().parents[2] / "tests" / "data" / "fade" / "synthetic_sqrt.csv"
VAH01 = Path(__file__).resolve().parents[3] / "shared" / "data" / "cmu-evtol-vah01"


def test_fade_fit_matches_cli(cli, tmp_path: Path):
    """fade_fit gives the CLI's JSON document (without its envelope) and its [[fade]] block,
    warnings as EaplanWarning; bad input is the CLI's one line."""
    cases = [
        (["--capacity", str(FADE), "--x", "flights", "--y", "capacity_ah", "--stress", "2",
          "--c-rate", "0.5..2", "--dod", "0.2..0.9"],
         dict(capacity=FADE, x="flights", y="capacity_ah", stress=2, c_rate=(0.5, 2),
              dod=[0.2, 0.9])),
    ]
    if VAH01.is_dir():
        cases.append((
            ["--capacity", str(VAH01 / "rpt_capacity_VAH01.csv"), "--resistance",
             str(VAH01 / "dcir_VAH01.csv"), "--x", "missions_before_rpt", "--y",
             "rpt_capacity_Ah", "--eol", "0.85"],
            dict(capacity=str(VAH01 / "rpt_capacity_VAH01.csv"),
                 resistance=VAH01 / "dcir_VAH01.csv", x="missions_before_rpt",
                 y="rpt_capacity_Ah", eol_soh=0.85),
        ))
    else:
        print(f"skipped the VAH01 case: {VAH01} is absent (the shared CMU eVTOL data)")
    for args, kwargs in cases:
        doc = cli.json("fade", "fit", *args)
        assert doc.pop("schema_version") == 1 and doc.pop("command") == "fade fit"
        with pytest.warns(eaplan.EaplanWarning) as caught:
            got = eaplan.fade_fit(**kwargs)
        assert got == doc
        assert [str(w.message) for w in caught] == doc["warnings"]
        p = cli.run("fade", "fit", *args, "--format", "toml")
        assert p.returncode == 0, p.stderr
        block = eaplan.fade_fit(**kwargs, format="toml")
        assert block == p.stdout
        assert "log_covariance = [[" in block
        # the block is a scenario's [[fade]] table
        assert tomllib.loads(block)["fade"][0]["uncertainty"]["log_covariance"]
    want = cli.error("fade", "fit", "--capacity", str(FADE), "--stress", "0")
    with pytest.raises(ValueError) as e:
        eaplan.fade_fit(capacity=FADE, stress=0)
    # the same words, naming Python's keyword where the CLI names its flag
    assert str(e.value) == want.replace("--stress", "stress")
    with pytest.raises(ValueError, match=r"^invalid eol_soh 1\.5: expected a fraction"):
        eaplan.fade_fit(capacity=FADE, eol_soh=1.5)
    with pytest.raises(ValueError, match="invalid format"):
        eaplan.fade_fit(capacity=FADE, format="csv")
    with pytest.raises(ValueError, match="invalid c_rate: expected a pair"):
        eaplan.fade_fit(capacity=FADE, c_rate=(1, 2, 3))
    missing = tmp_path / "missing.csv"
    want = cli.error("fade", "fit", "--capacity", str(missing))
    with pytest.raises(ValueError) as e:
        eaplan.fade_fit(capacity=missing)
    assert str(e.value) == want
