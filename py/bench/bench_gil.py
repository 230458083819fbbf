"""Demonstrates that eaplan releases the GIL: Python threads run eaplan calls in parallel.

Each call is made single-threaded inside (``RAYON_NUM_THREADS=1``, set before eaplan first runs
its pool), so any speed-up of two Python threads over one comes from the calls running at the
same time, which they could not if the GIL were held. Not a test: timings on a shared machine
vary, so nothing is asserted.

    python py/bench/bench_gil.py [--calls N]
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("RAYON_NUM_THREADS", "1")

import time  # noqa: E402
from concurrent.futures import ThreadPoolExecutor  # noqa: E402

import numpy as np  # noqa: E402

import eaplan  # noqa: E402

SPEEDS = np.arange(50.0, 151.0)


def one() -> int:
    return int(eaplan.sweep(speed_kmh=SPEEDS)["cycles"].sum())


def run(threads: int, calls: int) -> float:
    t = time.perf_counter()
    with ThreadPoolExecutor(max_workers=threads) as pool:
        results = list(pool.map(lambda _: one(), range(calls)))
    assert len(set(results)) == 1
    return time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--calls", type=int, default=40)
    args = ap.parse_args()
    one()  # warm up
    t1 = min(run(1, args.calls) for _ in range(3))
    t2 = min(run(2, args.calls) for _ in range(3))
    print(f"{args.calls} paper sweeps (303 lifetimes each, 1 rayon thread per call), "
          f"{os.cpu_count()} cores")
    print(f"1 Python thread : {t1 * 1e3:8.1f} ms")
    print(f"2 Python threads: {t2 * 1e3:8.1f} ms  ({t1 / t2:.2f}x)")


if __name__ == "__main__":
    main()
