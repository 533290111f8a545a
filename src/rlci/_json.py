"""Strict JSON for everything rlci prints or writes: RFC 8259, no ``NaN`` or ``Infinity``.

Python's :func:`json.dumps` writes the non-standard tokens ``NaN``, ``Infinity`` and
``-Infinity`` for non-finite floats, which strict parsers (JavaScript's ``JSON.parse``,
``jq``, most other languages) reject. rlci writes a non-finite number as ``null`` (a
missing value) instead, and refuses anything else that is not JSON data.
"""

from __future__ import annotations

import json
import math
from typing import Any


def finite_or_null(value: Any) -> Any:
    """``value`` with every non-finite float (at any depth) replaced by None."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {key: finite_or_null(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_or_null(item) for item in value]
    return value


def dumps(value: Any, **kwargs: Any) -> str:
    """``json.dumps(value)`` with non-finite floats as ``null`` (and ``allow_nan=False``)."""
    return json.dumps(finite_or_null(value), allow_nan=False, **kwargs)
