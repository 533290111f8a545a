"""rlci.plotting and ``rlci compare --plot``: figures built on Agg with the artists expected."""

from __future__ import annotations

import re
import subprocess
import sys

import matplotlib
import numpy as np
import pytest
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from rlci.cli import main
from rlci.experiments import SerialExecutor, get_experiment, run_experiment
from rlci.plotting import (
    COLOURS,
    plot_interval_estimates,
    plot_learning_curves,
    plot_performance_profiles,
    plot_probability_of_improvement,
)
from rlci.stats import aggregate, aggregate_mean, pairwise_improvement, performance_profiles

matplotlib.use("Agg")

FAST = {"n_resamples": 200}


def _scores():
    rng = np.random.default_rng(0)
    return {name: rng.normal(mu, 0.3, (8, 3)) for name, mu in [("A", 1.0), ("B", 0.8), ("C", 0.5)]}


def _bars(ax):
    return [p for p in ax.patches if isinstance(p, Rectangle)]


def _tick_texts(ax):
    return [t.get_text() for t in ax.get_yticklabels()]


def test_importing_rlci_and_its_plotting_module_does_not_import_matplotlib():
    code = "import sys, rlci, rlci.stats, rlci.plotting; print('matplotlib' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "False"


# --------------------------------------------------------------------------- interval estimates


def test_interval_estimates_one_panel_per_metric_one_bar_per_algorithm():
    estimates = aggregate(_scores(), ("iqm", "optimality_gap"), rng=1, **FAST)
    axes = plot_interval_estimates(estimates, xlabel="normalised score")
    assert [ax.get_title() for ax in axes] == ["IQM", "Optimality gap"]
    assert _tick_texts(axes[0]) == ["A", "B", "C"] and _tick_texts(axes[1]) == ["", "", ""]
    assert axes[0].figure.get_supxlabel() == "normalised score"
    for ax, metric in zip(axes, ("iqm", "optimality_gap"), strict=True):
        bars = _bars(ax)
        assert len(bars) == 3
        for bar, name in zip(bars, "ABC", strict=True):
            interval = estimates[name][metric]
            assert bar.get_x() == pytest.approx(float(interval.low))
            assert bar.get_x() + bar.get_width() == pytest.approx(float(interval.high))
        (ticks,) = [c for c in ax.collections if isinstance(c, LineCollection)]
        xs = [segment[0][0] for segment in ticks.get_segments()]
        assert xs == pytest.approx([float(estimates[n][metric].estimate) for n in "ABC"])
    colours = [to_rgb(bar.get_facecolor()) for bar in _bars(axes[0])]
    assert colours == [to_rgb(c) for c in COLOURS[:3]]


def test_interval_estimates_on_given_axes_with_chosen_metrics_and_colours():
    estimates = aggregate(_scores(), rng=1, **FAST)
    fig = Figure()
    given = list(fig.subplots(1, 2))
    axes = plot_interval_estimates(
        estimates, metrics=["mean", "median"], colors={"B": "black"}, ax=given
    )
    assert axes == given
    assert [ax.get_title() for ax in axes] == ["Mean", "Median"]
    assert [ax.get_xlabel() for ax in axes] == ["Score", "Score"]
    assert to_rgb(_bars(axes[0])[1].get_facecolor()) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize(
    ("make", "kwargs", "error", "match"),
    [
        (lambda e: {}, {}, ValueError, "non-empty mapping"),
        (lambda e: e, {"metrics": ["iqm", "max"]}, ValueError, r"has no metric 'max'"),
        (lambda e: {"A": {"iqm": 1.0}}, {}, TypeError, r"\['A'\]\['iqm'\] must be an Aggreg"),
        (lambda e: e, {"ax": Figure().subplots()}, ValueError, r"must hold 4 Axes"),
        (lambda e: e, {"ax": "axes"}, TypeError, "ax must be a matplotlib Axes"),
        (lambda e: e, {"colors": ["red"]}, TypeError, "colors must be a mapping"),
    ],
)
def test_interval_estimates_bad_input(make, kwargs, error, match):
    estimates = aggregate(_scores(), rng=1, **FAST)
    with pytest.raises(error, match=match):
        plot_interval_estimates(make(estimates), **kwargs)


def test_a_batch_of_intervals_is_not_one_row():
    curve = {"A": np.random.default_rng(0).normal(size=(4, 6, 2))}
    with pytest.raises(ValueError, match=r"holds a batch of shape \(4,\)"):
        plot_interval_estimates(aggregate(curve, "mean", rng=0, **FAST))


# --------------------------------------------------------------------------- pairs, profiles


