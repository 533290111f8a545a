"""rlci: honest confidence intervals on reinforcement-learning value estimates.

After White & White, "Interval Estimation for Reinforcement-Learning Algorithms in
Continuous-State Domains". The layers, each importing only those below it:

- :mod:`rlci.stats`: block-bootstrap and normal intervals, and the online estimators
  (global windows of weights, sparse per-weight histories); numpy and numba kernels.
- :mod:`rlci.envs`: the paper's tasks as Gymnasium environments.
- :mod:`rlci.features`: tile coding.
- :mod:`rlci.agents`: batched Sarsa(lambda), exploration policies, confidence-tuned lambda.
- :mod:`rlci.plotting`: figures of :mod:`rlci.stats` results and of stored runs (it imports
  only :mod:`rlci.stats`, and matplotlib when it draws).
- :mod:`rlci.experiments`: the paper's experiments, the runner, the results store, the report.

Importing :mod:`rlci` imports no layer: ``import rlci.stats`` loads neither Gymnasium nor
the environments (nor numba, until one of its names is used). It does register the
environments with Gymnasium, by string entry points that import no environment module:
at once if Gymnasium is already imported, else as soon as it is (a one-shot import hook,
:mod:`rlci._registration`). So ``import rlci`` then ``gymnasium.make("rlci/FlashingGoal-v0")``
works in either import order, as does ``gymnasium.make("rlci:rlci/FlashingGoal-v0")``
alone; ``import rlci.envs`` registers too.
"""

__version__ = "0.3.0"

from rlci._registration import register_with_gymnasium as _register_with_gymnasium

_register_with_gymnasium()

__all__ = ["__version__"]
