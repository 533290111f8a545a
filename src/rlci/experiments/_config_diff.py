"""What tells the configurations of one experiment apart: for the report and the frames.

A folder holds every configuration of an experiment that was run into it (other runs,
episodes, seed, or a parameter set with ``--set``). Each is named by the first
:data:`SHORT_ID` hex digits of its id and described by what differs between them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

SHORT_ID = 8
"""Hex digits of a configuration id shown to users (the ``config`` column, the report)."""


class UnknownConfig(ValueError):
    """A configuration asked for (by id or prefix) that the store does not hold."""


SCALE_FIELDS = ("quick", "runs", "episodes", "runs_per_job", "seed")
"""The fields of a recorded configuration besides its settings."""


def short_id(config_id: str) -> str:
    """The id as users see it."""
    return config_id[:SHORT_ID]


def _parameter_values(config: Mapping[str, Any]) -> dict[str, str]:
    """Each setting parameter of ``config`` with the values its settings give it."""
    values: dict[str, list[str]] = {}
    for setting in config.get("settings", []):
        for key, value in dict(setting.get("params", {})).items():
            shown = values.setdefault(key, [])
            if repr(value) not in shown:
                shown.append(repr(value))
    return {key: ", ".join(shown) for key, shown in values.items()}


def differences(configs: Sequence[Mapping[str, Any]]) -> list[dict[str, str]]:
    """Per configuration, the fields and setting parameters whose values differ between
    ``configs`` (all of one experiment), each with its value(s) in this configuration.

    Returns one empty dict per configuration when there is only one.
    """
    described = [
        {**{name: repr(config.get(name)) for name in SCALE_FIELDS}, **_parameter_values(config)}
        for config in configs
    ]
    names = list(dict.fromkeys(name for row in described for name in row))
    differing = [n for n in names if len({row.get(n, "-") for row in described}) > 1]
    return [{name: row.get(name, "-") for name in differing} for row in described]


def describe(config_id: str, config: Mapping[str, Any], differs: Mapping[str, str]) -> str:
    """``config 1a2b3c4d: quick variant, 20 settings x 6 runs x 60 episodes, seed 61, 20
    jobs (differs: runs=6)``: which configuration a report section reports."""
    if not {"settings", "runs", "episodes", "seed", "jobs"} <= set(config):
        return f"config {short_id(config_id)}: configuration not read"
    variant = "quick" if config.get("quick") else "full"
    text = (
        f"config {short_id(config_id)}: {variant} variant, {len(config['settings'])} "
        f"settings x {config['runs']} runs x {config['episodes']} episodes, seed "
        f"{config['seed']}, {len(config['jobs'])} jobs"
    )
    if differs:
        text += " (differs: " + "; ".join(f"{k}={v}" for k, v in differs.items()) + ")"
    return text