def test_probability_of_improvement_one_row_per_pair_x_left_y_right():
    probabilities = pairwise_improvement(_scores(), rng=2, **FAST)
    ax = plot_probability_of_improvement(probabilities)
    assert len(_bars(ax)) == 3
    assert _tick_texts(ax) == ["A", "A", "B"]
    twin = ax.figure.axes[-1]
    assert _tick_texts(twin) == ["B", "C", "C"]
    assert ax.get_xlabel() == "P(X > Y)" and twin.get_ylabel() == "Algorithm Y"
    assert any(list(line.get_xdata()) == [0.5, 0.5] for line in ax.lines)
    low, high = ax.get_xlim()
    assert 0.0 <= low <= min(float(p.low) for p in probabilities.values())
    assert max(float(p.high) for p in probabilities.values()) <= high <= 1.0


def test_probability_of_improvement_bad_keys():
    probabilities = pairwise_improvement(_scores(), rng=2, **FAST)
    with pytest.raises(TypeError, match=r"keys must be \(X, Y\) name pairs"):
        plot_probability_of_improvement({"A>B": probabilities[("A", "B")]})


def test_performance_profiles_a_line_and_a_band_per_algorithm():
    taus = np.linspace(0.0, 2.0, 21)
    profiles = performance_profiles(_scores(), taus, rng=3, **FAST)
    ax = plot_performance_profiles(profiles)
    assert len(ax.lines) == 3
    assert len([c for c in ax.collections if isinstance(c, PolyCollection)]) == 3
    np.testing.assert_array_equal(ax.lines[1].get_ydata(), profiles["B"].fraction)
    assert ax.get_ylabel() == "Fraction of runs with score > τ"
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["A", "B", "C"]


def test_performance_profiles_of_two_kinds_or_a_batch_are_refused():
    taus = np.linspace(0.0, 2.0, 5)
    scores = _scores()
    mixed = {
        **performance_profiles({"A": scores["A"]}, taus, rng=0, **FAST),
        **performance_profiles({"B": scores["B"]}, taus, kind="average_score", rng=0, **FAST),
    }
    with pytest.raises(ValueError, match="of one kind"):
        plot_performance_profiles(mixed)
    batch = performance_profiles({"A": np.ones((2, 4, 3))}, taus, rng=0, **FAST)
    with pytest.raises(ValueError, match="holds a batch of profiles"):
        plot_performance_profiles(batch)


# --------------------------------------------------------------------------- learning curves


def _frame(n_runs=4, n_episodes=12, settings=("s1", "s2")):
    pd = pytest.importorskip("pandas")
    rng = np.random.default_rng(5)
    rows = [
        {
            "setting_id": setting,
            "group": "g",
            "run": run,
            "episode": episode,
            "diverged": False,
            "metric": metric,
            "value": float(k + episode + rng.normal()),
        }
        for k, setting in enumerate(settings)
        for run in range(n_runs)
        for episode in range(n_episodes)
        for metric in ("return", "steps")
    ]
    return pd.DataFrame(rows)


def _values(frame, setting):
    rows = frame[(frame.setting_id == setting) & (frame.metric == "return") & ~frame.diverged]
    return rows.pivot(index="episode", columns="run", values="value").to_numpy()


def test_learning_curves_draw_the_mean_over_runs_with_a_band_per_setting():
    frame = _frame()
    ax = plot_learning_curves(frame, rng=0, **FAST)
    assert [line.get_label() for line in ax.lines] == ["s1", "s2"]
    assert len([c for c in ax.collections if isinstance(c, PolyCollection)]) == 2
    np.testing.assert_allclose(ax.lines[0].get_ydata(), _values(frame, "s1").mean(axis=1))
    np.testing.assert_array_equal(ax.lines[0].get_xdata(), np.arange(12))
    assert ax.get_xlabel() == "Episode" and ax.get_ylabel() == "return, mean of runs"


def test_learning_curve_bands_are_the_stratified_bootstrap_and_reproducible():
    frame = _frame(settings=("s1",))
    first = plot_learning_curves(frame, rng=9, **FAST)
    again = plot_learning_curves(frame, rng=9, **FAST)
    paths = [ax.collections[0].get_paths()[0].vertices for ax in (first, again)]
    np.testing.assert_array_equal(*paths)
    interval = aggregate_mean(
        _values(frame, "s1")[:, :, None], rng=np.random.SeedSequence(9).spawn(1)[0], **FAST
    )
    band = paths[0][:, 1]
    assert set(np.round(interval.low, 12)) <= set(np.round(band, 12))
    assert set(np.round(interval.high, 12)) <= set(np.round(band, 12))


