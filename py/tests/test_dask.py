"""eaplan.dask: a 1,000-draw Monte Carlo on a 2-worker LocalCluster equals the serial run."""

from __future__ import annotations

import numpy as np
import pytest

import eaplan
import eaplan.dask as ed

pd = pytest.importorskip("pandas")
distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def client():
    # Two worker processes, one thread each: the real thing, pickling chunks to other
    # interpreters that import eaplan themselves.
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as c:
        yield c


def test_draws_are_seeded():
    a, b = ed.sample_draws(1000, seed=42), ed.sample_draws(1000, seed=42)
    assert all(np.array_equal(a[k], b[k], equal_nan=a[k].dtype != object) for k in a)
    c = ed.sample_draws(1000, seed=43)
    assert not np.array_equal(a["alpha"], c["alpha"])
    assert set(a["law"]) == {"linear", "sqrt", "sqrt-exp"}
    assert np.isnan(a["beta"][a["law"] != "sqrt-exp"]).all()


def test_cluster_equals_serial(client):
    draws = ed.sample_draws(1000, seed=2024, capacity_ah=(60.0, 90.0))
    serial = ed.run_batch(draws, chunk_size=1000)
    assert len(serial) == 1000
    assert serial["draw"].tolist() == list(range(1000))
    distributed_df = ed.run_batch(draws, client=client, chunk_size=100)
    pd.testing.assert_frame_equal(serial, distributed_df, check_exact=True)
    # Workers really took part.
    assert len(client.scheduler_info()["workers"]) == 2
    # One Rust call over all draws gives the same table.
    whole = pd.DataFrame(eaplan.lifetime_batch(**{k: draws[k] for k in ed.COLUMNS if k in draws}))
    pd.testing.assert_frame_equal(serial, whole, check_exact=True)


def test_uam_legs_on_the_cluster_equal_serial(client):
    draws = ed.sample_draws(1000, seed=11, leg_km=(20.0, 80.0), dod_max=(0.4, 0.6),
                            speed_kmh=(90.0, 180.0))
    serial = ed.run_batch(draws, chunk_size=250)
    assert list(serial.columns) == [
        "draw", "scenario", "capacity_ah", "speed_kmh", "leg_km", "dod_max", "flights",
        "distance_km", "end_reason", "first_dod", "last_dod",
    ]
    reasons = set(serial.end_reason)
    assert "eol" in reasons and "infeasible" in reasons, reasons
    on_cluster = ed.run_batch(draws, client=client, chunk_size=100)
    pd.testing.assert_frame_equal(serial, on_cluster, check_exact=True)
    # Each row is the UAM mission of that draw alone.
    for i in (0, 500, 999):
        row = serial.iloc[i]
        if row.end_reason == "infeasible":
            continue
        cfg = eaplan.default_config()
        f = {"name": draws["name"][i], "law": draws["law"][i], "alpha": draws["alpha"][i]}
        if f["law"] == "sqrt-exp":
            f.update(alpha_exp=draws["alpha_exp"][i], beta=draws["beta"][i])
        cfg["fade"] = [f]
        mission = {"kind": "fixed-leg", "leg_km": draws["leg_km"][i],
                   "dod_max": draws["dod_max"][i]}
        h = eaplan.lifetime(mission=mission, speed_kmh=draws["speed_kmh"][i], config=cfg)
        assert row.flights == len(h["flight"])
        assert row.last_dod == h["dod"][-1]


def test_rows_are_the_sweep_of_each_draw():
    draws = ed.sample_draws(30, seed=5, spread=0.0)
    df = ed.run_batch(draws, chunk_size=7)
    for i in (0, 13, 29):
        row = df.iloc[i]
        one = eaplan.sweep(speed_kmh=[draws["speed_kmh"][i]], scenario=draws["name"][i])
        assert row.scenario == one["scenario"][0]
        assert row.cycles == one["cycles"][0]
        assert row.total_range_km == one["total_range_km"][0]


def test_bad_batches():
    with pytest.raises(ValueError, match="chunk_size"):
        ed.run_batch(ed.sample_draws(3, seed=1), chunk_size=0)
    with pytest.raises(ValueError, match="missing column"):
        ed.run_batch({"law": ["sqrt"]})
    d = ed.sample_draws(10, seed=1)
    d["alpha"][7] = -1.0
    with pytest.raises(ValueError, match=r"invalid draw\[7\]"):
        ed.run_batch(d, chunk_size=4)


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
