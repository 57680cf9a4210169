"""The simulator core: one cycle in the order of spec §2.2, for one or many robots.

It knows nothing of Gymnasium, sockets or files: the env, the UDP server and the trace replay
are thin faces over this class. The env's observation is built from the same Measures the
server sends (``ciberrato_gym.protocol.measures_to_obs``). Both faces take the same cycles
(registration, one STOPPED step, Start), so one seed gives one run:
``tests/core/test_serve_equals_env.py`` runs every registered id through ``gym.make`` and
``serve --sync`` and finds the same Measures, observation, live score and robot state at every
cycle, with and without noise. All randomness comes from one seeded ``numpy.random.Generator``
with a fixed number of draws per robot per cycle.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from enum import Enum
from functools import lru_cache
from typing import Protocol

import numpy as np

from ..constants import GPS_OFFSET_RANGE, LINE_SENSOR_ELEMENTS, MESSAGE_MAX_LENGTH, MESSAGE_RANGE, ROBOT_RADIUS
from ..formats.grid import Grid
from ..formats.lab import Lab
from ..formats.params import SimParams
from .robot import Action, Measures, Robot, RobotState, default_ir_angles, noise_draws
from .seeding import generator, uniform_pair
from .sensors import ground_value, ir_distances
from .world import World

_BLOCK = 256  # cycles of noise drawn at once: one Generator call per 256 cycles, not per cycle
_CHUNK = 16  # rows of a block made Python floats at once, at most (divides _BLOCK)
# A block's first chunk: 4 rows, then each chunk as long as the rows before it (4, 4, 8, 16, 16,
# ...). A reset uses 2 rows and a random-action episode ~2 more: a 16-row chunk cost ~11 µs a
# reset to draw and convert, a 4-row one ~4.5 (a Generator call costs ~2.4 µs, a row ~0.55).
_FIRST_CHUNK = 4


class SimState(str, Enum):
    """Simulator states (§2.3)."""

    INIT = "Init"
    STOPPED = "Stopped"
    RUNNING = "Running"
    FINISHED = "Finished"


# The states EndLed ends (§2.4): a frozenset, so the test each cycle is one hash lookup.
_FINISHABLE = frozenset((RobotState.RUNNING, RobotState.RETURNING, RobotState.WAITING))
# The states a cycle tests, as module names: in Python 3.11 ``RobotState.RUNNING`` is a lookup
# through the Enum's class (~0.2 µs), a global ~0.02; a cycle tests a dozen of them.
_R_REMOVED, _R_RUNNING, _R_FINISHED, _R_STOPPED = (
    RobotState.REMOVED,
    RobotState.RUNNING,
    RobotState.FINISHED,
    RobotState.STOPPED,
)


_INIT, _STOPPED, _RUNNING, _FINISHED = SimState.INIT, SimState.STOPPED, SimState.RUNNING, SimState.FINISHED  # as above


class RegistrationError(ValueError):
    """A robot could not take the requested grid slot (taken, out of range, run locked)."""


class Scorer(Protocol):
    """A scoring mode (§8): live score and robot state machine, plugged into the core.

    ``on_start`` runs in the Start step (the loop or reference file of §8.5.2 is computed
    there), ``update`` in every Running step for each robot that has not finished (after the
    move and the sensors, §2.2 step 5). A scorer may also define ``update_state(sim, robot)``,
    called at the end of each step for a Running robot before the common rule (EndLed →
    Finished), for the mode's own transitions (mode 0's Returning, §8.6).
    """

    def on_start(self, sim: Simulator, robot: Robot) -> None: ...

    def update(self, sim: Simulator, robot: Robot, collision_started: bool) -> None: ...


class LoneSensing(Protocol):
    """IR distances and beacon sight of a robot alone in its world, computed another way
    (``Simulator(lone=...)``): ``ir_distances(world, x, y, theta, angles)`` is
    :func:`~ciberrato_gym.physics.sensors.ir_distances`'s answer with no other robot, and
    ``hidden_beacons(world, x, y)`` says per beacon what ``World.segment_blocked`` says with the
    beacon's blocking filter (False where none), bit for bit."""

    def ir_distances(self, world: World, x: float, y: float, theta: float, angles: Sequence[float]) -> list[float]: ...

    def hidden_beacons(self, world: World, x: float, y: float) -> list[bool]: ...