def test_learning_curves_trailing_mean_and_iqm():
    frame = _frame(settings=("s1",))
    values = _values(frame, "s1")
    ax = plot_learning_curves(frame, window=3, rng=0, **FAST)
    smoothed = np.array([values[max(0, e - 2) : e + 1].mean(axis=0) for e in range(12)])
    np.testing.assert_allclose(ax.lines[0].get_ydata(), smoothed.mean(axis=1))
    ax = plot_learning_curves(frame, statistic="iqm", rng=0, **FAST)
    middle = np.sort(values, axis=1)[:, 1:3].mean(axis=1)  # 4 runs: cut 1 at each end
    np.testing.assert_allclose(ax.lines[0].get_ydata(), middle)
    assert ax.get_ylabel() == "return, IQM of runs"


def test_diverged_runs_are_left_out():
    frame = _frame(n_runs=5, settings=("s1",))
    frame.loc[frame.run == 4, "diverged"] = True
    frame.loc[frame.run == 4, "value"] = 1e9
    ax = plot_learning_curves(frame, rng=0, **FAST)
    kept = frame[frame.run < 4]
    np.testing.assert_allclose(ax.lines[0].get_ydata(), _values(kept, "s1").mean(axis=1))


@pytest.mark.parametrize(
    ("change", "kwargs", "error", "match"),
    [
        (lambda f: f.drop(columns="episode"), {}, ValueError, r"no column\(s\) \['episode'\]"),
        (lambda f: f, {"metric": "reward"}, ValueError, r"metrics \['return', 'steps'\]"),
        (lambda f: f, {"by": "group"}, ValueError, r"group='g' holds several settings"),
        (lambda f: f[f.run < 1], {}, ValueError, "has 1 run; an interval needs at least 2"),
        (lambda f: f[f.episode + f.run < 14], {}, ValueError, "runs have different episodes"),
        (lambda f: f, {"window": 0}, ValueError, "window"),
        (lambda f: f, {"statistic": "median"}, ValueError, "statistic"),
        (lambda f: f.to_dict(), {}, TypeError, "frame must be a pandas DataFrame"),
    ],
)
def test_learning_curves_bad_input(change, kwargs, error, match):
    with pytest.raises(error, match=match):
        plot_learning_curves(change(_frame()), **kwargs)


def test_figures_save_as_png(tmp_path):
    ax = plot_probability_of_improvement(pairwise_improvement(_scores(), rng=2, **FAST))
    path = tmp_path / "p.png"
    ax.figure.savefig(path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# --------------------------------------------------------------------------- rlci compare --plot

SMALL = get_experiment("reference").with_overrides({"episodes": 6, "runs_per_job": 2}, runs=4)
A, B = "reference/walk/barrier=3", "reference/walk/barrier=5"


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    out = tmp_path_factory.mktemp("compare_plot")
    run_experiment(SMALL, out, executor=SerialExecutor(), quiet=True)
    return out


def test_compare_plot_writes_the_figure_of_the_numbers_printed(store, tmp_path, capsys):
    from rlci.experiments.compare import compare_settings
    from rlci.experiments.compare_figure import plot_comparison

    target = tmp_path / "figures" / "ab.png"
    assert main(["compare", A, B, "--out", str(store), "--plot", str(target), "--json"]) == 0
    assert capsys.readouterr().out.lstrip().startswith("{")  # stdout stays the JSON alone
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    comparison = compare_settings(store, A, B)
    mean, iqm, improvement = plot_comparison(comparison).axes[:3]
    assert [mean.get_title(), iqm.get_title()] == ["Mean", "IQM"]
    low, high = float(comparison.b.iqm.low), float(comparison.b.iqm.high)
    bar = _bars(iqm)[1]
    assert (bar.get_x(), bar.get_x() + bar.get_width()) == pytest.approx((low, high))
    bar = _bars(improvement)[0]
    assert bar.get_x() == pytest.approx(float(comparison.a_beats_b.low))
    assert _tick_texts(mean) == ["A: walk/barrier=3", "B: walk/barrier=5"]


@pytest.mark.parametrize("suffix", ["svg", "pdf"])
def test_compare_plot_format_follows_the_suffix(store, tmp_path, capsys, suffix):
    target = tmp_path / f"ab.{suffix}"
    assert main(["compare", A, B, "--out", str(store), "--plot", str(target)]) == 0
    head = target.read_bytes()[:5]
    assert head == (b"%PDF-" if suffix == "pdf" else b"<?xml")


def test_compare_plot_bad_file_is_one_line_and_exit_2(store, tmp_path, capsys):
    assert main(["compare", A, B, "--out", str(store), "--plot", str(tmp_path / "ab.gif")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and re.search(r"--plot must name a \.png, \.pdf or \.svg", err)
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["compare", A, B, "--out", str(store), "--plot", str(blocker / "ab.png")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--plot" in err
