"""Every file rlci writes: complete or absent, never through a link, never over its input.

One writer for agent files, reports, figures, summaries and exports:

- the content goes to a temporary file made by :func:`tempfile.mkstemp` in the target's
  folder (so the rename cannot cross file systems), is flushed to disk, and is renamed
  over the target with :func:`os.replace` (atomic on POSIX and Windows): a full disk or
  a crash leaves the previous file, not a half-written one, and the rename replaces
  whatever entry has the target's name, so a symbolic link planted there is replaced
  instead of followed, and two concurrent writers never share a temporary file;
- the temporary file is named ``.NAME.PID-RANDOM.tmp``; one left by a killed process
  (its pid no longer runs) is removed by the next write of the same target;
- a target that is one of the ``protect``-ed files (a results store and its ``-wal``,
  ``-shm`` and ``-journal`` files) or an existing SQLite database is refused with
  :class:`UnsafeOutput` before anything is written;
- every file gets one mode: ``0o644`` with the bits the user's umask removes cleared
  (``0o644`` under the usual umask 022, ``0o600`` under 077).
"""

from __future__ import annotations

import os
import re
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import IO

FILE_MODE = 0o644
"""The mode of every file rlci writes, before the umask clears bits of it."""

_SQLITE_MAGIC = b"SQLite format 3\x00"
_WAL_MAGIC = (b"\x37\x7f\x06\x82", b"\x37\x7f\x06\x83")
_ORPHAN_SECONDS = 3600.0
"""Age after which a temporary of the older ``.NAME.RANDOM.tmp`` naming (no pid) is stale."""


class UnsafeOutput(ValueError):
    """An output path that would replace a file rlci reads (a results store or its log)."""


def file_mode() -> int:
    """:data:`FILE_MODE` without the bits of the process's umask."""
    mask = os.umask(0o022)
    os.umask(mask)
    return FILE_MODE & ~mask


def _entry(path: Path) -> Path:
    """``path``'s directory entry: its folder resolved, its last component kept (a link
    there is what ``os.replace`` replaces, not what the link points to)."""
    return path.parent.resolve() / path.name


def check_output(path: Path, protect: Sequence[Path] = ()) -> None:
    """UnsafeOutput if writing ``path`` would replace a protected file or an SQLite file."""
    entry = _entry(path)
    for kept in protect:
        if entry == _entry(Path(kept)):
            raise UnsafeOutput(
                f"refusing to write {str(path)!r}: it is {str(kept)!r}, which rlci reads; "
                "choose another output file"
            )
    if path.is_symlink() or not path.is_file():
        return
    try:
        with path.open("rb") as handle:
            head = handle.read(len(_SQLITE_MAGIC))
    except OSError:
        return
    if head == _SQLITE_MAGIC or head[:4] in _WAL_MAGIC:
        raise UnsafeOutput(
            f"refusing to write {str(path)!r}: it is an SQLite database (or its log); "
            "choose another output file"
        )


def _pid_alive(pid: int) -> bool:
    """Whether a process ``pid`` exists (signal 0)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return True
    return True


def remove_stale_temporaries(path: Path) -> list[Path]:
    """Remove the temporaries of ``path`` left by killed writers; return what was removed.

    Ours are ``.NAME.PID-RANDOM.tmp`` (stale when PID no longer runs); the older
    ``.NAME.RANDOM.tmp`` and ``.NAME.partial`` carry no pid and are stale after
    :data:`_ORPHAN_SECONDS`.
    """
    removed: list[Path] = []
    if not path.parent.is_dir():
        return removed
    name = re.escape(path.name)
    ours = re.compile(rf"\.{name}\.(\d+)-[^/]+\.tmp")
    older = re.compile(rf"\.{name}\.[^/]+\.tmp|\.{name}\.partial")
    now = time.time()
    for candidate in path.parent.iterdir():
        match = ours.fullmatch(candidate.name)
        try:
            if match is not None:
                pid = int(match.group(1))
                stale = pid != os.getpid() and not _pid_alive(pid)
            elif older.fullmatch(candidate.name) is not None:
                stale = now - candidate.lstat().st_mtime > _ORPHAN_SECONDS
            else:
                continue
            if stale:
                candidate.unlink()
                removed.append(candidate)
        except OSError:
            continue
    return removed


def write_atomically(
    path: Path, write: Callable[[IO[bytes]], object], *, protect: Sequence[Path] = ()
) -> Path:
    """Call ``write(handle)`` on a temporary file beside ``path``, then rename it to ``path``.

    ``protect`` lists files the target must not be (UnsafeOutput); see the module
    docstring for the temporary's name, the mode and what happens on failure.
    """
    path = Path(path)
    check_output(path, protect)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(path)
    handle_no, temporary = tempfile.mkstemp(
        dir=path.parent, prefix=f".{path.name}.{os.getpid()}-", suffix=".tmp"
    )
    try:
        with os.fdopen(handle_no, "wb") as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(temporary, file_mode())
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    return path


def write_text_atomically(path: Path, text: str, *, protect: Sequence[Path] = ()) -> Path:
    """``path.write_text(text)`` (UTF-8), but atomic, without following a link."""
    return write_atomically(
        path, lambda handle: handle.write(text.encode("utf-8")), protect=protect
    )
