"""``reference``: a seconds-long pure-numpy experiment with a closed-form answer.

It exercises the whole pipeline (runner, executors, store, report) without any RL: each
episode is a simple symmetric random walk on the integers started at 0 that ends when it
first reaches -b or +b. Its expected length is exactly b**2 (gambler's ruin, e.g.
Feller, *An Introduction to Probability Theory*, vol. 1, XIV.3), so the analysis has a
true value to compare with. ``rlci run reference`` is also a cheap way to check that a
Dask cluster or a process pool works. It is not part of ``rlci reproduce``.

Sweep and parameters in :mod:`.sweep`, job in :mod:`.job`, analysis and figure in
:mod:`.analysis`.
"""

from rlci.experiments.experiment import Experiment
from rlci.experiments.reference import sweep
from rlci.experiments.reference.analysis import analyse_reference
from rlci.experiments.reference.job import run_reference_job
from rlci.experiments.reference.sweep import check_reference_setting

REFERENCE = Experiment.from_sweep(
    sweep,
    job_fn=run_reference_job,
    analyse=analyse_reference,
    check_setting=check_reference_setting,
    in_reproduce=False,
    notes="Pipeline check with a closed-form truth; not from the paper.",
)
"""The reference experiment (2 settings x 30 runs x 200 episodes; quick: 6 x 50)."""

__all__ = ["REFERENCE", "analyse_reference", "check_reference_setting", "run_reference_job"]
