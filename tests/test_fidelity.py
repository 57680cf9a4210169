"""``python -m ciberrato_gym.fidelity``: the README's fidelity table is what the command prints now."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from conftest import REPO_DIR

from ciberrato_gym import fidelity
from ciberrato_gym.fidelity import compact_fields, default_traces_dir, main

README = REPO_DIR / "README.md"
REPO_TRACES = REPO_DIR / "reference" / "reference-traces"


@pytest.fixture(scope="module")
def printed() -> str:
    """What the documented command prints from the repository root (the repository's traces)."""
    run = subprocess.run([sys.executable, "-m", "ciberrato_gym.fidelity"], cwd=REPO_DIR,
                         capture_output=True, text=True, timeout=600)  # fmt: skip
    assert run.returncode == 0, run.stderr
    return run.stdout


def test_the_default_traces_are_the_repositorys() -> None:
    assert default_traces_dir().resolve() == REPO_TRACES.resolve()


def test_the_readme_shows_the_commands_current_output(printed: str) -> None:
    table, paragraph = printed.strip().split("\n\n")
    readme = README.read_text()
    assert "python -m ciberrato_gym.fidelity" in readme
    hint = "the README's fidelity table is stale: paste the output of `python -m ciberrato_gym.fidelity`"
    assert table in readme, hint
    assert paragraph in readme, hint


def test_every_trace_has_a_row(printed: str) -> None:
    rows = [line for line in printed.splitlines() if line.startswith("| ") and not line.startswith("| trace")]
    names = sorted(p.stem for p in REPO_TRACES.glob("*.jsonl"))
    assert [row.split(" | ")[0][2:].split(" (")[0] for row in rows] == names
    for row in rows:
        assert row.endswith("| **0** |") or "KS p ≥" in row, row


def test_a_folder_without_traces_is_one_clear_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--traces", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and str(tmp_path) in err and err.count("\n") == 1


def test_without_scipy_the_statistics_are_skipped_with_a_message(monkeypatch: pytest.MonkeyPatch) -> None:
    def no_scipy(*_: object) -> None:
        raise ModuleNotFoundError("No module named 'scipy'", name="scipy")

    monkeypatch.setattr(fidelity, "noise_statistics", no_scipy)
    noisy = sorted(REPO_TRACES.glob("*_c4noise.jsonl"))
    assert noisy
    result = fidelity.evaluate(noisy[0], fidelity.labs_dir())
    assert result.stats is None and "scipy is not installed" in (result.stats_error or "")
    assert "statistics skipped: scipy is not installed" in fidelity.markdown_table([result])


def test_compact_field_names() -> None:
    names = ["pose", "next_pose", "ir[0]", "ir[1]", "ir[2]", "ir[3]", "beacons[0]", "gps[0]", "gps[1]", "line"]
    assert compact_fields(names) == "pose, next pose, IR×4, beacons, GPS, line"
