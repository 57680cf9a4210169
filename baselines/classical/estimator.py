"""The classical agent's estimator: where the robot is and what the maze looks like, from the
observations alone (never the true pose).

Each cycle, :meth:`Estimator.update` predicts the heading filter and the odometry with the
command sent last cycle (the skipped cycles too, when Measures were missed), corrects the
heading with the compass and the position with IR recalibration, votes the map from the IR
readings, marks the ground sensor's targets and visited cells, and collects beacon bearings.
Cells are counted from the start (``ciberrato_gym.scoring.cells.relative_cell``).
"""

from __future__ import annotations

import math

import numpy as np

from ciberrato_gym.scoring.cells import relative_cell, relative_centre

from .beacons import BeaconLocator
from .config import AgentConfig
from .heading import HeadingFilter
from .mapping import DIRS, WALL, Cell, Geometry, MazeMap, sensor_geometries
from .odometry import Odometry
from .recalibration import Recalibrator


class Estimator:
    """Heading filter, odometry, IR recalibration, the voted map and the beacon locator."""

    def __init__(
        self,
        ir_angles_deg: tuple[float, ...],
        maze_size: tuple[int, int],
        n_targets: int | None,
        config: AgentConfig = AgentConfig(),  # noqa: B008 - frozen dataclass
    ) -> None:
        self.config = config  # sense_ahead, visit_radius, max_correction, recal_window, recal_std
        self.angles = tuple(math.radians(a) for a in ir_angles_deg)
        self.n_targets = n_targets
        self.heading = HeadingFilter()
        self.odometry = Odometry()
        self.recalibrator = Recalibrator(len(self.angles), config.recal_window, config.recal_std)
        self.map = MazeMap(*maze_size)
        self.locator: BeaconLocator | None = None

    @property
    def pose(self) -> tuple[float, float, float]:
        """(x, y, radians) relative to the start."""
        return self.odometry.x, self.odometry.y, self.heading.theta

    def update(self, obs: dict[str, np.ndarray], first: bool, last: tuple[float, float], cycles: int = 1) -> None:
        """Fold in one Measures: ``first`` at Time 0, ``last`` the command sent since, over ``cycles``."""
        self._predict(obs, first, last, cycles)
        self._sense(obs)

    def _predict(self, obs: dict[str, np.ndarray], first: bool, last: tuple[float, float], cycles: int) -> None:
        compass = obs.get("compass")
        if first:
            if "beacon_visible" in obs:
                self.locator = BeaconLocator(len(obs["beacon_visible"]))
                if self.n_targets is None:
                    self.n_targets = len(obs["beacon_visible"])
            self.heading.reset(math.radians(float(compass[0])) if compass is not None else 0.0)
            return
        for k in range(cycles):
            theta_old = self.heading.theta
            self.heading.predict(*last)
            collided = k == cycles - 1 and bool(obs.get("collision", 0))  # only this cycle's bumper is known
            self.odometry.step(*last, theta_old, collided=collided)
        if compass is not None:
            self.heading.update(float(compass[0]))

    def _sense(self, obs: dict[str, np.ndarray]) -> None:
        x, y, theta = self.odometry.x, self.odometry.y, self.heading.theta
        ir = obs["ir"]
        geometries = sensor_geometries(x, y, theta, self.angles)
        self.map.observe_ir(geometries, ir, self.angles, self.config.sense_ahead)
        self._recalibrate(ir, geometries)
        x, y = self.odometry.x, self.odometry.y
        cell = relative_cell(x, y)
        if self.locator is not None:
            self._locate_beacons(obs, x, y, theta)
        # Ground > 0 itself says the centre is within 0.5 of a target (a cell centre).
        self.map.observe_ground(cell, int(obs.get("ground", 0)))
        cx, cy = relative_centre(cell)
        if math.hypot(x - cx, y - cy) < self.config.visit_radius:
            self.map.visit(cell)

    def _locate_beacons(self, obs: dict[str, np.ndarray], x: float, y: float, theta: float) -> None:
        visible, bearings = obs["beacon_visible"], obs["beacons"]
        assert self.locator is not None  # made at the first cycle when there are beacons
        for k in range(1, len(visible)):  # beacon 0 stands on the start
            if visible[k] and k not in self.map.targets:
                self.locator.add(k, x, y, theta + math.radians(float(bearings[k])))

    def _recalibrate(self, ir: np.ndarray, geometries: list[Geometry | None]) -> None:
        odo = self.odometry
        for k, g in enumerate(geometries):
            if g is None:
                self.recalibrator.reset([k])
                continue
            cell, d, along, perpendicular, deviation = g
            face = (self.map.wall_face(cell, d) or 0.0) if self.map.side(cell, d) == WALL else None
            corr = self.recalibrator.observe(k, float(ir[k]), deviation, along, perpendicular, face)
            if corr is None or abs(corr) > self.config.max_correction:
                continue
            odo.x += corr * DIRS[d][0]
            odo.y += corr * DIRS[d][1]
            # The other windows hold offsets against the old estimate (and this step's geometry is
            # stale now): start them afresh.
            self.recalibrator.reset([j for j in range(len(geometries)) if j != k])
            return

    # --- what the navigator asks ---------------------------------------------------------------

    def targets(self) -> dict[int, Cell]:
        """Target cells: found by the ground sensor, else located by beacon bearings."""
        found = dict(self.map.targets)
        if self.locator is not None and self.n_targets is not None:
            for k in range(1, self.n_targets):
                cell = None if k in found else self.locator.cell(k)
                if cell is not None:
                    found[k] = cell
        return found

    def unconfirmed(self) -> frozenset[Cell]:
        """Cells where beacons put a target the ground sensor has not seen yet."""
        return frozenset(c for k, c in self.targets().items() if k not in self.map.targets)

    def need_visits(self) -> bool:
        """Whether targets are still missing, so cells must be visited (ground sensor)."""
        return self.n_targets is None or len(self.targets()) < self.n_targets
