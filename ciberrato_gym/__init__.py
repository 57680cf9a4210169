"""ciberrato-gym: the CiberRato maze-robot simulator, bit-exact, as Gymnasium environments.

Importing the package registers the environments::

    import gymnasium as gym
    env = gym.make("ciberrato_gym:CiberRato-v0")

Each id is an entry point plus ``kwargs`` (:data:`ENV_SPECS`): a year or a scoring mode of a
challenge is a registration, not a class (the task classes list theirs under "Registered
configurations"). Keyword arguments given to ``gym.make`` override the registered ones.
"""

from __future__ import annotations

__version__ = "0.1.0"

# ``ciberrato-gym serve`` binds its port first, before the imports below (stdlib only; a no-op
# for every other import of the package).
from .launch import bind_if_serving

bind_if_serving()

from typing import Any  # noqa: E402

from gymnasium.envs.registration import register, registry  # noqa: E402

_TASKS = "ciberrato_gym.envs.tasks"

# id -> (entry point, kwargs)
ENV_SPECS: dict[str, tuple[str, dict[str, Any]]] = {
    "CiberRato-v0": ("ciberrato_gym.envs:CiberRatoEnv", {}),
    "CiberRato-C1-v0": (f"{_TASKS}:C1ControlEnv", {"year": "rmi-2425"}),
    "CiberRato-C2-v0": (f"{_TASKS}:C2MappingEnv", {"year": "rmi-2425"}),
    "CiberRato-C3-v0": (f"{_TASKS}:C3PlanningEnv", {"year": "rmi-2425"}),
    "CiberRato-C4-v0": (f"{_TASKS}:C4Env", {"year": "rmi-2425"}),
    "CiberRato-C1-2122-v0": (f"{_TASKS}:C1ControlEnv", {"year": "rmi-2122", "loop_order": "2122"}),
    "CiberRato-C4-2122-v0": (f"{_TASKS}:C4Env", {"year": "rmi-2122"}),
    # The line years (§8.5.1): painted lines, each challenge scored by its year's mode (C1: 4 in
    # 2022/23, 7 in 2023/24; C2: 5; C3, C4: 6) and graded with its year's script (§8.5.8).
    "CiberRato-C1-2223-v0": (f"{_TASKS}:C1ControlEnv", {"year": "rmi-2223"}),
    "CiberRato-C1-2324-v0": (f"{_TASKS}:C1ControlEnv", {"year": "rmi-2324"}),
    "CiberRato-C1a-2324-v0": (f"{_TASKS}:C1ControlEnv", {"year": "rmi-2324", "challenge": "C1a"}),
    "CiberRato-C2-2223-v0": (f"{_TASKS}:C2MappingEnv", {"year": "rmi-2223"}),
    "CiberRato-C2a-2223-v0": (f"{_TASKS}:C2MappingEnv", {"year": "rmi-2223", "challenge": "C2a"}),
    "CiberRato-C2-2324-v0": (f"{_TASKS}:C2MappingEnv", {"year": "rmi-2324"}),
    "CiberRato-C2min-2324-v0": (f"{_TASKS}:C2MappingEnv", {"year": "rmi-2324", "challenge": "C2-min"}),
    "CiberRato-C3-2223-v0": (f"{_TASKS}:C3PlanningEnv", {"year": "rmi-2223"}),
    "CiberRato-C3-2324-v0": (f"{_TASKS}:C3PlanningEnv", {"year": "rmi-2324"}),
    "CiberRato-C3min-2324-v0": (f"{_TASKS}:C3PlanningEnv", {"year": "rmi-2324", "challenge": "C3-min"}),
    "CiberRato-C4-2223-v0": (f"{_TASKS}:C4Env", {"year": "rmi-2223"}),
    "CiberRato-C4XL-2223-v0": (f"{_TASKS}:C4Env", {"year": "rmi-2223", "challenge": "C4XL"}),
    "CiberRato-C4-2324-v0": (f"{_TASKS}:C4Env", {"year": "rmi-2324"}),
}


def vector_entry_point(entry_point: str) -> str:
    """The native vector env of a scalar entry point (``gymnasium.make_vec``; docs/vector.md):
    ``…:C4Env`` -> ``ciberrato_gym.envs.vector:C4VectorEnv``."""
    name = entry_point.rpartition(":")[2].removesuffix("Env")
    return f"ciberrato_gym.envs.vector:{name}VectorEnv"


def _register() -> None:
    for env_id, (entry_point, kwargs) in ENV_SPECS.items():
        if env_id not in registry:
            register(
                id=env_id,
                entry_point=entry_point,
                vector_entry_point=vector_entry_point(entry_point),
                kwargs=dict(kwargs),
            )


_register()
