"""One-at-a-time sensitivity of the cycles to each parameter: ``python -m baselines.rl.sensitivity``.

Every parameter of the search space (``baselines.rl.space``) is moved alone to u = −``--step``
and u = +``--step`` (everything else at the hand set) and run on the same ``--episodes`` training
episodes as the hand set (the race's episodes for ``--seed``). Prints, per parameter and side,
the value, the paired mean cycle change and how many episodes stayed perfect; writes the rows as
JSON to ``--out``. Cheap hand analysis before tuning: which parameters move the cycles at all.
"""

from __future__ import annotations

import argparse
import json
import statistics
from multiprocessing import Pool
from pathlib import Path
from typing import Any

from ciberrato_gym.helptext import description
from ciberrato_gym.scoring.grading import perfect

from .episodes import training_mazes
from .racing import race_episodes
from .space import HAND_VECTOR, PARAM_NAMES, params_to_dict, vector_to_params


def _run(job: tuple[str, float, str, int]) -> tuple[str, float, dict[str, Any]]:
    from baselines.classical.run import run_episode

    name, u, maze, seed = job
    vector = HAND_VECTOR.copy()
    if name:
        vector[PARAM_NAMES.index(name)] = u
    gains, config = vector_to_params(vector)
    return name, u, run_episode(maze, seed, gains, config=config)


def _row(name: str, u: float, results: list[dict[str, Any]], hand: list[int]) -> dict[str, Any]:
    vector = HAND_VECTOR.copy()
    if name:
        vector[PARAM_NAMES.index(name)] = u
    value = params_to_dict(*vector_to_params(vector))[name] if name else None
    delta = statistics.fmean(r["cycles"] - h for r, h in zip(results, hand))
    return {"name": name or "hand", "u": u, "value": value, "delta": delta, "perfect": sum(map(perfect, results)),
            "cycles": [r["cycles"] for r in results]}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m baselines.rl.sensitivity", description=description(__doc__))
    parser.add_argument(
        "--step", type=float, default=0.5, help="vector offset either side of the hand set (default 0.5)"
    )
    parser.add_argument("--episodes", type=int, default=3, help="episodes per parameter value (default 3)")
    parser.add_argument("--seed", type=int, default=0, help="first episode seed (default 0)")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("-o", "--out", type=Path, help="write the table as JSON (default: print only)")
    args = parser.parse_args(argv)
    episodes = race_episodes(args.seed, training_mazes("train"), args.episodes)
    sides = [("", 0.0)] + [(n, s * args.step) for n in PARAM_NAMES for s in (-1, 1)]
    jobs = [(n, u, m, s) for n, u in sides for m, s in episodes]
    with Pool(args.jobs) as pool:
        done = pool.map(_run, jobs, chunksize=1)
    if args.out:
        args.out.with_suffix(".raw.json").write_text(json.dumps(done), encoding="utf-8")
    by_side: dict[tuple[str, float], list[dict[str, Any]]] = {}
    for n, u, r in done:
        by_side.setdefault((n, u), []).append(r)
    hand = [r["cycles"] for r in by_side[("", 0.0)]]
    rows = [_row(n, u, rs, hand) for (n, u), rs in by_side.items()]
    for row in sorted(rows, key=lambda r: r["delta"]):
        print(f"{row['name']:>20} u={row['u']:+.2f} value={row['value']!s:>10.8} Δcycles={row['delta']:+8.1f} "
              f"perfect {row['perfect']}/{len(hand)}")  # fmt: skip
    if args.out:
        args.out.write_text(json.dumps({"hand_cycles": hand, "rows": rows}, indent=1), encoding="utf-8")
    return 0


if __name__ == "__main__":
    from ciberrato_gym.errors import run_cli

    run_cli(main)
