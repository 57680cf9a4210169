"""A tuning run's records: ``evaluations.jsonl`` (+ ``.csv``), ``best.json`` and ``best_so_far.png``.

One JSON line per evaluated gain set: ``method``, ``index`` (the evaluation's number in the run,
which fixes its episodes), ``gains``, ``action``, ``episodes`` (per-episode results with their
``reward``), ``reward`` (their mean), ``n_episodes`` and ``wall_s``. Lines are appended with one
``write`` each, so several worker processes can share the file. Re-reading the file is how every
method resumes: indices already logged are never evaluated again.
"""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path
from typing import Any

from .gains import GAIN_NAMES

EVALUATIONS, CSV_NAME, BEST, PLOT = "evaluations.jsonl", "evaluations.csv", "best.json", "best_so_far.png"


class RunLog:
    """The records of one tuning run in ``out``."""

    def __init__(self, out: str | Path, method: str) -> None:
        self.out, self.method = Path(out), method
        self.out.mkdir(parents=True, exist_ok=True)
        self.path = self.out / EVALUATIONS

    def records(self) -> list[dict[str, Any]]:
        """Every logged evaluation, by index (the first one wins if an index was logged twice)."""
        if not self.path.exists():
            return []
        by_index: dict[int, dict[str, Any]] = {}
        for line in self.path.read_text(encoding="utf-8").splitlines():
            if line.strip():
                record = json.loads(line)
                by_index.setdefault(record["index"], record)
        return [by_index[i] for i in sorted(by_index)]

    def done(self) -> set[int]:
        return {r["index"] for r in self.records()}

    def episodes_done(self) -> int:
        return sum(r["n_episodes"] for r in self.records())

    def append(self, record: dict[str, Any]) -> None:
        record = {"method": self.method, **record, "n_episodes": len(record["episodes"])}
        line = (json.dumps(record) + "\n").encode("utf-8")
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            os.write(fd, line)  # one O_APPEND write: lines from concurrent workers never interleave
        finally:
            os.close(fd)

    def finish(self, extra: dict[str, Any] | None = None) -> dict[str, Any] | None:
        """Write the CSV, ``best.json`` (the best logged reward, plus ``extra``) and the plot."""
        records = self.records()
        if not records:
            return None
        self._write_csv(records)
        best = max(records, key=lambda r: r["reward"])
        summary = {
            "method": self.method,
            "gains": best["gains"],
            "reward": best["reward"],
            "index": best["index"],
            "evaluations": len(records),
            "episodes": sum(r["n_episodes"] for r in records),
            **(extra or {}),
        }
        (self.out / BEST).write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")
        plot_best_so_far(records, self.out / PLOT, self.method)
        return summary

    def _write_csv(self, records: list[dict[str, Any]]) -> None:
        columns = ["method", "index", "reward", "n_episodes", "wall_s", *GAIN_NAMES, "episodes"]
        with (self.out / CSV_NAME).open("w", newline="", encoding="utf-8") as f:
            writer = csv.writer(f)
            writer.writerow(columns)
            for r in records:
                episodes = ";".join(
                    f"{Path(e['maze']).stem}:{e['seed']}:{e['cycles']}:{e['collisions']}:{int(e['finished'])}"
                    for e in r["episodes"]
                )
                gains = [r["gains"][n] for n in GAIN_NAMES]
                writer.writerow(
                    [r["method"], r["index"], r["reward"], r["n_episodes"], r.get("wall_s"), *gains, episodes]
                )


def best_so_far(records: list[dict[str, Any]]) -> tuple[list[int], list[float]]:
    """(cumulative episodes, best reward so far) after each record, in index order."""
    xs, ys, episodes, best = [], [], 0, float("-inf")
    for r in sorted(records, key=lambda r: r["index"]):
        episodes += r["n_episodes"]
        best = max(best, r["reward"])
        xs.append(episodes)
        ys.append(best)
    return xs, ys


def plot_best_so_far(records: list[dict[str, Any]], path: Path, label: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    xs, ys = best_so_far(records)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.step(xs, ys, where="post", label=label)
    ax.scatter(xs, [r["reward"] for r in sorted(records, key=lambda r: r["index"])], s=6, alpha=0.3)
    ax.set_xlabel("episodes")
    ax.set_ylabel("reward (best so far; dots: each evaluation)")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
