"""The native vector env (``make_vec(..., vectorization_mode="vector_entry_point")``) is exactly
N scalar envs: for every registered id, robot i equals ``gym.make(id)`` reset with seed s + i and
autoreset on the step after its episode ends (Gymnasium's NEXT_STEP), at every step, in
observation, reward, terminated, truncated and info, across autoresets. The reference is
Gymnasium's own ``SyncVectorEnv`` over ``gym.make`` envs (its infos batched by its own
``_add_info``), and robot 0 is also checked against a bare ``gym.make`` env stepped by hand.
Then the vector env's spaces, dtypes and API rules, env_checker style."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from gymnasium.utils.env_checker import data_equivalence
from gymnasium.utils.passive_env_checker import check_obs, data_shares_objects
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from gymnasium.vector.utils import batch_space

import ciberrato_gym  # noqa: F401  (registers the envs)
from ciberrato_gym.envs.vector import CiberRatoVectorEnv
from ciberrato_gym.physics.batch_ir import BatchIR
from ciberrato_gym.physics.batch_los import BatchLOS

ENV_IDS = [i for i in gym.registry if i.startswith("CiberRato")]


@pytest.fixture(autouse=True)
def _batched_kernels_at_any_size(monkeypatch: pytest.MonkeyPatch) -> None:
    """The batched sensing kernels serve only large batches by default; here they serve every
    batch, so these N-robot runs check them against the scalar envs."""
    monkeypatch.setattr(BatchIR, "min_batch", 1)
    monkeypatch.setattr(BatchLOS, "min_batch", 1)


N = 3
STEPS = 300
SIM_TIME = 45  # short episodes: several truncations (§2.2 SimTime) besides the Finish terminations
FINISH_SHARE = 0.01  # how often an LED channel is > 0 (Finish ends C2–C4 episodes, §2.4)


def _actions(n_actions: int, steps: int, seed: int) -> np.ndarray:
    """Motor powers uniform in [-1, 1]; LED channels mostly off, so episodes run a while."""
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1.0, 1.0, (steps, N, n_actions)).astype(np.float32)
    actions[:, :, 2:] = np.where(rng.random((steps, N, n_actions - 2)) < FINISH_SHARE, 1.0, -1.0)
    return actions


def _short_run(env_id: str) -> dict[str, Any]:
    """The id's own parameters with a short SimTime (every sub-env gets the same kwargs)."""
    return {"params": gym.make(env_id).unwrapped.params.replace(sim_time=SIM_TIME)}  # type: ignore[attr-defined]


def _compare(env_id: str, kwargs: dict[str, Any], seed: int, kernels: dict[str, Any] | None = None) -> dict[str, int]:
    """``kernels``: the vector env's sensing kernels (``ir_kernel``, ``los_kernel``; default its own)."""
    vec = gym.make_vec(env_id, num_envs=N, vectorization_mode="vector_entry_point", **kwargs, **(kernels or {}))
    sync = gym.make_vec(env_id, num_envs=N, vectorization_mode="sync", **kwargs)
    assert isinstance(vec.unwrapped, CiberRatoVectorEnv) and isinstance(sync, SyncVectorEnv)
    solo = gym.make(env_id, **kwargs)  # robot 0, stepped by hand with the NEXT_STEP rule
    got, want = vec.reset(seed=seed), sync.reset(seed=seed)
    assert data_equivalence(got, want, exact=True)
    solo_obs, solo_info = solo.reset(seed=seed)
    _assert_robot0(got, (solo_obs, solo_info))
    ended, counts = False, {"terminated": 0, "truncated": 0}
    for actions in _actions(int(vec.single_action_space.shape[0]), STEPS, seed):  # type: ignore[index]
        got, want = vec.step(actions), sync.step(actions)
        assert data_equivalence(got, want, exact=True), f"{env_id}: vector and scalar envs differ"
        if ended:
            solo_obs, solo_info = solo.reset()
            solo_out: tuple[Any, ...] = (0.0, False, False)
        else:
            solo_obs, *solo_out, solo_info = solo.step(actions[0])
        _assert_robot0((got[0], got[4]), (solo_obs, solo_info))
        assert (got[1][0], got[2][0], got[3][0]) == tuple(solo_out), f"{env_id}: robot 0 differs from gym.make's"
        ended = bool(got[2][0] or got[3][0])
        counts["terminated"] += int(got[2].sum())
        counts["truncated"] += int(got[3].sum())
    vec.close(), sync.close(), solo.close()
    return counts


