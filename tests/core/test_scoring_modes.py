"""The table of scoring modes (``ciberrato_gym.scoring.modes``): one row per mode 0–7 that the
server, the tasks and ``ciberrato-gym reference`` all read, and a loop rule that is a setting,
never a guess from a file name (spec §8, §8.1)."""

from __future__ import annotations

from collections.abc import Iterator

import shutil
from dataclasses import replace
from pathlib import Path

import gymnasium as gym
import pytest
from clients.croblink_like import CRobLink
from clients.harness import serving
from conftest import LABS_DIR

from ciberrato_gym.formats import parse_grid, parse_lab, parse_params
from ciberrato_gym.resources import challenge, official_challenges
from ciberrato_gym.scoring import modes
from ciberrato_gym.scoring.cli import reference_main
from ciberrato_gym.scoring.control import c1_loop
from ciberrato_gym.server import Server, ServerConfig
from ciberrato_gym.server.cli import build_parser, config_from_args

STEPS = 120  # straight on at full power: loop cells along row 5, then the first collision (§14)
ENV_FOR_MODE = {0: "C2", 1: "C1", 2: "C2", 3: "C3", 4: "C1", 5: "C2", 6: "C3", 7: "C1"}
YEAR_FOR_MODE = {0: "rmi-2425", 1: "rmi-2425", 2: "rmi-2425", 3: "rmi-2425", 4: "rmi-2223", 5: "rmi-2223",
                 6: "rmi-2223", 7: "rmi-2324"}  # fmt: skip


# --- the table -----------------------------------------------------------------------------------


def test_every_mode_has_one_row() -> None:
    assert sorted(modes.MODES) == list(range(8)) == list(modes.SCORING_MODES)
    for mode, row in modes.MODES.items():
        assert row.mode == mode
        assert callable(row.scorer)
        assert row.maps in (modes.CELLS, modes.LINES)
        assert (row.writer is None) == (row.reference is None)
    # §7.4: 2 and 5 write mapping.out, 3 and 6 planning.out, the others nothing; §8.5.6 line maps in 4-7
    assert {m: r.reference for m, r in modes.MODES.items() if r.reference} == {
        2: "mapping.out", 3: "planning.out", 5: "mapping.out", 6: "planning.out"}  # fmt: skip
    assert [m for m, r in modes.MODES.items() if r.maps == modes.LINES] == [4, 5, 6, 7]
    assert [m for m, r in modes.MODES.items() if r.loop is not None] == [1, 4, 7]  # §8.1, §8.5.3, §8.5.4
    assert modes.MODES[1].loop_order == "2425"  # [I] since 2024-09: straight, right, left (§8.1)
    with pytest.raises(ValueError, match="--scoring 8"):
        modes.scoring_mode(8)


def _lab_files(mode: int) -> tuple[Path, Path, Path]:
    return challenge(YEAR_FOR_MODE[mode], ENV_FOR_MODE[mode]).paths()


@pytest.fixture
def recorded(monkeypatch: pytest.MonkeyPatch) -> Iterator[dict[int, list[object]]]:
    """Every row's factory wrapped to note the scorers it builds, every writer to write a marker,
    and every default script a version no year uses by default (2309). The reference texts are
    cached for the table as it is: the cache is emptied for the patched table and after it."""
    modes.reference_text.cache_clear()
    made: dict[int, list[object]] = {m: [] for m in modes.MODES}
    for mode, row in list(modes.MODES.items()):

        def factory(lab, params, world, loop_order, _row=row, _made=made[mode]):  # type: ignore[no-untyped-def]
            scorer = _row.scorer(lab, params, world, loop_order)
            _made.append(scorer)
            return scorer

        writer = None if row.writer is None else (lambda lab, start, _m=mode: f"from the table, mode {_m}\n")
        monkeypatch.setitem(modes.MODES, mode, replace(row, scorer=factory, writer=writer, script="2309"))
    yield made
    modes.reference_text.cache_clear()


