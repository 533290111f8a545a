"""The coverage study: how often each interval contains the truth.

The paper proves an o(n^-1/2) coverage error for its studentized interval but never
measures coverage. This experiment does, on processes whose target is known (AR(1)
with skewed innovations, a settling mean) and on real Sarsa(lambda) traces, for the
paper's moving-block-bootstrap intervals, the iid normal and HAC baselines, and the
fixed-b HAC interval rlci recommends (:func:`rlci.stats.fixed_b_interval`).

- :mod:`.processes`: the synthetic processes and their targets;
- :mod:`.traces`: Q_t(s, a) traces of Sarsa(lambda) on FlashingGoal;
- :mod:`.methods`: the compared intervals (``METHODS``) and ``RECOMMENDED``;
- :mod:`.experiment`: jobs, analysis, figure and the ``COVERAGE`` experiment.
"""

from rlci.experiments.coverage.experiment import (
    COVERAGE,
    PROCESS_NAMES,
    WINDOW_LENGTHS,
    CellResult,
    analyse_coverage,
    cell_results,
    run_coverage_job,
)
from rlci.experiments.coverage.methods import METHODS, RECOMMENDED
from rlci.experiments.coverage.processes import PROCESSES, Draw, ar1, drift, drift_target
from rlci.experiments.coverage.traces import sarsa_traces

__all__ = [
    "COVERAGE",
    "METHODS",
    "PROCESSES",
    "PROCESS_NAMES",
    "RECOMMENDED",
    "WINDOW_LENGTHS",
    "CellResult",
    "Draw",
    "analyse_coverage",
    "ar1",
    "cell_results",
    "drift",
    "drift_target",
    "run_coverage_job",
    "sarsa_traces",
]
