"""``ciberrato-gym reference`` (write mapping.out / planning.out) and ``ciberrato-gym score map|path``.

``reference`` writes the file ``--scoring 2|3|5|6`` makes the simulator write at Time 0; exit 0, or 2 with
one line on stderr for a bad input, a mode that writes no file, or a lab the simulator aborts on.

``score`` prints exactly the lines the official awk script prints (standard output) and exits with the
script's exit status: 0 scored, 1 the path broke a rule (it scores 0), 2 gawk's fatal division by zero.
``--script`` picks the version (``head``, ``2122``, ``2223``, ``2309``, ``2311``; spec §8.3, §8.5.8); the
default is ``2311`` for a 49-wide line-year reference and ``head`` otherwise. The project's own diagnostic
(which step failed) and, with ``-v``, the maximum and the winning shift go to stderr. A missing or
unreadable file is exit 2 with one line naming it.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..cli import keep_old_spelling
from ..formats.errors import FormatError
from ..formats.grid import parse_grid
from ..formats.lab import parse_lab
from ..formats.xmlio import load_source as load_bytes
from .awk import to_string
from .mapscore import score_map
from .modes import reference_file, writing_modes
from .pathscore import score_path
from .scripts import SCRIPTS

EXIT_BAD_INPUT = 2


def _read_text(path: str) -> str:
    """A text file's content, or :class:`FormatError` naming it (missing, a folder, not UTF-8)."""
    data, label = load_bytes(Path(path), path)  # the formats' one file reader and its messages
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise FormatError(label, "is not a UTF-8 text file") from None


def _fail(err: Exception | str) -> int:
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
        "--scoring", type=int, required=True,
        help="2: mapping.out, 3: planning.out (maze years); 5: mapping.out, 6: planning.out (line years)",
    )  # fmt: skip
    out = parser.add_argument("-o", "--out", dest="output", default="-", metavar="FILE",
                              help="output file (default: standard output)")  # fmt: skip
    keep_old_spelling(parser, out)
    return parser


def reference_main(argv: list[str]) -> int:
    """``ciberrato-gym reference --lab L --grid G --scoring 2|3|5|6 -o FILE``."""
    args = _reference_parser().parse_args(argv)
    if args.scoring not in writing_modes():  # the table of modes says which write one
        modes = ", ".join(str(m) for m in writing_modes())
        return _fail(f"--scoring {args.scoring} writes no reference file (only {modes} do)")
    try:
        lab = parse_lab(args.lab)
        positions = parse_grid(args.grid).positions
    except FormatError as err:
        return _fail(err)
    if not 1 <= args.slot <= len(positions):
        return _fail(FormatError(args.grid, f"has no slot {args.slot} (it has 1..{len(positions)})"))
    try:
        found = reference_file(args.scoring, lab, (positions[args.slot - 1].x, positions[args.slot - 1].y))
    except ValueError as err:
        return _fail(f"{args.lab}: {err}")
    assert found is not None  # every mode of writing_modes() writes one
    text = found[1]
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
        description="Score an agent's .map or .path exactly as mapping_score.awk / planning_score.awk do: "
        "the script's output lines on stdout, its exit status.",
    )
    parser.add_argument("kind", choices=("map", "path"), help="what the agent file is")
    parser.add_argument("reference", help="mapping.out or planning.out (a path needs planning.out)")
    parser.add_argument("agent", help="the agent's .map or .path file")
    parser.add_argument(
        "--script", choices=tuple(SCRIPTS), default=None,
        help="script version: head (2024/25, the default for 55-wide references), 2122 (2021/22), "
        "2223 (2022/23 line maps), 2309 (2023-09..11), 2311 (2023-11..2024-09, the default for 49-wide ones)",
    )  # fmt: skip
    parser.add_argument("-v", "--verbose", action="store_true", help="also print the maximum, shift, robDist")
    return parser


def _print_lines(lines: list[str]) -> None:
    for line in lines:
        print(line)


def _score_map(reference: str, agent: str, args: argparse.Namespace) -> int:
    result = score_map(reference, agent, args.script)
    _print_lines(result.lines)
    if args.verbose:
        di, dj = result.shift
        print(f"ciberrato-gym: script {result.script}, max {result.max}, shift di {di:+d} dj {dj:+d}", file=sys.stderr)
    return result.exit_status


def _score_path(reference: str, agent: str, args: argparse.Namespace) -> int:
    result = score_path(reference, agent, script=args.script)
    _print_lines(result.lines)
    if result.error:
        print(f"ciberrato-gym: {args.agent}: {result.error}", file=sys.stderr)
    if args.verbose:
        print(f"ciberrato-gym: script {result.script}, robDist {to_string(result.length)}, "
              f"visited {' '.join(result.visited) or '-'}", file=sys.stderr)  # fmt: skip
    return result.exit_status


def score_main(argv: list[str]) -> int:
    """``ciberrato-gym score map|path REFERENCE AGENT_FILE [--script NAME]``: the script's lines and status."""
    args = _score_parser().parse_args(argv)
    try:
        reference = _read_text(args.reference)
        agent = _read_text(args.agent)
    except FormatError as err:
        return _fail(err)
    return _score_map(reference, agent, args) if args.kind == "map" else _score_path(reference, agent, args)
