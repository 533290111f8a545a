"""Compiling the kernels: numba's cache where it can be written, in memory where it cannot."""

from __future__ import annotations

import ast
import os
import re
import shutil
import subprocess
import sys
import uuid
from pathlib import Path

import numba
import pytest

from rlci import _jit

SRC = Path(__file__).resolve().parent.parent / "src"


def test_compiled_falls_back_to_memory_when_no_cache_can_be_written(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    real = numba.njit

    def refusing(*args: object, **kwargs: object) -> object:
        if kwargs.get("cache"):
            raise RuntimeError("cannot cache function 'f': no locator available for file 'f.py'")
        return real(*args, **kwargs)

    monkeypatch.setattr(_jit.numba, "njit", refusing)

    def add_one(x: int) -> int:
        return x + 1

    kernel = _jit.compiled(add_one)
    assert kernel(1) == 2
    assert type(kernel._cache).__name__ == "NullCache"  # type: ignore[attr-defined]


def test_a_changed_kernel_source_drops_the_cached_kernels(tmp_path: Path) -> None:
    package = tmp_path / "pkg"
    (package / "__pycache__").mkdir(parents=True)
    (package / "kernels.py").write_text(
        "from rlci._jit import compiled\n@compiled\ndef f(x):\n    return x\n"
    )
    (package / "plain.py").write_text("x = 1\n")
    cached = [package / "__pycache__" / name for name in ("kernels.f-2.py311.nbi", "k.nbc")]
    for path in cached:
        path.write_bytes(b"cached")
    assert _jit.drop_stale_cache(package)  # no digest yet: drop
    assert not any(p.exists() for p in cached)
    for path in cached:
        path.write_bytes(b"cached")
    assert not _jit.drop_stale_cache(package)  # unchanged: keep
    (package / "plain.py").write_text("x = 2\n")  # no kernel in it: keep
    assert not _jit.drop_stale_cache(package)
    assert all(p.exists() for p in cached)
    (package / "kernels.py").write_text(
        "from rlci._jit import compiled\n@compiled\ndef f(x):\n    return x + 1\n"
    )
    assert _jit.drop_stale_cache(package)
    assert not any(p.exists() for p in cached)


@pytest.mark.slow
def test_a_read_only_installation_without_a_writable_cache_still_trains(tmp_path: Path) -> None:
    """rlci's sources on a read-only mount, HOME unwritable, no NUMBA_CACHE_DIR: numba has
    no cache locator at all, and the kernels compile in memory."""
    tree, mount = tmp_path / "tree", tmp_path / f"ro-{uuid.uuid4().hex[:8]}"
    shutil.copytree(SRC / "rlci", tree / "rlci", ignore=shutil.ignore_patterns("__pycache__"))
    mount.mkdir()
    bind = subprocess.run(["mount", "--bind", str(tree), str(mount)], capture_output=True)
    if bind.returncode != 0:
        pytest.skip(f"cannot bind-mount here: {bind.stderr.decode().strip()}")
    try:
        remount = subprocess.run(
            ["mount", "-o", "remount,ro,bind", str(mount)], capture_output=True
        )
        if remount.returncode != 0:
            pytest.skip(f"cannot remount read-only: {remount.stderr.decode().strip()}")
        assert _read_only(mount)
        env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
        env |= {"PYTHONPATH": str(mount), "HOME": "/proc/rlci-no-home"}
        code = (
            "import gymnasium as gym, rlci.envs\n"
            "from rlci.agents import EpsilonGreedy, SarsaLambda, train\n"
            "env = gym.make_vec('rlci/FlashingGoal-v0', num_envs=2, "
            "vectorization_mode='vector_entry_point', max_episode_steps=20)\n"
            "agent = SarsaLambda.for_env(env, policy=EpsilonGreedy(), seed=0)\n"
            "print(train(agent, env, 2).steps.tolist())\n"
        )
        done = subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600
        )
        assert done.returncode == 0, done.stderr[-2000:]
        assert done.stdout.strip().startswith("[[")
        assert not list(mount.rglob("*.nbi"))
    finally:
        subprocess.run(["umount", str(mount)], capture_output=True)


def _read_only(path: Path) -> bool:
    """Whether writing into ``path`` fails (root ignores permission bits, not a ro mount)."""
    try:
        (path / ".probe").write_text("x")
    except OSError:
        return True
    return False


def _defines_kernels(source: str) -> bool:
    """Whether a function of ``source`` is decorated with ``compiled`` (bare, called, as an
    attribute) or with a module-level name bound to ``compiled(...)``."""
    tree = ast.parse(source)
    aliases = {
        target.id
        for node in tree.body
        if isinstance(node, ast.Assign) and re.fullmatch(r"compiled\(.*\)", ast.unparse(node.value))
        for target in node.targets
        if isinstance(target, ast.Name)
    }
    decorator = re.compile(rf"(\w+\.)*({'|'.join(['compiled', *aliases])})(\(.*\))?")
    return any(
        decorator.fullmatch(ast.unparse(expression))
        for node in ast.walk(tree)
        if isinstance(node, ast.FunctionDef)
        for expression in node.decorator_list
    )


def test_the_kernel_finder_reads_decorators_not_text() -> None:
    assert _jit.defines_kernels("from rlci._jit import compiled\n@compiled\ndef f(x):\n    pass\n")
    assert _jit.defines_kernels(
        "from rlci import _jit\n@_jit.compiled(error_model='numpy')\ndef f(x):\n    pass\n"
    )
    assert _jit.defines_kernels(
        "from rlci._jit import (\n    pairwise_sum,\n    compiled,\n)\n"
        "_fast = compiled(error_model='numpy')\n@_fast\ndef f(x):\n    pass\n"
    )
    assert _jit.defines_kernels("from rlci._jit import compiled as jit\n@jit\ndef f():\n    pass\n")
    assert not _jit.defines_kernels('"""Decorate a rule with ``@compiled``."""\nx = 1\n')
    assert not _jit.defines_kernels("from rlci.envs._compiled_form import compiled_form\n")
    assert not _jit.defines_kernels("from rlci._jit import compiled\ndef f():\n    pass\n")


def test_exactly_the_modules_that_define_kernels_are_in_the_cache_digest(tmp_path: Path) -> None:
    package = Path(_jit.__file__).resolve().parent
    sources = {path.relative_to(package): path.read_text() for path in package.rglob("*.py")}
    with_kernels = sorted(path for path, source in sources.items() if _defines_kernels(source))
    assert len(with_kernels) > 10
    digested = [path.relative_to(package) for path in _jit.kernel_modules(package)]
    assert Path("_jit.py") in with_kernels and digested == with_kernels
    copy = tmp_path / "rlci"
    shutil.copytree(package, copy, ignore=shutil.ignore_patterns("__pycache__"))
    before = _jit._kernel_digest(copy)
    mentions = [p for p, s in sources.items() if "compiled" in s and p not in digested]
    assert Path("agents/policies.py") in mentions
    for relative in [*with_kernels, *mentions]:
        path = copy / relative
        path.write_text(sources[relative] + "\n")
        assert (_jit._kernel_digest(copy) != before) == (relative in with_kernels), relative
        path.write_text(sources[relative])
