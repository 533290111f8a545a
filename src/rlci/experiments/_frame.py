"""The tidy frame of :func:`rlci.experiments.load_results`, built column by column.

One row per stored value. What a column means does not depend on the experiment:

- a setting's step size is ``step_size`` (the agents' ``alpha``), the miscoverage of an
  interval (1 - its confidence level) is ``interval_alpha`` (the coverage study's
  ``alpha`` and the UCB policies' ``interval_alpha``);
- the coverage study's interval method is the ``method`` column, its metrics are
  ``low`` and ``high`` (of that method's interval) and ``center`` and ``target`` (no
  method);
- a policy without a restart rule (one not named ``*_restart``) has no ``restarts``
  metric (its job records a column of zeros).

Parameters keep their types: integers are ``int64`` (``Int64`` where some setting lacks
the parameter), booleans ``bool``/``boolean``, reals ``float64``, a parameter whose
values mix types (``n_resamples``: an integer or ``"ideal"``) and text (identifiers,
text parameters, an episode's ``outcome``, ``metric``) are categorical, each distinct
value stored once and keeping its type. The frame is assembled from per-setting code arrays,
so a full store's three million values take well under a second.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from rlci.experiments.setting import Scalar, Setting
from rlci.experiments.types import SettingData

LEADING = ("config", "experiment", "setting_id", "group")
ROW_KEYS = ("run", "episode")
TRAILING = ("diverged", "metric", "value")
RESERVED = frozenset((*LEADING, *ROW_KEYS, *TRAILING, "method"))

_RENAMED = {"coverage": {"alpha": "interval_alpha"}}
"""Per experiment, parameters whose frame column has another name."""

_AGENT_RENAMED = {"alpha": "step_size"}
"""The same for every setting of an agent (one with a ``policy``)."""


@dataclass(frozen=True)
class Source:
    """One setting's stored data under one configuration."""

    config: str
    experiment: str
    data: SettingData


def frame_params(experiment: str, setting: Setting) -> dict[str, Scalar]:
    """The setting's parameters under their frame names (module docstring)."""
    params = setting.as_dict()
    renamed = _AGENT_RENAMED if "policy" in params else _RENAMED.get(experiment, {})
    out: dict[str, Scalar] = {}
    for name, value in params.items():
        name = renamed.get(name, name)
        while name in RESERVED:
            name = "param_" + name
        out[name] = value
    return out


def _metrics(data: SettingData, texts: Sequence[str]) -> list[tuple[str, str | None, str]]:
    """(metric, method, records column) of each numeric column of the setting."""
    columns = [n for n in data.records if n not in ROW_KEYS and n not in texts]
    policy = data.setting.as_dict().get("policy")
    if isinstance(policy, str) and not policy.endswith("_restart"):
        columns = [n for n in columns if n != "restarts"]
    methods = {
        n[len("low_") :]
        for n in columns
        if n.startswith("low_") and "high_" + n[len("low_") :] in columns
    }
    out: list[tuple[str, str | None, str]] = []
    for name in columns:
        bound, _, method = name.partition("_")
        if bound in ("low", "high") and method in methods:
            out.append((bound, method, name))
        else:
            out.append((name, None, name))
    return out


class _Codes:
    """Categories in order of first appearance, and the code of each."""

    def __init__(self) -> None:
        self.index: dict[Any, int] = {}

    def code(self, value: Any) -> int:
        return self.index.setdefault(value, len(self.index))

    def codes(self, values: np.ndarray) -> np.ndarray:
        """Codes of ``values`` (one lookup per distinct value)."""
        if values.size == 0:
            return np.empty(0, dtype=np.int32)
        unique, inverse = np.unique(values, return_inverse=True)
        local = np.array([self.code(str(v)) for v in unique], dtype=np.int32)
        return local[inverse.ravel()]

    def categorical(self, pd: Any, codes: np.ndarray) -> Any:
        return pd.Categorical.from_codes(codes, categories=list(self.index) or [""])


def _param_array(pd: Any, values: list[Any]) -> Any:
    """The per-setting values of one parameter (None where missing) in their own dtype."""
    present = [v for v in values if v is not None]
    missing = len(present) < len(values)
    kinds = {type(v) for v in present}
    if kinds == {bool}:
        return pd.array(values, dtype="boolean") if missing else np.array(values, dtype=bool)
    if kinds == {int}:
        return pd.array(values, dtype="Int64") if missing else np.array(values, dtype=np.int64)
    if kinds and kinds <= {int, float}:
        return np.array([np.nan if v is None else v for v in values], dtype=np.float64)
    return pd.Categorical(values)  # text, or values of several types (an int or "ideal")


def _spread(pd: Any, array: Any, sizes: np.ndarray) -> Any:
    """Each setting's value repeated over that setting's rows (they are contiguous)."""
    if isinstance(array, pd.Categorical):
        codes = np.repeat(array.codes, sizes)
        return pd.Categorical.from_codes(codes, dtype=array.dtype)
    if isinstance(array, np.ndarray):
        return np.repeat(array, sizes)
    mask = np.repeat(np.asarray(array.isna()), sizes)
    if str(array.dtype) == "boolean":
        data = np.repeat(array.to_numpy(dtype=bool, na_value=False), sizes)
        return pd.arrays.BooleanArray(data, mask)
    data = np.repeat(array.to_numpy(dtype=np.int64, na_value=0), sizes)
    return pd.arrays.IntegerArray(data, mask)


