"""The look of rlci's figures: a colour-blind-safe cycle, readable fonts, no chart junk.

matplotlib is imported inside the functions, so importing :mod:`rlci.plotting` costs
nothing until a figure is drawn. Figures are ``matplotlib.figure.Figure`` objects made
directly (not through pyplot): no display or backend is needed, nothing is left open in
pyplot's registry, and ``fig.savefig(path)`` writes them.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from rlci._validation import show

COLOURS: tuple[str, ...] = (
    "#0072B2",  # blue
    "#E69F00",  # orange
    "#009E73",  # bluish green
    "#D55E00",  # vermillion
    "#CC79A7",  # reddish purple
    "#56B4E9",  # sky blue
    "#F0E442",  # yellow
    "#000000",  # black
)
"""Okabe & Ito's palette (2008), distinguishable under the common colour-vision
deficiencies; yellow and black come last (yellow is faint on white, black is the colour
of point estimates)."""

REFERENCE = "0.45"
"""Grey of reference lines (P(X > Y) = 0.5)."""

LABEL_SIZE = 11
TICK_SIZE = 10
TITLE_SIZE = 12
LEGEND_SIZE = 9

METRIC_TITLES = {
    "median": "Median",
    "iqm": "IQM",
    "mean": "Mean",
    "optimality_gap": "Optimality gap",
    "probability_of_improvement": "P(X > Y)",
}
"""Panel title of each aggregate metric."""


def colour_map(names: Iterable[str], colors: Mapping[str, Any] | None) -> dict[str, Any]:
    """A colour per name: ``colors[name]`` where given, else the cycle in order of names."""
    unique = list(dict.fromkeys(names))
    if colors is not None and not isinstance(colors, Mapping):
        raise TypeError(f"colors must be a mapping from names to colours; got {show(colors)}")
    given = dict(colors or {})
    cycle = iter(COLOURS * (len(unique) // len(COLOURS) + 1))
    return {name: given[name] if name in given else next(cycle) for name in unique}


def new_figure(ncols: int, width: float, height: float) -> tuple[Any, list[Any]]:
    """A Figure of ``ncols`` styled Axes side by side, laid out by constrained layout."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    axes = list(fig.subplots(1, ncols, squeeze=False)[0])
    for ax in axes:
        style_axes(ax)
    return fig, axes


def style_axes(ax: Any) -> None:
    """Give ``ax`` the look of rlci's figures: readable ticks, a light grid behind the
    data, no top and right spines.

    Every Axes that :mod:`rlci.plotting` makes is styled so; this is for Axes of one's own,
    e.g. a figure laid out by hand whose panels are then passed to the plotting functions
    as ``ax=``.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The Axes, changed in place.

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> from rlci.plotting import style_axes
    >>> fig = Figure(layout="constrained")
    >>> ax = fig.subplots()
    >>> style_axes(ax)
    >>> ax.spines["top"].get_visible()
    False
    """
    ax.tick_params(labelsize=TICK_SIZE)
    ax.grid(True, alpha=0.3, linewidth=0.8)
    ax.set_axisbelow(True)
    ax.spines["top"].set_visible(False)
    ax.spines["right"].set_visible(False)


def axes_for(ax: object, n: int, name: str = "ax") -> list[Any]:
    """``ax`` as a list of ``n`` Axes: one Axes (n = 1) or a sequence of n."""
    from matplotlib.axes import Axes

    given = [ax] if isinstance(ax, Axes) else ax
    if not isinstance(given, Sequence) or not all(isinstance(a, Axes) for a in given):
        raise TypeError(f"{name} must be a matplotlib Axes or a sequence of them; got {show(ax)}")
    if len(given) != n:
        raise ValueError(f"{name} must hold {n} Axes (one per panel); got {len(given)}")
    return list(given)


def legend(ax: Any, **kwargs: Any) -> None:
    """A frameless legend in the legend font size."""
    ax.legend(frameon=False, fontsize=LEGEND_SIZE, **kwargs)
