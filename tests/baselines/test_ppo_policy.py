"""PPO on the native vector env: the SB3 adapter behaves as SB3's own ``DummyVecEnv``, and a tiny run works.

The adapter (``baselines.rl.sb3_vec.GymnasiumVecEnv``) over ``gymnasium.make_vec`` must give, step
for step, what SB3's ``DummyVecEnv`` of the same ``gym.make`` envs gives: the same observations
(the reset one on the step an episode ends), rewards, dones, ``terminal_observation`` and
``TimeLimit.truncated`` infos, across autoresets (short episodes via ``max_episode_steps``).
"""

from __future__ import annotations

import json
from argparse import Namespace
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv

from baselines.rl import ppo_policy
from baselines.rl.sb3_vec import GymnasiumVecEnv, flatten_obs, split_infos

ENV = "ciberrato_gym:CiberRato-C1-2324-v0"  # a line lab: Box, MultiBinary and Discrete keys
KEYS = ("ir", "collision", "line")
N, EPISODE, STEPS = 3, 5, 12  # two autoresets in 12 steps


def _flat(obs: dict) -> np.ndarray:
    return flatten_obs(obs, KEYS, N)


def test_split_infos_keeps_only_the_masked_entries_and_nests() -> None:
    info = {
        "score": np.array([1.0, 2.0]),
        "_score": np.array([True, True]),
        "official": {"laps": np.array([0, 3]), "_laps": np.array([False, True])},
        "_official": np.array([False, True]),
    }
    assert split_infos(info, 2) == [{"score": 1.0}, {"score": 2.0, "official": {"laps": 3}}]


def test_the_adapter_steps_as_sb3s_dummy_vec_env_across_autoresets() -> None:
    native = GymnasiumVecEnv(gym.make_vec(ENV, num_envs=N, max_episode_steps=EPISODE), KEYS)
    dummy = DummyVecEnv([lambda: gym.make(ENV, max_episode_steps=EPISODE) for _ in range(N)])
    native.seed(7)
    dummy.seed(7)
    assert native.observation_space.shape == (4 + 1 + 7,) and native.action_space == dummy.action_space
    obs = native.reset()
    np.testing.assert_array_equal(obs, _flat(dummy.reset()))
    actions = np.random.default_rng(0).uniform(-1, 1, (STEPS, N, 2)).astype(np.float32)
    ended = 0
    for step, action in enumerate(actions, start=1):
        native.step_async(action)
        dummy.step_async(action)
        obs, rewards, dones, infos = native.step_wait()
        ref_obs, ref_rewards, ref_dones, ref_infos = dummy.step_wait()
        assert obs.shape == (N, 12) and obs.dtype == np.float32 and rewards.shape == dones.shape == (N,)
        np.testing.assert_array_equal(obs, _flat(ref_obs))  # the reset observation where done
        np.testing.assert_array_equal(rewards, ref_rewards)
        np.testing.assert_array_equal(dones, ref_dones)
        assert dones.all() == (step % EPISODE == 0)  # no step is lost to gymnasium's reset step
        for i in range(N):
            assert infos[i]["TimeLimit.truncated"] == ref_infos[i]["TimeLimit.truncated"]
            assert ("terminal_observation" in infos[i]) == bool(dones[i])
            if dones[i]:
                terminal = {k: np.asarray(v)[None] for k, v in ref_infos[i]["terminal_observation"].items()}
                np.testing.assert_array_equal(infos[i]["terminal_observation"], flatten_obs(terminal, KEYS, 1)[0])
                ended += 1
    assert ended == N * (STEPS // EPISODE)
    native.close()
    dummy.close()


def _args(out: Path, seed: int = 0) -> Namespace:
    return Namespace(id="CiberRato-C1-v0", steps=128, envs=2, seed=seed, out=out, minutes=None, n_steps=32, stack=2)


def test_a_seeded_run_is_reproducible(tmp_path: Path) -> None:
    """The same seed and steps give the same weights (the command in docs/ppo.md reproduces them)."""
    weights = []
    for name in ("a", "b"):
        ppo_policy.train(_args(tmp_path / name))
        model = PPO.load(tmp_path / name / ppo_policy.MODEL, device="cpu")
        weights.append(np.concatenate([p.detach().numpy().ravel() for p in model.policy.parameters()]))
    np.testing.assert_array_equal(weights[0], weights[1])


@pytest.mark.parametrize("env_id", ["CiberRato-C1-v0"])
def test_learn_save_load_evaluate_and_plot(tmp_path: Path, env_id: str) -> None:
    out, image = tmp_path / "run", tmp_path / "curve.png"
    argv = ["--id", env_id, "--steps", "200", "--envs", "2", "--n-steps", "50", "--stack", "2",
            "--eval-episodes", "1", "--eval-seed", "3", "--out", str(out), "--plot", str(image)]  # fmt: skip
    assert ppo_policy.main(argv) == 0
    result = json.loads((out / ppo_policy.RESULT).read_text())
    assert result["env_steps"] >= 200 and result["noise"]["motors_noise"] > 0  # the official noise is on
    for who in ("ppo_episodes", "baseline_episodes"):
        (episode,) = result[who]
        assert episode["seed"] == 3 and episode["cycles"] == 5000 and episode["loop_cells"] > 0
    assert result["baseline_policy"] == "classical"
    header = (out / ppo_policy.CURVE).read_text().splitlines()[0]
    assert header.split(",") == list(ppo_policy.CURVE_FIELDS)
    assert (out / ppo_policy.NORMALISER).is_file() and image.stat().st_size > 0


def test_bad_flags_are_one_line_errors(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="--envs must be at least 1"):
        ppo_policy.main(["--envs", "0", "--out", str(tmp_path)])
    with pytest.raises(ValueError, match="unknown env"):
        ppo_policy.main(["--id", "CiberRato-C9-v0", "--out", str(tmp_path)])
