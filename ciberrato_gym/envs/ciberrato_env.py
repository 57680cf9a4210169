"""``CiberRatoEnv``: one robot in a CiberRato lab, exposed as a Gymnasium environment."""

from __future__ import annotations

import copy
import math
import os
from collections import deque
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..constants import IR_DEFAULT_ANGLES_DEG, MAX_POWER
from ..formats import Grid, Lab, SimParams, check_grid_in_lab, parse_grid, parse_lab, parse_params
from ..physics import Action, SimState, Simulator
from ..physics.robot import Robot, RobotState
from ..physics.seeding import ChildSeeds
from ..physics.simulator import LoneSensing, Scorer, readings_are_measures
from ..protocol import ObsLayout, measures_to_obs
from ..protocol.observation import readings_to_obs
from ..resources import preset
from ..scoring.grading import Point, grade_episode
from . import validation as check

if TYPE_CHECKING:  # pygame and PIL load only when rendering
    from .rendering import Renderer, Window

PathOrLab = str | os.PathLike | Lab | None
PathOrGrid = str | os.PathLike | Grid | None
PathOrParams = str | os.PathLike | SimParams | None

LED_CHANNELS = ("end", "returning", "visiting")
IR_LOW, IR_HIGH = -10.0, 110.0  # 1/d + noise: saturation 100, small negatives possible (§5.2)
GPS_LOW, GPS_HIGH = -100.0, 1200.0  # positions plus an offset in [0, 1000)
TRAIL_LENGTH = 6000  # more than SimTime: the whole run stays visible
# Enum members read each step, as module names (a lookup through the Enum class: ~0.2 µs in 3.11).
_FINISHED, _SIM_FINISHED = RobotState.FINISHED, SimState.FINISHED
_degrees = math.degrees  # a global, not math's attribute: read at every step's info


def load_lab(lab: PathOrLab) -> Lab:
    """A Lab from a path or object; ``None`` is the shipped RMI 2024/25 C4 lab."""
    if isinstance(lab, Lab):
        return lab
    return parse_lab(lab if lab is not None else preset()[0])


def load_grid(grid: PathOrGrid) -> Grid:
    """A Grid from a path or object; ``None`` is the shipped RMI 2024/25 C4 grid."""
    if isinstance(grid, Grid):
        return grid
    return parse_grid(grid if grid is not None else preset()[1])


def load_params(params: PathOrParams) -> SimParams:
    if isinstance(params, SimParams):
        return params
    return parse_params(params if params is not None else preset()[2])


