"""Shared pieces of the RL experiments: settings to agents, one job = one batched train().

A setting's parameters are flat scalars (so they can be ids and ``--set`` keys); this
module turns them into a policy, a :class:`rlci.agents.SarsaLambda` over the job's runs
and a vector env, runs :func:`rlci.agents.train`, and turns the
:class:`~rlci.agents.TrainResult` into a :class:`~rlci.experiments.jobs.JobResult`:
one row per (run, episode) with ``run``, ``episode``, ``steps``, ``return`` and
``outcome``, the trajectories of the recorded episodes of the job's first run, and
the diverged runs (whose never-run episodes have 0 steps and return 0, outcome
``"diverged"``; the analyses leave those runs out).

Parameter names (all optional except ``policy``; a parameter a setting does not name
takes the default of the agent, policy or lambda rule it configures):

- agent: ``alpha`` (step size per state), ``lam`` (fixed lambda), ``initial_value``
  (Q_0, optimistic when high), ``num_tilings``, ``tiles_per_dim``, ``table_size``;
- policy: ``policy`` in :data:`POLICY_BUILDERS` (a policy class's ``name``); its fields
  by their own names (``epsilon``; ``temperature``; ``window``, ``n_resamples``
  (``"ideal"`` for the ideal bootstrap), ``history``, ``unvisited``, ``min_history`` of
  the UCB policies, ...) except ``interval_alpha``, the UCB policies' ``alpha``;
  ``restart_alpha``, ``restart_recent``, ``restart_min_history`` (the ``*_restart``
  policies, :class:`rlci.agents.RestartOnChange`);
- lambda rule: ``lambda_rule`` in :data:`LAMBDA_BUILDERS`, ``fixed`` / ``bootstrap`` /
  ``normal`` (confidence-tuned lambda, section 6.2, with the interval parameters above) /
  ``control`` (the no-interval control: lambda = 1 while a tile of the next pair has
  fewer than ``min_history`` values, else 0); any other name is refused;
- environment: ``env`` (an env id) where an experiment reads it (tracking).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Any, Literal

import numpy as np

from rlci._validation import check_int, check_probability, check_real
from rlci.agents.lambda_tuning import ConfidenceLambda
from rlci.agents.policies import (
    POLICY_CLASSES,
    UCB_CLASSES,
    Greedy,
    NormalUCB,
    Policy,
    RestartOnChange,
    UCBPolicy,
)
from rlci.experiments.jobs import Job, JobResult, Trajectory
from rlci.experiments.setting import Scalar, Setting
from rlci.stats import IntervalSettings

Params = Mapping[str, Scalar]


def _given(params: Params, **names: str) -> dict[str, Any]:
    """Keyword arguments ``{argument: params[key]}`` for the keys the setting names.

    Only what a setting states is passed on, so every default lives in one place: the
    constructor of the agent, policy or lambda rule.
    """
    return {argument: params[key] for argument, key in names.items() if key in params}


POLICIES: dict[str, type[Policy]] = {cls.name: cls for cls in POLICY_CLASSES}
"""Policy class by its ``name``, the value of a setting's ``policy``."""

SETTING_KEYS = {"alpha": "interval_alpha"}
"""Policy fields whose setting parameter has another name ("alpha" is the agent's step
size); every other field is its own parameter."""

RESTART = "_restart"
"""Suffix of a UCB policy's name with the change detector and restart rule, whose fields
are the parameters ``restart_<field>``."""

OPTIMISTIC = "optimistic"
"""Optimistic initialisation: greedy with a high ``initial_value`` (a name of its own)."""

OPTIMISTIC_COST = 4.0
"""Relative cost of an optimistic run-episode: optimistic agents wander long episodes."""


