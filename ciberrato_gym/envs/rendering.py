"""Headless rendering of a CiberRato world to an RGB array (Pillow), and a pygame window.

Draws the cell grid, walls (lines dashed lighter), targets and beacons with their ids, each
robot with heading and IR rays, the trajectory trail and an optional estimated-pose "ghost"
that an agent supplies. y points up in the world and down in the image, as in the Viewer.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from PIL import Image, ImageDraw

from ..constants import CELL_SIZE, ROBOT_RADIUS
from ..physics import Simulator

BACKGROUND = (245, 245, 240)
GRID = (222, 222, 215)
WALL = (60, 60, 70)
LINE = (120, 120, 200)
TARGET = (250, 210, 120)
BEACON = (220, 90, 40)
ROBOT = (40, 110, 200)
GHOST = (200, 60, 160)
TRAIL = (90, 160, 230)
RAY = (230, 60, 60)


class Renderer:
    """Draws a simulator's state; ``scale`` pixels per unit."""

    def __init__(self, sim: Simulator, scale: int = 24, margin: int = 8) -> None:
        self.sim, self.scale, self.margin = sim, scale, margin
        lab = sim.lab
        self.size = (int(lab.width * scale) + 2 * margin, int(lab.height * scale) + 2 * margin)
        self._background = self._draw_static()

    def px(self, x: float, y: float) -> tuple[float, float]:
        return (self.margin + x * self.scale, self.margin + (self.sim.lab.height - y) * self.scale)

    def _draw_static(self) -> Image.Image:
        lab = self.sim.lab
        img = Image.new("RGB", self.size, BACKGROUND)
        d = ImageDraw.Draw(img)
        for i in range(int(lab.width // CELL_SIZE) + 1):
            d.line([self.px(i * CELL_SIZE, 0), self.px(i * CELL_SIZE, lab.height)], fill=GRID)
        for j in range(int(lab.height // CELL_SIZE) + 1):
            d.line([self.px(0, j * CELL_SIZE), self.px(lab.width, j * CELL_SIZE)], fill=GRID)
        for k, t in enumerate(lab.targets):
            r = t.radius * self.scale
            cx, cy = self.px(t.x, t.y)
            d.ellipse([cx - r, cy - r, cx + r, cy + r], fill=TARGET)
            d.text((cx + 3, cy + 3), str(k), fill=(120, 80, 0))
        for wall in lab.walls:
            d.polygon([self.px(x, y) for x, y in wall.corners], fill=LINE if wall.is_line else WALL)
        d.rectangle([self.px(0, lab.height), self.px(lab.width, 0)], outline=WALL, width=2)
        for k, b in enumerate(lab.beacons):
            cx, cy = self.px(b.x, b.y)
            d.ellipse([cx - 4, cy - 4, cx + 4, cy + 4], fill=BEACON)
            d.text((cx - 12, cy - 14), f"B{k}", fill=BEACON)
        return img

    def render(
        self,
        trail: Sequence[tuple[float, float]] = (),
        ghost: tuple[float, float, float] | None = None,
        rays: bool = True,
    ) -> np.ndarray:
        img = self._background.copy()
        d = ImageDraw.Draw(img)
        if len(trail) > 1:
            d.line([self.px(x, y) for x, y in trail], fill=TRAIL, width=2)
        for robot in self.sim.active_robots():
            if rays:
                for angle, dist in zip(robot.ir_angles, robot.ir_distance):
                    phi = robot.theta + angle
                    sx, sy = robot.x + ROBOT_RADIUS * math.cos(phi), robot.y + ROBOT_RADIUS * math.sin(phi)
                    length = min(dist, 3.0)
                    d.line([self.px(sx, sy), self.px(sx + length * math.cos(phi), sy + length * math.sin(phi))],
                           fill=RAY, width=1)  # fmt: skip
            self._disc(d, robot.x, robot.y, robot.theta, ROBOT, fill=True)
            d.text(self.px(robot.x - 0.2, robot.y + 0.9), str(robot.id), fill=ROBOT)
        if ghost is not None:
            self._disc(d, ghost[0], ghost[1], ghost[2], GHOST, fill=False)
        d.text((self.margin + 4, self.margin + 2), f"t={self.sim.time}", fill=(0, 0, 0))
        return np.asarray(img)

    def _disc(self, d: ImageDraw.ImageDraw, x: float, y: float, theta: float, color: tuple, fill: bool) -> None:
        r = ROBOT_RADIUS * self.scale
        cx, cy = self.px(x, y)
        box = [cx - r, cy - r, cx + r, cy + r]
        if fill:
            d.ellipse(box, fill=color)
        else:
            d.ellipse(box, outline=color, width=2)
        hx, hy = self.px(x + ROBOT_RADIUS * math.cos(theta), y + ROBOT_RADIUS * math.sin(theta))
        d.line([(cx, cy), (hx, hy)], fill=(255, 255, 255) if fill else color, width=2)


class Window:
    """A pygame window for ``render_mode="human"`` (``pip install ciberrato-gym[render]``)."""

    def __init__(self, size: tuple[int, int], fps: float) -> None:
        try:
            import pygame
        except ImportError as err:  # pragma: no cover - depends on the optional extra
            raise ImportError('render_mode="human" needs pygame: pip install "ciberrato-gym[render]"') from err
        self.pygame = pygame
        pygame.init()
        self.screen = pygame.display.set_mode(size)
        pygame.display.set_caption("ciberrato-gym")
        self.clock = pygame.time.Clock()
        self.fps = fps

    def show(self, frame: np.ndarray) -> None:
        pg = self.pygame
        pg.event.pump()
        surface = pg.surfarray.make_surface(frame.swapaxes(0, 1))
        self.screen.blit(surface, (0, 0))
        pg.display.flip()
        self.clock.tick(self.fps)

    def close(self) -> None:
        self.pygame.display.quit()
