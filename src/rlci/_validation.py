"""Argument checks shared by every layer of rlci (after arch's ``utility/_validation.py``).

Each ``check_*`` function validates one argument and returns it normalised (a Python int,
a float, a float64 array, ...), so a public function's ``_name_iv`` reads as a list of
assignments. Wrong types raise TypeError, wrong values ValueError; every message names the
parameter and shows the value that broke the rule.
"""

from __future__ import annotations

import numbers
import operator
from collections.abc import Iterable
from decimal import Decimal
from typing import TypeVar

import numpy as np
import numpy.typing as npt

from rlci._typing import FloatArray, IntArray

T = TypeVar("T")

_MAX_SHOWN = 60
"""Characters of a value's repr shown in an error message."""


def show(value: object) -> str:
    """A short repr of ``value`` for an error message (long arrays are cut)."""
    text = repr(value)
    return text if len(text) <= _MAX_SHOWN else text[: _MAX_SHOWN - 3] + "..."


def is_int(value: object) -> bool:
    """True for Python and numpy integers, not for bools."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool | np.bool_)


def is_real(value: object) -> bool:
    """True for Python and numpy real numbers (ints included), not for bools."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def _range_text(low: float | None, high: float | None, low_open: bool, high_open: bool) -> str:
    lo = "-inf" if low is None else repr(low)
    hi = "inf" if high is None else repr(high)
    opening = "(" if low_open or low is None else "["
    closing = ")" if high_open or high is None else "]"
    return f"{opening}{lo}, {hi}{closing}"


def check_int(
    value: object,
    name: str,
    *,
    minimum: int | None = None,
    maximum: int | None = None,
) -> int:
    """``value`` as a Python int in [minimum, maximum] (either end may be None)."""
    if not is_int(value):
        raise TypeError(f"{name} must be an integer; got {type(value).__name__} {show(value)}")
    result = operator.index(value)  # type: ignore[arg-type]
    if (minimum is not None and result < minimum) or (maximum is not None and result > maximum):
        span = _range_text(minimum, maximum, False, False)
        raise ValueError(f"{name} must be an integer in {span}; got {show(value)}")
    return result


def check_real(
    value: object,
    name: str,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
    finite: bool = True,
) -> float:
    """``value`` as a float in the range given (ends open as asked); NaN is always refused.

    With ``finite=False`` the infinities are allowed (still subject to the range).
    """
    if not is_real(value):
        raise TypeError(f"{name} must be a real number; got {type(value).__name__} {show(value)}")
    try:
        result = float(value)  # type: ignore[arg-type]
    except OverflowError:
        raise ValueError(f"{name} is too large for a float; got {show(value)}") from None
    if np.isnan(result) or (finite and not np.isfinite(result)):
        raise ValueError(f"{name} must be a finite real number; got {show(value)}")
    below = low is not None and (result <= low if low_open else result < low)
    above = high is not None and (result >= high if high_open else result > high)
    if below or above:
        span = _range_text(low, high, low_open, high_open)
        raise ValueError(f"{name} must be in {span}; got {show(value)}")
    return result


def check_probability(value: object, name: str, *, open_ends: bool = False) -> float:
    """``value`` as a float in [0, 1], or in (0, 1) with ``open_ends``."""
    return check_real(value, name, low=0.0, high=1.0, low_open=open_ends, high_open=open_ends)


class _Unset(float):
    """A float default that was not given: ``confidence_level`` may replace it."""


DEFAULT_ALPHA: float = _Unset(0.05)
"""The default level, alpha = 0.05 (a 95% interval), as the paper's. As a keyword's default
it counts as not given, so ``confidence_level`` may be given instead of it."""

MAX_ALPHA = 0.5
"""The widest two-sided level accepted: an alpha above it (an interval that misses more
often than it covers) is almost surely a confidence level given as alpha."""

LEVEL_NAMES = ("alpha", "confidence_level")
"""The names of the two spellings of a level, as keywords."""


def one_minus(value: float) -> float:
    """1 - value in decimal arithmetic on value's shortest repr, so that 1 - 0.95 is 0.05
    (in floats it is 0.050000000000000044, and intervals would differ from alpha=0.05)."""
    return float(Decimal(1) - Decimal(repr(float(value))))


