"""Executors behind one interface: ``submit(fn, arg) -> future`` and ``as_completed``.

- :class:`SerialExecutor`: in this process, one job at a time, lazily (a job runs when
  ``as_completed`` reaches it, so each result is stored before the next job starts).
- :class:`ProcessExecutor`: a local ``concurrent.futures.ProcessPoolExecutor`` (the
  default). Workers are started with the ``spawn`` method, never plain ``fork`` (unsafe
  once threads, BLAS or tqdm's, exist in the parent). On Linux each worker asks the
  kernel to kill it when the runner dies (``PR_SET_PDEATHSIG``), so a runner killed
  with SIGKILL leaves no orphan workers computing jobs nobody will store; workers
  ignore SIGINT, so Ctrl-C reaches only the runner, which then stops them.
- :class:`DaskExecutor`: a Dask distributed cluster at ``tcp://HOST:PORT`` (the
  ``cluster`` extra, imported only when used). Every wait on the network has a limit:
  an address where no Dask scheduler answers, or a cluster without workers, raises
  :class:`SchedulerUnreachable`; a cluster that loses its last worker during a run
  raises :class:`WorkersLost`.

Job functions are pure and seeded per run, so every executor gives bitwise-identical
results for the same experiment and seed.
"""

from __future__ import annotations

import concurrent.futures as cf
import ctypes
import multiprocessing
import os
import signal
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from typing import Any, Protocol, TypeVar

from rlci.experiments.errors import ClusterError as ClusterError
from rlci.experiments.errors import SchedulerUnreachable as SchedulerUnreachable
from rlci.experiments.errors import WorkersLost as WorkersLost

T = TypeVar("T")

DEFAULT_CONNECT_TIMEOUT = 3.0
"""Seconds to wait for a Dask scheduler (connection and handshake) before giving up."""

DEFAULT_WORKER_TIMEOUT = 30.0
"""Seconds a Dask cluster may have no worker before the run gives up."""

_POLL_SECONDS = 1.0
"""How often a Dask run checks that the cluster still has workers while it waits."""

_DONE_POLL_SECONDS = 0.02
"""How often a Dask run looks for finished futures (the wait does not block the loop)."""


class FutureLike(Protocol):
    """What the runner needs of a future (concurrent.futures and Dask futures both fit)."""

    def result(self) -> Any:
        """The call's return value (re-raises the exception the call raised)."""
        ...


class Executor(Protocol):
    """The executor interface used by the runner."""

    name: str
    n_workers: int

    def submit(self, fn: Callable[[Any], Any], arg: Any) -> FutureLike:
        """Schedule ``fn(arg)`` and return its future (``fn`` pickled by reference)."""
        ...

    def as_completed(self, futures: Iterable[FutureLike]) -> Iterator[FutureLike]:
        """Yield ``futures`` as they finish (their results are ready when yielded)."""
        ...

    def shutdown(self) -> None:
        """Release the executor's workers or connection after a normal end."""
        ...

    def abort(self) -> None:
        """Stop at once after an interrupt or error (a no-op where nothing runs alone)."""
        ...


class _Deferred(cf.Future):  # type: ignore[type-arg]
    """A future that runs its call when first waited for (serial executor)."""

    def __init__(self, fn: Callable[[Any], Any], arg: Any) -> None:
        super().__init__()
        self._call = (fn, arg)

    def run(self) -> None:
        """Run the call once and keep its result or exception."""
        if self.done():
            return
        fn, arg = self._call
        try:
            self.set_result(fn(arg))
        except BaseException as err:
            self.set_exception(err)


class SerialExecutor:
    """Runs each submitted call in this process when ``as_completed`` reaches it."""

    name = "serial"
    n_workers = 1

    def submit(self, fn: Callable[[Any], Any], arg: Any) -> FutureLike:
        """Defer ``fn(arg)``."""
        return _Deferred(fn, arg)

    def as_completed(self, futures: Iterable[FutureLike]) -> Iterator[FutureLike]:
        """Run the deferred calls in submission order, yielding each when done."""
        for future in futures:
            if isinstance(future, _Deferred):
                future.run()
            yield future

    def shutdown(self) -> None:
        """Nothing to release."""

    def abort(self) -> None:
        """Nothing to stop: a call runs only while the runner waits for it."""


