"""UDP client for the official CiberRato simulator (or ``ciberrato-gym serve``) that runs ``ClassicalAgent``.

Spec §9: register ``<Robot Name Id><IRSensor Id Angle/>…</Robot>`` on port 6000; the Reply comes
from a new port, which receives every later datagram. Each ``<Measures>`` is converted into the
same observation dict the Gymnasium env produces, so the agent runs unchanged; its action becomes
``<Actions LeftMotor RightMotor [EndLed="On"]/>``. At the end ``<base>.map``/``<base>.path`` are written.

Usage (what ``run.sh`` calls): ``client.py -c 4 -p POS -r NAME -h HOST -f BASENAME``.
"""

from __future__ import annotations

import argparse
import socket
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

if __package__ in (None, ""):  # run as a script: make the repository importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[3]))

from baselines.classical.agent import ClassicalAgent  # noqa: E402
from baselines.classical.config import PARAMETER_SETS  # noqa: E402
from baselines.classical.control import MAX_POWER  # noqa: E402

PORT = 6000
TIMEOUT_S = 2.0  # pClient gives up after 2 s without a datagram
REGISTER_RETRIES = 20  # the simulator needs ~2.5 s to start listening


def registration(name: str, robot_id: int, ir_angles: tuple[float, ...]) -> str:
    sensors = "".join(f'<IRSensor Id="{k}" Angle="{a:g}"/>' for k, a in enumerate(ir_angles))
    return f'<Robot Name="{name}" Id="{robot_id}">{sensors}</Robot>'


def parse_reply(text: str) -> dict[str, str]:
    """The Reply's parameters (``NBeacons``, ``SimTime`` …); raises ValueError when refused."""
    root = ET.fromstring(text.rstrip("\0"))
    if root.tag != "Reply" or root.get("Status") != "Ok":
        raise ValueError(f"registration refused: {text.strip()}")
    params = root.find("Parameters")
    return dict(params.attrib) if params is not None else {}


def measures_to_obs(text: str, n_beacons: int) -> tuple[dict[str, np.ndarray], int, bool]:
    """(observation dict as the env builds it, Time, Start button) from one ``<Measures>`` datagram."""
    root = ET.fromstring(text.rstrip("\0"))
    if root.tag != "Measures":
        raise ValueError(f"not a Measures message: {root.tag}")
    sensors = root.find("Sensors")
    if sensors is None:
        raise ValueError("Measures without Sensors")
    ir = np.zeros(4, dtype=np.float32)
    for s in sensors.iter("IRSensor"):
        ir[int(s.get("Id", 0))] = float(s.get("Value", 0.0))
    obs: dict[str, np.ndarray] = {
        "ir": ir,
        "ground": int(sensors.get("Ground", "-1")) + 1,  # type: ignore[dict-item]
        "collision": int(sensors.get("Collision", "No") == "Yes"),  # type: ignore[dict-item]
    }
    compass = sensors.get("Compass")
    if compass is not None:
        obs["compass"] = np.array([float(compass)], dtype=np.float32)
    beacons = list(sensors.iter("BeaconSensor"))
    if beacons:
        values = np.zeros(n_beacons or len(beacons), dtype=np.float32)
        visible = np.zeros_like(values, dtype=np.int8)
        for b in beacons:
            k, v = int(b.get("Id", 0)), b.get("Value", "NotVisible")
            if v != "NotVisible":
                values[k], visible[k] = float(v), 1
        obs["beacons"], obs["beacon_visible"] = values, visible
    buttons = root.find("Buttons")
    start = buttons is not None and buttons.get("Start") == "On"
    return obs, int(float(root.get("Time", 0))), start


def actions_xml(action: np.ndarray) -> str:
    """``<Actions>`` from the env-scale action [left, right, finish]."""
    from ciberrato_gym.physics import Action
    from ciberrato_gym.server.protocol import format_actions

    left, right = (float(np.clip(v, -1.0, 1.0)) * MAX_POWER for v in action[:2])
    finish = len(action) > 2 and bool(action[2] > 0)
    return format_actions(Action(left=left, right=right, end_led=True if finish else None))


def run(host: str, pos: int, name: str, base: str, port: int = PORT, gains: str = "hand") -> int:
    gain_set, config = PARAMETER_SETS[gains]
    agent = ClassicalAgent(gain_set, config=config)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.settimeout(TIMEOUT_S)
    message = registration(name, pos, agent.ir_angles).encode()
    for _ in range(REGISTER_RETRIES):
        sock.sendto(message, (host, port))
        try:
            data, server = sock.recvfrom(4096)
            break
        except TimeoutError:
            continue
    else:
        print(f"no reply from {host}:{port}", file=sys.stderr)
        return 1
    params = parse_reply(data.decode())
    n_beacons = int(float(params.get("NBeacons", 0)))
    agent.sim_time = int(float(params.get("SimTime", agent.sim_time)))
    agent.reset(n_targets=n_beacons or None)
    finished = False
    while True:
        try:
            data, _ = sock.recvfrom(16384)
        except TimeoutError:
            break  # the simulator is gone
        obs, time, start = measures_to_obs(data.decode(), n_beacons)
        if not start or finished:
            if time >= agent.sim_time or finished:
                break
            continue  # before Start: wait (time does not advance)
        action = agent.act(obs, time)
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
    raise SystemExit(main())
