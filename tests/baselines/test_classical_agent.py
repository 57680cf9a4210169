"""The classical agent end to end: seeded noisy C4 episodes, the UDP client's observations and actions."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import ciberrato_gym  # noqa: F401
from baselines.classical import ClassicalAgent
from baselines.classical.run import run_episode, summarise
from ciberrato_gym.mazesets import NAMED_C4, resolve_mazes
from ciberrato_gym.mazegen import named_mazes
from ciberrato_gym.protocol import parse_actions

CLIENT = Path(__file__).resolve().parents[2] / "baselines" / "classical" / "udp" / "client.py"


def _client():
    spec = importlib.util.spec_from_file_location("classical_client", CLIENT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("name", NAMED_C4)
def test_noisy_episode_is_perfect(name: str, tmp_path: Path) -> None:
    r = run_episode(named_mazes()[name], seed=7, out_base=tmp_path / "sol")
    assert r["finished"] and r["finished_at_start"]
    assert r["cycles"] < 5000
    assert r["collisions"] == 0
    assert r["map_score"] == r["map_max"]
    assert r["path_score"] == pytest.approx(1.0)
    assert (tmp_path / "sol.map").read_text().count("\n") == 27
    assert (tmp_path / "sol.path").read_text().startswith("0 0\n")


def test_agent_api_and_read_only_state() -> None:
    agent = ClassicalAgent()
    env = gym.make("ciberrato_gym:CiberRato-v0", leds=("end",), ir_angles=agent.ir_angles)
    obs, _ = env.reset(seed=0)
    agent.reset(seed=0)
    for _ in range(30):
        action = agent.act(obs)
        assert action.shape == (3,) and np.all(np.abs(action) <= 1.0)
        obs, *_ = env.step(action)
    assert agent.pose_estimate[0] > 0.5  # it set off eastwards
    assert isinstance(agent.heading_estimate, float)
    assert agent.plan[0] == agent.plan[-1] == (0, 0)
    assert len(agent.map_text().splitlines()) == 27
    for name in ("pose_estimate", "heading_estimate", "map", "plan"):
        with pytest.raises(AttributeError):
            setattr(agent, name, None)


def test_maze_resolution_and_summary() -> None:
    assert len(resolve_mazes("named")) == 6
    rows = summarise(
        [
            {"maze": "a/x-lab.xml", "finished": True, "finished_at_start": True, "cycles": c, "collisions": 0,
             "map_score": 1.0, "map_max": 1.0, "path_score": 1.0, "wall_s": 0.1}
            for c in (10, 30, 20)
        ]
    )  # fmt: skip
    assert rows[0]["cycles_median"] == 20 and rows[0]["cycles_worst"] == 30 and rows[0]["finished_pct"] == 100


def test_client_converts_measures_like_the_env() -> None:
    """The server's Measures, through the wire format and the layout the client derives from the
    Reply, give the env's observation (the client and the env share ``measures_to_obs``)."""
    from ciberrato_gym.protocol import (
        ObsLayout,
        encode,
        format_measures,
        format_reply,
        measures_to_obs,
        parse_measures,
        parse_reply,
    )

    env = gym.make("ciberrato_gym:CiberRato-v0", ir_angles=ClassicalAgent.ir_angles)
    obs, info = env.reset(seed=1)
    for _ in range(12):
        obs, *_ = env.step(np.array([0.8, 1.0]))
    reply = parse_reply(encode(format_reply(env.unwrapped.params, info["n_beacons"])))
    layout = ObsLayout.from_params(reply.params, len(ClassicalAgent.ir_angles), reply.n_beacons)
    measures = parse_measures(encode(format_measures(env.unwrapped.sim.measures(1))))
    got = measures_to_obs(measures, layout)
    assert measures.time == 12
    assert set(got) == set(obs)
    for key in obs:
        np.testing.assert_array_equal(np.asarray(got[key]), np.asarray(obs[key]), err_msg=key)


def test_client_actions() -> None:
    client = _client()
    action = parse_actions(client.actions_xml(np.array([1.0, -0.5, 1.0])).encode())
    assert action.left == pytest.approx(0.15) and action.right == pytest.approx(-0.075) and action.end_led
    assert parse_actions(client.actions_xml(np.array([0.0, 0.0, -1.0])).encode()).end_led is None


