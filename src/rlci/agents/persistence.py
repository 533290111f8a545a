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
import json
from pathlib import Path
from typing import Any

import numpy as np

from rlci._files import write_atomically
from rlci.agents.lambda_tuning import ConfidenceLambda
from rlci.agents.policies import (
    BootstrapUCB,
    EpsilonGreedy,
    Greedy,
    NormalUCB,
    Policy,
    RestartOnChange,
    Softmax,
    Uniform,
)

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

_POLICIES: dict[str, type] = {
    cls.__name__: cls for cls in (Greedy, EpsilonGreedy, Softmax, Uniform, NormalUCB, BootstrapUCB)
}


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
    text = json.dumps(header, allow_nan=True).encode()
    arrays["header"] = np.frombuffer(text, dtype=np.uint8)
    return write_atomically(
        target,
        lambda handle: np.savez_compressed(handle, **arrays),  # type: ignore[arg-type]
    )


def read(path: str | Path) -> tuple[dict[str, Any], dict[str, Any]]:
    """The ``settings`` and ``state`` of a file :func:`write` wrote."""
    with np.load(path, allow_pickle=False) as data:
        if "header" not in data.files:
            raise ValueError(f"{str(path)!r} is not a saved rlci agent (no header)")
        header = json.loads(data["header"].tobytes().decode())
        if header.get("format") != FORMAT:
            raise ValueError(
                f"{str(path)!r} is not a saved rlci agent; got {header.get('format')!r}"
            )
        if header.get("version") != VERSION:
            raise ValueError(
                f"{str(path)!r} has format version {header.get('version')!r}; this rlci reads "
                f"version {VERSION}"
            )
        arrays = {key: data[key] for key in data.files if key != "header"}
    return header["settings"], _join(header["state"], arrays)
