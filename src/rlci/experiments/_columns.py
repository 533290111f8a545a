"""A job's records columns packed whole: what makes reading a full store fast.

The ``records`` table holds one row per (job, row, column), which SQL can query; reading
three million of them through Python takes seconds. So each job's columns are also
written whole into ``record_columns``, in the same transaction: a number column as its
little-endian int64, float64 or bool bytes, a text column as a JSON list. Reading one
is one ``numpy.frombuffer``. Unpacking gives what the ``records`` rows give (the same
numbers, bit for bit, and the same dtype; a bool column comes back as bool), so a job
without packed columns (a store on read-only media, never migrated) is read from
``records`` with the same result.
"""

from __future__ import annotations

import json
import math
import sqlite3
from collections.abc import Iterator, Mapping
from typing import Any

import numpy as np

_DTYPES = {"int64": "<i8", "float64": "<f8", "bool": "|b1"}
"""Byte layout of each numeric kind."""


def column_array(values: list[Any]) -> np.ndarray:
    """A column of ``records`` rows as an array: float64 whenever it holds a float (a
    NULL there becomes NaN), otherwise numpy's own reading of the values."""
    if any(isinstance(value, float) for value in values):
        return np.asarray([math.nan if v is None else v for v in values], dtype=np.float64)
    return np.asarray(values)


def packed(column: np.ndarray) -> tuple[str, bytes] | None:
    """(kind, data) of a column, or None for one that has no packed form (objects)."""
    kind = column.dtype.kind
    if kind == "b":
        return "bool", column.astype(np.bool_).tobytes()
    if kind in "iu":
        return "int64", column.astype("<i8").tobytes()
    if kind == "f":
        return "float64", column.astype("<f8").tobytes()
    if kind == "U":
        return "text", json.dumps(column.tolist()).encode()
    return None


def unpacked(kind: str, data: bytes) -> np.ndarray:
    """The column that :func:`packed` gave ``(kind, data)``; ValueError if malformed."""
    if kind == "text":
        values = json.loads(data)
        if not isinstance(values, list) or not all(isinstance(v, str) for v in values):
            raise ValueError("a text column is not a JSON list of strings")
        return np.asarray(values) if values else np.empty(0, dtype="<U1")
    if kind not in _DTYPES:
        raise ValueError(f"unknown column kind {kind!r}")
    dtype = np.dtype(_DTYPES[kind])
    if len(data) % dtype.itemsize:
        raise ValueError(f"{len(data)} bytes are not whole {kind} values")
    return np.frombuffer(data, dtype=dtype).astype(dtype.newbyteorder("="))


def packed_rows(
    job_id: int, records: Mapping[str, np.ndarray]
) -> Iterator[tuple[int, str, str, bytes]]:
    """``record_columns`` rows of one job's records (none if a column cannot be packed:
    the job is then read from ``records``)."""
    rows = []
    for name, column in records.items():
        pair = packed(np.asarray(column))
        if pair is None:
            return iter(())
        rows.append((job_id, name, *pair))
    return iter(rows)


def _fast_array(values: list[Any]) -> np.ndarray | None:
    """:func:`column_array` of ``values`` read by numpy in one pass, or None where it
    would not give the same (NULLs, text mixed with numbers)."""
    array = np.asarray(values)
    if array.dtype.kind == "O" or (
        array.dtype.kind == "U" and not all(isinstance(v, str) for v in values)
    ):
        return None
    return array


def pack_job_columns(db: sqlite3.Connection, job_id: int) -> None:
    """Pack the ``records`` rows of job ``job_id`` into ``record_columns`` (migration).

    A job whose rows are not one full table, or hold bytes, NULLs or text mixed with
    numbers, is left unpacked: the reader then reads its rows and names what is wrong.
    """
    shape = db.execute(
        "SELECT name, COUNT(*), MIN(row), MAX(row) FROM records WHERE job_id = ? GROUP BY name",
        (job_id,),
    ).fetchall()
    if len({count for _, count, _, _ in shape}) > 1:
        return
    arrays = {}
    for name, count, first, last in shape:
        if (first, last) != (0, count - 1):
            return
        rows = db.execute(
            "SELECT value FROM records WHERE job_id = ? AND name = ? ORDER BY row", (job_id, name)
        ).fetchall()
        array = _fast_array([value for (value,) in rows])
        if array is None:
            return
        arrays[name] = array
    db.executemany("INSERT INTO record_columns VALUES (?, ?, ?, ?)", packed_rows(job_id, arrays))
