"""Headless rendering of a CiberRato world to an RGB array (Pillow), and a pygame window.

Draws the cell grid, walls (lines lighter), targets and beacons with their ids, each robot with
heading, id and IR rays (a dot where a sensor sees an obstacle within 3 units), the trajectory
trail, an optional estimated-pose "ghost" that an agent supplies (with a segment from the true
centre: the estimation error) and a time / collisions line. y points up in the world and down in
the image, as in the Viewer. A frame takes about 1 ms: the trail is drawn incrementally.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from ..constants import CELL_SIZE, ROBOT_RADIUS
from ..errors import install_extra
from ..physics import Simulator

BACKGROUND = (245, 245, 240)
GRID = (226, 226, 218)
WALL = (60, 60, 70)
LINE = (120, 120, 200)
TARGET = (250, 210, 120)
TARGET_EDGE = (215, 160, 60)
TARGET_TEXT = (120, 75, 0)
BEACON = (220, 90, 40)
ROBOT = (40, 110, 200)
GHOST = (200, 40, 160)
TRAIL = (110, 170, 235)
RAY = (230, 60, 60)
HUD = (20, 20, 20)
HUD_BOX = (255, 255, 255)


def _font(size: int) -> ImageFont.ImageFont | ImageFont.FreeTypeFont:
    """Pillow's built-in font at ``size`` pixels (FreeType), or its fixed bitmap font without FreeType."""
    try:
        return ImageFont.load_default(size=size)
    except (TypeError, ValueError, OSError, ImportError):  # Pillow < 10.1 or no FreeType
        return ImageFont.load_default()


class Renderer:
    """Draws a simulator's state; ``scale`` pixels per unit.

    The default 24 px/unit and 8 px margin give 688 × 352 frames for the 28 × 14 arena: both
    multiples of 16, so video encoders take them without resizing.
    """

    def __init__(self, sim: Simulator, scale: int = 24, margin: int = 8) -> None:
        self.sim, self.scale, self.margin = sim, scale, margin
        lab = sim.lab
        self.size = (int(lab.width * scale) + 2 * margin, int(lab.height * scale) + 2 * margin)
        self.font = _font(max(9, round(scale * 0.5)))
        self.small = _font(max(8, round(scale * 0.42)))
        self._background = self._draw_static()
        # The background with the trail drawn so far: a growing trail only adds its new segments.
        self._trail_image = self._background
        self._trail_drawn: list[tuple[float, float]] = []  # first and last point drawn, and how many
        self._trail_count = 0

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
            d.ellipse([cx - r, cy - r, cx + r, cy + r], fill=TARGET, outline=TARGET_EDGE, width=1)
            d.text((cx, cy + r * 0.45), str(k), fill=TARGET_TEXT, font=self.font, anchor="mm")
        for wall in lab.walls:
            d.polygon([self.px(x, y) for x, y in wall.corners], fill=LINE if wall.is_line else WALL)
        d.rectangle([self.px(0, lab.height), self.px(lab.width, 0)], outline=WALL, width=2)
        for k, b in enumerate(lab.beacons):
            cx, cy = self.px(b.x, b.y)
            d.regular_polygon((cx, cy, 4), 3, fill=BEACON)
            d.text((cx, cy - 6), f"B{k}", fill=BEACON, font=self.small, anchor="md")
        return img

    def render(
        self,
        trail: Sequence[tuple[float, float]] = (),
        ghost: tuple[float, float, float] | None = None,
        rays: bool = True,
    ) -> np.ndarray:
        img = self._trail_layer(trail).copy()
        d = ImageDraw.Draw(img)
        robots = list(self.sim.active_robots())
        for robot in robots:
            if rays:
                for angle, dist in zip(robot.ir_angles, robot.ir_distance):
                    phi = robot.theta + angle
                    sx, sy = robot.x + ROBOT_RADIUS * math.cos(phi), robot.y + ROBOT_RADIUS * math.sin(phi)
                    length = min(dist, 3.0)
                    hx, hy = self.px(sx + length * math.cos(phi), sy + length * math.sin(phi))
                    d.line([self.px(sx, sy), (hx, hy)], fill=RAY, width=1)
                    if dist <= 3.0:  # the obstacle the sensor sees
                        d.ellipse([hx - 2, hy - 2, hx + 2, hy + 2], fill=RAY)
            self._disc(d, robot.x, robot.y, robot.theta, ROBOT, fill=True)
            d.text(self.px(robot.x, robot.y + ROBOT_RADIUS + 0.05), str(robot.id), fill=ROBOT, font=self.small,
                   anchor="md")  # fmt: skip
        if ghost is not None:
            for robot in robots[:1]:  # the estimate's error, as a segment from the true centre
                d.line([self.px(robot.x, robot.y), self.px(ghost[0], ghost[1])], fill=GHOST, width=1)
            self._disc(d, ghost[0], ghost[1], ghost[2], GHOST, fill=False)
        hud = f"t={self.sim.time}"
        if robots:
            hud += "  collisions=" + ",".join(str(r.collisions) for r in robots)
        box = d.textbbox((self.margin + 4, self.margin + 3), hud, font=self.small)
        d.rectangle([box[0] - 2, box[1] - 1, box[2] + 2, box[3] + 1], fill=HUD_BOX)
        d.text((self.margin + 4, self.margin + 3), hud, fill=HUD, font=self.small)
        return np.asarray(img)

    def _trail_layer(self, trail: Sequence[tuple[float, float]]) -> Image.Image:
        """The background with ``trail`` drawn; incremental while the trail only grows at its end."""
        n, drawn = len(trail), self._trail_count
        if n < 2:
            return self._background
        grown = 0 < drawn <= n and [trail[0], trail[drawn - 1]] == self._trail_drawn
        if not grown:
            self._trail_image, drawn = self._background.copy(), 0
        elif drawn == n:
            return self._trail_image
        d = ImageDraw.Draw(self._trail_image)
        points = [self.px(x, y) for x, y in itertools.islice(trail, max(0, drawn - 1), n)]
        d.line(points, fill=TRAIL, width=max(1, self.scale // 12))
        self._trail_drawn, self._trail_count = [trail[0], trail[n - 1]], n
        return self._trail_image

    def _disc(self, d: ImageDraw.ImageDraw, x: float, y: float, theta: float, color: tuple, fill: bool) -> None:
        r = ROBOT_RADIUS * self.scale
        cx, cy = self.px(x, y)
        box = [cx - r, cy - r, cx + r, cy + r]
        if fill:
            d.ellipse(box, fill=color, outline=(20, 60, 130), width=1)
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
            raise ImportError(f'render_mode="human" needs pygame: {install_extra("render")}') from err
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
