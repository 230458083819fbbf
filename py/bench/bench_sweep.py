"""Call overhead of ``eaplan.sweep`` on the paper's 303-lifetime sweep, against a numpy version.

The sweep: 50..150 km/h step 1 x the three fade scenarios, each flown to end of life (about
2.2 million cycle steps in all). Compare with the Rust criterion bench of the same sweep
(``cargo bench --bench lifetime``: "paper sweep"). The numpy implementation below is written
here, vectorised over the 303 lifetimes (one array operation per cycle for all of them), and
checked against eaplan's results before it is timed.

    python py/bench/bench_sweep.py [--repeat N]

``RAYON_NUM_THREADS=1`` makes eaplan single-threaded (compare with the criterion "one thread"
figure).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

import eaplan

G = 9.80665
SPEEDS = np.arange(50.0, 151.0)


def numpy_sweep(cfg: dict, speeds_kmh: np.ndarray) -> dict[str, np.ndarray]:
    """The paper's full-discharge lifetimes, all scenarios x speeds at once, in numpy."""
    a, b = cfg["aircraft"], cfg["battery"]
    w = a["mass_kg"] * G
    rs = a["air_density_kg_m3"] * a["wing_area_m2"]
    q0 = b["capacity_ah"] * 3600.0
    one_c = b.get("one_c_current_a", b["capacity_ah"])
    fades = cfg["fade"]
    v = np.tile(speeds_kmh / 3.6, len(fades))
    drag = 0.5 * a["cd0"] * rs * v * v + 2.0 * a["k"] * w * w / (rs * v * v)
    current = drag * v / a["efficiency"] / b["voltage_v"]
    stress = current / one_c
    m = len(speeds_kmh)
    lin = np.repeat([f["law"] == "linear" for f in fades], m)
    alpha = np.repeat([f["alpha"] for f in fades], m)
    a4 = np.repeat([f.get("alpha_exp", 0.0) for f in fades], m)
    beta = np.repeat([f.get("beta", np.inf) for f in fades], m)
    half = np.where(lin, 0.0, 0.5 * alpha)
    lin_alpha = np.where(lin, alpha, 0.0)
    q = np.full(v.shape, q0)
    cycles = np.zeros(v.shape, dtype=np.int64)
    total_t = np.zeros(v.shape)
    inv_i = 1.0 / current
    eol = b["eol_soh"] * q0
    n = 0
    alive = q >= eol
    while alive.any():
        n += 1
        t = np.where(alive, q * inv_i, 0.0)
        total_t += t
        cycles += alive
        dec = lin_alpha + half / np.sqrt(n) + a4 / beta * np.exp(n / beta)
        q = np.where(alive, q - q0 * stress * dec, q)
        alive = q >= eol
    return {
        "speed_kmh": np.tile(speeds_kmh, len(fades)),
        "cycles": cycles,
        "total_endurance_h": total_t / 3600.0,
        "total_range_km": total_t * v / 1000.0,
    }


def timings(fn, repeat: int) -> tuple[float, float]:
    """(best, median) wall time of ``repeat`` calls, s."""
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times), float(np.median(times))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=30)
    args = ap.parse_args()
    cfg = eaplan.default_config()

    rust = eaplan.sweep(speed_kmh=SPEEDS)
    ref = numpy_sweep(cfg, SPEEDS)
    assert np.array_equal(rust["cycles"], ref["cycles"]), "numpy version disagrees on cycles"
    assert np.allclose(rust["total_range_km"], ref["total_range_km"], rtol=1e-9, atol=0)
    steps = int(rust["cycles"].sum())

    py_best, py_med = timings(lambda: eaplan.sweep(speed_kmh=SPEEDS), args.repeat)
    np_best, np_med = timings(lambda: numpy_sweep(cfg, SPEEDS), max(3, args.repeat // 10))
    # The same call with one cycle per lifetime: what converting arguments and 303 result rows
    # (and dispatching them on the pool) costs, nearly without physics.
    ov_best, ov_med = timings(lambda: eaplan.sweep(speed_kmh=SPEEDS, max_cycles=1), args.repeat)
    threads = os.environ.get("RAYON_NUM_THREADS", f"all ({os.cpu_count()} cores)")
    print(f"paper sweep: 303 lifetimes, {steps} cycle steps; rayon threads: {threads}")
    print("                                           best      median")
    print(f"eaplan.sweep (Python call, GIL released) : {py_best * 1e3:7.2f} ms {py_med * 1e3:7.2f} ms")
    print(f"same call, max_cycles=1 (overhead)        : {ov_best * 1e3:7.2f} ms {ov_med * 1e3:7.2f} ms")
    print(f"numpy, vectorised over the 303 lifetimes  : {np_best * 1e3:7.2f} ms {np_med * 1e3:7.2f} ms")
    print(f"eaplan is {np_med / py_med:.0f}x faster than numpy (medians)")


if __name__ == "__main__":
    main()
