"""The one selection rule of the tuners: lowest validation median, or minimax over maze families."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from baselines.rl.selection import choose, validation_row, worst_ratio

ROOT = Path(__file__).resolve().parents[1]


def _run(family: str, cycles: int, perfect: bool = True) -> dict[str, Any]:
    return {"family": family, "cycles": cycles, "finished_at_start": perfect, "map_score": 10, "map_max": 10,
            "path_score": 1.0, "collisions": 0}  # fmt: skip


def _row(label: str, per_family: dict[str, list[int]], imperfect: int = 0) -> dict[str, Any]:
    runs = [_run(f, c) for f, cs in per_family.items() for c in cs]
    runs[:imperfect] = [dict(r, collisions=1) for r in runs[:imperfect]]
    return validation_row(label, {}, runs, lambda r: r["family"])


HAND = _row("hand", {"a": [1000, 1000, 1000], "b": [2000, 2000, 2000]})
# "fast" saves a lot on family a and loses 5 % on b; "even" saves 2 % on both
FAST = _row("fast", {"a": [800, 800, 800], "b": [2100, 2100, 2100]})
EVEN = _row("even", {"a": [980, 980, 980], "b": [1960, 1960, 1960]})


def test_median_rule_takes_the_lowest_median_and_worst_the_best_worst_family() -> None:
    rows = [HAND, FAST, EVEN]
    assert FAST["median_cycles"] < EVEN["median_cycles"]
    assert choose(rows)["label"] == "fast"
    assert choose(rows, "worst")["label"] == "even"
    assert worst_ratio(FAST, HAND) == pytest.approx(2100 / 2000) and worst_ratio(HAND, HAND) == 1.0


def test_worst_rule_keeps_the_baseline_when_every_other_set_is_slower_somewhere() -> None:
    assert choose([HAND, FAST], "worst")["label"] == "hand"


def test_only_sets_perfect_on_every_episode_are_chosen() -> None:
    broken = _row("broken", {"a": [900, 900, 900], "b": [1900, 1900, 1900]}, imperfect=1)
    assert broken["perfect"] == broken["episodes"] - 1
    assert choose([HAND, broken, EVEN], "worst")["label"] == "even"
    assert choose([HAND, broken, EVEN])["label"] == "even"


def test_unknown_rule_is_refused() -> None:
    with pytest.raises(ValueError, match="rule"):
        choose([HAND], "mean")


def test_the_families_figure_and_table(tmp_path: Path) -> None:
    from baselines.rl.plots import main

    def row(label: str, group: str, shift: int) -> dict[str, Any]:
        return {"gains_label": label, "group": group, "perfect": 1.0, "episodes": 5,
                "cycles": [2000 + k * 10 - shift for k in range(5)]}  # fmt: skip

    report = tmp_path / "report.json"  # the second set is 100 cycles faster on every episode
    rows = [row(s, g, shift) for s, shift in (("hand", 0), ("tuned", 100)) for g in ("classic", "rooms")]
    report.write_text(json.dumps({"rows": rows}), encoding="utf-8")
    out, table = tmp_path / "fig.png", tmp_path / "table.md"
    assert main([str(report), "--families", "--out", str(out), "--markdown", str(table)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    lines = table.read_text(encoding="utf-8").splitlines()
    assert [line.split(" | ")[0] for line in lines[2:]] == ["| classic", "| rooms", "| all"]
    change = f"{100 * (1920 / 2020 - 1):+.1f} %"  # medians 2020 and 1920
    assert all(f"| {change} | -100 [-100, -100] | 5/5, 5/5 |" in line for line in lines[2:4])
    assert "| 10/10, 10/10 |" in lines[4]


@pytest.mark.parametrize(
    ("flags", "named"),
    [(["--group", "x"], "--group x"), (["--group", "a=gen:spiral:1-2"], "spiral"),
     (["--group", "a=gen:rooms:1", "--group", "a=gen:rooms:2"], "--group a=gen:rooms:2")],
)  # fmt: skip
def test_bad_groups_are_one_error_line(flags: list[str], named: str) -> None:
    run = subprocess.run([sys.executable, "-m", "baselines.rl.evaluate", "hand", *flags], capture_output=True,
                         text=True, cwd=ROOT, timeout=120)  # fmt: skip
    assert run.returncode == 2 and named in run.stderr and "Traceback" not in run.stderr
