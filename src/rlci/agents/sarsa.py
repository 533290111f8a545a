"""Batched linear Sarsa(lambda): R independent runs in one object, any Representation.

The learner is Sutton and Barto's (2018, section 12.7) for every run at once, run ``r`` on
row ``r``, composed from the pure rules of :mod:`rlci.agents.rules`:

    delta_t = r_{t+1} + gamma Q(s_{t+1}, a_{t+1}) - Q(s_t, a_t)      (Q(terminal, .) = 0)
    z <- trace update of the features of (s_t, a_t)                   (replacing or accumulating)
    theta <- theta + alpha' delta_t z
    z <- gamma lambda_t z                                             (lambda_t of section 12.8)

with Q(s, a) = theta_a . phi(s) and the traces cleared at the start of every episode.
The representation (:class:`rlci.features.Representation`) decides the arithmetic:

- tile coding (``kind == "sparse"``): phi is T binary tiles, alpha' = alpha / T (``alpha``
  is the step for a whole state, the convention of tile-coding code since Sutton's),
  traces are sparse (a step costs time proportional to the traced weights, never to the
  table size; traces below ``trace_cutoff`` are dropped), and ``clear_other_traces`` zeroes
  the other actions' traces of the visited tiles (Sutton and Barto 1998, Figure 8.8;
  Singh and Sutton 1996). Intervals are per weight (section 4.2): after each update every
  weight that changed (a non-zero trace and a non-zero TD error) is recorded with its new
  value into :class:`rlci.stats.SparseWeightEstimator`, and the bound of a pair is the sum
  over its T tiles of the per-weight bounds;
- dense features (``kind == "dense"``): phi(s) real, alpha' = alpha, accumulating traces only
  (the only kind defined for non-binary features), every weight starts at
  ``initial_value``, and intervals come from the window of whole weight vectors (section
  4.1, :class:`rlci.stats.GlobalWindowEstimator`): one push of every run's weights per
  batch step (a run that did not learn pushes its unchanged weights, a diverged run zeros).

Divergence: a run whose TD error or changed weights become non-finite is marked in
:attr:`SarsaLambda.diverged` and frozen (it never learns again and is no longer recorded
into the interval estimators); the other runs go on.

Randomness: run ``r`` (run id ``run_ids[r]``) draws everything from
``rlci._rng.run_seed_sequence(seed, run_ids[r])``, spawned into three streams: the
environment's seed (:meth:`SarsaLambda.env_seeds`), the policy's uniforms and the bootstrap's
resampling. Each run consumes its policy stream in fixed-size blocks, the same number of
uniforms every step, so run ``r``'s trajectory is the same whatever runs share the batch.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from rlci._typing import BoolArray, FloatArray, IntArray
from rlci.agents import _saving, persistence
from rlci.agents._linear import new_values
from rlci.agents._sarsa_args import TraceKind, actions_iv, rows_iv, sarsa_lambda_iv
from rlci.agents._sarsa_step import (
    build_bounds,
    choose_actions,
    distinct_bounds,
    learn,
    record_mode,
)
from rlci.agents._sarsa_types import AgentStep, Encoded, diverged_rows
from rlci.agents._streams import RunStreams, RunUniforms, run_streams
from rlci.agents.lambda_tuning import ConfidenceLambda
from rlci.agents.policies import EpsilonGreedy, Policy
from rlci.features import Representation, tile_coder_for

__all__ = [
    "AgentStep",
    "Encoded",
    "RunStreams",
    "SarsaLambda",
    "TraceKind",
    "diverged_rows",
    "run_streams",
]


class SarsaLambda:
    """Batched linear Sarsa(lambda) for ``n_runs`` independent runs (module docstring).

    Parameters
    ----------
    features : Representation
        :class:`rlci.features.TileCoder` (tile coding, per-weight intervals) or
        :class:`rlci.features.DenseFeatures` (dense features, global-window intervals), or
        any object with the members of :class:`rlci.features.Representation`.
    n_actions : int
        A, the number of discrete actions.
    n_runs : int, default 1
        R, independent runs on the leading axis (one per sub-env of a vector env).
    policy : Policy, default EpsilonGreedy(0.1)
        :class:`Greedy`, :class:`EpsilonGreedy`, :class:`Softmax`, :class:`Uniform`,
        :class:`NormalUCB` or :class:`BootstrapUCB` (see :mod:`rlci.agents.policies`).
    alpha : float, default 0.1
        Step size for a whole state; with tile coding each of the T weights moves by
        ``alpha / T``, with dense features ``alpha`` is the step size of every weight.
    lam : float in [0, 1] or ConfidenceLambda, default 0.9
        The trace decay lambda, fixed, or set every step from confidence (section 6.2).
    gamma : float in [0, 1], default 1.0
        Discount; :meth:`for_env` takes it from ``env.metadata["gamma"]``.
    traces : {"replacing", "accumulating"}, optional
        Default "replacing" for tile coding; dense features allow "accumulating" only.
    clear_other_traces : bool, default False
        With replacing traces, zero the other actions' traces of the visited tiles.
    trace_cutoff : float in [0, 1), default 0.01
        Tile coding: traces below this are dropped (Sutton's tile-coding Sarsa code used
        0.01). Unused by dense features, whose traces are dense.
    initial_value : float, default 0.0
        Q_0(s, a) for every (s, a) with tile coding: each weight starts at
        ``initial_value / T`` (optimistic initialisation when high), so it does not depend
        on T. With dense features every weight starts at ``initial_value``.
    seed : int, default 0
        Experiment seed; run ``r`` uses ``run_seed_sequence(seed, run_ids[r])``.
    run_ids : sequence of int, optional
        Global ids of the runs (default ``0 .. n_runs - 1``): a job holding runs 30..59
        passes ``range(30, 60)`` and gets exactly their streams.

    Attributes
    ----------
    weights : ndarray (R, A, d)
        theta, a view (do not write to it while training).
    diverged : ndarray of bool (R,)
        Runs whose weights became non-finite (frozen since).
    lam_t : ndarray (R,)
        The lambda used by each run's last update.
    restarts : ndarray of int64 (R,)
        How many times each run's change detector fired and its histories were forgotten
        (a UCB policy with ``restart``; see :class:`rlci.agents.RestartOnChange`).
    """

    def __init__(
        self,
        features: Representation,
        n_actions: int,
        *,
        n_runs: int = 1,
        policy: Policy = EpsilonGreedy(),  # noqa: B008 - frozen, immutable default
        alpha: float = 0.1,
        lam: float | ConfidenceLambda = 0.9,
        gamma: float = 1.0,
        traces: TraceKind | None = None,
        clear_other_traces: bool = False,
        trace_cutoff: float = 0.01,
        initial_value: float = 0.0,
        seed: int = 0,
        run_ids: Sequence[int] | None = None,
    ) -> None:
        args = sarsa_lambda_iv(
            features, n_actions, n_runs, policy, alpha, lam, gamma, traces,
            clear_other_traces, trace_cutoff, initial_value, seed, run_ids,
        )  # fmt: skip
        self.features = features
        self.policy: Policy = policy
        self.n_runs = args.n_runs
        self.n_actions = args.n_actions
        self.num_features = int(features.num_features)
        self.alpha = args.alpha
        self.gamma = args.gamma
        self.lam = args.lam
        self.traces = args.traces
        self.clear_other_traces = args.clear_other_traces
        self.trace_cutoff = args.trace_cutoff
        self.initial_value = args.initial_value
        self.seed = args.seed
        self.run_ids = args.run_ids
        streams = [run_streams(self.seed, i) for i in self.run_ids]
        self._env_seeds = [s.env_seed for s in streams]
        self._values = new_values(
            features, self.n_runs, self.n_actions, alpha=self.alpha,
            initial_value=self.initial_value, traces=self.traces,
            clear_other_traces=self.clear_other_traces, trace_cutoff=self.trace_cutoff,
        )  # fmt: skip
        self.weights: FloatArray = self._values.weights
        self._uniforms = RunUniforms([s.policy for s in streams], block=1024)
        self._k = policy.uniforms_per_step(self.n_actions)
        self._policy_params = policy.kernel_params()
        self.diverged: BoolArray = np.zeros(self.n_runs, dtype=bool)
        self.restarts: npt.NDArray[np.int64] = np.zeros(self.n_runs, dtype=np.int64)
        self.lam_t: FloatArray = np.full(
            self.n_runs, self.lam if isinstance(self.lam, float) else np.nan
        )
        self._ucb_bar: FloatArray = np.full(self.n_runs, np.nan)
        self._center_bar: FloatArray = np.full(self.n_runs, np.nan)
        self._policy_bounds, self._lambda_bounds = build_bounds(
            self._values, policy, self.lam, [s.bootstrap for s in streams]
        )
        self._record_mode = record_mode(distinct_bounds(self._policy_bounds, self._lambda_bounds))

    @classmethod
    def for_env(
        cls,
        env: Any,
        *,
        num_tilings: int = 8,
        tiles_per_dim: int | Sequence[int] = 8,
        table_size: int = 4096,
        wrap: Sequence[bool] | None = None,
        gamma: float | None = None,
        bounds: tuple[npt.ArrayLike, npt.ArrayLike] | None = None,
        **kwargs: Any,
    ) -> SarsaLambda:
        """A tile-coding agent for a Gymnasium env (Box observations, Discrete actions).

        The tile coder covers ``bounds`` = (low, high), one value per observation dimension,
        when given, else :func:`rlci.features.tiling_bounds` of ``env`` (its
        ``metadata["tiling_bounds"]`` or its finite Box; an unbounded Box, as CartPole's,
        needs ``bounds``, and observations outside them are clipped); ``gamma`` defaults to
        ``env.metadata["gamma"]`` (1.0 if absent); ``n_runs`` defaults to the vector env's
        ``num_envs`` (1 for a single env). Other keywords go to :class:`SarsaLambda`.
        """
        space = getattr(env, "single_action_space", None) or getattr(env, "action_space", None)
        if space is None or not hasattr(space, "n"):
            raise TypeError(f"env must have a Discrete action space; got {space!r}")
        coder = tile_coder_for(
            env,
            num_tilings=num_tilings,
            tiles_per_dim=tiles_per_dim,
            table_size=table_size,
            wrap=wrap,
            bounds=bounds,
        )
        if gamma is None:
            gamma = float((getattr(env, "metadata", None) or {}).get("gamma", 1.0))
        kwargs.setdefault("n_runs", int(getattr(env, "num_envs", 1)))
        return cls(coder, int(space.n), gamma=gamma, **kwargs)

    # ------------------------------------------------------------------ saving

    def settings(self) -> dict[str, Any]:
        """The constructor's arguments as JSON-able data (the header of :meth:`save`)."""
        return _saving.settings_of(self)

    def save(self, path: str | Path) -> Path:
        """Save the agent to ``path`` (``.npz`` added if missing); returns the path written.

        The file (:mod:`rlci.agents.persistence`) holds the settings (JSON) and every
        piece of state: weights, traces, the estimators' histories, cached bounds and plans,
        and every random stream's state, so ``SarsaLambda.load(path)`` continues training
        exactly as this agent would. Nothing is pickled.
        """
        return persistence.write(path, self.settings(), _saving.state_of(self))

    @classmethod
    def load(cls, path: str | Path, *, features: Representation | None = None) -> SarsaLambda:
        """The agent :meth:`save` wrote to ``path``.

        A tile coder is rebuilt from the file; any other representation (dense features
        hold a Python function, which is not saved) must be passed as ``features``, with
        the saved kind and number of features.
        """
        settings, state = persistence.read(path)
        agent = cls(
            _saving.features_from(settings["features"], features),
            **_saving.constructor_arguments(settings),
        )
        _saving.restore(agent, state)
        return agent

    def __repr__(self) -> str:
        return (
            f"SarsaLambda(n_runs={self.n_runs}, n_actions={self.n_actions}, "
            f"policy={self.policy!r}, alpha={self.alpha}, lam={self.lam!r}, "
            f"gamma={self.gamma}, traces={self.traces!r}, features={self.features!r})"
        )

    def env_seeds(self) -> list[int]:
        """Each run's environment seed, for ``env.reset(seed=agent.env_seeds())``."""
        return list(self._env_seeds)

    @property
    def policy_estimator(self) -> Any:
        """The UCB policy's interval estimator (None for other policies), for inspection."""
        return None if self._policy_bounds is None else self._policy_bounds.estimator

    @property
    def lambda_estimator(self) -> Any:
        """Confidence-tuned lambda's interval estimator (None for a fixed lambda); the policy's
        when both use the same interval settings."""
        return None if self._lambda_bounds is None else self._lambda_bounds.estimator

    # ------------------------------------------------------------------ observations

    def encode(self, obs: npt.ArrayLike | Encoded) -> Encoded:
        """Observations (R, D), one row per run, as the representation encodes them."""
        if isinstance(obs, Encoded):
            if obs.representation is not self.features:
                raise ValueError("obs was encoded by another agent's representation")
            return obs
        rep = self.features.encode(obs)
        if rep.ndim < 1 or rep.shape[0] != self.n_runs:
            raise ValueError(
                f"obs must have one row per run ({self.n_runs}); got {rep.shape[0]} rows"
            )
        return Encoded(rep, self.features)

    def tiles(self, obs: npt.ArrayLike) -> IntArray:
        """Active tiles (R, T) of observations (R, D) (tile coding only)."""
        if self.features.kind != "sparse":
            raise TypeError(
                f"tiles needs a tile coding; the agent's features are {self.features!r}"
            )
        tiles: IntArray = self.encode(obs).features
        return tiles

    def q_values(self, obs: npt.ArrayLike | Encoded) -> FloatArray:
        """Q(s, a) for every run and action, (R, A)."""
        return self._values.q_all(self.encode(obs).features)

    def upper_bounds(self, obs: npt.ArrayLike | Encoded) -> FloatArray:
        """The policy's upper confidence bounds ucb(s, a) (R, A) (UCB policies only)."""
        if self._policy_bounds is None:
            raise ValueError(f"upper_bounds needs a UCB policy; the agent's is {self.policy!r}")
        return self._policy_bounds.upper_all(self.encode(obs).features, None)

    def eligibility_traces(self) -> FloatArray:
        """The current traces as a dense copy (R, A, d) (for inspection and tests)."""
        return self._values.dense_traces()

    def n_traced(self) -> IntArray:
        """How many weights of each run carry a (non-dropped) trace, (R,)."""
        return self._values.n_traced()

    # ------------------------------------------------------------------ acting

    def act(self, obs: npt.ArrayLike | Encoded, *, runs: npt.ArrayLike | None = None) -> IntArray:
        """Actions (R,) of the exploration policy in observations (R, D); no learning.

        ``runs`` (a mask (R,) or indices, default all): the runs whose actions matter. The
        bounds of the other runs (finished runs idling in a vector env) need not be
        computed: their values are 0, as for diverged runs. Every run consumes the same
        number of its uniforms on every call, so the actions of ``runs`` are those of a
        call without ``runs``. A run whose values (Q, or the policy's upper bounds) are
        broken (:func:`diverged_rows`) is marked diverged and frozen here.
        """
        encoded = self.encode(obs).features
        actions, _ = choose_actions(
            self, encoded, None if runs is None else rows_iv(runs, self.n_runs)
        )
        return actions

    # ------------------------------------------------------------------ learning

    def begin_episode(self, runs: npt.ArrayLike | None = None) -> None:
        """Clear the traces of ``runs`` (a bool mask (R,) or indices; default all)."""
        self._values.clear(rows_iv(runs, self.n_runs))

    def update(
        self,
        obs_t: npt.ArrayLike | Encoded,
        a_t: npt.ArrayLike,
        r_tp1: npt.ArrayLike,
        obs_tp1: npt.ArrayLike | Encoded,
        a_tp1: npt.ArrayLike,
        terminated: npt.ArrayLike,
        *,
        runs: npt.ArrayLike | None = None,
    ) -> BoolArray:
        """One Sarsa(lambda) step for the transitions (s_t, a_t, r_{t+1}, s_{t+1}, a_{t+1}).

        Arrays have one row per run; ``terminated`` (R,) marks s_{t+1} terminal (then
        Q(s_{t+1}, .) = 0; after the update call :meth:`begin_episode` for those runs).
        A truncated (time-limit) step is *not* terminal: it bootstraps from Q(s_{t+1}, a_{t+1}).
        Only ``runs`` learn (mask or indices; default all); diverged runs never do.
        Returns the mask (R,) of runs that diverged in this update (:func:`diverged_rows`).
        """
        return learn(
            self,
            self.encode(obs_t).features,
            actions_iv(a_t, "a_t", self.n_runs, self.n_actions),
            np.asarray(r_tp1, dtype=np.float64).reshape(self.n_runs),
            self.encode(obs_tp1).features,
            actions_iv(a_tp1, "a_tp1", self.n_runs, self.n_actions),
            np.asarray(terminated, dtype=bool).reshape(self.n_runs),
            rows_iv(runs, self.n_runs),
        )

    def step(
        self,
        obs_t: npt.ArrayLike | Encoded,
        a_t: npt.ArrayLike,
        r_tp1: npt.ArrayLike,
        obs_tp1: npt.ArrayLike | Encoded,
        terminated: npt.ArrayLike,
        *,
        learning: npt.ArrayLike | None = None,
        acting: npt.ArrayLike | None = None,
    ) -> AgentStep:
        """Choose a_{t+1} in s_{t+1}, then learn from (s_t, a_t, r_{t+1}, s_{t+1}, a_{t+1}).

        :meth:`act` (``runs=acting``) followed by :meth:`update` (``runs=learning``): the
        on-policy step of Sarsa, with a_{t+1} chosen before the weights move. ``learning``
        (default all) are the runs whose transition is real (not an autoreset step);
        ``acting`` (default all) the runs whose a_{t+1} matters (not finished runs).
        """
        encoded_tp1 = self.encode(obs_tp1)
        rows = None if acting is None else rows_iv(acting, self.n_runs)
        a_tp1, diverged = choose_actions(self, encoded_tp1.features, rows)
        diverged |= self.update(obs_t, a_t, r_tp1, encoded_tp1, a_tp1, terminated, runs=learning)
        return AgentStep(a_tp1, diverged)
