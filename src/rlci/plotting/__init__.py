"""Figures of interval estimates across runs, in the style of rliable (Agarwal et al. 2021).

- :func:`plot_interval_estimates`: point estimates and intervals of aggregate metrics, one
  panel per metric (:func:`rlci.stats.aggregate`);
- :func:`plot_probability_of_improvement`: P(X > Y) of pairs of algorithms
  (:func:`rlci.stats.pairwise_improvement`);
- :func:`plot_performance_profiles`: performance profiles with bands
  (:func:`rlci.stats.performance_profiles`);
- :func:`plot_learning_curves`: the mean or IQM over runs per episode with bands, from the
  tidy frame of :func:`rlci.experiments.load_results`.

Each function draws on the ``ax`` given or on a new figure (a ``matplotlib.figure.Figure``
made without pyplot, so no display is needed) and returns the Axes. Figures use Okabe and
Ito's colour-blind-safe palette (:data:`COLOURS`); :func:`style_axes` gives Axes of one's
own (a panel drawn beside rlci's) the same look. matplotlib is imported when a figure is
drawn, never by ``import rlci`` or ``import rlci.plotting``; this module reads results and
never runs an experiment (it imports :mod:`rlci.stats` only).
"""

from __future__ import annotations

from rlci.plotting._curves import CURVE_STATISTICS, plot_learning_curves, plot_performance_profiles
from rlci.plotting._intervals import plot_interval_estimates, plot_probability_of_improvement
from rlci.plotting._style import COLOURS, style_axes

__all__ = [
    "COLOURS",
    "CURVE_STATISTICS",
    "plot_interval_estimates",
    "plot_learning_curves",
    "plot_performance_profiles",
    "plot_probability_of_improvement",
    "style_axes",
]
