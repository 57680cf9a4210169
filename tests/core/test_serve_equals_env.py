"""``serve --sync`` and ``gym.make`` give the same run, cycle for cycle, for every registered id (issue 20).

For each id the same lab, grid and parameters (the id's official files, SimTime cut to a few
hundred cycles) and the same pre-drawn action sequence (seeded: motors, and the LEDs the task
offers, with one Finish in the noisy run) run twice: through ``gym.make(id)`` and through a real
``serve --sync`` server on 127.0.0.1 (its flags parsed as the command parses them), driven by a
UDP client that sends the env's action × MAX_POWER. Both draw the same random numbers: the
server's ``--seed`` is the seed ``reset(seed=)`` gave the env's Simulator. At every cycle:

* the served Measures equal the env's ``Simulator.measures`` (both through
  ``ciberrato_gym.protocol``: the datagram's bytes, parsed);
* ``measures_to_obs`` of the served Measures is the env's observation;
* the live score (the served Measures' ``<Score>`` and the server's ``--log``) is ``info["score"]``;
* the log's robot state, collision count and pose are the env's (finished, collisions).

At the end the loop scorers' laps agree (one more run replays the line follower's first lap of
the 2022/23 loop). Each id runs noise-free (with ScoreSensor on, so that the Measures carry the
score) and with the official noise (the official config as shipped). The 2024/25 C1 files
copied into a folder named ``x-2122/`` run the same way under ``--scoring 1 --loop-order 2425``.
No shipped config makes a sensor requestable and the env sends no sensor requests, so neither
side requests any.

One difference is by design and not asserted: in a lab without lines the env does not compute
the line sensor (its observation has no ``line``; ``Simulator(line_sensor=False)``), while the
server computes it in every lab as the original does (§5.7), so there the served LineSensor
field is left out of the comparison.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from clients.croblink_like import CRobLinkAngs
from clients.harness import serving

import ciberrato_gym
from ciberrato_gym import protocol as P
from ciberrato_gym.constants import MAX_POWER
from ciberrato_gym.formats import SimParams, parse_params
from ciberrato_gym.formats.params import params_to_xml
from ciberrato_gym.logread import read_log
from ciberrato_gym.resources import preset
from ciberrato_gym.scoring.control import c1_loop
from ciberrato_gym.server.cli import build_parser, check_flags, config_from_args

IDS = sorted(i for i in gym.registry if i.startswith("CiberRato"))
CYCLES = 240  # SimTime of every run: a few hundred cycles keep the file fast
LAP_CYCLES = 1600  # the line follower's first lap of the 2022/23 C1 loop: about 1500 cycles
FINISH_AT = 200  # the noisy run sends Finish here (tasks with an EndLed channel)
SEED = 20
LEDS = ("end", "returning", "visiting")  # every LED channel: the tasks score EndLed, mode 0 ReturningLed
RECV_BYTES = 65536
TIMEOUT_S = 30.0  # the client's receive and the server's answer wait: generous, never reached


@dataclass
class Run:
    """What one side of a run showed at each cycle (by Time)."""

    measures: dict[int, bytes] = field(default_factory=dict)  # the datagram (env: the one it would send)
    obs: dict[int, dict[str, Any]] = field(default_factory=dict)
    score: dict[int, int] = field(default_factory=dict)  # the live score (served: the Measures' Score)
    log_score: dict[int, int] = field(default_factory=dict)  # served: the --log's
    state: dict[int, tuple[str, int, str]] = field(default_factory=dict)  # robot state, collisions, pose
    laps: int | None = None
    end: int = 0  # the last Time of the episode


def _leds(env_id: str) -> tuple[str, ...]:
    # The bare env has no task, so no scorer; the server's mode 0 would act on ReturningLed (§8.6).
    return ("end",) if env_id == "CiberRato-v0" else LEDS


def _official(env_id: str) -> tuple[Path, Path, SimParams, Any]:
    """The id's shipped lab, grid and config, and its task (scoring mode, loop order)."""
    env = gym.make(f"ciberrato_gym:{env_id}")
    core: Any = env.unwrapped
    year, variant = getattr(core, "year", None), getattr(core, "variant", None)
    lab, grid, _ = preset(year, variant) if year else preset()
    env.close()
    return lab, grid, core.params, core