def _spelled(name: str, value: object) -> str:
    """``name=value``, or ``--name value`` for a command-line option (``name`` "--...")."""
    return f"{name} {show(value)}" if name.startswith("--") else f"{name}={show(value)}"


def check_level(
    alpha: object,
    confidence_level: object,
    *,
    default_alpha: float = DEFAULT_ALPHA,
    names: tuple[str, str] = LEVEL_NAMES,
) -> float:
    """The two-sided ``alpha`` of an interval, given as ``alpha`` or as ``confidence_level``.

    At most one of the two may be given; neither (None, or :data:`DEFAULT_ALPHA` as
    ``alpha``) gives ``default_alpha``. ``alpha`` is the probability outside the interval
    (alpha/2 in each tail), in (0, 0.5]; ``confidence_level`` is scipy's name for 1 - alpha,
    in [0.5, 1). Its complement is taken in decimal (:func:`one_minus`), so
    ``confidence_level=0.95`` is ``alpha=0.05`` exactly. A value of one that lies in the
    other's range is refused with a hint to pass it as the other (an alpha of 0.95 is
    almost always a confidence level).

    ``names``: how messages name the two, e.g. ``("--alpha", "--confidence-level")`` for a
    command line (then a hint reads ``--confidence-level 0.95``).
    """
    alpha_given = alpha is not None and not isinstance(alpha, _Unset)
    if alpha_given and confidence_level is not None:
        raise ValueError(
            f"give {names[0]} or {names[1]}, not both; got {_spelled(names[0], alpha)} and "
            f"{_spelled(names[1], confidence_level)}"
        )
    if confidence_level is not None:
        return _alpha_of_confidence_level(confidence_level, names)
    if not alpha_given:
        return float(default_alpha)
    return _alpha_iv(alpha, names)


def _alpha_iv(alpha: object, names: tuple[str, str]) -> float:
    """``alpha`` as a float in (0, 0.5]; one in (0.5, 1) is refused as a likely confidence
    level."""
    value = check_real(alpha, names[0])
    if MAX_ALPHA < value < 1.0:
        raise ValueError(
            f"{names[0]} is 1 - confidence level (two-sided), in (0, 0.5]; got {value!r}: did "
            f"you mean {_spelled(names[1], value)}? ({_spelled(names[0], value)} is a "
            f"{100 * (1.0 - value):g}% interval)"
        )
    if not 0.0 < value <= MAX_ALPHA:
        raise ValueError(
            f"{names[0]} must be in (0, 0.5] (1 - confidence level, two-sided); got {show(alpha)}"
        )
    return value


def _alpha_of_confidence_level(confidence_level: object, names: tuple[str, str]) -> float:
    """1 - ``confidence_level`` (in [0.5, 1)); one in (0, 0.5) is refused as a likely alpha,
    one in [50, 100) as a likely percentage."""
    level = check_real(confidence_level, names[1])
    if 0.0 < level < 1.0 - MAX_ALPHA:
        raise ValueError(
            f"{names[1]} is 1 - alpha, in [0.5, 1); got {level!r}: did you mean "
            f"{_spelled(names[0], level)}?"
        )
    if not 1.0 - MAX_ALPHA <= level < 1.0:
        hint = f" (a fraction: {level / 100!r}, not a percentage)" if 50 <= level < 100 else ""
        raise ValueError(f"{names[1]} must be in [0.5, 1){hint}; got {show(confidence_level)}")
    return one_minus(level)


def check_axis(axis: object, ndim: int, name: str = "samples") -> int:
    """``axis`` as a non-negative axis of an array of ``ndim`` dimensions (numpy's range)."""
    position = check_int(axis, "axis")
    if not -ndim <= position < ndim:
        raise ValueError(
            f"axis must be in [{-ndim}, {ndim}) for {name} with {ndim} dimension(s); got {position}"
        )
    return position % ndim


