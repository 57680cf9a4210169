"""Generated mazes: valid official Row labs, connected, deterministic; the shipped sets."""

from __future__ import annotations

from collections import deque
from pathlib import Path

import pytest

from ciberrato_gym.formats import Lab, grid_to_xml, lab_to_xml, parse_grid, parse_lab
from ciberrato_gym.mazegen import benchmark_set, generate_lab, grid_for, main, named_mazes
from ciberrato_gym.physics.world import World
from ciberrato_gym.scoring.reference import best_tour

INNER_PASSAGES = 13 * 7 + 14 * 6  # neighbouring cell pairs of a 14×7 grid


def _open_passages(lab: Lab) -> dict[tuple[int, int], list[tuple[int, int]]]:
    """Cell adjacency by the simulator's own ray test (World.reachable), independent of the scorers."""
    world = World(lab)
    graph: dict[tuple[int, int], list[tuple[int, int]]] = {(i, j): [] for i in range(14) for j in range(7)}
    for (i, j), links in graph.items():
        for other in ((i + 1, j), (i, j + 1), (i - 1, j), (i, j - 1)):
            if other in graph and world.reachable((2 * i + 1, 2 * j + 1), (2 * other[0] + 1, 2 * other[1] + 1)):
                links.append(other)
    return graph


def _reached(graph: dict[tuple[int, int], list[tuple[int, int]]]) -> set[tuple[int, int]]:
    seen = {(1, 5)}
    queue = deque(seen)
    while queue:
        for other in graph[queue.popleft()]:
            if other not in seen:
                seen.add(other)
                queue.append(other)
    return seen


@pytest.mark.parametrize("loops", [0.0, 0.15, 0.5])
def test_every_cell_is_reachable(loops: float) -> None:
    for seed in range(40):
        lab, _ = generate_lab(seed, 4, loops)
        graph = _open_passages(lab)
        assert len(_reached(graph)) == 98, (seed, loops)
        if loops == 0.0:  # a spanning tree: exactly 97 passages
            assert sum(map(len, graph.values())) // 2 == 97, seed


def test_loops_open_the_requested_share_of_tree_walls() -> None:
    lab, _ = generate_lab(7, 4, 1.0)
    assert sum(map(len, _open_passages(lab).values())) // 2 == INNER_PASSAGES
    lab, _ = generate_lab(7, 4, 0.5)
    closed_after_tree = INNER_PASSAGES - 97
    assert sum(map(len, _open_passages(lab).values())) // 2 == 97 + round(0.5 * closed_after_tree)


def test_targets_beacons_and_grid() -> None:
    for seed, k in [(1, 1), (2, 4), (3, 10)]:
        lab, grid = generate_lab(seed, k)
        assert len(lab.targets) == len(lab.beacons) == k
        assert [(t.x, t.y) for t in lab.targets] == [(b.x, b.y) for b in lab.beacons]
        assert (lab.targets[0].x, lab.targets[0].y) == (3, 11)
        assert len({(t.x, t.y) for t in lab.targets}) == k
        assert all(t.x % 2 == 1 and t.y % 2 == 1 and 0 < t.x < 28 and 0 < t.y < 14 for t in lab.targets)
        assert [b.height for b in lab.beacons] == [5.0] + [2.0] * (k - 1)
        assert {t.radius for t in lab.targets} == {1.0}
        assert [(p.x, p.y, p.dir_deg) for p in grid.positions] == [(3, 11, 0)]
        tour, _ = best_tour(lab, (3, 11))  # every target reachable, so in the tour
        assert tour[0] == tour[-1] == 0 and sorted(tour[1:-1]) == list(range(1, k))


def test_official_row_format_and_round_trip() -> None:
    lab, grid = generate_lab(11, 4, 0.2)
    assert (lab.width, lab.height) == (28, 14)
    assert [r.pos for r in lab.rows] == list(range(12, -1, -1))
    assert {len(r.pattern) for r in lab.rows} == {41}
    assert all(set(r.pattern) <= set(" |") for r in lab.rows if r.pos % 2 == 0)
    assert all(set(r.pattern) <= set(" -+") for r in lab.rows if r.pos % 2 == 1)
    back = parse_lab(lab_to_xml(lab))
    assert back.walls == lab.walls and back.targets == lab.targets and back.beacons == lab.beacons
    assert parse_grid(grid_to_xml(grid)) == grid


