"""Compiling rlci's kernels: numba's ``njit`` with its on-disk cache where one can be written.

Every kernel of rlci is decorated with :func:`compiled`. The first process compiles it
(several CPU seconds for the agent's loop) and caches the machine code next to the source
(or in ``NUMBA_CACHE_DIR``); later processes load it in well under a second. Where no cache
location is writable (a read-only installation and no writable home), numba refuses
``cache=True`` outright; the kernel is then compiled in memory, in every process, instead.

numba checks a cached kernel against its own source file only, not against the kernels it
calls from other files: after an edit of a callee its callers' cached code is stale. So the
first import compares a digest of every kernel module's source with the one stored beside
the cache and, when they differ, drops rlci's cached kernels (:func:`drop_stale_cache`).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import numba

F = TypeVar("F", bound=Callable[..., Any])

__all__ = ["compiled", "drop_stale_cache"]

_PACKAGE = Path(__file__).resolve().parent
_DIGEST = "kernels.sha256"


def _kernel_digest(package: Path) -> str:
    """A digest of the source of every module of ``package`` that defines a kernel."""
    digest = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        source = path.read_bytes()
        if b"@compiled" in source:
            digest.update(path.relative_to(package).as_posix().encode() + b"\0" + source)
    return digest.hexdigest()


def drop_stale_cache(package: Path = _PACKAGE) -> bool:
    """Delete the package's cached kernels if any kernel source changed since they were
    cached; returns whether it did. A read-only installation is left as it is."""
    stamp = package / "__pycache__" / _DIGEST
    digest = _kernel_digest(package)
    try:
        if stamp.read_text() == digest:
            return False
    except OSError:
        pass
    for cached in [*package.rglob("__pycache__/*.nbi"), *package.rglob("__pycache__/*.nbc")]:
        with contextlib.suppress(OSError):
            cached.unlink()
    try:
        stamp.parent.mkdir(exist_ok=True)
        handle, name = tempfile.mkstemp(dir=stamp.parent, prefix=".kernels.")
        with os.fdopen(handle, "w") as out:
            out.write(digest)
        os.replace(name, stamp)
    except OSError:  # not writable: nothing of ours is cached there either
        return False
    return True


def compiled(function: F) -> F:
    """``numba.njit(cache=True)(function)``, or without the cache where none can be written."""
    try:
        kernel = numba.njit(cache=True)(function)
    except RuntimeError:  # "cannot cache function ...: no locator available"
        kernel = numba.njit(function)
    return kernel  # type: ignore[return-value]


drop_stale_cache()
