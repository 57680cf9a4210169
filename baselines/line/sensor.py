"""Reading the 7-element line sensor: de-noising the bits and estimating where the line is.

The sensor (spec §5.7) has 7 elements 0.08 apart on a bar 0.438 ahead of the robot centre;
element 0 is the leftmost (+0.24), element 3 sits on the axis, element 6 is the rightmost
(−0.24). A painted line is 0.2 wide (§7.2), so a centred line lights 2–3 adjacent elements.
With ``LineSensorTrueProb`` 0.98 each element is flipped independently in 2 % of the cycles,
i.e. about one reading in eight has a wrong bit: ``BitFilter`` keeps a bit only when it was
seen in at least 2 of the last 3 cycles (a lone flip vanishes, a real edge costs one cycle).

Positions are lateral offsets on the bar in lab units, positive to the LEFT of the axis (the
robot's +y), as the spec places the elements.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

from ciberrato_gym.constants import LINE_SENSOR_ELEMENTS, LINE_SENSOR_HALF_SPAN, LINE_SENSOR_SPACING

OFFSETS = tuple(LINE_SENSOR_HALF_SPAN - LINE_SENSOR_SPACING * i for i in range(LINE_SENSOR_ELEMENTS))
CENTRE = LINE_SENSOR_ELEMENTS // 2  # element 3, on the robot axis
MAX_LINE_ELEMENTS = 3  # a 0.2-wide line covers at most 3 elements 0.08 apart; more is a junction/corner


@dataclass(frozen=True)
class LineReading:
    """What one (filtered) reading says about the line under the bar.

    ``position`` is the lateral offset of the followed line (``None`` when no element is lit);
    ``left``/``right`` say that the lit span reaches the outer pair of elements on that side
    *and* is wider than one line: a branch or a corner leaves the followed line on that side.
    ``centred`` is true when one of the three middle elements sees a line.
    """

    position: float | None
    width: int
    left: bool
    right: bool
    centred: bool

    @property
    def seen(self) -> bool:
        return self.position is not None


class BitFilter:
    """Per-element majority of the last ``window`` readings (a 2-of-3 vote by default)."""

    def __init__(self, window: int = 3) -> None:
        self.window = window
        self.history: deque[tuple[bool, ...]] = deque(maxlen=window)

    def reset(self) -> None:
        self.history.clear()

    def __call__(self, bits: Sequence[int | bool]) -> tuple[bool, ...]:
        self.history.append(tuple(bool(b) for b in bits))
        need = len(self.history) // 2 + 1
        return tuple(sum(column) >= need for column in zip(*self.history))


def clusters(bits: Sequence[bool]) -> list[tuple[int, int]]:
    """Runs of adjacent lit elements as (first, last) index pairs, left to right."""
    runs: list[tuple[int, int]] = []
    start = None
    for i, bit in enumerate(list(bits) + [False]):
        if bit and start is None:
            start = i
        elif not bit and start is not None:
            runs.append((start, i - 1))
            start = None
    return runs


def pick_cluster(runs: list[tuple[int, int]]) -> tuple[int, int]:
    """The run to follow: the rightmost one, ignoring lone elements when a real line is seen.

    The loops of modes 4 and 7 prefer the rightmost branch (§8.5.3, §8.5.4), so when two
    lines are under the bar the right one is followed; a single lit element next to a wider
    run is most likely a leftover flip and would yank the steering.
    """
    wide = [r for r in runs if r[1] > r[0]]
    return (wide or runs)[-1]


def line_position(bits: Sequence[int | bool]) -> LineReading:
    """Estimate the followed line's lateral position from 7 (filtered) bits.

    A run of at most 3 elements is one line: its position is the mean of the lit offsets. A
    wider run is a line plus a branch or a corner: the line is taken one element inside the
    run's RIGHT end (the right edge of a centred line is element 4), so the robot keeps the
    rightmost branch and goes straight past branches that leave to the left.
    """
    b = [bool(x) for x in bits]
    if len(b) != LINE_SENSOR_ELEMENTS:
        raise ValueError(f"expected {LINE_SENSOR_ELEMENTS} line-sensor bits, got {len(b)}")
    runs = clusters(b)
    if not runs:
        return LineReading(None, 0, False, False, False)
    first, last = pick_cluster(runs)
    width = last - first + 1
    if width <= MAX_LINE_ELEMENTS:
        position = sum(OFFSETS[first : last + 1]) / width
    else:
        position = OFFSETS[last] + LINE_SENSOR_SPACING
    wide = width > MAX_LINE_ELEMENTS
    lit = sum(b)
    return LineReading(
        position=position,
        width=width,
        left=b[0] and b[1] and (wide or lit > MAX_LINE_ELEMENTS),
        right=b[-1] and b[-2] and (wide or lit > MAX_LINE_ELEMENTS),
        centred=any(b[CENTRE - 1 : CENTRE + 2]),
    )
