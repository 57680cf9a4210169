"""``AgentConfig``: the classical agent's structural parameters (speeds, thresholds, time model, exploration).

The controller gains live in ``control.Gains``; everything else the agent's behaviour depends on
that is a choice rather than a fact of the simulator is a field here, with a documented range
(``RANGES``: what the tuner may try). The defaults are exactly the values the agent was written
with, so ``AgentConfig()`` drives exactly as before (``tests/baselines/test_rl_space.py`` checks every
field reaches the agent). Distances are in robot diameters (a cell is 2), angles in degrees,
powers as fractions of ``MAX_POWER``, speeds per cycle.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from .control import GAIN_NAMES, Gains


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


PARAMETER_SETS_FILE = Path(__file__).with_name("parameter_sets.json")


def parameter_set(values: dict[str, Any]) -> tuple[Gains, AgentConfig]:
    """(gains, structure) from one flat dict of gain and structural field values (names never
    clash); fields it leaves out keep the hand values. Unknown names are refused."""
    unknown = set(values) - set(GAIN_NAMES) - set(CONFIG_NAMES)
    if unknown:
        expected = ", ".join(GAIN_NAMES + CONFIG_NAMES)
        raise ValueError(f"unknown parameter names {sorted(unknown)}; expected some of {expected}")
    ints = {r.name for r in RANGES if r.integer}
    gains = Gains(**{k: float(v) for k, v in values.items() if k in GAIN_NAMES})
    structure: dict[str, Any] = {k: (int(v) if k in ints else float(v)) for k, v in values.items() if k in CONFIG_NAMES}
    return gains, AgentConfig(**structure)


def load_parameter_sets(path: Path = PARAMETER_SETS_FILE) -> dict[str, tuple[Gains, AgentConfig]]:
    """The named sets of ``--gains``: ``hand`` and every entry of ``parameter_sets.json`` (each with
    what it is and the campaign result it was copied from: docs/tuning.md; ``tuned-gains`` is the
    gains-only SAC set of issue 6 with the original structure)."""
    sets = {"hand": hand_set()}
    for name, entry in json.loads(path.read_text(encoding="utf-8")).items():
        sets[name] = parameter_set(entry["values"])
    return sets


PARAMETER_SETS: dict[str, tuple[Gains, AgentConfig]] = load_parameter_sets()
