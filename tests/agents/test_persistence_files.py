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
