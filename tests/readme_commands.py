"""The README's shell commands, as the docs tests read them (tests/core/test_docs.py checks that
each is run by something; tests/baselines/test_readme_commands.py runs the ``ciberrato-gym`` ones)."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
SERVER_RECIPE = re.compile(r"<!-- server-recipe -->.*?<!-- /server-recipe -->", re.S)


def bash_lines() -> list[str]:
    """The lines of the README's ```bash blocks, outside the server recipe.

    The server recipe between ``<!-- server-recipe -->`` markers is the server's part (its
    commands need the official Viewer or a C agent); tests/core/test_server_*.py run its commands.
    """
    text = SERVER_RECIPE.sub("", README)
    return [line for block in re.findall(r"```bash\n(.*?)```", text, re.S) for line in block.splitlines()]


def readme_commands() -> list[str]:
    """Every command of the README's ```bash blocks (``a && b`` is two), comments dropped."""
    commands = []
    for line in bash_lines():
        words = shlex.split(line, comments=True)
        if words:
            commands += [part.strip() for part in shlex.join(words).split(" '&&' ")]
    return commands


def how_checked(command: str) -> str:
    """How a README command is checked: "here" (tests/baselines/test_readme_commands.py) or a step of .ci/run."""
    if command.startswith("ciberrato-gym "):
        return "here"
    if command == "pip install torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu":
        return "network"  # PyTorch's own index; .ci/run's machine has torch already
    if command.startswith("pip install ") or command in ("python -m pytest -q", "mkdocs build --strict"):
        return ".ci/run"
    return "unknown"
