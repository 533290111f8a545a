"""``classic``: the paper's explorers on Gymnasium's MountainCar-v0, Acrobot-v1, CartPole-v1.

Beyond the paper: does bootstrap-UCB exploration beat epsilon-greedy, softmax, optimistic
initialisation and normal-interval UCB on the continuous-state control tasks
researchers use, and at what cost in time? Tasks and tile codings in :mod:`.tasks`,
the sweep in :mod:`.sweep`, the job in :mod:`.job`, the analysis (definitions of mean
and final return, the verdict rule) in :mod:`.analysis`, what it computes per policy and
task in :mod:`.types`, figures in :mod:`.figures`.

Budget. ``rlci reproduce`` must stay under 20 minutes on a 2-core machine with the
paper's experiments beside this one, which leaves this one about 6-7 minutes of wall
time on 2 workers: about 800 worker-seconds. A job's cost is its runs times its env
steps per run over the policy's env steps per second. Measured on this machine in CPU
seconds per job of 15 runs at the full episode counts (under a load of 12-16 on its 2
cores, which inflates CPU time by about 1.4: the same Mountain Car epsilon-greedy job
ran 21,900 env steps/s at load 4 and 15,400 at load 14):

- Mountain Car, 50 episodes (about 10,000 steps a run): epsilon-greedy, softmax and
  greedy about 9.5 s; normal UCB 17 s (8,700 steps/s); bootstrap UCB (ideal) about
  44 s (3,400 steps/s). 7 x 2 x 9.5 + 2 x 2 x 17 + 2 x 2 x 44 = 377 s.
- Acrobot, 10 episodes (3,400 steps a run when learning, 5,000 at the time limit):
  epsilon-greedy and the like about 11 s (4,500 steps/s); normal UCB 36 s (2,100
  steps/s); bootstrap UCB 83 s (900 steps/s). 7 x 2 x 11 + 2 x 2 x 36 + 2 x 2 x 83 =
  630 s.
- CartPole, 50 episodes (the cost grows with the return: up to 25,000 steps a run):
  optimistic initialisation 15 s, softmax 11 s, epsilon-greedy about 4 s, normal UCB
  5 s, bootstrap UCB about 11 s. About 190 s.

About 1,200 worker-seconds under that load, 10 minutes on 2 workers; about 850
(7 minutes) at the load-free speed. Acrobot is half of it: Gymnasium's Python
Runge-Kutta step and 48 active tiles per state, each a traced weight and a per-weight
bound. ``--quick`` (2 runs, 5/1/5 episodes) runs each setting in seconds.
"""

from rlci.experiments._rl_experiment import rl_experiment
from rlci.experiments.classic import sweep
from rlci.experiments.classic.analysis import analyse_classic, classic_verdict, task_verdict
from rlci.experiments.classic.job import run_classic_job
from rlci.experiments.classic.sweep import POLICIES

CLASSIC = rl_experiment(
    sweep,
    run_classic_job,
    analyse_classic,
    notes=(
        "Best setting per policy: highest mean return over all episodes; final return: "
        "mean of the last 10% of episodes."
    ),
)
"""The classic experiment: 33 settings x 30 runs (quick: 3 runs)."""

__all__ = [
    "CLASSIC",
    "POLICIES",
    "analyse_classic",
    "classic_verdict",
    "run_classic_job",
    "task_verdict",
]
