"""The search space: the hand vector is exactly today's agent, and every parameter reaches the agent.

Like ``test_rl_gains_reach.py`` for the gains: each structural parameter is moved through the
tuning path (a vector → ``vector_to_params`` → ``ClassicalAgent``) on a fixed noisy scenario and
the motor commands must change. A short ``sim_time`` makes the return-home time model decide
within the scenario (with 5000 cycles it only acts near the end of a run); ``visit_radius`` first
matters after ~1200 cycles of rmi-2425-C4, ``turn_cost`` needs a maze with a cheaper way round
(training maze gen-1000); the exploration order (``home_weight``, ``endgame_cells``) and the arc
option ``long_arc_radius`` on 800 cycles of gen-1000, where the route has turns followed by
straight runs, and ``reverse_arcs`` on 1200, by when it has reversed runs that turn; ``quick_reverse`` (with a
visit radius that lets it act) on 1500 cycles of gen-1000.
"""

from __future__ import annotations

import numpy as np
import pytest
from agent_commands import agent_commands

import ciberrato_gym  # noqa: F401 - registers the envs
from baselines.classical.agent import ClassicalAgent
from baselines.classical.config import RANGES, AgentConfig
from baselines.classical.control import Gains
from baselines.rl.space import CONFIG_NAMES, DIM, HAND_VECTOR, PARAM_NAMES, params_from_dict, vector_to_params
from ciberrato_gym.mazegen import benchmark_set, named_mazes

SEED = 3
DEFAULT_SCENARIO = ("rmi-2425-C4", 600, 700)  # maze, cycles, the agent's sim_time
SCENARIOS = {
    "visit_radius": ("rmi-2425-C4", 1300, 5000),
    "turn_cost": ("gen-1000", 600, 5000),
    **{name: ("gen-1000", 800, 5000) for name in ("home_weight", "endgame_cells", "long_arc_radius")},
    "reverse_arcs": ("gen-1000", 1200, 5000),
    "quick_reverse": ("gen-1000", 1500, 5000),
}
# Parameters that act only together with another one: a turn-back reverses at once only in a
# visited cell, and with visit_radius ≤ settled_distance the robot has settled by then anyway.
TOGETHER_WITH = {"quick_reverse": {"visit_radius": 1.0}}


def _lab(name: str):
    labs = {**named_mazes(), **{p.stem.removesuffix("-lab"): p for p in benchmark_set("train")}}
    return labs[name]


def commands(vector: np.ndarray, scenario: tuple[str, int, int] = DEFAULT_SCENARIO) -> np.ndarray:
    gains, config = vector_to_params(vector)
    maze, cycles, sim_time = scenario
    lab = _lab(maze)
    return agent_commands(ClassicalAgent(gains, sim_time=sim_time, config=config), lab, cycles, SEED)


@pytest.fixture(scope="module")
def hand_commands() -> dict[tuple[str, int, int], np.ndarray]:
    return {s: commands(HAND_VECTOR, s) for s in {DEFAULT_SCENARIO, *SCENARIOS.values()}}


def test_the_hand_vector_is_the_hand_gains_and_the_original_structure() -> None:
    assert vector_to_params(HAND_VECTOR) == (Gains(), AgentConfig())
    assert np.all(HAND_VECTOR[len(PARAM_NAMES) - len(CONFIG_NAMES) :] == 0.0)


def test_every_component_stays_in_its_documented_range_and_is_monotonic() -> None:
    grid = np.linspace(-1.0, 1.0, 21)
    for k, r in enumerate(RANGES):
        values = []
        for u in grid:
            v = HAND_VECTOR.copy()
            v[len(PARAM_NAMES) - len(CONFIG_NAMES) + k] = u
            values.append(getattr(vector_to_params(v)[1], r.name))
        assert values[0] == pytest.approx(r.low) and values[-1] == pytest.approx(r.high), r.name
        assert all(a <= b for a, b in zip(values, values[1:])), r.name
        assert all(isinstance(x, int) for x in values) == r.integer, r.name


def test_unknown_parameter_names_are_refused() -> None:
    with pytest.raises(ValueError, match="unknown parameter names"):
        params_from_dict({"kp": 1.0, "crusie_power": 0.5})
    with pytest.raises(ValueError, match=f"expected {DIM} components"):
        vector_to_params(np.zeros(3))


@pytest.mark.parametrize("name", CONFIG_NAMES)
def test_each_structural_parameter_changes_the_commands(name: str, hand_commands: dict) -> None:
    k, scenario = PARAM_NAMES.index(name), SCENARIOS.get(name, DEFAULT_SCENARIO)
    base = HAND_VECTOR.copy()
    for other, u in TOGETHER_WITH.get(name, {}).items():
        base[PARAM_NAMES.index(other)] = u
    hand = hand_commands[scenario] if name not in TOGETHER_WITH else commands(base, scenario)
    changed = []
    for u in (-1.0, 1.0):
        v = base.copy()
        v[k] = u
        if vector_to_params(v)[1] != vector_to_params(base)[1]:
            sent = commands(v, scenario)
            changed.append(sent.shape != hand.shape or not np.array_equal(sent, hand))
    assert any(changed), f"{name} never changed what the agent sends"