class CiberRatoEnv(gym.Env):
    """A faithful CiberRato simulation of one robot; one ``step`` is one 50 ms cycle.

    ## Action space
    ``Box(-1, 1, (2 + len(leds),), float32)``: left and right motor power, scaled by
    ``MAX_POWER`` = 0.15 (so 1.0 is the simulator's full power 0.15 units/cycle), then one
    channel per requested LED (``leds=("end",)`` etc.): a value > 0 switches it on. As in the
    simulator, motor inputs are clipped and filtered, so a command takes effect gradually.
    An action of another shape (``(3, 1)``), text, complex, NaN or infinite values raise
    ``ValueError``, also after the episode's end.

    ## Observation space
    A ``Dict`` with one key per sensor the parameters switch on (spec §5):
    ``ir`` (float32, one value per IR sensor, 1/distance rounded to 0.1), ``compass``
    (degrees, shape (1,)), ``beacons`` (degrees in the robot frame, one per beacon, 0 when
    not visible) with ``beacon_visible`` (MultiBinary), ``ground`` (Discrete: 0 = no target,
    k + 1 = target k), ``collision`` (Discrete(2), the bumper), ``gps`` (x, y including the
    per-run offset, only when GPS is on) and ``line`` (MultiBinary(7), only in labs with lines).

    ## Rewards
    The base env has no task: the reward is 0 and ``info["rewards"]`` is empty. The challenge
    tasks (``CiberRato-C1-v0`` …, :mod:`ciberrato_gym.envs.tasks`) define named reward terms
    from the official scoring; ``info["rewards"]`` carries this cycle's terms and
    ``env.unwrapped.config["reward_weights"]`` the weights the reward sums them with.

    ## Starting state
    The grid's slot 1 pose; motors at rest; the observation is the Measures of cycle 0.

    ## Episode end
    ``terminated`` when the robot has finished (sent Finish, EndLed; in the competitive mode 0
    also by ReturningLed, §8.6), ``truncated`` at ``SimTime``. The simulator moves a finished
    robot no more, so a ``step()`` after the end repeats the last observation, ``terminated``,
    ``truncated`` and ``info`` with reward 0 (and ``submit()`` still grades: see the tasks). As
    Gymnasium's own envs do, the first such step of an episode logs a warning (``gym.logger``);
    the action is still checked. Call ``reset()`` for a new episode.

    ## Arguments
    ``lab``, ``grid``, ``params``: paths or parsed objects (default: the shipped RMI 2024/25
    C4 files). ``ir_angles``: IR mounting angles in degrees. ``noise``: overrides such as
    ``{"motors_noise": 0}``; ``noise_free=True`` zeroes every noise term. ``gps``: force the
    GPS on or off. ``gps_offset``: fix the GPS offset (default: drawn per episode, as the
    simulator does per run). ``leds``: extra LED action channels. ``render_mode``:
    ``"rgb_array"`` (headless) or ``"human"`` (pygame). ``fast=True``: the IR distances and
    beacon sight by the compiled kernels of the ``fast`` extra (numba; the same bits, a step
    about twice as fast; the first env of a process compiles or loads them, a few seconds;
    ``ImportError`` without the extra). ``info`` carries the true pose, the
    time and the collision count; ``env.unwrapped.config`` gives all settings back, as keyword
    arguments: ``gym.make(id, **env.unwrapped.config)`` makes the same env.

    ## Task hooks
    A task subclass overrides these; ``reset`` and ``step`` call them, never a constructor:
    ``_make_scorer()`` (the live scorer of §8, built at the first ``reset``),
    ``_reset_task()`` (per-episode task state, after the robot is placed), ``_terminated()``,
    ``_reward_terms(official)`` (named terms; ``official`` is the grade at the episode's end,
    else ``None``), ``_task_info()`` (extra ``info`` keys) and ``official_scores()`` (the
    official grade, ``info["official"]`` at the end).

    ## Copying
    ``pickle`` and ``copy.deepcopy`` work at any time; a copy steps on exactly like the
    original (random state included). The renderer is not copied; it is rebuilt on demand.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 20}

    def __init__(
        self,
        lab: PathOrLab = None,
        grid: PathOrGrid = None,
        params: PathOrParams = None,
        ir_angles: Sequence[float] = IR_DEFAULT_ANGLES_DEG,
        noise: Mapping[str, float] | None = None,
        noise_free: bool = False,
        gps: bool | None = None,
        gps_offset: tuple[float, float] | None = None,
        leds: Sequence[str] = (),
        render_mode: str | None = None,
        fast: bool = False,
    ) -> None:
        lab = check.check_file_argument("lab", lab, Lab)
        grid = check.check_file_argument("grid", grid, Grid)
        params = check.check_file_argument("params", params, SimParams)
        ir_angles = check.check_ir_angles(ir_angles)
        noise = check.check_noise(noise)
        noise_free = bool(check.check_flag("noise_free", noise_free))
        gps = check.check_flag("gps", gps, optional=True)
        gps_offset = check.check_gps_offset(gps_offset)
        fast = bool(check.check_flag("fast", fast))
        self.lab, self.grid = load_lab(lab), load_grid(grid)
        check_grid_in_lab(self.grid, self.lab)
        p = load_params(params)
        if noise_free:
            p = p.without_noise()
        if noise:
            p = p.replace(**dict(noise))
        if gps is not None:
            p = p.replace(gps=bool(gps))
        self.params = p
        unknown = [name for name in leds if name not in LED_CHANNELS]
        if unknown:
            raise ValueError(f"unknown LED channel(s) {unknown}; choose from {LED_CHANNELS}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.ir_angles = tuple(float(a) for a in ir_angles)
        self.leds = tuple(leds)
        self._led_index = _led_index(self.leds)
        self.render_mode = render_mode
        self.metadata = dict(self.metadata, render_fps=1000.0 / p.cycle_time)
        # What gym.make accepts: gym.make(id, **env.unwrapped.config) builds the same env (the
        # parsed lab, grid and params; noise, noise_free and gps are folded into the params).
        self.config: dict[str, Any] = {
            "lab": self.lab, "grid": self.grid, "params": p, "ir_angles": self.ir_angles, "leds": self.leds,
            "gps_offset": gps_offset, "render_mode": render_mode, "fast": fast,
        }  # fmt: skip
        # The line observation exists only in labs with painted lines; elsewhere it would be
        # pure noise, so the env does not pay for computing it.
        has_lines = any(w.is_line for w in self.lab.walls)
        self.sim = Simulator(
            self.lab, self.grid, p, gps_offset=gps_offset, line_sensor=has_lines, lone=_fast_lone() if fast else None
        )
        self.start_xy = (self.grid.positions[0].x, self.grid.positions[0].y)
        self.reward_weights: dict[str, float] = {}
        self._child_seeds = ChildSeeds()  # the simulator's seeds, their state words computed ahead
        self._scorer_built = False
        self._n_actions = 2 + len(self.leds)
        self.action_space = spaces.Box(-1.0, 1.0, (self._n_actions,), np.float32)
        self.observation_space = self._observation_space()
        self._has_beacons = "beacons" in self.observation_space.spaces
        self._renderer: Renderer | None = None
        self._window: Window | None = None
        self.trail: deque[tuple[float, float]] = deque(maxlen=TRAIL_LENGTH)
        self.ghost: tuple[float, float, float] | None = None
        self._robot: Robot | None = None
        self._over: tuple[dict[str, Any], bool, bool, dict[str, Any]] | None = None  # the end, once reached
        self._warned_over = False

    @property
    def robot(self) -> Robot:
        """The agent's robot in the simulator (there from the first ``reset`` on)."""
        if self._robot is None:
            raise RuntimeError("call reset() before using the env")
        return self._robot

    def __getstate__(self) -> dict[str, Any]:
        # The renderer holds a pygame window / drawing surfaces: rebuilt on demand, not copied.
        return {**self.__dict__, "_renderer": None, "_window": None}

    def _observation_space(self) -> spaces.Dict:
        p, n_b = self.params, len(self.lab.beacons)
        obs: dict[str, spaces.Space] = {
            "ir": spaces.Box(IR_LOW, IR_HIGH, (len(self.ir_angles),), np.float32),
            "ground": spaces.Discrete(len(self.lab.targets) + 1),
            "collision": spaces.Discrete(2),
        }
        if p.compass_sensor:
            obs["compass"] = spaces.Box(-180.0, 180.0, (1,), np.float32)
        if p.beacon_sensor and n_b:
            obs["beacons"] = spaces.Box(-180.0, 180.0, (n_b,), np.float32)
            obs["beacon_visible"] = spaces.MultiBinary(n_b)
        if p.gps:
            obs["gps"] = spaces.Box(GPS_LOW, GPS_HIGH, (2,), np.float32)
        if self.sim.line_sensor:
            obs["line"] = spaces.MultiBinary(7)
        return spaces.Dict(obs)

    # --- gymnasium API -------------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        if seed is not None:  # Env.reset does nothing else (a call less without a seed)
            super().reset(seed=seed)
        if not self._scorer_built:  # the task's scorer hook runs here, once its task is fully built
            self.sim.scorer = self._make_scorer()
            self._scorer_built = True
        sim = self.sim
        # The simulator's own Generator is seeded from the env's (integers(2**63)), so one seed
        # fixes everything.
        sim.reset(self._child_seeds.draw(self.np_random))
        # The registration's Measures reach no one here (the observation is the first cycle's).
        robot = self._robot = sim.add_robot("agent", 1, self.ir_angles, observed=False)
        # The registration cycle, as serve's: one STOPPED step (sensors only), then Start (§2.2,
        # §2.3), so the same seed draws the same noise here and there (tests/core/test_serve_equals_env.py).
        sim.step()
        sim.start()
        self.trail.clear()
        self.trail.append((robot.x, robot.y))
        self.ghost = None
        self._over = None
        self._warned_over = False
        self._reset_task()
        # What the registration Reply tells a real agent: the number of beacons (= targets).
        return self._obs(), {**self._info(), "n_beacons": len(self.lab.beacons)}

    def step(self, action: Any) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        if self._robot is None:
            raise RuntimeError("call reset() before step()")
        repeated = self._step_begin(check.check_action(action, self._n_actions))  # checked after the end too
        if repeated is not None:
            return repeated
        self.sim.step()
        obs, reward, terminated, truncated, info = self._step_end()
        assert obs is not None  # built unless asked not to
        return obs, reward, terminated, truncated, info

    def _step_begin(self, a: list[float]) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]] | None:
        """A step up to the simulator's cycle, given the checked action ``a``: queued; after the
        end, the repeated outcome instead (the vector env runs the cycles of N envs in between)."""
        if self._over is not None:  # after the end: the same outcome again, nothing earned
            if not self._warned_over:  # as Gymnasium's own envs (CartPole) do, once per episode
                self._warned_over = True
                gym.logger.warn(
                    "step() called after the episode ended (terminated or truncated): the outcome is repeated "
                    "with reward 0; call reset() to start a new episode"
                )
            obs, terminated, truncated, info = copy.deepcopy(self._over)  # new objects, as gymnasium asks
            return obs, 0.0, terminated, truncated, {**info, "rewards": {}}
        end, returning, visiting = self._led_index
        # Positional, every field at once: a third of keywords' cost, a fourth of setattr's.
        act = Action(
            a[0] * MAX_POWER,
            a[1] * MAX_POWER,
            a[end] > 0 if end else None,
            a[returning] > 0 if returning else None,
            a[visiting] > 0 if visiting else None,
        )
        self.sim.queue_action(1, act)
        return None

    def _step_end(self, obs: bool = True) -> tuple[dict[str, Any] | None, float, bool, bool, dict[str, Any]]:
        """A step after the simulator's cycle: outcome, info, reward and observation. ``obs=False``:
        no observation (``None``) unless the episode ended (it is kept for the repeated outcome):
        the vector env builds the batch's from the Measures at once."""
        robot = self._robot  # not the property: step() has checked it (~0.1 µs a read)
        assert robot is not None
        self.trail.append((robot.x, robot.y))
        terminated = self._terminated()
        truncated = not terminated and self.sim.state is _SIM_FINISHED
        ended = terminated or truncated
        info = self._info()
        official = self.official_scores() if ended else None
        terms = self._reward_terms(official)
        # A loop, not sum() over a comprehension (a function frame, ~1 µs cold): the same
        # additions in the same order from 0.0, so the same float.
        weights, reward = self.reward_weights, 0.0
        for name, value in terms.items():
            reward += weights[name] * value
        reward = float(reward)  # a task's numpy term would make it numpy
        info["rewards"] = terms
        if official is not None:
            info["official"] = official
        if self.render_mode == "human":
            self.render()
        if not ended:
            return self._obs() if obs else None, reward, terminated, truncated, info
        observation = self._obs()
        self._over = (observation, terminated, truncated, info)
        return observation, reward, terminated, truncated, info

    # --- task hooks (overridden by the challenge tasks) ----------------------------------------

    def _make_scorer(self) -> Scorer | None:
        """The live scorer plugged into the simulator (§8); the base env has none."""
        return None

    def _reset_task(self) -> None:
        """Per-episode task state, once the robot stands at its start."""

    def _terminated(self) -> bool:
        """The episode's natural end: the robot sent Finish (EndLed) and finished (§2.4)."""
        robot = self._robot  # not the property: asked for in step(), which has checked it
        assert robot is not None
        return robot.state is _FINISHED

    def _reward_terms(self, official: dict[str, Any] | None) -> dict[str, float]:
        """This cycle's named reward terms (weighted by ``reward_weights``); none in the base env."""
        return {}

    def _task_info(self) -> dict[str, Any]:
        """Task-specific ``info`` keys (e.g. the live score)."""
        return {}

    def official_scores(self) -> dict[str, Any]:
        """The grade every challenge shares (finished, finished at the start, collisions, cycles)."""
        return grade_episode(*self._grade_facts())

    def _grade_facts(self) -> tuple[bool, Point, Point, int, int]:
        """``grade_episode``'s first arguments, in its order: finished, position, start, collisions, cycles."""
        robot = self.robot
        return robot.state is _FINISHED, (robot.x, robot.y), self.start_xy, robot.collisions, self.sim.time

    def _obs(self) -> dict[str, Any]:
        """What the server would send this robot now, as the observation space lays it out:
        the Measures of this cycle through the one builder the UDP clients use too. When the
        Measures are the readings verbatim (no sensor requestable), that builder reads them off
        the robot instead: the same observation without building the Measures (~2 µs a step)."""
        layout = self.__dict__.get("_obs_layout")
        if layout is None:  # built once: the space and the parameters do not change during the env's life
            space = self.observation_space
            assert isinstance(space, spaces.Dict)
            self._obs_verbatim = readings_are_measures(self.sim.params)
            layout = self._obs_layout = ObsLayout.from_spaces(space.spaces)
        robot = self._robot
        assert robot is not None  # reset() and step() have placed it
        if self._obs_verbatim:
            return readings_to_obs(robot, layout)
        return measures_to_obs(self.sim.measures(robot.id), layout)

    def _info(self) -> dict[str, Any]:
        r, sim = self._robot, self.sim  # not the property: reset() and step() have placed the robot
        assert r is not None
        return {
            "time": sim.time,
            "pose": (r.x, r.y, _degrees(r.theta)),
            "collisions": r.collisions,
            "collision": r.collided,
            "gps_offset": sim.gps_offset,
            **self._task_info(),
        }

    # --- rendering -----------------------------------------------------------------------------

    def set_ghost(self, x: float, y: float, theta_deg: float) -> None:
        """An agent's estimated pose, drawn as a hollow robot in the next frame."""
        self.ghost = (x, y, math.radians(theta_deg))

    def render(self) -> Any:
        if self.render_mode is None:
            gym.logger.warn('render() called without a render_mode; use render_mode="rgb_array"')
            return None
        from .rendering import Renderer, Window  # noqa: F811 - the runtime import of the TYPE_CHECKING names

        if self._renderer is None:
            self._renderer = Renderer(self.sim)
        frame = self._renderer.render(self.trail, self.ghost)
        if self.render_mode == "human":
            if self._window is None:
                self._window = Window(self._renderer.size, self.metadata["render_fps"])
            self._window.show(frame)
            return None
        return frame

    def close(self) -> None:
        if self._window is not None:
            self._window.close()
            self._window = None


def _led_index(leds: Sequence[str]) -> tuple[int, int, int]:
    """Per channel of ``LED_CHANNELS`` (the order of Action's LED fields), the action index that
    sets it, 0 for none (index 0 is the left motor); a channel named twice: its last index."""
    index = {name: 2 + k for k, name in enumerate(leds)}
    end, returning, visiting = (index.get(name, 0) for name in LED_CHANNELS)
    return end, returning, visiting


def _fast_lone() -> LoneSensing:
    """The compiled kernels as the simulator's lone-robot sensing (``fast=True``)."""
    from ..physics.fast_beacon import FastLone  # numba loads only when asked for

    return FastLone()
