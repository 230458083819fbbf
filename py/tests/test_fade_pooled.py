"""eaplan.fade_fit(..., pooled=True) gives the CLI's `fade fit --pooled` JSON document and its
[[fade]] block; bad input is the CLI's one line."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

import eaplan

POOLED = Path(__file__).resolve().parents[2] / "tests" / "data" / "fade" / "pooled_sqrt.csv"


def test_pooled_fade_fit_matches_cli(cli, tmp_path: Path):
    args = ["--capacity", str(POOLED), "--x", "flights", "--y", "capacity_ah", "--pooled",
            "--cell-col", "cell", "--eol", "0.85"]
    kwargs = dict(capacity=POOLED, x="flights", y="capacity_ah", pooled=True, cell_col="cell",
                  eol_soh=0.85)
    doc = cli.json("fade", "fit", *args)
    assert doc.pop("schema_version") == 1 and doc.pop("command") == "fade fit"
    got = eaplan.fade_fit(**kwargs)
    assert got == doc
    assert [p["cell"] for p in got["packs"]] == ["c1", "c2", "c3", "c4"]
    assert got["population"]["alpha_spread"] > 0
    p = cli.run("fade", "fit", *args, "--format", "toml")
    assert p.returncode == 0, p.stderr
    block = eaplan.fade_fit(**kwargs, format="toml")
    assert block == p.stdout
    fade = tomllib.loads(block)["fade"][0]
    assert fade["name"] == "pooled-sqrt"
    assert fade["uncertainty"]["log_covariance"][0][0] > 0


def test_pooled_fade_fit_refuses_bad_input_as_the_cli(cli, tmp_path: Path):
    one = tmp_path / "one.csv"
    one.write_text("cell,flights,capacity_ah\na,0,3\na,50,2.9\na,100,2.85\n")
    want = cli.error("fade", "fit", "--capacity", str(one), "--x", "flights", "--y",
                     "capacity_ah", "--pooled")
    assert "a pooled fit needs at least 2 cells or packs" in want
    with pytest.raises(ValueError) as e:
        eaplan.fade_fit(capacity=one, x="flights", y="capacity_ah", pooled=True)
    assert str(e.value) == want
    want = cli.error("fade", "fit", "--capacity", str(one), "--x", "flights", "--y",
                     "capacity_ah", "--pooled", "--cell-col", "pack")
    with pytest.raises(ValueError) as e:
        eaplan.fade_fit(capacity=one, x="flights", y="capacity_ah", pooled=True, cell_col="pack")
    # the same words, naming Python's keyword where the CLI names its flag
    assert str(e.value) == want.replace("--cell-col", "cell_col")
    with pytest.raises(ValueError, match="give pooled=True too"):
        eaplan.fade_fit(capacity=POOLED, cell_col="cell")


LOAD = Path(__file__).resolve().parents[2] / "tests" / "data" / "fade" / "pooled_load.csv"


def test_pooled_covariates_match_cli(cli):
    args = ["--capacity", str(LOAD), "--x", "flights", "--y", "capacity_ah", "--pooled",
            "--covariate", "load_a", "--covariate-at", "load_a=14"]
    kwargs = dict(capacity=LOAD, x="flights", y="capacity_ah", pooled=True,
                  covariates=["load_a"], covariate_at={"load_a": 14.0})
    doc = cli.json("fade", "fit", *args)
    doc.pop("schema_version"), doc.pop("command")
    got = eaplan.fade_fit(**kwargs)
    assert got == doc
    law = next(l for l in got["laws"] if l["law"] == got["chosen"])
    assert law["covariates"][0]["name"] == "load_a"
    assert abs(law["covariates"][0]["slope"] - 0.1) < 0.02
    assert got["population"]["covariates"] == {"load_a": 14.0}
    p = cli.run("fade", "fit", *args, "--format", "toml")
    assert eaplan.fade_fit(**kwargs, format="toml") == p.stdout
    with pytest.raises(ValueError, match="covariate_at: temp is not one of covariates"):
        eaplan.fade_fit(**dict(kwargs, covariate_at={"temp": 1.0}))
    with pytest.raises(ValueError, match="give pooled=True"):
        eaplan.fade_fit(capacity=LOAD, x="flights", y="capacity_ah", covariates=["load_a"])
