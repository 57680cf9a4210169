"""Compare gain sets on held-out mazes: ``python -m baselines.rl.evaluate GAINS... --set test``.

Each GAINS is ``hand``, a named parameter set (``tuned``, … of ``baselines/classical/parameter_sets.json``),
a ``best.json``, a tune folder (its ``best.json``) or a JSON dict of gain values, optionally labelled
``label=GAINS``. Every gain set runs the same episodes: ``--seeds`` seeds on each maze of the
generated ``--set`` and on the six named C4 mazes, or of every ``--group NAME=MAZES`` (e.g. one
per maze family: ``--group braided=gen:braided:2000-2009``). Per gain set and maze group: success
rate, perfect runs, cycles mean and median with 95 % bootstrap CIs, the paired mean cycle
difference to the first gain set (same maze and seed), collisions, map and path scores.
``--choose median|worst`` picks one set by the rule of ``baselines.rl.selection`` (the first set
is the baseline of ``worst``: the lowest worst-group median ratio to it).
"""

from __future__ import annotations

import argparse
import json
import statistics
from multiprocessing import Pool
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from baselines.classical.run import run_episode
from ciberrato_gym.helptext import description
from ciberrato_gym.mazesets import NAMED_C4, resolve_mazes, short_name
from ciberrato_gym.scoring.grading import perfect

from .episodes import success
from .gains import HAND, gains_to_dict
from .selection import RULES, choose, validation_row
from .space import params_from_dict, params_to_dict

BOOTSTRAP = 2000


def load_gains(spec: str) -> tuple[str, dict[str, float]]:
    """(label, gains dict) for ``hand``, a best.json, a tune folder or a JSON dict (``label=`` prefix optional)."""
    label, _, body = spec.partition("=") if "=" in spec and not spec.lstrip().startswith("{") else ("", "", spec)
    if body == "hand":
        return label or "hand", gains_to_dict(HAND)
    named = _named_set(body)
    if named is not None:
        return label or body, named
    if body.lstrip().startswith("{"):
        return label or body, params_to_dict(*params_from_dict(json.loads(body)))
    path = Path(body)
    path = path / "best.json" if path.is_dir() else path
    best = json.loads(path.read_text(encoding="utf-8"))
    return label or best.get("method", path.parent.name), params_to_dict(*params_from_dict(best["gains"]))


def _named_set(name: str) -> dict[str, float] | None:
    """A named parameter set of ``baselines/classical/parameter_sets.json`` as a flat dict, or None."""
    from baselines.classical.config import PARAMETER_SETS

    found = PARAMETER_SETS.get(name)
    return None if found is None else params_to_dict(*found)


def groups(split: str) -> dict[str, list[str]]:
    """Maze group name → lab paths: the generated split and the named C4 mazes."""
    return {split: [str(p) for p in resolve_mazes(split)], "named-C4": [str(p) for p in resolve_mazes("named")]}


def _run(job: tuple[str, str, int, dict[str, float]]) -> tuple[str, dict[str, Any]]:
    label, maze, seed, values = job
    gains, config = params_from_dict(values)  # gains and, for racing results, the structure
    return label, run_episode(maze, seed, gains=gains, config=config)


def bootstrap_ci(values: list[float], stat: Any, rng: np.random.Generator) -> tuple[float, float]:
    """95 % percentile bootstrap interval of ``stat`` over ``values``."""
    data = np.asarray(values, dtype=float)
    samples = rng.choice(data, size=(BOOTSTRAP, len(data)), replace=True)
    stats = stat(samples, axis=1)
    return float(np.percentile(stats, 2.5)), float(np.percentile(stats, 97.5))


