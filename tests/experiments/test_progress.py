"""What a run says while it runs: lines off a terminal, a bar on one, nothing if quiet."""

from __future__ import annotations

import io
import re
import time

import pytest

from rlci.cli import main
from rlci.experiments._progress import RunProgress, heartbeat_line
from rlci.experiments.reference import REFERENCE
from rlci.experiments.runner import run_experiment

SLOW = REFERENCE.with_overrides({"episodes": 5, "runs_per_job": 3, "delay": 0.3}, runs=6)
"""2 settings x 2 jobs, each sleeping 0.3 s: about 1.2 s serially."""

HEARTBEAT = re.compile(
    r"^rlci: (\d+)/4 jobs done, \d+ s elapsed, "
    r"(about \d+ s left|time left not known before the first job ends)$"
)


class _Terminal(io.StringIO):
    """A text stream that says it is a terminal."""

    def isatty(self) -> bool:
        return True


def test_off_a_terminal_a_run_prints_a_start_line_heartbeats_and_a_finished_line(tmp_path, capsys):
    clock = time.monotonic()
    outcome = run_experiment(SLOW, tmp_path, heartbeat_seconds=0.1)
    elapsed = time.monotonic() - clock
    assert outcome.ok
    lines = capsys.readouterr().err.splitlines()
    assert lines[0] == "rlci: reference: 4 jobs to run"
    beats = [HEARTBEAT.match(line) for line in lines[1:-1]]
    assert all(beats), lines
    assert 5 <= len(beats) <= elapsed / 0.1 + 1
    done = [int(beat[1]) for beat in beats if beat is not None]
    assert done == sorted(done) and done[0] < 4
    assert re.fullmatch(r"rlci: reference finished: 4 jobs \(0 failed\) after \d+ s", lines[-1])


def test_quiet_runs_say_nothing(tmp_path, capsys):
    run_experiment(SLOW, tmp_path, quiet=True, heartbeat_seconds=0.1)
    assert capsys.readouterr().err == ""


def test_a_rerun_names_the_stored_jobs_and_runs_none(tmp_path, capsys):
    run_experiment(SLOW, tmp_path, quiet=True)
    run_experiment(SLOW, tmp_path, heartbeat_seconds=0.01)
    lines = capsys.readouterr().err.splitlines()
    assert lines == [
        "rlci: reference: 0 jobs to run (4 already stored)",
        "rlci: reference finished: 4 jobs (4 already stored, 0 failed) after 0 s",
    ]


def test_the_heartbeat_says_jobs_done_elapsed_and_time_left_by_the_work_done():
    now = [100.0]
    stream = io.StringIO()
    progress = RunProgress(
        4, 10.0, "x", heartbeat_seconds=3600.0, stream=stream, clock=lambda: now[0]
    )
    try:
        progress.heartbeat()
        now[0] += 90.0
        progress.job_done(6.0, failed=1)
        progress.heartbeat()
    finally:
        progress.close()
    assert stream.getvalue().splitlines() == [
        "rlci: x: 4 jobs to run",
        "rlci: 0/4 jobs done, 0 s elapsed, time left not known before the first job ends",
        "rlci: 1/4 jobs done (1 failed), 1 min 30 s elapsed, about 1 min 00 s left",
    ]


def test_heartbeat_line_formats_hours():
    line = heartbeat_line(10, 20, 0, 3600.0, 1.0, 2.0)
    assert line == "rlci: 10/20 jobs done, 1 h 00 min elapsed, about 2 h 00 min left"


def test_on_a_terminal_a_run_shows_a_bar_and_no_heartbeat_lines():
    stream = _Terminal()
    progress = RunProgress(2, 2.0, "x", heartbeat_seconds=0.01, stream=stream)
    try:
        progress.job_done(1.0, failed=0)
        time.sleep(0.1)
        progress.experiment_done("x", 2, 0, 0, 3.0)
    finally:
        progress.close()
    text = stream.getvalue()
    assert "x (1/2 jobs, 0 failed):  50%" in text
    assert "rlci: x finished: 2 jobs (0 failed) after 3 s\n" in text
    assert "jobs done" not in text


def test_a_bad_heartbeat_interval_is_refused():
    with pytest.raises(ValueError, match="heartbeat_seconds must be in"):
        RunProgress(1, 1.0, "x", heartbeat_seconds=0.0, stream=io.StringIO())


@pytest.mark.parametrize("quiet", [False, True])
def test_rlci_run_off_a_terminal_prints_progress_lines_unless_quiet(tmp_path, capsys, quiet):
    argv = ["run", "reference", "--quick", "--workers", "1", "--out", str(tmp_path)]
    assert main(argv + (["--quiet"] if quiet else [])) == 0
    lines = [line for line in capsys.readouterr().err.splitlines() if "compiling" not in line]
    if quiet:
        assert lines == []
    else:
        assert lines[0] == "rlci: reference: 4 jobs to run"
        assert lines[-1].startswith("rlci: reference finished: 4 jobs (0 failed) after ")
