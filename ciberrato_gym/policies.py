"""Policies by name: the ``ciberrato_gym.policies`` entry-point group, plus a user's ``MODULE:NAME``.

A *policy factory* is a callable ``NAME(env)`` returning a *policy*, an object with

* ``act(obs, info) -> action`` (required): the action for the observation and ``info`` of
  the last ``reset``/``step``;
* ``reset(obs, info)`` (optional): called after every ``env.reset``;
* ``map_text()`` / ``path_text()`` (optional): the ``.map`` / ``.path`` the agent hands in at
  the end (C2–C4), each ``str`` or ``None``.

A factory may carry an ``env_kwargs`` dict (e.g. ``{"ir_angles": (0, 90, -90, 180)}``): the
keyword arguments the env must be made with for this policy (``ciberrato-gym rollout`` passes
them to ``gym.make``). A plain class works as a factory (``MyAgent(env)``).

Names are looked up in the installed packages' entry points of group ``ciberrato_gym.policies``
(this project registers ``wander``, ``classical`` and ``line`` in ``pyproject.toml``); a checkout that
was not re-installed knows the shipped ones from :data:`SHIPPED`. Anything with a colon is
``MODULE:NAME`` (``my_agent:Agent``, or a file: ``path/to/my_agent.py:Agent``). The core
imports no baseline: ``classical`` and ``line`` are only names here, resolved when asked for.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import sys
from collections.abc import Callable
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any, Protocol

import numpy as np

GROUP = "ciberrato_gym.policies"
# The shipped policies, for a checkout whose entry-point metadata is missing or stale.
SHIPPED: dict[str, str] = {
    "wander": "ciberrato_gym.policies:wander",
    "classical": "baselines.classical.policy:classical",
    "line": "baselines.line.controller:make_policy",
}


class Policy(Protocol):
    """What a policy must offer (``reset``, ``map_text`` and ``path_text`` are optional)."""

    def act(self, obs: dict[str, Any], info: dict[str, Any]) -> Any: ...


PolicyFactory = Callable[[Any], Policy]


class PolicyError(ValueError):
    """A policy name that cannot be resolved or loaded; the message is one line for the user."""


def available() -> dict[str, str]:
    """Every policy known by name: ``{name: "module:attribute"}`` (entry points win)."""
    found = dict(SHIPPED)
    found.update({ep.name: ep.value for ep in entry_points(group=GROUP)})
    return dict(sorted(found.items()))


def _import_module(module: str) -> Any:
    if module.endswith(".py") or os.sep in module or "/" in module:
        path = Path(module)
        if not path.is_file():
            raise PolicyError(f"policy file {module} does not exist")
        spec = importlib.util.spec_from_file_location(path.stem, path)
        if spec is None or spec.loader is None:
            raise PolicyError(f"cannot load {module} as a Python module")
        loaded = importlib.util.module_from_spec(spec)
        sys.modules.setdefault(path.stem, loaded)
        spec.loader.exec_module(loaded)
        return loaded
    if "" not in sys.path and os.getcwd() not in sys.path:  # a user's module beside them
        sys.path.insert(0, os.getcwd())
    return importlib.import_module(module)


def load_factory(spec: str) -> PolicyFactory:
    """The factory for a registered name or a ``MODULE:NAME`` reference."""
    if ":" not in spec:
        known = available()
        if spec not in known:
            raise PolicyError(f"unknown policy {spec!r}; known: {', '.join(known)} (or MODULE:NAME)")
        target = known[spec]
    else:
        target = spec
    module, _, attribute = target.rpartition(":")
    if not module or not attribute:
        raise PolicyError(f"policy {spec!r} is not NAME or MODULE:NAME")
    try:
        loaded = _import_module(module)
    except ImportError as err:
        raise PolicyError(f"policy {spec!r}: cannot import {module} ({err})") from err
    factory = getattr(loaded, attribute, None)
    if not callable(factory):
        raise PolicyError(f"policy {spec!r}: {module} has no callable {attribute!r}")
    return factory


def env_kwargs(factory: PolicyFactory) -> dict[str, Any]:
    """The env keyword arguments a factory asks for (``{}`` if none)."""
    return dict(getattr(factory, "env_kwargs", None) or {})


def make_policy(factory: PolicyFactory, env: Any) -> Policy:
    """``factory(env)``, checked to have an ``act`` method."""
    policy = factory(env)
    if not callable(getattr(policy, "act", None)):
        raise PolicyError(f"{getattr(factory, '__name__', factory)}(env) returned an object without act(obs, info)")
    return policy


class WanderPolicy:
    """Drive forward, turn away from the nearer side wall; a smoke-test policy, not a solver.

    Needs the default IR angles (0°, 60°, −60°, 180°); never sends Finish, hands in nothing.
    """

    def __init__(self, n_actions: int = 3) -> None:
        self.n_actions = n_actions

    def act(self, obs: dict[str, Any], info: dict[str, Any] | None = None) -> np.ndarray:
        front, left, right = (float(v) for v in obs["ir"][:3])
        action = np.zeros(self.n_actions, dtype=np.float32)
        if front > 1.5:  # closer than ~0.7 units ahead: spin towards the more open side
            turn = 1.0 if right > left else -1.0
            action[:2] = (-0.5 * turn, 0.5 * turn)
        else:
            steer = float(np.clip(0.3 * (right - left), -0.4, 0.4))
            action[:2] = (0.8 + steer, 0.8 - steer)
        return action


def wander(env: Any) -> WanderPolicy:
    """The ``wander`` policy for ``env`` (its action size)."""
    return WanderPolicy(int(env.action_space.shape[0]))
