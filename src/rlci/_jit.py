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

import ast
import contextlib
import hashlib
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar, overload

import numba
import numpy as np

from rlci._typing import FloatArray

F = TypeVar("F", bound=Callable[..., Any])

__all__ = ["compiled", "defines_kernels", "drop_stale_cache", "kernel_modules", "pairwise_sum"]

_PACKAGE = Path(__file__).resolve().parent
_DIGEST = "kernels.sha256"


def _decorator_name(node: ast.expr) -> str | None:
    """The name a decorator is called by: ``f`` of ``@f``, ``@m.f`` and ``@f(...)``."""
    if isinstance(node, ast.Call):
        node = node.func
    if isinstance(node, ast.Attribute):
        return node.attr
    return node.id if isinstance(node, ast.Name) else None


def defines_kernels(source: str | bytes) -> bool:
    """Whether ``source`` decorates a function with :func:`compiled`.

    The decorator may be ``@compiled``, ``@compiled(...)``, ``@_jit.compiled``, a name
    ``compiled`` is imported as, or a module-level name bound to ``compiled(...)`` (``_jit =
    compiled(error_model="numpy")``). The source is parsed, so a mention of ``@compiled``
    in a docstring does not count.
    """
    tree = ast.parse(source)
    names = {"compiled"}
    for node in tree.body:
        if isinstance(node, ast.ImportFrom):
            names.update(a.asname for a in node.names if a.name == "compiled" and a.asname)
        elif (
            isinstance(node, ast.Assign)
            and isinstance(node.value, ast.Call)
            and _decorator_name(node.value) in names
        ):
            names.update(t.id for t in node.targets if isinstance(t, ast.Name))
    return any(
        _decorator_name(decorator) in names
        for node in ast.walk(tree)
        if isinstance(node, ast.FunctionDef)
        for decorator in node.decorator_list
    )


def kernel_modules(package: Path) -> list[Path]:
    """The modules of ``package`` that define kernels (:func:`defines_kernels`), and
    ``_jit.py``, sorted. Only sources that import from a ``_jit`` module are parsed."""
    return [
        path
        for path in sorted(package.rglob("*.py"))
        if path.name == "_jit.py"
        or (b"_jit" in (source := path.read_bytes()) and defines_kernels(source))
    ]


def _kernel_digest(package: Path) -> str:
    """A digest of the source of every module of ``package`` that compiles kernels."""
    digest = hashlib.sha256()
    for path in kernel_modules(package):
        source = path.read_bytes()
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


@overload
def compiled(function: F, /) -> F: ...


@overload
def compiled(function: None = None, /, **options: Any) -> Callable[[F], F]: ...


def compiled(function: F | None = None, /, **options: Any) -> F | Callable[[F], F]:
    """``numba.njit(cache=True, **options)(function)``, or without the cache where none can be
    written; with options only, the decorator (``@compiled(error_model="numpy")``).

    The small helpers a step calls per run or per trace are ``@compiled(inline="always")``:
    a call into a separately compiled function counts a reference to each of its array
    arguments on entry and on exit (atomic operations, not removed when LLVM inlines the
    call), which in an inner loop costs more than the helper's own arithmetic."""
    if function is None:
        return lambda f: compiled(f, **options)
    try:
        kernel = numba.njit(cache=True, **options)(function)
    except RuntimeError:  # "cannot cache function ...: no locator available"
        kernel = numba.njit(**options)(function)
    return kernel  # type: ignore[no-any-return]


drop_stale_cache()  # before any kernel of rlci is loaded from the cache

_PAIRWISE_BLOCK = 128
"""numpy's pairwise-summation block."""


@compiled
def _pairwise_leaf(values: FloatArray, start: int, count: int) -> float:
    """numpy's pairwise sum of at most 128 values: 8 running sums, then the rest in turn."""
    if count < 8:
        total = 0.0
        for i in range(start, start + count):
            total += values[i]
        return total
    at = start
    r0, r1, r2, r3 = values[at], values[at + 1], values[at + 2], values[at + 3]
    r4, r5, r6, r7 = values[at + 4], values[at + 5], values[at + 6], values[at + 7]
    i = 8
    stop = count - count % 8
    while i < stop:
        at = start + i
        r0 += values[at]
        r1 += values[at + 1]
        r2 += values[at + 2]
        r3 += values[at + 3]
        r4 += values[at + 4]
        r5 += values[at + 5]
        r6 += values[at + 6]
        r7 += values[at + 7]
        i += 8
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < count:
        total += values[start + i]
        i += 1
    return float(total)


@compiled
def pairwise_sum(values: FloatArray, start: int, count: int) -> float:
    """sum(values[start:start + count]) in numpy's pairwise order (bitwise np.sum).

    numpy halves a range of more than 128 values (the first half a multiple of 8) and adds
    the halves' sums; the halving is walked here with an explicit stack (a recursive
    function would not survive numba's cache).
    """
    if count <= _PAIRWISE_BLOCK:
        return _pairwise_leaf(values, start, count)
    starts = np.empty(64, dtype=np.int64)
    counts = np.empty(64, dtype=np.int64)
    stages = np.zeros(64, dtype=np.int64)
    sums = np.empty(64)
    top = 0
    n_sums = 0
    starts[0], counts[0] = start, count
    while top >= 0:
        s, c = starts[top], counts[top]
        half = c // 2
        half -= half % 8
        if c <= _PAIRWISE_BLOCK:
            sums[n_sums] = _pairwise_leaf(values, s, c)
            n_sums += 1
            top -= 1
        elif stages[top] == 0:
            stages[top] = 1
            top += 1
            starts[top], counts[top], stages[top] = s, half, 0
        elif stages[top] == 1:
            stages[top] = 2
            top += 1
            starts[top], counts[top], stages[top] = s + half, c - half, 0
        else:
            n_sums -= 1
            sums[n_sums - 1] = sums[n_sums - 1] + sums[n_sums]
            top -= 1
    return float(sums[0])
