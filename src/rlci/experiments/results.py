"""Results as data: the store's records as one tidy pandas DataFrame, and its export.

pandas is an optional extra (``pip install 'rlci[pandas]'``), imported when a function here
is called; parquet files need pyarrow as well. Both functions raise
:class:`MissingDependency` (an ImportError) naming what to install when they are absent.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any, Literal, TypeAlias

from rlci._files import check_output
from rlci._validation import check_choice
from rlci.experiments._config_diff import SCALE_FIELDS, UnknownConfig, differences, short_id
from rlci.experiments._files import store_files, write_atomically
from rlci.experiments._frame import Source, build_frame
from rlci.experiments.store import ResultsStore, db_path
from rlci.experiments.types import ExperimentData

if TYPE_CHECKING:
    import pandas as pd

ExportFormat: TypeAlias = Literal["csv", "parquet", "json"]

EXPORT_FORMATS: tuple[str, ...] = ("csv", "parquet", "json")
"""File formats of :func:`export_results`."""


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


def _names(value: str | Sequence[str] | None) -> list[str] | None:
    """One name alone is one name, not a sequence of letters; None stays None."""
    if value is None:
        return None
    return [value] if isinstance(value, str) else list(value)


def _selected(
    store: ResultsStore,
    out_dir: str | os.PathLike[str],
    experiments: str | Sequence[str] | None,
    configs: str | Sequence[str] | None,
) -> list[ExperimentData]:
    """The stored data of the experiments and configurations asked for, in store order."""
    names = _names(experiments)
    wanted = _names(configs)
    recorded = store.experiments()
    for name in names or []:
        if name not in recorded:
            raise ValueError(f"experiment {name!r} has no results in {str(out_dir)!r}")
    found: list[ExperimentData] = []
    matched: set[str] = set()
    for name in names or recorded:
        for config_id, _ in store.configs(name):
            hits = {p for p in wanted or [] if config_id.startswith(p)}
            if wanted is None or hits:
                matched |= hits
                data = store.load(name, config_id, trajectories=False)
                assert data is not None  # the configuration was just listed
                found.append(data)
    unknown = [p for p in wanted or [] if p not in matched]
    if unknown:
        raise UnknownConfig(
            f"config must name configurations in {str(out_dir)!r}; got {unknown[0]!r} "
            "(rlci report and load_configs list them)"
        )
    return found


def load_results(
    out_dir: str | os.PathLike[str],
    *,
    experiments: str | Sequence[str] | None = None,
    configs: str | Sequence[str] | None = None,
) -> pd.DataFrame:
    """The results in ``out_dir/results.sqlite`` as one tidy pandas DataFrame.

    One row per stored value: the configuration and experiment, the setting (its id,
    group and every parameter as a column), the run and episode the value belongs to,
    the metric's name (a records column such as ``return`` or ``steps``) and its value.
    A folder holds every configuration run into it (``rlci run`` with other runs,
    episodes, seed or ``--set`` values stores its jobs beside the earlier ones); each
    row says which with ``config``, and :func:`load_configs` says how they differ.

    Parameters
    ----------
    out_dir : path
        The output folder of ``rlci run`` (holding ``results.sqlite``).
    experiments : str or sequence of str, optional
        Only this experiment or these (default: every experiment in the store, in the
        order they were first run).
    configs : str or sequence of str, optional
        Only these configurations, each given by its id or a prefix of it such as the
        ``config`` column shows (default: every configuration).

    Returns
    -------
    pandas.DataFrame
        Columns ``config`` (the first 8 hex digits of the configuration's id),
        ``experiment``, ``setting_id``, ``group``, the parameters in their own types
        (the step size is ``step_size``, an interval's miscoverage ``interval_alpha``;
        a parameter named like another column is prefixed ``param_``), ``method`` (the
        coverage study's interval method; missing elsewhere), ``run`` and ``episode``
        (nullable integers; ``episode`` is missing for experiments whose rows are not
        episodes, such as ``coverage``), the text records of the row (an episode's
        ``outcome``), ``diverged`` (the run diverged: its later episodes hold
        placeholders, and the report leaves it out), ``metric`` and ``value``
        (float64). Text columns are categorical. See :mod:`rlci.experiments._frame`.

    Raises
    ------
    MissingDependency
        pandas is not installed.
    FileNotFoundError
        There is no results database in ``out_dir``.
    ValueError
        An experiment or configuration asked for has no results in the store.

    Notes
    -----
    Only finished jobs are read, as :func:`rlci.experiments.write_report` does. Every
    numeric value of those jobs appears once per configuration (the records table's
    columns other than ``run`` and ``episode``, which are columns here), except the
    ``restarts`` of policies without a restart rule. A store written by rlci 0.2 in
    which two configurations shared a job holds it under each once migrated.
    """
    pd = _pandas()
    with ResultsStore.open_existing(out_dir) as store:
        datasets = _selected(store, out_dir, experiments, configs)
    sources = [Source(short_id(d.config_id), d.experiment, s) for d in datasets for s in d.settings]
    return build_frame(pd, sources)


def load_configs(
    out_dir: str | os.PathLike[str], *, experiments: str | Sequence[str] | None = None
) -> pd.DataFrame:
    """The configurations in ``out_dir/results.sqlite``, one row each, first run first.

    Columns ``config`` (as in :func:`load_results`), ``config_id`` (the full id),
    ``experiment``, ``quick``, ``runs``, ``episodes``, ``runs_per_job``, ``seed``,
    ``settings`` and ``jobs`` (how many), and ``differs``: the fields and setting
    parameters whose values differ between the experiment's configurations, with their
    values in this one (``runs=2; episodes=10``; empty for an experiment run once).
    """
    pd = _pandas()
    rows: list[dict[str, Any]] = []
    with ResultsStore.open_existing(out_dir) as store:
        for name in _names(experiments) or store.experiments():
            configs = store.configs(name)
            diffs = differences([config for _, config in configs])
            for (config_id, config), differs in zip(configs, diffs, strict=True):
                rows.append(
                    {
                        "config": short_id(config_id),
                        "config_id": config_id,
                        "experiment": name,
                        **{field: config.get(field) for field in SCALE_FIELDS},
                        "settings": len(config["settings"]),
                        "jobs": len(config["jobs"]),
                        "differs": "; ".join(f"{k}={v}" for k, v in differs.items()),
                    }
                )
    columns = ["config", "config_id", "experiment", *SCALE_FIELDS, "settings", "jobs", "differs"]
    return pd.DataFrame(rows, columns=columns)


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


def _write_json(frame: pd.DataFrame, handle: IO[bytes], rows: int = 100_000) -> None:
    """``frame`` as one JSON array of row objects (missing values null), in chunks."""
    handle.write(b"[")
    for start in range(0, len(frame), rows):
        text = frame.iloc[start : start + rows].to_json(orient="records", date_format="iso")
        handle.write((b"," if start else b"") + text[1:-1].encode())
    handle.write(b"]\n")


def export_results(
    out_dir: str | os.PathLike[str],
    path: str | os.PathLike[str] | None = None,
    *,
    format: ExportFormat = "csv",
    configs: str | Sequence[str] | None = None,
) -> Path:
    """Write :func:`load_results` of ``out_dir`` to a CSV, parquet or JSON file.

    Parameters
    ----------
    out_dir : path
        The output folder holding ``results.sqlite``.
    path : path, optional
        The file to write (default ``out_dir/results.<format>``).
    format : {"csv", "parquet", "json"}
        parquet needs pyarrow; json is one array of row objects (missing values null).
    configs : str or sequence of str, optional
        Only these configurations (ids or prefixes; default: every one).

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
    frame = load_results(out_dir, configs=configs)

    def write(handle: IO[bytes]) -> None:
        if kind == "csv":
            frame.to_csv(handle, index=False)
        elif kind == "json":
            _write_json(frame, handle)
        else:
            _parquet_ready(frame).to_parquet(handle, index=False, engine="pyarrow")

    return write_atomically(target, write, store=database)
