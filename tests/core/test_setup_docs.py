"""The README's set-up and the tuning page's commands say what they do (issues 12, 22).

The tuning command must reproduce the table of docs/tuning.md (it left the README): its settings are checked against the
``best.json`` of the campaign the table reports (``baselines/rl/results/cma``). The CPU build of
torch comes from PyTorch's own CPU index, and constraints.txt must not claim that a version pin
picks a CPU build.
"""

from __future__ import annotations

import json
import re
import shlex
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text(encoding="utf-8")
TUNING = (ROOT / "docs" / "tuning.md").read_text(encoding="utf-8")
# The exact command .ci/run runs (and greps the README for).
TEST_COMMAND = re.search(r"^TEST_COMMAND='(.*)'$", (ROOT / ".ci" / "run").read_text(), re.M).group(1)
CPU_INDEX = "pip install torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu"


def test_the_readme_says_how_to_get_the_cpu_build_before_the_test_command() -> None:
    assert TEST_COMMAND in README  # .ci/run greps for it verbatim
    assert CPU_INDEX in README
    assert README.index(CPU_INDEX) < README.index(TEST_COMMAND)


def test_constraints_pin_the_version_and_do_not_promise_a_cpu_build() -> None:
    text = (ROOT / "constraints.txt").read_text(encoding="utf-8")
    assert re.search(r"^torch==2\.13\.0$", text, re.M)
    assert "is a CPU build" not in text and "download.pytorch.org/whl/cpu" in text


def test_the_tuning_command_has_the_settings_of_the_table_it_reports() -> None:
    from baselines.rl.tune import _parser

    line = next(x for x in TUNING.splitlines() if x.startswith("python -m baselines.rl.tune --method cma "))
    args = _parser().parse_args(shlex.split(line)[3:])
    best = json.loads((ROOT / "baselines" / "rl" / "results" / args.method / "best.json").read_text(encoding="utf-8"))
    for key in ("budget", "workers", "seed", "episodes_per_eval"):
        assert getattr(args, key) == best[key], key


def test_the_tuning_doc_explains_the_reward_in_cycles() -> None:
    assert "−cycles/1000" in TUNING and "best reward -2." in TUNING


def test_the_readme_states_the_cost_of_the_test_command() -> None:
    after = README[README.index(TEST_COMMAND) :]
    assert re.search(r"\d+(–\d+)? minutes on 2 cores", after) and "Chromium" in after and "PostgreSQL" in after
