"""The README and the docs site (issue 22): a short README whose every link exists and whose every
command runs as written, pages that say what the code does (sensor indices, observation keys per
task, the command list), and an API reference that covers every module of ``ciberrato_gym``.

The site's strict build itself (``mkdocs build --strict``) is a step of ``.ci/run``.
"""

from __future__ import annotations

import importlib.util
import re
import shlex
from pathlib import Path

import gymnasium as gym
import numpy as np
from conftest import lab_xml, rect, wall_xml
from readme_commands import how_checked, readme_commands

import ciberrato_gym
from ciberrato_gym import cli
from ciberrato_gym.constants import IR_DEFAULT_ANGLES_DEG
from ciberrato_gym.envs.ciberrato_env import CiberRatoEnv

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text(encoding="utf-8")
DOCS = ROOT / "docs"
CI = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
TEST_COMMAND = re.search(r"^TEST_COMMAND='(.*)'$", CI, re.M).group(1)
LINK = re.compile(r"\]\(([^)\s#]+)(#[^)\s]*)?\)")


def _hooks():
    spec = importlib.util.spec_from_file_location("docs_hooks", DOCS / "hooks.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _nav_pages() -> set[str]:
    """Every page named in mkdocs.yml's nav (paths relative to docs/)."""
    text = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    nav = text[text.index("\nnav:") :]
    return set(re.findall(r":\s+(\S+\.md)\s*$", nav, re.M))


# --- the README ---------------------------------------------------------------------------------


def test_the_readme_is_short() -> None:
    assert len(README.splitlines()) <= 200


def test_every_link_of_the_readme_exists_and_every_page_is_in_the_site() -> None:
    targets = [m.group(1) for m in LINK.finditer(README) if "://" not in m.group(1)]
    assert len(targets) > 20
    for target in targets:
        assert (ROOT / target).exists(), f"README links to {target}, which does not exist"
        if target.startswith("docs/") and target.endswith(".md"):
            assert target.removeprefix("docs/") in _nav_pages(), f"{target} is not in mkdocs.yml's nav"


def test_every_anchor_the_readme_links_exists() -> None:
    for match in LINK.finditer(README):
        target, anchor = match.group(1), match.group(2)
        if anchor and target.endswith(".md") and "://" not in target:
            headings = re.findall(r"^#+ (.+)$", (ROOT / target).read_text(encoding="utf-8"), re.M)
            slugs = {re.sub(r"[^\w\- ]", "", h).strip().lower().replace(" ", "-") for h in headings}
            assert anchor[1:] in slugs, f"README links to {target}{anchor}"


def test_the_readme_ten_line_loop_runs_as_written(capsys) -> None:
    code = re.search(r"## Ten lines\n\n```python\n(.*?)```", README, re.S).group(1)
    assert len(code.strip().splitlines()) <= 12
    exec(compile(code, "README.md", "exec"), {"__name__": "__main__"})
    printed = capsys.readouterr().out
    assert "'cycles': " in printed and "'map_score': " in printed


def test_every_readme_command_is_run_here_or_by_ci() -> None:
    commands = readme_commands()
    assert TEST_COMMAND in README
    unknown = [c for c in commands if how_checked(c) == "unknown"]
    assert not unknown, f"README commands that nothing runs: {unknown}"
    for command in commands:
        if how_checked(command) == ".ci/run":
            install = shlex.split(command)
            if install[:3] == ["pip", "install", "-e"] or install[:4] == ["pip", "install", "-q", "-e"]:
                extras = re.search(r"\[(.*)\]", command).group(1).split(",")
                ci_installs = re.findall(r'pip install -q -e "\.\[([^\]]*)\]"', CI)
                ci_extras = {e for group in ci_installs for e in group.split(",")}
                assert set(extras) <= ci_extras, f"{command}: .ci/run does not install {extras}"
            else:
                assert command in CI, f"{command} is not a step of .ci/run"


def test_ci_builds_the_docs_in_strict_mode_without_changing_the_test_command() -> None:
    assert 'pip install -q -e ".[docs]"' in CI and "mkdocs build --strict" in CI
    assert (
        TEST_COMMAND
        == 'pip install -q -e ".[dev,classical,rl,notebooks,web,fast]" -c constraints.txt && python -m pytest -q'
    )


# --- the pages --------------------------------------------------------------------------------


def test_every_page_of_the_site_is_in_the_nav() -> None:
    pages = {p.relative_to(DOCS).as_posix() for p in DOCS.rglob("*.md")}
    assert pages == _nav_pages()


def test_the_sensors_page_names_the_ir_indices_as_the_env_orders_them() -> None:
    page = (DOCS / "sensors.md").read_text(encoding="utf-8")
    rows = re.findall(r"^\| (\d) \| ([+−]?\d+)° \|", page, re.M)
    angles = tuple(float(angle.replace("−", "-")) for _, angle in rows)
    assert [int(i) for i, _ in rows] == list(range(4))
    assert angles == IR_DEFAULT_ANGLES_DEG == gym.make("ciberrato_gym:CiberRato-v0").unwrapped.ir_angles


def test_obs_ir_index_i_is_the_sensor_at_ir_angles_i(tmp_path: Path) -> None:
    """A wall 1.2 above a robot facing +x: the +60° sensor (left, counter-clockwise) sees it, −60° does not."""
    lab, grid = tmp_path / "lab.xml", tmp_path / "grid.xml"
    lab.write_text(lab_xml(wall_xml(rect(3, 6.2, 7, 6.4))))
    grid.write_text('<Grid><Position X="5" Y="5" Dir="0"/></Grid>')
    obs, _ = CiberRatoEnv(lab=str(lab), grid=str(grid), noise_free=True).reset(seed=0)
    front, left, right, back = obs["ir"]
    assert left > 1.0 > right  # the wall is within 1 unit of the left sensor only
    reversed_angles = tuple(reversed(IR_DEFAULT_ANGLES_DEG))
    flipped, _ = CiberRatoEnv(lab=str(lab), grid=str(grid), noise_free=True, ir_angles=reversed_angles).reset(seed=0)
    assert np.array_equal(flipped["ir"], obs["ir"][::-1])


def test_the_sensors_page_lists_each_tasks_observation_keys() -> None:
    page = (DOCS / "sensors.md").read_text(encoding="utf-8")
    table = page[page.index("## Which task has which sensor") :].split("\n## ")[0]
    listed: dict[str, list[str]] = {}
    for ids, keys in re.findall(r"^\| (`.*`) \| ([a-z_, ]+) \|$", table, re.M):
        for env_id in re.findall(r"`([^`]+)`", ids):
            listed[env_id] = keys.split(", ")
    assert sorted(listed) == sorted(ciberrato_gym.ENV_SPECS)
    for env_id, keys in listed.items():
        assert sorted(gym.make(f"ciberrato_gym:{env_id}").observation_space.spaces) == keys, env_id


def test_the_command_line_page_lists_every_command_and_runner() -> None:
    page = (DOCS / "cli.md").read_text(encoding="utf-8")
    for name in cli.COMMANDS:
        assert f"| `{name}" in page, name
    for module in cli.BASELINE_RUNNERS:
        assert f"`python -m {module}`" in page, module


def test_the_api_reference_covers_every_module_of_the_package() -> None:
    hooks = _hooks()
    modules = hooks.top_level_modules(ROOT)
    assert {"ciberrato_gym.envs", "ciberrato_gym.scoring", "ciberrato_gym.rollout"} <= set(modules)
    # Each is on a page of docs/api/, or listed by the build on api/index.md (hooks.undocumented).
    index = (DOCS / "api" / "index.md").read_text(encoding="utf-8")
    assert hooks.OTHER_MODULES in index
    named = hooks.documented(DOCS / "api")
    for module in modules:
        assert module in named or module in hooks.undocumented(ROOT), module
    assert "ciberrato_gym" in named  # the package's own names: ENV_SPECS, __version__
