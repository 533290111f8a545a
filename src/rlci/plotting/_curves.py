"""Curves with interval bands: performance profiles, and learning curves of stored runs."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from rlci._typing import FloatArray, RNGLike
from rlci._validation import check_choice, check_int, show
from rlci.plotting import _style
from rlci.stats import PerformanceProfile, aggregate

CURVE_STATISTICS: tuple[str, ...] = ("mean", "iqm")
"""What a learning curve shows at each episode: the mean or the IQM over runs."""

_PROFILE_LABELS = {
    "score": "Fraction of runs with score > τ",
    "average_score": "Fraction of tasks with mean score > τ",
}

_CURVE_LABELS = {"mean": "mean", "iqm": "IQM"}

_FRAME_COLUMNS = ("run", "episode", "metric", "value")


def _band(
    ax: Any, x: FloatArray, y: FloatArray, low: FloatArray, high: FloatArray, **line: Any
) -> None:
    """A line with its interval as a light band of the same colour."""
    ax.plot(x, y, lw=2.0, **line)
    ax.fill_between(x, low, high, color=line["color"], alpha=0.2, lw=0)


def plot_performance_profiles(
    profiles: Mapping[str, PerformanceProfile],
    *,
    colors: Mapping[str, Any] | None = None,
    xlabel: str = "Score (τ)",
    ax: Any = None,
) -> Any:
    """Performance profiles with pointwise interval bands, one line per algorithm.

    The fraction of runs (or tasks) scoring above each tau (Agarwal et al. 2021, section
    4.2 and Figure 5; rliable's ``plot_performance_profiles``): a curve above another
    everywhere is stochastically better. The bands are pointwise intervals, one per tau.

    Parameters
    ----------
    profiles : mapping of str to PerformanceProfile
        What :func:`rlci.stats.performance_profiles` returns: one profile (1-D) per
        algorithm, all of one kind.
    colors : mapping of str to colour, optional
        A colour per algorithm; the others get the colour-blind-safe cycle in order.
    xlabel : str
        The x-axis label.
    ax : matplotlib Axes, optional
        Where to draw (its own style is kept); default a new figure.

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> import numpy as np
    >>> from rlci.plotting import plot_performance_profiles
    >>> from rlci.stats import performance_profiles
    >>> rng = np.random.default_rng(0)
    >>> scores = {"A": rng.normal(1.0, 0.3, (10, 4)), "B": rng.normal(0.8, 0.3, (10, 4))}
    >>> taus = np.linspace(0.0, 2.0, 41)
    >>> ax = plot_performance_profiles(performance_profiles(scores, taus, rng=1))
    >>> len(ax.lines)
    2
    """
    if not isinstance(profiles, Mapping) or not profiles:
        raise ValueError(
            "profiles must be a non-empty mapping algorithm -> PerformanceProfile (what "
            f"rlci.stats.performance_profiles returns); got {show(profiles)}"
        )
    for name, profile in profiles.items():
        if not isinstance(profile, PerformanceProfile):
            raise TypeError(
                f"profiles[{name!r}] must be a PerformanceProfile; got {type(profile).__name__}"
            )
        if profile.fraction.ndim != 1:
            raise ValueError(
                f"profiles[{name!r}] holds a batch of profiles (shape "
                f"{profile.fraction.shape}); give one profile per algorithm"
            )
    kinds = {profile.kind for profile in profiles.values()}
    if len(kinds) > 1:
        raise ValueError(f"profiles must all be of one kind; got kinds {sorted(kinds)}")
    colours = _style.colour_map([str(name) for name in profiles], colors)
    if ax is None:
        _, (ax,) = _style.new_figure(1, 5.2, 3.6)
    else:
        ax = _style.axes_for(ax, 1)[0]
    for name, profile in profiles.items():
        line = {"color": colours[str(name)], "label": str(name)}
        _band(ax, profile.thresholds, profile.fraction, profile.low, profile.high, **line)
    ax.set_ylim(-0.02, 1.02)
    ax.set_yticks([0.0, 0.25, 0.5, 0.75, 1.0])
    ax.set_xlabel(xlabel, fontsize=_style.LABEL_SIZE)
    ax.set_ylabel(_PROFILE_LABELS[kinds.pop()], fontsize=_style.LABEL_SIZE)
    _style.legend(ax, loc="upper right")
    return ax


# --------------------------------------------------------------------------- learning curves


def _trailing_mean(values: FloatArray, window: int) -> FloatArray:
    """Mean of each episode's last ``window`` values along axis 0 (fewer at the start)."""
    if window == 1:
        return values
    sums = np.cumsum(values, axis=0)
    shifted = np.zeros_like(sums)
    shifted[window:] = sums[:-window]
    counts = np.minimum(np.arange(1, values.shape[0] + 1), window).astype(np.float64)
    means: FloatArray = (sums - shifted) / counts[:, None]
    return means


def _curve_scores(rows: Any, key: str) -> tuple[FloatArray, FloatArray]:
    """Episodes (E,) and values (E, N) of one curve's rows: one column per run."""
    try:
        table = rows.pivot(index="episode", columns="run", values="value").sort_index()
    except ValueError:
        raise ValueError(
            f"{key} has several values per (run, episode); filter the frame to one setting "
            "per curve (or choose by='setting_id')"
        ) from None
    values = table.to_numpy(dtype=np.float64, na_value=np.nan)
    if np.isnan(values).any():
        raise ValueError(f"{key}: its runs have different episodes; every run needs them all")
    if values.shape[1] < 2:
        raise ValueError(f"{key} has {values.shape[1]} run; an interval needs at least 2")
    return table.index.to_numpy(dtype=np.float64), values


def _curves_iv(frame: Any, metric: str, by: str) -> dict[str, tuple[FloatArray, FloatArray]]:
    """Episodes and (E, N) values of each curve, in order of first appearance."""
    columns = getattr(frame, "columns", None)
    if columns is None or not hasattr(frame, "pivot"):
        raise TypeError(
            f"frame must be a pandas DataFrame (rlci.experiments.load_results); got {show(frame)}"
        )
    missing = [c for c in (by, *_FRAME_COLUMNS) if c not in columns]
    if missing:
        raise ValueError(f"frame has no column(s) {missing}; it has {list(columns)}")
    metrics = list(dict.fromkeys(frame["metric"]))
    if metric not in metrics:
        raise ValueError(f"metric must be one of the frame's metrics {metrics}; got {metric!r}")
    rows = frame[frame["metric"] == metric]
    if "diverged" in columns:  # a diverged run's later episodes hold placeholders
        rows = rows[~rows["diverged"].astype(bool)]
    if rows["episode"].isna().any():
        raise ValueError(f"metric {metric!r} has rows without an episode: no learning curve")
    curves = {}
    for key, part in rows.groupby(by, sort=False):
        name = str(key)
        if by != "setting_id" and "setting_id" in columns and part["setting_id"].nunique() > 1:
            raise ValueError(
                f"{by}={name!r} holds several settings ({part['setting_id'].nunique()}); "
                "filter the frame to one setting each, or choose by='setting_id'"
            )
        curves[name] = _curve_scores(part, f"{by}={name!r}")
    if not curves:
        raise ValueError(f"frame has no rows of metric {metric!r} outside diverged runs")
    return curves


def plot_learning_curves(
    frame: Any,
    *,
    metric: str = "return",
    by: str = "setting_id",
    statistic: str = "mean",
    window: int = 1,
    alpha: float = 0.05,
    n_resamples: int = 2000,
    rng: RNGLike = None,
    colors: Mapping[str, Any] | None = None,
    ax: Any = None,
) -> Any:
    """Learning curves of stored runs: a statistic over runs per episode, with a band.

    At each episode the runs' values of ``metric`` (optionally a trailing mean over
    ``window`` episodes first) are summarised by their mean or IQM with a stratified
    bootstrap interval over runs (:func:`rlci.stats.aggregate`, one task; the bands are
    pointwise, one interval per episode). Diverged runs are left out, as in the report.

    Parameters
    ----------
    frame : pandas.DataFrame
        Rows of :func:`rlci.experiments.load_results` (columns ``run``, ``episode``,
        ``metric``, ``value`` and ``by``), filtered to the curves wanted.
    metric : str
        The metric to draw (``return``, ``steps``, ...).
    by : str
        The column whose values are the curves (default one curve per setting).
    statistic : {"mean", "iqm"}
        The line: the mean or the interquartile mean of the runs.
    window : int
        Episodes per trailing mean of each run, before the statistic (1: none).
    alpha, n_resamples, rng
        As for :func:`rlci.stats.aggregate_mean`: 1 - the bands' confidence level, B and
        the source of the resamples (the same seed gives the same bands).
    colors : mapping of str to colour, optional
        A colour per curve (a value of ``by``); the others get the cycle in order.
    ax : matplotlib Axes, optional
        Where to draw (its own style is kept); default a new figure.

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> from rlci.plotting import plot_learning_curves
    >>> rng = np.random.default_rng(0)
    >>> runs, episodes = np.meshgrid(np.arange(5), np.arange(30), indexing="ij")
    >>> frame = pd.DataFrame({"setting_id": "demo", "run": runs.ravel(),
    ...     "episode": episodes.ravel(), "metric": "return",
    ...     "value": np.log1p(episodes.ravel()) + rng.normal(0, 0.3, runs.size)})
    >>> ax = plot_learning_curves(frame, window=5, n_resamples=500, rng=1)
    >>> ax.get_xlabel(), len(ax.collections)
    ('Episode', 1)
    """
    curves = _curves_iv(frame, metric, by)
    stat = check_choice(statistic, "statistic", CURVE_STATISTICS)
    width = check_int(window, "window", minimum=1)
    scores = {
        name: _trailing_mean(values, width)[:, :, None] for name, (_, values) in curves.items()
    }
    estimates = aggregate(scores, stat, alpha=alpha, n_resamples=n_resamples, rng=rng)
    colours = _style.colour_map(curves, colors)
    if ax is None:
        _, (ax,) = _style.new_figure(1, 6.0, 3.8)
    else:
        ax = _style.axes_for(ax, 1)[0]
    for name, (episodes, _) in curves.items():
        e = estimates[name][stat]
        _band(ax, episodes, e.estimate, e.low, e.high, color=colours[name], label=name)
    smoothed = f", trailing mean of {width} episodes" if width > 1 else ""
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("Episode", fontsize=_style.LABEL_SIZE)
    ax.set_ylabel(f"{metric}, {_CURVE_LABELS[stat]} of runs", fontsize=_style.LABEL_SIZE)
    ax.set_title(
        f"{1 - alpha:.0%} bootstrap intervals over runs{smoothed}",
        fontsize=_style.LEGEND_SIZE,
        loc="left",
    )
    _style.legend(ax, loc="upper left", bbox_to_anchor=(0.0, -0.16))
    return ax
