"""The Dask side of :class:`~rlci.experiments.executors.DaskExecutor` (imports distributed).

Imported only when a Dask scheduler is used, and by Dask workers when they unpickle the
worker plugin, so the rest of rlci runs without the ``cluster`` extra.
"""

from __future__ import annotations

import asyncio
import warnings
from typing import Any

from distributed import WorkerPlugin

from rlci.experiments.errors import SchedulerUnreachable


class OneBlasThread(WorkerPlugin):
    """Dask worker plugin: one BLAS thread in every worker, present and future."""

    name = "rlci-one-blas-thread"

    def setup(self, worker: Any) -> None:
        """Limit the worker process's BLAS libraries to one thread (see :mod:`._blas`)."""
        from rlci.experiments._blas import limit_blas_threads

        if not limit_blas_threads(1):
            warnings.warn(
                f"Dask worker {worker.address}: no BLAS library found to limit to one "
                "thread; start workers with OPENBLAS_NUM_THREADS=1 (and OMP_NUM_THREADS=1)",
                RuntimeWarning,
                stacklevel=1,
            )

    def teardown(self, worker: Any) -> None:
        """Nothing to undo."""


async def _identity(address: str, timeout: float) -> Any:
    """What the server at ``address`` says it is (a Dask scheduler answers a dict)."""
    from distributed.comm.core import connect

    comm = await connect(address, timeout=timeout)  # type: ignore[no-untyped-call]
    try:
        await comm.write({"op": "identity", "reply": True})
        return await comm.read()
    finally:
        comm.abort()


def probe(address: str, timeout: float) -> None:
    """Refuse, within ``timeout`` seconds, an address where no Dask scheduler answers.

    ``distributed.Client`` waits without limit for a server that accepts the connection
    but never completes Dask's handshake (an HTTP server, a silent listener), and leaves
    a half-built client whose destructor prints a traceback for a malformed address; a
    bounded identity request first turns each of these into one clear error.
    """
    try:
        reply = asyncio.run(asyncio.wait_for(_identity(address, timeout), timeout + 1.0))
    except (ValueError, TypeError) as err:
        raise SchedulerUnreachable(
            f"{address!r} is not a Dask scheduler address (tcp://HOST:PORT): {err}"
        ) from None
    except TimeoutError:
        raise SchedulerUnreachable(
            f"no Dask scheduler answered at {address!r} within {timeout:g} s "
            "(is something else listening there?)"
        ) from None
    except (OSError, EOFError) as err:
        reason = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise SchedulerUnreachable(
            f"cannot reach the Dask scheduler at {address!r} within {timeout:g} s: {reason}"
        ) from None
    except Exception as err:  # the server answered, but not in Dask's protocol
        raise SchedulerUnreachable(
            f"{address!r} is not a Dask scheduler: {type(err).__name__}: {err}"
        ) from None
    if not isinstance(reply, dict) or reply.get("type") != "Scheduler":
        raise SchedulerUnreachable(f"{address!r} is not a Dask scheduler (it answered {reply!r})")
