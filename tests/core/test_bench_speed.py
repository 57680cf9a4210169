"""``python -m ciberrato_gym.bench_speed``: one line per env with its steps/s, ratio and reset
time; bad flags exit 2 with one message. (Timings themselves are never asserted.)"""

from __future__ import annotations

import json

import pytest

from ciberrato_gym import bench_speed


def test_json_has_every_env_with_min_median_max(capsys: pytest.CaptureFixture[str]) -> None:
    args = ["--steps", "3", "--cartpole-steps", "3", "--repeats", "2", "--resets", "1", "--json"]
    assert bench_speed.main([*args, "--env", "CiberRato-v0"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert list(result["envs"]) == ["CartPole-v1", "CiberRato-v0"]
    for figures in result["envs"].values():
        for key in ("steps_per_s", "ratio", "reset_ms"):
            s = figures[key]
            assert s["min"] <= s["median"] <= s["max"]
    assert result["envs"]["CartPole-v1"]["ratio"] == {"min": 1.0, "median": 1.0, "max": 1.0}


def test_table_names_each_env(capsys: pytest.CaptureFixture[str]) -> None:
    assert bench_speed.main(["--steps", "2", "--cartpole-steps", "2", "--repeats", "1", "--resets", "1"]) == 0
    out = capsys.readouterr().out
    for env_id in ("CartPole-v1", *bench_speed.DEFAULT_ENVS):
        assert env_id in out


def test_bad_count_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        bench_speed.main(["--repeats", "0"])
    assert exc.value.code == 2
    assert "--repeats must be at least 1" in capsys.readouterr().err


def test_fast_adds_each_env_with_the_compiled_kernels(capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("numba")
    args = ["--steps", "3", "--cartpole-steps", "3", "--repeats", "1", "--resets", "1", "--json", "--fast"]
    assert bench_speed.main([*args, "--env", "CiberRato-C4-v0"]) == 0
    assert list(json.loads(capsys.readouterr().out)["envs"]) == ["CartPole-v1", "CiberRato-C4-v0", "CiberRato-C4-v0 fast"]