@dataclass
class _Columns:
    """The frame's columns as code and value arrays, one entry per setting part (of
    ``sizes`` rows)."""

    sizes: list[int]
    run: list[np.ndarray]
    episode: list[np.ndarray]
    diverged: list[np.ndarray]
    metric: list[np.ndarray]
    method: list[np.ndarray]
    value: list[np.ndarray]
    texts: dict[str, list[tuple[int, np.ndarray]]]


def _row_key(records: dict[str, np.ndarray], key: str, n_rows: int) -> np.ndarray:
    """A row key column as int64 (-1 where the records have none: missing in the frame)."""
    if key in records:
        return np.asarray(records[key], dtype=np.int64)
    return np.full(n_rows, -1, dtype=np.int64)


def build_frame(pd: Any, sources: Sequence[Source]) -> Any:
    """The tidy frame of ``sources`` (columns: module docstring and load_results)."""
    metric_codes, method_codes = _Codes(), _Codes()
    text_codes: dict[str, _Codes] = {}
    cols = _Columns([], [], [], [], [], [], [], {})
    params: list[dict[str, Scalar]] = []
    for index, source in enumerate(sources):
        data = source.data
        records = {name: np.asarray(column) for name, column in data.records.items()}
        texts = [n for n, c in records.items() if c.dtype.kind in "USO" and n not in ROW_KEYS]
        metrics = _metrics(data, texts)
        n_rows = len(next(iter(records.values()))) if records else 0
        width = len(metrics)
        params.append(frame_params(source.experiment, data.setting))
        cols.sizes.append(n_rows * width)
        run = _row_key(records, "run", n_rows)
        cols.run.append(np.repeat(run, width))
        cols.episode.append(np.repeat(_row_key(records, "episode", n_rows), width))
        diverged = np.isin(run, list(data.diverged)) & (run >= 0)
        cols.diverged.append(np.repeat(diverged, width))
        codes = np.array([metric_codes.code(m) for m, _, _ in metrics], dtype=np.int32)
        cols.metric.append(np.tile(codes, n_rows))
        kinds = [-1 if m is None else method_codes.code(m) for _, m, _ in metrics]
        cols.method.append(np.tile(np.array(kinds, dtype=np.int32), n_rows))
        values = [np.asarray(records[name], dtype=np.float64) for _, _, name in metrics]
        cols.value.append(np.stack(values, axis=1).ravel() if values else np.empty(0))
        taken = RESERVED | frozenset(params[-1])
        for name in texts:
            column = name
            while column in taken:
                column = "record_" + column
            text = text_codes.setdefault(column, _Codes()).codes(records[name].astype(str))
            cols.texts.setdefault(column, []).append((index, np.repeat(text, width)))
    return _assemble(pd, sources, params, cols, (metric_codes, method_codes, text_codes))


def _joined(parts: list[np.ndarray], dtype: Any) -> np.ndarray:
    """The parts end to end (an empty array of ``dtype`` for none)."""
    return np.concatenate(parts) if parts else np.empty(0, dtype=dtype)


def _assemble(
    pd: Any,
    sources: Sequence[Source],
    params: list[dict[str, Scalar]],
    cols: _Columns,
    codes: tuple[_Codes, _Codes, dict[str, _Codes]],
) -> Any:
    """The frame from its code arrays."""
    metric_codes, method_codes, text_codes = codes
    sizes = np.array(cols.sizes, dtype=np.int64)
    frame: dict[str, Any] = {}
    per_setting = {
        "config": [s.config for s in sources],
        "experiment": [s.experiment for s in sources],
        "setting_id": [s.data.setting.id for s in sources],
        "group": [s.data.setting.group for s in sources],
    }
    for name, values in per_setting.items():
        frame[name] = _spread(pd, pd.Categorical(values), sizes)
    names = list(dict.fromkeys(name for row in params for name in row))
    for name in names:
        frame[name] = _spread(pd, _param_array(pd, [row.get(name) for row in params]), sizes)
    method = _joined(cols.method, np.int32)
    if method_codes.index:
        frame["method"] = method_codes.categorical(pd, method)
    for key, parts in (("run", cols.run), ("episode", cols.episode)):
        ids = _joined(parts, np.int64)
        frame[key] = pd.arrays.IntegerArray(ids, ids < 0)
    for column, pieces in cols.texts.items():
        text = [np.full(size, -1, dtype=np.int32) for size in sizes]
        for index, piece in pieces:
            text[index] = piece
        frame[column] = text_codes[column].categorical(pd, _joined(text, np.int32))
    frame["diverged"] = _joined(cols.diverged, bool)
    frame["metric"] = metric_codes.categorical(pd, _joined(cols.metric, np.int32))
    frame["value"] = _joined(cols.value, np.float64)
    return pd.DataFrame(frame, copy=False)
