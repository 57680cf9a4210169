"""The classical agent as a policy by name (the ``classical`` extra): ``rollout --policy classical``
grades as ``baselines.classical.run`` does, and it is the default policy when the extra is installed.
The policies by name of the core: tests/core/test_policies.py."""

from __future__ import annotations

from pathlib import Path

from ciberrato_gym import rollout
from ciberrato_gym.policies import load_factory

ROOT = Path(__file__).resolve().parents[2]


def test_the_classical_policy_loads_by_name() -> None:
    assert callable(load_factory("classical"))


def test_with_the_classical_extra_the_default_policy_is_classical() -> None:
    import filterpy  # noqa: F401 - the classical extra, installed

    assert rollout.default_policy() == ("classical", None)


def test_rollout_classical_gives_the_runners_grade(capsys) -> None:
    """rollout and baselines.classical.run grade the same episode the same way."""
    from baselines.classical.run import run_episode
    from ciberrato_gym.mazegen import named_mazes

    result = run_episode(named_mazes()["rmi-2425-C4"], seed=0)
    assert rollout.main(["--env", "CiberRato-C4-v0", "--policy", "classical", "--seed", "0"]) == 0
    out = capsys.readouterr().out
    assert f"after {result['cycles']} cycles, {result['collisions']} collisions" in out
    assert f"map score {result['map_score']:g} / {result['map_max']:g}" in out
    assert f"path score {result['path_score']:g} / 1" in out
    assert f"finished at the start: {'yes' if result['finished_at_start'] else 'no'}" in out


def test_the_udp_client_is_importable_beside_the_agent_module() -> None:
    """baselines/classical/agent.py no longer shadows the client's folder (now udp/)."""
    import baselines.classical.agent as agent
    import baselines.classical.udp.client as client

    assert hasattr(agent, "ClassicalAgent") and callable(client.main)
    assert (ROOT / "baselines" / "classical" / "udp" / "run.sh").is_file()
