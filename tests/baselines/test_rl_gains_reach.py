"""Every one of the 8 tuned gains reaches the agent's controllers and changes what it does.

The student harness's bug was that tuned constants never reached the controllers; here each gain
is moved through the tuning path (an action → ``action_to_gains`` → ``ClassicalAgent``) on a fixed
noisy scenario and the motor command sequence must change, while the hand action reproduces the
hand gains' sequence exactly.
"""

from __future__ import annotations

import numpy as np
import pytest
from agent_commands import agent_commands

import ciberrato_gym  # noqa: F401 - registers the envs
from baselines.classical.agent import ClassicalAgent
from baselines.classical.control import Gains
from baselines.rl.gains import GAIN_NAMES, HAND_ACTION, action_to_gains
from ciberrato_gym.mazegen import named_mazes

CYCLES = 400  # KD first acts near cycle 270, when a straight run first ends unsaturated
SEED = 3


def commands(gains: Gains, cycles: int = CYCLES) -> np.ndarray:
    """The agent's actions over the first ``cycles`` cycles of a fixed noisy C4 episode."""
    return agent_commands(ClassicalAgent(gains), named_mazes()["rmi-2425-C4"], cycles, SEED)


@pytest.fixture(scope="module")
def hand_commands() -> np.ndarray:
    return commands(Gains())


def moved(base: np.ndarray, k: int) -> np.ndarray:
    """``base`` with component ``k`` moved: a non-zero gain ×0.32, a zero one (a = −1) to a = 0.5 (KD 0.62)."""
    action = base.copy()
    action[k] = 0.5 if action[k] < 0 else action[k] - 0.5
    return action


def test_the_hand_action_drives_exactly_like_the_hand_gains(hand_commands: np.ndarray) -> None:
    assert np.array_equal(commands(action_to_gains(HAND_ACTION)), hand_commands)


@pytest.mark.parametrize("name", [n for n in GAIN_NAMES if n != "kds"])
def test_each_gain_changes_the_commands(name: str, hand_commands: np.ndarray) -> None:
    changed = commands(action_to_gains(moved(HAND_ACTION, GAIN_NAMES.index(name))))
    assert not np.array_equal(changed, hand_commands)


def test_kds_changes_the_commands_once_the_rotation_is_not_saturated() -> None:
    # At the hand KPS (0.02/°) the rotation PD saturates whenever a rotation runs (errors > 15°
    # give ≥ 0.3 > 0.15), so KDS is inert there; with KPS at its lowest it must act.
    low_kps = HAND_ACTION.copy()
    low_kps[GAIN_NAMES.index("kps")] = -1.0
    base = commands(action_to_gains(low_kps))
    assert not np.array_equal(commands(action_to_gains(moved(low_kps, GAIN_NAMES.index("kds")))), base)
