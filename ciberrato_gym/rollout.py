"""``ciberrato-gym rollout``: run one episode of any registered task with any policy and grade it.

The default job of the README: the classical C4 agent in ``CiberRato-C4-v0`` (shipped RMI
2024/25 C4 lab, official noise). ``--env`` picks any registered id, ``--policy`` a registered
policy (``classical``, ``wander``, see ``--list-policies``) or a user's own as ``MODULE:NAME``
(:mod:`ciberrato_gym.policies`). The summary fits the task: C1 laps and live score, C2 the
map score, C3 the path score, C4 both and whether the robot finished at the start.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym

import ciberrato_gym
from ciberrato_gym.errors import IMAGE_SUFFIXES, check_output_path, install_extra, run_cli
from ciberrato_gym.formats.params import require_finite_run
from ciberrato_gym.helptext import at_least, description
from ciberrato_gym.policies import available, env_kwargs, load_factory, make_policy
from ciberrato_gym.resources import labs_dir, preset

DEFAULT_ENV = "CiberRato-C4-v0"
DEFAULT_POLICY = "classical"
FALLBACK_POLICY = "wander"  # the core's own: the default without the classical extra (filterpy)
# Mode 7's loop is a chain of points 0.5 apart on the 45° lines (§8.5.4); the other loops are cells.
LOOP_UNITS = {7: "points"}


def env_id(name: str) -> str:
    """The full id of a registered ciberrato env (``CiberRato-C4-v0`` or with its namespace)."""
    short = name.split(":", 1)[1] if name.startswith("ciberrato_gym:") else name
    if short not in ciberrato_gym.ENV_SPECS:
        raise ValueError(f"unknown env {name!r}; registered: {', '.join(ciberrato_gym.ENV_SPECS)}")
    return f"ciberrato_gym:{short}"


def run_episode(
    env: gym.Env, policy: Any, seed: int, max_cycles: int | None = None
) -> tuple[dict[str, Any], dict[str, Any], bool, float]:
    """One episode of ``policy`` in ``env``: (official grade, last info, terminated, wall seconds).

    The one episode loop of the project (``rollout``, ``baselines/classical/run.py``,
    ``baselines/line/run.py``). ``max_cycles`` cuts the episode short: it is then graded where
    it stands (the task's ``official_scores()``). The files the policy hands in at the end
    (``map_text()``/``path_text()``) are submitted after the last step, as a student's agent
    writes them when it stops.
    """
    task: Any = env.unwrapped
    obs, info = env.reset(seed=seed)
    if callable(getattr(policy, "reset", None)):
        policy.reset(obs, info)
    begin = time.perf_counter()
    terminated = truncated = False
    cycles = 0
    while not (terminated or truncated) and (max_cycles is None or cycles < max_cycles):
        obs, _, terminated, truncated, info = env.step(policy.act(obs, info))
        cycles += 1
    wall = time.perf_counter() - begin
    official = info["official"] if "official" in info else task.official_scores()
    files = {kind: getattr(policy, f"{kind}_text", None) for kind in ("map", "path")}
    texts = {f"{kind}_text": f() for kind, f in files.items() if callable(f)}
    if callable(getattr(task, "submit", None)) and any(t is not None for t in texts.values()):
        graded = task.submit(**texts)  # None while the episode runs (cut short): kept, not graded
        official = graded if graded is not None else official
    return official, info, terminated, wall


def summary(official: dict[str, Any], scoring: int | None = None) -> list[str]:
    """The lines of the grade that fit the task (live score and laps, map, path, start).

    ``scoring``: the task's live scoring mode, which names the loop's unit (cells, or points in mode 7).
    """
    lines = []
    if "laps" in official:
        unit = LOOP_UNITS.get(scoring, "cells") if scoring is not None else "cells"
        lines.append(f"live score {official['score']:g}, {official['laps']} laps of {official['loop_cells']} {unit}")
    elif "score" in official:
        lines.append(f"live score {official['score']:g}")
    if "map_score" in official:
        lines.append(f"map score {official['map_score']:g} / {official['map_max']:g}")
    if "path_score" in official:
        error = f" ({official['path_error']})" if official.get("path_error") else ""
        lines.append(f"path score {official['path_score']:g} / {official['path_max']:g}{error}")
    if "map_score" in official and "path_score" in official:
        lines.append(f"finished at the start: {'yes' if official['finished_at_start'] else 'no'}")
    return lines


def lab_label(task: Any, lab: Path | None) -> str:
    """Which lab ran: its year (tasks), its file (relative to the shipped mazes) and its own Name.

    A lab file's ``Name`` is not always its year's (rmi-2324/C1-lab.xml is named "RMI-2223 C1
    Lab"), so the year and the file are printed beside it. ``lab``: the ``--lab`` given, if any.
    """
    year, variant = getattr(task, "year", None), getattr(task, "variant", None)
    if lab is not None:
        source = Path(lab)
    elif year and variant:
        source = preset(year, variant)[0]  # the task's shipped files (resources.preset)
    else:
        source = preset()[0]  # the bare env's default lab
    try:
        shown = str(source.resolve().relative_to(labs_dir().resolve()))
    except ValueError:  # a user's lab outside the shipped mazes
        shown = str(source)
    of_year = f"year {year}, " if year and lab is None else ""
    return f"lab {shown} ({of_year}named {task.lab.name!r})"


def default_policy() -> tuple[str, str | None]:
    """The policy when ``--policy`` is not given, and what to say of it on stderr (``None``: nothing).

    The classical agent if its extra (filterpy) is installed, else the core's own wander.
    """
    if importlib.util.find_spec("filterpy") is not None:
        return DEFAULT_POLICY, None
    note = f"rollout: policy {FALLBACK_POLICY}: the default, {DEFAULT_POLICY}, needs filterpy; "
    return FALLBACK_POLICY, note + f"install it with: {install_extra('classical')}"


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="ciberrato-gym rollout", description=description(__doc__))
    ap.add_argument("--env", default=DEFAULT_ENV, help=f"registered env id (default {DEFAULT_ENV})")
    ap.add_argument(
        "--policy", help="a policy name or MODULE:NAME (default classical; wander without the classical extra)"
    )
    ap.add_argument("--list-policies", action="store_true", help="list the policies known by name and exit")
    ap.add_argument("--lab", type=Path, help="lab file (default: the task's shipped lab)")
    ap.add_argument("--grid", type=Path, help="grid file (default: the task's shipped grid)")
    ap.add_argument("--param", type=Path, help="parameters file (default: the task's shipped config)")
    ap.add_argument("--seed", type=int, default=0, help="episode seed, >= 0 (default 0)")
    ap.add_argument("--png", type=Path, help="save the final frame (trajectory, walls, robot) here")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    at_least("--seed", args.seed, 0)  # gymnasium refuses negative seeds, deep inside reset()
    if args.list_policies:
        for name, target in available().items():
            print(f"{name:12s} {target}")
        return 0
    # Bad input raises here, before the episode; ciberrato_gym.errors prints it as one line (exit 2).
    check_output_path(args.png, "--png", IMAGE_SUFFIXES)
    args.policy, note = (args.policy, None) if args.policy else default_policy()
    factory = load_factory(args.policy)
    kwargs = {"lab": args.lab, "grid": args.grid, "params": args.param, **env_kwargs(factory)}
    kwargs = {k: v for k, v in kwargs.items() if v is not None}
    env = gym.make(env_id(args.env), render_mode="rgb_array" if args.png else None, **kwargs)
    task: Any = env.unwrapped
    require_finite_run(task.params, "rollout")
    policy = make_policy(factory, env)
    if note:  # after the input's checks: bad input stays one error line
        print(note, file=sys.stderr)
    official, info, terminated, wall = run_episode(env, policy, args.seed)
    status = "finished (Finish sent)" if terminated else "ran out of time (SimTime)"
    print(f"{args.env}, {lab_label(task, args.lab)}, policy {args.policy}, seed {args.seed}")
    print(f"{status} after {info['time']} cycles, {info['collisions']} collisions, {wall:.2f} s wall")
    for line in summary(official, getattr(task, "scoring", None)):
        print(line)
    if args.png:
        from PIL import Image

        Image.fromarray(task.render()).save(args.png)
        print(f"trajectory picture: {args.png}")
    env.close()
    return 0


if __name__ == "__main__":
    run_cli(main)
