"""rlci._files: one writer for every output (atomic, one mode, stale temporaries removed)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from rlci._files import UnsafeOutput, file_mode, write_atomically, write_text_atomically


def _dead_pid() -> int:
    process = subprocess.Popen([sys.executable, "-c", "pass"])
    process.wait()
    return process.pid


def test_a_killed_writers_temporaries_are_removed_by_the_next_write(tmp_path):
    target = tmp_path / "a.png"
    dead = tmp_path / f".a.png.{_dead_pid()}-abc123.tmp"
    dead.write_bytes(b"half")
    live = tmp_path / f".a.png.{os.getppid()}-xyz789.tmp"  # a live writer's: kept
    live.write_bytes(b"busy")
    old = tmp_path / ".a.png.k3j4h5g6.tmp"  # 0.2.0's naming, no pid, a day old
    old.write_bytes(b"old")
    os.utime(old, (1.0, 1.0))
    other = tmp_path / ".b.png.123-abc.tmp"  # another target's: not ours to judge
    other.write_bytes(b"b")
    write_text_atomically(target, "new")
    assert target.read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["a.png", live.name, other.name])


def test_every_file_gets_one_mode_from_the_umask(tmp_path):
    previous = os.umask(0o077)
    try:
        assert file_mode() == 0o600
        write_text_atomically(tmp_path / "private.txt", "x")
    finally:
        os.umask(previous)
    assert (tmp_path / "private.txt").stat().st_mode & 0o777 == 0o600
    previous = os.umask(0o022)
    try:
        write_text_atomically(tmp_path / "shared.txt", "x")
    finally:
        os.umask(previous)
    assert (tmp_path / "shared.txt").stat().st_mode & 0o777 == 0o644


def test_a_protected_path_is_refused_before_anything_is_written(tmp_path):
    kept = tmp_path / "results.sqlite"
    kept.write_bytes(b"store")
    (tmp_path / "link").mkdir()
    with pytest.raises(UnsafeOutput, match="refusing to write"):
        write_text_atomically(tmp_path / "link" / ".." / "results.sqlite", "x", protect=[kept])
    assert kept.read_bytes() == b"store"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link", "results.sqlite"]


def test_a_failed_write_leaves_nothing_behind(tmp_path):
    def fail(handle) -> None:
        handle.write(b"half")
        raise OSError(28, "No space left on device")

    with pytest.raises(OSError, match="No space"):
        write_atomically(tmp_path / "x.csv", fail)
    assert list(tmp_path.iterdir()) == []
