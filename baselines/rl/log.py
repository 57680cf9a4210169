"""A tuning run's records: ``evaluations.jsonl`` (+ ``.csv``), ``best.json`` and ``best_so_far.png``.

One JSON line per evaluated gain set: ``method``, ``index`` (the evaluation's number in the run,
which fixes its episodes), ``gains``, ``action``, ``episodes`` (per-episode results with their
``reward``), ``reward`` (their mean), ``n_episodes`` and ``wall_s``. Lines are appended with one
``write`` each, so several worker processes can share the file. Re-reading the file is how every
method resumes: indices already logged are never evaluated again.

A last line cut off mid-write (the machine stopped, the disk filled) is removed by
``repair_torn_tail`` before a run resumes, which says so once, naming the file and the line; its
evaluation is simply run again. Any other line that is not a JSON record is skipped with one
warning naming the file and line.
"""

from __future__ import annotations

import csv
import json
import os
import sys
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
        by_index: dict[int, dict[str, Any]] = {}
        for record in read_jsonl(self.path):
            by_index.setdefault(record["index"], record)
        return [by_index[i] for i in sorted(by_index)]

    def done(self) -> set[int]:
        return {r["index"] for r in self.records()}

    def episodes_done(self) -> int:
        return sum(r["n_episodes"] for r in self.records())

    def append(self, record: dict[str, Any]) -> None:
        append_jsonl(self.path, {"method": self.method, **record, "n_episodes": len(record["episodes"])})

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


_WARNED: set[tuple[str, int]] = set()  # (file, line) already reported by this process


def _warn_once(path: Path, number: int, what: str) -> None:
    if (str(path), number) not in _WARNED:
        _WARNED.add((str(path), number))
        print(f"warning: {path} line {number}: {what}", file=sys.stderr)


def read_jsonl(path: Path) -> list[dict[str, Any]]:
    """The JSON objects of a JSONL file, in order ([] if there is none); a line that is not one is
    skipped, with one warning naming the file and the line."""
    if not path.exists():
        return []
    records = []
    for number, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            record = None
        if isinstance(record, dict):
            records.append(record)
        else:
            _warn_once(path, number, "not a JSON record (a damaged line?); skipped")
    return records


def repair_torn_tail(path: Path) -> None:
    """Remove a last line cut off mid-write (no newline, not JSON), saying so once: every complete
    line is kept and the next record starts on a line of its own."""
    if not path.is_file():
        return
    data = path.read_bytes()
    if not data or data.endswith(b"\n"):
        return
    cut = data.rfind(b"\n") + 1  # where the last line starts (0: the only line)
    number = data.count(b"\n") + 1
    try:
        json.loads(data[cut:])
    except ValueError:  # JSONDecodeError, or bytes that are not UTF-8
        with path.open("r+b") as f:
            f.truncate(cut)
        print(f"warning: {path} line {number} was cut off mid-write ({len(data) - cut} bytes, no newline); "
              f"removed it: the {number - 1} lines before it are kept and its evaluation runs again",
              file=sys.stderr)  # fmt: skip
        return
    with path.open("ab") as f:  # a complete record that only lost its newline: keep it, end its line
        f.write(b"\n")


def append_jsonl(path: Path, record: dict[str, Any]) -> None:
    """Append ``record`` as one JSON line in one ``O_APPEND`` write: concurrent workers' lines never interleave."""
    line = (json.dumps(record) + "\n").encode("utf-8")
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, line)
    finally:
        os.close(fd)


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
