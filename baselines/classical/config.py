"""``AgentConfig``: the classical agent's structural parameters (speeds, thresholds, time model, exploration).

The controller gains live in ``control.Gains``; everything else the agent's behaviour depends on
that is a choice rather than a fact of the simulator is a field here, with a documented range
(``RANGES``: what the tuner may try). The defaults are exactly the values the agent was written
with, so ``AgentConfig()`` drives exactly as before (``tests/test_rl_space.py`` checks every
field reaches the agent). Distances are in robot diameters (a cell is 2), angles in degrees,
powers as fractions of ``MAX_POWER``, speeds per cycle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from .control import TUNED_GAINS, Gains


@dataclass(frozen=True)
class AgentConfig:
    """Structural parameters of ``ClassicalAgent``; the defaults are its original constants.

    Motion:

    * ``cruise_power`` — cap on the straight runs' forward power (fraction of MAX_POWER).
    * ``distance_lead`` — the straight runs steer on the distance left minus this many times the
      distance the motors will still cover once sent 0 (their filter's tail; 0: the distance
      itself, so the P controller brakes early; 1: brake as late as the tail allows).
    * ``arrive`` — a route cell counts as reached this far before its centre.
    * ``settled_distance``, ``settled_speed`` — before a rotation in place the robot must be this
      close to the cell centre along the run and move slower than this (units/cycle).
    * ``roll_deg`` — while rotating, start rolling forwards once the heading error is below this.
    * ``rotated_error_deg``, ``rotated_speed`` — a rotation ends when the heading error is below
      this and the rotation rate below this (rad/cycle).
    * ``quick_reverse`` — 1: a route that turns back reverses at once, wherever in the cell the
      robot is (once the cell is visited); 0: settle at the centre first.
    * ``heading_lead`` — steer on the heading the motor filter will reach: the estimate plus this
      many times the rotation still to come from the wheels' speed difference (0: the estimate;
      1: the whole tail, so a rotation brakes and hands over to driving without overshooting).
    * ``reverse_margin_deg`` — drive backwards only when that needs this much less rotation.
    * ``arc_radius``, ``arc_power``, ``arc_exit_deg`` — turns through known cells: quarter circles
      of this radius at this forward power, handing over to the straight run this close to the axis.
    * ``long_arc_radius`` — where the route runs straight on after the turn cell, arc with this
      larger radius instead (from the cell before the turn cell to the one after, at the short
      arc's outer-wheel power); not above ``arc_radius``: never.
    * ``reverse_arcs`` — 1: also arc while driving backwards (the IR sensors are symmetric, so a
      reversed run needs no rotation and its turns need none either); 0: stop and rotate.

    Estimation:

    * ``sense_ahead`` — the front and back IR sensors vote on the side they face from this far
      before the cell centre on (the along-track odometry error is in their reading, so early
      readings are less certain; earlier knowledge lets a turn start sooner).
    * ``visit_radius`` — a cell counts as visited within this distance of its centre (the ground
      sensor sees a target within 0.5).
    * ``max_correction`` — larger IR position corrections are taken as misread walls.
    * ``recal_window``, ``recal_std`` — IR recalibration: this many steady readings whose
      implied-offset standard deviation is below this.

    Decisions:

    * ``optimism`` — run length assumed past a new cell that may lead on (do not brake for it).
    * ``turn_cost`` — exploration picks the nearest cell worth visiting counting each change of
      direction on the way as this many extra cells (0: plain breadth-first nearest cell).
    * ``home_weight`` — exploration also counts a cell's distance from the start, this many times
      (< 0: far cells first, so exploration ends near home; 0: nearest cell only).
    * ``endgame_cells`` — with at most this many cells left worth visiting, visit them in the order
      of the shortest walk through all of them and home (0: never).
    * ``cycles_per_cell``, ``cycles_per_turn``, ``return_margin`` — the time model of the
      return-home check: explore a route only if it and the way home fit in the time left.
    """

    cruise_power: float = 1.0
    distance_lead: float = 0.0
    arrive: float = 0.4
    settled_distance: float = 0.3
    settled_speed: float = 0.2
    roll_deg: float = 45.0
    rotated_error_deg: float = 15.0
    rotated_speed: float = 0.3
    quick_reverse: int = 0
    heading_lead: float = 0.0
    reverse_margin_deg: float = 1.0
    arc_radius: float = 1.0
    arc_power: float = 0.1
    arc_exit_deg: float = 8.0
    long_arc_radius: float = 1.0
    reverse_arcs: int = 0
    sense_ahead: float = 0.2
    visit_radius: float = 0.3
    max_correction: float = 0.6
    recal_window: int = 4
    recal_std: float = 0.03
    optimism: float = 1.2
    turn_cost: float = 0.0
    home_weight: float = 0.0
    endgame_cells: int = 0
    cycles_per_cell: int = 16
    cycles_per_turn: int = 14
    return_margin: int = 120

    @property
    def roll_cos(self) -> float:
        return math.cos(math.radians(self.roll_deg))


@dataclass(frozen=True)
class ParamRange:
    """What the tuner may try for one parameter: [low, high], log-spaced or linear, integer or not."""

    name: str
    low: float
    high: float
    log: bool = False
    integer: bool = False


# Ranges cover the default and what stays physically sensible: full power is 1, a cell is 2 long
# (arrive/settle beyond ~1 would act in the previous cell), the wheels' maximum rotation is 0.3 rad
# per cycle, radius-1 arcs need an outer wheel at 1.5 × the forward power (0.1 saturates it).
RANGES: tuple[ParamRange, ...] = (
    ParamRange("cruise_power", 0.6, 1.0),
    ParamRange("distance_lead", 0.0, 1.5),
    ParamRange("arrive", 0.1, 0.9),
    ParamRange("settled_distance", 0.05, 0.8),
    ParamRange("settled_speed", 0.01, 0.2, log=True),
    ParamRange("roll_deg", 10.0, 90.0),
    ParamRange("rotated_error_deg", 3.0, 45.0, log=True),
    ParamRange("rotated_speed", 0.02, 0.3, log=True),
    ParamRange("quick_reverse", 0, 1, integer=True),
    ParamRange("heading_lead", 0.0, 1.5),
    ParamRange("reverse_margin_deg", 0.0, 60.0),
    ParamRange("arc_radius", 0.7, 1.2),
    ParamRange("arc_power", 0.05, 0.12),
    ParamRange("arc_exit_deg", 2.0, 30.0, log=True),
    ParamRange("long_arc_radius", 1.0, 1.7),
    ParamRange("reverse_arcs", 0, 1, integer=True),
    ParamRange("sense_ahead", 0.2, 0.45),
    ParamRange("visit_radius", 0.1, 0.45),
    ParamRange("max_correction", 0.05, 1.0),
    ParamRange("recal_window", 2, 8, integer=True),
    ParamRange("recal_std", 0.01, 0.1, log=True),
    ParamRange("optimism", 0.0, 3.0),
    ParamRange("turn_cost", 0.0, 4.0),
    ParamRange("home_weight", -1.0, 1.0),
    ParamRange("endgame_cells", 0, 6, integer=True),
    ParamRange("cycles_per_cell", 8, 24, integer=True),
    ParamRange("cycles_per_turn", 4, 30, integer=True),
    ParamRange("return_margin", 0, 400, integer=True),
)
CONFIG_NAMES: tuple[str, ...] = tuple(f.name for f in fields(AgentConfig))
assert tuple(r.name for r in RANGES) == CONFIG_NAMES, "every AgentConfig field needs a range"


def hand_set() -> tuple[Gains, AgentConfig]:
    """The students' hand gains with the agent's original structure."""
    return Gains(), AgentConfig()


# The racing campaign's set at 370 episodes (seed 0, warm-started from the sensitivity sweep:
# baselines/rl/results/v2/warm-370-s0/best.json, docs/tuning.md); unlisted fields keep their defaults.
RACING_370_SET = (
    Gains(
        kp=1.0235373480236127,
        kd=0.03131105899388191,
        kpss=0.06754972428002451,
        kdss=0.03177428235723422,
        kps=0.005501034422627786,
        kds=1.7070635126834335e-05,
        kpr=0.0034448311621673848,
        kdr=0.0002633064538740174,
    ),
    AgentConfig(
        arrive=0.23679668893117095,
        settled_distance=0.280319991462271,
        roll_deg=62.02511211513371,
        rotated_error_deg=6.810492703546759,
        rotated_speed=0.29615022978153444,
        reverse_margin_deg=27.134788867075077,
        arc_radius=0.9215109317663599,
        arc_power=0.10638123587304582,
        arc_exit_deg=4.315755928377974,
        visit_radius=0.32710357783675637,
        recal_window=3,
        recal_std=0.019538055727617375,
    ),
)
# The racing campaign's set at 1110 episodes (seed 0, warm-started from the sensitivity sweep:
# baselines/rl/results/v2/warm-1110-s0/best.json, docs/tuning.md): ``--gains tuned``.
TUNED_SET = (
    Gains(
        kp=1.2138977926322165,
        kd=0.018333277080137454,
        kpss=0.04476653969160465,
        kdss=0.02878117306685961,
        kps=0.0050371718441961704,
        kds=2.2846902624394134e-05,
        kpr=0.0030212542613591797,
        kdr=0.0005742320881157421,
    ),
    AgentConfig(
        arrive=0.22935415863395406,
        settled_distance=0.2492631159788016,
        roll_deg=54.80141223558839,
        rotated_error_deg=6.163647955480275,
        reverse_margin_deg=22.95608657842593,
        arc_radius=0.9329551787339161,
        arc_power=0.10277161458962479,
        arc_exit_deg=3.803211953016171,
        visit_radius=0.304180040837316,
        recal_window=3,
        recal_std=0.017609472197673337,
    ),
)
# PPO's best sample over the same space (budget 370, 3 episodes per step, seed 0:
# baselines/rl/results/v2/ppo-370-s0/best.json): better on the test mazes, worse on the named C4 mazes.
PPO_SPACE_SET = (
    Gains(
        kp=0.2125922468690961,
        kd=0.016135479004012663,
        kpss=0.05283768154158648,
        kdss=0.011305128599332626,
        kps=0.0054841044396325,
        kds=2.279147921133937e-05,
        kpr=0.002920308460268048,
        kdr=0.0020864112575186256,
    ),
    AgentConfig(
        arrive=0.3808746181428433,
        settled_distance=0.37413427531719207,
        roll_deg=59.940836280584335,
        rotated_error_deg=17.671377703252695,
        reverse_margin_deg=25.319569885730743,
        arc_radius=1.1072513699531554,
        arc_power=0.10971529483795166,
        arc_exit_deg=7.175305275522774,
        visit_radius=0.33001280575990677,
        max_correction=0.5703300096094608,
        recal_std=0.06338779759950476,
        optimism=0.683111035823822,
        turn_cost=0.13170406222343445,
        cycles_per_cell=19,
        cycles_per_turn=8,
        return_margin=78,
    ),
)
# Named (gains, structure) sets for ``--gains`` of the runner: "hand", "tuned" (racing, 1110 episodes),
# "racing-370", "ppo-space" and "tuned-gains" (the earlier gains-only SAC set with the original structure).
PARAMETER_SETS: dict[str, tuple[Gains, AgentConfig]] = {
    "hand": hand_set(),
    "tuned": TUNED_SET,
    "racing-370": RACING_370_SET,
    "tuned-gains": (TUNED_GAINS, AgentConfig()),
    "ppo-space": PPO_SPACE_SET,
}
