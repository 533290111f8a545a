"""The ``rlci`` command line: the only module of rlci that reads argv.

Every command is a small function from parsed arguments to an exit status. Bad input of
any kind ends in one line on stderr and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NoReturn

import numpy as np

from rlci import __version__
from rlci._typing import FloatArray

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_USAGE = 2


class UsageError(Exception):
    """Bad input from the command line; its message is printed as one line."""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line and raise instead of exiting."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{self.prog}: {message}")


# --------------------------------------------------------------------------- interval


def _read_series(path: Path) -> tuple[list[str], list[FloatArray]]:
    """Columns of a CSV file with a header row; empty trailing cells shorten a column."""
    try:
        with path.open(newline="") as handle:
            rows = list(csv.reader(handle))
    except OSError as err:
        raise UsageError(f"cannot read {str(path)!r}: {err.strerror or err}") from None
    except (UnicodeDecodeError, csv.Error) as err:
        raise UsageError(f"{str(path)!r} is not a readable CSV file: {err}") from None
    rows = [row for row in rows if any(cell.strip() for cell in row)]
    if len(rows) < 2:
        raise UsageError(f"{str(path)!r} needs a header row and at least one row of numbers")
    names = [name.strip() or f"column{j + 1}" for j, name in enumerate(rows[0])]
    columns: list[list[float]] = [[] for _ in names]
    ended = [False] * len(names)
    for line_no, row in enumerate(rows[1:], start=2):
        if len(row) > len(names):
            raise UsageError(
                f"{path}:{line_no}: {len(row)} cells but the header names {len(names)} columns"
            )
        for j, name in enumerate(names):
            cell = row[j].strip() if j < len(row) else ""
            if not cell:
                ended[j] = True
                continue
            if ended[j]:
                raise UsageError(f"{path}:{line_no}: column {name!r} has a gap before {cell!r}")
            try:
                value = float(cell)
            except ValueError:
                raise UsageError(
                    f"{path}:{line_no}: column {name!r} has a non-numeric cell {cell!r}"
                ) from None
            if not math.isfinite(value):
                raise UsageError(f"{path}:{line_no}: column {name!r} has a non-finite cell {cell!r}")
            columns[j].append(value)
    return names, [np.asarray(column, dtype=np.float64) for column in columns]


def _block_length_arg(text: str) -> int | str:
    if text == "auto":
        return text
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"must be a positive integer or 'auto'; got {text!r}"
        ) from None
    return value


def _cmd_interval(args: argparse.Namespace) -> int:
    from rlci.stats import bootstrap_interval, normal_interval

    names, series = _read_series(Path(args.file))
    results = []
    for name, samples in zip(names, series, strict=True):
        try:
            if args.method == "normal":
                interval = normal_interval(samples, alpha=args.alpha)
            else:
                interval = bootstrap_interval(
                    samples,
                    alpha=args.alpha,
                    block_length=args.block_length,
                    n_resamples=args.resamples,
                    method=args.method,
                    rng=args.seed,
                )
        except ValueError as err:
            raise UsageError(f"column {name!r}: {err}") from None
        results.append(
            {
                "name": name,
                "n": int(samples.size),
                "mean": float(interval.center),
                "low": float(interval.low),
                "high": float(interval.high),
            }
        )
    if args.json:
        print(json.dumps(results, indent=2))
    else:
        width = max(len(r["name"]) for r in results)
        print(f"{'name':<{width}}  {'n':>6}  {'mean':>12}  {'low':>12}  {'high':>12}")
        for r in results:
            print(
                f"{r['name']:<{width}}  {r['n']:>6d}  {r['mean']:>12.6g}  "
                f"{r['low']:>12.6g}  {r['high']:>12.6g}"
            )
    return EXIT_OK


def _add_interval(commands: argparse._SubParsersAction[_Parser]) -> None:
    from rlci.stats import BOOTSTRAP_METHODS

    parser = commands.add_parser(
        "interval",
        help="confidence intervals for the mean of each column of a CSV file",
        description=(
            "Moving-block-bootstrap (or normal) confidence intervals for the mean of each "
            "column of FILE.csv (one series per column, a header row gives the names)."
        ),
    )
    parser.add_argument("file", metavar="FILE.csv", help="CSV file, one series per column")
    parser.add_argument("--alpha", type=float, default=0.05, help="1 - confidence level")
    parser.add_argument(
        "--block-length",
        type=_block_length_arg,
        default=None,
        metavar="L|auto",
        help="block length (default: round(n^(1/3)), the paper's rule; 'auto': Politis-White)",
    )
    parser.add_argument("--resamples", type=int, default=1000, metavar="B", help="resamples B")
    parser.add_argument(
        "--method",
        choices=[*BOOTSTRAP_METHODS, "normal"],
        default="basic",
        help="interval method (default: basic, the paper's Algorithm 1)",
    )
    parser.add_argument("--seed", type=int, default=None, help="seed of the resampling plan")
    parser.add_argument("--json", action="store_true", help="print a JSON list of objects")
    parser.set_defaults(handler=_cmd_interval)


# --------------------------------------------------------------------------- main

COMMANDS: list[Callable[[argparse._SubParsersAction[_Parser]], None]] = [_add_interval]
"""Functions that each add one sub-command to the parser."""


def build_parser() -> _Parser:
    """The argument parser of ``rlci`` with every sub-command."""
    parser = _Parser(
        prog="rlci",
        description="Confidence intervals on reinforcement-learning value estimates.",
    )
    parser.add_argument("--version", action="version", version=f"rlci {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    commands.required = True
    for add in COMMANDS:
        add(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``rlci`` with ``argv`` (default: ``sys.argv[1:]``) and return the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        status: int = args.handler(args)
    except UsageError as err:
        print(f"rlci: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except (ValueError, TypeError) as err:
        print(f"rlci: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("rlci: interrupted", file=sys.stderr)
        return 130
    return status


def console_main() -> NoReturn:
    """Entry point of the ``rlci`` console script."""
    sys.exit(main())