def _assert_robot0(batched: tuple[Any, Any], single: tuple[Any, Any]) -> None:
    """Row 0 of the batched observation and info is the scalar env's observation and info."""
    obs, info = batched
    want_obs, want_info = single
    for key, value in want_obs.items():
        assert np.array_equal(obs[key][0], value), key
    assert _unbatched(info, 0) == want_info


def _unbatched(info: dict[str, Any], i: int) -> dict[str, Any]:
    """Sub-env i's info out of a batched one (the keys its ``_key`` mask marks)."""
    out = {}
    for key, value in info.items():
        if key.startswith("_") or not info[f"_{key}"][i]:
            continue
        out[key] = _unbatched(value, i) if isinstance(value, dict) else value[i]
    return out


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_vector_env_is_n_scalar_envs(env_id: str) -> None:
    counts = _compare(env_id, _short_run(env_id), seed=2026)
    # An episode lasts at most SimTime steps plus the autoreset step: every env ends several.
    assert counts["terminated"] + counts["truncated"] >= N * (STEPS // (SIM_TIME + 1))
    assert counts["truncated"] >= N


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_vector_env_with_the_compiled_kernels_is_n_scalar_envs(env_id: str) -> None:
    """The ``fast`` extra's numba kernels pass the same test (issue 23: a compiled kernel only if exact):
    ``make_vec(id, fast=True)``, the batches' kernels and each sub-env's, against plain scalar envs."""
    pytest.importorskip("numba")
    counts = _compare(env_id, _short_run(env_id), seed=2027, kernels={"fast": True})
    assert counts["terminated"] + counts["truncated"] >= N * (STEPS // (SIM_TIME + 1))


def test_registered_c4_default_run_with_finish_autoresets() -> None:
    counts = _compare("CiberRato-C4-v0", {}, seed=5)
    assert counts["terminated"] >= N  # Finish ends episodes (§2.4), then the next step resets


def test_max_episode_steps_truncates_as_time_limit_does() -> None:
    counts = _compare("CiberRato-C1-v0", {"max_episode_steps": 7}, seed=9)
    assert counts["truncated"] >= N * (STEPS // 8)


def test_make_vec_uses_the_native_env_by_default() -> None:
    for env_id in ENV_IDS:
        spec = gym.spec(env_id)
        assert spec.vector_entry_point is not None
    vec = gym.make_vec("CiberRato-C4-v0", num_envs=2)
    assert isinstance(vec.unwrapped, CiberRatoVectorEnv)
    assert vec.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    vec.close()


@pytest.mark.parametrize("env_id", ["CiberRato-v0", "CiberRato-C1-2324-v0", "CiberRato-C2-v0", "CiberRato-C4-v0"])
def test_spaces_dtypes_and_fresh_data(env_id: str) -> None:
    vec = gym.make_vec(env_id, num_envs=N)
    single = gym.make(env_id)
    assert vec.single_observation_space == single.observation_space
    assert vec.single_action_space == single.action_space
    assert vec.observation_space == batch_space(single.observation_space, N)
    assert vec.action_space == batch_space(single.action_space, N)
    obs, info = vec.reset(seed=3)
    check_obs(obs, vec.observation_space, "reset")
    vec.action_space.seed(3)
    for _ in range(20):
        step = vec.step(vec.action_space.sample())
        check_obs(step[0], vec.observation_space, "step")
        assert not data_shares_objects(obs, step[0])  # a fresh batch every call
        assert step[1].dtype == np.float64 and step[1].shape == (N,)
        assert step[2].dtype == np.bool_ and step[3].dtype == np.bool_
        obs = step[0]
    vec.close()


def test_api_rules() -> None:
    vec = gym.make_vec("CiberRato-C4-v0", num_envs=2)
    with pytest.raises(ResetNeeded):
        vec.step(np.zeros((2, 3), np.float32))
    a, _ = vec.reset(seed=[4, 9])
    b, _ = gym.make_vec("CiberRato-C4-v0", num_envs=2).reset(seed=[4, 9])
    assert data_equivalence(a, b, exact=True)
    with pytest.raises(ValueError, match="shape"):
        vec.step(np.zeros((3, 3), np.float32))
    bad = np.zeros((2, 3), np.float32)
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match=r"actions\[1\].*NaN"):
        vec.step(bad)
    assert [env.sim.time for env in vec.unwrapped.envs] == [0, 0]  # no sub-env stepped
    with pytest.raises(ValueError, match="seed"):
        vec.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match="num_envs"):
        gym.make_vec("CiberRato-C4-v0", num_envs=0)
    with pytest.raises(ValueError, match="max_episode_steps"):
        gym.make_vec("CiberRato-C4-v0", num_envs=1, max_episode_steps=0)
    vec.close()


def test_reset_mask_resets_only_the_masked_envs() -> None:
    vec = gym.make_vec("CiberRato-C4-v0", num_envs=2)
    vec.reset(seed=1)
    stepped = vec.step(np.tile([0.5, 0.5, -1.0], (2, 1)).astype(np.float32))[0]
    obs, info = vec.reset(seed=7, options={"reset_mask": np.array([False, True])})
    assert info["_time"].tolist() == [False, True]
    fresh, _ = gym.make("CiberRato-C4-v0").reset(seed=8)  # env 1 gets seed + 1
    assert np.array_equal(obs["ir"][1], fresh["ir"]) and np.array_equal(obs["ir"][0], stepped["ir"][0])
    vec.close()


def test_kernels_are_pluggable_and_the_scalar_path_stays() -> None:
    """``ir_kernel`` / ``los_kernel`` choose the batched sensing; ``None`` is each simulator's own
    (the scalar path): both give the same batch, step by step (a lab with beacons, noise on)."""
    batched = gym.make_vec("CiberRato-C4-v0", num_envs=N)
    scalar = gym.make_vec("CiberRato-C4-v0", num_envs=N, ir_kernel=None, los_kernel=None)
    assert batched.unwrapped.ir_kernel is not None and scalar.unwrapped.ir_kernel is None
    assert data_equivalence(batched.reset(seed=11), scalar.reset(seed=11), exact=True)
    for actions in _actions(3, 60, 11):
        assert data_equivalence(batched.step(actions), scalar.step(actions), exact=True)
    with pytest.raises(ValueError, match="ir_kernel"):
        gym.make_vec("CiberRato-C4-v0", num_envs=1, ir_kernel="numba")
    batched.close(), scalar.close()


def test_one_kernel_pair_per_lab_and_the_sub_envs_keep_their_end() -> None:
    """The sub-envs of one lab share one kernel pair (built once, ``PerLab``); and a sub-env whose
    episode ended in the vector env still repeats its end as a scalar env does: the observation
    the vector env returned for it that step."""
    built: list[object] = []

    def counting(world: Any) -> BatchIR:
        built.append(world)
        return BatchIR(world)

    vec = gym.make_vec("CiberRato-C4-v0", num_envs=N, ir_kernel=counting, **_short_run("CiberRato-C4-v0"))
    vec.reset(seed=4)
    assert len(built) == 1
    rng = np.random.default_rng(4)
    for _ in range(SIM_TIME + 1):
        actions = rng.uniform(-1.0, 1.0, (N, 3)).astype(np.float32)
        actions[:, 2] = -1.0
        obs, _, terminated, truncated, _ = vec.step(actions)
        if (terminated | truncated).any():
            break
    ended = np.flatnonzero(terminated | truncated)
    assert len(ended) and len(built) == 1
    for i in ended:
        with pytest.warns(UserWarning, match="after the episode ended"):
            repeated = vec.unwrapped.envs[i].step(actions[i])
        for key, value in repeated[0].items():
            assert np.array_equal(obs[key][i], value), key
    vec.close()


def test_requestable_sensors_are_n_scalar_envs_too() -> None:
    """With requestable sensors the Measures filter the readings (§5.1: none requested, none
    sent), so the vector env builds its batch from the Measures, not the robots' readings."""
    params = gym.make("CiberRato-C4-v0").unwrapped.params  # type: ignore[attr-defined]
    requestable = params.replace(
        sim_time=SIM_TIME, obstacle_requestable=True, compass_requestable=True, ground_requestable=True
    )
    vec = gym.make_vec("CiberRato-C4-v0", num_envs=1, params=requestable)
    assert not vec.unwrapped._verbatim
    vec.close()
    _compare("CiberRato-C4-v0", {"params": requestable}, seed=12)


def test_fast_vector_env_batches_with_the_compiled_kernels() -> None:
    """``fast=True`` puts the compiled kernels in place of the default numpy ones; others stay (None too)."""
    pytest.importorskip("numba")
    from ciberrato_gym.physics.fast_beacon import fast_sight
    from ciberrato_gym.physics.fast_ir import fast_ir

    vec: Any = gym.make_vec("CiberRato-C4-v0", num_envs=2, vectorization_mode="vector_entry_point", fast=True)
    assert (vec.unwrapped.ir_kernel, vec.unwrapped.los_kernel) == (fast_ir, fast_sight)
    assert all(env.sim.lone is not None for env in vec.unwrapped.envs)
    mine: Any = gym.make_vec("CiberRato-C4-v0", num_envs=2, vectorization_mode="vector_entry_point", fast=True,
                             ir_kernel=None)  # fmt: skip
    assert (mine.unwrapped.ir_kernel, mine.unwrapped.los_kernel) == (None, fast_sight)
