"""What importing a layer loads, and the ways the environments get registered with Gymnasium.

Each check runs in a fresh interpreter: what a module imports is only visible before
anything else has imported it.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import json
import os
import subprocess
import sys
from pathlib import Path
from types import FunctionType, ModuleType

import pytest

import rlci

SOURCE_ROOT = Path(rlci.__file__).resolve().parents[1]


def _run(code: str) -> dict[str, object]:
    """Run ``code`` in a fresh interpreter on this checkout; it prints one JSON object."""
    env = {**os.environ, "PYTHONPATH": str(SOURCE_ROOT)}
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=False
    )
    assert done.returncode == 0, done.stderr
    result: dict[str, object] = json.loads(done.stdout.strip().splitlines()[-1])
    return result


def test_import_rlci_stats_loads_no_gymnasium_envs_or_agents() -> None:
    loaded = _run(
        "import json, sys\n"
        "import rlci.stats\n"
        "names = ('gymnasium', 'rlci.envs', 'rlci.agents', 'rlci.features')\n"
        "print(json.dumps({name: name in sys.modules for name in names}))\n"
    )
    assert loaded == {
        "gymnasium": False,
        "rlci.envs": False,
        "rlci.agents": False,
        "rlci.features": False,
    }


@pytest.mark.parametrize(
    "imports",
    ["import rlci\nimport gymnasium as gym\n", "import gymnasium as gym\nimport rlci\n"],
    ids=["rlci-first", "gymnasium-first"],
)
def test_import_rlci_registers_in_either_order_without_importing_the_envs(imports: str) -> None:
    seen = _run(
        "import json, sys\n" + imports + "registered = 'rlci/MovingGoal-v1' in gym.registry\n"
        "envs_loaded = 'rlci.envs' in sys.modules\n"
        "env = gym.make('rlci/FlashingGoal-v0')\n"
        "print(json.dumps({'registered': registered, 'envs_loaded': envs_loaded,\n"
        "                  'made': type(env.unwrapped).__name__}))\n"
    )
    assert seen == {"registered": True, "envs_loaded": False, "made": "FlashingGoalEnv"}


def test_gymnasium_module_syntax_registers_without_importing_rlci_first() -> None:
    seen = _run(
        "import json\n"
        "import gymnasium as gym\n"
        "env = gym.make_vec('rlci:rlci/PoleBalancing-v0', num_envs=2,\n"
        "                   vectorization_mode='vector_entry_point')\n"
        "print(json.dumps({'made': type(env).__name__}))\n"
    )
    assert seen == {"made": "PoleBalancingVectorEnv"}


def test_import_rlci_envs_registers_every_task() -> None:
    seen = _run(
        "import json\n"
        "import rlci.envs\n"
        "import gymnasium as gym\n"
        "ids = rlci.envs.ENV_IDS\n"
        "print(json.dumps({'ids': len(ids), 'registered': sum(i in gym.registry for i in ids)}))\n"
    )
    assert seen == {"ids": 4, "registered": 4}


def _assigned_names(module: ModuleType) -> set[str]:
    """The names a module's source assigns at module level (constants, type aliases)."""
    tree = ast.parse(inspect.getsource(module))
    targets = [
        target
        for node in tree.body
        if isinstance(node, ast.Assign | ast.AnnAssign)
        for target in (node.targets if isinstance(node, ast.Assign) else [node.target])
    ]
    return {target.id for target in targets if isinstance(target, ast.Name)}


def test_every_public_statistics_name_comes_from_the_module_its_lazy_table_names() -> None:
    import rlci.stats

    assert sorted(rlci.stats.__all__) == sorted(rlci.stats._LAZY)
    assert len(set(rlci.stats.__all__)) == len(rlci.stats.__all__)
    for name, where in rlci.stats._LAZY.items():
        value = getattr(rlci.stats, name)
        module = importlib.import_module(where)
        assert value is getattr(module, name), name
        if isinstance(value, type | FunctionType) or callable(getattr(value, "__wrapped__", None)):
            assert value.__module__ == where, name
        else:  # a constant or a typing alias has no module of its own: assigned there
            assert name in _assigned_names(module), name


def test_every_interval_method_names_the_module_that_defines_its_function() -> None:
    import rlci.stats

    for method in rlci.stats.INTERVAL_METHODS.values():
        assert method.module == rlci.stats._LAZY[method.function], method.name
        assert method.compute is getattr(rlci.stats, method.function), method.name
