"""The interval methods of rlci as one table that every layer reads.

:data:`INTERVAL_METHODS` maps a method's name to an :class:`IntervalMethod`: the public
function of :mod:`rlci.stats` that computes it and what it supports. The command line's
``--method`` choices, the coverage study's compared intervals, the online estimators, the
UCB policies and :class:`rlci.stats.IntervalSettings` all read it, so a new method is one
entry here plus its function (for a bootstrap method: its endpoint map in
:data:`rlci.stats._core.ENDPOINTS`, and in ``QUANTILE_ENDPOINTS`` if it has an ideal form).
The tuples :data:`BOOTSTRAP_METHODS` and :data:`ONLINE_METHODS` are views of the table.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Final, Literal, TypeAlias

from rlci._validation import check_choice

__all__ = [
    "BOOTSTRAP_METHODS",
    "IDEAL_METHODS",
    "INTERVAL_METHODS",
    "ONLINE_METHODS",
    "PAPER_METHOD",
    "BootstrapMethod",
    "IntervalMethod",
    "OnlineMethod",
    "interval_method",
]


@dataclass(frozen=True)
class IntervalMethod:
    """One interval method for the mean of a window: its function and what it supports.

    Attributes
    ----------
    name : str
        The method's name (``method=`` of the functions, ``--method`` of the CLI).
    function : str
        The public function of :mod:`rlci.stats` that computes it; a bootstrap method is
        passed to it as ``method=name``. :attr:`compute` is the function itself.
    module : str
        The module that defines :attr:`function` (its entry in ``rlci.stats``' lazy
        table).
    bootstrap : bool
        A moving-block-bootstrap method: it takes ``block_length``, ``n_resamples`` and
        ``rng`` (Algorithm 1 and its variants).
    ideal : bool
        It has an ideal-bootstrap form (``n_resamples=None``, B -> infinity): its endpoints
        depend on the resamples only through the alpha/2 and 1 - alpha/2 quantiles of the
        resample mean. These are also the methods of the sparse estimator's fused and
        float32 products.
    online : bool
        The online estimators of section 4 (:class:`rlci.stats.SparseWeightEstimator`,
        :class:`rlci.stats.GlobalWindowEstimator`, :class:`rlci.stats.ValueTrace`), and so
        :class:`rlci.stats.IntervalSettings`, the UCB policies and confidence-tuned lambda,
        accept it.
    summary : str
        One line saying what it is, for help texts.
    """

    name: str
    function: str
    module: str
    bootstrap: bool
    ideal: bool
    online: bool
    summary: str

    @property
    def compute(self) -> Callable[..., Any]:
        """The function :attr:`function` names, from :attr:`module` (imported on first use:
        the HAC ones need scipy)."""
        function: Callable[..., Any] = getattr(importlib.import_module(self.module), self.function)
        return function


_TABLE = (
    IntervalMethod(
        "basic", "bootstrap_interval", "rlci.stats._interval",
        bootstrap=True, ideal=True, online=True,
        summary="moving block bootstrap, basic interval: the paper's Algorithm 1",
    ),
    IntervalMethod(
        "percentile", "bootstrap_interval", "rlci.stats._interval",
        bootstrap=True, ideal=True, online=True,
        summary="moving block bootstrap, percentile interval (Efron)",
    ),
    IntervalMethod(
        "studentized", "bootstrap_interval", "rlci.stats._interval",
        bootstrap=True, ideal=False, online=True,
        summary="moving block bootstrap, block-studentized percentile-t (Goetze & Kuensch 1996)",
    ),
    IntervalMethod(
        "normal", "normal_interval", "rlci.stats._interval",
        bootstrap=False, ideal=False, online=True,
        summary="iid normal interval, the paper's baseline (ignores dependence)",
    ),
    IntervalMethod(
        "hac", "hac_interval", "rlci.stats._hac",
        bootstrap=False, ideal=False, online=False,
        summary="normal critical value with a HAC (Newey-West) long-run variance",
    ),
    IntervalMethod(
        "fixed_b", "fixed_b_interval", "rlci.stats._fixed_b",
        bootstrap=False, ideal=False, online=False,
        summary="fixed-b HAC interval, rlci's recommendation for coverage",
    ),
)  # fmt: skip

INTERVAL_METHODS: Mapping[str, IntervalMethod] = MappingProxyType({m.name: m for m in _TABLE})
"""Every interval method by name (read-only), the paper's ("basic") first."""

PAPER_METHOD: Final = "basic"
"""The paper's interval (Algorithm 1), every default method."""

BOOTSTRAP_METHODS: tuple[str, ...] = tuple(m.name for m in _TABLE if m.bootstrap)
"""Methods of :func:`rlci.stats.bootstrap_interval`."""

IDEAL_METHODS: tuple[str, ...] = tuple(m.name for m in _TABLE if m.ideal)
"""Methods with an ideal-bootstrap form (``n_resamples=None``)."""

ONLINE_METHODS: tuple[str, ...] = tuple(m.name for m in _TABLE if m.online)
"""Methods of the online estimators, :class:`rlci.stats.IntervalSettings` and the UCB
policies."""

BootstrapMethod: TypeAlias = Literal["basic", "percentile", "studentized"]
"""The names of :data:`BOOTSTRAP_METHODS`, for type checkers (a test keeps them equal)."""

OnlineMethod: TypeAlias = Literal["basic", "percentile", "studentized", "normal"]
"""The names of :data:`ONLINE_METHODS`, for type checkers (a test keeps them equal)."""


def interval_method(
    name: object, parameter: str = "method", choices: tuple[str, ...] | None = None
) -> IntervalMethod:
    """The record of method ``name``; a ValueError naming ``parameter`` lists ``choices``
    (default: every method) when it is not one of them."""
    return INTERVAL_METHODS[check_choice(name, parameter, choices or tuple(INTERVAL_METHODS))]
