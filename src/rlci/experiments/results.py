"""Results as data: the store's records as one tidy pandas DataFrame, and its export.

pandas is an optional extra (``pip install 'rlci[pandas]'``), imported when a function here
is called; parquet files need pyarrow as well. Both functions raise
:class:`MissingDependency` (an ImportError) naming what to install when they are absent.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any, Literal, TypeAlias

import numpy as np

from rlci._files import check_output
from rlci._validation import check_choice
from rlci.experiments._files import store_files, write_atomically
from rlci.experiments.store import ResultsStore, db_path
from rlci.experiments.types import SettingData

if TYPE_CHECKING:
    import pandas as pd

ExportFormat: TypeAlias = Literal["csv", "parquet"]

EXPORT_FORMATS: tuple[str, ...] = ("csv", "parquet")
"""File formats of :func:`export_results`."""

_LEADING = ("experiment", "setting_id", "group")
_TRAILING = ("run", "episode", "diverged", "metric", "value")
_RESERVED = frozenset(_LEADING + _TRAILING)
_ROW_KEYS = ("run", "episode")
"""Records columns that say which row (run, episode) a value belongs to."""


class MissingDependency(ImportError):
    """An optional dependency (pandas, or pyarrow for parquet) is not installed."""


def _pandas() -> Any:
    """The pandas module, or MissingDependency naming the extra that installs it."""
    try:
        import pandas
    except ImportError:
        raise MissingDependency(
            "results as data frames need pandas: pip install 'rlci[pandas]'"
        ) from None
    return pandas


def _check_pyarrow() -> None:
    """MissingDependency unless pyarrow (pandas' parquet engine) can be imported."""
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        raise MissingDependency(
            "parquet export needs pyarrow: pip install pyarrow (or export csv)"
        ) from None


def _free(name: str, prefix: str, taken: frozenset[str] = _RESERVED) -> str:
    """A column name for a parameter or text record that shadows no other column."""
    while name in taken:
        name = prefix + name
    return name


@dataclass(frozen=True)
class _Part:
    """One setting's long frame and the names of its parameter and text columns."""

    frame: Any
    params: tuple[str, ...]
    texts: tuple[str, ...]


def _setting_part(pd: Any, experiment: str, data: SettingData) -> _Part:
    """One setting's records in long form: one row per (records row, numeric column).

    Rows stay in the store's order (run by run, episode by episode), each row's metrics
    together. Text columns (an episode's outcome) describe the row rather than measure
    it, so they become columns of their own, repeated on each of the row's metric rows.
    """
    records = {name: np.asarray(column) for name, column in data.records.items()}
    text = [name for name, column in records.items() if column.dtype.kind in "USO"]
    metrics = [name for name in records if name not in _ROW_KEYS and name not in text]
    n_rows = len(next(iter(records.values()))) if records else 0
    width = len(metrics)
    size = n_rows * width
    columns: dict[str, Any] = {
        "experiment": [experiment] * size,
        "setting_id": [data.setting.id] * size,
        "group": [data.setting.group] * size,
    }
    params = {_free(name, "param_"): value for name, value in data.setting.as_dict().items()}
    for name, value in params.items():
        columns[name] = [value] * size
    for key in _ROW_KEYS:
        ids = np.repeat(records[key], width) if key in records else [None] * size
        columns[key] = pd.array(ids, dtype="Int64")
    taken = _RESERVED | frozenset(params)
    texts = {_free(name, "record_", taken): name for name in text}
    for column_name, name in texts.items():
        columns[column_name] = np.repeat(records[name].astype(object), width)
    runs = records["run"] if "run" in records else np.full(n_rows, -1)
    columns["diverged"] = np.repeat(np.isin(runs, list(data.diverged)), width)
    columns["metric"] = np.tile(np.asarray(metrics, dtype=object), n_rows)
    values = [np.asarray(records[m], dtype=np.float64) for m in metrics]
    columns["value"] = np.stack(values, axis=1).ravel() if values else np.empty(0)
    return _Part(pd.DataFrame(columns), tuple(params), tuple(texts))


def _concatenated(pd: Any, parts: Sequence[_Part]) -> pd.DataFrame:
    """The parts in one frame; columns: ids, parameters, run, episode, text, the rest."""
    params = list(dict.fromkeys(name for part in parts for name in part.params))
    texts = list(dict.fromkeys(name for part in parts for name in part.texts))
    order = [*_LEADING, *params, *_ROW_KEYS, *texts, "diverged", "metric", "value"]
    if not parts:
        return pd.DataFrame({name: [] for name in order})
    frame = pd.concat([part.frame for part in parts], ignore_index=True, sort=False)
    return frame[order]


def load_results(
    out_dir: str | os.PathLike[str], *, experiments: str | Sequence[str] | None = None
) -> pd.DataFrame:
    """The results in ``out_dir/results.sqlite`` as one tidy pandas DataFrame.

    One row per stored value: the experiment, the setting (its id, group and every
    parameter as a column), the run and episode the value belongs to, the metric's name
    (a records column such as ``return`` or ``steps``) and its value.

    Parameters
    ----------
    out_dir : path
        The output folder of ``rlci run`` (holding ``results.sqlite``).
    experiments : str or sequence of str, optional
        Only this experiment or these (default: every experiment in the store, in the
        order they were first run).

    Returns
    -------
    pandas.DataFrame
        Columns ``experiment``, ``setting_id``, ``group``, the parameters (a parameter
        named like one of these columns is prefixed ``param_``), ``run`` and ``episode``
        (nullable integers; ``episode`` is missing for experiments whose rows are not
        episodes, such as ``coverage``), the text records of the row (an episode's
        ``outcome``), ``diverged`` (the run diverged: its later episodes hold
        placeholders, and the report leaves it out), ``metric`` and ``value`` (float64).

    Raises
    ------
    MissingDependency
        pandas is not installed.
    FileNotFoundError
        There is no results database in ``out_dir``.
    ValueError
        An experiment asked for has no results in the store.

    Notes
    -----
    Only each experiment's latest configuration is read, and of it only finished jobs,
    as :func:`rlci.experiments.write_report` does: a folder that holds a quick and a full
    run of one experiment gives the rows of the one run last. Every numeric value of
    those jobs appears once (the records table's rows other than ``run`` and
    ``episode``, which are columns here).
    """
    pd = _pandas()
    with ResultsStore.open_existing(out_dir) as store:
        if experiments is None:
            names = list(store.experiments())
        else:  # one name alone is one experiment, not a sequence of letters
            names = [experiments] if isinstance(experiments, str) else list(experiments)
        datasets = []
        for name in names:
            data = store.load(name)
            if data is None:
                raise ValueError(f"experiment {name!r} has no results in {str(out_dir)!r}")
            datasets.append(data)
    parts = [_setting_part(pd, d.experiment, s) for d in datasets for s in d.settings]
    return _concatenated(pd, parts)


def _parquet_ready(frame: pd.DataFrame) -> pd.DataFrame:
    """Object columns holding more than one type (a parameter that is a number in one
    setting and a string in another) as strings: parquet columns have one type."""
    out = frame.copy()
    for name in out.columns:
        column = out[name]
        if column.dtype == object:
            kinds = {type(v) for v in column if v is not None and v == v}
            if len(kinds) > 1:
                out[name] = column.map(lambda v: None if v is None or v != v else str(v))
    return out


def export_results(
    out_dir: str | os.PathLike[str],
    path: str | os.PathLike[str] | None = None,
    *,
    format: ExportFormat = "csv",
) -> Path:
    """Write :func:`load_results` of ``out_dir`` to a CSV or parquet file.

    Parameters
    ----------
    out_dir : path
        The output folder holding ``results.sqlite``.
    path : path, optional
        The file to write (default ``out_dir/results.csv`` or ``out_dir/results.parquet``).
    format : {"csv", "parquet"}
        parquet needs pyarrow.

    Returns
    -------
    pathlib.Path
        The file written. It is written to a temporary file beside it first and then
        renamed, so an interrupted export never leaves a half-written file.

    Raises
    ------
    UnsafeOutput
        ``path`` is the results store or one of its ``-wal``/``-shm``/``-journal``
        files, or another SQLite database (nothing is written).
    """
    kind = check_choice(format, "format", EXPORT_FORMATS)
    _pandas()
    if kind == "parquet":
        _check_pyarrow()
    target = Path(out_dir) / f"results.{kind}" if path is None else Path(path)
    database = db_path(out_dir)
    check_output(target, store_files(database))  # before reading: fail fast, write nothing
    frame = load_results(out_dir)

    def write(handle: IO[bytes]) -> None:
        if kind == "csv":
            frame.to_csv(handle, index=False)
        else:
            _parquet_ready(frame).to_parquet(handle, index=False, engine="pyarrow")

    return write_atomically(target, write, store=database)
