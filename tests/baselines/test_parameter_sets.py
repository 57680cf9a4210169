"""The named parameter sets of ``--gains`` are exactly the campaign results they cite.

``baselines/classical/parameter_sets.json`` names each set's source (a ``best.json`` of a tuning
campaign under ``baselines/rl/results/``); a set copied by hand could drift from what the tables
in docs/tuning.md and the README measured, so every value is checked against its source.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from baselines.classical.config import PARAMETER_SETS, PARAMETER_SETS_FILE, AgentConfig, parameter_set

ROOT = Path(__file__).resolve().parents[2]
ENTRIES = json.loads(PARAMETER_SETS_FILE.read_text(encoding="utf-8"))


@pytest.mark.parametrize("name", sorted(ENTRIES))
def test_each_named_set_is_its_campaigns_result(name: str) -> None:
    entry = ENTRIES[name]
    source = json.loads((ROOT / entry["source"]).read_text(encoding="utf-8"))["gains"]
    assert PARAMETER_SETS[name] == parameter_set(source)
    assert entry["about"]


def test_hand_is_the_original_agent_and_tuned_changes_it() -> None:
    assert PARAMETER_SETS["hand"][1] == AgentConfig()
    assert PARAMETER_SETS["tuned"] != PARAMETER_SETS["hand"]


def test_unknown_names_in_a_set_are_refused() -> None:
    with pytest.raises(ValueError, match="unknown parameter names"):
        parameter_set({"kp": 1.0, "home_wieght": -0.5})