def _fields(cls: type, params: Params, prefix: str = "") -> dict[str, Any]:
    """Keyword arguments of the dataclass ``cls`` for the fields the setting names: a field
    is the parameter ``prefix + field`` (or its :data:`SETTING_KEYS` name without a prefix);
    ``n_resamples="ideal"`` is None, the ideal bootstrap."""
    kwargs: dict[str, Any] = {}
    for field in dataclasses.fields(cls):
        key = prefix + field.name if prefix else SETTING_KEYS.get(field.name, field.name)
        if field.name != "restart" and key in params:
            kwargs[field.name] = params[key]
    if kwargs.get("n_resamples") == "ideal":
        kwargs["n_resamples"] = None
    return kwargs


def _policy_builder(cls: type[Any], restart: bool = False) -> Callable[[Params], Any]:
    """A builder of ``cls`` from a setting's parameters (with the restart rule)."""

    def build(params: Params) -> Any:
        """The policy of ``cls`` with the fields the setting names."""
        if restart:
            rule = RestartOnChange(**_fields(RestartOnChange, params, prefix="restart_"))
            return cls(**_fields(cls, params), restart=rule)
        return cls(**_fields(cls, params))

    return build


POLICY_BUILDERS: dict[str, Callable[[Params], Any]] = {
    **{name: _policy_builder(cls) for name, cls in POLICIES.items()},
    OPTIMISTIC: _policy_builder(Greedy),
    **{cls.name + RESTART: _policy_builder(cls, restart=True) for cls in UCB_CLASSES},
}
"""Policy name -> builder from a setting's parameters: every class of
:data:`rlci.agents.policies.POLICY_CLASSES` by its ``name``, ``optimistic``, and each UCB
policy with the restart rule (``<name>_restart``)."""

TUNED_BY: dict[str, type[UCBPolicy]] = {
    **{cls.name.removesuffix("_ucb"): cls for cls in UCB_CLASSES},
    "control": NormalUCB,
}
"""Lambda rule -> the UCB policy whose interval sets lambda (section 6.2): ``bootstrap``
and ``normal`` by their policies' names, and the no-interval ``control`` (lambda = 1 while
a tile of the next pair has fewer than ``min_history`` values, else 0), which reads only
the history of the cheapest interval."""


def _fixed_lambda(params: Params) -> dict[str, Any]:
    """The fixed lambda ``lam`` (the agent's default if the setting names none)."""
    return _given(params, lam="lam")


def _confidence_lambda(
    cls: type[UCBPolicy], rule: Literal["normalized", "history"] = "normalized"
) -> Callable[[Params], Any]:
    """A builder of a ConfidenceLambda (section 6.2) over the intervals of policy ``cls``."""

    def build(params: Params) -> dict[str, Any]:
        """ConfidenceLambda over the setting's interval policy."""
        return {"lam": ConfidenceLambda(interval=_policy_builder(cls)(params), rule=rule)}

    return build


LAMBDA_BUILDERS: dict[str, Callable[[Params], dict[str, Any]]] = {
    "fixed": _fixed_lambda,
    **{
        rule: _confidence_lambda(cls, "history" if rule == "control" else "normalized")
        for rule, cls in TUNED_BY.items()
    },
}
"""Lambda rule name -> builder of the agent's ``lam`` keyword argument (if any)."""


def _lambda(params: Params) -> dict[str, Any]:
    """A fixed lambda or a ConfidenceLambda from ``lambda_rule`` (ValueError if unknown)."""
    rule = params.get("lambda_rule", "fixed")
    if not isinstance(rule, str) or rule not in LAMBDA_BUILDERS:
        raise ValueError(f"lambda_rule must be one of {sorted(LAMBDA_BUILDERS)}; got {rule!r}")
    return LAMBDA_BUILDERS[rule](params)


def agent_kwargs(job: Job) -> dict[str, Any]:
    """The keyword arguments of :class:`rlci.agents.SarsaLambda` that ``job`` fixes:
    policy, lambda, step size, Q_0 (those the setting names), seed and run ids."""
    params = job.setting.as_dict()
    return {
        "policy": POLICY_BUILDERS[str(params["policy"])](params),
        **_lambda(params),
        **_given(params, alpha="alpha", initial_value="initial_value"),
        "seed": job.seed,
        "run_ids": job.runs,
    }


