"""Compiling rlci's kernels: numba's ``njit`` with its on-disk cache where one can be written.

Every kernel of rlci is decorated with :func:`compiled`. The first process compiles it
(several CPU seconds for the agent's loop) and caches the machine code next to the source
(or in ``NUMBA_CACHE_DIR``); later processes load it in well under a second. Where no cache
location is writable (a read-only installation and no writable home), numba refuses
``cache=True`` outright; the kernel is then compiled in memory, in every process, instead.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

import numba

F = TypeVar("F", bound=Callable[..., Any])

__all__ = ["compiled"]


def compiled(function: F) -> F:
    """``numba.njit(cache=True)(function)``, or without the cache where none can be written."""
    try:
        kernel = numba.njit(cache=True)(function)
    except RuntimeError:  # "cannot cache function ...: no locator available"
        kernel = numba.njit(function)
    return kernel  # type: ignore[return-value]