def test_same_seed_same_bytes_other_seed_other_maze() -> None:
    assert lab_to_xml(generate_lab(5, 4, 0.1)[0]) == lab_to_xml(generate_lab(5, 4, 0.1)[0])
    assert generate_lab(5, 4, 0.1)[0].rows != generate_lab(6, 4, 0.1)[0].rows


@pytest.mark.parametrize(("beacons", "loops"), [(0, 0.0), (11, 0.0), (4, -0.1), (4, 1.5)])
def test_bad_arguments_are_refused(beacons: int, loops: float) -> None:
    with pytest.raises(ValueError):
        generate_lab(1, beacons, loops)


def test_shipped_benchmark_set_is_what_the_generator_makes() -> None:
    train, test = benchmark_set("train"), benchmark_set("test")
    assert (len(train), len(test)) == (40, 10) and not set(train) & set(test)
    for path in train + test:
        seed = int(path.name.split("-")[1])
        lab, grid = generate_lab(seed, 4, 0.15)
        assert path.read_text() == lab_to_xml(lab), path.name
        assert grid_for(path).read_text() == grid_to_xml(grid), path.name
    with pytest.raises(ValueError, match="split"):
        benchmark_set("valid")


# The line years' challenges as the start scripts ran them (spec §8.5.1).
LINE_YEAR_MODES = {
    "rmi-2223-C1": 4, "rmi-2223-C2": 5, "rmi-2223-C2a": 5, "rmi-2223-C3": 6, "rmi-2223-C4": 6, "rmi-2223-C4XL": 6,
    "rmi-2324-C1": 7, "rmi-2324-C1a": 7, "rmi-2324-C2": 5, "rmi-2324-C2-min": 5, "rmi-2324-C3": 6,
    "rmi-2324-C3-min": 6, "rmi-2324-C4": 6,
}  # fmt: skip


def test_named_mazes_exist_with_their_grids() -> None:
    names = named_mazes()
    expected = {f"rmi-2425-C{k}" for k in range(1, 5)} | {"rmi-2122-C1", "rmi-2122-C4"}
    assert set(names) == expected | {f"seed-{k}" for k in range(1, 5)} | set(LINE_YEAR_MODES)
    for name, path in names.items():
        if name in LINE_YEAR_MODES:
            continue
        lab, grid = parse_lab(path), parse_grid(grid_for(path))
        assert lab.targets and (grid.positions[0].x, grid.positions[0].y) == (3, 11), name
    assert grid_for(names["seed-2"]) == grid_for(names["rmi-2425-C4"])
    assert grid_for(names["rmi-2122-C4"]).parent.name == "rmi-2122"


def test_the_line_years_are_named_with_their_files_and_modes() -> None:
    from ciberrato_gym.formats import parse_params
    from ciberrato_gym.resources import challenge

    names = named_mazes()
    for name, mode in LINE_YEAR_MODES.items():
        year, short = name[:8], name[9:]
        c = challenge(year, short)
        lab_path, grid_path, config_path = c.paths()
        assert names[name] == lab_path and grid_for(lab_path) == grid_path and c.scoring == mode
        lab = parse_lab(lab_path)
        assert all(w.height <= 0 for w in lab.walls[1:]), name  # painted lines only (§7.2)
        start = parse_grid(grid_path).positions[0]
        assert start.x % 2 == 0 and start.y % 2 == 0 or name == "rmi-2223-C1", name  # on the line network
        parse_params(config_path)
    # C1a and the -min labs reuse their challenge's grid (§8.5.1)
    assert grid_for(names["rmi-2324-C1a"]) == grid_for(names["rmi-2324-C1"])
    assert grid_for(names["rmi-2324-C3-min"]) == grid_for(names["rmi-2324-C3"])


def test_cli_writes_lab_and_grid(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "m-lab.xml"
    assert main(["--seed", "3", "--beacons", "3", "--loops", "0.25", "-o", str(out)]) == 0
    lab, grid = generate_lab(3, 3, 0.25)
    assert out.read_text() == lab_to_xml(lab)
    assert (tmp_path / "m-grid.xml").read_text() == grid_to_xml(grid)
    custom = tmp_path / "g.xml"
    assert main(["--seed", "3", "-o", str(tmp_path / "x.xml"), "--grid-out", str(custom)]) == 0
    assert custom.exists()
    with pytest.raises(SystemExit) as exit_info:
        main(["--seed", "3", "--beacons", "12", "-o", str(out)])
    assert exit_info.value.code == 2
    assert "beacons" in capsys.readouterr().err
