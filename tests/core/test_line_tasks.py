"""The line years' tasks (spec §8.5): the C1 reward against the official live score of every line
trace, the loops of §8.5.5 from ``gym.make``, the line reference files against the official
simulator's outputs, the agent's line map writer, and the §8.5.8 script table through the tasks.

(Both env checkers, determinism and copies of every registered id are in test_registry.py.)
"""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from conftest import LABS_DIR, OUTPUTS_DIR, TRACES_DIR, file_id, shared_files

import ciberrato_gym
from ciberrato_gym.constants import MAX_POWER
from ciberrato_gym.scoring.line_control import NoLoopError
from ciberrato_gym.scoring.linemap import LineMap
from ciberrato_gym.scoring.mapfile import format_path


def _header(path: Path) -> dict:
    with path.open(encoding="utf-8") as f:
        return json.loads(f.readline())


def _records(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines()[1:] if line.strip()]


LINE_TRACES = [p for p in shared_files("reference-traces/*.jsonl") if _header(p).get("scoring") in (4, 5, 6, 7)]


def _trace_env(env_id: str, header: dict):
    return gym.make(
        f"ciberrato_gym:{env_id}",
        lab=LABS_DIR / header["lab"],
        grid=LABS_DIR / header["grid"],
        params=TRACES_DIR / header["param"],
        scoring=int(header["scoring"]),
        ir_angles=tuple(header.get("ir_angles_deg", (0, 60, -60, 180))),
        gps_offset=tuple(header["gps_offset_approx"]),
    )


def _replay(env, records: list[dict]):
    """The trace's commands as replay.py maps them: a record's ``cmd`` is applied in the step from
    ``time`` to ``time + 1``; cycles the agent skipped keep the last command. Yields (record, reward
    sum, info) after each record's step."""
    env.reset(seed=0)
    sim, total, last = env.unwrapped.sim, 0.0, np.zeros(env.action_space.shape, dtype=np.float64)
    for rec in records:
        while sim.time < int(rec["time"]):
            total += env.step(last)[1]
        last = np.zeros(env.action_space.shape, dtype=np.float64)
        last[:2] = np.asarray(rec["cmd"], dtype=np.float64) / MAX_POWER
        _, reward, _, _, info = env.step(last)
        total += reward
        yield rec, total, info


def test_the_line_traces_are_there() -> None:
    assert {_header(p)["scoring"] for p in LINE_TRACES} >= {4, 5, 7}


@pytest.mark.parametrize("trace", LINE_TRACES, ids=file_id)
def test_c1_cumulative_reward_is_the_official_live_score_at_every_cycle(trace: Path) -> None:
    """§8.5.3/8.5.4/8.5.7: the C1 task's reward is the change of the live score (any mode), so the
    cumulative reward equals the trace's ``next_score`` after every record."""
    header, records = _header(trace), _records(trace)
    env = _trace_env("CiberRato-C1-v0", header)
    assert env.unwrapped.scoring == header["scoring"]
    scores = [(rec["time"], total, info["score"], rec["next_score"]) for rec, total, info in _replay(env, records)]
    assert len(scores) == len(records) and any(expected for *_, expected in scores)
    bad = [row for row in scores if row[1] != row[3] or row[2] != row[3]]
    assert not bad, f"first mismatch (time, cumulative reward, info score, next_score): {bad[0]}"


@pytest.mark.parametrize("trace", [p for p in LINE_TRACES if _header(p)["scoring"] == 5], ids=file_id)
def test_c2_task_in_mode_5_has_the_official_live_score(trace: Path) -> None:
    env = _trace_env("CiberRato-C2-v0", _header(trace))
    mismatches = [rec["time"] for rec, _, info in _replay(env, _records(trace)) if info["score"] != rec["next_score"]]
    assert not mismatches


# §8.5.5: the loop lengths (mode 4 cells, mode 7 points) of the official line labs.
LOOPS = [
    ("rmi-2223", "C1", 116, 232),
    ("rmi-2223", "C4XL", 12, 24),
    ("rmi-2324", "C1", None, 228),
    ("rmi-2324", "C1a", None, 220),
    ("rmi-2324", "C2-min", 12, 24),
    ("rmi-2223", "C2a", None, None),
]


