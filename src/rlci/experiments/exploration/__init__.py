"""``exploration``: the paper's section 6.1 (Figure 1) on ``rlci/FlashingGoal-v0``.

Five exploration policies for Sarsa(lambda) with tile coding, each over a small sweep
(:mod:`.sweep`); one job trains a batch of runs (:mod:`.job`); the analysis shows each
policy at its best setting (:mod:`.analysis`) with Figures 1a and 1b (:mod:`.figures`).
"""

from rlci.experiments._rl_experiment import rl_experiment
from rlci.experiments.exploration import sweep
from rlci.experiments.exploration.analysis import analyse_exploration, exploration_verdict
from rlci.experiments.exploration.job import run_exploration_job
from rlci.experiments.exploration.sweep import POLICIES, SWEEPS

EXPLORATION = rl_experiment(
    sweep,
    run_exploration_job,
    analyse_exploration,
    notes="Best setting per policy: highest mean cumulative reward.",
)
"""The exploration experiment: 20 settings x 30 runs x 200 episodes (quick: 6 x 60)."""

__all__ = [
    "EXPLORATION",
    "POLICIES",
    "SWEEPS",
    "analyse_exploration",
    "exploration_verdict",
    "run_exploration_job",
]
