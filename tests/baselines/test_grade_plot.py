"""``ciberrato-gym grade --report ... --png``: the campaign plot (matplotlib, of the ``rl`` and
``notebooks`` extras). The grading itself and its table: tests/core/test_grade.py."""

from __future__ import annotations

import sys
from pathlib import Path

from ciberrato_gym.grade import AgentSpec, plan
from ciberrato_gym.grade.campaign import run_campaign
from ciberrato_gym.grade.cli import main

AGENTS = Path(__file__).resolve().parents[1] / "agents"


def test_the_report_plot_is_a_png(tmp_path: Path, capsys) -> None:
    runs = tmp_path / "oracle.jsonl"
    oracle = AgentSpec((sys.executable, str(AGENTS / "oracle.py")), label="oracle", timeout_s=60.0, exit_wait_s=2.0)
    run_campaign(oracle, plan("test", episodes=1)[:2], runs, jobs=2, progress=False)
    png = tmp_path / "cycles.png"
    assert main(["--report", f"perfect={runs}", "--png", str(png)]) == 0
    assert "perfect: 2 runs: 2 ok" in capsys.readouterr().out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
