"""rlci: honest confidence intervals on reinforcement-learning value estimates.

After White & White, "Interval Estimation for Reinforcement-Learning Algorithms in
Continuous-State Domains". The layers, each importing only those below it:

- :mod:`rlci.stats`: block-bootstrap and normal intervals, and the online estimators
  (global windows of weights, sparse per-weight histories); pure numpy.
- :mod:`rlci.envs`: the paper's tasks as Gymnasium environments.
- :mod:`rlci.features`: tile coding.
- :mod:`rlci.agents`: batched Sarsa(lambda), exploration policies, confidence-tuned lambda.
- :mod:`rlci.plotting`: figures of :mod:`rlci.stats` results and of stored runs (it imports
  only :mod:`rlci.stats`, and matplotlib when it draws).
- :mod:`rlci.experiments`: the paper's experiments, the runner, the results store, the report.

Importing :mod:`rlci` registers the environments with Gymnasium (lazily, by entry point).
"""

__version__ = "0.3.0"

from rlci.envs._registration import register_envs as _register_envs

_register_envs()

__all__ = ["__version__"]
