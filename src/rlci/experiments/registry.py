"""The registry of experiments: an immutable name -> :class:`Experiment` mapping.

The paper's experiments (``exploration``, ``lambda``, ``tracking``), the coverage study
(``coverage``, from :mod:`rlci.experiments.coverage`), the Gymnasium tasks beyond the
paper (``classic``) and the pipeline check
``reference``. ``rlci reproduce`` runs those with ``in_reproduce`` set, in this order.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

from rlci.experiments.classic import CLASSIC
from rlci.experiments.coverage import COVERAGE
from rlci.experiments.experiment import Experiment
from rlci.experiments.exploration import EXPLORATION
from rlci.experiments.lambda_tuning import LAMBDA
from rlci.experiments.reference import REFERENCE
from rlci.experiments.tracking import TRACKING

_IN_REPORT_ORDER = (EXPLORATION, LAMBDA, TRACKING, COVERAGE, CLASSIC, REFERENCE)
"""Every experiment, in the report's order (adding one is one import and one entry)."""

EXPERIMENTS: Mapping[str, Experiment] = MappingProxyType({e.name: e for e in _IN_REPORT_ORDER})
"""Every registered experiment by name, in report order (read-only)."""


def get_experiment(name: str) -> Experiment:
    """The experiment called ``name``; ValueError listing the known names otherwise."""
    if name not in EXPERIMENTS:
        known = ", ".join(EXPERIMENTS)
        raise ValueError(f"unknown experiment {name!r}; known: {known}")
    return EXPERIMENTS[name]


def reproduced_experiments() -> tuple[Experiment, ...]:
    """The experiments ``rlci reproduce`` runs, in report order."""
    return tuple(e for e in EXPERIMENTS.values() if e.in_reproduce)
