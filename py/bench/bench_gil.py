"""Demonstrates that eaplan releases the GIL while the Rust core works.

A background Python thread counts as fast as it can. The script measures its rate alone, while
the main thread makes eaplan calls (the paper's 303-lifetime sweep, again and again), and while
the main thread runs a pure-Python loop instead. If eaplan held the GIL, the counter would stall
during the calls; since it releases it, the counter keeps (nearly) its solo rate, whereas the
pure-Python loop, which holds the GIL, takes about half of it.

eaplan's rayon pool is limited to one thread here (``RAYON_NUM_THREADS=1``, set before eaplan
first runs it), so that one core stays free for the counter on a 2-core machine. Note that with
the default pool every call already uses all cores, so more Python threads calling eaplan add no
throughput: concurrent calls share the one rayon pool. Not a test: nothing is asserted.

    python py/bench/bench_gil.py [--seconds S]
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("RAYON_NUM_THREADS", "1")

import threading  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

import eaplan  # noqa: E402

SPEEDS = np.arange(50.0, 151.0)


def counter_rate(main_work, seconds: float) -> tuple[float, int]:
    """Counts per second of a background thread while ``main_work`` runs for ``seconds``."""
    stop = threading.Event()
    count = [0]

    def count_up() -> None:
        n = 0
        while not stop.is_set():
            n += 1
        count[0] = n

    t = threading.Thread(target=count_up)
    start = time.perf_counter()
    t.start()
    calls = 0
    while time.perf_counter() - start < seconds:
        main_work()
        calls += 1
    stop.set()
    t.join()
    return count[0] / (time.perf_counter() - start), calls


def python_loop() -> None:
    x = 0
    for i in range(200_000):
        x += i


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=float, default=3.0, help="per measurement, in 3 rounds")
    args = ap.parse_args()
    eaplan.sweep(speed_kmh=SPEEDS)  # warm up the pool
    # Interleaved rounds, medians: the rates of a shared machine drift.
    rounds = [
        (
            counter_rate(lambda: time.sleep(0.01), args.seconds / 3)[0],
            counter_rate(lambda: eaplan.sweep(speed_kmh=SPEEDS), args.seconds / 3),
            counter_rate(python_loop, args.seconds / 3)[0],
        )
        for _ in range(3)
    ]
    alone = float(np.median([r[0] for r in rounds]))
    during_rust = float(np.median([r[1][0] for r in rounds]))
    calls = sum(r[1][1] for r in rounds)
    during_py = float(np.median([r[2] for r in rounds]))
    print(f"background Python counter, {os.cpu_count()} cores, rayon threads: "
          f"{os.environ['RAYON_NUM_THREADS']}")
    print(f"alone (main thread sleeping)         : {alone / 1e6:6.2f} M counts/s")
    print(f"while main thread calls eaplan.sweep : {during_rust / 1e6:6.2f} M counts/s "
          f"({during_rust / alone:.0%}; {calls} sweeps of 303 lifetimes)")
    print(f"while main thread runs a Python loop : {during_py / 1e6:6.2f} M counts/s "
          f"({during_py / alone:.0%})")


if __name__ == "__main__":
    main()
