"""What a run of the runner says while it runs, on stderr.

On a terminal: a tqdm bar over the jobs' expected work, with an ETA, and a line above it
for each finished experiment. Off a terminal (a log file, a pipe, a batch job), where a
bar is either nothing or one ever-growing line: a line when the run starts, one for each
finished experiment, and a heartbeat line every ``heartbeat_seconds`` (default
:data:`HEARTBEAT_SECONDS`) with the jobs done, the time elapsed and the estimated time
left, so a long run is never silent for longer than that. ``quiet`` silences all of it.

The heartbeat comes from a thread of its own, so it also speaks while one long job runs
(even in this process, under the serial executor: the compiled kernels return to Python
between blocks of steps).
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable
from typing import IO, Any

from rlci._validation import check_real

HEARTBEAT_SECONDS = 30.0
"""Seconds between two progress lines off a terminal."""


def format_duration(seconds: float) -> str:
    """``42 s``, ``3 min 05 s`` or ``1 h 02 min``."""
    seconds = max(0.0, seconds)
    if seconds < 60:
        return f"{seconds:.0f} s"
    if seconds < 3600:
        minutes, rest = divmod(round(seconds), 60)
        return f"{minutes} min {rest:02d} s"
    hours, rest = divmod(round(seconds) // 60, 60)
    return f"{hours} h {rest:02d} min"


def heartbeat_line(
    done: int, total: int, failed: int, elapsed: float, work_done: float, work_left: float
) -> str:
    """The heartbeat: jobs done of ``total``, elapsed time, and the time left at the rate
    of the work done so far (jobs weighted by their expected cost)."""
    left = (
        f"about {format_duration(elapsed * work_left / work_done)} left"
        if work_done > 0
        else "time left not known before the first job ends"
    )
    failures = f" ({failed} failed)" if failed else ""
    return f"rlci: {done}/{total} jobs done{failures}, {format_duration(elapsed)} elapsed, {left}"


class RunProgress:
    """The progress output of one call of ``run_experiments`` (see the module docstring).

    Parameters
    ----------
    n_jobs : int
        Jobs this call will run (or find stored by another run).
    total_work : float
        Their summed expected cost (:meth:`Experiment.job_weight`).
    names : str
        The experiments' names, shown on the bar and in the first line.
    n_stored : int
        Jobs already stored when the call began (named in the first line only).
    quiet : bool
        No output at all.
    heartbeat_seconds : float
        Seconds between heartbeat lines off a terminal.
    stream : file, optional
        Where to write (default: ``sys.stderr`` when the run starts).
    clock : callable
        Monotonic seconds (a test passes a fake clock).
    """

    def __init__(
        self,
        n_jobs: int,
        total_work: float,
        names: str,
        *,
        n_stored: int = 0,
        quiet: bool = False,
        heartbeat_seconds: float = HEARTBEAT_SECONDS,
        stream: IO[str] | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.interval = check_real(heartbeat_seconds, "heartbeat_seconds", low=0.0, low_open=True)
        self.stream = sys.stderr if stream is None else stream
        self.n_jobs, self.total_work, self.names = n_jobs, float(total_work), names
        self.quiet = quiet
        self.clock = clock
        self.started = clock()
        self.done = self.failed = 0
        self.work_done = self.work_skipped = 0.0
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._bar: Any = None
        terminal = bool(getattr(self.stream, "isatty", lambda: False)())
        if quiet:
            return
        if terminal:
            self._bar = _bar(total_work, names, self.stream)
            return
        stored = f" ({n_stored} already stored)" if n_stored else ""
        self._print(f"rlci: {names}: {n_jobs} jobs to run{stored}")
        if n_jobs:
            self._thread = threading.Thread(target=self._beat, name="rlci-progress", daemon=True)
            self._thread.start()

    def _print(self, line: str) -> None:
        """One line on the stream, whole, whichever thread writes it."""
        with self._lock:
            print(line, file=self.stream, flush=True)

    def _beat(self) -> None:
        """The heartbeat thread: a line every ``interval`` seconds until :meth:`close`."""
        while not self._stop.wait(self.interval):
            self.heartbeat()

    def heartbeat(self) -> None:
        """Write the heartbeat line now (the thread calls it every ``interval`` seconds)."""
        with self._lock:
            line = heartbeat_line(
                self.done,
                self.n_jobs,
                self.failed,
                self.clock() - self.started,
                self.work_done,
                max(0.0, self.total_work - self.work_done - self.work_skipped),
            )
        self._print(line)

    def job_done(self, weight: float, failed: int) -> None:
        """A job of expected cost ``weight`` was computed and stored; ``failed`` jobs have
        failed or diverged so far."""
        with self._lock:
            self.done += 1
            self.failed = failed
            self.work_done += weight
        if self._bar is not None:
            self._bar.set_description_str(
                f"{self.names} ({self.done}/{self.n_jobs} jobs, {failed} failed)", refresh=False
            )
            self._bar.update(weight)

    def job_skipped(self, weight: float) -> None:
        """A job another run stored while this one waited for it."""
        with self._lock:
            self.done += 1
            self.work_skipped += weight
        if self._bar is not None:
            self._bar.update(weight)

    def experiment_done(
        self, name: str, n_jobs: int, n_stored: int, n_failed: int, seconds: float
    ) -> None:
        """The line of an experiment whose last job has been stored (none if quiet)."""
        if self.quiet:
            return
        counts = (
            f"{n_stored} already stored, {n_failed} failed" if n_stored else f"{n_failed} failed"
        )
        self.write(
            f"rlci: {name} finished: {n_jobs} jobs ({counts}) after {format_duration(seconds)}"
        )

    def write(self, message: str) -> None:
        """A line for the user (above the bar on a terminal), also when quiet: the runner
        says this way why it waits."""
        if self._bar is not None:
            self._bar.write(message, file=self.stream)
        else:
            self._print(message)

    def close(self) -> None:
        """Stop the heartbeat and close the bar."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def _bar(total: float, desc: str, stream: IO[str]) -> Any:
    """A tqdm bar over the expected work of the jobs, with an ETA.

    Progress is weighted by each job's expected cost (:meth:`Experiment.job_weight`), so
    the ETA is not fooled by a sweep whose settings differ a hundredfold in cost.
    """
    from tqdm.auto import tqdm

    return tqdm(
        total=total,
        desc=desc,
        dynamic_ncols=True,
        file=stream,
        bar_format="{desc}: {percentage:3.0f}%|{bar}| [{elapsed}<{remaining}]",
    )