def build_agent(env: Any, job: Job) -> Any:
    """The batched Sarsa(lambda) agent of ``job`` (its runs, seed and parameters)."""
    from rlci.agents import SarsaLambda

    params = job.setting.as_dict()
    return SarsaLambda.for_env(
        env,
        **agent_kwargs(job),
        **_given(
            params,
            num_tilings="num_tilings",
            tiles_per_dim="tiles_per_dim",
            table_size="table_size",
        ),
    )


def train_job(job: Job, env_id: str, *, record_episodes: tuple[int, ...] = ()) -> JobResult:
    """Train the job's runs on ``env_id`` and return their per-episode records."""
    import gymnasium as gym

    from rlci.agents import train

    env = gym.make_vec(env_id, num_envs=len(job.runs), vectorization_mode="vector_entry_point")
    try:
        agent = build_agent(env, job)
        episodes = tuple(e for e in record_episodes if 0 <= e < job.episodes)
        result = train(agent, env, job.episodes, record_episodes=episodes)
    finally:
        env.close()
    return job_result(result, job.runs[0])


def job_result(result: Any, first: int) -> JobResult:
    """A :class:`~rlci.agents.TrainResult` as records (module docstring); trajectories of
    run ``first`` only."""
    trajectories = tuple(
        Trajectory(
            int(t.run), int(t.episode), np.asarray(t.positions, dtype=np.float64), str(t.outcome)
        )
        for t in result.trajectories
        if int(t.run) == first
    )
    diverged = tuple(int(r) for r, d in zip(result.run_ids, result.diverged, strict=True) if d)
    records = result.records
    run = records["run"].astype(np.int64)
    # A diverged run's episodes after the divergence were never run (train gives 0 steps
    # and NaN return). SQLite would store NaN as NULL, so those returns become 0; the run
    # is named in ``diverged`` and every analysis leaves it out (SettingData.per_run).
    # A NaN anywhere else is a bug and JobResult.from_arrays refuses it.
    placeholder = np.isin(run, np.asarray(diverged, dtype=np.int64)) & np.isnan(records["return"])
    returns = np.where(placeholder, 0.0, records["return"])
    return JobResult.from_arrays(
        {
            "run": run,
            "episode": records["episode"].astype(np.int64),
            "steps": records["steps"],
            "return": returns,
            "outcome": records["outcome"],
            "restarts": records["restarts"].astype(np.int64),
        },
        trajectories,
        diverged,
    )


def check_agent_setting(setting: Setting) -> None:
    """Build the setting's policy and lambda rule (their validators raise ValueError)."""
    params = setting.as_dict()
    policy = params.get("policy")
    if policy not in POLICY_BUILDERS:
        raise ValueError(f"policy must be one of {sorted(POLICY_BUILDERS)}; got {policy!r}")
    try:
        POLICY_BUILDERS[str(policy)](params)
        _lambda(params)
    except TypeError as err:
        raise ValueError(f"setting {setting.id!r}: {err}") from None
    if "alpha" in params:
        check_real(params["alpha"], "alpha", low=0.0, low_open=True)
    if "lam" in params:
        check_probability(params["lam"], "lam")
    for key in ("num_tilings", "tiles_per_dim", "table_size"):
        if key in params:
            check_int(params[key], key, minimum=1)
    if "env" in params:
        import gymnasium as gym

        if params["env"] not in gym.registry:
            raise ValueError(f"env must be a registered environment id; got {params['env']!r}")
    _check_sizes(params)


MAX_TILES_PER_DIM = 2**16
"""Finest tiling accepted: the hashed tile coder combines the tile coordinates of up to
four dimensions into one 64-bit integer, 16 bits each."""

MAX_RUN_BYTES = 2**30
"""Largest estimated memory of one run's agent (weights, traces, interval histories and
one batch of bootstrap resamples); a job holds ``runs_per_job`` of them."""