def test_agent_returns_home_and_finishes_before_its_time_limit() -> None:
    """A short SimTime: the agent gives up exploring in time, finishes at home, its files stay valid."""
    from ciberrato_gym.formats import parse_lab
    from ciberrato_gym.scoring.mapscore import score_map
    from ciberrato_gym.scoring.pathscore import score_path
    from ciberrato_gym.scoring.reference import planning_out

    agent = ClassicalAgent(sim_time=1200)
    env = gym.make("ciberrato_gym:CiberRato-v0", leds=("end",), ir_angles=agent.ir_angles)
    obs, info = env.reset(seed=3)
    agent.reset(n_targets=4)
    terminated = truncated = False
    while not (terminated or truncated):
        obs, _, terminated, truncated, info = env.step(agent.act(obs))
    x, y, _ = info["pose"]
    assert terminated and info["time"] < 1200 and info["collisions"] == 0
    assert (x - 3) ** 2 + (y - 11) ** 2 < 0.25
    reference = planning_out(parse_lab(named_mazes()["rmi-2425-C4"]), (3.0, 11.0))
    assert score_map(reference, agent.map_text()).score > 0
    path = score_path(reference, agent.path_text())
    assert path.error is None and path.score > 0


def test_missed_measures_are_predicted_with_the_persisting_command() -> None:
    """Real-time simulator: Measures 1 and 2 are missed; the command kept driving the robot."""
    agent = ClassicalAgent()
    env = gym.make("ciberrato_gym:CiberRato-v0", noise_free=True, leds=("end",), ir_angles=agent.ir_angles)
    obs, info = env.reset(seed=0)
    agent.reset()
    action = agent.act(obs, time=0)
    for _ in range(3):
        obs, _, _, _, info = env.step(action)
    agent.act(obs, time=3)
    x, y, _ = info["pose"]
    assert agent.time == 3
    assert agent.pose_estimate[:2] == pytest.approx((x - 3.0, y - 11.0), abs=1e-6)


def test_the_navigator_changes_phase_only_through_its_table() -> None:
    """Explore → return (nothing worth the time) → done (home); out of time ends either."""
    from baselines.classical.agent import PHASE_TABLE, Event, Phase

    assert PHASE_TABLE[Phase.EXPLORE, Event.NOTHING_WORTH_THE_TIME] is Phase.RETURN
    assert PHASE_TABLE[Phase.RETURN, Event.HOME] is Phase.DONE
    assert {PHASE_TABLE[p, Event.OUT_OF_TIME] for p in (Phase.EXPLORE, Phase.RETURN)} == {Phase.DONE}
    assert not any(phase is Phase.DONE for phase, _ in PHASE_TABLE)  # done is final
    source = Path(importlib.util.find_spec("baselines.classical.agent").origin).read_text()
    assert source.count("self.phase = ") == 2  # the reset and _change_phase, nothing else


def test_one_noisy_reading_at_time_0_does_not_end_the_run() -> None:
    """Seed 662 on the test maze gen-2000: the first front IR reading (0.9) says wall where the
    start cell is open, so the first map closes the start cell. The agent must keep reading and
    set off, not finish at cycle 1 with an empty map."""
    from ciberrato_gym.mazegen import benchmark_set, grid_for

    lab = next(p for p in benchmark_set("test") if p.name == "gen-2000-lab.xml")
    agent = ClassicalAgent()
    env = gym.make("ciberrato_gym:CiberRato-C4-v0", lab=lab, grid=grid_for(lab), ir_angles=agent.ir_angles)
    obs, info = env.reset(seed=662)  # a seed with that reading (about 1 in 400 draws it)
    agent.reset(seed=662, n_targets=info["n_beacons"])
    assert obs["ir"][0] > 0.8  # the misleading reading is still there
    for _ in range(40):
        obs, _, terminated, _, info = env.step(agent.act(obs))
        assert not terminated
    assert agent.phase.value == "explore" and info["pose"][0] > 3.2  # it has driven off east
