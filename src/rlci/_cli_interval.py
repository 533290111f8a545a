"""The ``rlci interval`` command: one confidence interval per column of a CSV file.

Part of the command-line layer (:mod:`rlci.cli` adds it to its parser and maps
:class:`~rlci._cli_parsing.UsageError` to one line and exit status 2).
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rlci import _json as strict_json
from rlci._cli_parsing import (
    UsageError,
    block_length_arg,
    read_series,
    real_arg,
    resamples_arg,
    seed_arg,
)
from rlci._typing import FloatArray
from rlci._validation import check_level, one_minus

if TYPE_CHECKING:
    from rlci.stats import Interval


DEFAULT_RESAMPLES = 1000
"""``--resamples`` when not given (the paper's B)."""

_NOT_GIVEN = object()
"""``--resamples`` and ``--block-length`` left out (None is ``--resamples ideal``; not a
string, which argparse would pass through the option's type)."""

_LEVEL_OPTIONS = ("--alpha", "--confidence-level")
"""How the level's messages name its two options."""

_BYTES_PER_BLOCK = 24
"""Bytes the bootstrap holds per resample and block (block sums, indices, statistics),
a bound on what it allocates, used to refuse a run that cannot fit before it starts."""


def _resampling_flags(args: argparse.Namespace) -> None:
    """Refuse resampling options with a method that does not resample."""
    from rlci import stats

    if stats.INTERVAL_METHODS[args.method].bootstrap:
        return
    given = [
        flag
        for flag, value in (("--resamples", args.resamples), ("--block-length", args.block_length))
        if value is not _NOT_GIVEN
    ]
    if given:
        raise UsageError(
            f"{' and '.join(given)} {'apply' if len(given) > 1 else 'applies'} to the bootstrap "
            f"methods ({', '.join(stats.BOOTSTRAP_METHODS)}); --method {args.method} does not "
            "resample"
        )


def _check_memory(samples: FloatArray, args: argparse.Namespace) -> None:
    """Refuse a bootstrap whose estimated memory exceeds half of this machine's."""
    from rlci.stats import auto_block_lengths, paper_block_length

    if args.resamples is None:  # the ideal bootstrap: quantiles without resampling
        return
    n = samples.size
    if args.block_length == "auto":  # the length the bootstrap will use, not the paper's
        length = int(auto_block_lengths(samples)) if n >= 2 else 1
    elif isinstance(args.block_length, int):
        length = args.block_length
    else:
        length = paper_block_length(n) if n >= 1 else 1
    blocks = -(-n // max(1, length))
    estimate = _BYTES_PER_BLOCK * args.resamples * blocks
    available = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // 2
    if estimate > available:
        raise UsageError(
            f"--resamples {args.resamples} needs about {estimate / 2**30:.1f} GiB for "
            f"{n} values; at most half of this machine's memory "
            f"({available / 2**30:.1f} GiB) is used: lower --resamples"
        )


def _level(args: argparse.Namespace) -> float:
    """alpha from ``--alpha`` or ``--confidence-level`` (argparse allows one of them)."""
    try:
        return check_level(args.alpha, args.confidence_level, names=_LEVEL_OPTIONS)
    except (ValueError, TypeError) as err:
        raise UsageError(str(err)) from None


def _interval_of(samples: FloatArray, args: argparse.Namespace) -> Interval:
    """The interval ``args.method`` asks for, over one series."""
    from rlci import stats

    method = stats.INTERVAL_METHODS[args.method]
    compute: Callable[..., Interval] = method.compute
    if method.bootstrap:
        _check_memory(samples, args)
        return compute(
            samples,
            alpha=args.alpha,
            block_length=args.block_length,
            n_resamples=args.resamples,
            method=method.name,
            rng=args.seed,
        )
    return compute(samples, alpha=args.alpha)


def _heading(args: argparse.Namespace) -> str:
    """The line above the table: the method and the level."""
    from rlci.stats import INTERVAL_METHODS

    return (
        f"method {args.method} ({INTERVAL_METHODS[args.method].summary}); confidence level "
        f"{one_minus(args.alpha)!r} (alpha {args.alpha!r})"
    )


def _cmd_interval(args: argparse.Namespace) -> int:
    """``rlci interval``: one interval per CSV column, as a table under a line naming the
    method and level, or JSON (each column's object holds them too)."""
    _resampling_flags(args)
    args.alpha = _level(args)
    if args.resamples is _NOT_GIVEN:
        args.resamples = DEFAULT_RESAMPLES
    if args.block_length is _NOT_GIVEN:
        args.block_length = None
    names, series = read_series(Path(args.file))
    results: list[dict[str, Any]] = []
    for name, samples in zip(names, series, strict=True):
        try:
            interval = _interval_of(samples, args)
        except (ValueError, TypeError) as err:
            raise UsageError(f"column {name!r}: {err}") from None
        except MemoryError:
            raise UsageError(
                f"column {name!r}: out of memory for {samples.size} values; lower "
                "--resamples or use --resamples ideal"
            ) from None
        results.append(
            {
                "name": name,
                "n": int(samples.size),
                "mean": float(interval.center),
                "low": float(interval.low),
                "high": float(interval.high),
                "method": args.method,
                "alpha": args.alpha,
                "confidence_level": one_minus(args.alpha),
            }
        )
    if args.json:
        print(strict_json.dumps(results, indent=2))
        return 0
    width = max(len(r["name"]) for r in results)
    print(_heading(args))
    print(f"{'name':<{width}}  {'n':>6}  {'mean':>12}  {'low':>12}  {'high':>12}")
    for r in results:
        print(
            f"{r['name']:<{width}}  {r['n']:>6d}  {r['mean']:>12.6g}  "
            f"{r['low']:>12.6g}  {r['high']:>12.6g}"
        )
    return 0


def add_interval(commands: argparse._SubParsersAction[Any]) -> None:
    """Add the ``interval`` sub-command (its ``--method`` choices are
    :data:`rlci.stats.INTERVAL_METHODS`)."""
    from rlci.stats import INTERVAL_METHODS, PAPER_METHOD

    parser = commands.add_parser(
        "interval",
        help="confidence intervals for the mean of each column of a CSV file",
        description=(
            "Moving-block-bootstrap (or normal) confidence intervals for the mean of each "
            "column of FILE.csv (one series per column, a header row gives the names)."
        ),
    )
    parser.add_argument("file", metavar="FILE.csv", help="CSV file, one series per column")
    level = parser.add_mutually_exclusive_group()
    level.add_argument(
        "--alpha",
        type=real_arg,
        default=None,
        help="1 - confidence level, two-sided, in (0, 0.5] (default 0.05)",
    )
    level.add_argument(
        "--confidence-level",
        type=real_arg,
        default=None,
        metavar="C",
        help="confidence level C = 1 - alpha, in [0.5, 1) (instead of --alpha; default 0.95)",
    )
    parser.add_argument(
        "--block-length",
        type=block_length_arg,
        default=_NOT_GIVEN,
        metavar="L|auto",
        help="block length (default: round(n^(1/3)), the paper's rule; 'auto': Politis-White)",
    )
    parser.add_argument(
        "--resamples",
        type=resamples_arg,
        default=_NOT_GIVEN,
        metavar="B|ideal",
        help=(
            f"resamples B of the bootstrap methods (default {DEFAULT_RESAMPLES}, Algorithm 1); "
            "'ideal': the ideal bootstrap's quantiles (B -> infinity) by a saddlepoint "
            "approximation, no resampling (basic and percentile)"
        ),
    )
    parser.add_argument(
        "--method",
        choices=list(INTERVAL_METHODS),
        default=PAPER_METHOD,
        help="interval method: "
        + "; ".join(f"{m.name}: {m.summary}" for m in INTERVAL_METHODS.values())
        + f" (default: {PAPER_METHOD}; see the README)",
    )
    parser.add_argument("--seed", type=seed_arg, default=None, help="seed of the resampling plan")
    parser.add_argument(
        "--json",
        action="store_true",
        help="print a JSON list of objects (strict JSON: a non-finite number is null)",
    )
    parser.set_defaults(handler=_cmd_interval)
