"""The pictures of the README and the task pages: ``python docs/make_images.py`` from the repository root.

Each task family is drawn by ``render_mode="rgb_array"`` after an episode (or part of one) of a
shipped policy: the wall-maze tasks with ``wander`` (C4 with the classical agent, its whole
episode), the line years with the line follower. ``tasks-strip.png`` puts them side by side.
The viewer screenshots (web-*.png) come from docs/web.md's recipe, not from here.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
from PIL import Image, ImageDraw

import ciberrato_gym  # noqa: F401 - registers the environments
from ciberrato_gym.policies import load_factory, make_policy

IMG = Path(__file__).resolve().parent / "img"
# picture name -> (env id, policy, steps at most, caption)
FAMILIES = {
    "task-bare": ("CiberRato-v0", "wander", 600, "CiberRato-v0"),
    "task-c1": ("CiberRato-C1-v0", "wander", 600, "C1 control"),
    "task-c2": ("CiberRato-C2-v0", "wander", 600, "C2 mapping"),
    "task-c3": ("CiberRato-C3-v0", "wander", 600, "C3 planning"),
    "task-c4": ("CiberRato-C4-v0", "classical", 5000, "C4 (classical agent)"),
    "task-line": ("CiberRato-C1-2324-v0", "line", 1600, "line years (C1 2023/24)"),
}
STRIP_HEIGHT = 150


def frame(env_id: str, policy_name: str, steps: int) -> Image.Image:
    """The last frame of up to ``steps`` cycles of ``policy_name`` in ``env_id`` (seed 0)."""
    factory = load_factory(policy_name)
    env = gym.make(f"ciberrato_gym:{env_id}", render_mode="rgb_array", **getattr(factory, "env_kwargs", {}))
    policy = make_policy(factory, env)
    obs, info = env.reset(seed=0)
    if callable(getattr(policy, "reset", None)):
        policy.reset(obs, info)
    for _ in range(steps):
        obs, _, terminated, truncated, info = env.step(policy.act(obs, info))
        if terminated or truncated:
            break
    picture = Image.fromarray(env.render())
    env.close()
    return picture


def strip(pictures: dict[str, Image.Image]) -> Image.Image:
    """The pictures scaled to one height, side by side, each captioned."""
    scaled = []
    for name, picture in pictures.items():
        width = round(picture.width * STRIP_HEIGHT / picture.height)
        tile = Image.new("RGB", (width, STRIP_HEIGHT + 18), "white")
        tile.paste(picture.resize((width, STRIP_HEIGHT), Image.LANCZOS), (0, 18))
        ImageDraw.Draw(tile).text((4, 3), FAMILIES[name][3], fill=(20, 20, 20))
        scaled.append(tile)
    out = Image.new("RGB", (sum(t.width for t in scaled) + 6 * (len(scaled) - 1), scaled[0].height), "white")
    x = 0
    for tile in scaled:
        out.paste(tile, (x, 0))
        x += tile.width + 6
    return out


def main() -> None:
    pictures = {}
    for name, (env_id, policy, steps, _) in FAMILIES.items():
        pictures[name] = frame(env_id, policy, steps)
        pictures[name].save(IMG / f"{name}.png", optimize=True)
        print(f"{IMG / name}.png")
    pictures["task-c4"].save(IMG / "rollout-c4.png", optimize=True)
    strip_pictures = {k: v for k, v in pictures.items() if k != "task-bare"}
    strip(strip_pictures).save(IMG / "tasks-strip.png", optimize=True)
    print(IMG / "tasks-strip.png")


if __name__ == "__main__":
    main()
