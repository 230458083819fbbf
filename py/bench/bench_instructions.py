"""Instructions a call of ``eaplan.sweep()`` and of the pure-Python ``paper_sweep``, by callgrind.

Runs one warm-up call, then ``N`` calls, of one side; callgrind's count of the run with ``N``
calls minus that of the run with none, divided by ``N``, is the cost of a call, free of the
interpreter's start, numpy's import and the machine's load (issue 22, target 4: the paper sweep
through the wheel >= 10x the pure-Python closed form):

    for side in eaplan python; do for n in 300 0; do
      RAYON_NUM_THREADS=1 valgrind --tool=callgrind --callgrind-out-file=cg.$side.$n \\
        python py/bench/bench_instructions.py $side $n 2>&1 | grep Collected
    done; done

(``python`` side: 30 calls are enough, each is ~12x an ``eaplan`` call.)
"""

from __future__ import annotations

import os
import sys
import warnings

import eaplan

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_call  # noqa: E402


def main() -> None:
    side, n = sys.argv[1], int(sys.argv[2])
    warnings.simplefilter("ignore", eaplan.EaplanWarning)
    f = {"eaplan": eaplan.sweep, "python": bench_call.paper_sweep}[side]
    f()
    for _ in range(n):
        f()


if __name__ == "__main__":
    main()
