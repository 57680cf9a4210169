"""The held-out comparison as a picture: ``python -m baselines.rl.plots REPORT.json --out FIG.png``.

Reads a ``baselines.rl.evaluate`` report and draws, per parameter set, the held-out median cycles
with its 95 % bootstrap interval (left; the hand set as a line, imperfect sets marked) and the
per-maze medians of the hand set against one chosen set (right; below the diagonal = faster).
With ``--families`` (reports of ``evaluate --group …``, one group per maze family): the cycles
of every episode per group, one box per parameter set, and the per-family table against the
first set (``--markdown``).
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path
from typing import Any

import numpy as np

from ciberrato_gym.helptext import description

from .evaluate import bootstrap_ci


def heldout_figure(report: dict[str, Any], out: Path, against: str, group: str = "test") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r for r in report["rows"] if r["group"] == group]
    hand = next(r for r in rows if r["gains_label"] == "hand")
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4.8), gridspec_kw={"width_ratios": [2, 1]})
    for y, r in enumerate(rows):
        low, high = r["cycles_median_ci"]
        colour = "tab:green" if r["gains_label"] == against else "tab:blue" if r["perfect"] == 1 else "tab:red"
        left.errorbar(r["cycles_median"], y, xerr=[[r["cycles_median"] - low], [high - r["cycles_median"]]],
                      fmt="o", color=colour, capsize=3)  # fmt: skip
    left.axvline(hand["cycles_median"], color="grey", linestyle="--", label="hand set")
    left.axvline(hand["cycles_median"] * 0.92, color="grey", linestyle=":", label="hand − 8 %")
    left.set_yticks(range(len(rows)), [r["gains_label"] for r in rows])
    left.invert_yaxis()
    left.set_xlabel(f"median cycles on the {group} set, 95 % interval (red: not every episode perfect)")
    left.legend(loc="lower right")
    mazes = report["per_maze_median_cycles"]
    xs, ys = mazes["hand"], mazes[against]
    names = sorted(xs)
    right.scatter([xs[m] for m in names], [ys[m] for m in names], color="tab:green")
    lo, hi = min(min(xs.values()), min(ys.values())) - 50, max(max(xs.values()), max(ys.values())) + 50
    right.plot([lo, hi], [lo, hi], color="grey", linestyle="--")
    right.set_xlabel("hand set, median cycles per maze")
    right.set_ylabel(f"{against}, median cycles per maze")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def families_figure(report: dict[str, Any], out: Path) -> None:
    """Cycles per maze group (family), one box per parameter set (episodes from ``evaluate``'s rows)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = report["rows"]
    groups = list(dict.fromkeys(r["group"] for r in rows))
    labels = list(dict.fromkeys(r["gains_label"] for r in rows))
    width = 0.8 / len(labels)
    fig, ax = plt.subplots(figsize=(1.6 * len(groups) + 2, 3.6))
    for k, label in enumerate(labels):
        by_group = {r["group"]: r for r in rows if r["gains_label"] == label}
        place = [g + (k - (len(labels) - 1) / 2) * width for g in range(len(groups))]
        boxes = ax.boxplot([by_group[g]["cycles"] for g in groups], positions=place, widths=width * 0.9,
                           patch_artist=True, showfliers=True, flierprops={"markersize": 3})  # fmt: skip
        for box in boxes["boxes"]:
            box.set_facecolor(f"C{k}")
        ax.plot([], [], color=f"C{k}", linewidth=6, label=label)
    ax.set_xticks(range(len(groups)), groups)
    ax.set_ylabel("cycles per episode")
    ax.legend(loc="upper right", fontsize="small")
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)


def _cell(cycles: list[float], rng: np.random.Generator) -> str:
    low, high = bootstrap_ci(cycles, np.median, rng)
    return f"{statistics.median(cycles):.0f} [{low:.0f}, {high:.0f}]"


def families_table(rows: list[dict[str, Any]], seed: int = 0) -> str:
    """Markdown: per group and set, medians with 95 % bootstrap intervals against the first set's
    (the hand set), the paired mean difference, perfect runs; and every group pooled (``all``).
    ``evaluate`` runs every set on the same episodes in the same order, so a group's ``cycles``
    lists pair up index by index."""
    rng = np.random.default_rng(seed)
    groups = list(dict.fromkeys(r["group"] for r in rows))
    labels = list(dict.fromkeys(r["gains_label"] for r in rows))
    cell = {(r["gains_label"], r["group"]): r for r in rows}
    lines = [f"| family | {labels[0]} median [95 % CI] | set | median [95 % CI] | vs {labels[0]} | "
             f"Δ mean cycles [95 % CI] | perfect ({labels[0]}, set) |", "|---|---|---|---|---:|---|---|"]  # fmt: skip
    for label in labels[1:]:
        pooled: dict[str, list[float]] = {"base": [], "set": []}
        perfect = {"base": 0, "set": 0}
        for group in [*groups, "all"]:
            if group == "all":
                base, got, ok = pooled["base"], pooled["set"], (perfect["base"], perfect["set"])
            else:
                b, r = cell[(labels[0], group)], cell[(label, group)]
                base, got = b["cycles"], r["cycles"]
                ok = (round(b["perfect"] * b["episodes"]), round(r["perfect"] * r["episodes"]))
                pooled["base"] += base
                pooled["set"] += got
                perfect["base"] += ok[0]
                perfect["set"] += ok[1]
            diffs = [g - h for g, h in zip(got, base)]
            low, high = bootstrap_ci(diffs, np.mean, rng)
            change = statistics.median(got) / statistics.median(base) - 1
            lines.append(f"| {group} | {_cell(base, rng)} | {label} | {_cell(got, rng)} | {100 * change:+.1f} % | "
                         f"{statistics.fmean(diffs):+.0f} [{low:+.0f}, {high:+.0f}] | {ok[0]}/{len(base)}, "
                         f"{ok[1]}/{len(got)} |")  # fmt: skip
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m baselines.rl.plots", description=description(__doc__))
    parser.add_argument(
        "report", type=Path, nargs="+", help="a baselines.rl.evaluate --out JSON report (--families: one or more)"
    )
    parser.add_argument("-o", "--out", type=Path, required=True, help="PNG to write")
    parser.add_argument("--against", default="tpe-370-s2", help="the set compared per maze (default tpe-370-s2)")
    parser.add_argument("--families", action="store_true", help="boxes of cycles per maze group, one per set")
    parser.add_argument("--markdown", type=Path, help="--families: write the per-family table (and all pooled) here")
    args = parser.parse_args(argv)
    reports = [json.loads(path.read_text(encoding="utf-8")) for path in args.report]
    if args.families:
        rows = [r for report in reports for r in report["rows"]]  # the reports' groups side by side
        if any("cycles" not in r for r in rows):
            parser.error(f"{' '.join(map(str, args.report))}: rows without per-episode cycles (older reports)")
        families_figure({"rows": rows}, args.out)
        table = families_table(rows)
        print(table + f"wrote {args.out}")
        if args.markdown is not None:
            args.markdown.write_text(table, encoding="utf-8")
        return 0
    if len(reports) > 1:
        parser.error("one report without --families")
    report = reports[0]
    if args.against not in report["per_maze_median_cycles"]:
        parser.error(f"--against {args.against}: not in the report ({', '.join(report['per_maze_median_cycles'])})")
    heldout_figure(report, args.out, args.against)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    from ciberrato_gym.errors import run_cli

    run_cli(main)
