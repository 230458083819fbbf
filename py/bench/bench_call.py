"""The Python call's cost against the Rust study it asks (issue 22 item 4).

Times ``eaplan.sweep()`` (the paper's sweep: 303 closed-form lifetimes, rows as numpy columns)
and ``eaplan.sweep(speed_kmh=100)`` (3 lifetimes: almost all call overhead) from Python, best
and median of ``--repeat`` calls. The baseline is the Rust criterion bench of the same study
(``cargo bench --bench lifetime -- "Study"``: request resolved, question checked, the sweep, the
rows as a typed table, the answer's inputs), to be run right after this on the same machine;
the ratio of the two is the call's overhead (target: within 2x).

    python py/bench/bench_call.py [--repeat N]
"""

from __future__ import annotations

import argparse
import os
import time
import warnings

import eaplan


def timed(f, repeat: int) -> tuple[float, float]:
    f()
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    ts.sort()
    return ts[0], ts[len(ts) // 2]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=300)
    n = ap.parse_args().repeat
    warnings.simplefilter("ignore", eaplan.EaplanWarning)
    threads = os.environ.get("RAYON_NUM_THREADS", "default pool")
    for name, f in [
        ("sweep() - 303 lifetimes", lambda: eaplan.sweep()),
        ("sweep(speed_kmh=100) - 3 lifetimes", lambda: eaplan.sweep(speed_kmh=100)),
    ]:
        best, med = timed(f, n)
        print(f"{name} [{threads}]: best {best * 1e6:.1f} us, median {med * 1e6:.1f} us")
    print(f"load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
