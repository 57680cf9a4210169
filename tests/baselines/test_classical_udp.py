"""The classical agent's UDP client runs a named parameter set unchanged against ``serve --sync``.

The shipped ``--gains tuned`` set is what a student would take to the official simulator, so it
is checked through the same sockets: the client (``baselines/classical/udp/client.py``) drives the
RMI 2024/25 C4 lab with the official noise on the server, sends Finish in the start cell with no
collision, and the files it writes get the full map and path scores from the official graders
(spec §8.4).
"""

from __future__ import annotations

import threading
from pathlib import Path

import pytest
from clients.harness import c4_config, serving

from baselines.classical.udp import client
from ciberrato_gym.scoring.cells import same_cell
from ciberrato_gym.scoring.grading import map_grade, path_grade
from ciberrato_gym.scoring.reference import planning_out


@pytest.mark.parametrize("gains", ["tuned"])
def test_the_client_runs_a_named_parameter_set_on_the_server(tmp_path: Path, gains: str) -> None:
    cfg = c4_config(tmp_path, sync=True, autostart=True, exit_on_finish=True, grace_s=0.0)
    base = tmp_path / "solution"
    with serving(cfg) as (server, thread):
        result: list[int] = []
        run = threading.Thread(
            target=lambda: result.append(client.run("127.0.0.1", 1, "tuned", str(base), server.port, gains))
        )
        run.start()
        run.join(120)
        assert not run.is_alive() and result == [0]
        robot = server.sim.robots[1]
        thread.join(10)
    start = cfg.grid.positions[0]
    assert robot.end_led and same_cell((robot.x, robot.y), (start.x, start.y))
    assert robot.collisions == 0
    reference = planning_out(cfg.lab, (start.x, start.y))
    graded_map = map_grade(reference, (tmp_path / "solution.map").read_text(encoding="utf-8"))
    assert graded_map["map_score"] == graded_map["map_max"]
    assert path_grade(reference, (tmp_path / "solution.path").read_text(encoding="utf-8"))["path_score"] == 1.0
