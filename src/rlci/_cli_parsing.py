"""What the user types, parsed: CSV columns for ``rlci interval`` and option values.

The command line's own parsing layer, used only by :mod:`rlci.cli` and its sub-command
modules: every function here turns text into values or raises :class:`UsageError` with
one line that names the file, line, column or option and shows what was typed;
:func:`add_out` adds the shared ``--out`` option and :func:`bad_input` turns a
validator's error into :class:`UsageError`.
"""

from __future__ import annotations

import argparse
import csv
import math
import re
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from rlci._typing import FloatArray

if TYPE_CHECKING:
    from rlci.experiments.experiment import Experiment
    from rlci.experiments.setting import Scalar


class UsageError(Exception):
    """Bad input from the command line; its message is printed as one line."""


_ASCII_INT = re.compile(r"[+-]?[0-9]+")
_ASCII_REAL = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_NON_FINITE = re.compile(r"[+-]?(?:inf|infinity|nan)", re.IGNORECASE)


def ascii_int(text: str) -> int:
    """``text`` as an integer written in ASCII digits only (ValueError otherwise).

    Python's ``int`` also reads ``1_000`` and digits of other scripts (``٣``); a number
    typed into rlci is plain ASCII, so what is stored is what was meant.
    """
    stripped = text.strip()
    if not _ASCII_INT.fullmatch(stripped):
        raise ValueError(f"not an integer in ASCII digits: {text!r}")
    return int(stripped)


def ascii_real(text: str) -> float:
    """``text`` as a float in ASCII digits (or inf/nan, for the caller to refuse)."""
    stripped = text.strip()
    if not (_ASCII_REAL.fullmatch(stripped) or _NON_FINITE.fullmatch(stripped)):
        raise ValueError(f"not a number in ASCII digits: {text!r}")
    return float(stripped)


def real_arg(text: str) -> float:
    """An argparse type: a number in ASCII digits (its range is checked by the library)."""
    try:
        return ascii_real(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"invalid float value: {text!r} (a number in ASCII digits)"
        ) from None


def read_series(path: Path) -> tuple[list[str], list[FloatArray]]:
    """Columns of a CSV file with a header row; empty trailing cells shorten a column."""
    try:
        # utf-8-sig: a byte-order mark (spreadsheets write one) is not part of the header
        with path.open(newline="", encoding="utf-8-sig") as handle:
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
                value = ascii_real(cell)
            except ValueError:
                raise UsageError(
                    f"{path}:{line_no}: column {name!r} has a non-numeric cell {cell!r}"
                ) from None
            if not math.isfinite(value):
                raise UsageError(
                    f"{path}:{line_no}: column {name!r} has a non-finite cell {cell!r}"
                )
            columns[j].append(value)
    return names, [np.asarray(column, dtype=np.float64) for column in columns]


def block_length_arg(text: str) -> int | str:
    """``--block-length``: a positive integer or ``auto`` (the range is checked by stats)."""
    if text == "auto":
        return text
    try:
        value = ascii_int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"must be a positive integer or 'auto'; got {text!r}"
        ) from None
    return value


def resamples_arg(text: str) -> int | None:
    """``--resamples``: an integer B, or ``ideal`` (None: the ideal bootstrap, B -> inf)."""
    if text == "ideal":
        return None
    try:
        return ascii_int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer or 'ideal'; got {text!r}") from None


def set_arg(text: str) -> tuple[str, str]:
    """``key=value`` from ``--set`` (the value is parsed later, by the experiment)."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise argparse.ArgumentTypeError(f"must be key=value; got {text!r}")
    return key.strip(), value.strip()


INT64_MAX = 2**63 - 1
"""The largest integer the results store holds (SQLite INTEGER is signed 64-bit)."""


def int_at_least(minimum: int, what: str, maximum: int = INT64_MAX) -> Callable[[str], int]:
    """An argparse type: an integer in [``minimum``, ``maximum``], described as ``what``.

    The default maximum is the store's: every integer option ends up in it, and a value
    it cannot hold would fail only after the jobs were computed.
    """

    def parse(text: str) -> int:
        """``text`` as an integer in range."""
        try:
            value = ascii_int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {what}; got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be {what}; got {text!r}")
        if value > maximum:
            raise argparse.ArgumentTypeError(
                f"must be at most {maximum} (the results store holds signed 64-bit "
                f"integers); got {text!r}"
            )
        return value

    return parse


positive_int = int_at_least(1, "a positive integer")
seed_arg = int_at_least(0, "a non-negative integer")


_TYPE_NAMES = {bool: "true or false", int: "an integer", float: "a finite number", str: "text"}


def set_value(key: str, text: str, like: Scalar) -> Scalar:
    """``--set key=text`` parsed to the type of the parameter's current value ``like``.

    A parameter whose value is None (no type to follow) takes an integer, a number or
    text, in that order of preference, and ``none``/``null`` for None. ``n_resamples``
    takes an integer or ``ideal`` in every experiment. Numbers are ASCII digits only.
    """
    if key == "n_resamples":  # every experiment takes an int B or "ideal"
        if text.strip() == "ideal":
            return "ideal"
        try:
            return ascii_int(text)
        except ValueError:
            raise UsageError(f"--set {key}: expected an integer or 'ideal'; got {text!r}") from None
    try:
        if isinstance(like, bool):
            lowered = text.strip().lower()
            if lowered not in ("true", "false", "1", "0", "yes", "no"):
                raise ValueError
            return lowered in ("true", "1", "yes")
        if isinstance(like, int):
            return ascii_int(text)
        if isinstance(like, float):
            value = ascii_real(text)
            if not math.isfinite(value):
                raise ValueError
            return value
        if like is None:
            return untyped_value(text)
    except ValueError:
        raise UsageError(
            f"--set {key}: expected {_TYPE_NAMES.get(type(like), 'a value')}; got {text!r}"
        ) from None
    return text


def untyped_value(text: str) -> Scalar:
    """None, an int, a finite float or the text itself, whichever ``text`` reads as."""
    if text.strip().lower() in ("none", "null"):
        return None
    try:
        return ascii_int(text)
    except ValueError:
        pass
    try:
        value = ascii_real(text)
    except ValueError:
        return text
    return value if math.isfinite(value) else text


def parse_overrides(
    experiment: Experiment, pairs: list[tuple[str, str]] | None
) -> dict[str, Scalar]:
    """The ``--set`` pairs as typed values for ``experiment`` (UsageError if unknown/bad)."""
    known = experiment.overridable()
    values: dict[str, Scalar] = {}
    for key, text in pairs or []:
        if key not in known:
            raise UsageError(
                f"--set: unknown key {key!r} for experiment {experiment.name!r}; "
                f"known: {', '.join(known)}"
            )
        values[key] = set_value(key, text, known[key])
    return values


def add_out(parser: argparse.ArgumentParser) -> None:
    """The --out option."""
    parser.add_argument(
        "--out",
        default="rlci-results",
        metavar="DIR",
        help="output folder holding results.sqlite (default: rlci-results)",
    )


@contextmanager
def bad_input(flag: str = "") -> Iterator[None]:
    """Turn a validator's ValueError/TypeError (or an unreachable scheduler) into UsageError.

    ``flag`` prefixes the message (``--set: ...``) where the error is about one option.
    """
    from rlci.experiments.executors import SchedulerUnreachable

    try:
        yield
    except (ValueError, TypeError, SchedulerUnreachable) as err:
        raise UsageError(f"{flag}{err}") from None
