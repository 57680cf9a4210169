"""``python -m baselines.rl.plots``: the held-out picture from an evaluate report, and a clear error."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
REPORT = ROOT / "baselines" / "rl" / "results" / "v3" / "heldout.json"


def test_the_heldout_figure_is_written(tmp_path: Path) -> None:
    from baselines.rl.plots import main

    out = tmp_path / "fig.png"
    assert main([str(REPORT), "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_an_unknown_set_is_one_error_line(tmp_path: Path) -> None:
    run = subprocess.run([sys.executable, "-m", "baselines.rl.plots", str(REPORT), "--out", str(tmp_path / "f.png"),
                          "--against", "nope"], capture_output=True, text=True, cwd=ROOT, timeout=60)  # fmt: skip
    assert run.returncode == 2 and "--against nope" in run.stderr and "Traceback" not in run.stderr
    assert json.loads(REPORT.read_text(encoding="utf-8"))["rows"]
