"""Interval estimates as horizontal bars: aggregate metrics, and P(X > Y) of pairs."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from rlci._validation import show
from rlci.plotting import _style
from rlci.stats import AggregateInterval

_BAR_HEIGHT = 0.6
"""Height of an interval's bar, in rows."""


def _scalar(interval: object, where: str) -> tuple[float, float, float]:
    """(estimate, low, high) of one AggregateInterval of one score matrix."""
    if not isinstance(interval, AggregateInterval):
        raise TypeError(
            f"{where} must be an AggregateInterval (from rlci.stats.aggregate); "
            f"got {type(interval).__name__} {show(interval)}"
        )
    if interval.estimate.ndim != 0:
        raise ValueError(
            f"{where} holds a batch of shape {interval.estimate.shape}; a panel shows one "
            "interval per row (pick one batch index, or draw a curve)"
        )
    return float(interval.estimate), float(interval.low), float(interval.high)


def _rows(ax: Any, values: Sequence[tuple[float, float, float]], colours: Sequence[Any]) -> None:
    """One bar low..high per row (first row on top) and a black tick at each estimate."""
    for row, ((_, low, high), colour) in enumerate(zip(values, colours, strict=True)):
        ax.barh(row, high - low, left=low, height=_BAR_HEIGHT, color=colour, alpha=0.8, lw=0)
    half = _BAR_HEIGHT / 2
    rows = range(len(values))
    estimates = [estimate for estimate, _, _ in values]
    ax.vlines(estimates, [r - half for r in rows], [r + half for r in rows], color="black", lw=1.6)
    ax.set_ylim(len(values) - 0.5, -0.5)
    ax.use_sticky_edges = False  # a margin beside the outermost bars
    ax.margins(x=0.06)
    ax.set_yticks(list(rows))
    ax.tick_params(axis="y", length=0)
    ax.spines["left"].set_visible(False)
    ax.grid(False, axis="y")


def _estimates_iv(
    estimates: object, metrics: Sequence[str] | None
) -> tuple[list[str], list[str], dict[str, list[tuple[float, float, float]]]]:
    """Algorithms, metrics and each metric's (estimate, low, high) per algorithm."""
    if not isinstance(estimates, Mapping) or not estimates:
        raise ValueError(
            "estimates must be a non-empty mapping algorithm -> metric -> AggregateInterval "
            f"(what rlci.stats.aggregate returns); got {show(estimates)}"
        )
    algorithms = [str(name) for name in estimates]
    first = estimates[next(iter(estimates))]
    chosen = list(first) if metrics is None and isinstance(first, Mapping) else metrics
    if isinstance(chosen, str):
        chosen = [chosen]
    if not chosen:
        raise ValueError(f"metrics must name at least one metric; got {show(metrics)}")
    values: dict[str, list[tuple[float, float, float]]] = {m: [] for m in chosen}
    for name, by_metric in estimates.items():
        if not isinstance(by_metric, Mapping):
            raise TypeError(f"estimates[{name!r}] must be a mapping metric -> AggregateInterval")
        for metric in chosen:
            if metric not in by_metric:
                raise ValueError(
                    f"estimates[{name!r}] has no metric {metric!r}; it has {list(by_metric)}"
                )
            values[metric].append(_scalar(by_metric[metric], f"estimates[{name!r}][{metric!r}]"))
    return algorithms, list(chosen), values


def plot_interval_estimates(
    estimates: Mapping[str, Mapping[str, AggregateInterval]],
    *,
    metrics: Sequence[str] | None = None,
    colors: Mapping[str, Any] | None = None,
    xlabel: str = "Score",
    ax: Any = None,
) -> list[Any]:
    """Point estimates and intervals of aggregate metrics: one panel per metric.

    Each algorithm is a row (the first on top), its interval a bar in its colour and its
    point estimate a black tick, as in Agarwal et al. (2021), Figure 9 (rliable's
    ``plot_interval_estimates``).

    Parameters
    ----------
    estimates : mapping algorithm -> metric -> AggregateInterval
        What :func:`rlci.stats.aggregate` returns (one score matrix per algorithm: 0-d
        estimates).
    metrics : sequence of str, optional
        The panels, in order (default: the first algorithm's metrics).
    colors : mapping of str to colour, optional
        A colour per algorithm; the others get the colour-blind-safe cycle in order.
    xlabel : str
        The x-axis label, shared by the panels.
    ax : matplotlib Axes or sequence of Axes, optional
        Where to draw, one Axes per metric (their own style is kept); default a new figure.

    Returns
    -------
    list of matplotlib.axes.Axes
        One per metric; ``axes[0].figure.savefig(path)`` writes the figure.

    Examples
    --------
    >>> import numpy as np
    >>> from rlci.plotting import plot_interval_estimates
    >>> from rlci.stats import aggregate
    >>> rng = np.random.default_rng(0)
    >>> scores = {"A": rng.normal(1.0, 0.3, (10, 4)), "B": rng.normal(0.8, 0.3, (10, 4))}
    >>> axes = plot_interval_estimates(aggregate(scores, n_resamples=500, rng=1))
    >>> [a.get_title() for a in axes]
    ['Median', 'IQM', 'Mean', 'Optimality gap']
    """
    algorithms, chosen, values = _estimates_iv(estimates, metrics)
    colours = _style.colour_map(algorithms, colors)
    if ax is None:
        fig, axes = _style.new_figure(
            len(chosen), 0.9 + 2.4 * len(chosen), 0.9 + 0.42 * len(algorithms)
        )
        fig.supxlabel(xlabel, fontsize=_style.LABEL_SIZE)
    else:
        axes = _style.axes_for(ax, len(chosen))
        for panel in axes:
            panel.set_xlabel(xlabel, fontsize=_style.LABEL_SIZE)
    from matplotlib.ticker import MaxNLocator

    for k, (panel, metric) in enumerate(zip(axes, chosen, strict=True)):
        _rows(panel, values[metric], [colours[name] for name in algorithms])
        panel.set_yticklabels(algorithms if k == 0 else [], fontsize=_style.LABEL_SIZE)
        panel.set_title(_style.METRIC_TITLES.get(metric, metric), fontsize=_style.TITLE_SIZE)
        panel.xaxis.set_major_locator(MaxNLocator(4))
    return axes


