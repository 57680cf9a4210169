"""Fuzzing the shipped files (hypothesis, bounded): whatever a mutation does, reading it either
works or raises one :class:`FormatError`, never anything else; and the work stays bounded.

Each example takes a shipped Lab, Grid or Parameters file and applies a few mutations: delete,
duplicate (up to thousands of times) or rename an element, set an attribute to a huge, negative,
non-finite, malformed or very long value, or add a Row with a long pattern. The file is parsed
with its parser and, for a lab, its World is built (outline included) and queried once.

Bounds: 60 examples; each is guarded at 5 s of wall time (a generous guard, the typical example
takes well under 0.5 s: the timing itself is measured by ``python -m ciberrato_gym.bench_build``)
and at 500 MB of Python memory (tracemalloc's peak).
"""

from __future__ import annotations

import math
import time
import tracemalloc
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

from conftest import LABS_DIR
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ciberrato_gym.formats import FormatError, FormatWarning, parse_grid, parse_lab, parse_params
from ciberrato_gym.physics.world import World

FILES = sorted(Path(LABS_DIR).rglob("*.xml"))
PARSERS = {"Lab": parse_lab, "Grid": parse_grid, "Parameters": parse_params}
ATTRIBUTES = ["X", "Y", "Height", "Radius", "Pos", "Pattern", "Width", "Name", "Dir", "SimTime", "MotorsNoise",
              "KeyTime", "NRequestsPerCycle", "CycleTime", "ObstacleLatency", "LineSensorTrueProb", "Lab"]  # fmt: skip
TAGS = ["Beacon", "Target", "Row", "Wall", "Corner", "Position", "Lab", "Grid", "Parameters", "Traget", "X"]
GUARD_S = 5.0
GUARD_BYTES = 500 * 2**20

values = st.one_of(
    st.sampled_from(["1e300", "-1e300", "nan", "inf", "-5", "0", "1_000", "١٢", "0x10", "", " ", "2147483648",
                     "1e9", "13.99999999", "-0.0", "1e-320", "200", "200.0000001", "28", "14"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(2**40), 2**40).map(str),
    st.text(alphabet="|-/\\ +0123456789.eE", max_size=400),
    st.integers(0, 60_000).map(lambda n: "|" * n),
)  # fmt: skip

mutation = st.one_of(
    st.tuples(st.just("delete"), st.integers(0, 10_000)),
    st.tuples(st.just("duplicate"), st.integers(0, 10_000), st.sampled_from([1, 2, 10, 200, 3_000])),
    st.tuples(st.just("rename"), st.integers(0, 10_000), st.sampled_from(TAGS)),
    st.tuples(st.just("set"), st.integers(0, 10_000), st.sampled_from(ATTRIBUTES), values),
    st.tuples(st.just("row"), st.integers(-2, 14), values),
)


def _mutate(root: ET.Element, change: tuple) -> None:
    elements = list(root.iter())
    kind, index = change[0], change[1]
    el = elements[index % len(elements)]
    parent = next((p for p in elements if el in list(p)), None)
    if kind == "delete" and parent is not None:
        parent.remove(el)
    elif kind == "duplicate" and parent is not None:
        position = list(parent).index(el)
        for _ in range(change[2]):
            parent.insert(position, ET.fromstring(ET.tostring(el)))
    elif kind == "rename":
        el.tag = change[2]
    elif kind == "set":
        el.set(change[2], change[3])
    elif kind == "row":
        ET.SubElement(root, "Row", Pos=str(change[1]), Pattern=change[2])


def _read(text: bytes, tag: str) -> None:
    """Parse with the file's parser; for a lab, build its World and query it once."""
    result = PARSERS[tag](text, "fuzzed.xml")
    if tag == "Lab":
        world = World(result)
        distance = world.outline_distance(1.0, 1.0, 1.0) + world.edge_distance(1.0, 1.0, 1.0)
        assert not math.isnan(distance)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(path=st.sampled_from(FILES), changes=st.lists(mutation, min_size=1, max_size=4))
def test_mutated_shipped_files_read_or_fail_cleanly_within_bounds(path: Path, changes: list[tuple]) -> None:
    root = ET.parse(path).getroot()
    tag = root.tag
    for change in changes:
        _mutate(root, change)
    text = ET.tostring(root)
    tracemalloc.start()
    start = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FormatWarning)
            try:
                _read(text, tag)
            except FormatError as err:
                assert "\n" not in str(err) and str(err).startswith("fuzzed.xml")
        elapsed = time.perf_counter() - start
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert elapsed < GUARD_S, f"{elapsed:.1f} s for {len(text)} bytes"
    assert peak < GUARD_BYTES, f"{peak / 2**20:.0f} MB"
