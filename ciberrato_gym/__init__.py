"""ciberrato-gym: the CiberRato maze-robot simulator, bit-exact, as Gymnasium environments.

Importing the package registers the environments::

    import gymnasium as gym
    env = gym.make("ciberrato_gym:CiberRato-v0")
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

__version__ = "0.1.0"


def _register() -> None:
    if "CiberRato-v0" not in registry:
        register(id="CiberRato-v0", entry_point="ciberrato_gym.envs:CiberRatoEnv")


_register()
