"""``python -m ciberrato_gym.fidelity``: the fidelity tables of docs/fidelity.md are what the command prints now.

The log table's expected labs, scoring modes and cycle counts come from the reference-logs README
and its parameters file, not from the code under test.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import LOGS_DIR, REPO_DIR

from ciberrato_gym import fidelity
from ciberrato_gym.fidelity import compact_fields, default_logs_dir, default_traces_dir, main

PAGE = REPO_DIR / "docs" / "fidelity.md"  # the tables left the README for the docs site
REPO_TRACES = REPO_DIR / "reference" / "reference-traces"
REPO_LOGS = REPO_DIR / "reference" / "reference-logs"


@pytest.fixture(scope="module")
def printed() -> str:
    """What the documented command prints from the repository root (the repository's traces)."""
    run = subprocess.run([sys.executable, "-m", "ciberrato_gym.fidelity"], cwd=REPO_DIR,
                         capture_output=True, text=True, timeout=600)  # fmt: skip
    assert run.returncode == 0, run.stderr
    return run.stdout


def _blocks(printed: str) -> tuple[str, str, str]:
    """The trace table, its paragraph and the log table."""
    traces, paragraph, logs = printed.strip().split("\n\n")
    return traces, paragraph, logs


def _rows(table: str) -> list[str]:
    return table.splitlines()[2:]


def test_the_default_reference_folders_are_the_repositorys() -> None:
    assert default_traces_dir().resolve() == REPO_TRACES.resolve()
    assert default_logs_dir().resolve() == REPO_LOGS.resolve()


def test_the_fidelity_page_shows_the_commands_current_output(printed: str) -> None:
    page = PAGE.read_text()
    assert "ciberrato-gym fidelity" in page
    hint = "docs/fidelity.md's tables are stale: paste the output of `ciberrato-gym fidelity`"
    for block in _blocks(printed):
        assert block in page, hint


def test_every_trace_has_a_row(printed: str) -> None:
    rows = _rows(_blocks(printed)[0])
    names = sorted(p.stem for p in REPO_TRACES.glob("*.jsonl"))
    assert [row.split(" | ")[0][2:].split(" (")[0] for row in rows] == names
    for row in rows:
        assert row.endswith("| **0** |") or "KS p ≥" in row, row


def _logs_readme() -> dict[str, tuple[str, str]]:
    """reference-logs/README.md's table: log name -> (lab as rmi-YEAR/LAB, scoring as printed)."""
    rows = re.findall(r"^\| (\S+)\.log \| (rmi-\d{4})/(C\d)-lab\.xml, \3-grid\.xml \| ([^|]+) \|$",
                      (LOGS_DIR / "README.md").read_text(), re.MULTILINE)  # fmt: skip
    scoring = {"default (0)": "0 (default)"}
    modes = {name: mode.split(":")[0].strip() for name, _, _, mode in rows}  # "default (0): a note" → "default (0)"
    return {name: (f"{year}/{lab}", scoring.get(modes[name], modes[name])) for name, year, lab, _ in rows}


def test_every_reference_log_has_a_row_with_zero_differences(printed: str) -> None:
    """README: SimTime 600 in nonoise_600.xml, so Time 0 … 600 is 601 entries, each compared."""
    sim_time = int(re.search(r'SimTime="(\d+)"', (LOGS_DIR / "nonoise_600.xml").read_text()).group(1))
    expected = _logs_readme()
    assert sorted(expected) == sorted(p.stem for p in REPO_LOGS.glob("*.log"))
    rows = [row.strip("| ").split(" | ") for row in _rows(_blocks(printed)[2])]
    assert [row[0] for row in rows] == sorted(expected)
    for name, lab, scoring, cycles, compared, differences in rows:
        assert (lab, scoring) == expected[name]
        assert int(cycles) == sim_time + 1
        assert compared.split(", ") == ["pose", "state", "score", "arrival time", "returning time", "collisions",
                                        "collision", "visited mask"]  # fmt: skip
        assert differences == "**0**"


def _log_copy(tmp_path: Path, name: str, text: str) -> Path:
    """A log in a folder of its own, with the parameters file the log replay reads beside it."""
    shutil.copy(LOGS_DIR / "nonoise_600.xml", tmp_path / "nonoise_600.xml")
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_changed_log_entry_is_one_difference_named_by_cycle(tmp_path: Path) -> None:
    text = (LOGS_DIR / "rs-c2-2425-m0.log").read_text()
    entry = text.index('<LogInfo Time="300">')
    moved = text[:entry] + re.sub(r'<Pos X="[^"]+"', '<Pos X="99"', text[entry:], count=1)
    path = _log_copy(tmp_path, "rs-c2-2425-m0.log", moved)
    result = fidelity.evaluate_log(path, fidelity.labs_dir())
    assert (result.differences, result.passed) == (1, False)
    assert result.first is not None and result.first.startswith("t=300 ") and "'99'" in result.first
    assert "| **1** (first: t=300 " in fidelity.log_table([result])


def test_a_truncated_log_is_reported_and_fails(tmp_path: Path) -> None:
    text = (LOGS_DIR / "pc-c3-2425-m3.log").read_text()
    cut = text.index('<LogInfo Time="300">') + 40  # inside entry 300, before its robot
    result = fidelity.evaluate_log(_log_copy(tmp_path, "pc-c3-2425-m3.log", text[:cut]), fidelity.labs_dir())
    assert result.cycles == 300 and result.differences == 0 and not result.passed
    assert "truncated" in (result.error or "") and "truncated" in fidelity.log_table([result])


def test_a_folder_without_traces_is_one_clear_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--traces", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and str(tmp_path) in err and err.count("\n") == 1


def test_a_folder_without_logs_is_one_clear_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--logs", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and str(tmp_path) in err and "--logs" in err and err.count("\n") == 1


def test_a_log_not_named_as_the_readme_says_is_one_clear_error(tmp_path: Path) -> None:
    path = _log_copy(tmp_path, "mylog.log", (LOGS_DIR / "rs-c2-2425-m0.log").read_text())
    with pytest.raises(fidelity.FormatError, match="AGENT-LAB-YEAR-mMODE"):
        fidelity.evaluate_log(path, fidelity.labs_dir())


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
