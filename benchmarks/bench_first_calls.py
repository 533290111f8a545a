"""First-call times in fresh processes: ``import rlci.stats`` and ``fixed_b_interval``.

Each measurement runs in its own subprocess (nothing cached, no kernels compiled in this
process), a few times; the machine's load average is printed beside it, since a shared
machine's load moves these numbers more than anything in rlci does.

Run: ``PYTHONPATH=src python3 benchmarks/bench_first_calls.py [--repeats 3]``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys

_IMPORT = """
import time
start = time.perf_counter()
import rlci.stats
print(time.perf_counter() - start)
"""

_FIRST_CALL = """
import time
import numpy as np
import rlci.stats
x = np.random.default_rng(0).standard_normal((3, {n}))
start = time.perf_counter()
rlci.stats.fixed_b_interval(x{kwargs})
print(time.perf_counter() - start)
"""

CASES = {
    "import rlci.stats": _IMPORT,
    "fixed_b_interval, n=100 (stored values)": _FIRST_CALL.format(n=100, kwargs=""),
    "fixed_b_interval, n=400 (stored values)": _FIRST_CALL.format(n=400, kwargs=""),
    "fixed_b_interval, n=100, alpha=0.1 (solved)": _FIRST_CALL.format(n=100, kwargs=", alpha=0.1"),
    "fixed_b_interval, n=100, b=0.5 (solved)": _FIRST_CALL.format(n=100, kwargs=", b=0.5"),
}


def _seconds(code: str) -> float:
    """Wall seconds the snippet prints, run in a fresh interpreter."""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    repeats = parser.parse_args().repeats
    print(f"{'case':46s} {'best s':>8s} {'median s':>9s}  load (1, 5, 15 min)")
    for name, code in CASES.items():
        times = sorted(_seconds(code) for _ in range(repeats))
        load = ", ".join(f"{v:.2f}" for v in os.getloadavg())
        print(f"{name:46s} {times[0]:8.3f} {times[len(times) // 2]:9.3f}  {load}")


if __name__ == "__main__":
    main()
