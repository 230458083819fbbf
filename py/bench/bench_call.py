"""The Python call's cost against the Rust study it asks, and against pure Python (issue 22).

Times ``eaplan.sweep()`` (the paper's sweep: 303 closed-form lifetimes, rows as numpy columns)
and ``eaplan.sweep(speed_kmh=100)`` (3 lifetimes: almost all call overhead) from Python, best
and median of ``--repeat`` calls, and the same 303 lifetimes written in pure Python with the
``math`` module (``paper_sweep`` below: the drag polar, the current, the C-rate stress and the
closed-form life of each law, as a user would write it from the paper and
``ea_model::closed_form``), checked to give the same flights as ``eaplan.sweep()``, in the same
process: their ratio is the wheel's speed-up (issue 22's target: >= 10x).

The Rust baseline of the call's overhead is the criterion bench of the same study
(``cargo bench --bench lifetime -- "Study"``: request resolved, question checked, the sweep, the
rows as a typed table, the answer's inputs), to be run right after this on the same machine
(target: the whole call within 2x of it).

    python py/bench/bench_call.py [--repeat N]
"""

from __future__ import annotations

import argparse
import math
import os
import time
import warnings

import eaplan

# ---------------------------------------------------------------------------------------------
# The paper's sweep in pure Python: the E-Fan (Paek, Kim & Raj), 80 Ah at 250 V, end of life at
# 80 % SOH, 50..150 km/h, the three fade laws of the built-in defaults.

G0 = 9.80665
ZETA_HALF = -1.4603545088095868  # zeta(1/2)
ZETA_MINUS_HALF = -0.20788622497735457  # zeta(-1/2)
LAWS = [  # name, alpha, alpha_exp, beta
    ("linear", 2.86e-5, 0.0, 1.0),
    ("sqrt", 2.41e-3, 0.0, 1.0),
    ("sqrt-exp", 2.0e-3, 3.1e-5, 1000.0),
]


def half_harmonic(m: int) -> float:
    """H(m) = sum of k^-1/2 for k <= m (directly below 64 terms, else Euler-Maclaurin)."""
    if m < 64:
        return sum(1.0 / math.sqrt(k) for k in range(1, m + 1))
    r = math.sqrt(m)
    t2 = 1.0 / m
    return 2.0 * r + ZETA_HALF + (0.5 + t2 * (-1.0 / 24.0 + t2 * t2 / 384.0)) / r


def sqrt_sum(m: int) -> float:
    """G(m) = sum of sqrt(k) for k <= m."""
    if m < 64:
        return sum(math.sqrt(k) for k in range(1, m + 1))
    r = math.sqrt(m)
    return (2.0 / 3.0) * m * r + 0.5 * r + ZETA_MINUS_HALF + (1.0 / 24.0 - 1 / (1920.0 * m * m)) / r


def life(
    law: str, s: float, a: float, a_exp: float, beta: float, budget: float
) -> tuple[int, float]:
    """Cycles N to end of life at C-rate stress s, and the sum of Q(n)/Q0 over them.

    Capacity Q(n) = Q0 (1 - s S(n-1)) with the cumulative unit fade S(m) (Eq. 16-18); N is
    the first m with s S(m) > budget. Sums: sum_{n<=N} Q(n)/Q0 = N - s C(N-1),
    C(M) = sum_{n<=M} S(n).
    """
    if law == "linear":  # S(m) = a m
        n = math.floor(budget / (s * a)) + 1
        return n, n - s * a * (n - 1) * n / 2.0
    c = a_exp / beta  # sqrt, sqrt-exp: S(m) = (a/2) H(m) + c r (r^m - 1)/(r - 1), r = e^(1/beta)
    r = math.exp(1.0 / beta)

    def cum(m: int) -> float:  # S(m)
        e = c * r * (r**m - 1.0) / (r - 1.0) if c else 0.0
        return 0.5 * a * half_harmonic(m) + e

    # The continuous root of s S(x) = budget: sqrt(x) + 1/(4 sqrt(x)) = y for the sqrt part
    # alone, Newton's method with the exponential term.
    y = budget / (s * a) - ZETA_HALF / 2.0
    x = (0.5 * (y + math.sqrt(y * y - 1.0))) ** 2
    if c:
        x = min(x, beta * math.log1p(budget / (s * c * r / (r - 1.0))))
        for _ in range(50):
            rx = math.sqrt(x)
            ex = math.exp(x / beta)
            g = s * (a * (rx + ZETA_HALF / 2 + 0.25 / rx) + c * r * (ex - 1) / (r - 1)) - budget
            dg = s * (a * (0.5 / rx - 0.125 / (x * rx)) + c * r * ex / (beta * (r - 1.0)))
            step = g / dg
            x -= step
            if abs(step) < 0.5:
                break
    n = max(1, math.ceil(x))
    while s * cum(n) <= budget:  # the exact integer
        n += 1
    while n > 1 and s * cum(n - 1) > budget:
        n -= 1
    m = n - 1
    cc = 0.5 * a * ((m + 1) * half_harmonic(m) - sqrt_sum(m))
    if c:
        cc += c * r / (r - 1.0) * (r * (r**m - 1.0) / (r - 1.0) - m)
    return n, n - s * cc


