"""The figure of ``rlci compare --plot FILE``: a :class:`Comparison` drawn with rlci.plotting.

Three panels: the mean and the IQM of A's and B's per-run scores with their stratified
bootstrap intervals (:func:`rlci.plotting.plot_interval_estimates`), and P(A beats B) with
its interval (:func:`rlci.plotting.plot_probability_of_improvement`). The figure shows the
numbers the table prints; nothing is recomputed.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from rlci._validation import show
from rlci.experiments._files import write_atomically
from rlci.experiments.compare import Comparison
from rlci.experiments.store import db_path
from rlci.plotting import (
    COLOURS,
    plot_interval_estimates,
    plot_probability_of_improvement,
    style_axes,
)

FIGURE_FORMATS: tuple[str, ...] = ("png", "pdf", "svg")
"""File formats of the comparison figure, by the file's suffix."""


def figure_format(path: str | os.PathLike[str]) -> str:
    """The format named by ``path``'s suffix, or ValueError naming the ones supported."""
    suffix = Path(path).suffix.lower().lstrip(".")
    if suffix not in FIGURE_FORMATS:
        raise ValueError(f"--plot must name a .png, .pdf or .svg file; got {show(str(path))}")
    return suffix


def _label(comparison: Comparison, side: str) -> str:
    """``A: <setting id without its experiment>``."""
    setting = getattr(comparison, side.lower()).setting_id
    return f"{side}: {setting.removeprefix(comparison.experiment + '/')}"


def plot_comparison(comparison: Comparison) -> Any:
    """The comparison's figure: mean and IQM of A and B, and P(A beats B).

    Parameters
    ----------
    comparison : Comparison
        What :func:`rlci.experiments.compare.compare_settings` returns.

    Returns
    -------
    matplotlib.figure.Figure
        Three panels; ``fig.savefig(path)`` writes it.
    """
    from matplotlib.figure import Figure

    c = comparison
    labels = {"A": _label(c, "A"), "B": _label(c, "B")}
    colours = {labels["A"]: COLOURS[0], labels["B"]: COLOURS[1], "A": COLOURS[0]}
    fig = Figure(figsize=(10.5, 2.8), layout="constrained")
    halves: Any = fig.subfigures(1, 2, width_ratios=[2.1, 1.0])
    left, right = halves
    axes = [*left.subplots(1, 2), right.subplots()]
    for ax in axes:
        style_axes(ax)
    estimates = {
        labels["A"]: {"mean": c.a.mean, "iqm": c.a.iqm},
        labels["B"]: {"mean": c.b.mean, "iqm": c.b.iqm},
    }
    better = "higher" if c.higher_is_better else "lower"
    plot_interval_estimates(estimates, colors=colours, xlabel="", ax=axes[:2])
    left.supxlabel(f"{c.metric}, {c.reduce} per run ({better} is better)", fontsize=11)
    plot_probability_of_improvement(
        {("A", "B"): c.a_beats_b},
        colors=colours,
        xlabel="P(a run of A beats a run of B)",
        ylabels=("", ""),
        ax=axes[2],
    )
    axes[2].set_title("Probability of improvement", fontsize=12)
    fig.suptitle(
        f"{c.experiment}: {1.0 - c.alpha:.0%} stratified bootstrap intervals over runs "
        f"(B = {c.n_resamples}, seed {c.seed})",
        fontsize=10,
        x=0.0,
        ha="left",
    )
    return fig


def save_comparison_figure(
    comparison: Comparison, path: str | os.PathLike[str], out_dir: str | os.PathLike[str]
) -> Path:
    """Write :func:`plot_comparison` to ``path`` (format by suffix), atomically.

    ``out_dir`` is the folder of the results store read, which is never written over.
    """
    kind = figure_format(path)
    fig = plot_comparison(comparison)
    return write_atomically(
        Path(path),
        lambda handle: fig.savefig(handle, format=kind, dpi=150),
        store=db_path(out_dir),
    )