_PR_SET_PDEATHSIG = 1
"""prctl option: the signal the kernel sends this process when its parent dies (Linux)."""


def _init_worker(parent_pid: int) -> None:
    """Pool initializer: ignore Ctrl-C and, on Linux, die with the runner process."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - exotic libc
            return
        if os.getppid() != parent_pid:  # the runner died before prctl took effect
            os._exit(1)


WORKER_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
"""BLAS thread settings that pool workers start with (each set to 1 unless the user set it)."""


class ProcessExecutor:
    """A local process pool of ``n_workers`` processes (default: the number of cores).

    Workers run one BLAS thread each (as loky does for joblib): with one worker per core,
    a multi-threaded BLAS only oversubscribes the cores, and the bootstrap's many small
    matrix products pay the threads' start-up and synchronisation on every call. The
    variables in :data:`WORKER_THREAD_VARIABLES` that the user has not set are set to 1 in
    this process's environment while the pool lives (spawned workers inherit it; numpy in
    this process has already read its own), and restored by :meth:`shutdown`.
    """

    name = "process"

    def __init__(self, n_workers: int | None = None) -> None:
        self.n_workers = n_workers or default_workers()
        self._set_variables = [v for v in WORKER_THREAD_VARIABLES if v not in os.environ]
        os.environ.update(dict.fromkeys(self._set_variables, "1"))
        self._pool = self._new_pool()

    def _new_pool(self) -> cf.ProcessPoolExecutor:
        """A pool of spawned workers that ignore Ctrl-C and die with this process."""
        return cf.ProcessPoolExecutor(
            max_workers=self.n_workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_init_worker,
            initargs=(os.getpid(),),
        )

    def recover(self, err: BaseException) -> bool:
        """After ``err`` from a future: if the pool broke (a worker died, e.g. killed by
        the OOM killer or a signal), replace it and return True; the caller resubmits
        the calls that were in flight, which the broken pool has lost."""
        if not isinstance(err, cf.process.BrokenProcessPool):
            return False
        self._pool.shutdown(wait=True, cancel_futures=True)
        self._pool = self._new_pool()
        return True

    def _restore_environment(self) -> None:
        """Unset the BLAS thread variables this executor set."""
        for variable in self._set_variables:
            os.environ.pop(variable, None)
        self._set_variables = []

    def submit(self, fn: Callable[[Any], Any], arg: Any) -> FutureLike:
        """Submit ``fn(arg)`` to the pool."""
        return self._pool.submit(fn, arg)

    def as_completed(self, futures: Iterable[FutureLike]) -> Iterator[FutureLike]:
        """Futures in completion order."""
        return cf.as_completed(list(futures))  # type: ignore[arg-type]

    def shutdown(self) -> None:
        """Stop the pool (pending calls are cancelled)."""
        self._pool.shutdown(wait=True, cancel_futures=True)
        self._restore_environment()

    def abort(self) -> None:
        """Stop now: cancel pending calls and terminate the workers (after an interrupt)."""
        # ProcessPoolExecutor has no public way to stop running calls before Python 3.14
        # (terminate_workers); its worker table is the documented-in-source _processes.
        for process in list(getattr(self._pool, "_processes", {}).values()):
            process.terminate()
        self._pool.shutdown(wait=True, cancel_futures=True)
        self._restore_environment()


class DaskExecutor:
    """Jobs on a Dask distributed cluster reached at ``address`` (``tcp://HOST:PORT``).

    Every wait has a limit: the connection and Dask's handshake ``timeout`` seconds, the
    first worker ``worker_timeout`` seconds, and during a run a cluster without any
    worker for ``worker_timeout`` seconds raises :class:`WorkersLost` (the jobs already
    stored stay; the same command resumes). Each worker is asked to run one BLAS thread,
    as pool workers do (a warning says so where that is not possible).
    """

    name = "dask"

    def __init__(
        self, address: str, *, timeout: float | None = None, worker_timeout: float | None = None
    ) -> None:
        timeout = DEFAULT_CONNECT_TIMEOUT if timeout is None else timeout
        self._timeout = timeout  # also bounds closing, when the scheduler has gone
        self.worker_timeout = DEFAULT_WORKER_TIMEOUT if worker_timeout is None else worker_timeout
        self.address = address
        try:
            import distributed
        except ImportError:  # pragma: no cover - depends on the installation
            raise SchedulerUnreachable(
                "a Dask scheduler needs Dask distributed: pip install 'rlci[cluster]'"
            ) from None
        from rlci.experiments._dask import OneBlasThread, probe

        probe(address, timeout)
        self._distributed = distributed
        self._submitted: list[FutureLike] = []
        try:
            self._client = distributed.Client(  # type: ignore[no-untyped-call]
                address, timeout=timeout, set_as_default=False
            )
        except (OSError, TimeoutError, ValueError) as err:
            reason = str(err).splitlines()[0] if str(err) else type(err).__name__
            raise SchedulerUnreachable(
                f"cannot reach the Dask scheduler at {address!r} within {timeout:g} s: {reason}"
            ) from None
        try:
            self._client.wait_for_workers(1, timeout=self.worker_timeout)
        except TimeoutError:
            self._client.close(timeout=self._timeout)  # type: ignore[no-untyped-call]
            raise SchedulerUnreachable(
                f"the Dask scheduler at {address!r} has had no workers for "
                f"{self.worker_timeout:g} s"
            ) from None
        self._client.register_plugin(OneBlasThread())
        self.n_workers = max(1, self._threads())

    def _threads(self) -> int:
        """Worker threads the cluster has now (0 if the scheduler cannot be asked)."""
        try:
            return int(sum(self._client.nthreads().values()))  # type: ignore[no-untyped-call]
        except Exception:  # the scheduler went away: as good as no workers
            return 0

    def submit(self, fn: Callable[[Any], Any], arg: Any) -> FutureLike:
        """Submit ``fn(arg)`` (``pure=False``: every submission runs)."""
        future: FutureLike = self._client.submit(fn, arg, pure=False)
        self._submitted.append(future)
        return future

    def as_completed(self, futures: Iterable[FutureLike]) -> Iterator[FutureLike]:
        """Futures in completion order; :class:`WorkersLost` after ``worker_timeout``
        seconds without any worker (a run would otherwise wait for ever)."""
        pending = list(futures)
        idle_since: float | None = None
        checked = time.monotonic()
        while pending:
            done = [future for future in pending if future.done()]  # type: ignore[attr-defined]
            if done:
                idle_since = None
                for future in done:
                    pending.remove(future)
                    yield future
                continue
            time.sleep(_DONE_POLL_SECONDS)
            now = time.monotonic()
            if now - checked < _POLL_SECONDS:
                continue
            checked = now
            if self._threads() > 0:
                idle_since = None
            elif idle_since is None:
                idle_since = now
            elif now - idle_since > self.worker_timeout:
                raise WorkersLost(
                    f"the Dask cluster at {self.address!r} has had no workers for "
                    f"{self.worker_timeout:g} s; {len(pending)} job(s) not run (the "
                    "finished ones are stored: run the same command again to resume)"
                )

    def shutdown(self) -> None:
        """Close the client (the cluster keeps running)."""
        self._client.close(timeout=self._timeout)  # type: ignore[no-untyped-call]

    def abort(self) -> None:
        """Cancel this client's pending and running futures, then close the client."""
        try:
            self._client.cancel(self._submitted, force=True)  # type: ignore[no-untyped-call]
        except Exception:  # a lost scheduler cannot cancel; closing is all that is left
            pass
        finally:
            self._submitted = []
            self._client.close(timeout=self._timeout)  # type: ignore[no-untyped-call]


def default_workers() -> int:
    """Number of cores available to this process."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def make_executor(*, workers: int | None = None, scheduler: str | None = None) -> Executor:
    """The executor for the CLI flags: Dask if ``scheduler``, serial if ``workers == 1``,
    else a process pool of ``workers`` (default: the number of cores).

    ``--workers 1`` runs in-process rather than in a one-process pool: the numbers are
    the same, start-up is faster and a debugger or traceback sees the job directly.
    """
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise ValueError(f"workers must be a positive integer; got {workers!r}")
    if scheduler is not None:
        if workers is not None:
            raise ValueError("give either workers or scheduler, not both")
        return DaskExecutor(scheduler)
    if workers == 1:
        return SerialExecutor()
    return ProcessExecutor(workers)
