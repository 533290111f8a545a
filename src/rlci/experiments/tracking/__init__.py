"""``tracking``: the paper's section 6.3 on ``rlci/MovingGoal-v1``.

Sarsa(lambda) with epsilon = 0 on the moving-goal task (-1 per step, +10 at the goal;
after 150 episodes the goal is teleported beyond its old place, on the same heading from
the start, and the old region still ends the episode but pays 0; see
:class:`rlci.envs.MovingGoalV1Env`): greedy with respect to the bootstrap upper
confidence bound, against greedy with optimistic initial values, beside a greedy control
and the change-detecting explorer. ``--set env=rlci/MovingGoal-v0`` runs the mirrored
room instead. The paper: the bootstrap explorer found the new goal in 70% of the runs,
optimistic initialisation never did. Sweep in :mod:`.sweep`, job in :mod:`.job`,
analysis in :mod:`.analysis`, figures in :mod:`.figures`.
"""

from rlci.experiments._rl_experiment import rl_experiment
from rlci.experiments.tracking import sweep
from rlci.experiments.tracking.analysis import analyse_tracking, tracking_verdict
from rlci.experiments.tracking.job import run_tracking_job
from rlci.experiments.tracking.sweep import LAST_EPISODES, MOVE_AFTER, POLICIES

TRACKING = rl_experiment(
    sweep,
    run_tracking_job,
    analyse_tracking,
    notes=f"Converged: more than half of the last {LAST_EPISODES} episodes end in the new goal.",
)
"""The tracking experiment: 6 settings x 30 runs x 250 episodes (quick: 6 x 170)."""

__all__ = [
    "MOVE_AFTER",
    "POLICIES",
    "TRACKING",
    "analyse_tracking",
    "run_tracking_job",
    "tracking_verdict",
]
