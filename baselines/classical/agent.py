"""``ClassicalAgent``: observation dict in, 3-dim action out — explores a C4 maze, returns home, finishes.

Each cycle the :class:`~baselines.classical.estimator.Estimator` folds the observation in (heading
filter and odometry predicted with the command sent last cycle, compass and IR recalibration
corrections, the voted map, targets); then the navigator here follows a route of cells, its
phase changing only as :data:`PHASE_TABLE` says. Moves are straight runs along cell-centre lines (P on the
distance, small adjustments on the cross-track error, heading hold); turns through known cells
are radius-1 arcs; other direction changes happen at a cell centre by rotating in place (PD),
except that reversing needs no rotation at all because the IR sensors sit symmetrically at 0°,
±90° and 180° (the agent registers those angles).
The agent never uses the true pose; only what the real simulator sends.
"""

from __future__ import annotations

import math
from collections import deque
from enum import Enum
from pathlib import Path

import numpy as np

from ciberrato_gym.scoring.cells import relative_centre

from .beacons import BeaconLocator
from .config import AgentConfig
from .control import MAX_POWER, Gains, RotationController, StraightController
from .estimator import Estimator
from .exploration import next_route, shortest_route, worth_visiting
from .heading import HeadingFilter, wrap
from .mapping import DIRS, OPEN, WALL, Cell, MazeMap
from .odometry import Odometry
from .planning import path_text, tour_path

IR_ANGLES_DEG = (0.0, 90.0, -90.0, 180.0)
START: Cell = (0, 0)
ARC_APPROACH = math.sqrt(2) - 1  # a quarter circle's closest approach to the turn cell's centre, per unit radius
MIN_EVIDENCE_CYCLES = 10  # no "nothing left to explore" before this many cycles of readings
LOOK_CYCLES = 10  # settled at a cell's centre, read its unknown side this long before giving it up


class Phase(str, Enum):
    EXPLORE = "explore"
    RETURN = "return"
    DONE = "done"


class Event(str, Enum):
    NOTHING_WORTH_THE_TIME = "no route to a useful cell fits in the time left with the way home"
    HOME = "settled at the start's centre"
    OUT_OF_TIME = "the last cycle of SimTime"


# The navigator's phases: (phase, event) -> next phase. Nothing else changes the phase.
PHASE_TABLE: dict[tuple[Phase, Event], Phase] = {
    (Phase.EXPLORE, Event.NOTHING_WORTH_THE_TIME): Phase.RETURN,
    (Phase.EXPLORE, Event.OUT_OF_TIME): Phase.DONE,
    (Phase.RETURN, Event.HOME): Phase.DONE,
    (Phase.RETURN, Event.OUT_OF_TIME): Phase.DONE,
}


class Motion(str, Enum):
    DRIVE = "drive"
    SETTLE = "settle"
    ROTATE = "rotate"
    ARC = "arc"


def direction(a: Cell, b: Cell) -> int:
    return DIRS.index((b[0] - a[0], b[1] - a[1]))


def centre(cell: Cell) -> tuple[float, float]:
    return relative_centre(cell)


def turns(cells: list[Cell]) -> int:
    return sum(1 for a, b, c in zip(cells, cells[1:], cells[2:]) if direction(a, b) != direction(b, c))


