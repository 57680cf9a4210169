"""Replaying an official trace (``ciberrato-trace/1``, reference-traces/README.md) open-loop.

:func:`load_setup` builds the world the trace's header names (its files found by the one rule,
:func:`ciberrato_gym.trace.trace_files`); :func:`replay` applies the recorded commands from the
start pose and returns records of the trace's form with this simulator's poses, measures,
collision counts and, where the header names a ``scoring`` mode, live scores. Each record also
carries ``raw``, the unquantized readings that grant the one-quantum allowance at rounding
boundaries (:func:`ciberrato_gym.trace.compare_records`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..constants import GLIBC_DEFAULT_GPS_OFFSET
from ..formats import Grid, Lab, SimParams, parse_grid, parse_lab, parse_params
from ..physics import Action, Simulator
from ..physics.sensors import ir_ideal
from ..resources import challenge_of_lab
from ..scoring.modes import MODES
from ..trace import Trace, angle_boundary_raw, ir_angles, sig6, trace_files

_DEG = 180.0 / math.pi

# The trace reading each noise term (formats.params.NOISE_FIELDS) perturbs (§3.2, §5): a term
# whose reading the trace does not record cannot make its replay differ. GPSDirNoise perturbs
# nothing sent (the GPS Dir is never sent, §5.4); a term missing here counts wherever it acts.
_PERTURBS: dict[str, str | None] = {
    "motors_noise": "pose",
    "obstacle_noise": "ir",
    "compass_noise": "compass",
    "beacon_noise": "beacons",
    "gps_lin_noise": "gps",
    "gps_dir_noise": None,
    "line_sensor_true_prob": "line",
}


@dataclass
class Setup:
    """The world a trace ran in, and the readings its records carry."""

    lab: Lab
    grid: Grid
    params: SimParams
    ir_angles_deg: tuple[float, ...]
    gps_offset: tuple[float, float]
    loop_order: str  # the mode-1 turn order (§8.1) of the lab's official challenge, else the mode's
    recorded: frozenset[str] = frozenset({"pose"})  # "pose" and the measures any record holds

    @property
    def noisy(self) -> bool:
        """Whether a noise term of the parameters perturbs a reading the trace records."""
        return any(_PERTURBS.get(term, "pose") in self.recorded for term in self.params.noisy_terms())


def load_setup(trace: Trace, trace_path: Path, labs: Path | None = None) -> Setup:
    """The world of the trace's header; ``labs``: the folder its lab and grid are relative to
    (default: the one rule's folders, :func:`~ciberrato_gym.trace.trace_files`)."""
    h = trace.header
    label = str(trace_path)
    files = trace_files(h, trace_path, label, labs)
    lab, grid = parse_lab(files.lab), parse_grid(files.grid)
    params = parse_params(files.param) if files.param is not None else SimParams()
    offset = h.get("gps_offset_approx")
    gps_offset = (float(offset[0]), float(offset[1])) if offset else GLIBC_DEFAULT_GPS_OFFSET
    recorded = {"pose"} | {k for rec in trace.records for k, v in (rec.get("measures") or {}).items() if v is not None}
    return Setup(lab, grid, params, ir_angles(h, label), gps_offset, loop_order(files.lab), frozenset(recorded))


def loop_order(lab_file: Path) -> str:
    """The mode-1 turn order for ``lab_file``: its official challenge's (:class:`~ciberrato_gym.resources.Challenge`)
    if it is one's shipped lab, else mode 1's default (:data:`~ciberrato_gym.scoring.modes.MODES`),
    as the env takes it; never a guess from a folder's or a file's name."""
    official = challenge_of_lab(lab_file)
    order = (official.loop_order if official else None) or MODES[1].loop_order
    assert order is not None
    return order


def _action(cmd: Any) -> Action:
    if cmd == "finish":  # pClient's finish(): EndLed on, both motors 0
        return Action(left=0.0, right=0.0, end_led=True)
    left, right = cmd
    return Action(left=float(left), right=float(right))


def _pose(sim: Simulator) -> list[float]:
    r = sim.robots[1]
    return [sig6(r.x), sig6(r.y), sig6(r.theta * _DEG)]


def _observe(sim: Simulator) -> tuple[dict[str, Any], dict[str, Any]]:
    """Measures in the trace's form, plus unquantized values for the boundary allowance."""
    r = sim.robots[1]
    m = sim.measures(1)
    measures: dict[str, Any] = {"collision": m.collision, "compass": m.compass, "ground": m.ground, "ir": list(m.ir)}
    measures["line"] = m.line
    raw: dict[str, Any] = {"ir": [ir_ideal(d) for d in r.ir_distance]}
    raw["compass"] = angle_boundary_raw(r.theta * _DEG)
    if m.beacons is not None:
        measures["beacons"] = [None if b is None else float(b) for b in m.beacons]
        raw["beacons"] = [
            angle_boundary_raw((math.atan2(b.y - r.y, b.x - r.x) - r.theta) * _DEG) for b in sim.lab.beacons
        ]
    if m.gps is not None:
        measures["gps"] = list(m.gps)
        raw["gps"] = [r.x + sim.gps_offset[0], r.y + sim.gps_offset[1]]
    return measures, raw


def replay(trace: Trace, setup: Setup, seed: int | None = 0) -> list[dict[str, Any]]:
    """Replay the trace's commands open-loop; one output record per input record.

    With ``scoring`` in the header, the mode's live score runs too (§8), mode 1 in the setup's
    loop order, and each record gets ``next_score``, the signed score after the move that
    applied its command.
    """
    scoring = trace.header.get("scoring")
    scorer = None
    if scoring is not None:
        from ..scoring.live import make_scorer

        scorer = make_scorer(int(scoring), setup.lab, setup.params, order=setup.loop_order)
    sim = Simulator(setup.lab, setup.grid, setup.params, seed=seed, gps_offset=setup.gps_offset, scorer=scorer)
    sim.add_robot("replay", 1, setup.ir_angles_deg)
    sim.start()
    out: list[dict[str, Any]] = []
    for rec in trace.records:
        while sim.time < int(rec["time"]):  # commands persist over cycles the agent skipped
            sim.step()
        measures, raw = _observe(sim)
        row = {"time": sim.time, "pose": _pose(sim), "measures": measures, "cmd": rec["cmd"]}
        row["collisions"] = sim.robots[1].collisions
        sim.queue_action(1, _action(rec["cmd"]))
        sim.step()
        row["next_pose"] = _pose(sim)
        if scorer is not None:
            row["next_score"] = sim.robots[1].score.score
        row["raw"] = raw
        out.append(row)
    return out
