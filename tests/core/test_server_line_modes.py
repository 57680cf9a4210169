"""The line years' scoring modes through ``serve`` (spec §8.5): the live score a client reads in
its Measures equals the official simulator's ``next_score`` at every cycle of the line traces
(modes 4, 5, 7), and the reference files of modes 5 and 6 are written byte for byte."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest
from clients.croblink_like import CRobLink
from clients.harness import c4_config, serving
from conftest import LABS_DIR, SHARED_DIR, TRACES_DIR, shared_files

from ciberrato_gym.formats import parse_grid, parse_lab, parse_params
from ciberrato_gym.trace import read_trace

SCORED = [p for p in shared_files("reference-traces/c*_nonoise.jsonl") if "scoring" in read_trace(p).header]


def test_the_scored_line_traces_are_there() -> None:
    assert sorted(read_trace(p).header["scoring"] for p in SCORED) == [4, 5, 7]


@pytest.mark.parametrize("path", SCORED, ids=lambda p: p.stem)
def test_the_live_score_through_the_server_is_the_official_one(path: Path, tmp_path: Path) -> None:
    trace = read_trace(path)
    header, records = trace.header, trace.records[:400]  # the first 400 cycles: laps and off-line stretches
    params = parse_params(TRACES_DIR / header["param"]).replace(score_sensor=True, sim_time=records[-1]["time"] + 1)
    cfg = replace(
        c4_config(tmp_path, sync=True, autostart=True, exit_on_finish=True, grace_s=0.0, scoring=header["scoring"]),
        lab=parse_lab(LABS_DIR / header["lab"]), grid=parse_grid(LABS_DIR / header["grid"]), params=params,
    )  # fmt: skip
    commands = {rec["time"]: rec["cmd"] for rec in records}
    scores: dict[int, int] = {}
    with serving(cfg) as (server, thread):
        client = CRobLink("liner", 0, port=server.port)
        while (m := client.readSensors()).time <= records[-1]["time"]:
            scores[m.time] = int(m.score["Score"])
            if m.time in commands:
                client.driveMotors(*commands[m.time])
            if m.time == records[-1]["time"]:
                break
        client.close()
        thread.join(10)
    assert len({rec["next_score"] for rec in records}) > 10  # the stretch really moves the score
    got = [scores.get(rec["time"] + 1) for rec in records[:-1]]
    assert got == [rec["next_score"] for rec in records[:-1]]


LINE_OUTPUTS = [p for p in shared_files("reference-outputs/rmi-2[23]*.out")]


@pytest.mark.parametrize("path", LINE_OUTPUTS, ids=lambda p: p.name)
def test_modes_5_and_6_write_the_official_reference_file(path: Path, tmp_path: Path) -> None:
    rows = (SHARED_DIR / "reference-outputs" / "README.md").read_text().splitlines()
    row = next(r for r in rows if r.startswith(f"| {path.name} |"))
    lab, grid, param, mode = (cell.strip() for cell in row.strip("|").split("|")[1:5])
    root = SHARED_DIR
    cfg = replace(
        c4_config(tmp_path, autostart=True, scoring=int(mode.split()[0])),
        lab=parse_lab(root / lab), grid=parse_grid(root / grid), params=parse_params(root / param),
    )  # fmt: skip
    with serving(cfg) as (server, _):
        client = CRobLink("mapper", 0, port=server.port)
        while not client.readSensors().start:
            pass
        client.close()
    name = "mapping.out" if path.name.endswith("mapping.out") else "planning.out"
    assert (tmp_path / name).read_bytes() == path.read_bytes()
