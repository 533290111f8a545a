"""The file format of :meth:`SarsaLambda.save` and :meth:`SarsaLambda.load` (rlci.agents).

One ``.npz`` file (``numpy.savez_compressed``, read with ``allow_pickle=False``):

- ``header``: a JSON document (UTF-8 bytes, uint8 array) with
  ``{"format": "rlci.SarsaLambda", "version": 1, "settings": ..., "state": ...}``.
  ``settings`` are the constructor's arguments (the policy and a ConfidenceLambda as
  ``{"type": class name, fields...}``; a TileCoder as its constructor arguments; any other
  representation by its type name only, to be passed again to ``load``). ``state`` is the
  agent's mutable state: per-run generator states (plain ints), counters, and, for every
  array, a reference ``{"array": key}`` to the entry ``key`` of the same file;
- one entry per array: the weights, the traces, the estimators' histories, cached bounds,
  cached resampling plans (block starts) and count matrices (as uint16), and the buffered
  uniforms of the policy streams.

Nothing is pickled: a file holds numbers and JSON only, so loading it runs no code.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from rlci._files import write_atomically
from rlci.agents.lambda_tuning import ConfidenceLambda
from rlci.agents.policies import POLICY_CLASSES, Policy, RestartOnChange

__all__ = [
    "FORMAT",
    "VERSION",
    "lam_from_json",
    "lam_to_json",
    "policy_from_json",
    "policy_to_json",
    "read",
    "write",
]

FORMAT = "rlci.SarsaLambda"
VERSION = 1

_POLICIES: dict[str, type] = {cls.__name__: cls for cls in POLICY_CLASSES}


def policy_to_json(policy: Policy) -> dict[str, Any]:
    """A policy's class name and fields."""
    return {"type": type(policy).__name__, **dataclasses.asdict(policy)}


def policy_from_json(data: dict[str, Any]) -> Any:
    """The policy :func:`policy_to_json` describes."""
    fields = dict(data)
    name = fields.pop("type")
    if name not in _POLICIES:
        raise ValueError(f"unknown policy type in saved agent: {name!r}")
    if isinstance(fields.get("restart"), dict):  # asdict flattened the nested rule
        fields["restart"] = RestartOnChange(**fields["restart"])
    return _POLICIES[name](**fields)


def lam_to_json(lam: float | ConfidenceLambda) -> Any:
    """A fixed lambda as a float, a ConfidenceLambda as its interval and smoothing."""
    if isinstance(lam, ConfidenceLambda):
        return {
            "type": "ConfidenceLambda",
            "interval": policy_to_json(lam.interval),
            "smoothing": lam.smoothing,
            "rule": lam.rule,
        }
    return lam


def lam_from_json(data: Any) -> float | ConfidenceLambda:
    """The lambda :func:`lam_to_json` describes."""
    if isinstance(data, dict):
        return ConfidenceLambda(
            policy_from_json(data["interval"]),
            data["smoothing"],
            data.get("rule", "normalized"),
        )
    return float(data)


def _split(tree: Any, prefix: str, arrays: dict[str, np.ndarray[Any, Any]]) -> Any:
    """``tree`` with every array moved into ``arrays`` (under a path key) and referenced."""
    if isinstance(tree, np.ndarray):
        arrays[prefix] = tree
        return {"array": prefix}
    if isinstance(tree, dict):
        return {k: _split(v, f"{prefix}/{k}", arrays) for k, v in tree.items()}
    if isinstance(tree, (list, tuple)):
        return [_split(v, f"{prefix}/{i}", arrays) for i, v in enumerate(tree)]
    if isinstance(tree, np.generic):
        return tree.item()
    return tree


def _join(tree: Any, arrays: Any) -> Any:
    """The inverse of :func:`_split`."""
    if isinstance(tree, dict):
        if set(tree) == {"array"}:
            return np.asarray(arrays[tree["array"]])
        return {k: _join(v, arrays) for k, v in tree.items()}
    if isinstance(tree, list):
        return [_join(v, arrays) for v in tree]
    return tree


def _digest(arrays: dict[str, np.ndarray[Any, Any]]) -> str:
    """SHA-256 of every array's name, dtype, shape and bytes, in name order.

    Saved in the header, it makes any later change to an array detectable as a class
    (a history count, a weight, a generator's buffer), where field-by-field checks can
    only refuse values out of their range. Files written before it have none.
    """
    digest = hashlib.sha256()
    for key in sorted(arrays):
        array = np.ascontiguousarray(arrays[key])
        digest.update(f"{key}\0{array.dtype.str}\0{array.shape}\0".encode())
        digest.update(array.tobytes())
    return digest.hexdigest()


def write(path: str | Path, settings: dict[str, Any], state: dict[str, Any]) -> Path:
    """Write ``settings`` and ``state`` (nested dicts, arrays anywhere) to ``path``.

    The file is written by :func:`rlci._files.write_atomically`: to a fresh temporary
    file (``mkstemp``) beside its destination, renamed into place, so an interrupted
    save never leaves a truncated file, a link planted at the destination is replaced
    rather than followed, and concurrent saves never share a temporary file.
    """
    target = Path(path)
    if target.suffix != ".npz":
        target = target.with_name(target.name + ".npz")
    arrays: dict[str, np.ndarray[Any, Any]] = {}
    header = {
        "format": FORMAT,
        "version": VERSION,
        "settings": settings,
        "state": _split(state, "state", arrays),
    }
    header["digest"] = _digest(arrays)
    text = json.dumps(header, allow_nan=True).encode()
    arrays["header"] = np.frombuffer(text, dtype=np.uint8)
    return write_atomically(
        target,
        lambda handle: np.savez_compressed(handle, **arrays),  # type: ignore[arg-type]
    )


