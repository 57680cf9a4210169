"""Trace replay, the fidelity contract: ``python -m ciberrato_gym.replay TRACE.jsonl``.

Builds the world from the trace header (lab and grid relative to ``--labs``, param relative to
the trace's folder, IR angles), replays the recorded commands open-loop from the start pose
and writes a trace of the same format with this simulator's poses, measures and collision
counts. ``--check`` compares: for noise-free parameters every field must agree within the
tolerances of the reference-traces README; with noise on, the statistics must (IR and compass
errors at rest, motor noise from per-cycle displacement), by Kolmogorov–Smirnov tests.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .cli import keep_old_spelling
from .constants import GLIBC_DEFAULT_GPS_OFFSET
from .formats import FormatError, Grid, Lab, SimParams, parse_grid, parse_lab, parse_params
from .formats.xmlio import fmt_g
from .helptext import description
from .logread import SimLog
from .physics import Action, Simulator
from .physics.robot import Robot, RobotState
from .trace import Comparison, Trace, angle_boundary_raw, compare_records, read_trace, sig6, write_trace

_DEG = 180.0 / math.pi


@dataclass
class Setup:
    lab: Lab
    grid: Grid
    params: SimParams
    ir_angles_deg: tuple[float, ...]
    gps_offset: tuple[float, float]

    @property
    def noisy(self) -> bool:
        p = self.params
        return any((p.motors_noise, p.obstacle_noise, p.compass_noise, p.beacon_noise, p.gps_lin_noise))


def load_setup(trace: Trace, trace_path: Path, labs: Path) -> Setup:
    h = trace.header
    lab = parse_lab(labs / h["lab"])
    grid = parse_grid(labs / h["grid"])
    params = parse_params(trace_path.parent / h["param"]) if h.get("param") else SimParams()
    angles = tuple(float(a) for a in h.get("ir_angles_deg", (0, 60, -60, 180)))
    offset = h.get("gps_offset_approx")
    gps_offset = (float(offset[0]), float(offset[1])) if offset else GLIBC_DEFAULT_GPS_OFFSET
    return Setup(lab, grid, params, angles, gps_offset)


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
    raw: dict[str, Any] = {"ir": [1.0 / d if d > 0.01 else 100.0 for d in r.ir_distance]}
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

    With ``scoring`` in the header, the mode's live score runs too (§8) and each record gets
    ``next_score``, the signed score after the move that applied its command.
    """
    scoring = trace.header.get("scoring")
    scorer = None
    if scoring is not None:
        from .scoring.live import make_scorer

        scorer = make_scorer(int(scoring), setup.lab, setup.params)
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


# --- official logs ---------------------------------------------------------------------------

LOG_FIELDS = ("pos", "state", "score", "arrival_time", "returning_time", "collisions", "collision", "visited_mask")


def _log_record(robot: Robot, state: RobotState) -> dict[str, Any]:
    """One robot as the log prints it: %g pose (Dir = rad·180/π), unsigned score (§10)."""
    s = robot.score
    return {
        "pos": (fmt_g(robot.x), fmt_g(robot.y), fmt_g(robot.theta * 180 / math.pi)),
        "state": state.value,
        "score": s.unsigned,
        "arrival_time": s.arrival_time,
        "returning_time": s.returning_time,
        "collisions": s.collisions,
        "collision": s.collision,
        "visited_mask": s.visited_mask,
        "line": robot.line,
    }


def replay_log(log: SimLog, lab: Lab, grid: Grid, params: SimParams, scoring: int) -> list[dict[int, dict[str, Any]]]:
    """Feed a log's Actions back through the core; per entry, each robot's fields as logged.

    The entry at Time t shows the robot after step t; its Action holds the inputs read at the
    start of step t+1 (every datagram of that cycle merged, §2.2, §10), so it is queued for the
    next step. The entry at SimTime is written before the robots' final state change, so its
    state is the one the robot had during that step.
    """
    from .scoring.live import make_scorer

    sim = Simulator(lab, grid, params, seed=0, scorer=make_scorer(scoring, lab, params, grid=grid))
    for robot in log.entries[0][1] if log.entries else []:
        sim.add_robot(robot.name, robot.id)
    sim.start()
    out: list[dict[int, dict[str, Any]]] = []
    before: dict[int, RobotState] = {}
    for t, robots in log.entries:
        while sim.time < t and not sim.finished:
            before = {r.id: r.state for r in sim.robots.values()}
            sim.step()
        final = sim.finished and t == sim.time
        out.append({r.id: _log_record(r, before.get(r.id, r.state) if final else r.state) for r in sim.robots.values()})
        for logged in robots:
            if logged.action is not None:
                sim.queue_action(logged.id, logged.action)
    return out


def compare_log(log: SimLog, ours: list[dict[int, dict[str, Any]]], fields: tuple[str, ...] = LOG_FIELDS) -> Comparison:
    """Count, per field, the entries where the replay differs from the log."""
    cmp = Comparison()
    for (t, robots), mine in zip(log.entries, ours):
        cmp.compared += 1
        for logged in robots:
            rec = mine.get(logged.id, {})
            for name in fields:
                value = getattr(logged, name)
                ours_value = rec.get(name)
                cmp.add(name, ours_value == value, f"t={t} robot {logged.id}: log {value!r}, replay {ours_value!r}")
    return cmp


# --- statistics for noisy traces --------------------------------------------------------------


