"""One robot: pose, motors, LEDs, collision state and its sensors' reported values.

The robot owns its per-cycle computations (candidate pose, sensor update) but not the order
of a cycle, which belongs to :class:`~ciberrato_gym.physics.simulator.Simulator`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import Enum

from ..constants import IR_DEFAULT_ANGLES_DEG, NUM_IR_SENSORS, SCORE_BITS, WHEEL_BASE
from ..formats.params import SimParams
from . import sensors as S
from .motor import Motor
from .world import World


class RobotState(str, Enum):
    """The robot states as the XML spells them (§2.4)."""

    STOPPED = "Stopped"
    RUNNING = "Running"
    WAITING = "Waiting"
    RETURNING = "Returning"
    FINISHED = "Finished"
    REMOVED = "Removed"


# The states whose poses commit (§2.4), once: a set built at import, as an Enum member looked
# up through its class costs ~0.2 µs in Python 3.11 (twice per robot per cycle otherwise).
_MOVING = frozenset((RobotState.RUNNING, RobotState.RETURNING))


@dataclass(slots=True)  # slots: the env builds one every step, a quarter cheaper
class Action:
    """The fields of one ``<Actions>`` datagram; ``None`` leaves the current value (§9.3)."""

    left: float | None = None
    right: float | None = None
    end_led: bool | None = None
    returning_led: bool | None = None
    visiting_led: bool | None = None
    requests: tuple[str, ...] = ()
    say: str | None = None


_cos, _sin, _wrap_once = math.cos, math.sin, S.wrap_once  # globals: one lookup each per call
_new_object = object.__new__

_SCORE_MASK = (1 << SCORE_BITS) - 1
_SCORE_SIGN = 1 << (SCORE_BITS - 1)


def signed_score(value: int) -> int:
    """The score as Measures print it (%d of the simulator's unsigned 32-bit score, §8.1)."""
    value &= _SCORE_MASK
    return value - (1 << SCORE_BITS) if value & _SCORE_SIGN else value


def unsigned_score(value: int) -> int:
    """The score as the log and the viewer print it (%u): −100 → 4294967196 (§8.1, §8.5.2)."""
    return value & _SCORE_MASK


@dataclass
class ScoreInfo:
    """The live score fields (Measures ``<Score>``, viewer state, log ``<Scores>``).

    ``score`` holds the signed reading of the simulator's unsigned 32-bit score, as Measures
    print it; :attr:`unsigned` is the value the log and the viewer print.
    """

    score: int = 0
    arrival_time: int = 0
    returning_time: int = 0
    collisions: int = 0
    collision: bool = False
    visited_mask: str = ""

    @property
    def unsigned(self) -> int:
        return unsigned_score(self.score)


@dataclass
class Measures:
    """What one ``<Measures Time>`` datagram carries; ``None`` marks a sensor not sent."""

    time: int
    collision: bool | None
    compass: int | None
    ground: int | None
    ir: tuple[float | None, ...]
    beacons: tuple[int | None, ...] | None  # None: beacon sensor off; item None: NotVisible
    beacon_sent: tuple[bool, ...] | None
    gps: tuple[float, float] | None
    line: str
    end_led: bool
    returning_led: bool
    visiting_led: bool
    start: bool
    stop: bool
    messages: tuple[tuple[int, str], ...] = ()
    score: ScoreInfo | None = None


def noise_draws(n_ir: int, n_beacons: int) -> int:
    """Standard-normal draws one robot takes per cycle: 2 motors, IR, compass, beacons, GPS×3."""
    return 2 + n_ir + 1 + n_beacons + 3


@dataclass
class Robot:
    """A robot in a :class:`World`, with everything the simulator tracks about it."""

    id: int
    name: str
    world: World
    params: SimParams
    x: float
    y: float
    theta: float
    ir_angles: tuple[float, ...] = field(default_factory=lambda: tuple(math.radians(a) for a in IR_DEFAULT_ANGLES_DEG))
    state: RobotState = RobotState.STOPPED

    def __post_init__(self) -> None:
        p = self.params
        world = self.world
        self.nx, self.ny, self.ntheta, self.lin = self.x, self.y, self.theta, 0.0
        self.end_led = self.returning_led = self.visiting_led = False
        self.collided = False  # this cycle's move collided (the bumper)
        self.collided_wall = self.collided_robot = False  # which kind, for the penalties (§4, §8)
        self.received_returning_led = False  # a ReturningLed field arrived this cycle (§8.6)
        self.was_colliding = False  # previous cycle's, for the rising-edge counter
        self.collisions = 0
        self.say: str | None = None
        self.messages: tuple[tuple[int, str], ...] = ()
        self.compass = 0
        self.ground = -1
        self.collision_reading = False
        self.gps = (0.0, 0.0)
        self.line = "0" * 7
        self._targets = world.target_discs
        self._beacon_sights = world.beacon_sights
        # The noise scales of update_sensors, once: the same products it would form each cycle
        # (x·a·z is (x·a)·z in Python, so the readings are bit for bit the same).
        rad = math.pi / 180.0
        self._compass_scale = p.compass_noise * rad
        self._beacon_scale = p.beacon_noise * rad
        # The start point's inside-state (line sensor) and beacon line of sight, shared by every
        # robot built there; the sight is then kept for the last point it was computed at.
        self._line_inside, self._hidden = world.start_facts(self.x, self.y)
        self._hidden_x, self._hidden_y = self.x, self.y
        self._new_state()

    def _new_state(self) -> None:
        """The attributes a run changes in place (motors, score, requests, readings' lists, latency
        FIFOs), new for each robot; every other attribute is a number, string or tuple."""
        p = self.params
        n_ir, n_b = len(self.ir_angles), len(self.world.lab.beacons)
        self.left = Motor(p.motors_noise)
        self.right = Motor(p.motors_noise)
        self.score = ScoreInfo(0, 0, 0, 0, False, "0" * len(self.world.lab.targets))
        self.requests: set[str] = set()
        self.ir = [0.0] * n_ir
        self.ir_distance = [0.0] * n_ir
        self.beacons: list[int | None] = [None] * n_b
        self._delays = self._make_delays(n_b)

    def at_start(self) -> Robot:
        """A new robot as this one was built (``Robot(...)`` with its arguments), for a robot
        never run (a template): its attributes by one dict update, then :meth:`_new_state`.
        A reset builds its robot so in ~4 µs instead of ~9."""
        robot = _new_object(type(self))
        robot.__dict__.update(self.__dict__)
        robot._new_state()
        return robot

    def _make_delays(self, n_beacons: int) -> dict[str, object] | None:
        p = self.params
        if not (p.obstacle_latency or p.beacon_latency or p.compass_latency or p.ground_latency or p.collision_latency):
            return None
        return {
            "ir": [S.Delay(p.obstacle_latency, 0.0) for _ in self.ir_angles],
            "beacon": [S.Delay(p.beacon_latency, None) for _ in range(n_beacons)],
            "compass": S.Delay(p.compass_latency, 0),
            "ground": S.Delay(p.ground_latency, -1),
            "collision": S.Delay(p.collision_latency, False),
        }

    # --- actions -------------------------------------------------------------------------------

    @property
    def blocked(self) -> bool:
        """Finished or stopped robots do not commit their poses (§2.4)."""
        return self.state not in _MOVING

    def apply(self, action: Action, max_requests: int) -> list[str]:
        """Merge one datagram's fields; returns the sensor requests that were dropped."""
        if action.left is not None:
            self.left.set_input(action.left)
        if action.right is not None:
            self.right.set_input(action.right)
        if action.end_led is not None:
            self.end_led = action.end_led
        if action.returning_led is not None:
            self.returning_led = action.returning_led
        if action.visiting_led is not None:
            self.visiting_led = action.visiting_led
        if action.say is not None:
            self.say = action.say
        dropped: list[str] = []
        if not action.requests:  # the env's actions request nothing: no loop set up (~0.1 µs a step)
            return dropped
        for name in action.requests:
            if len(self.requests) < max_requests or name in self.requests:
                self.requests.add(name)
            else:
                dropped.append(name)
        return dropped

    # --- one cycle -------------------------------------------------------------------------------

    def compute_next_position(self, z_left: float, z_right: float) -> None:
        """Motors, then the candidate pose: translate with the old heading, then rotate (§3.3)."""
        out_l = self.left.update(z_left)
        out_r = self.right.update(z_right)
        theta = self.theta
        self.lin = lin = (out_l + out_r) / 2.0
        self.nx = self.x + lin * _cos(theta)
        self.ny = self.y + lin * _sin(theta)
        self.ntheta = _wrap_once(theta + (out_r - out_l) / WHEEL_BASE)

    def commit(self) -> None:
        """Commit the candidate pose, or only its rotation after a collision (§4)."""
        if self.state not in _MOVING:  # self.blocked, without a property call (~0.1 µs a cycle)
            return
        if not self.collided:
            self.x, self.y = self.nx, self.ny
        self.theta = self.ntheta

    def update_sensors(self, z: Sequence[float], u: Sequence[float], gps_offset: tuple[float, float],
                       others: Sequence[tuple[float, float]], compute_line: bool,
                       dists: list[float] | None = None, blocked: Sequence[bool] | None = None,
                       ground: int | None = None) -> None:  # fmt: skip
        """Recompute every sensor from the committed pose (§5). ``z``: this cycle's normals;
        ``dists``: the IR cone distances of this pose if the caller already has them; ``blocked``:
        per beacon, whether walls hide it from this position (``World.segment_blocked``), and
        ``ground``: the ground sensor's ``ground_value`` of this position, likewise."""
        p = self.params
        x, y, theta = self.x, self.y, self.theta
        n_ir = len(self.ir_angles)
        if dists is None:
            dists = S.ir_distances(self.world, x, y, theta, self.ir_angles, others)
        self.ir_distance = dists
        ir = S.ir_values(dists, z[2 : 2 + n_ir], p.obstacle_noise)
        compass = S.compass_value(theta, self._compass_scale * z[2 + n_ir])
        if blocked is None:
            # The walls never move: a robot that stands still (stopped, blocked, the registration
            # and STOPPED cycles) sees its beacons as it did, without asking pymunk again.
            if x != self._hidden_x or y != self._hidden_y:
                self._hidden, self._hidden_x, self._hidden_y = self.world.beacons_hidden(x, y), x, y
            blocked = self._hidden
        base = 3 + n_ir
        beacons = S.beacon_values(
            x, y, theta, self._beacon_sights, blocked, z[base:], self._beacon_scale, p.beacon_aperture
        )
        g = base + len(beacons)
        if p.gps:
            self.gps = (
                S.gps_value(x, p.gps_lin_noise * z[g], gps_offset[0]),
                S.gps_value(y, p.gps_lin_noise * z[g + 1], gps_offset[1]),
            )
        if ground is None:
            ground = S.ground_value(x, y, self._targets)
        if compute_line:
            self.line = S.line_string(self._line_truth(), u, p.line_sensor_true_prob)
        collision = self.collided
        if self._delays is not None:
            d = self._delays
            ir = [q.push(v) for q, v in zip(d["ir"], ir)]  # type: ignore[call-overload]
            beacons = [q.push(v) for q, v in zip(d["beacon"], beacons)]  # type: ignore[call-overload]
            compass = d["compass"].push(compass)  # type: ignore[attr-defined]
            ground = d["ground"].push(ground)  # type: ignore[attr-defined]
            collision = d["collision"].push(collision)  # type: ignore[attr-defined]
        self.ir, self.compass, self.beacons = ir, compass, beacons
        self.ground, self.collision_reading = ground, collision

    def _line_truth(self) -> list[bool]:
        """Element states, cheaply: far from every polygon edge they all share the centre's side."""
        world = self.world
        if world.outline_distance(self.x, self.y, S.LINE_REACH) == math.inf:
            # No edge within reach: the centre cannot have crossed one since the last check
            # (a move is at most 0.15 long), so the cached inside-state still holds.
            return [self._line_inside] * len(S.LINE_OFFSETS)
        self._line_inside = world.inside_any_polygon(self.x, self.y)
        return S.line_elements(world, self.x, self.y, self.theta)

    def update_collision_count(self) -> bool:
        """Count a collision episode on its rising edge; True if one started this cycle."""
        started = self.collided and not self.was_colliding
        if started:
            self.collisions += 1
        self.was_colliding = self.collided
        return started


def default_ir_angles() -> tuple[float, ...]:
    """The default IR mounting angles in radians (0°, +60°, −60°, 180°)."""
    return tuple(math.radians(a) for a in IR_DEFAULT_ANGLES_DEG[:NUM_IR_SENSORS])
