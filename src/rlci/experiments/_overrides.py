"""How an override's value is checked against the parameter it replaces.

:meth:`rlci.experiments.experiment.Experiment.with_overrides` calls :func:`conform` for
every ``--set key=value`` and :func:`with_resamples` for ``n_resamples``, the one
parameter whose new value may have another type than its old one (an int B or
``"ideal"``).
"""

from __future__ import annotations

from rlci._validation import check_bool, check_int, check_real, is_int, show
from rlci.experiments._schema import INT64_MAX
from rlci.experiments.setting import Scalar, Setting


def resamples_value(value: object) -> Scalar:
    """``n_resamples`` of any experiment: a positive int, or ``"ideal"`` (the ideal bootstrap)."""
    if value == "ideal":
        return "ideal"
    if isinstance(value, str) or not is_int(value):
        raise TypeError(
            f"n_resamples must be an integer or 'ideal'; got {type(value).__name__} {show(value)}"
        )
    return check_int(value, "n_resamples", minimum=1, maximum=INT64_MAX)


def with_resamples(settings: list[Setting], value: Scalar) -> list[Setting]:
    """``settings`` with ``n_resamples=value``; ideal ones kept if resampled ones exist."""
    values = {s.param("n_resamples") for s in settings if s.has("n_resamples")}
    keep_ideal = "ideal" in values and len(values) > 1
    return [
        s.replace(n_resamples=value)
        if s.has("n_resamples") and not (keep_ideal and s.param("n_resamples") == "ideal")
        else s
        for s in settings
    ]


def conform(key: str, value: object, like: Scalar) -> Scalar:
    """``value`` as a new value of the parameter ``key`` whose current value is ``like``.

    The type must match (TypeError naming the key otherwise): an integer for an integer,
    a finite real number for a float (an int becomes a float), True or False for a bool,
    text for text; a parameter whose value is None takes any scalar (checked when the
    setting is rebuilt).
    """
    if key == "n_resamples":  # an int B or "ideal" (B -> infinity), whatever it is now
        return resamples_value(value)
    if isinstance(like, bool):
        return check_bool(value, key)
    if isinstance(like, int):
        return check_int(value, key)
    if isinstance(like, float):
        return check_real(value, key)
    if isinstance(like, str) and not isinstance(value, str):
        raise TypeError(f"{key} must be text; got {type(value).__name__} {show(value)}")
    return value  # type: ignore[return-value]
