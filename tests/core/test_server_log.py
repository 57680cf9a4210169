"""The ``--log`` file (spec §10) and the scoring files (§7.4) the server writes, checked against
the real simulator's outputs in reference/reference-outputs."""

from __future__ import annotations

import importlib.util
import re
import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path

import pytest
from clients.croblink_like import CRobLink
from clients.harness import c4_config, serving

from ciberrato_gym.formats import parse_grid, parse_lab, parse_params
from ciberrato_gym.resources import preset

_VALUE = re.compile(r'="[^"]*"')


def _skeleton(lines: list[str]) -> list[str]:
    return [_VALUE.sub('="*"', line) for line in lines]


def _reference_run(client: CRobLink) -> None:
    """The reference log's script: no answer at Time 0, 20 straight, 8 turning, 30 straight, Finish."""
    while True:
        t = client.readSensors().time
        if t == 0:
            continue
        if t <= 20 or 29 <= t <= 58:
            client.driveMotors(0.15, 0.15)
        elif t <= 28:
            client.driveMotors(-0.1, 0.1)
        else:
            client.finish()
            return


def _needs_scoring() -> None:
    if importlib.util.find_spec("ciberrato_gym.scoring.reference") is None:
        pytest.fail("ciberrato_gym.scoring.reference is missing: mapping.out/planning.out cannot be written")


def test_log_matches_reference_layout_and_planning_out(tmp_path: Path, shared_dir: Path) -> None:
    _needs_scoring()
    log = tmp_path / "run.log"
    cfg = c4_config(tmp_path, sync=True, autostart=True, exit_on_finish=True, grace_s=0.0, log_path=str(log), scoring=3)
    cfg = replace(cfg, params=cfg.params.replace(show_actions=True))  # the reference header says True
    with serving(cfg) as (server, thread):
        client = CRobLink("ref", 1, port=server.port)
        _reference_run(client)
        thread.join(20)
        assert not thread.is_alive(), "a sync run must end by itself after SimTime"
        client.close()
    ref_dir = shared_dir / "reference-outputs"
    assert (tmp_path / "planning.out").read_text() == (ref_dir / "rmi-2425-C4-planning.out").read_text()
    ours = log.read_text().splitlines()
    ref = (ref_dir / "rmi-2425-C4-short.log").read_text().splitlines()
    assert re.fullmatch(r'<Log Date="\w{3} \w{3} [ \d]\d \d\d:\d\d:\d\d \d{4}" >', ours[0])
    header = ref.index('<LogInfo Time="0">')
    assert ours[1:header] == ref[1:header]  # Parameters, expanded Lab and Grid byte for byte
    assert _skeleton(ours[: len(ref)]) == _skeleton(ref)  # every entry of the short run, line for line
    exact = ("<LogInfo", "<Robot ", "<Action", "<Leds", "<Buttons", "<Measures")  # noise-free lines
    assert [a for a in ours[header : len(ref)] if a.lstrip().startswith(exact)] == [
        b for b in ref[header:] if b.lstrip().startswith(exact)
    ]
    arrival = re.compile(r'<Scores Score="0" ArrivalTime="(\d+)"')  # the modes-2/3 live score (§8)
    assert [arrival.search(a).group(1) for a in ours[header : len(ref)] if "<Scores" in a] == [
        arrival.search(b).group(1) for b in ref[header:] if "<Scores" in b
    ]
    assert sum(line.startswith("<LogInfo ") for line in ours) == 5001  # the run went on to SimTime
    assert ours[-1] == "</Log>"


def test_log_parses_back_with_one_loginfo_per_running_cycle(tmp_path: Path) -> None:
    log = tmp_path / "run.log"
    cfg = c4_config(tmp_path, sync=True, autostart=True, exit_on_finish=True, grace_s=0.0, log_path=str(log))
    cfg = replace(cfg, params=cfg.params.replace(sim_time=120))
    with serving(cfg) as (server, thread):
        client = CRobLink("logme", 0, port=server.port)
        while (t := client.readSensors().time) < 120:
            client.driveMotors(0.1, 0.08 + 0.0002 * t)
        thread.join(10)
        client.close()
    root = ET.parse(log).getroot()
    assert root.tag == "Log" and [el.tag for el in root[:3]] == ["Parameters", "Lab", "Grid"]
    infos = root.findall("LogInfo")
    assert [int(el.get("Time")) for el in infos] == list(range(121))  # Time 0 .. SimTime
    for info in infos:
        (robot,) = info.findall("Robot")
        assert [c.tag for c in robot if c.tag != "Action"] == ["Pos", "Scores", "Measures"]
        assert robot.find("Measures").get("Time") == info.get("Time")
    actions = [info.find("Robot/Action") is not None for info in infos]
    assert actions == [True] * 120 + [False]  # the entry at SimTime has no Action
    assert infos[5].find("Robot/Action").get("LeftMotor") == "0.1"


def test_scoring_2_writes_mapping_out(tmp_path: Path, shared_dir: Path) -> None:
    _needs_scoring()
    lab, grid, param = preset("rmi-2425", "C2")
    cfg = replace(
        c4_config(tmp_path, autostart=True, scoring=2),
        lab=parse_lab(lab), grid=parse_grid(grid), params=parse_params(param),
    )  # fmt: skip
    with serving(cfg) as (server, _):
        client = CRobLink("mapper", 0, port=server.port)
        assert client.readSensors().start
        client.close()
    expected = (shared_dir / "reference-outputs" / "rmi-2425-C2-mapping.out").read_text()
    assert (tmp_path / "mapping.out").read_text() == expected


def test_scoring_1_live_score_in_measures(tmp_path: Path) -> None:
    """§14: straight at 0.15 on the 2024/25 C1 lab scores +10 at t = 8, 21, 35, 48."""
    lab, grid, param = preset("rmi-2425", "C1")
    params = parse_params(param).without_noise().replace(score_sensor=True, sim_time=50)
    cfg = replace(c4_config(tmp_path, sync=True, autostart=True, exit_on_finish=True, grace_s=0.0, scoring=1),
                  lab=parse_lab(lab), grid=parse_grid(grid), params=params)  # fmt: skip
    scores = {}
    with serving(cfg) as (server, thread):
        client = CRobLink("c1", 0, port=server.port)
        while (m := client.readSensors()).time < 50:
            scores[m.time] = int(m.score["Score"])
            client.driveMotors(0.15, 0.15)
        thread.join(5)
        client.close()
    rises = [t for t in range(1, 50) if scores[t] > scores[t - 1]]
    assert rises == [8, 21, 35, 48] and scores[49] == 40
