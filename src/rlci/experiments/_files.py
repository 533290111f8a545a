"""Files the report, figures and exports write: :mod:`rlci._files`, guarding the store.

Every writer here protects the results store it read (``results.sqlite`` and its
``-wal``, ``-shm`` and ``-journal`` files): an output path that names one of them is
refused (:class:`~rlci._files.UnsafeOutput`) before anything is written.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import IO

from rlci._files import UnsafeOutput, remove_stale_temporaries
from rlci._files import write_atomically as _write_atomically
from rlci.experiments._schema import DB_NAME

__all__ = [
    "UnsafeOutput",
    "remove_stale_temporaries",
    "store_files",
    "write_atomically",
    "write_text_atomically",
]


def store_files(database: Path) -> tuple[Path, ...]:
    """A store's database and the files SQLite keeps beside it."""
    return tuple(
        database.with_name(database.name + suffix) for suffix in ("", "-wal", "-shm", "-journal")
    )


def write_atomically(
    path: Path, write: Callable[[IO[bytes]], object], *, store: Path | None = None
) -> Path:
    """:func:`rlci._files.write_atomically`, never over ``store`` (default: the one in
    ``path``'s folder) or its companion files."""
    database = store if store is not None else path.parent / DB_NAME
    return _write_atomically(path, write, protect=store_files(database))


def write_text_atomically(path: Path, text: str, *, store: Path | None = None) -> Path:
    """:func:`write_atomically` of UTF-8 text."""
    return write_atomically(path, lambda handle: handle.write(text.encode("utf-8")), store=store)
