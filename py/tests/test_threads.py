"""Calls from several threads at once (the GIL is released inside) give the serial results."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np

import eaplan


def test_concurrent_sweeps_equal_serial():
    speeds = [np.arange(50.0, 151.0, 5.0) + 0.25 * i for i in range(6)]
    serial = [eaplan.sweep(speed_kmh=s) for s in speeds]
    with ThreadPoolExecutor(max_workers=3) as pool:
        threaded = list(pool.map(lambda s: eaplan.sweep(speed_kmh=s), speeds))
    for a, b in zip(serial, threaded):
        assert all(np.array_equal(a[k], b[k]) for k in a)
