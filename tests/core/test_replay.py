"""Trace replay against the real simulator's reference traces (reference-traces/README.md)."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys

import pytest
from conftest import LABS_DIR, TRACES_DIR, shared_files

from ciberrato_gym.replay import main
from ciberrato_gym.trace import TRACE_FORMAT, read_trace

NOISE_FREE = shared_files("reference-traces/*_nonoise.jsonl")
NOISY = shared_files("reference-traces/*_c4noise.jsonl")
LINE = [p for p in NOISE_FREE if p.name.startswith(("c1-2223", "c1-2324", "c2-2324"))]  # the line labs
SCORED = {"c1-2223_lfs4a_nonoise.jsonl": 4, "c1-2324_lfs7a_nonoise.jsonl": 7, "c2-2324_lfs5a_nonoise.jsonl": 5}


def check(path, *extra):
    return main([str(path), "--labs", str(LABS_DIR), "--check", *extra])


def copy_trace(src, dst_dir, edit=None):
    """A copy of ``src`` with its params beside it (header paths stay valid), with ``edit(records)``."""
    lines = [json.loads(line) for line in src.read_text().splitlines() if line.strip()]
    header, records = lines[0], lines[1:]
    param = dst_dir / header["param"]  # the header's relative path, from the copy's folder
    param.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(TRACES_DIR / header["param"], param)  # every reference trace names one of its params
    if edit is not None:
        edit(records)
    dst = dst_dir / src.name
    dst.write_text("".join(json.dumps(row) + "\n" for row in [header, *records]))
    return dst


def test_the_reference_traces_are_present():
    assert len(NOISE_FREE) == 10 and len(NOISY) == 1  # 5 cell-lab and 5 line-lab noise-free runs
    assert len(LINE) == 5
    assert {p.name: read_trace(p).header.get("scoring") for p in LINE if "scoring" in read_trace(p).header} == SCORED


@pytest.mark.parametrize("path", NOISE_FREE, ids=lambda p: p.name)
def test_noise_free_trace_replays_with_zero_mismatches(path, capsys):
    assert check(path) == 0
    out = capsys.readouterr().out
    assert "total mismatches: 0" in out
    compared = int(out.split("compared ")[1].split()[0])
    assert compared == len(read_trace(path).records) > 300


def _mismatch_lines(out: str) -> dict[str, int]:
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"^  (\S+)\s+(\d+) mismatches", out, re.M)}


@pytest.mark.parametrize("path", LINE, ids=lambda p: p.name)
def test_line_traces_compare_the_line_sensor_and_the_live_score(path, capsys):
    """Replay compares `measures.line` in every line trace and `next_score` where the header
    has `scoring` (reference-traces/README.md), with zero mismatches."""
    assert check(path) == 0
    fields = _mismatch_lines(capsys.readouterr().out)
    assert fields["line"] == 0
    assert ("next_score" in fields) == (path.name in SCORED)
    assert sum(fields.values()) == 0


def flip_line(records):
    line = records[100]["measures"]["line"]
    records[100]["measures"]["line"] = ("1" if line[3] == "0" else "0").join((line[:3], line[4:]))


def bump_score(records):
    records[200]["next_score"] += 10


@pytest.mark.parametrize("edit", [flip_line, bump_score], ids=lambda f: f.__name__)
def test_doctored_line_trace_fails_the_check(edit, tmp_path, capsys):
    scored = next(p for p in LINE if p.name in SCORED)
    assert check(copy_trace(scored, tmp_path, edit)) == 1
    out = capsys.readouterr().out
    assert "total mismatches: 1" in out
    assert _mismatch_lines(out)["line" if edit is flip_line else "next_score"] == 1


@pytest.mark.parametrize("path", NOISY, ids=lambda p: p.name)
def test_noisy_trace_passes_the_statistics(path, capsys):
    assert check(path, "--seed", "1") == 0
    out = capsys.readouterr().out
    for name in ("ir[0] at rest", "compass error at rest", "motor ratio"):
        assert name in out


@pytest.mark.parametrize("path", NOISE_FREE[:1] + NOISY, ids=lambda p: p.name)
def test_output_trace_rereads_as_the_same_format(path, tmp_path):
    out = tmp_path / "replayed.jsonl"
    assert main([str(path), "--labs", str(LABS_DIR), "-o", str(out)]) == 0
    ref, ours = read_trace(path), read_trace(out)
    assert ours.header["format"] == TRACE_FORMAT
    assert (ours.header["lab"], ours.header["grid"]) == (ref.header["lab"], ref.header["grid"])
    assert [r["time"] for r in ours.records] == [r["time"] for r in ref.records]
    assert [r["cmd"] for r in ours.records] == [r["cmd"] for r in ref.records]
    for rec in ours.records:
        assert {"time", "pose", "measures", "cmd", "next_pose", "collisions"} <= rec.keys()
        assert "raw" not in rec


def test_replayed_noise_free_output_checks_against_itself(tmp_path):
    src = NOISE_FREE[0]
    out = tmp_path / "replayed.jsonl"
    assert main([str(src), "--labs", str(LABS_DIR), "-o", str(out)]) == 0
    again = tmp_path / "again"
    again.mkdir()
    assert check(copy_trace(out, again)) == 0


def shift_pose(records):
    records[50]["next_pose"][0] += 0.01  # 10x the tolerance of 1e-3


def change_ir(records):
    records[80]["measures"]["ir"][0] = round(records[80]["measures"]["ir"][0] + 0.5, 1)


def flip_collision(records):
    records[10]["measures"]["collision"] = not records[10]["measures"]["collision"]


@pytest.mark.parametrize("edit", [shift_pose, change_ir, flip_collision], ids=lambda f: f.__name__)
def test_doctored_trace_fails_the_check(edit, tmp_path, capsys):
    doctored = copy_trace(NOISE_FREE[0], tmp_path, edit)
    assert check(doctored) == 1
    assert "total mismatches: 1" in capsys.readouterr().out


def test_unmodified_copy_passes_so_the_doctoring_is_what_fails(tmp_path):
    assert check(copy_trace(NOISE_FREE[0], tmp_path)) == 0


def test_module_entry_point_exits_non_zero_on_a_doctored_trace(tmp_path):
    doctored = copy_trace(NOISE_FREE[-1], tmp_path, shift_pose)
    cmd = [sys.executable, "-m", "ciberrato_gym.replay", str(doctored), "--labs", str(LABS_DIR), "--check"]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert result.returncode == 1
    assert "next_pose" in result.stdout


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        ('{"format": "ciberrato-trace/1", "lab": "a", "grid": "b"}\n{"time": 1, "pose": [3, 11\n', ":2"),
        ('{"lab": "a", "grid": "b"}\n', "format"),
        ('{"format": "ciberrato-trace/1", "grid": "b"}\n', "lab"),
        ('{"format": "ciberrato-trace/1", "lab": "a", "grid": "b"}\n{"time": 1, "cmd": [0, 0]}\n', "pose"),
    ],
    ids=["bad-json-line", "no-format", "no-lab", "record-without-pose"],
)
def test_malformed_trace_gives_a_clear_error_naming_the_file(content, expected, tmp_path, capsys):
    bad = tmp_path / "broken.jsonl"
    bad.write_text(content)
    assert main([str(bad), "--check"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "broken.jsonl" in err and expected in err


def test_missing_trace_file_gives_a_clear_error(tmp_path, capsys):
    assert main([str(tmp_path / "absent.jsonl"), "--check"]) == 2
    assert "absent.jsonl" in capsys.readouterr().err
