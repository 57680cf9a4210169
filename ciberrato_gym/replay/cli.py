"""Trace replay, the fidelity contract: ``python -m ciberrato_gym.replay TRACE.jsonl``.

Builds the world from the trace header (lab and grid in ``--labs``, by default in ``../labs/``
beside the trace's folder or among the shipped labs; param in the trace's folder; IR angles),
replays the recorded commands open-loop from the start pose and writes a trace of the same
format with this simulator's poses, measures and collision counts. ``--check`` compares: for
noise-free parameters every field must agree within the tolerances of the reference-traces
README; with noise on, the statistics must (IR and compass errors at rest, motor noise from
per-cycle displacement), by Kolmogorov–Smirnov tests.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..cli import keep_old_spelling
from ..formats import FormatError
from ..helptext import description
from ..trace import Comparison, Trace, compare_records, read_trace, write_trace
from .stats import STAT_ALPHA, noise_statistics
from .traces import load_setup, replay


def _print_comparison(cmp: Comparison) -> None:
    print(f"compared {cmp.compared} records")
    for name, count in cmp.mismatches.items():
        note = f"   first: {cmp.first[name]}" if count else ""
        print(f"  {name:12s} {count:5d} mismatches{note}")
    print(f"total mismatches: {cmp.total}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="ciberrato-gym replay", description=description(__doc__))
    ap.add_argument("trace", type=Path, help="a ciberrato-trace/1 .jsonl file")
    ap.add_argument("--labs", type=Path, default=None,
                    help="folder the header's lab/grid paths are relative to "
                         "(default: ../labs beside the trace's folder, else the shipped labs)")  # fmt: skip
    keep_old_spelling(ap, ap.add_argument("-o", "--out", dest="output", type=Path, metavar="FILE",
                                          help="write the replayed trace here"))  # fmt: skip
    ap.add_argument("--check", action="store_true", help="compare with the input; exit 1 beyond tolerance")
    ap.add_argument("--seed", type=int, default=0, help="noise seed, noisy parameters only (default 0)")
    args = ap.parse_args(argv)
    try:
        trace = read_trace(args.trace)
        setup = load_setup(trace, args.trace, args.labs)
    except FormatError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    ours = replay(trace, setup, args.seed)
    if args.output:
        write_trace(args.output, Trace(dict(trace.header, source="ciberrato-gym replay"),
                                       [{k: v for k, v in r.items() if k != "raw"} for r in ours]))  # fmt: skip
    if not args.check:
        return 0
    if not setup.noisy:
        cmp = compare_records(trace.records, ours)
        _print_comparison(cmp)
        return 0 if cmp.total == 0 else 1
    stats = noise_statistics(trace.records, ours)
    worst = 1.0
    for name, s in stats.items():
        print(f"  {name:22s} " + "  ".join(f"{k}={v:.4g}" for k, v in s.items()))
        worst = min(worst, s["ks_p"])
    print(f"smallest KS p-value: {worst:.4g} (alpha {STAT_ALPHA})")
    return 0 if worst >= STAT_ALPHA else 1
