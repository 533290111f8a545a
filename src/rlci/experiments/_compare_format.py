"""The plain-text table ``rlci compare`` prints (:func:`format_comparison`)."""

from __future__ import annotations

from typing import Any

from rlci.experiments._comparison import Comparison


def _cell(value: float, low: float, high: float) -> str:
    """``value [low, high]`` with four significant digits."""
    return f"{value:.4g} [{low:.4g}, {high:.4g}]"


def _rows(c: Comparison) -> list[tuple[str, str, str]]:
    """The table's rows: label, A's cell, B's cell."""

    def both(cell: Any) -> tuple[str, str]:
        return cell(c.a), cell(c.b)

    def aggregate(pick: Any) -> Any:
        return lambda s: _cell(float(pick(s).estimate), float(pick(s).low), float(pick(s).high))

    return [
        ("", "A", "B"),
        ("asked", *both(lambda s: s.query)),
        ("config", c.config_a, c.config_b),
        ("setting", *both(lambda s: s.setting_id)),
        ("runs", *both(lambda s: str(s.n_runs))),
        ("mean (bootstrap)", *both(aggregate(lambda s: s.mean))),
        ("IQM (bootstrap)", *both(aggregate(lambda s: s.iqm))),
        ("mean (Student-t)", *both(lambda s: _cell(s.t_mean.value, s.t_mean.low, s.t_mean.high))),
    ]


def format_comparison(comparison: Comparison) -> str:
    """The comparison as a plain-text table (what ``rlci compare`` prints)."""
    c = comparison
    better = "higher" if c.higher_is_better else "lower"
    rows = _rows(c)
    widths = [max(len(row[i]) for row in rows) for i in range(3)]
    table = [
        "  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip()
        for row in rows
    ]
    p = c.a_beats_b
    return "\n".join(
        [
            f"{c.experiment}: {c.metric}, {c.reduce} over each run's episodes ({better} is "
            f"better), {1.0 - c.alpha:.0%} intervals",
            "",
            *table,
            "",
            f"P(A beats B) = {_cell(float(p.estimate), float(p.low), float(p.high))}: the "
            f"chance that a run of A scores {better} than a run of B (ties count 1/2)",
            f"bootstrap: stratified over runs, {c.n_resamples} resamples, percentile "
            f"intervals, seed {c.seed}",
        ]
    )