def _param_file(folder: Path, params: SimParams) -> Path:
    """``params`` as a config file the server reads back exactly (checked)."""
    text = params_to_xml(params, 0).replace("\n/>", f'\n\t\tLineSensorTrueProb="{params.line_sensor_true_prob!r}"\n/>')
    path = folder / "config.xml"
    path.write_text(text)
    assert replace(parse_params(path), source=params.source) == params
    return path


def _actions(env_id: str, n_actions: int, noisy: bool) -> list[np.ndarray]:
    """A seeded action sequence: motor segments of 5–30 cycles (mostly forward, now and then
    backward), LEDs switched per segment, Finish only at ``FINISH_AT`` of the noisy run."""
    rng = np.random.default_rng(zlib.crc32(env_id.encode()) + noisy)
    actions: list[np.ndarray] = []
    while len(actions) < CYCLES:
        base = rng.uniform(0.3, 1.0) * (-1 if rng.random() < 0.1 else 1)
        turn = rng.uniform(-0.6, 0.6)
        leds = rng.choice([-1.0, 1.0], size=n_actions - 2)
        for _ in range(int(rng.integers(5, 31))):
            a = np.array([base - turn, base + turn, *leds], dtype=np.float32).clip(-1, 1)
            if n_actions > 2:
                a[2] = 1.0 if noisy and len(actions) + 1 == FINISH_AT else -1.0
            actions.append(a)
    return actions[:CYCLES]


def _env_run(
    env_id: str, files: tuple[Path, Path, Path], leds: tuple[str, ...], actions: list[np.ndarray], **kw: Any
) -> tuple[Run, int, Any]:
    """The env's run, the seed its Simulator got, and the env (closed); ``kw``: more of gym.make's."""
    lab, grid, param = files
    env = gym.make(f"ciberrato_gym:{env_id}", lab=lab, grid=grid, params=param, leds=leds, **kw)
    core: Any = env.unwrapped
    obs, info = env.reset(seed=SEED)
    sim_seed = int(core.sim.seed)  # what reset(seed=) seeded the Simulator with
    run = Run()

    def note(obs: dict[str, Any], info: dict[str, Any]) -> None:
        t, robot = info["time"], core.robot
        run.measures[t] = P.encode(P.format_measures(core.sim.measures(robot.id)))
        run.obs[t] = obs
        if "score" in info:
            run.score[t] = info["score"]
        run.state[t] = (robot.state.value, info["collisions"], P.pose_attrs(robot))
        run.end = t

    note(obs, info)
    for action in actions:
        obs, _, terminated, truncated, info = env.step(action)
        note(obs, info)
        if terminated or truncated:
            break
    if "laps" in info.get("official", {}):
        run.laps = info["official"]["laps"]
    env.close()
    return run, sim_seed, core


def _serve_argv(files: tuple[Path, Path, Path], task: Any, seed: int, log: Path) -> list[str]:
    lab, grid, param = files
    scoring = getattr(task, "scoring", None)
    argv = ["--lab", str(lab), "--grid", str(grid), "--param", str(param), "--scoring", str(scoring or 0)]
    if scoring == 1:
        argv += ["--loop-order", task.loop_order]
    timeouts = ["--sync-timeout", str(1000 * TIMEOUT_S), "--sync-silence", str(TIMEOUT_S), "--grace", "0"]
    return [*argv, "--sync", "--autostart", "--seed", str(seed), "--log", str(log), "--host", "127.0.0.1",
            "--port", "0", "--quiet", *timeouts]  # fmt: skip


def _datagram(action: np.ndarray, leds: tuple[str, ...]) -> str:
    """The env's action as a client sends it: powers × MAX_POWER, written to read back exactly."""
    left, right = float(action[0]) * MAX_POWER, float(action[1]) * MAX_POWER
    attrs = [f'LeftMotor="{left!r}"', f'RightMotor="{right!r}"']
    names = dict(zip(("end", "returning", "visiting"), P.LED_ATTRS))
    attrs += [f'{names[name]}="{P.on_off(bool(value > 0))}"' for name, value in zip(leds, action[2:])]
    return "<Actions " + " ".join(attrs) + "/>"


