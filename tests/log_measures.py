"""The ``<Measures>`` blocks of a ``--log`` file (spec §10), flattened for exact comparison.

:mod:`ciberrato_gym.logread` keeps only the Measures fields the viewer needs (IR, LEDs, line);
a drop-in test compares all of them, as the log prints them: each entry's robots map to
``{"Sensors.Compass": "0", "IRSensor[0].Value": "0.6", "GPS.X": "843.2", …}``."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path


def _flatten(measures: ET.Element) -> dict[str, str]:
    out: dict[str, str] = {}
    for el in measures.iter():
        if el is measures:
            out.update({f"Measures.{k}": v for k, v in el.attrib.items()})
            continue
        key = f"{el.tag}[{el.get('Id')}]" if "Id" in el.attrib else el.tag
        out.update({f"{key}.{k}": v for k, v in el.attrib.items() if k != "Id"})
    return out


def logged_measures(path: Path) -> dict[int, dict[int, dict[str, str]]]:
    """Time → robot Id → that entry's Measures attributes."""
    entries: dict[int, dict[int, dict[str, str]]] = {}
    for _, el in ET.iterparse(path):
        if el.tag != "LogInfo":
            continue
        robots = {}
        for robot in el.iter("Robot"):
            measures = robot.find("Measures")
            robots[int(robot.get("Id", "0"))] = _flatten(measures) if measures is not None else {}
        entries[int(el.get("Time", "-1"))] = robots
        el.clear()
    return entries


def measure_differences(official: Path, ours: Path) -> list[tuple[int, int, str, str | None, str | None]]:
    """(time, robot, field, official value, ours) for every Measures attribute that differs."""
    a, b = logged_measures(official), logged_measures(ours)
    out = []
    for t, robots in a.items():
        for rid, fields in robots.items():
            mine = b.get(t, {}).get(rid, {})
            for key in sorted(fields.keys() | mine.keys()):
                if fields.get(key) != mine.get(key):
                    out.append((t, rid, key, fields.get(key), mine.get(key)))
    return out