def _rest_prefix(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The leading records at which the robot had not moved yet (sensor noise alone)."""
    first = records[0]["pose"]
    rest = []
    for rec in records:
        if rec["pose"] != first:
            break
        rest.append(rec)
    return rest


def motor_ratios(records: list[dict[str, Any]], min_output: float = 0.03) -> np.ndarray:
    """Per-wheel ν = out / (0.5·in + 0.5·out_prev), from consecutive free (collision-free) poses."""
    ratios = []
    out_prev = (0.0, 0.0)
    inputs = (0.0, 0.0)
    for rec in records:
        x, y, d = rec["pose"]
        nx, ny, nd = rec["next_pose"]
        cmd = rec["cmd"]
        inputs = (0.0, 0.0) if cmd == "finish" else tuple(max(-0.15, min(0.15, float(c))) for c in cmd)  # type: ignore[assignment]
        rot = math.radians((nd - d + 180.0) % 360.0 - 180.0)
        heading = math.radians(d)
        lin = (nx - x) * math.cos(heading) + (ny - y) * math.sin(heading)
        moved = math.hypot(nx - x, ny - y) > 0
        out = (lin - rot / 2.0, lin + rot / 2.0)
        if moved:
            for k in range(2):
                pred = 0.5 * inputs[k] + 0.5 * out_prev[k]
                if abs(pred) >= min_output:
                    ratios.append(out[k] / pred)
            out_prev = out
        else:  # a collision hides the translation: the filter state is no longer observable
            out_prev = (math.nan, math.nan)
    arr = np.array(ratios)
    return arr[np.isfinite(arr)]


def _compass_errors(records: list[dict[str, Any]]) -> np.ndarray:
    """Compass reading minus true heading, wrapped to [−180, 180) degrees."""
    return np.array([(r["measures"]["compass"] - r["pose"][2] + 180.0) % 360.0 - 180.0 for r in records])


def noise_statistics(ref: list[dict[str, Any]], ours: list[dict[str, Any]]) -> dict[str, dict[str, float]]:
    """KS tests between reference and replay: IR and compass at rest, motor noise ratios."""
    from scipy.stats import ks_2samp

    stats: dict[str, dict[str, float]] = {}
    r_rest, o_rest = _rest_prefix(ref), _rest_prefix(ours)
    n = min(len(r_rest), len(o_rest))
    for k in range(len(ref[0]["measures"]["ir"])):
        a = np.array([rec["measures"]["ir"][k] for rec in r_rest[:n]])
        b = np.array([rec["measures"]["ir"][k] for rec in o_rest[:n]])
        test = ks_2samp(a, b)
        stats[f"ir[{k}] at rest"] = {"n": n, "ref_mean": a.mean(), "ref_std": a.std(), "our_mean": b.mean(),
                                     "our_std": b.std(), "ks_p": float(test.pvalue)}  # fmt: skip
    ca, cb = _compass_errors(r_rest[:n]), _compass_errors(o_rest[:n])
    stats["compass error at rest"] = {"n": n, "ref_mean": float(ca.mean()), "ref_std": float(ca.std()),
                                      "our_mean": float(cb.mean()), "our_std": float(cb.std()),
                                      "ks_p": float(ks_2samp(ca, cb).pvalue)}  # fmt: skip
    ra, rb = motor_ratios(ref), motor_ratios(ours)
    stats["motor ratio"] = {"n": min(len(ra), len(rb)), "ref_std": float(ra.std()), "our_std": float(rb.std()),
                            "ref_mean": float(ra.mean()), "our_mean": float(rb.mean()),
                            "ks_p": float(ks_2samp(ra, rb).pvalue)}  # fmt: skip
    return stats


STAT_ALPHA = 0.001  # a KS p-value below this rejects "same distribution"


def _print_comparison(cmp: Comparison) -> None:
    print(f"compared {cmp.compared} records")
    for name, count in cmp.mismatches.items():
        note = f"   first: {cmp.first[name]}" if count else ""
        print(f"  {name:12s} {count:5d} mismatches{note}")
    print(f"total mismatches: {cmp.total}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="ciberrato-gym replay", description=description(__doc__))
    ap.add_argument("trace", type=Path, help="a ciberrato-trace/1 .jsonl file")
    ap.add_argument("--labs", type=Path, default=None,
                    help="folder the header's lab/grid paths are relative to (default: the shipped labs)")  # fmt: skip
    keep_old_spelling(ap, ap.add_argument("-o", "--out", dest="output", type=Path, metavar="FILE",
                                          help="write the replayed trace here"))  # fmt: skip
    ap.add_argument("--check", action="store_true", help="compare with the input; exit 1 beyond tolerance")
    ap.add_argument("--seed", type=int, default=0, help="noise seed, noisy parameters only (default 0)")
    args = ap.parse_args(argv)
    try:
        trace = read_trace(args.trace)
        labs = args.labs if args.labs is not None else _shipped_labs()
        setup = load_setup(trace, args.trace, labs)
    except FormatError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    ours = replay(trace, setup, args.seed)
    if args.output:
        write_trace(args.output, Trace(dict(trace.header, source="ciberrato-gym replay"),
                                       [{k: v for k, v in r.items() if k != "raw"} for r in ours]))  # fmt: skip
    if not args.check:
        return 0
    if not setup.noisy:
        cmp = compare_records(trace.records, ours)
        _print_comparison(cmp)
        return 0 if cmp.total == 0 else 1
    stats = noise_statistics(trace.records, ours)
    worst = 1.0
    for name, s in stats.items():
        print(f"  {name:22s} " + "  ".join(f"{k}={v:.4g}" for k, v in s.items()))
        worst = min(worst, s["ks_p"])
    print(f"smallest KS p-value: {worst:.4g} (alpha {STAT_ALPHA})")
    return 0 if worst >= STAT_ALPHA else 1


def _shipped_labs() -> Path:
    from .resources import labs_dir

    return labs_dir()


if __name__ == "__main__":
    from ciberrato_gym.errors import run_cli

    run_cli(main)