@pytest.mark.parametrize(("year", "name", "cells", "points"), LOOPS)
@pytest.mark.parametrize("mode", [4, 7])
def test_c1_with_scoring_4_and_7_takes_any_lab(year: str, name: str, cells, points, mode: int) -> None:
    from ciberrato_gym.resources import preset

    lab, grid, params = preset(year, name)
    env = gym.make("ciberrato_gym:CiberRato-C1-v0", lab=lab, grid=grid, params=params, scoring=mode)
    expected = cells if mode == 4 else points
    if expected is None:  # §8.5.2: no loop; the simulator hangs, the task says which lab at reset
        with pytest.raises(NoLoopError, match=rf"{name}-lab\.xml.*Lab has no Loop"):
            env.reset(seed=0)
        return
    env.reset(seed=0)
    assert env.unwrapped.official_scores()["loop_cells"] == expected


def test_c1_scoring_4_on_a_wall_maze_is_a_clear_error_at_reset() -> None:
    env = gym.make("ciberrato_gym:CiberRato-C1-v0", scoring=4)  # the 2024/25 wall maze has no lines
    with pytest.raises(NoLoopError, match=r"rmi-2425.C1-lab\.xml \(--scoring 4\).*Lab has no Loop"):
        env.reset(seed=0)


@pytest.mark.parametrize(
    ("env_id", "mode"),
    [("CiberRato-C1-2223-v0", 4), ("CiberRato-C1-2324-v0", 7), ("CiberRato-C1a-2324-v0", 7),
     ("CiberRato-C2-2223-v0", 5), ("CiberRato-C2a-2223-v0", 5), ("CiberRato-C2-2324-v0", 5),
     ("CiberRato-C2min-2324-v0", 5), ("CiberRato-C3-2223-v0", 6), ("CiberRato-C3-2324-v0", 6),
     ("CiberRato-C3min-2324-v0", 6), ("CiberRato-C4-2223-v0", 6), ("CiberRato-C4XL-2223-v0", 6),
     ("CiberRato-C4-2324-v0", 6)],
)  # fmt: skip
def test_each_line_id_runs_its_years_mode_with_the_line_sensor(env_id: str, mode: int) -> None:
    """§8.5.1's table; the line sensor is observed in every line task."""
    env = gym.make(f"ciberrato_gym:{env_id}")
    assert env.unwrapped.scoring == mode
    assert "line" in env.observation_space.spaces and env.reset(seed=0)[0]["line"].shape == (7,)


def test_c1_line_config_keeps_the_official_line_noise() -> None:
    for env_id in ("CiberRato-C1-2223-v0", "CiberRato-C1-2324-v0", "CiberRato-C1a-2324-v0"):
        assert gym.make(f"ciberrato_gym:{env_id}").unwrapped.params.line_sensor_true_prob == 0.98


def test_a_variant_of_another_challenge_is_refused() -> None:
    with pytest.raises(ValueError, match="C2a.*not a C1 challenge"):
        gym.make("ciberrato_gym:CiberRato-C1-v0", year="rmi-2223", challenge="C2a")


# The official simulator's line reference files and the task that grades against each.
OUTPUTS = [
    ("rmi-2223-C2-mapping.out", "CiberRato-C2-2223-v0", "reference_map"),
    ("rmi-2324-C2-mapping.out", "CiberRato-C2-2324-v0", "reference_map"),
    ("rmi-2324-C2-min-mapping.out", "CiberRato-C2min-2324-v0", "reference_map"),
    ("rmi-2223-C3-planning.out", "CiberRato-C3-2223-v0", "reference_planning"),
    ("rmi-2324-C3-planning.out", "CiberRato-C3-2324-v0", "reference_planning"),
    ("rmi-2324-C3-min-planning.out", "CiberRato-C3min-2324-v0", "reference_planning"),
    ("rmi-2223-C4XL-planning.out", "CiberRato-C4XL-2223-v0", "reference_planning"),
    ("rmi-2324-C3-planning.out", "CiberRato-C4-2324-v0", "reference_planning"),  # same labs (README)
]


@pytest.mark.parametrize(("name", "env_id", "which"), OUTPUTS)
def test_line_tasks_grade_against_the_official_reference_files(name: str, env_id: str, which: str) -> None:
    env = gym.make(f"ciberrato_gym:{env_id}").unwrapped
    env.reset(seed=0)
    assert getattr(env, which) == (OUTPUTS_DIR / name).read_text()


def _rebuilt(text: str) -> str:
    """The official map drawn again through the agents' writer: every character read off the file
    becomes the line between the two nodes it joins (§8.5.6), in units relative to the start node."""
    lines = text.split("\n")[:21]
    drawn, targets = LineMap.blank(), []
    drawn.mark_start()
    for row, line in enumerate(lines):
        for lx, char in enumerate(line):
            x, y = lx - 24, 20 - row - 10
            ends = {"-": ((-1, 0), (1, 0)), "|": ((0, -1), (0, 1)), "/": ((-1, -1), (1, 1)), "\\": ((-1, 1), (1, -1))}
            if char in ends:
                (ax, ay), (bx, by) = ends[char]
                drawn.mark_line((x + ax, y + ay), (x + bx, y + by))
            elif char.isdigit():
                targets.append((int(char), (x, y)))
    for target, node in targets:
        drawn.mark_target(target, node)
    return drawn.to_text()


