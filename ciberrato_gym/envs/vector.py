"""The native vector envs: ``gymnasium.make_vec(id, num_envs=N)`` for every registered id.

One :class:`CiberRatoVectorEnv` steps N robots, each in its own simulator, and returns what a
``SyncVectorEnv`` of N ``gym.make(id)`` envs returns, exactly, with less of its cost: no
wrapper stack per env, no observation dict per env (the batch is built from the robots' Measures,
one array per key: ``protocol.measures_to_obs_batch``), and infos batched one array per key
(Gymnasium's ``_add_info`` merges them env by env and rebuilds each mask every time). Robot i
is the scalar env ``gym.make(id)`` reset with the seed the vector env gives it
(``reset(seed=s)``: env i gets ``s + i``, as Gymnasium's vector envs do), stepped with action
row i and reset on the step after its episode ends (``AutoresetMode.NEXT_STEP``, Gymnasium's
default): ``tests/core/test_vector_exact.py`` checks it on every registered id, observation, reward,
flags and info, across autoresets.

The sub-envs are the task classes themselves (``env.envs[i]``, unwrapped): their task hooks,
scorers and grades are the one copy of each rule. ``call(name, ...)`` reaches them, e.g.
``envs.call("submit", map_text=...)``. The wrappers ``gym.make`` adds change no result here
(no ``max_episode_steps`` is registered; the checkers only warn); the one rule they add, no
``step`` before ``reset``, is kept (``gymnasium.error.ResetNeeded``), and a
``max_episode_steps`` given to ``make_vec`` truncates as ``gym.make``'s ``TimeLimit`` does.
The batch of actions is checked before any sub-env steps, so a bad row leaves every sub-env
as it was.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, ClassVar, Protocol, TypeVar

import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ..physics.batch_ir import BatchIR
from ..physics.batch_los import BatchLOS
from ..physics.per_lab import PerLab
from ..physics.robot import Robot
from ..physics.simulator import Simulator, readings_are_measures
from ..physics.world import World
from ..protocol.observation import ObsLayout, measures_to_obs_batch, readings_to_obs_batch
from . import tasks
from . import validation as check
from .ciberrato_env import CiberRatoEnv

Info = dict[str, Any]


class CiberRatoVectorEnv(VectorEnv):
    """N robots of one env class, each in its own simulator, batched the Gymnasium way.

    ## Arguments
    ``num_envs`` (>= 1), ``max_episode_steps`` (truncate each episode after that many steps,
    as ``gym.make(id, max_episode_steps=k)`` does; default none), then the scalar env's keyword
    arguments (the registration's ``kwargs`` and those given to ``make_vec``), the same for
    every sub-env.
    ## Spaces
    ``single_observation_space`` / ``single_action_space`` are the scalar env's;
    ``observation_space`` / ``action_space`` their ``batch_space`` (actions: ``(N, 2 + leds)``).
    ## Step
    Returns the batched observation (a fresh dict of arrays), float64 rewards, bool
    terminations and truncations and the infos as ``SyncVectorEnv`` batches them (a key's
    array plus its ``_key`` mask; a tuple such as ``pose`` in an object array; ``rewards`` and
    ``official`` as nested dicts). A sub-env whose episode ended in the previous step is reset
    instead of stepped: its observation and info are the reset's, reward 0, flags False.
    """

    env_class: ClassVar[type[CiberRatoEnv]] = CiberRatoEnv
    metadata: dict[str, Any] = {
        "autoreset_mode": AutoresetMode.NEXT_STEP,
        "render_modes": CiberRatoEnv.metadata["render_modes"],
    }

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int | None = None,
        ir_kernel: Callable[[World], IRKernel] | None = BatchIR,
        los_kernel: Callable[[World], LOSKernel] | None = BatchLOS,
        **kwargs: Any,
    ) -> None:
        self.num_envs = _check_count("num_envs", num_envs)
        self.max_episode_steps = (
            None if max_episode_steps is None else _check_count("max_episode_steps", max_episode_steps)
        )
        self._elapsed = np.zeros(self.num_envs, dtype=np.int64)  # steps of each episode (TimeLimit's count)
        self.envs: list[CiberRatoEnv] = [self.env_class(**kwargs) for _ in range(self.num_envs)]
        first = self.envs[0]
        if first.config["fast"]:  # the sub-envs' compiled kernels: the batches' too, unless others were given
            ir_kernel, los_kernel = _fast_kernels(ir_kernel, los_kernel)
        self.metadata = {**type(self).metadata, "render_fps": first.metadata["render_fps"]}
        self.render_mode = first.render_mode
        self.single_observation_space: spaces.Dict = first.observation_space  # type: ignore[assignment]
        self.single_action_space: spaces.Box = first.action_space  # type: ignore[assignment]
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._n_actions = int(self.single_action_space.shape[0])
        self._obs_spaces = [(key, space.shape, space.dtype) for key, space in self.observation_space.spaces.items()]  # type: ignore[attr-defined]
        self._layout = ObsLayout.from_spaces(self.single_observation_space.spaces)
        self._verbatim = readings_are_measures(first.params)
        self._ended = np.zeros(self.num_envs, dtype=np.bool_)  # reset on the next step (NEXT_STEP)
        self._was_reset = False
        self.ir_kernel, self.los_kernel = ir_kernel, los_kernel

    # --- gymnasium API -------------------------------------------------------------------------

    def reset(
        self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], Info]:
        seeds = self._seeds(seed)
        options = dict(options) if options is not None else None
        mask = self._reset_mask(options)
        infos: list[Info | None] = [None] * self.num_envs
        given: dict[int, dict[str, Any]] = {}
        for i, env in enumerate(self.envs):
            if mask[i]:
                given[i], infos[i] = env.reset(seed=seeds[i], options=options)
        if self._ir_kernel is not None or self._los_kernel is not None:  # built here, once per lab
            for env in self.envs:
                self._kernels(env.sim.world)
        self._ended[mask] = False
        self._elapsed[mask] = 0
        self._was_reset = True
        return self._batched_obs(given), batch_infos(infos, self.num_envs)

    def step(self, actions: Any) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, np.ndarray, Info]:
        if not self._was_reset:
            raise ResetNeeded("Cannot call env.step() before calling env.reset()")
        rows = self._checked_actions(actions)
        n = self.num_envs
        rewards, terminated, truncated = [0.0] * n, [False] * n, [False] * n  # lists: cheaper per item
        infos: list[Info | None] = [None] * n
        given: dict[int, dict[str, Any]] = {}  # observations a sub-env built itself (resets, ends)
        stepping: list[int] = []  # sub-envs whose simulator takes a cycle this step
        values = rows.astype(np.float64).tolist()  # each row as the scalar env's check returns it
        envs = self.envs
        for i, (env, ended) in enumerate(zip(envs, self._ended.tolist())):
            if ended:
                given[i], infos[i] = env.reset()
                continue
            repeated = env._step_begin(values[i])
            if repeated is None:
                stepping.append(i)
            else:
                given[i], rewards[i], terminated[i], truncated[i], infos[i] = repeated
        self._cycle([envs[i].sim for i in stepping])
        for i in stepping:
            obs, rewards[i], terminated[i], truncated[i], infos[i] = envs[i]._step_end(obs=False)
            if obs is not None:  # the episode's end: kept by the env for its repeated outcome
                given[i] = obs
        done_by_env = np.array(terminated, dtype=np.bool_)
        cut = np.array(truncated, dtype=np.bool_)
        if self.max_episode_steps is not None:
            self._elapsed = np.where(self._ended, 0, self._elapsed + 1)
            cut |= self._elapsed >= self.max_episode_steps
        self._ended = done_by_env | cut
        rewards_array = np.array(rewards, dtype=np.float64)
        return self._batched_obs(given), rewards_array, done_by_env, cut, batch_infos(infos, n)

    def render(self) -> tuple[Any, ...] | None:
        if self.render_mode is None:
            return None
        return tuple(env.render() for env in self.envs)

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """Call method ``name`` of every sub-env (or read attribute ``name``), as SyncVectorEnv does."""
        results = []
        for env in self.envs:
            attr = getattr(env, name)
            results.append(attr(*args, **kwargs) if callable(attr) else attr)
        return tuple(results)

    def get_attr(self, name: str) -> tuple[Any, ...]:
        return tuple(getattr(env, name) for env in self.envs)

    def close_extras(self, **kwargs: Any) -> None:
        for env in self.envs:
            env.close()

    # --- the simulators' cycle, batched ---------------------------------------------------------

    @property
    def ir_kernel(self) -> Callable[[World], IRKernel] | None:
        """The IR cone distances of many lone robots in one world: ``ir_kernel(world).distances(
        poses, angles)`` is ``ir_distances(world, x, y, theta, angles)`` for each ``(x, y, theta)``,
        bit for bit (default :class:`~ciberrato_gym.physics.batch_ir.BatchIR`, numpy). ``None``:
        each simulator senses on its own, the scalar path."""
        return self._ir_kernel

    @ir_kernel.setter
    def ir_kernel(self, factory: Callable[[World], IRKernel] | None) -> None:
        self._ir_kernel = _checked_kernel("ir_kernel", factory)
        self._clear_kernels()

    @property
    def los_kernel(self) -> Callable[[World], LOSKernel] | None:
        """The beacons' line of sight of many robots in one world: ``los_kernel(world).blocked(
        points)`` is, per point and beacon, ``world.segment_blocked(point, beacon, its filter)``
        (default :class:`~ciberrato_gym.physics.batch_los.BatchLOS`). ``None``: the scalar path."""
        return self._los_kernel

    @los_kernel.setter
    def los_kernel(self, factory: Callable[[World], LOSKernel] | None) -> None:
        self._los_kernel = _checked_kernel("los_kernel", factory)
        self._clear_kernels()

    def _clear_kernels(self) -> None:
        # Sub-envs in the same lab share its kernels (each simulator builds its own World).
        self._kernels: PerLab[Kernels] = PerLab(self._build_kernels)

    def _build_kernels(self, world: World) -> Kernels:
        """The kernels of ``world``'s lab (no line-of-sight kernel in a lab without beacons)."""
        return (
            None if self._ir_kernel is None else self._ir_kernel(world),
            None if self._los_kernel is None or not world.lab.beacons else self._los_kernel(world),
        )

    def _cycle(self, sims: Sequence[Simulator]) -> None:
        """``Simulator.step()`` of each of ``sims``, phase by phase: every motion, then the IR
        distances and beacon lines of sight of all lone robots at once per lab (the kernels),
        then each sim's sensing (its own noise draws, in its own order), scoring and states."""
        cycles = [sim.step_motion() for sim in sims]
        ir: list[dict[int, list[float]] | None] = [None] * len(sims)
        blocked: list[dict[int, list[bool]] | None] = [None] * len(sims)
        if self._ir_kernel is not None or self._los_kernel is not None:
            groups: dict[tuple[int, tuple[float, ...]], list[tuple[int, Robot]]] = {}
            kernels: dict[int, Kernels] = {}  # by id: the PerLab keeps each pair alive
            for k, (sim, cycle) in enumerate(zip(sims, cycles)):
                robot = sim.lone_sensing(cycle)
                if robot is not None:
                    pair = self._kernels(sim.world)
                    kernels[id(pair)] = pair
                    groups.setdefault((id(pair), robot.ir_angles), []).append((k, robot))
            for (key, angles), members in groups.items():
                ir_kernel, los_kernel = kernels[key]
                if ir_kernel is not None and len(members) >= getattr(ir_kernel, "min_batch", 1):
                    poses = [(r.x, r.y, r.theta) for _, r in members]
                    for (k, robot), dists in zip(members, ir_kernel.distances(poses, angles)):
                        ir[k] = {robot.id: dists}
                if los_kernel is not None and len(members) >= getattr(los_kernel, "min_batch", 1):
                    for (k, robot), hidden in zip(members, los_kernel.blocked([(r.x, r.y) for _, r in members])):
                        blocked[k] = {robot.id: hidden}
        for sim, cycle, known_ir, known_blocked in zip(sims, cycles, ir, blocked):
            sim.step_sense(cycle, known_ir, known_blocked)
            sim.step_finish(cycle)

    # --- helpers -------------------------------------------------------------------------------

    def _seeds(self, seed: int | Sequence[int | None] | None) -> list[int | None]:
        """Gymnasium's vector convention: ``None`` for all, an int ``s`` as ``s, s+1, …``, or one per env."""
        if seed is None:
            return [None] * self.num_envs
        if isinstance(seed, (int, np.integer)):
            return [int(seed) + i for i in range(self.num_envs)]
        seeds = list(seed)
        if len(seeds) != self.num_envs:
            raise ValueError(f"seed: a list of seeds must have num_envs={self.num_envs} entries, got {len(seeds)}")
        return seeds

    def _reset_mask(self, options: dict[str, Any] | None) -> np.ndarray:
        """``options["reset_mask"]`` (removed from the options, as SyncVectorEnv does), else all."""
        if options is None or "reset_mask" not in options:
            return np.ones(self.num_envs, dtype=np.bool_)
        mask = options.pop("reset_mask")
        if not isinstance(mask, np.ndarray) or mask.dtype != np.bool_ or mask.shape != (self.num_envs,):
            raise ValueError(f"options['reset_mask'] must be a bool array of shape ({self.num_envs},), got {mask!r}")
        if not self._was_reset and not mask.all():
            raise ResetNeeded("the first reset() must reset every sub-env")
        return mask

    def _checked_actions(self, actions: Any) -> np.ndarray:
        """The ``(N, A)`` batch, checked at once; a bad row is named by the scalar env's own check.
        A batch that passes has rows the scalar check passes too (shape, real, finite)."""
        array = np.asarray(actions)
        shape = (self.num_envs, self._n_actions)
        if array.shape != shape:
            raise ValueError(f"actions must have shape {shape}, got shape {array.shape}")
        if array.dtype.kind not in "iuf" or not np.isfinite(array).all():
            for i, row in enumerate(array):
                try:
                    check.check_action(row, self._n_actions)
                except ValueError as err:
                    raise ValueError(f"actions[{i}]: {err}") from None
        return array

    def _batched_obs(self, given: dict[int, dict[str, Any]]) -> dict[str, np.ndarray]:
        """One fresh array per key, in the space's order: row i is ``given[i]`` (an observation the
        sub-env built), else sub-env i's Measures now, through the rules its own ``_obs`` uses
        (the batched form: one array per key over the robots, no observation dict each). An env
        left as it was observes what it last did: its simulator has not moved since."""
        measured = [i for i in range(self.num_envs) if i not in given] if given else range(self.num_envs)
        envs = self.envs
        if self._verbatim:  # the Measures would copy the robots' readings: read them, build no Measures
            built = readings_to_obs_batch([envs[i].robot for i in measured], self._layout)
        else:
            built = measures_to_obs_batch([envs[i].sim.measures(envs[i].robot.id) for i in measured], self._layout)
        if not given:
            return {key: built[key] for key, _, _ in self._obs_spaces}
        out: dict[str, np.ndarray] = {}
        for key, shape, dtype in self._obs_spaces:
            array = out[key] = np.empty(shape, dtype=dtype)
            array[measured] = built[key]
            for i, obs in given.items():
                array[i] = obs[key]
        return out


