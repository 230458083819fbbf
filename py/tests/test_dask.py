"""eaplan.dask: a 1,000-draw Monte Carlo on a 2-worker LocalCluster equals the serial run (scenario
studies and fleets)."""

from __future__ import annotations

import pytest

import eaplan
import eaplan.dask as ed

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def client():
    # Two worker processes, one thread each: the real thing, pickling chunks to other
    # interpreters that import eaplan themselves.
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as c:
        yield c


def _uncertain_config():
    cfg = eaplan.default_config()
    for f in cfg["fade"]:
        f["uncertainty"] = {"alpha": {"lognormal": 0.1}}
    cfg["battery"]["uncertainty"] = {"capacity_ah": {"normal": {"sd": 1.0}}}
    return cfg


def test_library_montecarlo_on_the_cluster_equals_serial(client):
    cfg = _uncertain_config()
    serial = eaplan.lifetime(speed_kmh=100.0, config=cfg, draws=1000, seed=3)
    assert serial["draws"] == 1000
    b = serial["bands"]["sqrt"]["cycles"]
    assert b["p10"] < b["p50"] < b["p90"]
    on_cluster = ed.run_montecarlo("lifetime", 1000, seed=3, speed_kmh=100.0, config=cfg,
                                   client=client, chunk_size=137)
    assert on_cluster == serial
    assert len(client.scheduler_info()["workers"]) == 2
    in_process = ed.run_montecarlo("lifetime", 1000, seed=3, speed_kmh=100.0, config=cfg,
                                   chunk_size=400)
    assert in_process == serial
    # The same seed as the CLI gives the same bands as optimize's draws, whatever the split.
    opt = eaplan.optimize(config=cfg, draws=64, seed=1)
    assert abs(sum(opt["probabilities"].values()) - 1.0) < 1e-12
    assert ed.run_montecarlo("optimize", 64, seed=1, config=cfg, chunk_size=10) == opt
    # A banded sweep, its warnings included (speeds below the stall speed).
    with pytest.warns(eaplan.EaplanWarning, match="below the stall speed"):
        sweep = eaplan.sweep(config=cfg, speed_kmh=[60.0, 100.0], draws=300, seed=2)
    assert sweep["warnings"]
    with pytest.warns(eaplan.EaplanWarning, match="below the stall speed"):
        spread = ed.run_montecarlo("sweep", 300, seed=2, config=cfg, speed_kmh=[60.0, 100.0],
                                   client=client, chunk_size=70)
    assert spread == sweep


def test_fleet_draws_on_the_cluster_equal_serial(client):
    serial = eaplan.fleet_simulate(None, draws=12, seed=5)
    assert serial["draws"] == 12
    on_cluster = ed.run_montecarlo("fleet", 12, seed=5, client=client, chunk_size=5)
    assert on_cluster == serial
    with pytest.raises(ValueError, match="the fleet study takes only config"):
        ed.run_montecarlo("fleet", 2, speed_kmh=100.0)


def test_library_montecarlo_bad_input():
    cfg = _uncertain_config()
    for kw, says in [
        ({"draws": 0}, "invalid draws = 0: expected 1 to 10000000"),
        ({"draws": 10, "seed": -1}, "invalid seed = -1"),
    ]:
        with pytest.raises(ValueError, match=says):
            eaplan.lifetime(speed_kmh=100.0, config=cfg, **kw)
    with pytest.raises(ValueError, match="no parameter of the scenario carries a distribution"):
        eaplan.lifetime(speed_kmh=100.0, draws=10)
    cfg["fade"][0]["uncertainty"] = {"alpha": {"lognormal": {"sigma": -0.1}}}
    with pytest.raises(ValueError, match=r"fade\[linear\]\.uncertainty\.alpha\.sigma = -0\.1"):
        eaplan.lifetime(speed_kmh=100.0, config=cfg, draws=10)
    with pytest.raises(ValueError, match="not the output of montecarlo_stats"):
        eaplan.montecarlo_merge(["{}"])
    with pytest.raises(ValueError, match="invalid draws = 0"):
        ed.run_montecarlo("lifetime", 0, speed_kmh=100.0)