class _Noise:
    """Per-robot standard-normal and uniform draws, taken from the simulator's Generator in
    blocks so that the number of draws per cycle is fixed and cheap.

    A block is ``_BLOCK`` rows of normals, then ``_BLOCK`` rows of uniforms (the line sensor's).
    The block is turned into Python floats a chunk of rows at a time (4, 4, 8, then 16: see
    ``_FIRST_CHUNK``): a short episode (a reset every few cycles) then pays for the rows it
    uses, not for all 256.

    *Lazy* (the robot is the Generator's only consumer and never reads the uniforms): the
    normals are drawn a chunk at a time and the uniforms at the block's end. A Generator fills
    an array one value after another, so the stream is the same as the eager block's, for a
    fraction of the cost when an episode lasts a few cycles. :meth:`eager` completes the block
    before anyone else draws from the Generator (a second robot registering).
    """

    __slots__ = ("rng", "n_normal", "lazy", "row", "n", "k", "_began", "_z", "_u", "z", "u")  # one per robot per reset

    def __init__(self, rng: np.random.Generator, n_normal: int, lazy: bool = False) -> None:
        self.rng, self.n_normal, self.lazy = rng, n_normal, lazy
        # The current chunk: its first row in the block, its length, the next row's index in it
        # (none yet: the first next() begins a block).
        self.row, self.n, self.k = _BLOCK, 0, 0
        self._began = False  # a block was begun: a lazy one owes its uniforms at its end
        self._z = self._u = _NO_BLOCK
        self.z: list[list[float]] = []
        self.u: list[list[float]] = []

    def next(self) -> tuple[list[float], list[float]]:
        k = self.k
        if k == self.n:
            self._next_chunk()
            k = 0
        self.k = k + 1
        return self.z[k], self.u[k]

    def _next_chunk(self) -> None:
        row = self.row + self.n
        if row == _BLOCK:
            self._new_block()
            row = 0
        n = min(max(row, _FIRST_CHUNK), _CHUNK)  # as long as the rows before it: 4, 4, 8, 16, ...
        if self.lazy:
            self.z = self.rng.standard_normal((n, self.n_normal)).tolist()
        else:
            self.z = self._z[row : row + n].tolist()
            self.u = self._u[row : row + n].tolist()
        self.row, self.n = row, n

    def _new_block(self) -> None:
        if self.lazy:
            if self._began:  # the previous block's normals are all drawn: now its uniforms
                self.rng.random((_BLOCK, LINE_SENSOR_ELEMENTS))
            self.u = _UNUSED
        else:
            self._z = self.rng.standard_normal((_BLOCK, self.n_normal))
            self._u = self.rng.random((_BLOCK, LINE_SENSOR_ELEMENTS))
        self._began = True

    def eager(self) -> None:
        """From now on draw whole blocks; first the rest of this block: its normals, then its uniforms."""
        if not self.lazy:
            return
        self.lazy = False
        if not self._began:  # nothing drawn yet: the next call draws a whole block
            return
        drawn = self.row + self.n  # lazily, rows are drawn up to the end of the current chunk
        self._z = np.empty((_BLOCK, self.n_normal))  # rows before `drawn` are used or in self.z
        self._z[drawn:] = self.rng.standard_normal((_BLOCK - drawn, self.n_normal))
        self._u = self.rng.random((_BLOCK, LINE_SENSOR_ELEMENTS))
        self.u = self._u[self.row : drawn].tolist()


_UNUSED: list[list[float]] = [[0.0] * LINE_SENSOR_ELEMENTS] * _CHUNK  # a lazy robot's uniforms: never read
_NO_BLOCK = np.empty((0, 0))  # a _Noise's blocks before its first: shared (blocks are replaced, never written into)


@dataclass(slots=True)  # slots: built every cycle, a quarter cheaper
class Cycle:
    """One cycle between its phases: the robots it steps and their noise draws (Simulator.step)."""

    robots: list[Robot]
    draws: dict[int, tuple[list[float], list[float]]]
    at_start: bool  # Time 0: every robot stands on its grid slot


