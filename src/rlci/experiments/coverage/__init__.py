"""``coverage``: how often each interval contains the truth.

The paper proves an o(n^-1/2) coverage error for its studentized interval but never
measures coverage. This experiment does, on processes whose target is known (AR(1)
with skewed innovations, one near the unit root, a settling mean, and two built so
that their lag-1 autocorrelation misjudges their persistence: a mean switching between
levels under noise and an ARMA(1,1)) and on real Sarsa(lambda) traces, for the paper's
moving-block-bootstrap intervals, the iid normal and HAC baselines, and the fixed-b HAC
interval rlci recommends (:func:`rlci.stats.fixed_b_interval`) with its AR(1) and AR(p)
sieve calibrations.

- :mod:`.sweep`: the settings (process x window length) and their check;
- :mod:`.processes`: the synthetic processes and their targets;
- :mod:`.traces`: Q_t(s, a) traces of Sarsa(lambda) on FlashingGoal;
- :mod:`.methods`: the compared intervals (``METHODS``) and ``RECOMMENDED``;
- :mod:`.job`: one job = every method's interval for a batch of replications;
- :mod:`.analysis`: coverage, tail misses and widths per cell; the verdict;
- :mod:`.figures`: the coverage figure;
- :mod:`.report`: the section's tables and prose (:func:`analyse_coverage`).
"""

from rlci.experiments.coverage import sweep
from rlci.experiments.coverage.analysis import CellResult, cell_results, goal_met
from rlci.experiments.coverage.job import run_coverage_job, setting_seed
from rlci.experiments.coverage.methods import METHODS, RECOMMENDED
from rlci.experiments.coverage.processes import PROCESSES, Draw, ar1, drift, drift_target
from rlci.experiments.coverage.report import analyse_coverage
from rlci.experiments.coverage.sweep import PROCESS_NAMES, WINDOW_LENGTHS, check_coverage_setting
from rlci.experiments.coverage.traces import sarsa_traces
from rlci.experiments.experiment import Experiment

COVERAGE = Experiment.from_sweep(
    sweep,
    job_fn=run_coverage_job,
    analyse=analyse_coverage,
    check_setting=check_coverage_setting,
    min_runs=2,  # the Sarsa target is a leave-one-out mean over the other replications
    notes="A run is one replication (one window and every method's interval); episodes "
    "is unused. Targets: 0 for AR(1), closed form for the settling mean, "
    "leave-one-out replication mean for the Sarsa traces.",
)
"""The coverage study: 8 processes x 4 window lengths x 2000 replications (quick: 200)."""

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
    "check_coverage_setting",
    "drift",
    "drift_target",
    "goal_met",
    "run_coverage_job",
    "sarsa_traces",
    "setting_seed",
]