_PER_RUN: dict[str, str] = {
    "diverged": "b",
    "lam_t": "f",
    "restarts": "iu",
    "ucb_bar": "f",
    "center_bar": "f",
}
"""Top-level state arrays with one entry per run, and their dtype kinds."""


class NotAnAgent(ValueError):
    """A file that is not a saved rlci agent, or one whose fields are not an agent's."""


def _not_an_agent(path: str | Path, reason: str) -> NotAnAgent:
    """``ValueError: 'PATH' is not a saved rlci agent (REASON)``."""
    return NotAnAgent(f"{str(path)!r} is not a saved rlci agent ({reason})")


def _check_arrays(tree: Any, arrays: dict[str, Any], path: str | Path) -> None:
    """Every ``{"array": key}`` reference names an array of the file."""
    if isinstance(tree, dict):
        if set(tree) == {"array"}:
            if not isinstance(tree["array"], str) or tree["array"] not in arrays:
                raise _not_an_agent(path, f"a reference to a missing array {tree['array']!r}")
            return
        for value in tree.values():
            _check_arrays(value, arrays, path)
    elif isinstance(tree, list):
        for value in tree:
            _check_arrays(value, arrays, path)


def _check_fields(settings: Any, state: Any, path: str | Path) -> None:
    """Field by field: the per-run arrays' shapes and dtypes, history fill counts."""
    if not isinstance(settings, dict) or not isinstance(state, dict):
        raise _not_an_agent(path, "settings and state must be objects")
    if "n_runs" not in settings:
        return
    n_runs = settings["n_runs"]
    if not isinstance(n_runs, int) or isinstance(n_runs, bool) or n_runs < 1:
        raise _not_an_agent(path, f"n_runs must be a positive integer; got {n_runs!r}")
    for name, kinds in _PER_RUN.items():
        value = state.get(name)
        if value is None:
            continue
        if not isinstance(value, np.ndarray) or value.shape != (n_runs,):
            shape = getattr(value, "shape", type(value).__name__)
            raise _not_an_agent(path, f"{name} must have shape ({n_runs},); got {shape}")
        if value.dtype.kind not in kinds:
            raise _not_an_agent(path, f"{name} has dtype {value.dtype}")
    _check_histories(state, path)


def _check_histories(tree: Any, path: str | Path) -> None:
    """A history's ``filled`` counts are non-negative integers (counts, not values).

    Their upper limit belongs to the estimator's own format (a count of values seen may
    exceed the window), so it is left to the estimator that loads them.
    """
    if isinstance(tree, dict):
        filled = tree.get("filled")
        if isinstance(filled, np.ndarray) and (
            filled.dtype.kind not in "iu" or (filled.size and filled.min() < 0)
        ):
            raise _not_an_agent(path, "a history's filled counts are not non-negative integers")
        for value in tree.values():
            _check_histories(value, path)
    elif isinstance(tree, list):
        for value in tree:
            _check_histories(value, path)


def read(path: str | Path) -> tuple[dict[str, Any], dict[str, Any]]:
    """The ``settings`` and ``state`` of a file :func:`write` wrote.

    A file that is not one (not a zip of arrays, no header, a header that is not JSON,
    a missing array, a per-run array of the wrong shape, negative history counts)
    raises :class:`NotAnAgent`, one ValueError ``'PATH' is not a saved rlci agent
    (why)``; a missing file is FileNotFoundError.
    """
    try:
        with np.load(path, allow_pickle=False) as data:
            if not hasattr(data, "files"):
                raise _not_an_agent(path, "a single array, not an archive of arrays")
            if "header" not in data.files:
                raise _not_an_agent(path, "no header")
            header = json.loads(data["header"].tobytes().decode())
            if not isinstance(header, dict):
                raise _not_an_agent(path, "its header is not an object")
            if header.get("format") != FORMAT:
                raise _not_an_agent(path, f"format {header.get('format')!r}")
            if header.get("version") != VERSION:
                raise ValueError(
                    f"{str(path)!r} has format version {header.get('version')!r}; this rlci "
                    f"reads version {VERSION}"
                )
            arrays = {key: data[key] for key in data.files if key != "header"}
            if "digest" in header and header["digest"] != _digest(arrays):
                raise _not_an_agent(
                    path, "its arrays do not match the digest saved with them (changed since)"
                )
    except FileNotFoundError:
        raise
    except (ValueError, OSError, KeyError, EOFError, zipfile.BadZipFile) as err:
        if isinstance(err, NotAnAgent) or "format version" in str(err):
            raise
        raise _not_an_agent(path, f"{type(err).__name__}: {err}") from None
    if "settings" not in header or "state" not in header:
        raise _not_an_agent(path, "its header lacks settings or state")
    _check_arrays(header["state"], arrays, path)
    state = _join(header["state"], arrays)
    _check_fields(header["settings"], state, path)
    return header["settings"], state
