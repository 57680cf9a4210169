"""The replay's rules come from their one home: the noise terms of §6.1, where a trace's files
are found (reference-traces/README.md), and the mode-1 loop order of the lab's challenge (§8.1),
never from a folder's or a file's name."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from conftest import REPO_DIR

from ciberrato_gym.formats import FormatError, SimParams, parse_params
from ciberrato_gym.formats.params import NOISE_FIELDS, params_to_xml
from ciberrato_gym.replay import load_setup, main, replay
from ciberrato_gym.resources import labs_dir
from ciberrato_gym.trace import Trace, read_trace, write_trace
from ciberrato_gym.web.runs import load_run

SPEC = REPO_DIR / "docs" / "spec.md"


def _spec_section(heading: str) -> str:
    text = SPEC.read_text(encoding="utf-8")
    start = text.index(heading)
    return text[start : text.index("\n### ", start + len(heading))]


def _spec_noise_attributes() -> dict[str, str]:
    """§6.1's table: attribute → meaning, for the rows that are a noise σ or a probability."""
    rows = re.findall(r"^\| (\w+) \| ([^|]+) \|", _spec_section("### 6.1"), re.M)
    return {attr: meaning for attr, meaning in rows if "σ" in meaning or "probability" in meaning}


def _field_of(attr: str) -> str:
    """The SimParams field the parser fills from ``attr`` (the one that changes when it is set)."""
    base = SimParams()
    changed = parse_params(f'<Parameters {attr}="0.25"/>'.encode())
    names = [f for f in vars(base) if f != "source" and getattr(base, f) != getattr(changed, f)]
    assert len(names) == 1, (attr, names)
    return names[0]


def test_the_spec_lists_the_noise_terms() -> None:
    attrs = _spec_noise_attributes()
    assert {"MotorsNoise", "ObstacleNoise", "CompassNoise", "LineSensorTrueProb"} <= attrs.keys()


def test_the_noise_list_holds_every_noise_term_of_the_spec() -> None:
    spec_fields = {_field_of(attr) for attr in _spec_noise_attributes()}
    assert "line_sensor_true_prob" in spec_fields  # the term the replay once left out
    assert spec_fields == set(NOISE_FIELDS)


def test_without_noise_sets_every_spec_noise_term_to_its_noise_free_value() -> None:
    quiet = SimParams().without_noise()
    for attr, meaning in _spec_noise_attributes().items():
        # a σ of 0 adds nothing; a probability of a true reading of 1 never flips one (§5.7)
        assert getattr(quiet, _field_of(attr)) == (1.0 if "probability" in meaning else 0.0), attr
    assert quiet.noisy_terms() == ()


# --- a trace of the shipped rmi-2425 C1 lab, written by the test ---------------------------------


def _c1_trace(folder: Path, name: str, year: str = "rmi-2425", cycles: int = 130) -> Path:
    """A scoring-1 trace driving straight east from the C1 start, its noise-free params beside it."""
    folder.mkdir(parents=True, exist_ok=True)
    params = parse_params(labs_dir() / year / "C1-config.xml").without_noise()
    (folder / "params.xml").write_text(params_to_xml(params, 0))
    header = {"format": "ciberrato-trace/1", "lab": f"{year}/C1-lab.xml", "grid": f"{year}/C1-grid.xml",
              "param": "params.xml", "scoring": 1}  # fmt: skip
    records = [{"time": t, "pose": [0, 0, 0], "cmd": [0.1, 0.1]} for t in range(1, cycles + 1)]
    path = folder / name
    write_trace(path, Trace(header, records))
    return path


def _scores(path: Path, order: str | None = None) -> list[int]:
    trace = read_trace(path)
    setup = load_setup(trace, path)
    if order is not None:
        setup.loop_order = order
    return [row["next_score"] for row in replay(trace, setup)]


def test_a_mode_1_trace_scores_the_same_in_a_folder_named_2122(tmp_path: Path) -> None:
    own = _c1_trace(tmp_path / "rmi-2425", "c1-2425_straight.jsonl")
    moved = _c1_trace(tmp_path / "x-2122", "c1-2122_straight.jsonl")
    scores = _scores(own)
    assert _scores(moved) == scores
    # rmi-2425's order is straight, right, left (§8.1): its own rule, not the 2021/22 one
    assert scores == _scores(own, "2425") != _scores(own, "2122")


@pytest.mark.parametrize(("year", "folder", "order"), [("rmi-2425", "x-2122", "2425"), ("rmi-2122", "x-2425", "2122")])
def test_the_loop_order_is_the_lab_challenge_s(tmp_path: Path, year: str, folder: str, order: str) -> None:
    """§8.1: 2021/22 turned right first, 2024/25 goes straight first, whatever the folder says."""
    path = _c1_trace(tmp_path / folder, f"c1-{folder}.jsonl", year, cycles=1)
    assert load_setup(read_trace(path), path).loop_order == order


# --- which noise makes a replay noisy ----------------------------------------------------------------


@pytest.mark.parametrize(
    ("true_prob", "line", "noisy"),
    [("0.98", True, True), ("0.98", False, False), ("1", True, False)],
    ids=["flipping-line-recorded", "flipping-line-not-recorded", "exact-line-recorded"],
)
def test_line_sensor_noise_counts_where_the_trace_records_the_line(
    tmp_path: Path, true_prob: str, line: bool, noisy: bool
) -> None:
    """Every other term is 0: only LineSensorTrueProb < 1 can flip a reading (§5.7), and only
    the line readings."""
    path = _c1_trace(tmp_path, "c1.jsonl", cycles=2)
    quiet = (tmp_path / "params.xml").read_text()  # every noise term 0
    (tmp_path / "params.xml").write_text(
        quiet.replace("<Parameters ", f'<Parameters LineSensorTrueProb="{true_prob}" ')
    )
    trace = read_trace(path)
    for rec in trace.records:
        rec["measures"] = {"line": "0011100"} if line else {"ir": [0.1, 0.1, 0.1, 0.1]}
    assert load_setup(trace, path).noisy is noisy


# --- the viewer's reader ------------------------------------------------------------------------------


def test_a_trace_whose_params_file_is_missing_is_one_line_naming_it(tmp_path: Path) -> None:
    path = _c1_trace(tmp_path / "runs", "c1.jsonl", cycles=2)
    head, *rest = path.read_text().splitlines()
    path.write_text("\n".join([json.dumps(dict(json.loads(head), param="params/absent.xml")), *rest]) + "\n")
    with pytest.raises(FormatError) as info:
        load_run(path)
    message = str(info.value)
    assert "\n" not in message and "c1.jsonl" in message and "params/absent.xml" in message
    assert str(tmp_path) not in message  # the page shows it: files by name, never their paths


def test_the_replay_command_names_a_missing_params_file_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _c1_trace(tmp_path, "c1.jsonl", cycles=2)
    (tmp_path / "params.xml").unlink()
    assert main([str(path), "--check"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and "params.xml" in err and "param" in err