def _pairs_iv(probabilities: object) -> list[tuple[str, str, tuple[float, float, float]]]:
    """(X, Y, (estimate, low, high)) of each pair."""
    if not isinstance(probabilities, Mapping) or not probabilities:
        raise ValueError(
            "probabilities must be a non-empty mapping (X, Y) -> AggregateInterval (what "
            f"rlci.stats.pairwise_improvement returns); got {show(probabilities)}"
        )
    pairs = []
    for pair, interval in probabilities.items():
        if not isinstance(pair, tuple) or len(pair) != 2:
            raise TypeError(f"probabilities' keys must be (X, Y) name pairs; got {show(pair)}")
        where = f"probabilities[{pair!r}]"
        pairs.append((str(pair[0]), str(pair[1]), _scalar(interval, where)))
    return pairs


def plot_probability_of_improvement(
    probabilities: Mapping[tuple[str, str], AggregateInterval],
    *,
    colors: Mapping[str, Any] | None = None,
    xlabel: str = "P(X > Y)",
    ylabels: tuple[str, str] = ("Algorithm X", "Algorithm Y"),
    ax: Any = None,
) -> Any:
    """P(X > Y) of pairs of algorithms with their intervals: one row per pair.

    X is named on the left, Y on the right; the bar is the interval, in X's colour, the
    black tick the estimate, and the dashed line 0.5, where neither is better (Agarwal et
    al. 2021, Figure 3; rliable's ``plot_probability_of_improvement``).

    Parameters
    ----------
    probabilities : mapping (X, Y) -> AggregateInterval
        What :func:`rlci.stats.pairwise_improvement` returns (0-d estimates).
    colors : mapping of str to colour, optional
        A colour per algorithm; the others get the cycle in order of first appearance.
    xlabel : str
        The x-axis label.
    ylabels : (str, str)
        The labels of the left (X) and right (Y) axes.
    ax : matplotlib Axes, optional
        Where to draw (its own style is kept); default a new figure.

    Returns
    -------
    matplotlib.axes.Axes
        The Axes of the bars (Y's names are on its twin, ``ax.figure.axes[-1]``).

    Examples
    --------
    >>> import numpy as np
    >>> from rlci.plotting import plot_probability_of_improvement
    >>> from rlci.stats import pairwise_improvement
    >>> rng = np.random.default_rng(0)
    >>> scores = {name: rng.normal(mu, 0.3, 20) for name, mu in [("A", 1.0), ("B", 0.8)]}
    >>> ax = plot_probability_of_improvement(pairwise_improvement(scores, rng=1))
    >>> ax.get_xlabel()
    'P(X > Y)'
    """
    pairs = _pairs_iv(probabilities)
    colours = _style.colour_map([name for x, y, _ in pairs for name in (x, y)], colors)
    if ax is None:
        _, (ax,) = _style.new_figure(1, 4.8, 0.9 + 0.42 * len(pairs))
    else:
        ax = _style.axes_for(ax, 1)[0]
    values = [value for _, _, value in pairs]
    _rows(ax, values, [colours[x] for x, _, _ in pairs])
    ax.axvline(0.5, color=_style.REFERENCE, ls="--", lw=1.0, zorder=0)
    low = min(0.5, *(v[1] for v in values))
    high = max(0.5, *(v[2] for v in values))
    pad = 0.08 * max(high - low, 0.1)
    ax.set_xlim(max(0.0, low - pad), min(1.0, high + pad))
    from matplotlib.ticker import MultipleLocator

    ax.xaxis.set_major_locator(MultipleLocator(0.1 if high - low <= 0.5 else 0.25))  # 0.5 a tick
    ax.set_yticklabels([x for x, _, _ in pairs], fontsize=_style.LABEL_SIZE)
    ax.set_xlabel(xlabel, fontsize=_style.LABEL_SIZE)
    ax.set_ylabel(ylabels[0], fontsize=_style.LABEL_SIZE)
    twin = ax.twinx()
    twin.set_ylim(ax.get_ylim())
    twin.set_yticks(ax.get_yticks(), [y for _, y, _ in pairs], fontsize=_style.LABEL_SIZE)
    twin.set_ylabel(ylabels[1], fontsize=_style.LABEL_SIZE)
    twin.tick_params(axis="y", length=0)
    for side in ("left", "right", "top"):
        twin.spines[side].set_visible(False)
    return ax
