"""eaplan.fleet_simulate / fleet_optimize give exactly the CLI's `eaplan fleet` JSON."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

import eaplan
from test_cli_parity import assert_same_rows


@pytest.fixture(scope="module")
def fleet_file(cli, tmp_path_factory):
    path = tmp_path_factory.mktemp("fleet") / "fleet.toml"
    out = cli.run("fleet", "init")
    assert out.returncode == 0, out.stderr
    path.write_text(out.stdout)
    return path


def test_fleet_simulate_matches_cli(cli, fleet_file):
    doc = cli.json("fleet", "simulate", "--fleet", str(fleet_file))
    for config in (None, fleet_file, str(fleet_file)):
        r = eaplan.fleet_simulate(config)
        assert r["summary"] == doc["summary"]
        assert r["cost_split"] == doc["cost_split"]
        assert_same_rows(r["per_year"], doc["per_year"])
        assert_same_rows(r["groups"], doc["groups"])
        assert_same_rows(r["routes"], doc["routes"])
        assert_same_rows(r["tails"], doc["tails"])
        # `retired_day` is NaN in the columns where the JSON has null (a pack still in service):
        # never 0 or an unsigned sentinel.
        assert r["packs"]["retired_day"].dtype == np.float64
        packs = [
            dict(p, retired_day=float("nan") if p["retired_day"] is None else p["retired_day"])
            for p in doc["packs"]
        ]
        assert_same_rows(r["packs"], packs)


def test_fleet_money_and_none_match_cli(cli, fleet_file, tmp_path):
    # a lost flight's price, a discount rate, a later group; one year: no pack retires
    text = fleet_file.read_text().replace(
        "[cost]\n", "[cost]\nlost_flight_usd = 300.0\ndiscount_rate = 0.06\n"
    )
    for years in ("8", "1"):
        path = tmp_path / f"money{years}.toml"
        body = text.replace("years = 8 ", f"years = {years} ")
        if years == "8":
            body = body.replace('name = "charter"', 'name = "charter"\nin_service_from_year = 3')
        path.write_text(body)
        doc = cli.json("fleet", "simulate", "--fleet", str(path))
        r = eaplan.fleet_simulate(path)
        assert_same_rows(r["per_year"], doc["per_year"])
        assert_same_rows(r["groups"], doc["groups"])
        for k, v in doc["summary"].items():
            if v is None:
                # none is NaN in Python, never 0
                assert r["summary"][k] != r["summary"][k], k
            else:
                assert r["summary"][k] == v, k
        if years == "1":
            assert doc["summary"]["mean_pack_flights"] is None
            assert np.isnan(r["summary"]["mean_pack_days"])
            assert np.isnan(r["packs"]["retired_day"]).all()
            assert any("no pack retired" in w for w in r["warnings"])
        else:
            assert r["per_year"]["flights"][0] > 0
            assert r["summary"]["npv_usd"] < r["summary"]["cost_usd"]


def test_fleet_simulate_takes_a_dict(cli, fleet_file):
    config = tomllib.loads(fleet_file.read_text())
    r = eaplan.fleet_simulate(config)
    assert r["summary"] == eaplan.fleet_simulate(fleet_file)["summary"]


def test_fleet_optimize_matches_cli(cli, fleet_file):
    doc = cli.json("fleet", "optimize", "--fleet", str(fleet_file), "--speed", "100..180:10")
    r = eaplan.fleet_optimize(fleet_file, speed_kmh=(100.0, 180.0, 10.0))
    assert_same_rows(r["routes"], doc["routes"])
    assert_same_rows(r["groups"], doc["groups"])
    assert r["saving_usd_per_km"] == doc["saving_usd_per_km"]


def test_fleet_bad_input_is_value_error(fleet_file, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(fleet_file.read_text() + "\n[fleet2]\nyears = 3\n")
    with pytest.raises(ValueError, match="fleet2"):
        eaplan.fleet_simulate(bad)
    with pytest.raises(ValueError, match="speed"):
        eaplan.fleet_optimize(fleet_file, speed_kmh=(200.0, 100.0, 1.0))


def test_fleet_split_by_group_equals_the_whole(fleet_file):
    from eaplan.dask import run_fleet, split_fleet

    parts = split_fleet(fleet_file)
    assert len(parts) == 2
    assert parts[1]["fleet"]["tail_offset"] == 12
    whole = eaplan.fleet_simulate(fleet_file)
    got = run_fleet(fleet_file)
    for k in ("tails", "flights", "flights_lost", "packs_bought", "replacements", "days"):
        assert got["summary"][k] == whole["summary"][k], k
    for k in (
        "distance_km", "cost_usd", "cost_per_km_usd", "mean_pack_flights", "mean_pack_days",
        "npv_usd", "annualised_cost_usd", "annualised_cost_per_km_usd",
    ):
        assert got["summary"][k] == pytest.approx(whole["summary"][k], rel=1e-12), k
    for table in ("packs", "tails"):
        for col, v in whole[table].items():
            if v.dtype == np.float64:
                np.testing.assert_array_equal(got[table][col], v, err_msg=f"{table}.{col}")
            else:
                assert got[table][col].tolist() == v.tolist(), (table, col)
    for col in ("flights", "flights_lost", "replacements", "orders", "deliveries", "retirements"):
        assert got["per_year"][col].tolist() == whole["per_year"][col].tolist(), col
    for col in ("capex_usd", "opex_usd", "cost_usd", "discounted_cost_usd"):
        np.testing.assert_allclose(got["per_year"][col], whole["per_year"][col], rtol=1e-12)
    for col in ("flights", "distance_km", "net_cost_usd", "cost_per_km_usd"):
        np.testing.assert_allclose(
            got["routes"][col].astype(float), whole["routes"][col].astype(float), rtol=1e-12
        )
    assert got["per_year"]["min_soh_end"].tolist() == whole["per_year"]["min_soh_end"].tolist()


def test_fleet_split_on_a_two_worker_cluster(fleet_file):
    distributed = pytest.importorskip("distributed")
    from eaplan.dask import run_fleet

    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        with distributed.Client(cluster) as client:
            got = run_fleet(fleet_file, client=client)
    assert got["summary"]["flights"] == eaplan.fleet_simulate(fleet_file)["summary"]["flights"]


def test_fleet_service_level_matches_cli(cli, fleet_file, tmp_path):
    path = tmp_path / "service.toml"
    path.write_text(fleet_file.read_text().replace("lead_time_days = 60 ", "lead_time_days = 150 "))
    doc = cli.json(
        "fleet", "optimize", "--fleet", str(path), "--service", "0.995", "--confidence", "0.8",
        "--draws", "6", "--seed", "2",
    )
    r = eaplan.fleet_optimize(path, service=0.995, confidence=0.8, draws=6, seed=2)
    for k in ("spares", "probability", "probability_one_fewer", "evaluations"):
        assert r[k] == doc["spares"][k], k
    with pytest.raises(ValueError, match="service"):
        eaplan.fleet_optimize(path, service=1.5, draws=4)
    with pytest.raises(ValueError, match="not both"):
        eaplan.fleet_optimize(path, service=0.99, spares_for=0.9, draws=4)


def test_fleet_compare_matches_cli(cli, fleet_file, tmp_path):
    b = tmp_path / "b.toml"
    b.write_text(
        fleet_file.read_text()
        .replace("lead_time_days = 60 ", "lead_time_days = 200 ")
        .replace("[cost]\n", "[cost]\nlost_flight_usd = 500.0\n")
    )
    doc = cli.json("fleet", "compare", "--fleet", str(fleet_file), "--fleet", str(b))
    r = eaplan.fleet_compare(fleet_file, b)
    assert_same_rows(r["headline"], doc["headline"])
    assert_same_rows(r["per_year"], doc["per_year"])
    lost = list(doc["headline"][i]["metric"] for i in range(len(doc["headline"])))
    assert "cost_per_km_usd" in lost


def test_fleet_shelf_fade_and_order_cap_match_cli(cli, fleet_file, tmp_path):
    path = tmp_path / "pool.toml"
    path.write_text(
        fleet_file.read_text().replace(
            "lead_time_days = 60 ",
            "lead_time_days = 60\nshelf_fade_per_year = 0.03\nmax_orders_per_year = 3\n#",
        )
    )
    doc = cli.json("fleet", "simulate", "--fleet", str(path))
    r = eaplan.fleet_simulate(path)
    assert r["summary"] == doc["summary"]
    assert_same_rows(r["per_year"], doc["per_year"])
    assert r["per_year"]["installs"].tolist() == r["per_year"]["replacements"].tolist()
    assert r["per_year"]["lost_flights"].tolist() == r["per_year"]["flights_lost"].tolist()
    packs = [
        dict(p, retired_day=float("nan") if p["retired_day"] is None else p["retired_day"])
        for p in doc["packs"]
    ]
    assert_same_rows(r["packs"], packs)
    # a spare that waited on the shelf enters service below SOH 1
    assert (r["packs"]["installed_soh"] < 1.0).any()
    assert r["warnings"] == doc["warnings"]


def test_fleet_optimize_policy_and_spares_match_cli(cli, fleet_file):
    doc = cli.json(
        "fleet", "optimize", "--fleet", str(fleet_file), "--speed", "120..140:20",
        "--batteries", "sqrt", "--policy", "on-retirement,forecast", "--spares", "0..2",
    )
    r = eaplan.fleet_optimize(
        fleet_file, speed_kmh=(120.0, 140.0, 20.0), batteries="sqrt",
        policy="on-retirement,forecast", spares=(0, 2),
    )
    assert_same_rows(r["routes"], doc["routes"])
    assert_same_rows(r["groups"], doc["groups"])
    # JSON has no tuples: the searched range (min, max, step) is a tuple in Python
    assert {**r["spares"], "spares_searched": list(r["spares"]["spares_searched"])} == doc["spares"]
    assert r["best_cost_per_km_usd"] == doc["best_cost_per_km_usd"]
    assert r["warnings"] == doc["warnings"]
    with pytest.raises(ValueError, match="policy"):
        eaplan.fleet_optimize(fleet_file, policy="later")


def test_fleet_service_per_policy_matches_cli(cli, fleet_file, tmp_path):
    path = tmp_path / "service_policy.toml"
    path.write_text(fleet_file.read_text().replace("lead_time_days = 60 ", "lead_time_days = 150 "))
    doc = cli.json(
        "fleet", "optimize", "--fleet", str(path), "--service", "0.995", "--confidence", "0.8",
        "--policy", "on-retirement,forecast", "--draws", "4", "--seed", "2",
    )
    r = eaplan.fleet_optimize(
        path, service=0.995, confidence=0.8, policy="on-retirement,forecast", draws=4, seed=2
    )
    assert r["policy"] == doc["policy"]
    for k in ("spares", "probability", "evaluations"):
        assert r[k] == doc["spares"][k], k
    assert_same_rows(r["policies"], doc["policies"])


def test_fleet_turnaround_matches_cli(cli, tmp_path):
    # issue 20, item 4: the air-taxi fleet with an 8 h day, a charge and ground time on every
    # route, and the city's short route at per_day = "max"
    from pathlib import Path

    text = (Path(__file__).parents[2] / "examples" / "fleet-air-taxi" / "fleet.toml").read_text()
    text = text.replace("seed = 19\n", "seed = 19\noperating_hours_per_day = 8.0\n")
    for r in ("short", "medium", "long"):
        text = text.replace(
            f'name = "{r}"\n',
            f'name = "{r}"\nground_min = 5.0\ncharge = {{ c_rate = 2.0, cv_voltage_v = 4.2 }}\n',
        )
    text = text.replace('{ route = "short", per_day = 6 }', '{ route = "short", per_day = "max" }')
    path = tmp_path / "turnaround.toml"
    path.write_text(text)
    doc = cli.json("fleet", "simulate", "--fleet", str(path))
    with pytest.warns(eaplan.EaplanWarning, match='per_day = "max" flies route "short"'):
        r = eaplan.fleet_simulate(path)
    assert r["summary"] == doc["summary"]
    # cv_min is none (the nominal pack's charge is its CC phase alone): NaN in Python
    rows = [
        {k: (float("nan") if v is None else v) for k, v in row.items()}
        for row in doc["turnaround"]
    ]
    assert_same_rows(r["turnaround"], rows)
    assert r["warnings"] == doc["warnings"]
    # a fleet without a turnaround has no turnaround table
    plain = tmp_path / "plain.toml"
    plain.write_text(
        (Path(__file__).parents[2] / "examples" / "fleet-air-taxi" / "fleet.toml").read_text()
    )
    assert "turnaround" not in eaplan.fleet_simulate(plain)


def test_fleet_charge_rates_match_cli(cli, tmp_path):
    # issue 20, item 4: fleet optimize --charge-rate on a small air-taxi fleet with an 8 h day
    from pathlib import Path

    text = (Path(__file__).parents[2] / "examples" / "fleet-air-taxi" / "fleet.toml").read_text()
    text = text.replace("seed = 19\n", "seed = 19\noperating_hours_per_day = 8.0\n")
    text = text.replace("years = 6", "years = 2").replace("tails = 24", "tails = 4")
    text = text.replace("tails = 16", "tails = 3")
    for r in ("short", "medium", "long"):
        text = text.replace(
            f'name = "{r}"\n',
            f'name = "{r}"\nground_min = 5.0\ncharge = {{ c_rate = 2.0, cv_voltage_v = 4.2 }}\n',
        )
    text = text.replace('{ route = "short", per_day = 6 }', '{ route = "short", per_day = "max" }')
    path = tmp_path / "charge.toml"
    path.write_text(text)
    doc = cli.json("fleet", "optimize", "--fleet", str(path), "--charge-rate", "1..3:1")
    with pytest.warns(eaplan.EaplanWarning, match="ties with"):
        r = eaplan.fleet_optimize(path, charge_rate="1..3:1")
    c = doc["charge_rates"]
    assert_same_rows(r["rows"], c["rows"])
    # JSON has no tuples: a tie's [c_rate, cv_voltage_v] pairs are tuples in Python
    best = [{**b, **({"tied_with": [list(p) for p in b["tied_with"]]} if "tied_with" in b else {})}
            for b in r["best"]]
    assert best == c["best"]
    assert any("tied_with" in b for b in best)
    assert r["objective"] == c["objective"]
    assert r["absent"] == c["absent"]
    assert r["evaluations"] == c["evaluations"]
    assert r["warnings"] == doc["warnings"]
    # the tuple form is the same search
    assert r["best"] == eaplan.fleet_optimize(path, charge_rate=(1.0, 3.0, 1.0))["best"]
    with pytest.raises(ValueError, match="invalid charge_rate: range start 0 C"):
        eaplan.fleet_optimize(path, charge_rate="0..3")
    with pytest.raises(ValueError, match="invalid cv: the fleet has no \\[pack\\]"):
        eaplan.fleet_optimize(path, charge_rate="1..2", cv="4.0..4.2")
    with pytest.raises(ValueError, match="cv applies only with charge_rate"):
        eaplan.fleet_optimize(path, cv="4.0..4.2")


def test_fleet_bases_match_cli(cli):
    # issue 20, item 4: a base's chargers (examples/fleet-chargers) as the CLI's bases rows
    from pathlib import Path

    path = Path(__file__).parents[2] / "examples" / "fleet-chargers" / "fleet.toml"
    doc = cli.json("fleet", "simulate", "--fleet", str(path))
    r = eaplan.fleet_simulate(path)
    assert r["summary"] == doc["summary"]
    assert_same_rows(r["bases"], doc["bases"])
    assert sum(r["bases"]["flights_lost"]) == sum(row["flights_lost"] for row in doc["bases"])
    assert r["warnings"] == doc["warnings"]


def test_fleet_exact_and_default_engines_match_cli(cli):
    # issue 22, item 1: exact=True is the CLI's --exact byte for byte, the default (jumps) the
    # CLI's default, on the README's air-taxi fleet (segment routes flown in the vector lanes)
    from pathlib import Path

    path = Path(__file__).parents[2] / "examples" / "fleet-air-taxi" / "fleet.toml"
    for flags, kw, engine in (((), {}, "jumps"), (("--exact",), {"exact": True}, "exact")):
        doc = cli.json("fleet", "simulate", "--fleet", str(path), *flags)
        assert doc["inputs"]["engine"] == engine
        r = eaplan.fleet_simulate(path, **kw)
        assert r["summary"] == doc["summary"], engine
        assert r["cost_split"] == doc["cost_split"], engine
        assert_same_rows(r["per_year"], doc["per_year"])
        assert_same_rows(r["tails"], doc["tails"])
        packs = [
            dict(p, retired_day=float("nan") if p["retired_day"] is None else p["retired_day"])
            for p in doc["packs"]
        ]
        assert_same_rows(r["packs"], packs)
        assert r["warnings"] == doc["warnings"]
    default = eaplan.fleet_simulate(path)["summary"]
    assert eaplan.fleet_simulate(path, exact=False)["summary"] == default
