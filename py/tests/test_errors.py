"""Bad input raises ValueError with the library's message, the CLI's (TypeError for wrong types),
never a crash."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import eaplan


def message(fn, **kwargs) -> str:
    with pytest.raises(ValueError) as e:
        fn(**kwargs)
    return str(e.value)


def test_unknown_scenario_is_the_cli_message(cli):
    want = cli.error("lifetime", "--speed", "100kmh", "--scenario", "sqrtt")
    assert message(eaplan.lifetime, speed_kmh=100, scenario="sqrtt") == want
    assert message(eaplan.sweep, scenario=["sqrt", "sqrtt"]) == want
    assert message(eaplan.optimize, scenario="sqrtt") == want
    assert want.startswith('invalid scenario: unknown scenario "sqrtt"')


@pytest.mark.parametrize(
    ("old", "new", "expect"),
    [
        ("cd0 =", "cd_0 =", "unknown field `cd_0`"),
        ("eol_soh = 0.8", "eol_soh = 1.5", "invalid battery.eol_soh = 1.5"),
        ("capacity_ah = 80.0", "capacity_ah = -5.0", "invalid battery.capacity_ah = -5 Ah"),
        ('law = "sqrt"', 'law = "cubic"', "cubic"),
        ("beta = 1000.0", "", "invalid fade[sqrt-exp].beta: is required by the sqrt-exp law"),
    ],
)
def test_bad_config_file_is_the_cli_message(cli, tmp_path: Path, old, new, expect):
    text = eaplan.to_toml()
    assert old in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new, 1))
    want = cli.error("sweep", "--config", str(path))
    assert expect in want
    assert message(eaplan.sweep, config=path) == want
    assert message(eaplan.lifetime, speed_kmh=100, config=str(path)) == want


def test_bad_config_dict_has_the_model_message(cli, tmp_path: Path):
    cfg = eaplan.default_config()
    cfg["battery"]["eol_soh"] = 1.5
    path = tmp_path / "bad.toml"
    path.write_text(eaplan.to_toml().replace("eol_soh = 0.8", "eol_soh = 1.5"))
    want = cli.error("sweep", "--config", str(path))
    assert message(eaplan.sweep, config=cfg) == want
    # Structural errors have no line in a dict: the key and what is accepted.
    cfg = eaplan.default_config()
    cfg["aircraft"]["cd_0"] = 0.02
    got = message(eaplan.sweep, config=cfg)
    assert got.startswith("invalid config.aircraft.cd_0: unknown field `cd_0`, expected one of"), got
    # A dict may be partial, as a file may: the defaults fill what it leaves out, and a bad value
    # gets the model's range message, not "missing field".
    cfg = eaplan.default_config()
    del cfg["aircraft"]["mass_kg"]
    assert eaplan.sweep(speed_kmh=100, config=cfg)["cycles"].tolist() == (
        eaplan.sweep(speed_kmh=100)["cycles"].tolist()
    )
    partial = {"battery": {"eol_soh": 0.7}}
    path = tmp_path / "partial.toml"
    path.write_text("[battery]\neol_soh = 0.7\n")
    assert eaplan.sweep(speed_kmh=100, config=partial)["cycles"].tolist() == (
        eaplan.sweep(speed_kmh=100, config=path)["cycles"].tolist()
    )
    assert "eol_soh = 0.7" in eaplan.to_toml(partial)
    assert message(eaplan.sweep, config={"battery": {"eol_soh": 1.5}}) == want
    assert message(eaplan.sweep, config={"aircraft": {"mass_kg": float("nan")}}) == (
        "invalid aircraft.mass_kg = NaN kg: expected a finite number > 0"
    )
    assert message(eaplan.sweep, config={"battery": {"capacity_ah": "80"}}) == (
        'invalid config.battery.capacity_ah: invalid type: string "80", expected f64'
    )
    bad_fade = {"fade": [{"name": "f", "law": "sqrt", "alpha": -1.0}]}
    assert message(eaplan.sweep, config=bad_fade).startswith("invalid fade[f].alpha = -1")


def test_reversed_speed_range_has_the_cli_reason(cli):
    want = cli.error("optimize", "--speed", "150..50:1")
    got = message(eaplan.optimize, speed_kmh=(150, 50, 1))
    reason = "range start 150 km/h is above its end 50 km/h"
    assert want.endswith(reason) and got == f"invalid speed: {reason}"


def test_unreadable_config_file_is_the_cli_message(cli, tmp_path: Path):
    path = tmp_path / "missing.toml"
    want = cli.error("sweep", "--config", str(path))
    assert want.startswith("invalid config: cannot read ") and want.endswith(": no such file")
    assert message(eaplan.sweep, config=path) == want
    assert message(eaplan.to_toml, config=str(path)) == want
    assert message(eaplan.sweep, config=tmp_path) == cli.error("sweep", "--config", str(tmp_path))


@pytest.mark.parametrize(
    ("v", "shown"), [(-5, "-5"), (0.0, "0"), (math.nan, "NaN"), (math.inf, "inf"), (-0.5, "-0.5")]
)
def test_bad_speeds(v, shown):
    # The library's rule (ea_sweep::study::check_speed), under the Python argument's name.
    tail = f" = {shown} km/h: expected a finite number from 0.1 to 5000"
    assert message(eaplan.lifetime, speed_kmh=v) == "invalid speed_kmh" + tail
    assert message(eaplan.sweep, speed_kmh=np.array([100.0, v])) == "invalid speed_kmh[1]" + tail


def test_other_bad_values():
    assert message(eaplan.sweep, speed_kmh=[]) == (
        "invalid speed: no speeds to evaluate: give at least one speed in km/h"
    )
    assert message(eaplan.sweep, speed_kmh=[100, 6000]) == (
        "invalid speed_kmh[1] = 6000 km/h: expected a finite number from 0.1 to 5000"
    )
    assert message(eaplan.lifetime, speed_kmh=100, max_cycles=0) == (
        "invalid max_cycles = 0 cycles: expected a finite number > 0"
    )
    assert message(eaplan.lifetime, speed_kmh=100, max_cycles=-3) == (
        "invalid max_cycles = -3 cycles: expected a finite number > 0"
    )
    assert message(eaplan.sweep, max_cycles=10**9) == (
        "invalid max_cycles: 1000000000 is above the limit of 100000000 cycles per life"
    )
    assert message(eaplan.optimize, objective="speed") == (
        'invalid objective "speed": expected one of endurance, range, flights'
    )
    assert message(eaplan.optimize, speed_kmh=(50, 150, 1, 2)) == (
        "invalid speed_kmh: 4 values: expected (min, max) or (min, max, step) in km/h"
    )
    assert message(eaplan.sweep, capacity_ah=-5) == (
        "invalid battery.capacity_ah = -5 Ah: expected a finite number > 0"
    )
    assert message(eaplan.sweep, capacity_ah=[]) == (
        "invalid capacity_ah: at least one capacity is required"
    )
    assert message(eaplan.sweep, capacity_ah=[80, 0]) == (
        "invalid battery.capacity_ah = 0 Ah: expected a finite number > 0"
    )


@pytest.mark.parametrize(
    "call",
    [
        lambda: eaplan.lifetime(speed_kmh="fast"),
        lambda: eaplan.sweep(speed_kmh="50..150"),
        lambda: eaplan.sweep(speed_kmh=[1, "x"]),
        lambda: eaplan.sweep(scenario=5),
        lambda: eaplan.sweep(config=5),
        lambda: eaplan.sweep(max_cycles="many"),
        lambda: eaplan.optimize(speed_kmh="50..150"),
        lambda: eaplan.lifetime(100),
        lambda: eaplan.sweep(mission=5),
        lambda: eaplan.optimize(mission=["fixed-leg", 50]),
        lambda: eaplan.lifetime(speed_kmh=100, mission=b"full-discharge"),
        lambda: eaplan.optimize(mission={"kind": "fixed-leg", "leg_km": 50}, speed_kmh="fast"),
    ],
)
def test_wrong_types_raise_type_error(call):
    with pytest.raises(TypeError):
        call()


def leg(leg_km, **kw):
    return {"kind": "fixed-leg", "leg_km": leg_km, **kw}


def test_fixed_leg_bad_values():
    """The mission's values are the library's to check, in every study and in the aliases."""
    for study in (eaplan.sweep, eaplan.optimize):
        assert message(study, mission=leg(0)) == "invalid leg = 0 km: expected a finite number > 0"
    assert message(eaplan.lifetime, mission=leg(-3), speed_kmh=100) == (
        "invalid leg = -3 km: expected a finite number > 0"
    )
    assert message(eaplan.optimize, mission=leg(50, dod_max=1.2)) == (
        "invalid dod_max = 1.2: expected a finite number in (0, 1]"
    )
    assert message(eaplan.lifetime, mission=leg(50), speed_kmh=math.nan) == (
        "invalid speed_kmh = NaN km/h: expected a finite number from 0.1 to 5000"
    )
    with pytest.warns(DeprecationWarning):
        assert message(eaplan.uam, leg_km=0) == (
            "invalid leg = 0 km: expected a finite number > 0"
        )
    with pytest.warns(DeprecationWarning):
        assert message(eaplan.uam, leg_km=50, dod_ref="middle") == (
            'invalid dod_ref: unknown reading "middle": expected design or first-flight'
        )
    with pytest.warns(DeprecationWarning):
        assert message(eaplan.uam_lifetime, leg_km=50, dod_max=0, speed_kmh=100) == (
            "invalid dod_max = 0: expected a finite number in (0, 1]"
        )


def test_bad_missions():
    # A dict is read with the MissionSpec schema: the key and what is accepted.
    got = message(eaplan.sweep, mission={"kind": "uam", "leg_km": 50})
    assert got.startswith("invalid mission.kind: unknown variant `uam`, expected"), got
    assert "`fixed-leg`" in got
    assert message(eaplan.sweep, mission={"kind": "fixed-leg"}) == (
        "invalid mission: missing field `leg_km`"
    )
    got = message(eaplan.optimize, mission=leg(50, dod_max=0.5, leg=3))
    assert got.startswith("invalid mission: unknown field `leg`, expected one of"), got
    got = message(eaplan.optimize, mission=leg(50, dod_ref="middle"))
    assert got.startswith("invalid mission: unknown variant `middle`, expected"), got
    assert message(eaplan.lifetime, mission="uam", speed_kmh=100) == (
        'invalid mission "uam": expected None, "full-discharge", or a dict such as '
        '{"kind": "fixed-leg", "leg_km": 50}'
    )
    # Arguments that do not apply to the fixed leg.
    assert message(eaplan.optimize, mission=leg(50), objective="range") == (
        "invalid objective: range applies only to the full-discharge mission: the fixed-leg "
        "mission maximises the number of flights"
    )
    assert message(eaplan.optimize, mission=leg(50), capacity_ah=[80, 90]).startswith(
        "invalid capacity_ah: a list of capacities applies only to the full-discharge mission"
    )
    assert message(eaplan.optimize, mission=leg(50), speed_kmh=(150, 50, 1)) == (
        "invalid speed: range start 150 km/h is above its end 50 km/h"
    )


def test_fixed_leg_lifetime_infeasible_speed_is_the_cli_message(cli):
    p = cli.run("lifetime", "--mission", "uam", "--leg", "50km", "--speed", "60kmh")
    assert p.returncode == 3
    with pytest.raises(eaplan.InfeasibleMissionError) as e:
        eaplan.lifetime(mission=leg(50), speed_kmh=60)
    assert p.stderr.strip() == f"error: {e.value}"
    with pytest.warns(DeprecationWarning), pytest.raises(eaplan.InfeasibleMissionError) as e2:
        eaplan.uam_lifetime(leg_km=50, speed_kmh=60)
    assert str(e2.value) == str(e.value)


def test_bad_curve_files_are_the_cli_message(cli, tmp_path: Path):
    bad = tmp_path / "curves.csv"
    bad.write_text("current_a,discharged_mah\n1,0\n1,10\n")
    want = cli.error("discharge", "fit", "--curves", str(bad))
    assert message(eaplan.discharge_fit, curves=bad) == want
    assert str(bad) in want
    bad.write_text("current_a,discharged_mah,voltage_v\n1,0,4.1\n1,10,x\n")
    want = cli.error("discharge", "fit", "--curves", str(bad))
    assert message(eaplan.discharge_fit, curves=str(bad)) == want
    missing = tmp_path / "none.csv"
    assert message(eaplan.discharge_fit, curves=missing) == cli.error(
        "discharge", "fit", "--curves", str(missing)
    )
    assert message(eaplan.discharge_fit, curves=bad, model="spline") == (
        'invalid model "spline": expected one of auto, rational, monotone'
    )


def test_bad_cells_are_the_cli_message(cli, tmp_path: Path):
    import json

    cell = eaplan.discharge_fit(
        curves=Path(__file__).resolve().parents[2]
        / "tests" / "data" / "pybamm-chen2020" / "constant_current.csv"
    )
    cell["schema_version"] = 99
    path = tmp_path / "cell.json"
    path.write_text(json.dumps(cell))
    want = cli.error("discharge", "simulate", "--cell", str(path), "--power", "9W")
    assert message(eaplan.discharge_simulate, cell=path, power_w=9) == want
    assert "schema" in want
    want = cli.error("discharge", "simulate", "--preset", "nope", "--power", "9W")
    assert message(eaplan.discharge_simulate, preset="nope", power_w=9) == want
    assert message(eaplan.discharge_simulate, preset="electrify-1300", power_w=-1) == (
        "invalid power_w = -1 W: expected a finite number > 0"
    )
    assert message(eaplan.discharge_simulate, power_w=9) == (
        "give cell (a dict or a cell file) or preset"
    )
    assert message(eaplan.discharge_simulate, preset="electrify-1300", power_w=9,
                   steps_per_hour=0) == "invalid steps_per_hour = 0: expected an integer in 1..=360000"
    assert message(eaplan.discharge_simulate, preset="electrify-1300", power_w=9,
                   rate="fast") == 'invalid rate "fast": expected one of auto, plain'
