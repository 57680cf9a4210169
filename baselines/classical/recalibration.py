"""Position recalibration from IR: a sliding window of IR-implied position offsets per sensor.

A sensor pointing (within a few degrees) at a wall known on the current cell's side implies the
robot's coordinate on that axis: centre + (0.4 − distance to wall), the slides' formula, with the
distance corrected for the heading deviation. The window holds the offsets between that and the
odometric coordinate; when it is full and its standard deviation is below the threshold the
readings are steady and the mean offset is applied. Unlike the student agent, the side sensors
(±90°) also correct the cross-track axis, not only the front/back ones the along-track axis.
"""

from __future__ import annotations

import math
from collections import deque

MAX_DISTANCE = 0.8  # farther readings are too noisy: σ(d) ≈ 0.1·d² at IR noise 0.1
MAX_PERPENDICULAR = 0.35  # the sensor must face the middle of the wall segment


def implied_offset(reading: float, deviation: float, face: float = 0.9) -> float | None:
    """Robot offset from the cell centre towards a wall ``face`` away that a reading implies, or None if too far."""
    if reading <= 1.0 / MAX_DISTANCE:
        return None
    distance = 1.0 / reading
    # The perpendicular distance from the centre to the wall face is (d + radius)·cos(deviation).
    return face - (distance + 0.5) * math.cos(deviation)


class OffsetWindow:
    """The last ``size`` offsets of one sensor; ``steady()`` returns their mean when std < threshold."""

    def __init__(self, size: int = 4, threshold: float = 0.03) -> None:
        self.size, self.threshold = size, threshold
        self.values: deque[float] = deque(maxlen=size)

    def clear(self) -> None:
        self.values.clear()

    def push(self, value: float) -> float | None:
        self.values.append(value)
        if len(self.values) < self.size:
            return None
        mean = sum(self.values) / self.size
        var = sum((v - mean) ** 2 for v in self.values) / self.size
        return mean if var < self.threshold**2 else None


class Recalibrator:
    """One window per IR sensor; ``correction`` gives (axis, delta) updates for the position estimate."""

    def __init__(self, n_sensors: int = 4, size: int = 4, threshold: float = 0.03) -> None:
        self.windows = [OffsetWindow(size, threshold) for _ in range(n_sensors)]

    def reset(self, sensors: list[int] | None = None) -> None:
        """Empty the windows of ``sensors`` (all by default), e.g. after their axis was corrected."""
        for k in range(len(self.windows)) if sensors is None else sensors:
            self.windows[k].clear()

    def observe(
        self, k: int, reading: float, deviation: float, along: float, perpendicular: float, face: float | None
    ) -> float | None:
        """Feed sensor k; ``along``: odometric offset from the cell centre towards the wall side;
        ``face``: the known wall's face distance from the centre (0.9, or 1.0 for the border), 0 for a
        wall whose kind is not known yet (the face nearer to the odometric estimate is used), None if no wall.

        Returns the correction to add to that coordinate (towards the wall), or None.
        """
        window = self.windows[k]
        usable = face is not None and abs(perpendicular) <= MAX_PERPENDICULAR
        implied = None
        if usable:
            faces = (face,) if face else (0.9, 1.0)
            options = [o for o in (implied_offset(reading, deviation, f) for f in faces) if o is not None]
            implied = min(options, key=lambda o: abs(o - along)) if options else None
        if implied is None:
            window.clear()
            return None
        mean = window.push(implied - along)
        if mean is None:
            return None
        return mean