@pytest.mark.parametrize("output", shared_files("reference-outputs/rmi-2[23]*.out"), ids=file_id)
def test_the_line_map_writer_redraws_every_official_line_map(output: Path) -> None:
    text = output.read_text()
    assert _rebuilt(text) == "".join(line + "\n" for line in text.split("\n")[:21])


def test_the_line_map_writer_refuses_what_is_not_a_link() -> None:
    m = LineMap.blank()
    with pytest.raises(ValueError, match="not a node"):
        m.mark_line((1, 0), (3, 0))
    with pytest.raises(ValueError, match="not neighbours"):
        m.mark_line((0, 0), (4, 0))


def _finish_with(env_id: str, **submission) -> dict:
    env = gym.make(f"ciberrato_gym:{env_id}", noise_free=True)
    env.reset(seed=0)
    env.unwrapped.submit(**submission)
    _, _, terminated, _, info = env.step(np.array([0.0, 0.0, 1.0], dtype=np.float32))
    assert terminated
    return info["official"]


def test_c4_line_map_submitted_as_the_reference_scores_the_maximum() -> None:
    official = _finish_with("CiberRato-C4XL-2223-v0", map_text=_rebuilt((OUTPUTS_DIR / "rmi-2223-C4XL-planning.out")
                                                                        .read_text()))  # fmt: skip
    assert official["script"] == "2223" and official["map_score"] == official["map_max"] > 0


# §8.5.8's verified table (REF = rmi-2324-C3-min-planning.out), as node lists in units.
TABLE = [
    ([(0, 0), (0, -2), (2, -2), (4, -2), (4, 0), (4, 2), (6, 2), (6, 0), (4, 0), (2, 0), (0, 0)], 1, 1, 1),
    ([(0, 0), (1, 0), (2, 0), (4, 0), (4, -2), (2, -2), (0, -2), (0, 0)], 0.666667, 1.33333, 0.666667),
    ([(0, 0), (0, 0), (0, -2), (2, -2), (0, -2), (0, 0)], 0.666667, 2.16667, 0.666667),
    ([(0, 0), (2, 0), (2, 0), (0, 0)], 0, 0, 0),
    ([(0, 0), (0, -2), (4, -2), (4, 0), (2, 0), (0, 0)], 0.333333, 1, 0.333333),
    ([(0, 0)], 0.333333, None, 0),
]


@pytest.mark.parametrize(("nodes", "s2223", "s2309", "s2311"), TABLE)
def test_c3_line_path_is_graded_with_the_years_script(nodes, s2223, s2309, s2311) -> None:
    """The C3-min task of 2023/24 grades with 2311 by default; ``script=`` picks another version."""
    path = format_path(nodes, scale=1)
    for script, expected in ((None, s2311), ("2223", s2223), ("2309", s2309)):
        env_id = "CiberRato-C3min-2324-v0"
        env = gym.make(f"ciberrato_gym:{env_id}", noise_free=True, **({} if script is None else {"script": script}))
        env.reset(seed=0)
        env.unwrapped.submit(path_text=path)
        official = env.step(np.array([0.0, 0.0, 1.0], dtype=np.float32))[4]["official"]
        assert official["script"] == (script or "2311")
        if expected is None:  # gawk's fatal division by zero: no score line
            assert official["path_score"] == 0 and official["path_error"]
        else:
            assert official["path_score"] == pytest.approx(expected, abs=5e-6)


def test_the_default_script_is_the_years() -> None:
    """§8.5.8: 2022/23 graded with cf2ce28 ("2223"), 2023/24 (from 2023-11) with e533b73 ("2311")."""
    for year, script in (("2223", "2223"), ("2324", "2311")):
        for challenge in ("C2", "C3", "C4"):
            assert gym.make(f"ciberrato_gym:CiberRato-{challenge}-{year}-v0").unwrapped.script == script


def test_every_line_id_is_in_the_line_years_task_table() -> None:
    page = (Path(ciberrato_gym.__file__).resolve().parents[1] / "docs" / "tasks" / "line.md").read_text()
    for env_id in ciberrato_gym.ENV_SPECS:
        if "-2223-" in env_id or "-2324-" in env_id:
            assert f"`{env_id}`" in page
