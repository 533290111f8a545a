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
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, NamedTuple, TypeAlias

import numpy as np
import numpy.typing as npt

from rlci._typing import BoolArray, FloatArray, IntArray
from rlci._validation import (
    check_bool,
    check_choice,
    check_int,
    check_probability,
    check_real,
    show,
)
from rlci.agents import persistence
from rlci.agents._bounds import GlobalWindowBounds, PerWeightBounds, new_bounds
from rlci.agents._kernels import RECORD_CHANGES, RECORD_NONE, RECORD_VISITS, choose
from rlci.agents._linear import DenseValues, SparseLearned, SparseValues, new_values
from rlci.agents._streams import RunStreams, RunUniforms, run_streams
from rlci.agents.lambda_tuning import ConfidenceLambda, tuned_lambda
from rlci.agents.policies import (
    POLICY_CLASSES,
    BootstrapUCB,
    EpsilonGreedy,
    NormalUCB,
    Policy,
)
from rlci.agents.rules import sarsa_td_error
from rlci.features import Representation, TileCoder, tile_coder_for

__all__ = ["AgentStep", "Encoded", "RunStreams", "SarsaLambda", "diverged_rows", "run_streams"]

TraceKind: TypeAlias = Literal["replacing", "accumulating"]
_POLICY_TYPES = POLICY_CLASSES
_TRACE_KINDS: dict[str, tuple[TraceKind, ...]] = {
    "sparse": ("replacing", "accumulating"),
    "dense": ("accumulating",),
}
"""The trace kinds each representation kind defines (the first is the default)."""


@dataclass(frozen=True)
class _Args:
    """Validated constructor arguments of :class:`SarsaLambda`."""

    n_actions: int
    n_runs: int
    alpha: float
    gamma: float
    lam: float | ConfidenceLambda
    traces: TraceKind
    clear_other_traces: bool
    trace_cutoff: float
    initial_value: float
    seed: int
    run_ids: tuple[int, ...]


def _run_ids_iv(run_ids: Any, n_runs: int) -> tuple[int, ...]:
    """``n_runs`` distinct non-negative ints (default ``0 .. n_runs - 1``)."""
    if run_ids is None:
        return tuple(range(n_runs))
    ids = tuple(check_int(i, "run_ids entries", minimum=0) for i in run_ids)
    if len(ids) != n_runs:
        raise ValueError(f"run_ids must hold n_runs={n_runs} non-negative ints; got {run_ids!r}")
    if len(set(ids)) != len(ids):
        raise ValueError(f"run_ids must be distinct; got {run_ids!r}")
    return ids


def _sarsa_lambda_iv(
    features: Any,
    n_actions: Any,
    n_runs: Any,
    policy: Any,
    alpha: Any,
    lam: Any,
    gamma: Any,
    traces: Any,
    clear_other_traces: Any,
    trace_cutoff: Any,
    initial_value: Any,
    seed: Any,
    run_ids: Any,
) -> _Args:
    """Validate the arguments of :class:`SarsaLambda`."""
    if not isinstance(features, Representation) or features.kind not in _TRACE_KINDS:
        raise TypeError(
            f"features must be a rlci.features.Representation (a TileCoder or "
            f"DenseFeatures); got {show(features)}"
        )
    n_actions_i = check_int(n_actions, "n_actions", minimum=1)
    n_runs_i = check_int(n_runs, "n_runs", minimum=1)
    seed_i = check_int(seed, "seed", minimum=0)
    if not isinstance(policy, _POLICY_TYPES):
        raise TypeError(
            f"policy must be one of {[t.__name__ for t in _POLICY_TYPES]}; got {show(policy)}"
        )
    kinds = _TRACE_KINDS[features.kind]
    traces_v = kinds[0] if traces is None else check_choice(traces, "traces", kinds)
    clear = check_bool(clear_other_traces, "clear_other_traces")
    if clear and traces_v != "replacing":
        raise ValueError(f"clear_other_traces needs traces='replacing'; got traces={traces_v!r}")
    lam_v = lam if isinstance(lam, ConfidenceLambda) else check_probability(lam, "lam")
    return _Args(
        n_actions=n_actions_i,
        n_runs=n_runs_i,
        alpha=check_real(alpha, "alpha", low=0.0, low_open=True),
        gamma=check_probability(gamma, "gamma"),
        lam=lam_v,
        traces=traces_v,
        clear_other_traces=clear,
        trace_cutoff=check_real(trace_cutoff, "trace_cutoff", low=0.0, high=1.0, high_open=True),
        initial_value=check_real(initial_value, "initial_value"),
        seed=seed_i,
        run_ids=_run_ids_iv(run_ids, n_runs_i),
    )


