"""charge_fit gives the CLI's `charge fit` JSON document (without its envelope) and its TOML
line, warnings as EaplanWarning; bad input is the CLI's one line, naming Python's keyword."""

from __future__ import annotations

import json
import tomllib
import warnings
from pathlib import Path

import pytest

import eaplan

ROOT = Path(__file__).resolve().parents[2]
CMU = ROOT.parent / "shared" / "data" / "cmu-evtol-charge" / "rpt_capacity.csv"

# Charges of the example's cell timed by the model at R_ch = 0.05 ohm (cli/tests/charge_readme.rs).
RECORDS = """# made by the model
c_rate,start_depth_mah,time_s
0.5,2500,6311.610585237383
1,1700,2587.603483340759
2,3000,2710.8268154390034
"""

# Capacity checks of four cells at three rates: 1 - SOH = 0.004 (c/1)^0.3 sqrt(n), rounded.
CELLS = """cell_id,c_rate,missions_before_rpt,capacity_fraction
a,0.5,0,1.0
a,0.5,100,0.9675
a,0.5,400,0.9350
b,1.0,0,1.0
b,1.0,100,0.9600
b,1.0,400,0.9200
c,1.0,0,1.0
c,1.0,100,0.9610
c,1.0,400,0.9190
d,2.0,0,1.0
d,2.0,100,0.9508
d,2.0,400,0.9015
"""


@pytest.fixture
def files(tmp_path: Path) -> dict[str, Path]:
    scenario = tomllib.loads((ROOT / "examples" / "evtol-vtc6" / "scenario.toml").read_text())
    out = {"records": tmp_path / "rec.csv", "cell": tmp_path / "cell.json",
           "cells": tmp_path / "cells.csv"}
    out["records"].write_text(RECORDS)
    out["cell"].write_text(json.dumps(scenario["pack"]["cell"]))
    out["cells"].write_text(CELLS)
    return out


def check(cli, args: list[str], kwargs: dict) -> None:
    doc = cli.json("charge", "fit", *args)
    assert doc.pop("schema_version") == 1 and doc.pop("command") == "charge fit"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        got = eaplan.charge_fit(**kwargs)
    assert got == doc
    assert [str(w.message) for w in caught if w.category is eaplan.EaplanWarning] \
        == doc["warnings"]
    p = cli.run("charge", "fit", *args, "--format", "toml")
    assert p.returncode == 0, p.stderr
    assert eaplan.charge_fit(**kwargs, format="toml") == p.stdout


def test_charge_resistance_matches_cli(cli, files):
    check(cli, ["--records", str(files["records"]), "--cell", str(files["cell"]),
                "--one-c-a", "3"],
          dict(records=files["records"], cell=str(files["cell"]), one_c_a=3))
    got = eaplan.charge_fit(records=files["records"], cell=files["cell"], one_c_a=3)
    assert abs(got["fit"]["resistance_ohm"] / 0.05 - 1) < 1e-4
    assert len(got["results"]) == 3


def test_charge_exponent_matches_cli(cli, files):
    check(cli, ["--cells", str(files["cells"]), "--c-ref", "1"],
          dict(cells=files["cells"], c_ref=1.0))
    if CMU.exists():
        check(cli, ["--cells", str(CMU)], dict(cells=CMU))
    else:
        print(f"skipped the CMU case: {CMU} is absent (the shared CMU eVTOL charge data)")


def test_bad_input_is_the_cli_line(cli, files, tmp_path: Path):
    want = cli.error("charge", "fit", "--cells", str(files["cells"]), "--c-ref", "0")
    with pytest.raises(ValueError) as e:
        eaplan.charge_fit(cells=files["cells"], c_ref=0)
    assert str(e.value) == want.replace("c-ref", "c_ref")
    missing = tmp_path / "missing.csv"
    want = cli.error("charge", "fit", "--cells", str(missing))
    with pytest.raises(ValueError) as e:
        eaplan.charge_fit(cells=missing)
    assert str(e.value) == want
    with pytest.raises(ValueError, match=r"^invalid cell: records needs cell cell\.json$"):
        eaplan.charge_fit(records=files["records"])
    with pytest.raises(ValueError, match="give records or cells, not both"):
        eaplan.charge_fit(records=files["records"], cell=files["cell"], cells=files["cells"])
    with pytest.raises(ValueError, match="invalid format"):
        eaplan.charge_fit(cells=files["cells"], format="csv")
    with pytest.raises(TypeError, match="cells must be a str or an os.PathLike"):
        eaplan.charge_fit(cells=3)
