"""ciberrato-gym: the CiberRato maze-robot simulator, bit-exact, as Gymnasium environments.

Importing the package registers the environments::

    import gymnasium as gym
    env = gym.make("ciberrato_gym:CiberRato-v0")

Each id is an entry point plus ``kwargs`` (:data:`ENV_SPECS`): a year or a scoring mode of a
challenge is a registration, not a class (the task classes list theirs under "Registered
configurations"). Keyword arguments given to ``gym.make`` override the registered ones.
"""

from __future__ import annotations

from typing import Any

from gymnasium.envs.registration import register, registry

__version__ = "0.1.0"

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
    # The line years' C1: painted-line loops, scored by that year's mode (4: 2022/23, 7: 2023/24).
    "CiberRato-C1-2223-v0": (f"{_TASKS}:C1ControlEnv", {"year": "rmi-2223"}),
    "CiberRato-C1-2324-v0": (f"{_TASKS}:C1ControlEnv", {"year": "rmi-2324"}),
}
ENV_IDS: dict[str, str] = {env_id: entry for env_id, (entry, _) in ENV_SPECS.items()}


def _register() -> None:
    for env_id, (entry_point, kwargs) in ENV_SPECS.items():
        if env_id not in registry:
            register(id=env_id, entry_point=entry_point, kwargs=dict(kwargs))


_register()