_MAX_ACTIONS = 4
"""The most actions of rlci's tasks (the navigation tasks' N, E, S, W): the estimate's."""


def _default(owner: Any, name: str) -> Any:
    """The default of keyword ``name`` of ``owner`` (a function or dataclass), or None."""
    import inspect

    parameter = inspect.signature(owner).parameters.get(name)
    if parameter is None or parameter.default is inspect.Parameter.empty:
        return None
    return parameter.default


def _check_sizes(params: Params) -> None:
    """Refuse sizes that cannot run: too many tilings or tiles, or too much memory.

    The memory is estimated per run as 8-byte floats: weights and traces
    (table_size x actions, twice), the per-weight histories of a UCB policy or a
    confidence-tuned lambda (window values per weight) and one batch of bootstrap
    resamples (n_resamples x window). Defaults are the agent's and policy's own.
    """
    from rlci.agents import SarsaLambda

    def size(key: str, owner: Any) -> int:
        value = params.get(key, _default(owner, key))
        return int(value) if isinstance(value, int) else 0

    table_size = size("table_size", SarsaLambda.for_env)
    num_tilings = size("num_tilings", SarsaLambda.for_env)
    if table_size and num_tilings > table_size:
        raise ValueError(
            f"num_tilings must be at most table_size ({table_size}): every tiling needs "
            f"weights of its own; got {num_tilings}"
        )
    tiles = params.get("tiles_per_dim")
    if isinstance(tiles, int) and tiles > MAX_TILES_PER_DIM:
        raise ValueError(f"tiles_per_dim must be at most {MAX_TILES_PER_DIM}; got {tiles}")
    intervals = _intervals(params)
    window = max((interval.window for interval in intervals), default=0)
    resamples = max(
        (interval.n_resamples or 0 for interval in intervals if interval.record.bootstrap),
        default=0,
    )
    weights = table_size * _MAX_ACTIONS
    estimate = 8 * (weights * (2 + window) + resamples * window)
    if estimate > MAX_RUN_BYTES:
        raise ValueError(
            f"the agent would need about {estimate / 2**30:.1f} GiB per run (table_size "
            f"{table_size}, window {window}, n_resamples {resamples}); at most "
            f"{MAX_RUN_BYTES / 2**30:g} GiB per run is accepted"
        )


def _intervals(params: Params) -> list[IntervalSettings]:
    """The interval settings a setting's agent estimates: its UCB policy's and its
    confidence-tuned lambda's."""
    policy = POLICY_BUILDERS[str(params["policy"])](params)
    lam = _lambda(params).get("lam")
    held = [policy, lam.interval if isinstance(lam, ConfidenceLambda) else None]
    return [p.interval for p in held if isinstance(p, UCB_CLASSES)]


def rl_cost(setting: Setting) -> float:
    """Relative cost of one run-episode of an RL setting (for job ordering and the ETA):
    that of its policy's step (``step_cost``, ``benchmarks/bench_agents.py``), or of its
    tuned lambda's interval, whichever is larger."""
    params = setting.as_dict()
    policy = str(params.get("policy", ""))
    cls = POLICIES.get(policy.removesuffix(RESTART))
    costs = [OPTIMISTIC_COST if policy == OPTIMISTIC else cls.step_cost if cls else 1.0]
    tuned = TUNED_BY.get(str(params.get("lambda_rule", "fixed")))
    costs.append(tuned.step_cost if tuned else 1.0)
    return max(costs)


def per_run_last(values: np.ndarray, last: int) -> np.ndarray:
    """The last ``last`` columns of an (R, E) array (all if fewer)."""
    return values[:, -min(last, values.shape[1]) :]


def converged_runs(hits: np.ndarray, last: int) -> np.ndarray:
    """Runs (rows of the (R, E) bool array ``hits``) whose last ``last`` episodes are
    mostly (more than half) hits: the one "converged" rule of exploration and tracking."""
    return np.asarray(per_run_last(np.asarray(hits, dtype=bool), last).mean(axis=1) > 0.5)