@pytest.mark.parametrize("mode", range(8))
def test_server_tasks_and_reference_read_the_table(mode: int, recorded, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    lab_file, grid_file, param_file = _lab_files(mode)
    lab, grid, params = parse_lab(lab_file), parse_grid(grid_file), parse_params(param_file)
    server = Server(ServerConfig(lab, grid, params, port=0, quiet=True, workdir=tmp_path, scoring=mode))
    try:
        assert server.sim.scorer is recorded[mode][-1]
        marker = f"from the table, mode {mode}\n"
        if modes.MODES[mode].writer is not None:
            assert server.session._slot1_reference == (modes.MODES[mode].reference, marker)
    finally:
        server.close()
    env = gym.make(f"ciberrato_gym:CiberRato-{ENV_FOR_MODE[mode]}-v0", year=YEAR_FOR_MODE[mode], scoring=mode)
    env.reset(seed=0)
    assert env.unwrapped.sim.scorer is recorded[mode][-1]
    if YEAR_FOR_MODE[mode] == "rmi-2425":  # a year with no script of its own grades with the row's
        assert env.unwrapped.script == "2309"
    if mode in (2, 5):  # the tasks' reference files are the table's too
        assert env.unwrapped.reference_map == marker
    env.close()
    out = tmp_path / "ref.out"
    argv = ["--lab", str(lab_file), "--grid", str(grid_file), "--scoring", str(mode), "-o", str(out)]
    if modes.MODES[mode].writer is None:
        assert reference_main(argv) == 2
    else:
        assert reference_main(argv) == 0 and out.read_text() == marker


# --- the loop order is a setting ---------------------------------------------------------------


@pytest.fixture
def c1_in_a_2122_folder(tmp_path: Path) -> tuple[Path, Path, Path]:
    """The 2024/25 C1 files copied to a folder whose name says 2122 (issue 20's reproduction)."""
    folder = tmp_path / "x-2122"
    folder.mkdir()
    files = [folder / name for name in ("C1-lab.xml", "C1-grid.xml", "C1-config.xml")]
    for name, target in zip(("C1-lab.xml", "C1-grid.xml", "C1-config.xml"), files):
        shutil.copy(LABS_DIR / "rmi-2425" / name, target)
    return files[0], files[1], files[2]


def _served_scores(cfg: ServerConfig) -> tuple[dict[int, int], list[tuple[int, int]]]:
    scores: dict[int, int] = {}
    with serving(cfg) as (server, thread):
        client = CRobLink("c1", 0, port=server.port)
        while (m := client.readSensors()).time < STEPS:
            scores[m.time] = int(m.score["Score"])
            client.driveMotors(0.15, 0.15)
        scores[m.time] = int(m.score["Score"])
        client.close()
        thread.join(10)
        loop = server.sim.scorer.loop_for((cfg.grid.positions[0].x, cfg.grid.positions[0].y))  # type: ignore[union-attr]
    return scores, loop


def test_serve_and_gym_make_agree_on_a_c1_lab_in_a_2122_folder(c1_in_a_2122_folder, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    lab_file, grid_file, param_file = c1_in_a_2122_folder
    params = parse_params(param_file).without_noise()
    params = params.replace(lab=str(lab_file), grid=str(grid_file), score_sensor=True, sim_time=STEPS)
    lab, grid = parse_lab(lab_file), parse_grid(grid_file)
    cfg = ServerConfig(lab, grid, params, port=0, quiet=True, workdir=tmp_path, seed=1, scoring=1, sync=True,
                       autostart=True, exit_on_finish=True, grace_s=0.0)  # fmt: skip
    served, served_loop = _served_scores(cfg)

    env = gym.make("ciberrato_gym:CiberRato-C1-v0", lab=str(lab_file), grid=str(grid_file), params=params)
    env.reset(seed=1)
    stepped = {0: env.unwrapped.robot.score.score}
    for t in range(1, STEPS + 1):
        stepped[t] = env.step([1.0, 1.0])[4]["score"]
    env_loop = env.unwrapped.sim.scorer.loop_for(env.unwrapped.start_xy)
    env.close()

    start = (grid.positions[0].x, grid.positions[0].y)
    assert served_loop == env_loop == c1_loop(lab, start, "2425")  # the mode's rule, whatever the folder says
    assert served == stepped
    assert len(set(served.values())) > 3  # loop cells paid, then the collision penalty (§8.1 [V])


def test_the_loop_order_comes_from_the_setting_and_the_challenge(c1_in_a_2122_folder) -> None:  # type: ignore[no-untyped-def]
    lab_file, grid_file, param_file = c1_in_a_2122_folder
    args = build_parser().parse_args(["--lab", str(lab_file), "--grid", str(grid_file), "--param", str(param_file),
                                      "--scoring", "1"])  # fmt: skip
    assert config_from_args(args).loop_order is None  # own files: the mode's default
    args = build_parser().parse_args(["--challenge", "C1", "--year", "rmi-2122"])
    assert config_from_args(args).loop_order == "2122" == challenge("rmi-2122", "C1").loop_order
    args = build_parser().parse_args(["--challenge", "C1", "--year", "rmi-2122", "--loop-order", "2425"])
    assert config_from_args(args).loop_order == "2425"
    # The official challenges: only 2021/22's C1 turned right first (§8.1).
    assert {c.key for c in official_challenges().values() if c.loop_order} == {"rmi-2122-C1"}
    env = gym.make("ciberrato_gym:CiberRato-C1-v0", year="rmi-2122")
    assert env.unwrapped.loop_order == "2122"
    env.close()
    env = gym.make("ciberrato_gym:CiberRato-C1-v0", lab=str(lab_file), grid=str(grid_file), params=str(param_file))
    assert env.unwrapped.loop_order == "2425"
    env.close()


def test_variants_name_their_base_challenge() -> None:
    from ciberrato_gym.envs.tasks import challenge_base as tasks_base
    from ciberrato_gym.resources import challenge_base

    assert tasks_base is challenge_base
    got = {c.key: c.base for c in official_challenges().values() if c.base != c.name}
    assert got == {
        "rmi-2122-C2-min": "C2", "rmi-2122-C3-2": "C3", "rmi-2122-C3-min": "C3", "rmi-2223-C2a": "C2",
        "rmi-2223-C4XL": "C4", "rmi-2324-C1a": "C1", "rmi-2324-C2-min": "C2", "rmi-2324-C3-min": "C3",
    }  # fmt: skip