class ClassicalAgent:
    """The classical C4 agent; ``act(obs)`` returns [left, right, finish] in the env's action scale."""

    ir_angles: tuple[float, ...] = IR_ANGLES_DEG

    def __init__(
        self,
        gains: Gains = Gains(),  # noqa: B008 - frozen dataclass, safe as a default
        sim_time: int = 5000,
        n_targets: int | None = None,
        maze_size: tuple[int, int] = (14, 7),
        config: AgentConfig = AgentConfig(),  # noqa: B008 - frozen dataclass
    ) -> None:
        self.gains, self.sim_time, self.maze_size, self.config = gains, sim_time, maze_size, config
        self._n_targets_default = n_targets
        self.reset()

    # --- public API ----------------------------------------------------------------------------

    def reset(self, seed: int | None = None, n_targets: int | None = None) -> None:
        """Forget everything; ``n_targets`` is NBeacons from the registration Reply if known."""
        del seed  # the agent is deterministic
        known = n_targets if n_targets is not None else self._n_targets_default
        self.estimator = Estimator(self.ir_angles, self.maze_size, known, self.config)
        self.time = -1
        self.rotation = RotationController(self.gains)
        self.straight = StraightController(self.gains)
        self.phase = Phase.EXPLORE
        self.motion = Motion.SETTLE
        self.cell: Cell = START
        self.route: deque[Cell] = deque()
        self.run_dir, self.reverse = 0, False
        self._last = (0.0, 0.0)
        self._plan: list[Cell] | None = None
        self._plan_version = -1
        self._revisited = False
        self._look: tuple[Cell, int] | None = None  # (cell, time) reading at its centre began
        self._checked_version = -1  # map version the route was last checked against
        self._arc_centre, self._arc_sign, self._arc_radius_now = (0.0, 0.0), 1.0, self.config.arc_radius

    # The estimator's parts, as the navigator and the notebooks read them.
    @property
    def heading(self) -> HeadingFilter:
        return self.estimator.heading

    @property
    def odometry(self) -> Odometry:
        return self.estimator.odometry

    @property
    def _map(self) -> MazeMap:
        return self.estimator.map

    @property
    def locator(self) -> BeaconLocator | None:
        return self.estimator.locator

    @property
    def n_targets(self) -> int | None:
        return self.estimator.n_targets

    def targets(self) -> dict[int, Cell]:
        """Target cells: found by the ground sensor, else located by beacon bearings."""
        return self.estimator.targets()

    @property
    def pose_estimate(self) -> tuple[float, float, float]:
        """(x, y, degrees) relative to the start, the agent's own estimate."""
        return self.odometry.x, self.odometry.y, math.degrees(self.heading.theta)

    @property
    def heading_estimate(self) -> float:
        return math.degrees(self.heading.theta)

    @property
    def map(self) -> MazeMap:
        return self._map

    @property
    def plan(self) -> list[Cell]:
        """The best closed tour over the map explored so far (cells relative to the start)."""
        if self._plan is None or self._plan_version != self._map.version:
            self._plan, self._plan_version = tour_path(self._map, targets=self.targets()), self._map.version
        return self._plan

    def map_text(self) -> str:
        return self._map.to_text(self.targets())

    def path_text(self) -> str:
        return path_text(self.plan)

    def write_files(self, base: str | Path) -> None:
        """Write ``<base>.map`` and ``<base>.path``."""
        base = str(base)
        Path(base + ".map").write_text(self.map_text(), encoding="utf-8")
        Path(base + ".path").write_text(self.path_text(), encoding="utf-8")

    def act(self, obs: dict[str, np.ndarray], time: int | None = None) -> np.ndarray:
        """The action for the Measures ``obs``; ``time`` is their Time when known (UDP client).

        In the env every observation is the next cycle. Against the real-time simulator a
        Measures can be missed; the motor inputs persist there (spec §2.2), so the skipped cycles
        are predicted with the last command.
        """
        cycles = 1 if time is None or self.time < 0 else max(1, time - self.time)
        self.time = 0 if self.time < 0 else self.time + cycles
        self.estimator.update(obs, self.time == 0, self._last, cycles)
        left, right, finish = self._navigate()
        self._last = (left, right)
        return np.array([left / MAX_POWER, right / MAX_POWER, 1.0 if finish else -1.0], dtype=np.float32)

    # --- decisions -------------------------------------------------------------------------------

    def _need_visits(self) -> bool:
        return self.estimator.need_visits()

    def _unconfirmed(self) -> frozenset[Cell]:
        return self.estimator.unconfirmed()

    def _change_phase(self, event: Event) -> None:
        self.phase = PHASE_TABLE[self.phase, event]

    def _return_cost(self) -> int:
        home = shortest_route(self._map, self.cell, START) or []
        cells, cfg = [self.cell, *home], self.config
        return cfg.cycles_per_cell * len(home) + cfg.cycles_per_turn * turns(cells) + cfg.return_margin

    def _route_valid(self) -> bool:
        prev = self.cell
        for c in self.route:
            if self._map.side(prev, direction(prev, c)) != OPEN:
                return False
            prev = c
        return True

    def _explore_route(self, need_visits: bool, extra: frozenset[Cell]) -> list[Cell] | None:
        cfg = self.config
        return next_route(
            self._map, self.cell, self.run_dir, need_visits, extra,
            cfg.turn_cost, cfg.home_weight, START, cfg.endgame_cells,
        )  # fmt: skip

    def _replan(self) -> None:
        if self.phase is Phase.EXPLORE:
            route = self._explore_route(self._need_visits(), self._unconfirmed())
            if route is None and self._need_visits() and not self._revisited:
                # Every cell was visited but a target is missing: odometry drift (open areas have
                # no walls to recalibrate on) kept a visit off its centre. Visit everything again.
                self._revisited = True
                self._map.forget_visits()
                route = self._explore_route(True, frozenset())
            if route is None and self._still_reading():
                # Exploration looks for other cells, so the last unknown side can be one of the
                # robot's own cell, passed too fast or at an angle to be read: stop and read it.
                self.route = deque()
                return
            if route is None and self.time < MIN_EVIDENCE_CYCLES:
                # The map rests on a handful of readings: one noisy IR value at Time 0 can close
                # the start cell's only open side. Hold still and keep reading instead of giving up.
                self.route = deque()
                return
            if route is not None:
                cfg = self.config
                leg = cfg.cycles_per_cell * len(route) + cfg.cycles_per_turn * turns([self.cell, *route])
                if self.time + leg + self._return_cost() < self.sim_time:
                    self.route = deque(route)
                    return
            self._change_phase(Event.NOTHING_WORTH_THE_TIME)
        if self.phase is Phase.RETURN:
            self.route = deque(shortest_route(self._map, self.cell, START) or [])

    def _still_reading(self) -> bool:
        """Whether to hold at the centre of the robot's cell while a side of it is unknown: until
        settled there, then ``LOOK_CYCLES`` (a side that stays ambiguous is given up)."""
        if self._map.complete(self.cell):
            return False
        if not self._settled():
            return True
        if self._look is None or self._look[0] != self.cell:
            self._look = (self.cell, self.time)
        return self.time - self._look[1] < LOOK_CYCLES

    def _goal_still_useful(self) -> bool:
        if self.phase is not Phase.EXPLORE or not self.route:
            return True
        return worth_visiting(self._map, self.route[-1], self._need_visits(), self._unconfirmed())

    # --- motion ----------------------------------------------------------------------------------

    def _steering_heading(self) -> float:
        """The heading the controllers steer: the estimate, led by ``heading_lead`` times the rotation
        the motors will still make if both wheels get the same command from now on (their filter
        halves the difference every cycle, so that tail equals the last cycle's rotation)."""
        return self.heading.theta + self.config.heading_lead * self.odometry.motors.rotation

    def _axis_errors(self, d: int) -> tuple[float, float]:
        """Heading errors (degrees) to face along direction d forwards and backwards."""
        base = d * math.pi / 2
        theta = self._steering_heading()
        return math.degrees(wrap(theta - base)), math.degrees(wrap(theta - base - math.pi))

    def _run_distance(self, target: Cell) -> float:
        """The distance to target's centre along the run."""
        ax, ay = DIRS[self.run_dir]
        tx, ty = centre(target)
        odo = self.odometry
        return (tx - odo.x) * ax + (ty - odo.y) * ay

    def _run_geometry(self, target: Cell) -> tuple[float, float, float]:
        """(distance to target's centre along the run, cross-track in heading frame, heading error)."""
        ax, ay = DIRS[self.run_dir]
        cx, cy = centre(self.cell)
        x, y = self.odometry.x, self.odometry.y
        distance = self._run_distance(target)
        cross = (x - cx) * -ay + (y - cy) * ax
        fwd, back = self._axis_errors(self.run_dir)
        if self.reverse:
            return distance, -cross, back
        return distance, cross, fwd

    def _run_speed(self) -> float:
        """Speed along the run's direction (units/cycle) = the distance the motors will still cover
        if both wheels are sent 0 from now on (the filter halves their output every cycle)."""
        ax, ay = DIRS[self.run_dir]
        theta = self.heading.theta
        return self.odometry.motors.linear * (math.cos(theta) * ax + math.sin(theta) * ay)

    def _stop_cell(self) -> Cell:
        """The last cell of the straight run along ``run_dir`` at the head of the route."""
        stop = prev = self.cell
        for c in self.route:
            if direction(prev, c) != self.run_dir:
                break
            stop = prev = c
        return stop

    def _advance(self) -> None:
        """Pop route cells that are reached; replan when the route runs out or goes stale."""
        while self.route and self.motion is Motion.DRIVE and direction(self.cell, self.route[0]) == self.run_dir:
            nxt = self.route[0]
            distance = self._run_distance(nxt)
            # Wait for the next cell's sides before deciding, unless it is already well known.
            known = self._map.complete(nxt) or distance < 0.05
            if distance > self.config.arrive or not known:
                break
            self.cell = self.route.popleft()
        stale = self._checked_version != self._map.version
        if not self.route or (stale and (not self._route_valid() or not self._goal_still_useful())):
            self._replan()
        self._checked_version = self._map.version

    def _navigate(self) -> tuple[float, float, bool]:
        if self.phase is Phase.DONE:
            return 0.0, 0.0, True
        if self.time >= self.sim_time - 1:  # out of time: finish wherever we are
            self._change_phase(Event.OUT_OF_TIME)
            return 0.0, 0.0, True
        if self.motion is Motion.ARC:
            return self._arc_step()
        self._advance()
        if not self.route:
            return self._hold_centre()
        d = direction(self.cell, self.route[0])
        if self.motion is Motion.DRIVE and d != self.run_dir:
            if self._may_reverse_now(d):
                # Back the way we came: the run's axis stays, so no rotation and no stop at the centre.
                self.run_dir, self.reverse = d, not self.reverse
            else:
                self.motion = Motion.SETTLE
            self.straight.reset()
        if self.motion is Motion.SETTLE:
            if not self._settled():
                return self._drive_to(self.cell)
            self._start_turn(d)
        cfg = self.config
        if self.motion is Motion.ROTATE:
            fwd, back = self._axis_errors(self.run_dir)
            err = back if self.reverse else fwd
            if abs(err) > cfg.rotated_error_deg or abs(self.odometry.motors.rotation) > cfg.rotated_speed:
                return (*self.rotation(-err, self._rolling_power(err)), False)
            self.motion = Motion.DRIVE
            self.straight.reset()
        stop = self._stop_cell()
        radius = self._arc_radius(stop)
        if radius is not None:
            return self._start_arc(radius)
        return self._drive_to(stop, cfg.optimism if self._may_continue(stop) else 0.0)

    def _rolling_power(self, err_deg: float) -> float:
        """Forward power while finishing a turn: nothing beyond ``roll_deg``, the run's P power at 0°."""
        roll_cos = self.config.roll_cos
        weight = (math.cos(math.radians(err_deg)) - roll_cos) / (1.0 - roll_cos)
        if weight <= 0.0:
            return 0.0
        distance = self._run_distance(self._stop_cell())
        power = max(-MAX_POWER, min(MAX_POWER, self.gains.kp * distance)) * weight
        return -power if self.reverse else power

    def _arc_radius(self, stop: Cell) -> float | None:
        """The radius of the arc to start now, or None: at the entry of a known, visited turn cell
        (or ``long_arc_radius`` before its centre when the route runs straight on after it), driving
        steadily on the axis."""
        cfg = self.config
        if (self.reverse and not cfg.reverse_arcs) or len(self.route) < 2 or stop != self.route[0]:
            return None
        out = direction(stop, self.route[1])
        if (out - self.run_dir) % 2 == 0:  # straight on or reversing
            return None
        # Mid-arc no sensor faces an axis, so the near-wall rule cannot stop a turn into a side voted
        # open by mistake (the border, read 0.15 off by drift, looks like weak openings): only a
        # clearly open side is turned onto without stopping at the turn cell to face it first.
        if not self._map.complete(stop) or not self._map.clearly_open(stop, out):
            return None
        distance, cross, heading_err = self._run_geometry(stop)
        if abs(cross) >= 0.15 or abs(heading_err) >= 6.0:
            return None
        # A long arc ends in the cell after the turn cell, so the route must not turn there.
        straight_after = len(self.route) == 2 or direction(self.route[1], self.route[2]) == out
        if cfg.long_arc_radius > cfg.arc_radius and straight_after and abs(distance - cfg.long_arc_radius) < 0.1:
            radius = cfg.long_arc_radius
        elif abs(distance - cfg.arc_radius) < 0.1:
            radius = cfg.arc_radius
        else:
            return None
        # While targets are missing the turn cell must be visited (ground sensor): an arc visits it
        # only if it passes within visit_radius of the centre (a quarter circle: R·(√2 − 1)).
        if stop not in self._map.visited and self._need_visits() and radius * ARC_APPROACH > cfg.visit_radius:
            return None
        return radius

    def _start_arc(self, radius: float) -> tuple[float, float, bool]:
        """Arc from here (``radius`` before the route head's centre, on the run's axis) onto the
        direction of the route cell after it."""
        turn_cell = self.route.popleft()
        a, b = DIRS[self.run_dir], DIRS[direction(turn_cell, self.route[0])]
        cx, cy = centre(turn_cell)
        self._arc_radius_now = radius
        self._arc_centre = (cx + radius * (b[0] - a[0]), cy + radius * (b[1] - a[1]))
        self._arc_sign = 1.0 if a[0] * b[1] - a[1] * b[0] > 0 else -1.0  # +1: a left turn
        self.cell, self.run_dir = turn_cell, direction(turn_cell, self.route[0])
        self.motion = Motion.ARC
        self.straight.reset()
        return self._arc_step()

    def _arc_step(self) -> tuple[float, float, bool]:
        """Follow the arc: feed-forward turn plus the small adjustments (radial error) and heading hold.

        Backwards (``reverse_arcs``) the robot faces opposite to the path: the heading error is taken
        against the tangent turned by 180° and the cross-track error in the robot's frame, as on
        backward straight runs; the turn's direction is the path's either way.
        """
        fwd, back = self._axis_errors(self.run_dir)
        cfg = self.config
        if abs(back if self.reverse else fwd) < cfg.arc_exit_deg:
            self.motion = Motion.DRIVE
            self.straight.reset()
            return self._drive_to(self._stop_cell())
        px, py = self._arc_centre
        rx, ry = self.odometry.x - px, self.odometry.y - py
        sign = self._arc_sign
        tangent = math.atan2(ry, rx) + sign * math.pi / 2
        radius = self._arc_radius_now
        cross = sign * (radius - math.hypot(rx, ry))  # left of the path: inside a left arc
        if self.reverse:
            tangent, cross = tangent + math.pi, -cross
        heading_err = math.degrees(wrap(self._steering_heading() - tangent))
        # The outer wheel runs at v·(1 + 1/(2R)) (diameter 1): a long arc keeps the short arc's outer power.
        power = cfg.arc_power * (1 + 0.5 / cfg.arc_radius) / (1 + 0.5 / radius)
        turn = sign * power / radius / 2  # rot = right − left = v / R
        limit = power / MAX_POWER
        left, right = self.straight(1.0, cross, heading_err, self.reverse, limit=limit, turn_offset=turn)
        return left, right, False

    def _start_turn(self, d: int) -> None:
        """Choose to face d forwards or backwards, whichever needs the smaller rotation."""
        fwd, back = self._axis_errors(d)
        self.run_dir, self.reverse = d, abs(back) + self.config.reverse_margin_deg < abs(fwd)  # ties go forwards
        self.motion = Motion.ROTATE
        self.rotation.reset()

    def _may_reverse_now(self, d: int) -> bool:
        """With ``quick_reverse``, a route that turns back reverses at once, without settling at the
        cell centre first, unless the cell still has to be visited (ground sensor)."""
        if not self.config.quick_reverse or (d - self.run_dir) % 4 != 2:
            return False
        return self.cell in self._map.visited or not self._need_visits()

    def _settled(self) -> bool:
        distance = self._run_distance(self.cell)
        cfg = self.config
        return abs(distance) < cfg.settled_distance and abs(self.odometry.motors.linear) < cfg.settled_speed

    def _may_continue(self, stop: Cell) -> bool:
        """Exploring towards a new cell whose far side is not known to be a wall: the route will
        likely go on, so do not slow down for it yet (the rolling turn absorbs the speed if not)."""
        return (
            self.phase is Phase.EXPLORE
            and bool(self.route)
            and stop == self.route[-1]
            and not self._map.complete(stop)
            and self._map.side(stop, self.run_dir) != WALL
        )

    def _drive_to(self, target: Cell, extra: float = 0.0) -> tuple[float, float, bool]:
        distance, cross, heading_err = self._run_geometry(target)
        distance += extra - self.config.distance_lead * self._run_speed()
        left, right = self.straight(distance, cross, heading_err, self.reverse, limit=self.config.cruise_power)
        return left, right, False

    def _hold_centre(self) -> tuple[float, float, bool]:
        """No route: stop at the current cell's centre; at home after exploring, finish."""
        if self.motion is Motion.DRIVE:
            self.motion = Motion.SETTLE
        if not self._settled():
            return self._drive_to(self.cell)
        if self.phase is Phase.RETURN and self.cell == START:
            self._change_phase(Event.HOME)
            return 0.0, 0.0, True
        return 0.0, 0.0, False
