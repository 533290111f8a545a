"""What importing a layer loads, and the ways the environments get registered with Gymnasium.

Each check runs in a fresh interpreter: what a module imports is only visible before
anything else has imported it.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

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
