"""Wall time of ``rlci reproduce`` (quick by default) for this tree and for rlci 0.2.0.

A script, not a test. Runs ``python -m rlci reproduce --quick`` (or the full study with
``--full``) into a fresh temporary folder, once with this tree's sources and once with the
baseline's (rlci 0.2.0, commit 5fefe35, checked out beside the project with
``git worktree add ../rlci-0.2.0 5fefe35``), one after the other on the same machine, and
prints each wall time with the load average before and after it. The kernels of this tree
are warmed (compiled or loaded) by a first, unmeasured quick reproduce of one experiment.

    python benchmarks/bench_reproduce.py [--full] [--baseline ../rlci-0.2.0] [--workers 2]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def load() -> str:
    """The 1-minute load average."""
    return f"{os.getloadavg()[0]:.1f}" if hasattr(os, "getloadavg") else "?"


def reproduce(tree: Path, full: bool, workers: int, command: str = "reproduce") -> float:
    """Seconds of wall time of one ``rlci reproduce`` on the sources of ``tree``."""
    env = os.environ | {"PYTHONPATH": str(tree / "src")}
    with tempfile.TemporaryDirectory() as out:
        args = [sys.executable, "-m", "rlci", command]
        if command == "run":
            args.append("tracking")
        args += ["--out", out, "--workers", str(workers)]
        if not full:
            args.append("--quick")
        start = time.perf_counter()
        subprocess.run(args, env=env, check=True, capture_output=True)
        return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="the full study (20 minutes)")
    parser.add_argument("--baseline", type=Path, default=ROOT.parent / "rlci-0.2.0")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    if not (args.baseline / "src" / "rlci").is_dir():
        parser.error(f"--baseline must be a checkout of rlci 0.2.0; got {args.baseline}")
    reproduce(ROOT, False, args.workers, command="run")  # warm the kernels' cache
    kind = "full" if args.full else "quick"
    print(f"rlci reproduce ({kind}), {args.workers} workers, {os.cpu_count()} cores")
    for name, tree in (("0.2.0", args.baseline), ("now", ROOT)):
        before = load()
        seconds = reproduce(tree, args.full, args.workers)
        print(f"  {name:6s} {seconds:8.1f} s wall  (load {before} before, {load()} after)")


if __name__ == "__main__":
    main()