class Simulator:
    """A CiberRato world with robots, stepped one cycle at a time."""

    def __init__(
        self,
        lab: Lab,
        grid: Grid,
        params: SimParams,
        *,
        seed: int | None = None,
        gps_offset: tuple[float, float] | None = None,
        line_sensor: bool = True,
        robot_collisions: bool = True,
        scorer: Scorer | None = None,
        world: World | None = None,
        lone: LoneSensing | None = None,
    ) -> None:
        self.lab, self.grid, self.params = lab, grid, params
        # Other kernels for a lone robot's IR distances and beacon sight (the compiled ones of
        # the fast extra): the same answers as World's queries, faster.
        self.lone = lone
        self.world = world if world is not None and world.lab is lab else World(lab)
        self.scorer = scorer  # also sets the scorer's state rule (the property below)
        self.robot_collisions = robot_collisions
        # The line sensor is evaluated (and noise-flipped, §5.7) in every lab, as in [I]; a
        # caller that never reads it (the env in a lab without lines) may switch it off.
        self.line_sensor = line_sensor
        self._fixed_gps_offset = gps_offset
        # IR distances and ground reading at the grid's start poses: every reset senses there
        # again, and both are pure functions of (world, pose, mounting angles) when alone.
        self._start_readings: dict[tuple[object, ...], tuple[tuple[float, ...], int]] = {}
        # Per grid slot, the robot registered there last as built, never run, and what it was
        # built from (Robot's arguments): add_robot copies it.
        self._templates: dict[int, tuple[tuple[object, ...], Robot]] = {}
        self.reset(seed)

    @property
    def scorer(self) -> Scorer | None:
        """The live scorer (§8); setting it also sets its robot-state rule (mode 0's ReturningLed,
        §8.6), so a scorer plugged in after construction (the env's, at its first reset) acts too."""
        return self._scorer

    @scorer.setter
    def scorer(self, scorer: Scorer | None) -> None:
        self._scorer = scorer
        self._state_rule = getattr(scorer, "update_state", None)

    # --- lifecycle -------------------------------------------------------------------------------

    def reset(self, seed: int | None = None) -> None:
        """Remove every robot, rewind the clock, redraw the GPS offsets (as the original's Reset)."""
        self.seed = seed  # what the run's Generator was seeded with (a server seeded alike replays it)
        self.rng = generator(seed)  # default_rng(seed), bit for bit, at ~60 % of its cost (or less)
        self.time = 0
        self.state = _INIT
        self.robots: dict[int, Robot] = {}
        self._pending: dict[int, list[Action]] = {}
        self._noise: dict[int, _Noise] = {}
        if self._fixed_gps_offset is not None:
            self.gps_offset = (float(self._fixed_gps_offset[0]), float(self._fixed_gps_offset[1]))
        else:
            # Generator.uniform(0, R, 2) is 0 + R * random() for each: the same two numbers,
            # without uniform's argument checks (half of its cost), random(2) by uniform_pair.
            ux, uy = uniform_pair(self.rng)
            self.gps_offset = (GPS_OFFSET_RANGE * ux, GPS_OFFSET_RANGE * uy)

    def add_robot(
        self, name: str, robot_id: int = 0, ir_angles_deg: Sequence[float] | None = None, observed: bool = True
    ) -> Robot:
        """Register a robot in grid slot ``robot_id`` (1-based; 0 = first free slot, §9.2).

        It senses at once, so that the registration's Measures are as noisy as every later one.
        ``observed=False``: nobody reads those Measures (the env observes only after the first
        cycle); the cycle's noise draws are still taken, and the sensing is skipped unless a
        sensor latency keeps its readings for later (§5.8).
        """
        if self.state is not _INIT and self.state is not _STOPPED:
            raise RegistrationError("registrations are locked while the run is in progress")
        robots = self.robots
        positions = self.grid.positions
        if robot_id == 0:
            free = [k for k in range(1, len(positions) + 1) if k not in robots]
            if not free:
                raise RegistrationError(f"all {len(positions)} grid slots are taken")
            robot_id = free[0]
        if not 1 <= robot_id <= len(positions):
            raise RegistrationError(f"robot Id {robot_id} is outside the grid's 1..{len(positions)}")
        if robot_id in robots:
            raise RegistrationError(f"grid slot {robot_id} is taken")
        angles = default_ir_angles() if ir_angles_deg is None else _radians(tuple(ir_angles_deg))
        robot = self._robot_at_start(robot_id, name, angles)
        robots[robot_id] = robot
        self._pending[robot_id] = []
        noises = self._noise
        for noise in noises.values():  # they share the Generator: their blocks come first
            noise.eager()
        lazy = not noises and not self.line_sensor
        noises[robot_id] = noise = _Noise(self.rng, noise_draws(len(angles), len(self.lab.beacons)), lazy)
        self.state = _STOPPED  # from INIT, or already
        draws = noise.next()
        if observed or robot._delays is not None:  # a latency FIFO holds the registration readings
            self._sense(robot, draws, start=True)
        return robot

    def _robot_at_start(self, robot_id: int, name: str, angles: tuple[float, ...]) -> Robot:
        """``Robot(...)`` on grid slot ``robot_id``, as a copy of the slot's template (built once
        per slot, name and IR angles: a reset registers the same robot again), ~5 µs less."""
        pos = self.grid.positions[robot_id - 1]
        key = (name, angles, self.world, self.params, pos.x, pos.y, pos.dir_deg)
        kept = self._templates.get(robot_id)
        if kept is None or kept[0] != key:
            template = Robot(robot_id, name, self.world, self.params, pos.x, pos.y, math.radians(pos.dir_deg), angles)
            kept = self._templates[robot_id] = (key, template)
        return kept[1].at_start()

    def remove_robot(self, robot_id: int) -> None:
        robot = self.robots.get(robot_id)
        if robot is not None:
            robot.state = RobotState.REMOVED

    def start(self) -> None:
        """Start (accepted only from STOPPED); robots begin running with the next cycle."""
        if self.state is _STOPPED:
            self.state = _RUNNING
            scorer = self._scorer
            for robot in self.robots.values():  # a STOPPED robot is active: no generator of active_robots (~1 µs)
                if robot.state is _R_STOPPED:
                    robot.state = _R_RUNNING
                    if scorer is not None:
                        scorer.on_start(self, robot)

    def stop(self) -> None:
        """Pause a running simulation."""
        if self.state is SimState.RUNNING:
            self.state = SimState.STOPPED
            for robot in self.active_robots():
                if robot.state is RobotState.RUNNING:
                    robot.state = RobotState.STOPPED

    def active_robots(self) -> Iterable[Robot]:
        return (r for r in self.robots.values() if r.state is not RobotState.REMOVED)

    @property
    def finished(self) -> bool:
        return self.state is SimState.FINISHED

    # --- one cycle --------------------------------------------------------------------------------

    def queue_action(self, robot_id: int, action: Action) -> None:
        """An action datagram for the next cycle; later ones override earlier ones per field."""
        if robot_id in self._pending:
            self._pending[robot_id].append(action)

    def step(self) -> None:
        """One simulation cycle (§2.2 steps 1 and 5–8; network I/O belongs to the caller).

        The composition of three phases, so that a vector env can run each phase for many
        simulators in turn and compute the sensing queries of all of them at once in between:
        :meth:`step_motion` (actions, noise draws, motion, collisions, commit), :meth:`step_sense`
        (the sensors) and :meth:`step_finish` (messages, scoring, states).
        """
        cycle = self.step_motion()
        self.step_sense(cycle)
        self.step_finish(cycle)

    def step_motion(self) -> Cycle:
        """Phase A of a cycle: this cycle's actions, every robot's noise draws (in robot order,
        always the same count), and if running the move, the collisions and the commit."""
        robots = []  # a loop, not a comprehension: no function frame (~0.3 µs)
        for r in self.robots.values():
            if r.state is not _R_REMOVED:
                robots.append(r)
        pending, noise, max_requests = self._pending, self._noise, self.params.n_requests_per_cycle
        running = self.state is _RUNNING
        draws = {}
        # One pass in robot order: the draws never depend on the actions, and a robot's
        # candidate pose depends on its own motors and draws only (one loop: ~1 µs less).
        for robot in robots:
            rid = robot.id
            if robot.requests:
                robot.requests.clear()
            robot.say = None
            robot.received_returning_led = False
            actions = pending[rid]
            if actions:
                for action in actions:
                    robot.apply(action, max_requests)
                    if action.returning_led is not None:
                        robot.received_returning_led = True
                actions.clear()
            draws[rid] = drawn = noise[rid].next()
            if running:
                z = drawn[0]
                robot.compute_next_position(z[0], z[1])
        if running:
            self.time += 1
            self._check_collisions(robots)
            for robot in robots:
                robot.commit()
        return Cycle(robots, draws, self.time == 0)  # before the first move every robot stands on its slot

    def lone_sensing(self, cycle: Cycle) -> Robot | None:
        """The robot whose IR distances a caller may compute for this cycle's :meth:`step_sense`
        (``ir_distances`` of its pose, no other robot: the batched kernels' case), else ``None``."""
        if len(cycle.robots) != 1 or len(self.robots) != 1 or cycle.at_start:
            return None
        return cycle.robots[0]

    def step_sense(
        self,
        cycle: Cycle,
        ir: dict[int, list[float]] | None = None,
        blocked: dict[int, list[bool]] | None = None,
    ) -> None:
        """Phase B: every robot's sensors from its committed pose and this cycle's draws.
        ``ir``: robot id → IR cone distances already computed for it (see :meth:`lone_sensing`);
        ``blocked``: robot id → per beacon, whether walls hide it (``World.segment_blocked``)."""
        for robot in cycle.robots:
            rid = robot.id
            self._sense(
                robot,
                cycle.draws[rid],
                cycle.at_start,
                None if ir is None else ir.get(rid),
                None if blocked is None else blocked.get(rid),
            )

    def step_finish(self, cycle: Cycle) -> None:
        """Phase C: messages, collision counts and the live score, then the robot states."""
        robots = cycle.robots
        self._deliver_messages(robots)
        if self.state is _RUNNING:
            scorer = self._scorer  # not the property: ~0.1 µs a cycle
            for robot in robots:
                score = robot.score
                # A finished robot's score and collision count are frozen (§8.5.2, §8.6).
                if robot.state is not _R_FINISHED:
                    started = robot.update_collision_count()
                    if scorer is not None:
                        scorer.update(self, robot, started)
                    score.collisions = robot.collisions
                score.collision = robot.collided
        self._update_state(robots)

    def _sense(
        self,
        robot: Robot,
        draws: tuple[list[float], list[float]],
        start: bool = False,
        dists: list[float] | None = None,
        blocked: list[bool] | None = None,
    ) -> None:
        """Update one robot's sensors with this cycle's noise draws (also at registration, so
        the Time 0 Measures are as noisy as every later one); ``dists``: its IR distances if known."""
        others = [(o.x, o.y) for o in self.active_robots() if o is not robot] if len(self.robots) > 1 else ()
        lone = self.lone
        if lone is not None and not others:
            if dists is None and not start:
                dists = lone.ir_distances(self.world, robot.x, robot.y, robot.theta, robot.ir_angles)
            if blocked is None and not start and self.lab.beacons:  # at the start: the world's start facts
                blocked = lone.hidden_beacons(self.world, robot.x, robot.y)
        ground = None
        if dists is None and start and not others:
            key = (self.world, robot.x, robot.y, robot.theta, robot.ir_angles)
            cached = self._start_readings.get(key)
            if cached is None:
                world, x, y = self.world, robot.x, robot.y
                distances = tuple(ir_distances(world, x, y, robot.theta, robot.ir_angles))
                cached = self._start_readings[key] = distances, ground_value(x, y, world.target_discs)
            dists, ground = list(cached[0]), cached[1]  # the ground too: ~1 µs of every reset (C4)
        robot.update_sensors(draws[0], draws[1], self.gps_offset, others, self.line_sensor, dists, blocked, ground)

    def _check_collisions(self, robots: list[Robot]) -> None:
        edge_within = self.world.edge_within
        for robot in robots:
            robot.collided = robot.collided_wall = edge_within(robot.nx, robot.ny, ROBOT_RADIUS)
            robot.collided_robot = False
        if not self.robot_collisions or len(robots) < 2:
            return
        for i, a in enumerate(robots):
            for b in robots[i + 1 :]:
                if math.hypot(a.nx - b.nx, a.ny - b.ny) < 2 * ROBOT_RADIUS:
                    a.collided_robot |= _moving_towards(a, b)
                    b.collided_robot |= _moving_towards(b, a)
        for robot in robots:
            robot.collided |= robot.collided_robot

    def _deliver_messages(self, robots: list[Robot]) -> None:
        # A loop, not a comprehension: no function frame in the common cycle where nobody spoke.
        senders = []
        for r in robots:
            if r.say is not None and len(r.say) <= MESSAGE_MAX_LENGTH:
                senders.append(r)
        if not senders:  # the common cycle: nobody spoke, everyone hears nothing
            for robot in robots:
                robot.messages = ()
            return
        for robot in robots:
            robot.messages = tuple(
                (s.id, s.say)  # type: ignore[misc]
                for s in senders
                if math.hypot(s.x - robot.x, s.y - robot.y) <= MESSAGE_RANGE
            )

    def _update_state(self, robots: list[Robot]) -> None:
        sim_time = self.params.sim_time
        if self.state is _RUNNING and sim_time > 0 and self.time >= sim_time:
            self.state = _FINISHED
        rule = self._state_rule
        finished = self.state is _FINISHED
        for robot in robots:
            if rule is not None and robot.state is _R_RUNNING and not robot.end_led:
                rule(self, robot)
            if robot.end_led and robot.state in _FINISHABLE:
                robot.state = _R_FINISHED
            elif finished and robot.state is not _R_FINISHED:
                robot.state = _R_STOPPED

    # --- what a robot is told --------------------------------------------------------------------

    def measures(self, robot_id: int) -> Measures:
        """The Measures a robot receives after this cycle, honouring requestable sensors."""
        robot = self.robots[robot_id]
        p = self.params
        req = robot.requests
        # Not requestable: every reading is sent, without a request check per sensor (the env
        # builds its observation from this each step, so the common case builds no closure or
        # per-sensor name either).
        ir: tuple[float | None, ...] = tuple(robot.ir)
        if p.obstacle_requestable:
            ir = tuple(v if f"IRSensor{k}" in req else None for k, v in enumerate(ir))
        beacons = beacon_sent = None
        if p.beacon_sensor:
            beacons = tuple(robot.beacons)
            if p.beacon_requestable:
                beacon_sent = tuple(f"Beacon{b}" in req for b in range(len(beacons)))
            else:
                beacon_sent = (True,) * len(beacons)
        collision = robot.collision_reading if not p.collision_requestable or "Collision" in req else None
        compass = None
        if p.compass_sensor and (not p.compass_requestable or "Compass" in req):
            compass = robot.compass
        ground = robot.ground if not p.ground_requestable or "Ground" in req else None
        state = self.state
        # Positional, in Measures' field order: keyword arguments make this call three times as
        # slow (2.3 µs against 0.8), once per env step.
        return Measures(
            self.time,
            collision,
            compass,
            ground,
            ir,
            beacons,
            beacon_sent,
            robot.gps if p.gps else None,
            robot.line,
            robot.end_led,
            robot.returning_led,
            robot.visiting_led,
            state is SimState.RUNNING,
            state is SimState.STOPPED,
            robot.messages,
            robot.score if p.score_sensor else None,
        )


def readings_are_measures(params: SimParams) -> bool:
    """Whether a robot's Measures are its readings verbatim: no sensor is requestable (§5.1), so
    :meth:`Simulator.measures` sends every reading the parameters switch on, unfiltered (kept
    beside it: a new requestable sensor there belongs here too). The vector env then batches
    the observation off the robots without building their Measures."""
    return not (
        params.obstacle_requestable
        or params.beacon_requestable
        or params.ground_requestable
        or params.compass_requestable
        or params.collision_requestable
    )


@lru_cache(maxsize=64)
def _radians(angles_deg: tuple[float, ...]) -> tuple[float, ...]:
    """IR mounting angles in radians (a robot registers with the same few at every reset)."""
    return tuple(math.radians(float(a)) for a in angles_deg)


def _moving_towards(robot: Robot, other: Robot) -> bool:
    """At fault in a robot–robot collision: heading within 90° of the bearing (lin > 0), or
    beyond 90° (lin < 0); a robot with lin = 0 is never at fault (§4)."""
    if robot.lin == 0.0:
        return False
    bearing = math.atan2(other.y - robot.y, other.x - robot.x)
    ahead = math.cos(bearing - robot.theta) > 0.0
    return ahead if robot.lin > 0 else not ahead
