"""The errors of where an experiment's jobs run, shared by the executors and the Dask side.

A module of their own so that :mod:`~rlci.experiments.executors` and
:mod:`~rlci.experiments._dask` (imported only where Dask is used) both raise them
without importing each other. Catch :class:`ClusterError` for all of them.
"""

from __future__ import annotations


class ClusterError(RuntimeError):
    """Where the jobs were to run went wrong (a scheduler, a cluster, the extra)."""


class SchedulerUnreachable(ClusterError):
    """No Dask scheduler answered, it has no workers, or the ``cluster`` extra is missing."""


class WorkersLost(ClusterError):
    """A Dask cluster had no worker for longer than its ``worker_timeout`` during a run."""
