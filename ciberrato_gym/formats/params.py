"""The Parameters XML file (spec §6): simulation length, noises, sensor switches, penalties.

``SimParams`` holds the spec's parameters with the built-in defaults; ``parse_params`` applies
a config file over them with the original parser's quirks (``CollisionLatency`` is never read,
GPS is neither requestable nor delayed); ``params_to_xml`` writes them in the simulator's
layout, as in its registration Reply and its log.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from .. import constants as C
from .errors import FormatError
from .xmlio import Schema, XmlSource, fmt_exact, get_bool, get_float, get_int, read_root, xml_attr

# The noise terms of §6.1, the one list of them (the env's ``noise=``, ``without_noise``, the
# replay's noise-free test): the σ of every Gaussian noise (0 is noise-free) and the line
# sensor's probability of a true reading (§5.7; 1 is noise-free).
NOISE_SIGMAS = ("compass_noise", "beacon_noise", "obstacle_noise", "motors_noise", "gps_lin_noise", "gps_dir_noise")
NOISE_PROBABILITIES = ("line_sensor_true_prob",)
NOISE_FIELDS = NOISE_SIGMAS + NOISE_PROBABILITIES


def noise_free_value(name: str) -> float:
    """The value of noise term ``name`` (one of :data:`NOISE_FIELDS`) that adds no noise."""
    return 1.0 if name in NOISE_PROBABILITIES else 0.0


@dataclass(frozen=True)
class SimParams:
    """Simulator parameters, named as the spec names them (``MotorsNoise`` → ``motors_noise``)."""

    sim_time: int = C.DEFAULT_SIM_TIME
    cycle_time: int = C.DEFAULT_CYCLE_TIME_MS
    key_time: int = C.DEFAULT_KEY_TIME
    compass_noise: float = C.DEFAULT_COMPASS_NOISE
    beacon_noise: float = C.DEFAULT_BEACON_NOISE
    obstacle_noise: float = C.DEFAULT_OBSTACLE_NOISE
    motors_noise: float = C.DEFAULT_MOTORS_NOISE
    gps: bool = False
    gps_lin_noise: float = C.DEFAULT_GPS_LIN_NOISE
    gps_dir_noise: float = C.DEFAULT_GPS_DIR_NOISE
    beacon_sensor: bool = False
    compass_sensor: bool = True
    score_sensor: bool = False
    show_actions: bool = False
    line_sensor_true_prob: float = C.DEFAULT_LINE_SENSOR_TRUE_PROB
    n_requests_per_cycle: int = 0
    obstacle_requestable: bool = False
    beacon_requestable: bool = False
    ground_requestable: bool = False
    compass_requestable: bool = False
    collision_requestable: bool = False
    obstacle_latency: int = 0
    beacon_latency: int = 0
    ground_latency: int = 0
    compass_latency: int = 0
    collision_latency: int = 0
    beacon_aperture: float = C.DEFAULT_BEACON_APERTURE
    return_time_penalty: float = C.DEFAULT_RETURN_TIME_PENALTY
    arrival_time_penalty: float = C.DEFAULT_ARRIVAL_TIME_PENALTY
    collision_wall_penalty: float = C.DEFAULT_COLLISION_WALL_PENALTY
    collision_robot_penalty: float = C.DEFAULT_COLLISION_ROBOT_PENALTY
    target_reward: float = C.DEFAULT_TARGET_REWARD
    home_reward: float = C.DEFAULT_HOME_REWARD
    lab: str | None = None
    grid: str | None = None
    source: str = field(default="<parameters>", compare=False)  # the file it was read from, for error messages

    def replace(self, **changes: Any) -> SimParams:
        """A copy with some fields changed (e.g. ``params.replace(motors_noise=0)``)."""
        return dataclasses.replace(self, **changes)

    def without_noise(self) -> SimParams:
        """Every noise term 0 (motors, IR, compass, beacon, GPS) and a perfect line sensor."""
        return self.replace(**{name: noise_free_value(name) for name in NOISE_FIELDS})

    def noisy_terms(self) -> tuple[str, ...]:
        """The noise terms (:data:`NOISE_FIELDS`) that are not at their noise-free value."""
        return tuple(name for name in NOISE_FIELDS if getattr(self, name) != noise_free_value(name))


# (XML attribute the parser reads, field). CollisionLatency is looked up in lower case by the
# original parser, so the official files' ``CollisionLatency`` never takes effect (§6.1).
_READ = (
    ("SimTime", "sim_time"),
    ("CycleTime", "cycle_time"),
    ("KeyTime", "key_time"),
    ("CompassNoise", "compass_noise"),
    ("BeaconNoise", "beacon_noise"),
    ("ObstacleNoise", "obstacle_noise"),
    ("MotorsNoise", "motors_noise"),
    ("GPS", "gps"),
    ("GPSLinNoise", "gps_lin_noise"),
    ("GPSDirNoise", "gps_dir_noise"),
    ("BeaconSensor", "beacon_sensor"),
    ("CompassSensor", "compass_sensor"),
    ("ScoreSensor", "score_sensor"),
    ("LineSensorTrueProb", "line_sensor_true_prob"),
    ("NRequestsPerCycle", "n_requests_per_cycle"),
    ("ObstacleRequestable", "obstacle_requestable"),
    ("BeaconRequestable", "beacon_requestable"),
    ("GroundRequestable", "ground_requestable"),
    ("CompassRequestable", "compass_requestable"),
    ("CollisionRequestable", "collision_requestable"),
    ("ObstacleLatency", "obstacle_latency"),
    ("BeaconLatency", "beacon_latency"),
    ("GroundLatency", "ground_latency"),
    ("CompassLatency", "compass_latency"),
    ("collisionLatency", "collision_latency"),
    ("BeaconAperture", "beacon_aperture"),
    ("ReturnTimePenalty", "return_time_penalty"),
    ("ArrivalTimePenalty", "arrival_time_penalty"),
    ("CollisionWallPenalty", "collision_wall_penalty"),
    ("CollisionRobotPenalty", "collision_robot_penalty"),
    ("TargetReward", "target_reward"),
    ("HomeReward", "home_reward"),
)
_NON_NEGATIVE = {
    "sim_time", "cycle_time", "key_time", "compass_noise", "beacon_noise", "obstacle_noise", "motors_noise",
    "gps_lin_noise", "gps_dir_noise", "n_requests_per_cycle", "obstacle_latency", "beacon_latency",
    "ground_latency", "compass_latency", "collision_latency", "beacon_aperture",
}  # fmt: skip
_POSITIVE = {"cycle_time"}  # a cycle of 0 ms has no rate (the env's render rate is 1000 / CycleTime)
_AT_MOST = {  # upper limits of this implementation (constants.py, docs/limits.md), with their unit
    "obstacle_latency": (C.MAX_SENSOR_LATENCY, "cycles"), "beacon_latency": (C.MAX_SENSOR_LATENCY, "cycles"),
    "ground_latency": (C.MAX_SENSOR_LATENCY, "cycles"), "compass_latency": (C.MAX_SENSOR_LATENCY, "cycles"),
    "collision_latency": (C.MAX_SENSOR_LATENCY, "cycles"),
    "n_requests_per_cycle": (C.MAX_REQUESTS_PER_CYCLE, "requests"),
    "compass_noise": (C.MAX_ANGLE_NOISE_DEG, "degrees"), "beacon_noise": (C.MAX_ANGLE_NOISE_DEG, "degrees"),
    "gps_dir_noise": (C.MAX_ANGLE_NOISE_DEG, "degrees"), "motors_noise": (C.MAX_MOTORS_NOISE, "%"),
    "obstacle_noise": (C.IR_SATURATION_VALUE, "(the IR reading's maximum)"),
    "gps_lin_noise": (C.MAX_GPS_LIN_NOISE, "units"),
}  # fmt: skip
_PROBABILITIES = {"line_sensor_true_prob"}
PARAMS_SCHEMA = Schema("Parameters", children={"Parameters": frozenset()})
_FIELD_TYPES = {f.name: f.type for f in dataclasses.fields(SimParams)}


def parse_params(source: XmlSource, name: str | None = None, base: SimParams | None = None) -> SimParams:
    """Apply a ``<Parameters …/>`` file over ``base`` (the built-in defaults by default)."""
    root, label = read_root(source, PARAMS_SCHEMA, name)
    current = base or SimParams()
    changes: dict[str, object] = {}
    for attr, fname in _READ:
        if attr not in root.attrib:
            continue
        kind = _FIELD_TYPES[fname]
        default = getattr(current, fname)
        if kind == "bool":
            value: object = get_bool(root, attr, default)
        elif kind == "int":
            value = get_int(root, attr, default, label)
        else:
            value = get_float(root, attr, default, label)
        _check_range(fname, value, attr, root.get(attr), label)
        changes[fname] = value
    for attr, fname in (("Lab", "lab"), ("Grid", "grid")):
        if attr in root.attrib:
            changes[fname] = root.get(attr)
    return current.replace(**changes, source=label)


def _check_range(fname: str, value: object, attr: str, raw: str | None, label: str) -> None:
    """Refuse a value outside the physically meaningful range of its parameter (§6.1)."""
    problem = param_problem(fname, value)  # type: ignore[arg-type]
    if problem is not None:
        raise FormatError(label, f"{raw!r} {problem}", "Parameters", attr)


def param_problem(fname: str, value: float) -> str | None:
    """What is wrong with ``value`` for parameter ``fname`` (a :class:`SimParams` field), or ``None``.

    The one range rule of the parameters, for files and for the env's ``noise=`` overrides:
    σ, latencies and counts are not negative, ``CycleTime`` is positive, probabilities lie in
    [0, 1], and the fields of ``_AT_MOST`` have an upper limit (docs/limits.md).
    """
    if fname in _POSITIVE and value <= 0:
        return "must be positive"
    if fname in _NON_NEGATIVE and value < 0:
        return "must not be negative"
    if fname in _PROBABILITIES and not 0.0 <= value <= 1.0:
        return "is a probability and must lie in [0, 1]"
    if fname in _AT_MOST and value > _AT_MOST[fname][0]:
        limit, unit = _AT_MOST[fname]
        return f"is beyond the limit of {limit:g} {unit}"
    return None


def require_finite_run(params: SimParams, consumer: str) -> None:
    """Refuse ``SimTime <= 0`` where an episode must end (``consumer`` says who needs it).

    ``SimTime="0"`` is valid for the official simulator and means an endless run: it stops only
    "if SimTime > 0 and curCycle >= SimTime" (§2.2). The drop-in server keeps that meaning; a
    task scored at its episode's end, or a command that runs an episode to its end, would never
    finish, so it calls this before it starts.
    """
    if params.sim_time <= 0:
        raise FormatError(
            params.source,
            f"{params.sim_time} means an endless run (the simulator stops only if SimTime > 0, §2.2); "
            f"{consumer} needs a finite episode: set SimTime to the number of cycles, e.g. 5000",
            "Parameters",
            "SimTime",
        )


def _on(flag: bool) -> str:
    return "On" if flag else "Off"


def _aperture(value: float) -> str:
    """``%f``, as the simulator writes BeaconAperture (π as 3.141593), unless that loses a value
    the file gave: then the exact text."""
    text = f"{value:f}"
    return text if value == C.DEFAULT_BEACON_APERTURE or float(text) == value else repr(value)


def params_to_xml(p: SimParams, n_beacons: int) -> str:
    """The simulator's written Parameters element (Reply, log), byte for byte (§6.1).

    Paths are escaped and numbers written so that they read back exactly (``fmt_exact``: the
    official values all print as ``%g`` does).
    """
    lines = [
        f'<Parameters SimTime="{p.sim_time}" CycleTime="{p.cycle_time}"',
        f'\t\tCompassNoise="{fmt_exact(p.compass_noise)}" BeaconNoise="{fmt_exact(p.beacon_noise)}" '
        f'ObstacleNoise="{fmt_exact(p.obstacle_noise)}"',
        f'\t\tMotorsNoise="{fmt_exact(p.motors_noise)}" KeyTime="{p.key_time}"',
        f'\t\tGPS="{_on(p.gps)}" GPSLinNoise="{fmt_exact(p.gps_lin_noise)}" '
        f'GPSDirNoise="{fmt_exact(p.gps_dir_noise)}" ',
        f'\t\tBeaconSensor="{_on(p.beacon_sensor)}" ',
        f'\t\tCompassSensor="{_on(p.compass_sensor)}" ',
        f'\t\tScoreSensor="{_on(p.score_sensor)}" ShowActions="{p.show_actions}" NBeacons="{n_beacons}" ',
        f'\t\tNRequestsPerCycle="{p.n_requests_per_cycle}" ',
        f'\t\tObstacleRequestable="{_on(p.obstacle_requestable)}" BeaconRequestable="{_on(p.beacon_requestable)}" ',
        f'\t\tGroundRequestable="{_on(p.ground_requestable)}" CompassRequestable="{_on(p.compass_requestable)}"',
        f'\t\tCollisionRequestable="{_on(p.collision_requestable)}"',
        f'\t\tObstacleLatency="{p.obstacle_latency}" BeaconLatency="{p.beacon_latency}" ',
        f'\t\tGroundLatency="{p.ground_latency}" CompassLatency="{p.compass_latency}"',
        f'\t\tCollisionLatency="{p.collision_latency}"',
        f'\t\tBeaconAperture="{_aperture(p.beacon_aperture)}"',
        f'\t\tReturnTimePenalty="{fmt_exact(p.return_time_penalty)}" '
        f'ArrivalTimePenalty="{fmt_exact(p.arrival_time_penalty)}" ',
        f'\t\tCollisionWallPenalty="{fmt_exact(p.collision_wall_penalty)}" '
        f'CollisionRobotPenalty="{fmt_exact(p.collision_robot_penalty)}" ',
        f'\t\tTargetReward="{fmt_exact(p.target_reward)}" HomeReward="{fmt_exact(p.home_reward)}"',
    ]
    if p.lab is not None:
        lines.append(f'\t\tLab="{xml_attr(p.lab)}"')
    if p.grid is not None:
        lines.append(f'\t\tGrid="{xml_attr(p.grid)}"')
    lines.append("/>")
    return "\n".join(lines) + "\n"