class IRKernel(Protocol):
    """What ``CiberRatoVectorEnv.ir_kernel`` builds per world (``batch_ir.BatchIR``'s interface);
    an optional ``min_batch`` attribute: below that many robots the scalar path is used."""

    def distances(self, poses: Sequence[tuple[float, float, float]], angles: Sequence[float]) -> list[list[float]]: ...


class LOSKernel(Protocol):
    """What ``CiberRatoVectorEnv.los_kernel`` builds per world (``batch_los.BatchLOS``'s interface)."""

    def blocked(self, points: Sequence[tuple[float, float]]) -> list[list[bool]]: ...


def _fast_kernels(
    ir_kernel: Callable[[World], IRKernel] | None, los_kernel: Callable[[World], LOSKernel] | None
) -> tuple[Callable[[World], IRKernel] | None, Callable[[World], LOSKernel] | None]:
    """The compiled kernels (``fast=True``) in place of the default numpy ones."""
    from ..physics.fast_beacon import fast_sight
    from ..physics.fast_ir import fast_ir

    return (fast_ir if ir_kernel is BatchIR else ir_kernel, fast_sight if los_kernel is BatchLOS else los_kernel)


K = TypeVar("K")
Kernels = tuple[IRKernel | None, LOSKernel | None]  # one lab's, built by the factories


