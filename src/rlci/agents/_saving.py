"""What a saved :class:`rlci.agents.SarsaLambda` holds: its settings and its state.

:meth:`SarsaLambda.save` writes :func:`settings_of` and :func:`state_of` with
:func:`rlci.agents.persistence.write`; :meth:`SarsaLambda.load` builds the agent from
:func:`features_from` and :func:`constructor_arguments` of the settings it reads, then
:func:`restore` sets the state, so training continues bit for bit. A tile coder is saved
as its constructor's arguments (:func:`rlci.features.tile_coder_to_json`); any other
representation by its type, kind and size only, to be passed again.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from rlci.agents import persistence
from rlci.features import Representation, TileCoder, tile_coder_from_json, tile_coder_to_json

if TYPE_CHECKING:
    from rlci.agents.sarsa import SarsaLambda

__all__ = ["constructor_arguments", "features_from", "restore", "settings_of", "state_of"]


def _features_to_json(features: Representation) -> dict[str, Any]:
    """A tile coder's arguments, or the type, kind and size of another representation."""
    if isinstance(features, TileCoder):
        return tile_coder_to_json(features)
    return {
        "type": type(features).__name__,
        "kind": features.kind,
        "num_features": int(features.num_features),
    }


def settings_of(agent: SarsaLambda) -> dict[str, Any]:
    """The agent's constructor arguments as JSON-able data (the header of a saved file)."""
    return {
        "features": _features_to_json(agent.features),
        "n_actions": agent.n_actions,
        "n_runs": agent.n_runs,
        "policy": persistence.policy_to_json(agent.policy),
        "alpha": agent.alpha,
        "lam": persistence.lam_to_json(agent.lam),
        "gamma": agent.gamma,
        "traces": agent.traces,
        "clear_other_traces": agent.clear_other_traces,
        "trace_cutoff": agent.trace_cutoff,
        "initial_value": agent.initial_value,
        "seed": agent.seed,
        "run_ids": list(agent.run_ids),
    }


def state_of(agent: SarsaLambda) -> dict[str, Any]:
    """Every piece of the agent's mutable state (copies of its arrays)."""
    state: dict[str, Any] = {
        "values": agent._values.state(),
        "uniforms": agent._uniforms.state(),
        "diverged": agent.diverged.copy(),
        "lam_t": agent.lam_t.copy(),
        "restarts": agent.restarts.copy(),
        "ucb_bar": agent._ucb_bar.copy(),
        "center_bar": agent._center_bar.copy(),
    }
    if agent._policy_bounds is not None:
        state["policy_estimator"] = agent._policy_bounds.estimator.state()
    if agent._lambda_bounds is not None and agent._lambda_bounds is not agent._policy_bounds:
        state["lambda_estimator"] = agent._lambda_bounds.estimator.state()
    return state


def features_from(saved: dict[str, Any], features: Representation | None) -> Representation:
    """The representation of a saved agent: its tile coder rebuilt, or ``features``
    checked against the saved kind and size."""
    if features is None:
        if saved["type"] != "TileCoder":
            raise TypeError(
                f"the saved agent's features are a {saved['type']}, which is not saved; "
                f"pass them again: SarsaLambda.load(path, features=...)"
            )
        return tile_coder_from_json(saved)
    if saved["type"] != "TileCoder" and (
        features.kind != saved["kind"] or features.num_features != saved["num_features"]
    ):
        raise ValueError(
            f"features must be of kind {saved['kind']!r} with {saved['num_features']} "
            f"features, as saved; got kind {features.kind!r}, {features.num_features}"
        )
    return features


def constructor_arguments(settings: dict[str, Any]) -> dict[str, Any]:
    """The saved constructor arguments but the features, as :class:`SarsaLambda` takes them."""
    return {
        "n_actions": settings["n_actions"],
        "n_runs": settings["n_runs"],
        "policy": persistence.policy_from_json(settings["policy"]),
        "alpha": settings["alpha"],
        "lam": persistence.lam_from_json(settings["lam"]),
        "gamma": settings["gamma"],
        "traces": settings["traces"],
        "clear_other_traces": settings["clear_other_traces"],
        "trace_cutoff": settings["trace_cutoff"],
        "initial_value": settings["initial_value"],
        "seed": settings["seed"],
        "run_ids": settings["run_ids"],
    }


def restore(agent: SarsaLambda, state: dict[str, Any]) -> None:
    """Set the state :func:`state_of` stored into an agent built with the same settings."""
    agent._values.set_state(state["values"])
    agent._uniforms.set_state(state["uniforms"])
    agent.diverged[...] = np.asarray(state["diverged"], dtype=bool)
    agent.lam_t[...] = state["lam_t"]
    if "restarts" in state:  # files written before change detection have none
        agent.restarts[...] = state["restarts"]
    agent._ucb_bar[...] = state["ucb_bar"]
    agent._center_bar[...] = state["center_bar"]
    if agent._policy_bounds is not None:
        agent._policy_bounds.estimator.set_state(state["policy_estimator"])
    if agent._lambda_bounds is not None and agent._lambda_bounds is not agent._policy_bounds:
        agent._lambda_bounds.estimator.set_state(state["lambda_estimator"])
