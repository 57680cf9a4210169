"""``ciberrato-gym reference`` (write mapping.out / planning.out) and ``ciberrato-gym score map|path``.

Exit status: 0 when a file was written or a score computed (a path that breaks the rules still
scores 0, as with the official scripts), 2 for a missing, unreadable or malformed input file.
The last line of ``score`` is the official scripts' own form: ``mapping score:N`` or
``Planning score: F``, numbers printed as awk prints them (integers bare, else ``%.6g``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..formats.errors import FormatError
from ..formats.grid import parse_grid
from ..formats.lab import parse_lab
from ..formats.xmlio import load_source as load_bytes
from .mapscore import score_map
from .pathscore import score_path
from .reference import mapping_out, planning_out

EXIT_BAD_INPUT = 2


def awk_number(value: float) -> str:
    """A number as awk's ``print`` writes it: integral values bare, others with ``%.6g``."""
    if value == int(value) and abs(value) < 1e16:
        return str(int(value))
    return f"{value:.6g}"


def _read_text(path: str) -> str:
    """A text file's content, or :class:`FormatError` naming it (missing, a folder, not UTF-8)."""
    data, label = load_bytes(Path(path), path)  # the formats' one file reader and its messages
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise FormatError(label, "is not a UTF-8 text file") from None


def _fail(err: Exception) -> int:
    print(f"ciberrato-gym: {err}", file=sys.stderr)
    return EXIT_BAD_INPUT


def _reference_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ciberrato-gym reference",
        description="Write the reference file the simulator writes at Time 0 (mapping.out or planning.out).",
    )
    parser.add_argument("--lab", required=True, help="lab XML file")
    parser.add_argument("--grid", required=True, help="grid XML file (the start is slot --slot)")
    parser.add_argument("--slot", type=int, default=1, help="1-based grid slot of the robot (default 1)")
    parser.add_argument(
        "--scoring", type=int, choices=(2, 3), required=True, help="2: mapping.out, 3: planning.out (as --scoring)"
    )
    parser.add_argument("-o", "--output", default="-", help="output file (default: standard output)")
    return parser


def reference_main(argv: list[str]) -> int:
    """``ciberrato-gym reference --lab L --grid G --scoring 2|3 -o FILE``."""
    args = _reference_parser().parse_args(argv)
    try:
        lab = parse_lab(args.lab)
        positions = parse_grid(args.grid).positions
    except FormatError as err:
        return _fail(err)
    if not 1 <= args.slot <= len(positions):
        return _fail(FormatError(args.grid, f"has no slot {args.slot} (it has 1..{len(positions)})"))
    start = (positions[args.slot - 1].x, positions[args.slot - 1].y)
    text = mapping_out(lab, start) if args.scoring == 2 else planning_out(lab, start)
    if args.output == "-":
        sys.stdout.write(text)
    else:
        try:
            Path(args.output).write_text(text, encoding="utf-8")
        except OSError as err:
            return _fail(FormatError(args.output, f"cannot be written ({err.strerror})"))
    return 0


def _score_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ciberrato-gym score",
        description="Score an agent's .map or .path as mapping_score.awk / planning_score.awk do.",
    )
    parser.add_argument("kind", choices=("map", "path"), help="what the agent file is")
    parser.add_argument("reference", help="mapping.out or planning.out (a path needs planning.out)")
    parser.add_argument("agent", help="the agent's .map or .path file")
    return parser


def _score_map(reference: str, agent: str) -> None:
    result = score_map(reference, agent)
    for warning in result.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    print(f"score: {awk_number(result.score)} (shift {result.shift[0]:+d} rows, {result.shift[1]:+d} columns)")
    print(f"max: {result.max}")
    print(f"mapping score:{awk_number(result.score)}")


def _score_path(reference: str, agent: str, reference_path: str, agent_path: str) -> None:
    result = score_path(reference, agent, reference_path)
    if result.malformed:
        raise FormatError(agent_path, result.error or "malformed path file")
    if result.error:
        print(f"{agent_path}: {result.error}", file=sys.stderr)
    print(f"score: {awk_number(result.score)} (visited {result.visited}, length {awk_number(result.length)})")
    print(f"max: {awk_number(result.max)}")
    print(f"Planning score: {awk_number(result.score)}")


def score_main(argv: list[str]) -> int:
    """``ciberrato-gym score map|path REFERENCE AGENT_FILE``."""
    args = _score_parser().parse_args(argv)
    try:
        reference = _read_text(args.reference)
        agent = _read_text(args.agent)
        if args.kind == "map":
            _score_map(reference, agent)
        else:
            _score_path(reference, agent, args.reference, args.agent)
    except FormatError as err:
        return _fail(err)
    return 0
