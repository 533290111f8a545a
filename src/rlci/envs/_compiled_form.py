"""The bridge from an rlci env to the arrays its kernels act on.

:func:`compiled_form` hands a caller that runs :func:`rlci.envs._kernels.vector_step` many
times inside one compiled call (the agents' compiled training loop) the arrays of an env of
:mod:`rlci.envs._core` or :mod:`rlci.envs._vector_env`, as a
:class:`rlci.envs._kernels.CompiledEnv`. It stands above both env modules, which step
through the kernels themselves.
"""

from __future__ import annotations

from rlci.envs._core import TaskEnv
from rlci.envs._kernels import CompiledEnv
from rlci.envs._vector_env import TaskVectorEnv

__all__ = ["compiled_form"]


def compiled_form(env: object) -> CompiledEnv | None:
    """The arrays of an rlci env for the kernels; None for any other env (or a wrapped one).

    A :class:`rlci.envs._vector_env.TaskVectorEnv` (what ``gymnasium.make_vec(id,
    vectorization_mode="vector_entry_point")`` returns, unwrapped) gives its copies, time
    limit and autoreset flags. A single :class:`rlci.envs._core.TaskEnv` gives one copy and
    no time limit (that is ``gymnasium.make``'s ``TimeLimit`` wrapper, so ``gymnasium.make``
    returns an env this function cannot see through); :func:`rlci.envs._kernels.vector_step`
    on it steps it as a ``SyncVectorEnv`` over it would (an episode that ended is reset by
    the next step).
    The env must have been reset; build the form again after a seeded reset (which gives
    the copies new Generators).
    """
    if isinstance(env, (TaskEnv, TaskVectorEnv)):
        return env._compiled_form()
    return None
