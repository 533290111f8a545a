"""Shared figure style: Agg backend, readable fonts, one colour per policy everywhere.

matplotlib is imported on first use (the CLI imports the experiment modules to list
them, and should not pay for matplotlib unless it draws).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

POLICY_COLOURS = {
    "greedy": "#CC79A7",
    "epsilon_greedy": "#CC79A7",
    "softmax": "#56B4E9",
    "optimistic": "#E69F00",
    "normal_ucb": "#009E73",
    "bootstrap_ucb": "#0072B2",
    "normal_ucb_restart": "#F0E442",
    "bootstrap_ucb_restart": "#D55E00",
    "fixed": "#555555",
    "bootstrap": "#0072B2",
    "normal": "#009E73",
    "control": "#D55E00",
    "bootstrap_value": "#56B4E9",
    "normal_value": "#E69F00",
}
"""Colour of each policy (and lambda rule), from Okabe and Ito's palette (2008), which stays
distinguishable under the common colour-vision deficiencies (:mod:`rlci.plotting` uses the
same); bootstrap is blue in every figure, and no policy is grey (grey is the colour of
reference lines). A colour repeats only between names that no experiment draws together
(greedy and ε-greedy, for example)."""

POLICY_STYLES = {
    "greedy": ":",
    "epsilon_greedy": (0, (5, 2, 1, 2)),
    "softmax": "-.",
    "optimistic": "--",
    "normal_ucb": (0, (3, 1, 1, 1, 1, 1)),
    "bootstrap_ucb": "-",
    "bootstrap_ucb_restart": (0, (6, 2)),
    "normal_ucb_restart": (0, (2, 2)),
    "control": ":",
    "bootstrap_value": "--",
    "normal_value": "-.",
}
"""Line style of each policy, so that lines stay apart in grey print and where colours meet."""

POLICY_LABELS = {
    "greedy": "greedy (control)",
    "bootstrap_ucb_restart": "bootstrap UCB + restart",
    "normal_ucb_restart": "normal UCB + restart",
    "control": "no-interval control",
    "bootstrap_value": "bootstrap-tuned λ, unvisited=value",
    "normal_value": "normal-tuned λ, unvisited=value",
    "epsilon_greedy": "ε-greedy",
    "softmax": "softmax",
    "optimistic": "optimistic init.",
    "normal_ucb": "normal-interval UCB",
    "bootstrap_ucb": "bootstrap UCB",
    "bootstrap_ucb_ideal": "bootstrap UCB, ideal (B = ∞)",
    "fixed": "fixed λ",
    "bootstrap": "bootstrap-tuned λ",
    "normal": "normal-tuned λ",
}
"""Legend label of each policy."""

STYLE: dict[str, Any] = {
    "font.size": 11,
    "axes.titlesize": 12,
    "axes.labelsize": 11,
    "legend.fontsize": 9,
    "xtick.labelsize": 10,
    "ytick.labelsize": 10,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "figure.dpi": 100,
    "savefig.dpi": 150,
    "savefig.bbox": "tight",
}
"""rcParams of every report figure."""


def colour(group: str) -> str:
    """The colour of a policy or rule (a neutral grey for unknown names)."""
    return POLICY_COLOURS.get(group, "#333333")


def style(group: str) -> Any:
    """The line style of a policy or rule (solid for unknown names)."""
    return POLICY_STYLES.get(group, "-")


def label(group: str) -> str:
    """The legend label of a policy or rule."""
    return POLICY_LABELS.get(group, group)


def _pyplot() -> Any:
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def figure(ncols: int = 1, *, width: float = 6.4, height: float = 4.0) -> tuple[Any, Any]:
    """A new figure with ``ncols`` axes in the report style."""
    plt = _pyplot()
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(
            1, ncols, figsize=(width * ncols if ncols > 1 else width, height), squeeze=False
        )
    for ax in axes.ravel():
        _apply_style(ax)
    return fig, axes.ravel() if ncols > 1 else axes[0, 0]


def panels(n: int, *, ncols: int, width: float = 3.2, height: float = 2.6) -> tuple[Any, list[Any]]:
    """Small multiples: ``n`` axes on a grid of ``ncols`` columns sharing x and y (the
    unused cells of the last row are hidden)."""
    plt = _pyplot()
    nrows = -(-n // ncols)
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(
            nrows,
            ncols,
            figsize=(width * ncols, height * nrows),
            sharex=True,
            sharey=True,
            squeeze=False,
        )
    flat = list(axes.ravel())
    for ax in flat[n:]:
        ax.set_visible(False)
    for ax in flat[:n]:
        _apply_style(ax)
    return fig, flat[:n]


def bars_and_panels(
    n: int, *, ncols: int, width: float = 3.2, height: float = 2.6
) -> tuple[Any, Any, list[Any]]:
    """A bar chart in its own column at the left, then ``n`` small multiples on a grid of
    ``ncols`` columns sharing x and y with each other (not with the bars)."""
    plt = _pyplot()
    nrows = -(-n // ncols)
    with plt.rc_context(STYLE):
        fig = plt.figure(figsize=(width * (ncols + 1), height * nrows))
        grid = fig.add_gridspec(nrows, ncols + 1)
        bars = fig.add_subplot(grid[:, 0])
        axes: list[Any] = []
        for k in range(n):
            share = axes[0] if axes else None
            axes.append(
                fig.add_subplot(grid[k // ncols, 1 + k % ncols], sharex=share, sharey=share)
            )
    for ax in [bars, *axes]:
        _apply_style(ax)
    return fig, bars, axes


def _apply_style(ax: Any) -> None:
    """rcParams are read at creation; apply the grid/spines explicitly as well."""
    ax.grid(True, alpha=0.3)
    ax.spines["top"].set_visible(False)
    ax.spines["right"].set_visible(False)


def band(
    ax: Any,
    x: np.ndarray,
    mean: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    group: str,
    text: str | None = None,
    **kwargs: Any,
) -> None:
    """A mean line with a shaded 95% band in the group's colour (no band where it is NaN,
    e.g. from a single run)."""
    kwargs.setdefault("ls", style(group))
    ax.plot(x, mean, color=colour(group), label=text or label(group), lw=1.8, **kwargs)
    finite = np.isfinite(low) & np.isfinite(high)
    if finite.any():
        ax.fill_between(
            x,
            np.where(finite, low, 0.0),
            np.where(finite, high, 0.0),
            where=finite,
            color=colour(group),
            alpha=0.15,
            lw=0,
        )


def room_panel(ax: Any, first: bool) -> None:
    """Finish a trajectory panel: axis labels (y on the first panel only), legend below."""
    ax.title.set_fontsize(9)
    ax.set_xlabel("x (room units)")
    ax.set_ylabel("y (room units)" if first else "")
    if ax.get_legend() is not None:
        ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.24), frameon=False)


def save(fig: Any, out_dir: Path, name: str) -> str:
    """Save ``fig`` as ``out_dir/name`` (PNG, written atomically) and close it; returns
    the file name."""
    from rlci.experiments._files import write_atomically

    plt = _pyplot()
    try:
        with plt.rc_context(STYLE):
            write_atomically(out_dir / name, lambda handle: fig.savefig(handle, format="png"))
    finally:
        plt.close(fig)
    return name
