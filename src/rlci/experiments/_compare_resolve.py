"""What ``rlci compare``'s A and B name: settings of one experiment, in which stores and
configurations (see :func:`rlci.experiments.compare.compare_all`)."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass

from rlci.experiments._config_diff import short_id
from rlci.experiments.store import ResultsStore
from rlci.experiments.types import ExperimentData, SettingData


@dataclass(frozen=True)
class Resolved:
    """A query resolved to candidate settings of one configuration (several for a group)."""

    data: ExperimentData
    candidates: tuple[SettingData, ...]


def _matches(query: str, data: ExperimentData) -> tuple[SettingData, ...]:
    """A setting id, ``experiment/group``, a label or a group name, in that order."""
    matchers = (
        lambda s: s.setting.id == query,
        lambda s: f"{data.experiment}/{s.setting.group}" == query,
        lambda s: s.setting.label == query,
        lambda s: s.setting.group == query,
    )
    for matches in matchers:
        found = tuple(s for s in data.settings if matches(s))
        if found:
            return found
    return ()


def resolve(query: str, datasets: Sequence[ExperimentData]) -> list[Resolved]:
    """Every configuration in which ``query`` names settings (ValueError if none does)."""
    found = [Resolved(d, m) for d in datasets if (m := _matches(query, d))]
    if not found:
        known = sorted({s.setting.group for d in datasets for s in d.settings})
        raise ValueError(
            f"no setting or group {query!r} in the store; groups: {', '.join(known)} "
            "(or give a setting id such as those `rlci export` lists)"
        )
    return found


def experiment_of(a: str, b: str, first: list[Resolved], second: list[Resolved]) -> str:
    """The one experiment in which both A and B name settings (ValueError otherwise)."""
    of_a = list(dict.fromkeys(r.data.experiment for r in first))
    of_b = list(dict.fromkeys(r.data.experiment for r in second))
    both = [name for name in of_a if name in of_b]
    if len(both) == 1:
        return both[0]
    if both:
        raise ValueError(
            f"{a!r} and {b!r} name settings of several experiments ({', '.join(both)}); "
            f"choose one with --experiment (experiment= in Python)"
        )
    raise ValueError(
        f"A and B must be settings of one experiment; {a!r} is in {', '.join(of_a)}, "
        f"{b!r} in {', '.join(of_b)}"
    )


def one_config(query: str, found: list[Resolved], which: str) -> Resolved:
    """The one configuration that holds ``query`` (ValueError naming them otherwise)."""
    if len(found) > 1:
        shown = ", ".join(short_id(r.data.config_id) for r in found)
        raise ValueError(
            f"{query!r} is in several configurations ({shown}); choose one with --{which}"
        )
    return found[0]


def stored_datasets(
    out_dir: str | os.PathLike[str], experiment: str | None, config: str | None
) -> list[ExperimentData]:
    """Every configuration's data in ``out_dir`` (of ``experiment``/``config`` if given)."""
    with ResultsStore.open_existing(out_dir) as store:
        recorded = store.experiments()
        if experiment is not None and experiment not in recorded:
            raise ValueError(
                f"experiment must be one of {recorded} in {str(out_dir)!r}; got {experiment!r}"
            )
        found = [
            data
            for name in ([experiment] if experiment else recorded)
            for data in store.load_all(name, trajectories=False)
            if config is None or data.config_id.startswith(config)
        ]
    if config is not None and not found:
        raise ValueError(f"config must name a configuration in {str(out_dir)!r}; got {config!r}")
    return found