def _checked_kernel(name: str, factory: K) -> K:
    if factory is not None and not callable(factory):
        raise ValueError(f"{name} must be None or a callable world -> kernel, got {factory!r}")
    return factory


def _check_count(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    return int(value)


def batch_infos(infos: Sequence[Info | None], n: int) -> Info:
    """The infos of ``n`` sub-envs (``None``: no info this call) as ``VectorEnv._add_info`` batches
    them env by env, but one array per key: the same keys in the same order, the same dtypes
    (the first env's value decides), the same ``_key`` masks and nested dicts. A key every env
    has gets a shared read-only all-True mask (one allocation a call instead of one per key)."""
    everyone = np.ones(n, dtype=np.bool_)
    everyone.flags.writeable = False
    return _batch(infos, n, everyone)


def _batch(infos: Sequence[Info | None], n: int, everyone: np.ndarray) -> Info:
    first = infos[0]
    if first is not None:
        keys = first.keys()
        if all(info is not None and info.keys() == keys for info in infos):
            return _batch_same_keys(infos, n, everyone)  # type: ignore[arg-type]
    columns: dict[str, tuple[list[int], list[Any]]] = {}  # in order of first appearance, as _add_info
    for i, info in enumerate(infos):
        if info is None:
            continue
        for key, value in info.items():
            column = columns.get(key)
            if column is None:
                columns[key] = ([i], [value])
            else:
                column[0].append(i)
                column[1].append(value)
    out: Info = {}
    for key, (index, values) in columns.items():
        if isinstance(values[0], dict):
            subs: list[Info | None] = [None] * n
            for i, value in zip(index, values):
                subs[i] = value
            out[key] = _batch(subs, n, everyone)
        else:
            out[key] = _info_array(values, index, n)
        if len(index) == n:
            out[f"_{key}"] = everyone
        else:
            mask = out[f"_{key}"] = np.zeros(n, dtype=np.bool_)
            mask[index] = True
    return out


def _batch_same_keys(infos: Sequence[Info], n: int, everyone: np.ndarray) -> Info:
    """The common step: every sub-env has the same keys, so every mask is all True."""
    out: Info = {}
    index = range(n)
    for key in infos[0]:
        values = [info[key] for info in infos]
        first = values[0]
        if isinstance(first, dict):
            keys = first.keys()
            if all(isinstance(v, dict) and v.keys() == keys for v in values):
                out[key] = _batch_same_keys(values, n, everyone)
            else:
                out[key] = _batch(values, n, everyone)
        else:
            out[key] = _info_array(values, index, n)
        out[f"_{key}"] = everyone
    return out


def _info_array(values: list[Any], index: Sequence[int], n: int) -> np.ndarray:
    """The array ``_add_info`` makes of one key's ``values`` at ``index``: zeros of the first
    value's type for numbers and arrays (the others cast to it), else an object array."""
    first = values[0]
    if type(first) in (int, float, bool) or isinstance(first, np.number):
        dtype: Any = type(first)
    elif isinstance(first, np.ndarray):
        dtype = first.dtype
    else:  # tuples and anything else: one object per env, never unpacked into the array
        objects = np.fromiter(values, dtype=object, count=len(values))  # fromiter: each value one element
        if len(index) == n:
            return objects
        array = np.empty(n, dtype=object)  # every element None
        array[list(index)] = objects
        return array
    if len(index) == n:
        return np.array(values, dtype=dtype)
    array = np.zeros((n, *np.shape(first)), dtype=dtype)
    array[list(index)] = np.array(values, dtype=dtype)
    return array


class C1ControlVectorEnv(CiberRatoVectorEnv):
    """N robots of :class:`~ciberrato_gym.envs.tasks.C1ControlEnv`."""

    env_class = tasks.C1ControlEnv


class C2MappingVectorEnv(CiberRatoVectorEnv):
    """N robots of :class:`~ciberrato_gym.envs.tasks.C2MappingEnv`."""

    env_class = tasks.C2MappingEnv


class C3PlanningVectorEnv(CiberRatoVectorEnv):
    """N robots of :class:`~ciberrato_gym.envs.tasks.C3PlanningEnv`."""

    env_class = tasks.C3PlanningEnv


class C4VectorEnv(CiberRatoVectorEnv):
    """N robots of :class:`~ciberrato_gym.envs.tasks.C4Env`."""

    env_class = tasks.C4Env
