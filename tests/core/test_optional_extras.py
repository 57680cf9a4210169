"""A missing optional dependency names the extra that installs it (``errors.OPTIONAL_EXTRAS``).

Every module the code imports from an extra's distribution is listed, with an extra of
pyproject.toml that really installs it, so ``error: X is not installed ...; install it with:
pip install -e ".[EXTRA]"`` is never wrong.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

from ciberrato_gym.errors import OPTIONAL_EXTRAS, missing_extra

ROOT = Path(__file__).resolve().parents[2]
RUNTIME_EXTRAS = ("classical", "rl", "notebooks", "render", "web")  # not dev/test/docs: tools, not features
MODULE_OF = {"psycopg2-binary": "psycopg2", "stable-baselines3": "stable_baselines3"}  # when not the name


def extras() -> dict[str, set[str]]:
    """pyproject's optional dependencies: extra -> the top-level modules of its distributions."""
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    section = text.split("[project.optional-dependencies]", 1)[1].split("\n[", 1)[0]
    found = {}
    for name, items in re.findall(r"^(\w+) = \[(.*)\]", section, re.M):
        dists = [re.split(r"[<>=;\[ ]", d, maxsplit=1)[0] for d in re.findall(r'"([^"]+)"', items)]
        found[name] = {MODULE_OF.get(d, d.replace("-", "_")) for d in dists}
    return found


def imported_modules() -> set[str]:
    """The top-level modules that ciberrato_gym and baselines import."""
    names = set()
    for path in [*(ROOT / "ciberrato_gym").rglob("*.py"), *(ROOT / "baselines").rglob("*.py")]:
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    return names


def test_each_listed_module_is_installed_by_its_extra() -> None:
    declared = extras()
    for module, extra in OPTIONAL_EXTRAS.items():
        assert module in declared.get(extra, set()), f"{module}: extra {extra!r} does not install it"


def test_every_imported_module_of_an_extra_is_listed() -> None:
    optional = {m for extra in RUNTIME_EXTRAS for m in extras()[extra]}
    missing = sorted((optional & imported_modules()) - set(OPTIONAL_EXTRAS))
    assert not missing, f"imported but not in OPTIONAL_EXTRAS: {missing}"
    assert {"aiohttp": "web", "psycopg2": "rl"}.items() <= OPTIONAL_EXTRAS.items()


def test_a_missing_module_names_its_extra() -> None:
    err = ModuleNotFoundError("No module named 'aiohttp'", name="aiohttp")
    assert missing_extra(err) == (
        'aiohttp is not installed (an optional dependency); install it with: pip install -e ".[web]" '
        "(in the ciberrato-gym checkout)"
    )
