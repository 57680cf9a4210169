"""A pClient-style CiberRato client (``CRobLink``/``CRobLinkAngs`` of spec §11), written from
the protocol description of spec §9 only, to drive the server in tests as real agents do.

It registers on the public port, then talks to the Reply's source port; it sends without a
trailing NUL (as pClient) unless ``nul=True`` (as libRobSock), and gives up after ``timeout``.
"""

from __future__ import annotations

import socket
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field


@dataclass
class CMeasures:
    """The fields pClient's ``readSensors`` fills in."""

    time: int = 0
    compass: float = 0.0
    compassReady: bool = False  # noqa: N815 (pClient's names)
    irSensor: list[float] = field(default_factory=lambda: [0.0] * 4)  # noqa: N815
    irSensorReady: list[bool] = field(default_factory=lambda: [False] * 4)  # noqa: N815
    beacon: list[tuple[bool, float]] = field(default_factory=list)
    ground: int = -1
    groundReady: bool = False  # noqa: N815
    collision: bool = False
    collisionReady: bool = False  # noqa: N815
    x: float = 0.0
    y: float = 0.0
    gpsReady: bool = False  # noqa: N815
    lineSensor: list[str] = field(default_factory=list)  # noqa: N815
    start: bool = False
    stop: bool = False
    endLed: bool = False  # noqa: N815
    returningLed: bool = False  # noqa: N815
    visitingLed: bool = False  # noqa: N815
    score: dict[str, str] | None = None
    messages: list[tuple[int, str]] = field(default_factory=list)


class CRobLink:
    """Register robot ``name`` in slot ``robot_id`` (0 = first free) with optional IR angles."""

    def __init__(self, name: str, robot_id: int = 0, host: str = "127.0.0.1", port: int = 6000,
                 angles: list[float] | None = None, timeout: float = 2.0, nul: bool = False) -> None:  # fmt: skip
        self.host, self.nul = host, nul
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(timeout)
        ir = "".join(f'<IRSensor Id="{i}" Angle="{a}"/>' for i, a in enumerate(angles or []))
        self.sock.sendto(self._bytes(f'<Robot Id="{robot_id}" Name="{name}">{ir}</Robot>'), (host, port))
        data, (_, self.port) = self.sock.recvfrom(1024)  # pClient's buffer: the Reply must fit
        self.raw_reply = data
        reply = ET.fromstring(data[:-1])  # pClient drops the last byte, the simulator's NUL
        self.status = 0 if reply.get("Status") == "Ok" else -1
        params = reply.find("Parameters")
        self.nBeacons = int(params.get("NBeacons")) if params is not None else 0  # noqa: N815
        self.simTime = int(params.get("SimTime")) if params is not None else 0  # noqa: N815
        self.measures = CMeasures()
        self.raw = b""

    def _bytes(self, text: str) -> bytes:
        return text.encode() + (b"\0" if self.nul else b"")

    def send(self, text: str) -> None:
        self.sock.sendto(self._bytes(text), (self.host, self.port))

    def readSensors(self) -> CMeasures:  # noqa: N802
        """Block for the next Measures datagram and parse it into ``self.measures``."""
        self.raw = self.sock.recv(4096)
        self.measures = parse_measures(self.raw)
        return self.measures

    @staticmethod
    def parse(raw: bytes) -> CMeasures:
        """A Measures datagram (with the simulator's trailing NUL) as pClient reads it."""
        root = ET.fromstring(raw[:-1])  # pClient drops the last byte
        m = CMeasures(time=int(root.get("Time")))
        sensors = root.find("Sensors")
        CRobLink._sensor_attrs(m, sensors.attrib)
        for el in sensors:
            CRobLink._sensor_child(m, el)
        leds, buttons = root.find("Leds").attrib, root.find("Buttons").attrib
        m.endLed, m.returningLed, m.visitingLed = (leds[k] == "On" for k in ("EndLed", "ReturningLed", "VisitingLed"))
        m.start, m.stop = buttons["Start"] == "On", buttons["Stop"] == "On"
        return m

    @staticmethod
    def _sensor_attrs(m: CMeasures, attrs: dict[str, str]) -> None:
        if "Compass" in attrs:
            m.compass, m.compassReady = float(attrs["Compass"]), True
        if "Collision" in attrs:
            m.collision, m.collisionReady = attrs["Collision"] == "Yes", True
        if "Ground" in attrs:
            m.ground, m.groundReady = int(attrs["Ground"]), True

    @staticmethod
    def _sensor_child(m: CMeasures, el: ET.Element) -> None:
        if el.tag == "IRSensor":
            k = int(el.get("Id"))
            m.irSensor[k], m.irSensorReady[k] = float(el.get("Value")), True
        elif el.tag == "BeaconSensor":
            if int(el.get("Id")) != len(m.beacon):  # pClient aborts on out-of-order Ids
                raise ValueError("beacon Ids out of order")
            value = el.get("Value")
            m.beacon.append((False, 0.0) if value == "NotVisible" else (True, float(value)))
        elif el.tag == "GPS":
            m.x, m.y, m.gpsReady = float(el.get("X")), float(el.get("Y")), True
        elif el.tag == "LineSensor":
            m.lineSensor = list(el.get("Value"))
        elif el.tag == "Score":
            m.score = dict(el.attrib)
        elif el.tag == "Message":
            m.messages.append((int(el.get("From")), el.text or ""))

    def driveMotors(self, left: float, right: float) -> None:  # noqa: N802
        self.send(f'<Actions LeftMotor="{left}" RightMotor="{right}"/>')

    def setReturningLed(self, on: bool) -> None:  # noqa: N802 (zeroes the motors, as pClient does)
        self.send(f'<Actions LeftMotor="0.0" RightMotor="0.0" ReturningLed="{"On" if on else "Off"}"/>')

    def setVisitingLed(self, on: bool) -> None:  # noqa: N802
        self.send(f'<Actions LeftMotor="0.0" RightMotor="0.0" VisitingLed="{"On" if on else "Off"}"/>')

    def finish(self) -> None:
        self.send('<Actions LeftMotor="0.0" RightMotor="0.0" EndLed="On"/>')

    def say(self, text: str) -> None:
        self.send(f"<Actions><Say><![CDATA[{text}]]></Say></Actions>")

    def close(self) -> None:
        self.sock.close()


def parse_measures(raw: bytes) -> CMeasures:
    """A Measures datagram parsed as pClient's ``readSensors`` does."""
    return CRobLink.parse(raw)


class CRobLinkAngs(CRobLink):
    """``CRobLinkAngs(name, id, angles, host)``: a robot with its 4 IR angles in degrees."""

    def __init__(self, name: str, robot_id: int, angles: list[float], host: str = "127.0.0.1", port: int = 6000,
                 **kw: object) -> None:  # fmt: skip
        super().__init__(name, robot_id, host, port, angles=angles, **kw)  # type: ignore[arg-type]


def register_viewer(host: str, port: int, timeout: float = 2.0) -> tuple[socket.socket, tuple[str, int], bytes]:
    """Register a viewer (``<View/>``): its socket, the private server address and the Reply."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(timeout)
    sock.sendto(b"<View/>", (host, port))
    data, addr = sock.recvfrom(65536)
    return sock, addr, data
