"""Maze families: every family makes valid C4 labs, the same bytes per seed, and mazes of its kind.

The kind is measured on the written lab (the simulator's ray test between cell centres,
``ciberrato_gym.mazestats``), the shipped C4 labs' statistics on their files; no number here is
taken from the generator.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from ciberrato_gym.formats import FormatError, grid_to_xml, lab_to_xml, parse_grid, parse_lab
from ciberrato_gym.mazefamilies import FAMILIES
from ciberrato_gym.mazegen import benchmark_set, generate_lab, main
from ciberrato_gym.mazesets import NAMED_C4, episode_files, resolve_mazes
from ciberrato_gym.mazestats import MazeStats, lab_passages, lab_stats, mean_stats, open_blocks, stats_distance
from ciberrato_gym.scoring.cells import CellGraph
from ciberrato_gym.scoring.reference import best_tour

SEEDS = range(12)  # a multiple of the six shipped C4 labs the official family follows in turn
CELLS = 14 * 7


def _family_stats(family: str, loops: float = 0.0) -> MazeStats:
    return mean_stats([lab_stats(generate_lab(seed, 4, loops, family)[0]) for seed in SEEDS])


@pytest.mark.parametrize("family", list(FAMILIES))
def test_every_family_makes_valid_c4_labs(family: str) -> None:
    for seed in range(8):
        lab, grid = generate_lab(seed, 4, 0.0, family)
        assert (lab.width, lab.height) == (28, 14) and [r.pos for r in lab.rows] == list(range(12, -1, -1))
        back = parse_lab(lab_to_xml(lab))
        assert back.walls == lab.walls and back.targets == lab.targets
        assert len(CellGraph(lab).steps_from((1, 5))) == CELLS, (family, seed)  # every cell reachable
        assert [(t.x, t.y) for t in lab.targets][0] == (3, 11) and len({(t.x, t.y) for t in lab.targets}) == 4
        assert [(p.x, p.y, p.dir_deg) for p in parse_grid(grid_to_xml(grid)).positions] == [(3, 11, 0)]
        tour, _ = best_tour(lab, (3, 11))
        assert sorted(tour[1:-1]) == [1, 2, 3], (family, seed)


@pytest.mark.parametrize("family", list(FAMILIES))
def test_same_seed_same_bytes_other_seed_other_maze(family: str) -> None:
    assert lab_to_xml(generate_lab(5, 4, 0.1, family)[0]) == lab_to_xml(generate_lab(5, 4, 0.1, family)[0])
    assert generate_lab(5, 4, 0.0, family)[0].rows != generate_lab(6, 4, 0.0, family)[0].rows


def test_families_differ_from_each_other_for_one_seed() -> None:
    layouts = {family: generate_lab(3, 4, 0.0, family)[0].rows for family in FAMILIES}
    assert len(set(layouts.values())) == len(FAMILIES)


def test_braided_has_loops_and_fewer_dead_ends_than_classic() -> None:
    classic, braided = _family_stats("classic"), _family_stats("braided")
    assert classic.loops == 0  # a tree
    assert braided.loops > 0 and braided.dead_end_share < classic.dead_end_share / 2


def test_sparse_has_fewer_walls() -> None:
    assert _family_stats("sparse").wall_density < _family_stats("classic", 0.15).wall_density / 1.5


def test_corridors_have_longer_straight_runs() -> None:
    assert _family_stats("corridors").mean_run > 1.5 * _family_stats("classic").mean_run


def test_rooms_have_open_rooms() -> None:
    def blocks(family: str) -> float:
        return sum(open_blocks(lab_passages(generate_lab(s, 4, 0.0, family)[0]), 14, 7) for s in SEEDS) / len(SEEDS)

    assert blocks("classic") == 0 and blocks("rooms") >= 10


def test_official_is_closer_to_the_shipped_c4_labs_than_classic() -> None:
    shipped = mean_stats([lab_stats(parse_lab(p)) for p in resolve_mazes("named")])
    assert len(resolve_mazes("named")) == len(NAMED_C4)
    official = stats_distance(_family_stats("official"), shipped)
    classic = stats_distance(_family_stats("classic", 0.15), shipped)  # the shipped benchmark's style
    assert official < classic / 1.5
    for other in ("braided", "corridors", "sparse"):
        assert official < stats_distance(_family_stats(other), shipped), other


def test_unknown_family_is_refused() -> None:
    with pytest.raises(ValueError, match="family"):
        generate_lab(1, 4, 0.0, "spiral")


def test_cli_family(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "m-lab.xml"
    assert main(["--seed", "3", "--family", "rooms", "-o", str(out)]) == 0
    assert out.read_text() == lab_to_xml(generate_lab(3, 4, 0.0, "rooms")[0])
    for bad in (["--family", "spiral"], ["--family", "rooms", "--line"]):
        with pytest.raises(SystemExit) as exit_info:
            main(["--seed", "3", "-o", str(out), *bad])
        assert exit_info.value.code == 2
    assert "--family" in capsys.readouterr().err


def test_family_sets_by_name(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("CIBERRATO_GYM_CACHE", str(tmp_path))
    labs = resolve_mazes("gen:braided:3-5")
    assert [p.name for p in labs] == ["gen-3-lab.xml", "gen-4-lab.xml", "gen-5-lab.xml"]
    assert labs[0].read_text() == lab_to_xml(generate_lab(3, 4, 0.0, "braided")[0])
    assert all(p.is_relative_to(tmp_path) for p in labs)
    episode_files(labs[0], None, None)  # grid found by name, config the C4 one, all cross-checked
    # the classic family at the benchmark's loops is the shipped test set, byte for byte
    classic = resolve_mazes("gen:classic:2000-2009")
    assert [p.read_text() for p in classic] == [p.read_text() for p in benchmark_set("test")]
    both = resolve_mazes("gen:rooms:1,gen:sparse:1-2")
    assert [p.parent.name for p in both] == ["rooms", "sparse", "sparse"]
    for bad in ("gen:spiral:1-2", "gen:rooms:5-3", "gen:rooms:x"):
        with pytest.raises(FormatError):
            resolve_mazes(bad)
