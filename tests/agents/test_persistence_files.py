"""rlci.agents.persistence: an agent file is written like every other rlci file."""

from __future__ import annotations

import threading

import numpy as np

from rlci.agents import persistence


def test_a_save_never_writes_through_a_planted_symlink(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("not yours")
    (tmp_path / ".agent.npz.partial").symlink_to(victim)  # 0.2.0's fixed temporary name
    path = persistence.write(tmp_path / "agent", {"a": 1}, {"w": np.arange(3.0)})
    assert victim.read_text() == "not yours"
    settings, state = persistence.read(path)
    assert settings == {"a": 1}
    np.testing.assert_array_equal(state["w"], np.arange(3.0))


def test_concurrent_saves_of_one_path_never_mix(tmp_path):
    errors: list[BaseException] = []

    def save(i: int) -> None:
        try:
            for _ in range(10):
                persistence.write(tmp_path / "agent.npz", {"i": i}, {"w": np.full(1000, i)})
        except BaseException as err:
            errors.append(err)

    threads = [threading.Thread(target=save, args=(i,)) for i in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not errors
    settings, state = persistence.read(tmp_path / "agent.npz")
    assert np.all(state["w"] == settings["i"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["agent.npz"]


def _tampered(tmp_path, name: str, arrays: dict) -> str:
    path = tmp_path / name
    np.savez(path, **arrays)
    return str(path)


def _header(settings: dict, state: dict) -> np.ndarray:
    import json

    text = json.dumps(
        {"format": "rlci.SarsaLambda", "version": 1, "settings": settings, "state": state}
    )
    return np.frombuffer(text.encode(), dtype=np.uint8)


def test_a_tampered_agent_file_is_one_named_value_error(tmp_path):
    import pytest

    garbage = tmp_path / "garbage.npz"
    garbage.write_bytes(b"PK\x03\x04 not a zip at all")
    cases = [
        str(garbage),
        _tampered(tmp_path, "noheader.npz", {"w": np.zeros(3)}),
        _tampered(tmp_path, "badutf8.npz", {"header": np.frombuffer(b"\xff\xfe", np.uint8)}),
        _tampered(tmp_path, "list.npz", {"header": np.frombuffer(b"[1, 2]", np.uint8)}),
        _tampered(
            tmp_path, "missing.npz", {"header": _header({"n_runs": 2}, {"w": {"array": "nope"}})}
        ),
        _tampered(
            tmp_path,
            "diverged.npz",
            {
                "header": _header({"n_runs": 2}, {"diverged": {"array": "d"}}),
                "d": np.zeros(1, dtype=bool),
            },
        ),
        _tampered(
            tmp_path,
            "filled.npz",
            {
                "header": _header(
                    {"n_runs": 2}, {"h": {"history": {"array": "h"}, "filled": {"array": "f"}}}
                ),
                "h": np.zeros((2, 30)),
                "f": np.array([-5, 0]),
            },
        ),
    ]
    for path in cases:
        with pytest.raises(persistence.NotAnAgent, match=r"is not a saved rlci agent \("):
            persistence.read(path)
    with pytest.raises(FileNotFoundError):
        persistence.read(tmp_path / "absent.npz")


def test_an_array_changed_after_saving_is_refused_by_its_digest(tmp_path):
    """A huge history count (or any other value) written into a saved file is detected."""
    import pytest

    state = {"histories": {"filled": np.array([3, 0]), "history": np.zeros((2, 4))}}
    path = persistence.write(tmp_path / "agent", {"n_runs": 2}, state)
    _, loaded = persistence.read(path)
    np.testing.assert_array_equal(loaded["histories"]["filled"], [3, 0])
    with np.load(path) as data:
        arrays = {key: data[key] for key in data.files}
    key = next(k for k in arrays if k != "header" and arrays[k].dtype.kind == "i")
    arrays[key] = np.array([10**15, 0])
    tampered = tmp_path / "tampered.npz"
    np.savez(tampered, **arrays)
    with pytest.raises(persistence.NotAnAgent, match="do not match the digest"):
        persistence.read(tampered)