@dataclass(frozen=True, eq=False)
class Encoded:
    """Observations of all R runs as an agent's representation encodes them.

    From :meth:`SarsaLambda.encode`; every method that takes observations also takes an
    ``Encoded`` of the same agent, so a loop encodes each observation once.
    """

    features: npt.NDArray[Any]
    """Active tile indices (R, T) (sparse representations) or phi(s) (R, d) (dense)."""
    representation: Representation
    """The representation that encoded them (the agent's ``features``)."""


class AgentStep(NamedTuple):
    """What :meth:`SarsaLambda.step` returns."""

    actions: IntArray
    """a_{t+1} (R,), chosen in s_{t+1}."""
    diverged: BoolArray
    """The runs (R,) that diverged in this step's update."""


def diverged_rows(finite: Sequence[FloatArray] = (), upper: Sequence[FloatArray] = ()) -> BoolArray:
    """The rows that diverged, given the values a run learns or acts on (each (n, ...)).

    The one definition of divergence for the agent: a TD error, a Q value, a moved weight or
    an interval centre that is not finite (``finite``), or an upper confidence bound that is
    NaN or -inf (``upper``). An upper bound of +inf is no divergence: it is the bound of a
    weight with too little history (``unvisited="inf"``), which the policy explores.
    A diverged run is frozen: it never learns or records into an estimator again.
    """
    if not finite and not upper:
        raise ValueError("diverged_rows needs at least one array")
    n = (finite or upper)[0].shape[0]
    bad: BoolArray = np.zeros(n, dtype=bool)
    for values in finite:
        bad |= ~np.isfinite(values).all(axis=tuple(range(1, values.ndim)))
    for values in upper:
        broken = np.isnan(values) | (values == -np.inf)
        bad |= broken.any(axis=tuple(range(1, values.ndim)))
    return bad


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
        args = _sarsa_lambda_iv(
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
        self._policy_bounds, self._lambda_bounds = self._build_bounds(
            [s.bootstrap for s in streams]
        )
        histories = {b.history for b in self._distinct_bounds() if isinstance(b, PerWeightBounds)}
        self._record_mode = (
            RECORD_NONE if not histories else RECORD_VISITS if histories == {"visits"}
            else RECORD_CHANGES
        )  # fmt: skip

    def _build_bounds(
        self, generators: list[np.random.Generator]
    ) -> tuple[
        PerWeightBounds | GlobalWindowBounds | None, PerWeightBounds | GlobalWindowBounds | None
    ]:
        """Bounds for the UCB policy and for confidence-tuned lambda (shared if equal)."""
        policy = self.policy
        policy_settings = policy if isinstance(policy, (BootstrapUCB, NormalUCB)) else None
        lam_settings = self.lam.interval if isinstance(self.lam, ConfidenceLambda) else None
        policy_bounds = lam_bounds = None
        if policy_settings is not None:
            policy_bounds = new_bounds(self._values, policy_settings, generators)
        if lam_settings is not None:
            if lam_settings == policy_settings:
                lam_bounds = policy_bounds
            else:
                # A second estimator needs its own per-run streams: spawn them from each
                # run's bootstrap generator (deterministic, per run).
                second = generators
                if policy_bounds is not None:
                    second = [g.spawn(1)[0] for g in generators]
                lam_bounds = new_bounds(self._values, lam_settings, second)
        return policy_bounds, lam_bounds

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
        features = self.features
        if isinstance(features, TileCoder):
            feature_settings: dict[str, Any] = {
                "type": "TileCoder",
                "low": features.low.tolist(),
                "high": features.high.tolist(),
                "num_tilings": features.num_tilings,
                "tiles_per_dim": list(features.tiles_per_dim),
                "table_size": features.table_size,
                "wrap": list(features.wrap),
            }
        else:
            feature_settings = {
                "type": type(features).__name__,
                "kind": features.kind,
                "num_features": int(features.num_features),
            }
        return {
            "features": feature_settings,
            "n_actions": self.n_actions,
            "n_runs": self.n_runs,
            "policy": persistence.policy_to_json(self.policy),
            "alpha": self.alpha,
            "lam": persistence.lam_to_json(self.lam),
            "gamma": self.gamma,
            "traces": self.traces,
            "clear_other_traces": self.clear_other_traces,
            "trace_cutoff": self.trace_cutoff,
            "initial_value": self.initial_value,
            "seed": self.seed,
            "run_ids": list(self.run_ids),
        }

    def save(self, path: str | Path) -> Path:
        """Save the agent to ``path`` (``.npz`` added if missing); returns the path written.

        The file (:mod:`rlci.agents.persistence`) holds the settings (JSON) and every
        piece of state: weights, traces, the estimators' histories, cached bounds and plans,
        and every random stream's state, so ``SarsaLambda.load(path)`` continues training
        exactly as this agent would. Nothing is pickled.
        """
        state: dict[str, Any] = {
            "values": self._values.state(),
            "uniforms": self._uniforms.state(),
            "diverged": self.diverged.copy(),
            "lam_t": self.lam_t.copy(),
            "restarts": self.restarts.copy(),
            "ucb_bar": self._ucb_bar.copy(),
            "center_bar": self._center_bar.copy(),
        }
        if self._policy_bounds is not None:
            state["policy_estimator"] = self._policy_bounds.estimator.state()
        if self._lambda_bounds is not None and self._lambda_bounds is not self._policy_bounds:
            state["lambda_estimator"] = self._lambda_bounds.estimator.state()
        return persistence.write(path, self.settings(), state)

    @classmethod
    def load(cls, path: str | Path, *, features: Representation | None = None) -> SarsaLambda:
        """The agent :meth:`save` wrote to ``path``.

        A tile coder is rebuilt from the file; any other representation (dense features
        hold a Python function, which is not saved) must be passed as ``features``, with
        the saved kind and number of features.
        """
        settings, state = persistence.read(path)
        saved = settings["features"]
        if features is None:
            if saved["type"] != "TileCoder":
                raise TypeError(
                    f"the saved agent's features are a {saved['type']}, which is not saved; "
                    f"pass them again: SarsaLambda.load(path, features=...)"
                )
            features = TileCoder(
                saved["low"], saved["high"], num_tilings=saved["num_tilings"],
                tiles_per_dim=saved["tiles_per_dim"], table_size=saved["table_size"],
                wrap=saved["wrap"],
            )  # fmt: skip
        elif saved["type"] != "TileCoder" and (
            features.kind != saved["kind"] or features.num_features != saved["num_features"]
        ):
            raise ValueError(
                f"features must be of kind {saved['kind']!r} with {saved['num_features']} "
                f"features, as saved; got kind {features.kind!r}, {features.num_features}"
            )
        agent = cls(
            features,
            settings["n_actions"],
            n_runs=settings["n_runs"],
            policy=persistence.policy_from_json(settings["policy"]),
            alpha=settings["alpha"],
            lam=persistence.lam_from_json(settings["lam"]),
            gamma=settings["gamma"],
            traces=settings["traces"],
            clear_other_traces=settings["clear_other_traces"],
            trace_cutoff=settings["trace_cutoff"],
            initial_value=settings["initial_value"],
            seed=settings["seed"],
            run_ids=settings["run_ids"],
        )
        agent._restore(state)
        return agent

    def _restore(self, state: dict[str, Any]) -> None:
        """Set the state :meth:`save` stored into an agent built with the same settings."""
        self._values.set_state(state["values"])
        self._uniforms.set_state(state["uniforms"])
        self.diverged[...] = np.asarray(state["diverged"], dtype=bool)
        self.lam_t[...] = state["lam_t"]
        if "restarts" in state:  # files written before change detection have none
            self.restarts[...] = state["restarts"]
        self._ucb_bar[...] = state["ucb_bar"]
        self._center_bar[...] = state["center_bar"]
        if self._policy_bounds is not None:
            self._policy_bounds.estimator.set_state(state["policy_estimator"])
        if self._lambda_bounds is not None and self._lambda_bounds is not self._policy_bounds:
            self._lambda_bounds.estimator.set_state(state["lambda_estimator"])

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
        actions, _ = self._act(encoded, None if runs is None else self._rows(runs))
        return actions

    def _act(self, encoded: npt.NDArray[Any], rows: IntArray | None) -> tuple[IntArray, BoolArray]:
        """Actions (R,) and the runs that diverged on the values they act on (R,)."""
        checked = ~self.diverged
        if rows is not None:
            acting = np.zeros(self.n_runs, dtype=bool)
            acting[rows] = True
            checked &= acting
        if self._policy_bounds is None:
            values = self._values.q_all(encoded)
        else:
            queried = None if rows is None else np.flatnonzero(checked)
            values = self._policy_bounds.upper_all(encoded, queried)
        actions = np.empty(self.n_runs, dtype=np.intp)
        newly = np.empty(self.n_runs, dtype=bool)
        choose(
            self.policy.code, self._policy_params, np.ascontiguousarray(values, dtype=np.float64),
            checked, self._policy_bounds is not None, self._uniforms.take(self._k),
            self.diverged, actions, newly,
        )  # fmt: skip
        return actions, newly

    # ------------------------------------------------------------------ learning

    def begin_episode(self, runs: npt.ArrayLike | None = None) -> None:
        """Clear the traces of ``runs`` (a bool mask (R,) or indices; default all)."""
        self._values.clear(self._rows(runs))

    def _rows(self, runs: npt.ArrayLike | None) -> IntArray:
        """Sorted run indices from None (all), a bool mask (R,) or indices."""
        if runs is None:
            return np.arange(self.n_runs, dtype=np.intp)
        array = np.asarray(runs)
        if array.dtype == bool:
            if array.shape != (self.n_runs,):
                raise ValueError(
                    f"runs as a mask must have shape ({self.n_runs},); got {array.shape}"
                )
            return np.flatnonzero(array)
        if array.size and (array.min() < 0 or array.max() >= self.n_runs):
            raise ValueError(f"runs must be in [0, {self.n_runs}); got {runs!r}")
        return np.unique(array.astype(np.intp).ravel())

    def _actions_iv(self, actions: npt.ArrayLike, name: str) -> IntArray:
        """One action index per run, each in [0, A)."""
        raw = np.asarray(actions)
        if raw.dtype.kind not in "iu":
            raise TypeError(f"{name} must hold integer action indices; got {show(actions)}")
        array = raw.astype(np.intp, copy=False).reshape(self.n_runs)
        if array.min() < 0 or array.max() >= self.n_actions:
            raise ValueError(f"{name} must be in [0, {self.n_actions}); got {show(actions)}")
        return array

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
        return self._learn(
            self.encode(obs_t).features,
            self._actions_iv(a_t, "a_t"),
            np.asarray(r_tp1, dtype=np.float64).reshape(self.n_runs),
            self.encode(obs_tp1).features,
            self._actions_iv(a_tp1, "a_tp1"),
            np.asarray(terminated, dtype=bool).reshape(self.n_runs),
            self._rows(runs),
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
        rows = None if acting is None else self._rows(acting)
        a_tp1, diverged = self._act(encoded_tp1.features, rows)
        diverged |= self.update(obs_t, a_t, r_tp1, encoded_tp1, a_tp1, terminated, runs=learning)
        return AgentStep(a_tp1, diverged)

    def _learn(
        self,
        encoded_t: npt.NDArray[Any],
        a_t: IntArray,
        r_tp1: FloatArray,
        encoded_tp1: npt.NDArray[Any],
        a_tp1: IntArray,
        terminated: BoolArray,
        rows: IntArray,
    ) -> BoolArray:
        """TD error, traces and weight step of ``rows``, then divergence, records and decay."""
        rows = rows[~self.diverged[rows]]
        newly = np.zeros(self.n_runs, dtype=bool)
        if rows.size:
            lam, interval = self._lambda(rows, encoded_tp1, a_tp1)
            if isinstance(self._values, SparseValues):
                step = (encoded_t, a_t, r_tp1, encoded_tp1, a_tp1, terminated)
                learned = self._values.learn(
                    rows, step, lam, interval, self.gamma, self.diverged, self._record_mode
                )
                newly = learned.newly
                if learned.record.shape[0]:
                    visited = a_t[:, None] * self.num_features + encoded_t
                    self._record(rows[~newly[rows]], learned, visited)
            else:
                newly = self._learn_dense(rows, encoded_t, a_t, r_tp1, encoded_tp1, a_tp1,
                                          terminated, lam, interval)  # fmt: skip
        self._push()
        return newly

    def _learn_dense(
        self,
        rows: IntArray,
        encoded_t: npt.NDArray[Any],
        a_t: IntArray,
        r_tp1: FloatArray,
        encoded_tp1: npt.NDArray[Any],
        a_tp1: IntArray,
        terminated: BoolArray,
        lam: FloatArray,
        interval: tuple[FloatArray, ...],
    ) -> BoolArray:
        """The step of dense features (numpy: one product per step, no per-call overhead)."""
        assert isinstance(self._values, DenseValues)
        newly = np.zeros(self.n_runs, dtype=bool)
        with np.errstate(over="ignore", invalid="ignore"):
            q_t = self._values.q_all(encoded_t, rows)
            q_tp1 = self._values.q_all(encoded_tp1, rows)
            delta = sarsa_td_error(
                q_t, a_t[rows], r_tp1[rows], np.where(terminated[rows], 0.0, self.gamma),
                q_tp1, a_tp1[rows],
            )  # fmt: skip
            learned = self._values.learn(rows, encoded_t, a_t, self._values.step_size * delta)
            ok = ~diverged_rows(
                finite=[delta, q_t, q_tp1, learned.weights, *interval[1:]],
                upper=interval[:1],
            )
        if not ok.all():
            newly[rows[~ok]] = True
            self.diverged |= newly
        self._values.decay(rows, self.gamma * lam)
        return newly

    def _distinct_bounds(self) -> list[PerWeightBounds | GlobalWindowBounds]:
        """The policy's and lambda's bounds, each once."""
        bounds = [self._policy_bounds]
        if self._lambda_bounds is not self._policy_bounds:
            bounds.append(self._lambda_bounds)
        return [b for b in bounds if b is not None]

    def _record(self, rows: IntArray, learned: SparseLearned, visited: IntArray) -> None:
        """Tell per-weight estimators every weight that changed; run the change detectors on
        the weights ``visited`` (R, T) of (s_t, a_t) of the ``rows`` that did not diverge."""
        for b in self._distinct_bounds():
            b.record(learned)
            fired = b.restart_on_change(rows, visited[rows])
            self.restarts[fired] += 1

    def _push(self) -> None:
        """Every run's weight vector into the global-window estimators (zeros if diverged)."""
        if not isinstance(self._values, DenseValues):
            return
        bounds = self._distinct_bounds()
        if not bounds:
            return
        theta = self.weights.reshape(self.n_runs, -1)
        if self.diverged.any():
            theta = np.where(self.diverged[:, None], 0.0, theta)
        for b in bounds:
            b.push(theta)

    def _lambda(
        self, rows: IntArray, encoded_tp1: npt.NDArray[Any], a_tp1: IntArray
    ) -> tuple[FloatArray, tuple[FloatArray, ...]]:
        """lambda_t for the learning rows: fixed, or from the confidence of (s_{t+1}, a_{t+1});
        with the upper bound and centre (n,) it used (none for a fixed lambda)."""
        if not isinstance(self.lam, ConfidenceLambda):
            return np.full(rows.size, self.lam), ()
        assert self._lambda_bounds is not None
        if self.lam.rule == "history":  # the no-interval control
            short = self._lambda_bounds.short(encoded_tp1, a_tp1, self.lam.interval.min_history)
            lam_rows: FloatArray = np.where(short[rows], 1.0, 0.0)
            self.lam_t[rows] = lam_rows
            return lam_rows, ()
        ucb_all, center_all = self._lambda_bounds.chosen(encoded_tp1, a_tp1)
        ucb, center = ucb_all[rows], center_all[rows]
        self._ucb_bar[rows], self._center_bar[rows], lam = tuned_lambda(
            self._ucb_bar[rows], self._center_bar[rows], ucb, center, self.lam.smoothing
        )
        self.lam_t[rows] = lam
        return lam, (ucb, center)
