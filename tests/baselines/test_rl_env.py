"""GainTuningEnv's contract (gymnasium's and SB3's env checkers), the gain mapping and the reward."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("stable_baselines3")

from baselines.classical.control import Gains  # noqa: E402
from baselines.rl.env import GainTuningEnv  # noqa: E402
from baselines.rl.episodes import episode_reward, write_config  # noqa: E402
from baselines.rl.gains import (  # noqa: E402
    GAIN_NAMES,
    HAND_ACTION,
    RANGES,
    action_to_gains,
    gains_from_dict,
    gains_to_action,
)
from ciberrato_gym.mazegen import benchmark_set  # noqa: E402

HAND = Gains()


@pytest.fixture(scope="module")
def short_params(tmp_path_factory: pytest.TempPathFactory) -> str:
    """A C4 config with 300-cycle episodes, so the checkers' many steps stay quick."""
    return write_config(tmp_path_factory.mktemp("cfg") / "short-config.xml", 300)


def fake_runner(maze, seed, gains, params=None):
    """A deterministic stand-in episode: cycles depend on the gains and the seed only."""
    return {
        "maze": str(maze),
        "seed": seed,
        "finished": True,
        "finished_at_start": True,
        "cycles": 2000 + int(1000 * gains.kp) + seed % 7,
        "collisions": 0,
        "map_score": 10.0,
        "map_max": 10.0,
        "path_score": 1.0,
        "wall_s": 0.01,
    }


def test_gain_names_follow_the_dataclass_and_the_slides() -> None:
    assert GAIN_NAMES == ("kp", "kd", "kpss", "kdss", "kps", "kds", "kpr", "kdr")
    assert tuple(f.name for f in dataclasses.fields(Gains)) == GAIN_NAMES


def test_hand_gains_are_exactly_at_the_hand_action() -> None:
    assert HAND_ACTION.tolist() == [0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0]
    assert action_to_gains(HAND_ACTION) == HAND  # exact float equality, field by field
    assert action_to_gains(HAND_ACTION.astype(np.float32)) == HAND


def test_bounds_are_a_decade_either_side_or_zero_to_ten_times_the_p_partner() -> None:
    bounds = {r.name: r.bounds for r in RANGES}
    for name in ("kp", "kpss", "kdss", "kps", "kds", "kpr"):
        hand = getattr(HAND, name)
        assert bounds[name] == pytest.approx((hand / 10, hand * 10), rel=1e-12)
    assert bounds["kd"] == (0.0, pytest.approx(10 * HAND.kp))
    assert bounds["kdr"] == (0.0, pytest.approx(10 * HAND.kpr))
    # Outside [-1, 1] the action is clipped, not extrapolated.
    assert action_to_gains(np.full(8, 5.0)) == action_to_gains(np.ones(8))


@pytest.mark.parametrize("k", range(8))
def test_each_mapping_is_strictly_increasing(k: int) -> None:
    values = [RANGES[k].value(a) for a in np.linspace(-1.0, 1.0, 201)]
    assert all(b > a for a, b in zip(values, values[1:]))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=8, max_size=8))
def test_gains_to_action_inverts_action_to_gains(action: list[float]) -> None:
    assert gains_to_action(action_to_gains(action)) == pytest.approx(action, abs=1e-9)


def test_only_the_moved_component_changes_its_gain() -> None:
    for k, name in enumerate(GAIN_NAMES):
        action = HAND_ACTION.copy()
        action[k] = 0.5
        changed = {n for n in GAIN_NAMES if getattr(action_to_gains(action), n) != getattr(HAND, n)}
        assert changed == {name}


def test_gains_from_dict_rejects_unknown_names() -> None:
    assert gains_from_dict({"kp": 0.5}) == dataclasses.replace(HAND, kp=0.5)
    with pytest.raises(ValueError):
        gains_from_dict({"KPP": 1.0})


def test_reward_formula() -> None:
    ok = fake_runner("m", 0, HAND)
    ok.update(cycles=3000, collisions=2, map_score=9.0, path_score=0.8)
    assert episode_reward(ok) == pytest.approx(-3.0 - 0.2 - 5 * 0.1 - 5 * 0.2)
    failed = {**ok, "finished": False, "finished_at_start": False}
    assert episode_reward(failed) == pytest.approx(episode_reward(ok) - 2.0)
    # Quitting at the start after 200 cycles with an empty map and path must not beat a full run.
    quitter = {**ok, "cycles": 200, "collisions": 0, "map_score": 0.0, "path_score": 0.0}
    full = {**ok, "cycles": 5000, "collisions": 0, "map_score": 10.0, "path_score": 1.0}
    assert episode_reward(quitter) < episode_reward(full)


def test_gymnasium_check_env_passes(short_params: str) -> None:
    check_env(GainTuningEnv(mazes=[str(benchmark_set("train")[0])], params=short_params), skip_render_check=True)


def test_sb3_check_env_passes(short_params: str) -> None:
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    sb3_check_env(GainTuningEnv(mazes=[str(benchmark_set("train")[0])], params=short_params), warn=True)


def test_a_step_is_one_terminated_bandit_episode_with_the_action_s_gains() -> None:
    seen: list[Gains] = []

    def spy(maze, seed, gains, params=None):
        seen.append(gains)
        return fake_runner(maze, seed, gains, params)

    env = GainTuningEnv(episodes_per_step=3, runner=spy)
    obs, _ = env.reset(seed=1)
    action = np.linspace(-0.9, 0.9, 8).astype(np.float32)
    obs2, reward, terminated, truncated, info = env.step(action)
    assert terminated and not truncated
    assert obs.tolist() == obs2.tolist() == [0.0]
    assert seen == [action_to_gains(action)] * 3
    assert len(info["episodes"]) == 3
    assert reward == pytest.approx(np.mean([episode_reward(e) for e in info["episodes"]]))
    # Same seed, same mazes and episode seeds.
    env.reset(seed=1)
    assert env.step(action)[4]["episodes"] == info["episodes"]


def test_fixed_episodes_are_run_at_every_step() -> None:
    fixed = [("a-lab.xml", 5), ("b-lab.xml", 6)]
    env = GainTuningEnv(runner=fake_runner, fixed_episodes=fixed)
    env.reset(seed=0)
    for _ in range(2):
        info = env.step(np.zeros(8, dtype=np.float32))[4]
        assert [(e["maze"], e["seed"]) for e in info["episodes"]] == fixed
