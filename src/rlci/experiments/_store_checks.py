"""The checks a results store's recorded configurations and job rows must pass.

One loader for every reader: a row edited by hand (bad JSON, a setting_id moved to
another setting, diverged runs that are not its runs) is one :class:`DamagedStore` line
naming it, not a KeyError later nor a job counted under a setting its key does not name.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rlci.experiments._schema import DamagedStore
from rlci.experiments.jobs import job_key
from rlci.experiments.setting import Setting

_CONFIG_FIELDS: Mapping[str, type | tuple[type, ...]] = {
    "experiment": str,
    "quick": bool,
    "runs": int,
    "episodes": int,
    "seed": int,
    "runs_per_job": int,
    "settings": list,
    "jobs": list,
}
"""The fields of a recorded configuration the report reads, with their JSON types."""


def checked_config(text: str, config_id: str, experiment: str, path: Path) -> dict[str, Any]:
    """A recorded configuration parsed and checked; DamagedStore naming what is wrong."""

    def damaged(reason: str) -> DamagedStore:
        return DamagedStore(
            f"{str(path)!r}: the recorded configuration {config_id} of experiment "
            f"{experiment!r} is not valid ({reason}); was the store edited by hand?"
        )

    try:
        config = json.loads(text)
    except ValueError as err:
        raise damaged(f"not JSON: {err}") from None
    if not isinstance(config, dict):
        raise damaged(f"a {type(config).__name__}, not an object")
    for name, kind in _CONFIG_FIELDS.items():
        if not isinstance(config.get(name), kind):
            raise damaged(f"{name!r} is missing or not a {getattr(kind, '__name__', kind)}")
    if not all(isinstance(key, str) for key in config["jobs"]):
        raise damaged("'jobs' must list job keys")
    try:
        for setting in config["settings"]:
            Setting.from_json(setting)
    except (KeyError, TypeError, ValueError, AttributeError) as err:
        raise damaged(f"a setting is malformed: {type(err).__name__}: {err}") from None
    return config


@dataclass(frozen=True)
class StoredJob:
    """A ``jobs`` row that :func:`checked_job` accepted, its JSON fields parsed."""

    job_id: int
    key: str
    setting: Setting
    runs: tuple[int, ...]
    diverged: tuple[int, ...]
    status: str
    seconds: float
    rlci_version: str


def is_int(value: Any) -> bool:
    """An integer that is not a bool."""
    return isinstance(value, int) and not isinstance(value, bool)


def _int_list(text: Any, name: str) -> list[int]:
    """A JSON list of non-negative integers, or ValueError naming ``name``."""
    try:
        value = json.loads(text) if isinstance(text, str) else None
    except ValueError:
        value = None
    if not isinstance(value, list) or not all(is_int(v) and v >= 0 for v in value):
        raise ValueError(f"{name} is not a JSON list of run indices: {str(text)[:40]!r}")
    return value


def _job_reason(row: Mapping[str, Any], experiment: str) -> str | None:
    """Why a ``jobs`` row cannot be trusted, or None (the checks of :func:`checked_job`)."""
    runs = _int_list(row["runs"], "runs")
    if not runs or runs != sorted(set(runs)):
        return f"runs must be increasing run indices; got {row['runs']!r}"
    diverged = _int_list(row["diverged"], "diverged")
    if not set(diverged) <= set(runs):
        return f"diverged runs {diverged} are not among its runs {runs}"
    for name in ("seed", "episodes"):
        if not is_int(row[name]):
            return f"{name} is not an integer: {row[name]!r}"
    if row["status"] not in ("done", "diverged", "failed"):
        return f"unknown status {row['status']!r}"
    seconds = row["seconds"]
    if not isinstance(seconds, (int, float)) or not math.isfinite(seconds) or seconds < 0:
        return f"seconds is not a duration: {seconds!r}"
    try:
        setting = Setting.from_json(json.loads(row["setting"]))
    except (KeyError, TypeError, ValueError, AttributeError) as err:
        return f"its setting is malformed: {type(err).__name__}: {err}"
    if setting.experiment != experiment or row["experiment"] != experiment:
        return f"it belongs to experiment {setting.experiment!r}, not {experiment!r}"
    if setting.id != row["setting_id"]:
        return f"its setting_id {row['setting_id']!r} is not its setting's {setting.id!r}"
    config = row.get("config_id") or ""
    if job_key(setting.to_json(), runs, row["episodes"], row["seed"], config) != row["key"]:
        return "its key does not match its setting, runs, episodes and seed"
    return None


def checked_job(row: Mapping[str, Any], experiment: str, path: Path) -> StoredJob:
    """A ``jobs`` row with every JSON field parsed and its key recomputed from them.

    One loader for every reader: a row edited by hand (bad JSON, a setting_id moved to
    another setting, diverged runs that are not its runs) is one DamagedStore line, not
    a KeyError later nor a job counted under a setting its key does not name.
    """
    try:
        reason = _job_reason(row, experiment)
    except ValueError as err:
        reason = str(err)
    if reason is not None:
        raise DamagedStore(
            f"{str(path)!r}: job {str(row.get('key'))[:80]!r} is not valid ({reason}); "
            "was the store edited by hand?"
        )
    return StoredJob(
        int(row["job_id"]),
        str(row["key"]),
        Setting.from_json(json.loads(row["setting"])),
        tuple(json.loads(row["runs"])),
        tuple(json.loads(row["diverged"])),
        str(row["status"]),
        float(row["seconds"]),
        str(row["rlci_version"]),
    )
