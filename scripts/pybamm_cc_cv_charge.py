#!/usr/bin/env python3
"""CC-CV charges of the LG M50 (PyBaMM DFN, parameter set Chen2020) for the charge-time check
of issue 20: tests/data/pybamm-chen2020/cc_cv_charge.csv.

Each charge starts from a cell at rest at an open-circuit voltage of 2.5 V (the parameter set's
lower cut-off: PyBaMM's ``initial_soc="2.5 V"``), at 298.15 K (isothermal, ambient and initial
temperature 298.15 K), charges at a constant current of 0.5, 1, 2 and 3C (1C = the set's
nominal 5 A·h over one hour) to 4.2 V, then holds 4.2 V until the current falls to C/30.
The solution is computed at 1 s by IDAKLU with rtol = atol = 1e-8 and written every 10 s from
the start of the charge, plus the exact end of each step (the end of the constant current, the
end of the charge). At the solver's default tolerances (1e-6) the 2C hold ended falsely at
2211 s, its current jumping from 2.6 A to the C/30 cut-off in one step; at 1e-7 and 1e-8 it ends
at 5575 s, the two within 0.01 s. The script refuses a hold whose current does not fall
smoothly to C/30.

Run it in a virtual environment outside the repository:

    python3 -m venv /work/venvs/pybamm && /work/venvs/pybamm/bin/pip install pybamm
    /work/venvs/pybamm/bin/python scripts/pybamm_cc_cv_charge.py

It prints the charge times. Nothing here is imported by eaplan.
"""

import math
import pathlib
import platform
import sys

import numpy as np
import pybamm

RATES = [0.5, 1.0, 2.0, 3.0]
T_K = 298.15
CV_V = 4.2
START = "2.5 V"
SAMPLE_S = 10.0
TOL = 1e-8
OUT = pathlib.Path(__file__).resolve().parent.parent / "tests/data/pybamm-chen2020/cc_cv_charge.csv"


def charge(rate):
    """The rows of one CC-CV charge at `rate` C: (time_s, current_A, charged_mAh, voltage_V, step)."""
    params = pybamm.ParameterValues("Chen2020")
    params["Ambient temperature [K]"] = T_K
    params["Initial temperature [K]"] = T_K
    experiment = pybamm.Experiment(
        [(f"Charge at {rate:g}C until {CV_V} V", f"Hold at {CV_V} V until C/30")],
        period="1 second",
    )
    solver = pybamm.IDAKLUSolver(rtol=TOL, atol=TOL)
    sim = pybamm.Simulation(
        pybamm.lithium_ion.DFN(), parameter_values=params, experiment=experiment, solver=solver
    )
    sol = sim.solve(initial_soc=START)
    steps = sol.cycles[0].steps
    if len(steps) != 2:
        sys.exit(f"{rate}C: expected a CC and a CV step, got {len(steps)}")
    # The hold's current falls smoothly to C/30: no step of 1 s drops it by more than 1 %.
    hold = -steps[1]["Current [A]"].entries
    c30 = params["Nominal cell capacity [A.h]"] / 30.0
    if not (abs(hold[-1] / c30 - 1.0) < 1e-3 and np.all(np.diff(hold) < 0.01 * hold[:-1])):
        sys.exit(f"{rate}C: the CV hold does not fall smoothly to C/30 (ends at {hold[-1]:.4f} A)")
    t0 = steps[0]["Time [s]"].entries[0]
    rows = []
    for name, step in zip(["cc", "cv"], steps):
        t = step["Time [s]"].entries - t0
        # Every 10 s of the whole charge that falls in this step, and the step's exact end.
        grid = np.arange(math.ceil(t[0] / SAMPLE_S) * SAMPLE_S, t[-1], SAMPLE_S)
        if name == "cv":
            grid = grid[grid > t[0]]
        times = np.append(grid, t[-1])
        current = np.interp(times, t, -step["Current [A]"].entries)
        voltage = np.interp(times, t, step["Voltage [V]"].entries)
        charged = np.interp(times, t, -1000.0 * step["Discharge capacity [A.h]"].entries)
        rows += [(ti, i, q, v, name) for ti, i, q, v in zip(times, current, charged, voltage)]
    start_q = rows[0][2]
    return [(t, i, q - start_q, v, s) for t, i, q, v, s in rows]


def main():
    header = (
        f"# PyBaMM {pybamm.__version__} DFN, parameter set Chen2020 (LG M50), {T_K} K, {SAMPLE_S:g} s "
        f"sampling; CC-CV charges at {', '.join(f'{r:g}' for r in RATES)}C (1C = 5 A) to {CV_V} V, "
        f"CV until C/30, each from rest at an open-circuit voltage of 2.5 V; current_A > 0 charges "
        f"the cell (PyBaMM's sign is the opposite), charged_mAh from the start of the charge; rows "
        f"every 10 s plus the exact end of each step; IDAKLU rtol = atol = {TOL:g}; Python "
        f"{platform.python_version()}; scripts/pybamm_cc_cv_charge.py\n"
    )
    lines = [header, "set_c_rate,time_s,current_A,charged_mAh,voltage_V,step\n"]
    for rate in RATES:
        rows = charge(rate)
        cc_end = max(t for t, *_, s in rows if s == "cc")
        print(f"{rate:g}C: CC {cc_end:.1f} s, charge {rows[-1][0]:.1f} s, {rows[-1][2]:.1f} mAh")
        lines += [f"{rate:.2f},{t:.1f},{i:.6f},{q:.4f},{v:.6f},{s}\n" for t, i, q, v, s in rows]
    OUT.write_text("".join(lines))
    print(f"{OUT}: {len(lines) - 2} rows")


if __name__ == "__main__":
    main()
