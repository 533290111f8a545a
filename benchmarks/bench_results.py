"""Time load_results on a full reproduce's store, beside rlci 0.2.0 on the same store.

Copies a results folder (default: the store of a full 30-run ``rlci reproduce``; give
its ``results.sqlite`` or folder) to a temporary folder twice: one copy is opened once
with this rlci (which migrates it to the current schema, timed on its own), then
``load_results`` is timed on it; 0.2.0's ``load_results`` is timed on the other copy in
a subprocess with ``PYTHONPATH=<0.2.0>/src`` (skipped when that checkout is absent).
Prints the rows, seconds (two loads of this rlci: the first may read the file from disk)
and memory of the frame, and the load average (a script, not a timed test).

    python benchmarks/bench_results.py /path/to/full/results.sqlite --baseline ../rlci-0.2.0
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

_TIMED = """
import sys, time
import pandas
from rlci.experiments.results import load_results
clock = time.perf_counter()
frame = load_results(sys.argv[1])
seconds = time.perf_counter() - clock
print(len(frame), seconds, frame.memory_usage(deep=True).sum() / 2**20)
"""
"""Run in a subprocess for each rlci (pandas imported before the clock starts): rows,
seconds, MB of the frame (``memory_usage(deep=True)``)."""


def _copy(store: Path, into: Path) -> Path:
    """A copy of the store (and its -wal, if any) in a folder of its own."""
    into.mkdir()
    for suffix in ("", "-wal"):
        source = store.with_name(store.name + suffix)
        if source.exists():
            shutil.copy(source, into / ("results.sqlite" + suffix))
    return into


def _timed(folder: Path, src: Path) -> str:
    """``rows seconds MB`` of load_results with rlci from ``src``."""
    env = {**os.environ, "PYTHONPATH": str(src), "PYTHONWARNINGS": "ignore"}
    done = subprocess.run(
        [sys.executable, "-c", _TIMED, str(folder)],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return done.stdout.strip()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("store", type=Path, help="a results.sqlite or the folder holding one")
    parser.add_argument(
        "--baseline", type=Path, default=None, help="an rlci 0.2.0 checkout to time as well"
    )
    args = parser.parse_args()
    store = args.store / "results.sqlite" if args.store.is_dir() else args.store
    here = Path(__file__).resolve().parents[1] / "src"
    with tempfile.TemporaryDirectory() as tmp:
        current = _copy(store, Path(tmp) / "current")
        env = {**os.environ, "PYTHONPATH": str(here)}
        clock = time.perf_counter()
        subprocess.run(
            [sys.executable, "-c", "import sys; from rlci.experiments.store import ResultsStore;"
             " ResultsStore.open_existing(sys.argv[1]).close()", str(current)],
            env=env, check=True,
        )  # fmt: skip
        print(f"migration to the current schema (once): {time.perf_counter() - clock:.1f} s")
        for _ in range(2):
            rows, seconds, mb = _timed(current, here).split()
            print(
                f"this rlci: load_results {int(rows):,} rows in {float(seconds):.2f} s, "
                f"{float(mb):.0f} MB"
            )
        if args.baseline is not None and (args.baseline / "src" / "rlci").is_dir():
            old = _copy(store, Path(tmp) / "baseline")
            rows, seconds, mb = _timed(old, args.baseline / "src").split()
            print(
                f"0.2.0:     load_results {int(rows):,} rows in {float(seconds):.2f} s, "
                f"{float(mb):.0f} MB"
            )
    print("load average (1, 5, 15 min): " + ", ".join(f"{x:.2f}" for x in os.getloadavg()))


if __name__ == "__main__":
    main()
