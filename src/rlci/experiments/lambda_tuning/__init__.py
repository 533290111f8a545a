"""``lambda``: the paper's section 6.2 (Figure 2) on ``rlci/PoleBalancing-v0``.

Sarsa(lambda) with lambda fixed or reset every step from confidence,
lambda = normalized(ucb) with ucb <- 0.9 ucb + 0.1 GetUpperConfidence(phi(s, a), theta,
alpha) (:class:`rlci.agents.ConfidenceLambda`; "normalized" is defined in
:mod:`rlci.agents.lambda_tuning`). Confidence only sets lambda; exploration is by the
optimistic initial values alone, as in the paper. Sweep in :mod:`.sweep`, job in
:mod:`.job`, analysis in :mod:`.analysis`, figures in :mod:`.figures`.
"""

from rlci.experiments._rl_experiment import rl_experiment
from rlci.experiments.lambda_tuning import sweep
from rlci.experiments.lambda_tuning.analysis import analyse_lambda, lambda_verdict
from rlci.experiments.lambda_tuning.job import run_lambda_job
from rlci.experiments.lambda_tuning.sweep import FIXED_LAMBDAS

LAMBDA = rl_experiment(
    sweep,
    run_lambda_job,
    analyse_lambda,
    notes=(
        "The paper does not say how many episodes; the full variant runs 50 "
        "(the line above gives this run's)."
    ),
)
"""The lambda experiment: 16 settings x 30 runs x 50 episodes (quick: 6 x 15)."""

__all__ = ["FIXED_LAMBDAS", "LAMBDA", "analyse_lambda", "lambda_verdict", "run_lambda_job"]