def paper_sweep() -> list[tuple[str, float, int, float, float]]:
    """(scenario, speed_kmh, cycles, total_endurance_h, total_range_km) of the 303 lifetimes."""
    mass, wing, rho, eta, cd0, k = 600.0, 10.0, 1.1, 0.68, 0.025, 0.039
    cap_ah, volts, eol = 80.0, 250.0, 0.8
    w = mass * G0
    q0 = cap_ah * 3600.0
    budget = 1.0 - eol * q0 / q0
    rows = []
    for name, a, a_exp, beta in LAWS:
        for kmh in range(50, 151):
            v = kmh / 3.6
            drag = 0.5 * cd0 * rho * wing * v * v + 2.0 * k * w * w / (rho * wing * v * v)
            current = drag * v / (eta * volts)  # P = D v = eta U I
            n, soh_sum = life(name, current / cap_ah, a, a_exp, beta, budget)
            endurance_h = q0 * soh_sum / current / 3600.0
            rows.append((name, float(kmh), n, endurance_h, endurance_h * kmh))
    return rows


# ---------------------------------------------------------------------------------------------


def timed(f, repeat: int) -> tuple[float, float]:
    f()
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    ts.sort()
    return ts[0], ts[len(ts) // 2]


def check_same_lives() -> int:
    """The pure-Python sweep's flights against eaplan.sweep()'s: the largest difference."""
    got = paper_sweep()
    want = eaplan.sweep()
    assert len(got) == len(want["cycles"]) == 303
    worst = 0
    for (name, kmh, n, e_h, r_km), sc, v, c, e2, r2 in zip(
        got,
        want["scenario"],
        want["speed_kmh"],
        want["cycles"],
        want["total_endurance_h"],
        want["total_range_km"],
    ):
        assert (name, kmh) == (sc, float(v)), (name, kmh, sc, v)
        worst = max(worst, abs(n - int(c)))
        assert math.isclose(e_h, e2, rel_tol=1e-9) and math.isclose(r_km, r2, rel_tol=1e-9)
    assert worst <= 1, f"pure Python differs from eaplan by {worst} flights"
    return worst


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=300)
    n = ap.parse_args().repeat
    warnings.simplefilter("ignore", eaplan.EaplanWarning)
    threads = os.environ.get("RAYON_NUM_THREADS", "default pool")
    worst = check_same_lives()
    print(f"pure Python and eaplan.sweep(): the same 303 lives (flights differ by at most {worst})")
    res = {}
    for name, f in [
        ("sweep() - 303 lifetimes", lambda: eaplan.sweep()),
        ("sweep(speed_kmh=100) - 3 lifetimes", lambda: eaplan.sweep(speed_kmh=100)),
        ("pure-Python closed form - 303 lifetimes", paper_sweep),
    ]:
        best, med = timed(f, n if "Python" not in name else max(n // 3, 5))
        res[name] = (best, med)
        print(f"{name} [{threads}]: best {best * 1e6:.1f} us, median {med * 1e6:.1f} us")
    (pb, pm) = res["pure-Python closed form - 303 lifetimes"]
    (eb, em) = res["sweep() - 303 lifetimes"]
    print(f"eaplan.sweep() vs pure Python, same process: {pb / eb:.1f}x best, {pm / em:.1f}x med")
    print(f"load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
