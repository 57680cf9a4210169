"""Drop-in exactness through ``serve --sync``: a client that sends, cycle by cycle, what the
official sample agents sent (reference-logs/README.md: every message of a cycle, merged) makes the
server write the official simulator's log again — pose, state, live score, arrival and return
times, collisions and visited mask, and every attribute of the logged Measures, at every cycle
(spec §2.2, §8, §9.3, §10).

The merged Action of each cycle is sent the way pClient agents send it, as separate datagrams
(motors, then each LED on its own), so the server must merge them into the same step."""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

import pytest
from clients.croblink_like import CRobLink
from clients.harness import c4_config, serving
from conftest import LABS_DIR, SHARED_DIR, file_id, shared_files
from log_measures import measure_differences

from ciberrato_gym.constants import GLIBC_DEFAULT_GPS_OFFSET
from ciberrato_gym.formats import parse_grid, parse_lab, parse_params
from ciberrato_gym.logread import read_log
from ciberrato_gym.physics.robot import Action
from ciberrato_gym.replay import LOG_FIELDS

LOGS = shared_files("reference-logs/*.log")
NOISY_MEASURE = "LineSensor.Value"
_NAME = re.compile(r"(?P<agent>\w+)-(?P<challenge>c\d)-(?P<year>\d{4})-m(?P<mode>\d)")


def _datagrams(action: Action) -> list[str]:
    """One Action as pClient would send it: the motors first, then one datagram per LED."""
    out = []
    if action.left is not None or action.right is not None:
        out.append(f'<Actions LeftMotor="{action.left or 0.0}" RightMotor="{action.right or 0.0}"/>')
    for attr, value in (
        ("VisitingLed", action.visiting_led),
        ("ReturningLed", action.returning_led),
        ("EndLed", action.end_led),
    ):
        if value is not None:
            out.append(f'<Actions {attr}="{"On" if value else "Off"}"/>')
    return out


@pytest.mark.parametrize("path", LOGS, ids=file_id)
def test_serve_sync_rewrites_the_official_log(path: Path, tmp_path: Path) -> None:
    m = _NAME.match(path.stem)
    assert m, path.name
    folder, challenge = LABS_DIR / f"rmi-{m['year']}", m["challenge"].upper()
    official = read_log(path)
    name = official.entries[0][1][0].name
    cfg = replace(
        c4_config(tmp_path, sync=True, autostart=True, exit_on_finish=True, grace_s=0.0, scoring=int(m["mode"])),
        lab=parse_lab(folder / f"{challenge}-lab.xml"), grid=parse_grid(folder / f"{challenge}-grid.xml"),
        params=parse_params(SHARED_DIR / "reference-logs" / "nonoise_600.xml"), log_path=str(tmp_path / "ours.log"),
        gps_offset=GLIBC_DEFAULT_GPS_OFFSET,  # what the official runs drew (§5.4, §14)
    )  # fmt: skip
    actions = {t: robots[0].action for t, robots in official.entries}
    last = official.entries[-1][0]
    with serving(cfg) as (server, thread):
        client = CRobLink(name, 1, port=server.port)
        while (t := client.readSensors().time) < last:
            for text in _datagrams(actions.get(t) or Action()):
                client.send(text)
        client.close()
        thread.join(10)
    ours = dict(read_log(tmp_path / "ours.log").entries)
    differences = [
        (t, field, getattr(robot, field), getattr(ours[t][0], field) if t in ours else None)
        for t, robots in official.entries
        for robot in robots
        for field in LOG_FIELDS
        if t not in ours or getattr(robot, field) != getattr(ours[t][0], field)
    ]
    assert len(ours) == len(official.entries) == 601
    assert differences == []
    # Every sensor, LED and button but the line sensor: nonoise_600.xml leaves LineSensorTrueProb
    # at its default 0.98 (§5.7), so the official bits were flipped by a rand() seeded by its pid.
    # The LEDs of a Finished robot too: --sync waits for a Finished robot that still answers.
    assert [d for d in measure_differences(path, tmp_path / "ours.log") if d[2] != NOISY_MEASURE] == []