def _served_run(argv: list[str], tmp: Path, ir_angles: tuple[float, ...], layout: P.ObsLayout,
                leds: tuple[str, ...], actions: list[np.ndarray], end: int) -> Run:  # fmt: skip
    args = build_parser().parse_args(argv)
    assert check_flags(args) is None
    cfg = replace(config_from_args(args), workdir=tmp)
    run = Run()
    with serving(cfg) as (server, _):  # on leaving: shut down and joined
        link = CRobLinkAngs("samepath", 0, list(ir_angles), port=server.port, timeout=TIMEOUT_S)
        try:
            for t in range(end + 1):
                raw = link.sock.recv(RECV_BYTES)
                m = P.parse_measures(raw)
                assert m.time == t, f"served Time {m.time}, expected {t}"
                run.measures[t], run.obs[t] = raw, P.measures_to_obs(m, layout)
                if m.score is not None:
                    run.score[t] = m.score.score
                if t < end:
                    link.send(_datagram(actions[t], leds))
            if end < cfg.params.sim_time:  # the run goes on: one more cycle writes the log's entry `end`
                link.send(_datagram(actions[end], leds))
                link.sock.recv(RECV_BYTES)
        finally:
            link.close()
    run.end = end
    log = read_log(cfg.log_path)  # type: ignore[arg-type]
    assert log.error is None, log.error
    for t, (robot,) in log.entries:
        if t <= end:
            run.state[t] = (robot.state, robot.collisions, 'X="{}" Y="{}" Dir="{}"'.format(*robot.pos))
            run.log_score[t] = robot.signed_score
    laps = getattr(server.sim.scorer, "laps", None)
    run.laps = laps(1) if callable(laps) else None
    return run


def _same_measures(served: bytes, own: bytes, line_sensor: bool, where: str) -> None:
    if line_sensor:
        assert served == own, where
        return
    # the env's Simulator leaves the line sensor off in a lab without lines (see the docstring)
    a, b = P.parse_measures(served), P.parse_measures(own)
    assert b.line == "0" * 7, where
    assert replace(a, line=b.line) == b, where


def _assert_same_obs(got: dict[str, Any], expected: dict[str, Any], where: str) -> None:
    assert set(got) == set(expected), where
    for key, value in expected.items():
        assert np.asarray(got[key]).dtype == np.asarray(value).dtype, f"{where}: {key}"
        np.testing.assert_array_equal(np.asarray(got[key]), np.asarray(value), err_msg=f"{where}: {key}")


def _compare(
    env_id: str,
    params: SimParams,
    task: Any,
    files_in: tuple[Path, Path],
    tmp: Path,
    noisy: bool,
    leds: tuple[str, ...] | None = None,
    actions: list[np.ndarray] | None = None,
    **make_kw: Any,
) -> Run:
    """Run ``env_id`` on both paths and assert every cycle equal; returns the env's run.

    ``leds`` and ``actions`` default to :func:`_leds` and :func:`_actions`; ``make_kw`` go to gym.make."""
    param = _param_file(tmp, params)
    files = (*files_in, param)
    leds = _leds(env_id) if leds is None else leds
    actions = _actions(env_id, 2 + len(leds), noisy) if actions is None else actions
    own, sim_seed, env = _env_run(env_id, files, leds, actions, **make_kw)
    layout = P.ObsLayout.from_spaces(env.observation_space.spaces)
    line_sensor, ir_angles = env.sim.line_sensor, env.ir_angles
    served = _served_run(_serve_argv(files, task, sim_seed, tmp / "run.log"), tmp, ir_angles, layout, leds,
                            actions, own.end)  # fmt: skip
    for t in range(own.end + 1):
        where = f"{env_id} ({'official noise' if noisy else 'no noise'}) cycle {t}"
        _same_measures(served.measures[t], own.measures[t], line_sensor, where)
        _assert_same_obs(served.obs[t], own.obs[t], where)
        state = own.state[t]
        if t == params.sim_time:  # the log's entry at SimTime names the state from before the last step
            state = (own.state[t - 1][0], *state[1:])
        assert served.state[t] == state, where
        if own.score:
            assert served.log_score[t] == own.score[t], where
            if params.score_sensor:
                assert served.score[t] == own.score[t], where
    assert served.laps == own.laps
    return own