def summarise(results: list[dict[str, Any]], reference: list[dict[str, Any]], seed: int = 0) -> dict[str, Any]:
    """The statistics of one gain set on one maze group (``reference``: the first set's same episodes)."""
    rng = np.random.default_rng(seed)
    cycles = [r["cycles"] for r in results]
    ref = {(r["maze"], r["seed"]): r["cycles"] for r in reference}
    diffs = [r["cycles"] - ref[(r["maze"], r["seed"])] for r in results]
    return {
        "episodes": len(results),
        "success": statistics.fmean(success(r) for r in results),
        "perfect": statistics.fmean(perfect(r) for r in results),
        "cycles_mean": statistics.fmean(cycles),
        "cycles_mean_ci": bootstrap_ci(cycles, np.mean, rng),
        "cycles_median": statistics.median(cycles),
        "cycles_median_ci": bootstrap_ci(cycles, np.median, rng),
        "delta_cycles_mean": statistics.fmean(diffs),
        "delta_cycles_ci": bootstrap_ci(diffs, np.mean, rng),
        "collisions_mean": statistics.fmean(r["collisions"] for r in results),
        "map_ratio_mean": statistics.fmean(r["map_score"] / r["map_max"] if r["map_max"] else 0.0 for r in results),
        "path_score_mean": statistics.fmean(r["path_score"] for r in results),
        "cycles": cycles,  # every episode's, for box plots (baselines.rl.plots --families)
    }


def evaluate(
    gain_sets: list[tuple[str, dict[str, float]]],
    split: str,
    seeds: int,
    first_seed: int,
    jobs: int,
    mazes: dict[str, list[str]] | None = None,
) -> dict[str, Any]:
    """Run every gain set on every (maze, seed) of every group (default ``groups(split)``) and summarise."""
    mazes = mazes or groups(split)
    work = [
        (label, m, first_seed + k, g)
        for label, g in gain_sets
        for ms in mazes.values()
        for m in ms
        for k in range(seeds)
    ]
    with Pool(jobs) as pool:
        done = list(tqdm(pool.imap(_run, work), total=len(work), desc="episodes", unit="ep"))
    by_label: dict[str, list[dict[str, Any]]] = {}
    for label, result in done:
        by_label.setdefault(label, []).append(result)
    reference = by_label[gain_sets[0][0]]
    rows = []
    for label, gains in gain_sets:
        for group, ms in mazes.items():
            in_group = [r for r in by_label[label] if r["maze"] in ms]
            ref = [r for r in reference if r["maze"] in ms]
            rows.append({"gains_label": label, "group": group, "gains": gains, **summarise(in_group, ref)})
    per_maze = {
        label: {
            short_name(m): statistics.median(r["cycles"] for r in rs if r["maze"] == m) for m in {r["maze"] for r in rs}
        }
        for label, rs in by_label.items()
    }
    group_of = {m: group for group, ms in mazes.items() for m in ms}
    selection = [
        validation_row(label, gains, by_label[label], lambda r: group_of[r["maze"]]) for label, gains in gain_sets
    ]
    return {
        "split": split,
        "seeds": seeds,
        "first_seed": first_seed,
        "named": list(NAMED_C4),
        "rows": rows,
        "per_maze_median_cycles": per_maze,
        "selection": selection,
    }


def _percent(fraction: float | None) -> str:
    return "—" if fraction is None else f"{100 * fraction:.0f} %"  # reports before issue 14 lack it


