"""``bench --vector N …``: one row per configuration with min <= median <= max robot-steps/s, the
RSS after each repeat; bad sizes exit 2 with one line. (Timings themselves are never asserted.)"""

from __future__ import annotations

import json

import pytest

from ciberrato_gym import bench, cli


def test_json_has_every_configuration(capsys: pytest.CaptureFixture[str]) -> None:
    assert bench.main(["--vector", "1", "2", "--steps", "4", "--repeats", "2", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    names = list(result["cases"])
    assert names[0] == "CartPole-v1 scalar" and "CiberRato-C4-v0 scalar" in names
    for mode in ("CartPole-v1 vector_entry_point", "CiberRato-C4-v0 vector_entry_point", "CiberRato-C4-v0 sync"):
        assert {f"{mode} N=1", f"{mode} N=2"} <= set(names)
    for figures in result["cases"].values():
        s = figures["robot_steps_per_s"]
        assert 0 < s["min"] <= s["median"] <= s["max"]
    assert result["cases"]["CiberRato-C4-v0 scalar"]["vs_scalar"]["median"] == 1.0
    assert len(result["rss_mb_after_repeat"]) == 2


def test_table_and_leds_off(capsys: pytest.CaptureFixture[str]) -> None:
    args = ["--vector", "2", "--steps", "4", "--repeats", "1", "--leds-off", "--env", "CiberRato-C2-v0"]
    assert bench.main(args) == 0
    out = capsys.readouterr().out
    assert "CiberRato-C2-v0 vector_entry_point N=2" in out and "LEDs off" in out and "RSS" in out


@pytest.mark.parametrize(
    "args", [["--vector", "0"], ["--vector", "2", "--steps", "0"], ["--vector", "2", "--env", "nosuch"]]
)
def test_bad_flags_are_one_error_line(args: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["bench", *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and len(err.splitlines()) == 1
