"""The campaign plot: cycles per maze, one box per agent (or parameter set), imperfect runs marked.

Boxes are drawn over the runs that finished in their start cell; every run that was not perfect
(finished at the start, full map, path 1, no collision) is also drawn as a red cross at its
cycles, so a fast but wrong run cannot hide in a box.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

WIDTH = 0.8  # of one maze's slot, shared by its boxes


def plot(groups: Sequence[tuple[str, list[dict[str, Any]]]], path: str | Path) -> None:
    """Write the plot of ``groups`` (label, records) to ``path`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    mazes = list(dict.fromkeys(r["maze"] for _, records in groups for r in records))
    fig, ax = plt.subplots(figsize=(max(6.0, 0.9 * len(mazes) * max(1, len(groups)) + 2), 4.5))
    step = WIDTH / max(1, len(groups))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, (label, records) in enumerate(groups):
        offset = -WIDTH / 2 + step * (k + 0.5)
        colour = colours[k % len(colours)]
        data: list[list[int]] = []
        positions: list[float] = []
        crosses: tuple[list[float], list[int]] = ([], [])
        for i, maze in enumerate(mazes):
            runs = [r for r in records if r["maze"] == maze]
            finished = [r["cycles"] for r in runs if r.get("finished_at_start")]
            if finished:
                data.append(finished)
                positions.append(i + offset)
            for r in runs:
                if not r.get("perfect"):
                    crosses[0].append(i + offset)
                    crosses[1].append(r["cycles"])
        if data:
            boxes = ax.boxplot(data, positions=positions, widths=step * 0.8, patch_artist=True, manage_ticks=False)
            for box in boxes["boxes"]:
                box.set(facecolor=colour, alpha=0.5)
        ax.plot([], [], "s", color=colour, alpha=0.5, label=label)  # the legend entry of the boxes
        if crosses[0]:
            ax.plot(*crosses, "x", color="red", markersize=7)
    if any(not r.get("perfect") for _, records in groups for r in records):
        ax.plot([], [], "x", color="red", label="not perfect")
    ax.set_xticks(range(len(mazes)))
    ax.set_xticklabels(mazes, rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("cycles (finish)")
    ax.set_title("cycles per maze")
    ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
