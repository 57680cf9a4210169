"""Convert percent-format notebook scripts to notebooks and execute them headless with nbclient.

``python notebooks/_execute.py [NAME ...] [--fast] [--save]`` runs the named notebooks (default:
all) in a ``python3`` kernel with ``notebooks/`` as the working folder; ``--fast`` sets
``CIBERRATO_NB_FAST=1``; ``--save`` writes each executed notebook, outputs included, next to its
script as ``NAME.ipynb`` (git-ignored). After each notebook it prints the figures (and videos) it
wrote, with their paths: ``notebooks/figures/`` unless ``CIBERRATO_NB_FIGURES`` names another folder.
``tests/baselines/test_notebooks.py`` runs it.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

NOTEBOOKS = Path(__file__).resolve().parent
OUTPUTS = ("*.png", "*.gif", "*.mp4", "video/*.mp4")  # what the notebooks write (figures, video)


def figures_dir() -> Path:
    """Where the notebooks write their figures (``_common.FIGURES`` reads the same variable)."""
    return Path(os.environ.get("CIBERRATO_NB_FIGURES") or NOTEBOOKS / "figures")


def outputs() -> dict[Path, float]:
    """Every figure and video in the figures folder, with its modification time."""
    folder = figures_dir()
    return {p: p.stat().st_mtime for pattern in OUTPUTS for p in folder.glob(pattern) if p.is_file()}


def written(before: dict[Path, float]) -> list[Path]:
    """The figures and videos written since ``before`` (new, or modified)."""
    return sorted(p for p, mtime in outputs().items() if before.get(p) != mtime)


def names() -> list[str]:
    """Every notebook script in ``notebooks/`` (helpers start with ``_``)."""
    return sorted(p.stem for p in NOTEBOOKS.glob("*.py") if not p.name.startswith("_"))


def execute(name: str, timeout: int = 600):
    """Read ``notebooks/NAME.py`` with jupytext, execute it with nbclient, return the executed notebook.

    The kernel inherits this process's environment (``CIBERRATO_NB_FAST``, ``CIBERRATO_NB_FIGURES``,
    ``MPLBACKEND``); a failing cell raises ``nbclient.exceptions.CellExecutionError``.
    """
    import jupytext
    import nbclient

    notebook = jupytext.read(NOTEBOOKS / f"{name}.py")
    client = nbclient.NotebookClient(
        notebook, timeout=timeout, kernel_name="python3", resources={"metadata": {"path": str(NOTEBOOKS)}}
    )
    return client.execute()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python notebooks/_execute.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("names", nargs="*", help=f"notebooks to run (default: all of {', '.join(names())})")
    parser.add_argument("--fast", action="store_true", help="small budgets (CIBERRATO_NB_FAST=1)")
    parser.add_argument("--save", action="store_true", help="write the executed NAME.ipynb next to NAME.py")
    args = parser.parse_args(argv)
    os.environ.setdefault("MPLBACKEND", "Agg")
    if args.fast:
        os.environ["CIBERRATO_NB_FAST"] = "1"
    unknown = sorted(set(args.names) - set(names()))
    if unknown:
        parser.error(f"no notebook {', '.join(unknown)} (notebooks: {', '.join(names())})")
    for name in args.names or names():
        begin, before = time.perf_counter(), outputs()
        notebook = execute(name)
        print(f"{name}: {time.perf_counter() - begin:.1f} s", file=sys.stderr)
        if args.save:
            import nbformat

            nbformat.write(notebook, NOTEBOOKS / f"{name}.ipynb")
            print(f"  notebook {NOTEBOOKS / name}.ipynb")
        for path in written(before):
            print(f"  {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