@pytest.mark.parametrize("noisy", [False, True], ids=["no-noise", "official-noise"])
@pytest.mark.parametrize("env_id", IDS)
def test_serve_sync_gives_the_env_run(env_id: str, noisy: bool, tmp_path: Path) -> None:
    lab, grid, params, task = _official(env_id)
    params = params.replace(sim_time=CYCLES)
    if not noisy:  # with the score in the Measures where the env has one (the bare env has no scorer)
        params = params.without_noise().replace(score_sensor=getattr(task, "scoring", None) is not None)
    own = _compare(env_id, params, task, (lab, grid), tmp_path, noisy)
    finishes = noisy and "end" in _leds(env_id)
    assert own.end == (FINISH_AT if finishes else CYCLES)
    assert own.state[own.end][0] == ("Finished" if finishes else "Stopped")
    assert len({pose for _, _, pose in own.state.values()}) > CYCLES // 4  # the robot really moved


def test_mode_0_returning_led_acts_in_the_env_as_in_serve(tmp_path: Path) -> None:
    """``gym.make(C4, scoring=0)`` against ``serve --scoring 0``: mode 0's ReturningLed rule
    (§8.6: it finishes a robot that has not visited every target) changes the robot's state in
    the env too. The env plugs its scorer in at its first reset, after the Simulator is built."""
    lab, grid, _, _ = _official("CiberRato-C4-v0")
    env = gym.make("ciberrato_gym:CiberRato-C4-v0", scoring=0)
    task: Any = env.unwrapped
    env.close()
    params = task.params.replace(sim_time=CYCLES).without_noise().replace(score_sensor=True)
    actions = _actions("CiberRato-C4-v0", 2 + len(LEDS), noisy=False)
    for k, a in enumerate(actions):  # ReturningLed first switched on at cycle 30, nothing visited
        a[3] = 1.0 if k >= 30 else -1.0
    own = _compare("CiberRato-C4-v0", params, task, (lab, grid), tmp_path, False, LEDS, actions, scoring=0)
    assert own.end == 31  # Finished by ReturningLed, the episode's end (§2.4)
    assert own.state[own.end][0] == "Finished"


def test_registry_has_every_challenge() -> None:
    assert len(IDS) == len(ciberrato_gym.ENV_SPECS) >= 20


def test_a_2425_c1_lab_in_a_folder_named_2122(tmp_path: Path) -> None:
    """The 2024/25 C1 files in ``x-2122/``: ``serve --scoring 1 --loop-order 2425`` and
    ``gym.make(C1, lab=...)`` walk the same loop (the 2425 rule, §8.1) and score the same."""
    import shutil

    folder = tmp_path / "x-2122"
    folder.mkdir()
    shipped = preset("rmi-2425", "C1")
    lab, grid, config = (Path(shutil.copy(f, folder / f.name)) for f in shipped)
    params = parse_params(config).replace(sim_time=CYCLES)
    env = gym.make("ciberrato_gym:CiberRato-C1-v0", lab=lab, grid=grid, params=config)
    task: Any = env.unwrapped
    env.close()
    assert task.loop_order == "2425"
    own = _compare("CiberRato-C1-v0", params, task, (lab, grid), tmp_path, noisy=True)
    start = (task.grid.positions[0].x, task.grid.positions[0].y)
    assert task.loop == c1_loop(task.lab, start, "2425")
    assert len(set(own.score.values())) > 2  # loop cells paid (and penalties): a real score to compare


def test_a_lap_of_the_line_loop_counts_the_same(tmp_path: Path) -> None:
    """Laps where there are some: the line follower's actions (``baselines/line``, recorded on the
    env) on the 2022/23 C1 loop with the official noise, replayed to both paths."""
    controller = pytest.importorskip("baselines.line.controller")
    env_id = "CiberRato-C1-2223-v0"
    lab, grid, params, task = _official(env_id)
    params = params.replace(sim_time=LAP_CYCLES)
    env = gym.make(f"ciberrato_gym:{env_id}", lab=lab, grid=grid, params=_param_file(tmp_path, params))
    policy = controller.make_policy(env)
    obs, info = env.reset(seed=SEED)
    policy.reset(obs, info)
    actions: list[np.ndarray] = []
    for _ in range(LAP_CYCLES):
        actions.append(policy.act(obs, info))
        obs, _, _, _, info = env.step(actions[-1])
    env.close()
    own = _compare(env_id, params, task, (lab, grid), tmp_path, noisy=True, leds=(), actions=actions)
    assert own.laps is not None and own.laps >= 1
