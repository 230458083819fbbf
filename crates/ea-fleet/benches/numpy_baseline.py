"""Vectorised numpy baseline of the fleet rules, for the ratio in the README.

The benchmark fleet of benches/fleet.rs (10,000 tails x 10 years x 6 flights a day, two groups,
sqrt and sqrt-exp laws, calendar fade, log-normal pack variation), flown day by day and flight
slot by flight slot with every tail of a group in one numpy array. Rules 1-4 of the ea-fleet
crate docs; replacement is instant (no spares pool: the pool is sequential by nature and would
only make numpy slower). Prints the time and ns per flight-step.

    python crates/ea-fleet/benches/numpy_baseline.py
"""

import math
import time

import numpy as np

# E-Fan (Paek, Kim & Raj Table 1-2), nominal voltage, fixed leg (ea_model::mission::FixedLeg).
W, S, RHO, ETA, CD0, K = 600 * 9.80665, 10.0, 1.1, 0.68, 0.025, 0.039
U, Q0, I1C, EOL, DOD_MAX = 250.0, 80 * 3600.0, 80.0, 0.8, 0.5
CAL, SPREAD, YEARS, TAILS = 0.001, 0.1, 10, 5000


def leg(leg_km, kmh):
    v = kmh / 3.6
    qd = 0.5 * RHO * v * v * S
    drag = qd * CD0 + K * W * W / qd
    current = drag * v / (ETA * U)
    charge = current * leg_km * 1000.0 / v
    return charge, current / I1C / DOD_MAX  # charge (C), stress per unit DOD


def fly_group(slots, half_alpha, a4_over_beta, inv_beta, rng):
    q = np.full(TAILS, Q0)
    n = np.zeros(TAILS)
    dp = np.zeros(TAILS)
    f = np.exp(SPREAD * rng.standard_normal(TAILS))
    replaced = 0
    for _day in range(365 * YEARS):
        for charge, spd in slots:
            dod = charge / q
            out = (q < EOL * Q0) | (dod > DOD_MAX)
            k = int(out.sum())
            if k:
                replaced += k
                q[out] = Q0
                n[out] = 0.0
                dp[out] = 0.0
                f[out] = np.exp(SPREAD * rng.standard_normal(k))
                dod = charge / q
            n += 1.0
            dec = half_alpha / np.sqrt(n)
            if a4_over_beta:
                dec += a4_over_beta * np.exp(n * inv_beta)
            q -= Q0 * f * dec * (spd * dod)
        dp += 1.0
        q -= Q0 * CAL * (np.sqrt(dp) - np.sqrt(dp - 1.0))
    return replaced


def main():
    rng = np.random.default_rng(1)
    hop, city = leg(30.0, 120.0), leg(50.0, 130.0)
    t0 = time.perf_counter()
    r = fly_group([hop] * 4 + [city] * 2, 0.5 * 2.41e-3, 0.0, 0.0, rng)
    r += fly_group([city] * 6, 0.5 * 2.0e-3, 3.1e-5 / 1000.0, 1.0 / 1000.0, rng)
    dt = time.perf_counter() - t0
    steps = 2 * TAILS * 365 * YEARS * 6
    print(f"numpy: {dt:.2f} s, {steps} flight-steps, {1e9 * dt / steps:.2f} ns per flight-step, "
          f"{r} replacements")


if __name__ == "__main__":
    main()
