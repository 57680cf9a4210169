"""UDP client for the official CiberRato simulator (or ``ciberrato-gym serve``) that runs ``ClassicalAgent``.

Spec §9: register ``<Robot Name Id><IRSensor Id Angle/>…</Robot>`` on port 6000; the Reply comes
from a new port, which receives every later datagram. Every message is read and written by
:mod:`ciberrato_gym.protocol`, and each ``<Measures>`` becomes the observation the Gymnasium env
gives (:func:`ciberrato_gym.protocol.measures_to_obs`, shared with the env), so the agent runs
unchanged; its action becomes
``<Actions LeftMotor RightMotor [EndLed="On"]/>``. At the end ``<base>.map``/``<base>.path`` are written.

Usage (what ``run.sh`` calls): ``client.py -c 4 -p POS -r NAME -h HOST -f BASENAME``.
"""

from __future__ import annotations

import argparse
import socket
import sys
from pathlib import Path

import numpy as np

if __package__ in (None, ""):  # run as a script: make the repository importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[3]))

from baselines.classical.agent import ClassicalAgent  # noqa: E402
from baselines.classical.config import PARAMETER_SETS  # noqa: E402
from baselines.classical.control import MAX_POWER  # noqa: E402
from ciberrato_gym import protocol as P  # noqa: E402
from ciberrato_gym.physics import Action  # noqa: E402

PORT = 6000
TIMEOUT_S = 2.0  # pClient gives up after 2 s without a datagram
REGISTER_RETRIES = 20  # the simulator needs ~2.5 s to start listening


def actions_xml(action: np.ndarray) -> str:
    """``<Actions>`` from the env-scale action [left, right, finish]."""
    left, right = (float(np.clip(v, -1.0, 1.0)) * MAX_POWER for v in action[:2])
    finish = len(action) > 2 and bool(action[2] > 0)
    return P.format_actions(Action(left=left, right=right, end_led=True if finish else None))


def register(
    sock: socket.socket, host: str, port: int, name: str, pos: int, agent: ClassicalAgent
) -> tuple[P.Reply, tuple[str, int]] | None:
    """Send the registration until a Reply comes; (the Reply, its sender) or ``None`` when none does."""
    message = P.format_registration(P.Registration("robot", name, pos, agent.ir_angles)).encode()
    for _ in range(REGISTER_RETRIES):
        sock.sendto(message, (host, port))
        try:
            data, server = sock.recvfrom(65536)
            return P.parse_reply(data), server
        except TimeoutError:
            continue
        except P.ProtocolError as err:
            print(f"not a Reply from {host}:{port}: {err}", file=sys.stderr)
            return None
    print(f"no reply from {host}:{port}", file=sys.stderr)
    return None


def run(host: str, pos: int, name: str, base: str, port: int = PORT, gains: str = "hand") -> int:
    gain_set, config = PARAMETER_SETS[gains]
    agent = ClassicalAgent(gain_set, config=config)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.settimeout(TIMEOUT_S)
    answer = register(sock, host, port, name, pos, agent)
    if answer is None:
        return 1
    reply, server = answer
    if not reply.ok or reply.params is None:
        print(f"registration refused by {host}:{port}", file=sys.stderr)
        return 1
    agent.sim_time = reply.params.sim_time
    agent.reset(n_targets=reply.n_beacons or None)
    # The observation the env would give for these parameters: one builder for both paths.
    layout = P.ObsLayout.from_params(reply.params, len(agent.ir_angles), reply.n_beacons)
    finished = False
    while True:
        try:
            measures = P.parse_measures(sock.recvfrom(65536)[0])
        except TimeoutError:
            break  # the simulator is gone
        except P.ProtocolError:
            continue  # not a Measures: ignored, as the official clients do
        if not measures.start or finished:
            if measures.time >= agent.sim_time or finished:
                break
            continue  # before Start: wait (time does not advance)
        action = agent.act(P.measures_to_obs(measures, layout), measures.time)
        finished = bool(action[2] > 0)
        sock.sendto(actions_xml(action).encode(), server)
    agent.write_files(base)
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0], add_help=False)
    parser.add_argument("-c", dest="challenge", type=int, default=4, help="challenge (only 4)")
    parser.add_argument("-p", dest="pos", type=int, default=0, help="grid position / robot Id (0: first free)")
    parser.add_argument("-r", dest="name", default="classical", help="robot name")
    parser.add_argument("-h", dest="host", default="localhost", help="simulator host")
    parser.add_argument("-f", dest="base", default="solution", help="output base name: <base>.map, <base>.path")
    parser.add_argument("--port", type=int, default=PORT, help="registration port (default 6000)")
    parser.add_argument("--gains", choices=sorted(PARAMETER_SETS), default="hand",
                        help="named parameter set: gains + structure (default hand)")  # fmt: skip
    parser.add_argument("--help", action="help", help="show this help and exit")
    args = parser.parse_args(argv)
    if args.challenge != 4:
        parser.error("this agent solves challenge 4 only")
    return run(args.host, args.pos, args.name, args.base, args.port, args.gains)


if __name__ == "__main__":
    from ciberrato_gym.errors import run_cli

    run_cli(main)
