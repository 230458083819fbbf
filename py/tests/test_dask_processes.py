"""eaplan.dask on a real cluster: a ``dask scheduler`` and two ``dask worker`` processes started
from the command line (loopback only, bounded in time, torn down by the test), not a
``LocalCluster`` inside the test process. The Monte Carlo of a 500-tail segment-route fleet and
a fleet split by group must equal the serial runs exactly.

This is how a user's own cluster is reached (README, "Beyond one machine"): the scheduler writes
its address to a scheduler file, the workers and the client read it.
"""

from __future__ import annotations

import copy
import json
import shutil
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import pytest

import eaplan
import eaplan.dask as ed

distributed = pytest.importorskip("distributed")

FLEET = Path(__file__).resolve().parents[2] / "examples" / "fleet-air-taxi" / "fleet.toml"
# Seconds any step may take before the test gives up (and tears the cluster down).
START_S = 90.0


def _dask_command() -> list[str]:
    """The ``dask`` command of this interpreter's environment (where eaplan is installed)."""
    beside = Path(sys.executable).parent / "dask"
    if beside.exists():
        return [str(beside)]
    found = shutil.which("dask")
    if found is None:
        pytest.skip("no `dask` command beside this Python or on the PATH (pip install distributed)")
    return [found]


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("dask-cluster")
    scheduler_file = tmp / "scheduler.json"
    dask = _dask_command()
    procs: list[subprocess.Popen] = []
    logs = []

    def start(name: str, args: list[str]) -> None:
        log = open(tmp / f"{name}.log", "wb")
        logs.append(log)
        procs.append(
            subprocess.Popen(dask + args, stdout=log, stderr=subprocess.STDOUT, cwd=tmp)
        )

    try:
        start("scheduler", [
            "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
            "--scheduler-file", str(scheduler_file),
        ])
        deadline = time.monotonic() + START_S
        while not scheduler_file.exists():
            if procs[0].poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(
                    "the dask scheduler did not start: "
                    + (tmp / "scheduler.log").read_text(errors="replace")[-2000:]
                )
            time.sleep(0.2)
        address = json.loads(scheduler_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:"), address
        for k in range(2):
            start(f"worker{k}", [
                "worker", "--scheduler-file", str(scheduler_file), "--host", "127.0.0.1",
                "--nthreads", "1", "--no-dashboard", "--no-nanny", "--memory-limit", "2GiB",
                "--death-timeout", "60", "--name", f"w{k}",
            ])
        with distributed.Client(scheduler_file=str(scheduler_file), timeout=START_S) as c:
            c.wait_for_workers(2, timeout=START_S)
            yield c
    finally:
        for p in procs[::-1]:
            p.terminate()
        for p in procs[::-1]:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=20)
        for log in logs:
            log.close()


def _fleet(city: int, regional: int, regional_battery: str = "nmc-158") -> dict:
    with open(FLEET, "rb") as f:
        fleet = tomllib.load(f)
    fleet = copy.deepcopy(fleet)
    groups = {g["name"]: g for g in fleet["group"]}
    groups["city"]["tails"] = city
    groups["regional"]["tails"] = regional
    groups["regional"]["battery"] = regional_battery
    return fleet


def test_fleet_draws_of_a_500_tail_segment_fleet_on_separate_processes_equal_serial(client):
    fleet = _fleet(300, 200)
    assert sum(g["tails"] for g in fleet["group"]) == 500
    # hover + cruise + hover on every route
    assert all(len(r["mission"]["segment"]) == 3 for r in fleet["route"])
    serial = eaplan.fleet_simulate(fleet, draws=6, seed=11)
    on_cluster = ed.run_montecarlo(
        "fleet", 6, seed=11, config=fleet, client=client, chunk_size=2
    )
    assert on_cluster == serial
    assert len(client.scheduler_info()["workers"]) == 2
    assert json.dumps(on_cluster, sort_keys=True, default=str) == json.dumps(
        serial, sort_keys=True, default=str
    )


def test_fleet_split_by_group_on_separate_processes_equals_the_serial_split(client):
    # Two pack types, so the split has two parts that run on different workers.
    fleet = _fleet(60, 40, regional_battery="lfp-158")
    assert len(ed.split_fleet(fleet)) == 2
    serial = ed.run_fleet(fleet)
    on_cluster = ed.run_fleet(fleet, client=client)
    assert on_cluster["summary"] == serial["summary"]
    for table in ("packs", "tails", "per_year"):
        assert set(on_cluster[table]) == set(serial[table]), table
        for col, v in serial[table].items():
            got = on_cluster[table][col]
            assert got.dtype == v.dtype, (table, col)
            if v.dtype.kind == "O":
                assert got.tolist() == v.tolist(), (table, col)
            else:  # the same bits, NaN included
                assert got.tobytes() == v.tobytes(), (table, col)
    whole = eaplan.fleet_simulate(fleet)
    assert on_cluster["summary"]["flights"] == whole["summary"]["flights"]
    assert on_cluster["summary"]["packs_bought"] == whole["summary"]["packs_bought"]