def time_axis_last(samples: npt.ArrayLike, axis: object, name: str = "samples") -> npt.ArrayLike:
    """``samples`` with its time ``axis`` moved to the end, as scipy's ``axis=`` (C order).

    The default ``axis=-1`` returns ``samples`` itself; any other axis gives a C-contiguous
    copy, so that a batch laid out with time first gives results bitwise equal to its
    transpose with time last. Input that is not an array of numbers is returned as it is,
    for :func:`check_samples` to refuse.
    """
    if is_int(axis) and operator.index(axis) == -1:  # type: ignore[arg-type]
        return samples
    try:
        array = np.asarray(samples)
    except (TypeError, ValueError):
        check_int(axis, "axis")
        return samples
    position = check_axis(axis, array.ndim, name)
    return np.ascontiguousarray(np.moveaxis(array, position, -1))


def check_bool(value: object, name: str) -> bool:
    """``value`` as a bool (Python or numpy)."""
    if not isinstance(value, bool | np.bool_):
        raise TypeError(f"{name} must be True or False; got {type(value).__name__} {show(value)}")
    return bool(value)


def check_choice(value: object, name: str, choices: Iterable[T]) -> T:
    """``value`` if it is one of ``choices`` (compared with ==)."""
    options = tuple(choices)
    for option in options:
        if isinstance(value, type(option)) and value == option:
            return option
    raise ValueError(f"{name} must be one of {options}; got {show(value)}")


def check_samples(
    samples: npt.ArrayLike, name: str = "samples", *, min_length: int = 2
) -> FloatArray:
    """``samples`` as a float64 array (..., n) of finite values with n >= ``min_length``.

    Complex, non-numeric and object input is a TypeError; integers too large for a float,
    NaN and infinities are ValueErrors that show the first offending value.
    """
    try:
        raw = np.asarray(samples)
    except (TypeError, ValueError) as err:
        raise TypeError(f"{name} must be an array of real numbers; got {show(samples)}") from err
    if raw.dtype.kind == "c":
        raise TypeError(f"{name} must be real, not complex; got {show(samples)}")
    if raw.dtype.kind not in "biuf":
        if raw.dtype.kind != "O":
            raise TypeError(f"{name} must be an array of real numbers; got {show(samples)}")
        raw = _object_to_float(raw, name, samples)
    array = np.asarray(raw, dtype=np.float64)
    if array.ndim == 0 or array.shape[-1] < min_length:
        raise ValueError(
            f"{name} needs at least {min_length} samples along its last (time) axis; "
            f"got shape {array.shape}"
        )
    if not np.isfinite(array).all():
        where = tuple(int(i) for i in np.argwhere(~np.isfinite(array))[0])
        raise ValueError(
            f"{name} must be finite; got {float(array[where])!r} at index {where} "
            f"of shape {array.shape}"
        )
    return array


def _object_to_float(raw: npt.NDArray[np.object_], name: str, samples: object) -> FloatArray:
    """An object array of Python numbers as float64, refusing complex and huge ints."""
    flat = raw.ravel()
    for item in flat:
        if isinstance(item, complex | np.complexfloating):
            raise TypeError(f"{name} must be real, not complex; got {show(item)}")
        if not is_real(item):
            raise TypeError(f"{name} must be an array of real numbers; got {show(samples)}")
    try:
        return np.array([float(item) for item in flat], dtype=np.float64).reshape(raw.shape)
    except OverflowError:
        big = next(item for item in flat if is_int(item) and abs(int(item)) > 2**1023)
        raise ValueError(f"{name} holds an integer too large for a float: {show(big)}") from None


def check_indices(value: npt.ArrayLike, name: str, *, size: int) -> IntArray:
    """``value`` as an intp array of indices in [0, ``size``) (any shape; empty allowed).

    An intp array is returned as is (no copy), so checking an index array a caller
    already holds costs two reductions.
    """
    array = np.asarray(value)
    if array.size == 0:
        return array.astype(np.intp, copy=False)
    if array.dtype == np.intp:
        # One reduction: seen as unsigned, a negative index is larger than any size.
        if int(array.view(np.uintp).max()) < size:
            return array
    elif array.dtype.kind not in "iu":
        raise TypeError(f"{name} must be an integer array; got dtype {array.dtype}")
    low, high = array.min(), array.max()
    if low < 0 or high >= size:
        raise ValueError(f"{name} must be in [0, {size}); got values {low}..{high}")
    return array.astype(np.intp, copy=False)
