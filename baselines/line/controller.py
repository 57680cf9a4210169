"""A line follower for the C1 challenges of the line years (2022/23 mode 4, 2023/24 mode 7).

Three states, driven by the de-noised line sensor (``sensor.py``) and a dead-reckoned heading
from the robot's own commands (the motor model of spec §3.2–3.3; C1 has no compass or GPS):

* ``FOLLOW``: a PD on the line's lateral offset at the sensor bar, with the forward power cut
  when the line is far from the axis. Wide readings (a corner or a branch, more than one line
  width lit) are followed along their right edge and remembered as a pending turn to that side.
* ``TURN``: the line has vanished from under the bar (a 90° or 135° corner: the bar, 0.438
  ahead, runs off the end of the line before the robot gets there). The robot has already
  rolled on to about the corner point; it pivots in place towards the pending side (or the side
  it last saw the line on) until the middle elements find a line again, then follows it.
* ``JUNCTION``: a branch to the right was seen while the line also goes on straight (a T or a
  crossing). The loops of modes 4 and 7 take the rightmost branch (§8.5.3 right, straight,
  left; §8.5.4 sharpest right first), so the robot rolls on to the junction point and pivots
  right there, past the straight line, until it finds the branch.

A pivot that finds nothing after a full turn drives ahead a little and tries again.
The policy's ``act(obs, info)`` returns the env action (motor powers / ``MAX_POWER``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from typing import Any

import numpy as np

from ciberrato_gym.constants import LINE_SENSOR_AHEAD, MAX_POWER

from .sensor import OFFSETS, BitFilter, LineReading, line_position

RIGHT, LEFT = -1, 1  # turn signs: counter-clockwise (left) is positive, as the compass (§3.3)
TIE_EVIDENCE = 0.1  # side evidence (sum of lit offsets) that breaks a tie of corner votes to the left
SIDE_DECAY = 0.7  # per cycle: the side evidence of a reading fades over a few cycles
MAX_JUNCTION_TURN = 150.0  # degrees; the sharpest branch a loop can take is 135° (§8.5.4)


class Mode(str, Enum):
    FOLLOW = "follow"
    TURN = "turn"
    JUNCTION = "junction"


@dataclass(frozen=True)
class LineGains:
    """Gains in simulator power units (±0.15) and lab units (line offsets at the bar).

    * ``speed``: forward power on a centred line; ``slow``: the fraction of it kept when the
      line is at the bar's edge (linear in between) and while a corner is pending.
    * ``kp``, ``kd``: differential power (right minus left, halved) per unit of line offset,
      and per unit of its change per cycle.
    * ``pivot``: wheel power of a pivot in place (rotation 2·pivot rad/cycle at steady state).
    * ``min_turn``: degrees a pivot turns before a line under the middle elements counts, so
      it leaves the line it stands on (JUNCTION) or a flicker (TURN) behind.
    * ``memory``: how far (units) a seen corner stays pending.
    """

    speed: float = 0.1
    slow: float = 0.45
    kp: float = 0.45
    kd: float = 0.6
    pivot: float = 0.055
    min_turn: float = 12.0
    junction_turn: float = 30.0
    memory: float = 0.7


class CornerMemory:
    """Evidence of a corner or branch on each side, from the last ``memory`` units travelled.

    Each raw reading whose lit span reaches a side's outer pair (wider than one line) is one
    vote for that side. A real corner gives several votes (the 0.2-wide strip stays under the
    bar for a few cycles); a reading with two flipped outer bits gives one. The side to turn
    to is the one with more votes; a tie (both outer pairs lit: a T from its stem, or a corner
    plus two flipped bits) is broken by where the line was last seen, else to the right.
    """

    def __init__(self, memory: float) -> None:
        self.memory = memory
        self.clear()

    def clear(self) -> None:
        self.votes = {LEFT: 0, RIGHT: 0}
        self.last_at = -math.inf
        self.first_at = 0.0
        self.first_heading = 0.0

    def note(self, raw: LineReading, travelled: float, heading: float) -> None:
        if travelled - self.last_at > self.memory:
            self.clear()
        for side, seen in ((LEFT, raw.left), (RIGHT, raw.right)):
            if seen:
                if not any(self.votes.values()):
                    self.first_at, self.first_heading = travelled, heading
                self.votes[side] += 1
                self.last_at = travelled

    @property
    def side(self) -> int | None:
        """The side with more votes; ``None`` with no votes or a tie (see ``tied``)."""
        left, right = self.votes[LEFT], self.votes[RIGHT]
        return None if left == right else RIGHT if right > left else LEFT

    @property
    def tied(self) -> bool:
        return self.votes[LEFT] == self.votes[RIGHT] > 0

    @property
    def right_branch(self) -> bool:
        """A right branch seen in at least two readings, and at least as often as a left one."""
        return self.votes[RIGHT] >= 2 and self.votes[RIGHT] >= self.votes[LEFT]


class LineFollower:
    """PD line follower with corner pivots and right-first junctions; a policy over env observations."""

    def __init__(self, env: Any = None, gains: LineGains | None = None) -> None:
        self.gains = gains or LineGains()
        space = getattr(env, "action_space", None)
        self.n_actions = int(space.shape[0]) if space is not None else 2
        self.filter = BitFilter()
        self.corner = CornerMemory(self.gains.memory)
        self.reset()

    # --- policy API ------------------------------------------------------------------------

    def reset(self, obs: dict | None = None, info: dict | None = None) -> None:
        self.filter.reset()
        self.corner.clear()
        self.mode = Mode.FOLLOW
        self.out = [0.0, 0.0]  # dead-reckoned motor outputs (§3.2, noise-free)
        self.heading = 0.0  # dead-reckoned heading, radians, since the start
        self.travelled = 0.0  # dead-reckoned distance, units
        self.last_error = 0.0
        self.last_side = RIGHT
        self.side_evidence = 0.0  # > 0: the line was last seen left of the axis
        self.turn_side = RIGHT
        self.turn_from = 0.0
        self.stats = {"turns": 0, "junctions": 0, "searches": 0}
        self.raw = line_position([False] * 7)

    def act(self, obs: dict, info: dict | None = None) -> np.ndarray:
        raw = [bool(b) for b in obs["line"]]
        reading = line_position(self.filter(raw))
        self.raw = line_position(raw)
        self.corner.note(self.raw, self.travelled, self.heading)
        if self.mode is Mode.FOLLOW:
            # Which side the line was last seen on: the sum of the lit offsets of the raw bits,
            # fading. A real line (2–3 elements) outweighs a lone flipped element, and the
            # reading is not delayed by the bit filter, whose lag can hide the last glimpse of a
            # corner before the line is lost.
            self.side_evidence = SIDE_DECAY * self.side_evidence + sum(o for o, b in zip(OFFSETS, raw) if b)
        left, right = self._command(reading)
        self._dead_reckon(left, right)
        action = np.zeros(self.n_actions, dtype=np.float32)
        action[0], action[1] = left / MAX_POWER, right / MAX_POWER
        return action

    # --- decisions -------------------------------------------------------------------------

    def _command(self, reading: LineReading) -> tuple[float, float]:
        if self.mode is Mode.FOLLOW:
            return self._follow(reading)
        if self.mode is Mode.JUNCTION:
            return self._junction(reading)
        return self._turn(reading)

    def _follow(self, reading: LineReading) -> tuple[float, float]:
        g = self.gains
        if not reading.seen:
            return self._start_turn(self._lost_side())
        if self._straight_on(reading):
            self.stats["junctions"] += 1
            self.mode, self.turn_from = Mode.JUNCTION, self.heading
            return self._pivot(RIGHT)
        error = reading.position
        steer = g.kp * error + g.kd * (error - self.last_error)  # type: ignore[operator]
        self.last_error = error  # type: ignore[assignment]
        closeness = 1.0 - min(abs(error) / 0.24, 1.0)  # type: ignore[arg-type]
        speed = g.speed * (g.slow + (1.0 - g.slow) * closeness)
        if self.corner.side is not None or self.corner.tied:
            speed = min(speed, g.speed * g.slow)
        return speed - steer, speed + steer

    def _lost_side(self) -> int:
        """Where to look for a lost line: a remembered corner, else the side it was last seen on.

        With a tie of corner votes the side evidence decides only when clear (a T seen from its
        stem lights both sides evenly and goes right, as the loops do).
        """
        if self.corner.side is not None:
            return self.corner.side
        evidence = self.side_evidence
        if self.corner.tied:
            return LEFT if evidence > TIE_EVIDENCE else RIGHT
        if abs(evidence) > 0.05:
            return LEFT if evidence > 0 else RIGHT
        return self.last_side

    def _straight_on(self, reading: LineReading) -> bool:
        """A right branch was passed while the line goes on straight, and the centre is at the branch.

        The robot has rolled the bar's lead (0.438) since the bar saw the branch, has not turned
        meanwhile (a 45° bend would have turned it) and still has a centred line ahead.
        """
        c = self.corner
        return (
            c.right_branch
            and self.travelled - c.first_at >= LINE_SENSOR_AHEAD - 0.1
            and abs(math.degrees(self.heading - c.first_heading)) < 15.0
            and not reading.right
            and abs(reading.position or 1.0) < 0.06
        )

    def _start_turn(self, side: int) -> tuple[float, float]:
        self.mode, self.turn_side, self.turn_from = Mode.TURN, side, self.heading
        self.stats["turns"] += 1
        return self._pivot(side)

    def _turned(self) -> float:
        return math.degrees(abs(self.heading - self.turn_from))

    def _found(self, reading: LineReading, min_turn: float) -> bool:
        """A pivot has found a line: under the middle elements now and in 2 of the last 3 readings."""
        return reading.centred and self.raw.centred and self._turned() >= min_turn

    def _turn(self, reading: LineReading) -> tuple[float, float]:
        if self._found(reading, self.gains.min_turn):
            return self._resume(reading)
        if self._turned() > 360.0:  # nothing around this point: roll ahead and search again
            self.stats["searches"] += 1
            self.turn_from = self.heading
            return self.gains.speed * self.gains.slow, self.gains.speed * self.gains.slow
        return self._pivot(self.turn_side)

    def _junction(self, reading: LineReading) -> tuple[float, float]:
        if self._found(reading, self.gains.junction_turn):
            return self._resume(reading)
        if self._turned() > MAX_JUNCTION_TURN:  # no branch after all: back to the line it came along
            return self._start_turn(LEFT)
        return self._pivot(RIGHT)

    def _resume(self, reading: LineReading) -> tuple[float, float]:
        """Back to following; if the line is lost again at once, keep turning the same way."""
        self.last_side = RIGHT if self.mode is Mode.JUNCTION else self.turn_side
        self.side_evidence = 0.0
        self.mode = Mode.FOLLOW
        self.corner.clear()
        self.last_error = reading.position or 0.0
        return self._follow(reading)

    def _pivot(self, side: int) -> tuple[float, float]:
        p = self.gains.pivot
        return (-p * side, p * side)

    # --- dead reckoning --------------------------------------------------------------------

    def _dead_reckon(self, left: float, right: float) -> None:
        """Predict this cycle's move from the command, with the noise-free motor model (§3.2–3.3)."""
        left, right = (max(-MAX_POWER, min(MAX_POWER, v)) for v in (left, right))
        self.out = [0.5 * left + 0.5 * self.out[0], 0.5 * right + 0.5 * self.out[1]]
        self.travelled += abs(self.out[0] + self.out[1]) / 2.0
        self.heading += self.out[1] - self.out[0]


def make_policy(env: Any = None, **kwargs: Any) -> LineFollower:
    """The line-following C1 baseline for ``env`` (a policy registry entry point)."""
    return LineFollower(env, **kwargs)