def markdown(report: dict[str, Any]) -> str:
    """The comparison table in markdown."""
    reference = report["rows"][0]["gains_label"]
    lines = [
        f"| gains | mazes | episodes | success | perfect | cycles median [95 % CI] | cycles mean [95 % CI] "
        f"| Δ cycles vs {reference} [95 % CI] | collisions | map | path |",
        "|---|---|---:|---:|---:|---|---|---|---:|---:|---:|",
    ]
    for r in report["rows"]:
        lo, hi = r["cycles_median_ci"]
        mlo, mhi = r["cycles_mean_ci"]
        dlo, dhi = r["delta_cycles_ci"]
        lines.append(
            f"| {r['gains_label']} | {r['group']} | {r['episodes']} | {100 * r['success']:.0f} % "
            f"| {_percent(r.get('perfect'))} "
            f"| {r['cycles_median']:.0f} [{lo:.0f}, {hi:.0f}] | {r['cycles_mean']:.0f} [{mlo:.0f}, {mhi:.0f}] "
            f"| {r['delta_cycles_mean']:+.1f} [{dlo:+.1f}, {dhi:+.1f}] | {r['collisions_mean']:.2f} "
            f"| {r['map_ratio_mean']:.3f} | {r['path_score_mean']:.3f} |"
        )
    return "\n".join(lines) + "\n"


def _groups_of(specs: list[str], parser: argparse.ArgumentParser) -> dict[str, list[str]]:
    """``NAME=MAZES`` flags -> group name -> lab paths (one ``error:`` line for a bad one)."""
    mazes: dict[str, list[str]] = {}
    for spec in specs:
        name, _, maze = spec.partition("=")
        if not name or not maze or name in mazes:
            parser.error(f"--group {spec}: expected a new NAME=MAZES")
        mazes[name] = [str(p) for p in resolve_mazes(maze)]
    return mazes


def _selection_lines(rows: list[dict[str, Any]], rule: str, chosen: str) -> str:
    """Each set's perfect runs, median and per-group medians (ratio to the first set), then the choice."""
    lines = []
    for r in rows:
        per = ", ".join(f"{g} {m:.0f} ({m / rows[0]['group_medians'][g]:.3f})" for g, m in r["group_medians"].items())
        lines.append(f"{r['label']}: {r['perfect']}/{r['episodes']} perfect, median {r['median_cycles']:.0f}; {per}")
    return "\n".join(lines) + f"\nchosen ({rule}): {chosen}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m baselines.rl.evaluate", description=description(__doc__))
    parser.add_argument("gains", nargs="+", help="hand, a best.json, a tune folder or a JSON dict (label=… optional)")
    parser.add_argument("--set", default="test", choices=("test", "train"), help="generated maze split (default test)")
    parser.add_argument("--seeds", type=int, default=10, help="seeds per maze (default 10)")
    parser.add_argument("--first-seed", type=int, default=0, help="the first seed of every maze (default 0)")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--no-named", action="store_true", help="only the generated split, not the named C4 mazes")
    parser.add_argument("--group", action="append", metavar="NAME=MAZES", default=[],
                        help="a maze group (repeatable; instead of --set and the named mazes), e.g. "
                        "braided=gen:braided:2000-2009")  # fmt: skip
    parser.add_argument("--choose", choices=RULES, help="pick one set: lowest median, or lowest worst-group ratio")
    parser.add_argument("-o", "--out", type=Path, help="write the report as JSON")
    parser.add_argument("--markdown", type=Path, help="write the table as markdown")
    args = parser.parse_args(argv)
    gain_sets = [load_gains(g) for g in args.gains]
    if len({label for label, _ in gain_sets}) < len(gain_sets):
        parser.error("gain set labels must be unique (use label=GAINS)")
    mazes = {args.set: groups(args.set)[args.set]} if args.no_named else None
    if args.group:
        mazes = _groups_of(args.group, parser)
    report = evaluate(gain_sets, args.set, args.seeds, args.first_seed, args.jobs, mazes)
    table = markdown(report)
    print(table)
    if args.choose is not None:
        report["chosen"] = chosen = choose(report["selection"], args.choose)["label"]
        print(_selection_lines(report["selection"], args.choose, chosen))
    if args.out is not None:
        args.out.write_text(json.dumps(report, indent=1) + "\n", encoding="utf-8")
    if args.markdown is not None:
        args.markdown.write_text(table, encoding="utf-8")
    return 0


if __name__ == "__main__":
    from ciberrato_gym.errors import run_cli

    run_cli(main)
