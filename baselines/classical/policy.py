"""The classical agent as a ``ciberrato_gym.policies`` plug-in: ``rollout --policy classical``.

``classical(env)`` wraps :class:`~baselines.classical.agent.ClassicalAgent` in the policy
interface (``reset(obs, info)``, ``act(obs, info)``, ``map_text()``, ``path_text()``); the
factory's ``env_kwargs`` ask for the agent's IR angles (0°, 90°, −90°, 180°).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .agent import IR_ANGLES_DEG, ClassicalAgent
from .config import AgentConfig
from .control import Gains


class ClassicalPolicy:
    """One classical agent for one env; the action is cut to the env's action size."""

    def __init__(self, env: Any, gains: Gains = Gains(), config: AgentConfig | None = None) -> None:  # noqa: B008
        self.agent = ClassicalAgent(gains, sim_time=int(env.unwrapped.params.sim_time), config=config or AgentConfig())
        self.n_actions = int(env.action_space.shape[0])

    def reset(self, obs: dict[str, Any], info: dict[str, Any]) -> None:
        self.agent.reset(n_targets=info.get("n_beacons"))  # NBeacons, as the registration Reply says

    def act(self, obs: dict[str, Any], info: dict[str, Any]) -> np.ndarray:
        return self.agent.act(obs)[: self.n_actions]

    def map_text(self) -> str:
        return self.agent.map_text()

    def path_text(self) -> str:
        return self.agent.path_text()


def classical(env: Any) -> ClassicalPolicy:
    """The ``classical`` policy (hand gains) for ``env``."""
    return ClassicalPolicy(env)


classical.env_kwargs = {"ir_angles": IR_ANGLES_DEG}  # type: ignore[attr-defined]
