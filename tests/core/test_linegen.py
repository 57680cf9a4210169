"""Generated line labs: one closed painted line on the even-node network, decoded by the official
Row rules (§7.2) into strips that the line sensor's inside test sees; deterministic."""

from __future__ import annotations

import pytest

from ciberrato_gym.formats import lab_to_xml, parse_lab
from ciberrato_gym.linegen import generate_line_lab
from ciberrato_gym.physics.world import World

SEEDS = range(12)


def _painted(world: World, a: tuple[float, float], b: tuple[float, float]) -> bool:
    """A line runs from node a to node b: points along it (not at the nodes) are inside a strip."""
    return all(world.inside_any_polygon(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])) for t in (0.25, 0.5, 0.75))


def _network(world: World) -> dict[tuple[int, int], list[tuple[int, int]]]:
    """Which neighbouring even nodes (8 directions) are joined by a painted line."""
    nodes = [(x, y) for x in range(2, 27, 2) for y in range(2, 13, 2)]
    links: dict[tuple[int, int], list[tuple[int, int]]] = {n: [] for n in nodes}
    for x, y in nodes:
        for dx, dy in ((2, 0), (0, 2), (2, 2), (2, -2)):
            other = (x + dx, y + dy)
            if other in links and _painted(world, (x, y), other):
                links[(x, y)].append(other)
                links[other].append((x, y))
    return {n: v for n, v in links.items() if v}


@pytest.mark.parametrize("seed", SEEDS)
def test_a_line_lab_is_one_closed_line_through_the_start(seed):
    lab, grid = generate_line_lab(seed)
    lab = parse_lab(lab_to_xml(lab))  # through the official Row decoding
    assert all(w.height == 0 for w in lab.walls[1:])  # painted lines only; wall 0 is the border
    links = _network(World(lab))
    assert links and all(len(v) == 2 for v in links.values())  # every node on the line has 2 neighbours
    start = (grid.positions[0].x, grid.positions[0].y)
    assert grid.positions[0].dir_deg == 0 and (start[0] + 2, start[1]) in links[start]  # first step east
    seen, stack = {start}, [start]
    while stack:
        for other in links[stack.pop()]:
            if other not in seen:
                seen.add(other)
                stack.append(other)
    assert seen == set(links)  # one loop, not several
    for beacon, target in zip(lab.beacons, lab.targets):
        assert (beacon.x, beacon.y) == (target.x, target.y) and (beacon.x, beacon.y) in links
    assert (lab.beacons[0].x, lab.beacons[0].y) == start


def test_diagonals_are_painted_only_when_asked():
    def diagonal_count(diagonals: float) -> int:
        total = 0
        for seed in SEEDS:
            links = _network(World(parse_lab(lab_to_xml(generate_line_lab(seed, diagonals=diagonals)[0]))))
            total += sum(1 for n, v in links.items() for o in v if abs(o[0] - n[0]) == abs(o[1] - n[1]) == 2)
        return total // 2

    assert diagonal_count(0.0) == 0
    assert diagonal_count(1.0) > 0


def test_the_same_seed_gives_the_same_bytes_and_another_seed_another_lab():
    first = lab_to_xml(generate_line_lab(7)[0])
    assert first == lab_to_xml(generate_line_lab(7)[0])
    assert first != lab_to_xml(generate_line_lab(8)[0])


def test_the_line_is_the_size_asked_for():
    small = _network(World(parse_lab(lab_to_xml(generate_line_lab(1, squares=4, diagonals=0)[0]))))
    big = _network(World(parse_lab(lab_to_xml(generate_line_lab(1, squares=40, diagonals=0)[0]))))
    assert len(small) < len(big)
    assert len(small) <= 10  # the outline of 4 unit squares has at most 10 edges (the 1 x 4 bar)


@pytest.mark.parametrize(
    "kwargs", [{"beacons": 0}, {"beacons": 11}, {"squares": 0}, {"squares": 1000}, {"diagonals": 1.5}]
)
def test_bad_arguments_are_refused_by_name(kwargs):
    name = next(iter(kwargs))
    with pytest.raises(ValueError, match=name):
        generate_line_lab(0, **kwargs)


def test_generate_line_writes_a_lab_and_grid_that_parse(tmp_path):
    from ciberrato_gym.formats import parse_grid
    from ciberrato_gym.mazegen import main

    out = tmp_path / "line-lab.xml"
    assert main(["--line", "--seed", "5", "--beacons", "3", "--diagonals", "0", "-o", str(out)]) == 0
    lab = parse_lab(out.read_text())
    grid = parse_grid((tmp_path / "line-grid.xml").read_text())
    assert lab_to_xml(lab) == lab_to_xml(generate_line_lab(5, 3, diagonals=0)[0])
    assert (grid.positions[0].x, grid.positions[0].y) == (lab.beacons[0].x, lab.beacons[0].y)


@pytest.mark.parametrize("seed", SEEDS)
def test_the_official_loop_walks_follow_the_whole_line(seed):
    """Modes 4 and 7 take the generated line as their loop (§8.5.3, §8.5.4): mode 4 walks 1-unit
    cells (2 per 2-unit line, no diagonals), mode 7 0.5-unit points (4 per line, diagonals too);
    and the mode-6 planning.out can be written (every beacon is on the network, §8.5.6)."""
    from ciberrato_gym.scoring.line_control import loop_2022, loop_2023
    from ciberrato_gym.scoring.reference import reference_file

    for diagonals, walk, per_line in ((0.0, loop_2022, 2), (0.5, loop_2023, 4)):
        lab, grid = generate_line_lab(seed, diagonals=diagonals)
        lab = parse_lab(lab_to_xml(lab))
        world = World(lab)
        lines = sum(len(v) for v in _network(world).values()) // 2
        start = (grid.positions[0].x, grid.positions[0].y)
        assert len(walk(world, start)) == per_line * lines
        assert reference_file(6, lab, grid) is not None
