"""ciberrato-gym: the CiberRato maze-robot simulator, bit-exact, as Gymnasium environments.

Importing the package registers the environments::

    import gymnasium as gym
    env = gym.make("ciberrato_gym:CiberRato-v0")
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

__version__ = "0.1.0"


ENV_IDS = {
    "CiberRato-v0": "ciberrato_gym.envs:CiberRatoEnv",
    "CiberRato-C1-v0": "ciberrato_gym.envs.tasks:C1ControlEnv",
    "CiberRato-C2-v0": "ciberrato_gym.envs.tasks:C2MappingEnv",
    "CiberRato-C3-v0": "ciberrato_gym.envs.tasks:C3PlanningEnv",
    "CiberRato-C4-v0": "ciberrato_gym.envs.tasks:C4Env",
}


def _register() -> None:
    for env_id, entry_point in ENV_IDS.items():
        if env_id not in registry:
            register(id=env_id, entry_point=entry_point)


_register()
