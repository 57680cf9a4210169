"""The four RMI challenges as tasks: ``CiberRato-C1-v0`` … ``CiberRato-C4-v0``.

Each task is the faithful simulation of :class:`CiberRatoEnv` with the challenge's official
lab, grid and parameters (RMI 2024/25, shipped in the package; any of them overridable by
kwargs), the challenge's scoring (spec §8) and a reward shaped from the official criteria.
The official grades of C2–C4 come offline from the agent's map and path files: an agent hands
them to the env with :meth:`ChallengeEnv.submit` (text or file paths) before the episode
ends, and the final ``info["official"]`` carries the official-equivalent scores and maxima.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from ..formats import require_finite_run
from ..physics.robot import RobotState
from ..resources import preset
from .ciberrato_env import CiberRatoEnv

YEAR = "rmi-2425"
EXPLORE_REWARD = 1.0  # per cell entered for the first time
TARGET_REWARD = 10.0  # per target first stood on (ground sensor)
COLLISION_REWARD = -1.0  # per collision episode (rising edge)
FINAL_SCALE = 100.0  # the official score ratios are scaled by this at the episode's end


def _cell(x: float, y: float) -> tuple[int, int]:
    return int(x // 2), int(y // 2)


class ChallengeEnv(CiberRatoEnv):
    """Common machinery of the challenge tasks: presets, submissions, exploration rewards."""

    challenge = ""
    default_leds: tuple[str, ...] = ("end",)
    rewards_targets = True  # C2 has no targets to find

    def __init__(self, lab=None, grid=None, params=None, leds=None, **kwargs: Any) -> None:
        lab_p, grid_p, param_p = preset(YEAR, self.challenge)
        super().__init__(
            lab=lab if lab is not None else lab_p,
            grid=grid if grid is not None else grid_p,
            params=params if params is not None else param_p,
            leds=self.default_leds if leds is None else leds,
            **kwargs,
        )
        require_finite_run(self.params, f"the {self.challenge} task (scored at the episode's end)")
        self.start_xy = (self.grid.positions[0].x, self.grid.positions[0].y)
        self._submitted: dict[str, str] = {}
        self._map_max: int | None = None

    # --- submissions ---------------------------------------------------------------------------

    def submit(
        self,
        map_text: str | None = None,
        path_text: str | None = None,
        map_file: str | os.PathLike | None = None,
        path_file: str | os.PathLike | None = None,
    ) -> None:
        """Hand in the agent's ``.map`` and/or ``.path`` (text or files); scored at episode end."""
        if map_file is not None:
            map_text = Path(map_file).read_text()
        if path_file is not None:
            path_text = Path(path_file).read_text()
        if map_text is not None:
            self._submitted["map"] = map_text
        if path_text is not None:
            self._submitted["path"] = path_text

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = super().reset(seed=seed, options=options)
        self._submitted = {}
        self._visited_cells = {_cell(self.robot.x, self.robot.y)}
        self._last_collisions = 0
        self._targets_found: set[int] = set()
        if self.robot.ground >= 0:
            self._targets_found.add(self.robot.ground)
        return obs, info

    # --- rewards -------------------------------------------------------------------------------

    def _exploration_reward(self) -> float:
        """+1 per new cell, +10 per new target, −1 per collision episode (the shaped part)."""
        r = self.robot
        reward = 0.0
        cell = _cell(r.x, r.y)
        if cell not in self._visited_cells:
            self._visited_cells.add(cell)
            reward += EXPLORE_REWARD
        if r.ground >= 0 and r.ground not in self._targets_found and self.rewards_targets:
            self._targets_found.add(r.ground)
            reward += TARGET_REWARD
        reward += COLLISION_REWARD * (r.collisions - self._last_collisions)
        self._last_collisions = r.collisions
        return reward

    def _reward(self, done: bool, info: dict[str, Any]) -> float:
        reward = self._exploration_reward()
        if done:
            official = self.official_scores()
            info["official"] = official
            reward += self._final_reward(official)
        return reward

    def _final_reward(self, official: dict[str, Any]) -> float:
        raise NotImplementedError

    def official_scores(self) -> dict[str, Any]:
        """Official-equivalent scores of what was submitted so far (0 for what was not)."""
        raise NotImplementedError

    def _map_scores(self, reference: str) -> dict[str, Any]:
        from ..scoring.mapscore import score_map

        text = self._submitted.get("map")
        result = score_map(reference, text) if text is not None else None
        if self._map_max is None:  # the reference never changes: score it against itself once
            self._map_max = score_map(reference, reference).max
        return {
            "map_score": result.score if result else 0.0,
            "map_max": self._map_max,
            "map_submitted": text is not None,
        }

    def _path_scores(self, planning: str) -> dict[str, Any]:
        from ..scoring.pathscore import score_path

        text = self._submitted.get("path")
        result = score_path(planning, text) if text is not None else None
        return {
            "path_score": result.score if result else 0.0,
            "path_max": 1.0,
            "path_error": result.error if result else None,
            "path_submitted": text is not None,
        }


class C1ControlEnv(ChallengeEnv):
    """C1, control: drive laps of the maze's loop as fast as possible without collisions.

    ## Action space
    ``Box(-1, 1, (2,))``: left/right motor power × 0.15 (Finish is not offered: in C1 it wipes
    the score, spec §8.1; pass ``leds=("end",)`` to get it anyway).
    ## Observation space
    As :class:`CiberRatoEnv` with the C1 config: IR, ground, collision (no compass, GPS, beacons).
    ## Rewards
    The official live score's change each cycle: +10 per next loop cell entered in order,
    −CollisionWallPenalty (5) per collision episode (scoring mode 1, 2024/25 turn order).
    ## Episode end
    Truncated at SimTime (5000 cycles). ``info["official"]["score"]`` is the live score.
    ## Arguments
    As :class:`CiberRatoEnv`, plus ``loop_order`` ("2425" straight/right/left or "2122").
    """

    challenge = "C1"
    default_leds = ()

    def __init__(self, loop_order: str = "2425", **kwargs: Any) -> None:
        self.loop_order = loop_order
        super().__init__(**kwargs)

    def _make_scorer(self):
        from ..scoring.control import ControlScorer

        return ControlScorer(self.lab, self.params.collision_wall_penalty, self.loop_order)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = super().reset(seed=seed, options=options)
        self._last_score = self.robot.score.score
        return obs, info

    def _reward(self, done: bool, info: dict[str, Any]) -> float:
        score = self.robot.score.score
        reward = float(score - self._last_score)
        self._last_score = score
        info["score"] = score
        if done:
            info["official"] = self.official_scores()
        return reward

    def official_scores(self) -> dict[str, Any]:
        return {"score": self.robot.score.score, "collisions": self.robot.collisions}


class C2MappingEnv(ChallengeEnv):
    """C2, mapping: explore the maze with GPS and compass and hand in its map.

    ## Action space
    ``Box(-1, 1, (3,))``: left/right motor power × 0.15, then Finish (EndLed) when > 0.
    ## Observation space
    C2 config: IR, compass, beacon, ground, collision and GPS (with its per-run offset).
    ## Rewards
    +1 per cell entered for the first time, −1 per collision episode; when the episode ends,
    +100 × map score / maximum of the submitted map (official mapping_score.awk rules).
    ## Episode end
    Terminated on Finish, truncated at SimTime. ``info["official"]``: ``map_score``, ``map_max``.
    ## Arguments
    As :class:`CiberRatoEnv`; submit the map with ``env.unwrapped.submit(map_text=...)``.
    """

    challenge = "C2"
    rewards_targets = False

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        from ..scoring.reference import mapping_out

        self.reference_map = mapping_out(self.lab, self.start_xy)

    def official_scores(self) -> dict[str, Any]:
        return self._map_scores(self.reference_map)

    def _final_reward(self, official: dict[str, Any]) -> float:
        return FINAL_SCALE * official["map_score"] / max(official["map_max"], 1)


class C3PlanningEnv(ChallengeEnv):
    """C3, planning: find the targets and hand in the shortest closed tour through them.

    ## Action space
    ``Box(-1, 1, (3,))``: left/right motor power × 0.15, then Finish (EndLed) when > 0.
    ## Observation space
    C3 config: IR, compass, beacons, ground, collision and GPS.
    ## Rewards
    +1 per new cell, +10 per target first stood on, −1 per collision episode; at the end
    +100 × the official path score (planning_score.awk, maximum 1) of the submitted path.
    ## Episode end
    Terminated on Finish, truncated at SimTime. ``info["official"]``: ``path_score``, ``path_max``.
    ## Arguments
    As :class:`CiberRatoEnv`; submit with ``env.unwrapped.submit(path_text=...)``.
    """

    challenge = "C3"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        from ..scoring.reference import planning_out

        self.reference_planning = planning_out(self.lab, self.start_xy)

    def official_scores(self) -> dict[str, Any]:
        return self._path_scores(self.reference_planning)

    def _final_reward(self, official: dict[str, Any]) -> float:
        return FINAL_SCALE * official["path_score"]


class C4Env(C3PlanningEnv):
    """C4, localisation + mapping + planning, without GPS: the hardest challenge.

    ## Action space
    ``Box(-1, 1, (3,))``: left/right motor power × 0.15, then Finish (EndLed) when > 0. The
    agent must return to the start and Finish.
    ## Observation space
    C4 config: IR (σ 0.1), compass (σ 2°), beacons (σ 2°), ground, collision; motors 1.5 %.
    ## Rewards
    +1 per new cell, +10 per target first stood on, −1 per collision episode; at the end
    +50 × map score / maximum + 50 × path score of the submitted files, and nothing of that
    unless the robot finished inside the start cell.
    ## Episode end
    Terminated on Finish, truncated at SimTime. ``info["official"]``: map and path scores,
    ``collisions``, ``cycles`` and ``finished_at_start``.
    ## Arguments
    As :class:`CiberRatoEnv`; submit with ``env.unwrapped.submit(map_text=..., path_text=...)``.
    """

    challenge = "C4"

    def official_scores(self) -> dict[str, Any]:
        r = self.robot
        scores = {**self._map_scores(self.reference_planning), **self._path_scores(self.reference_planning)}
        scores["collisions"] = r.collisions
        scores["cycles"] = self.sim.time
        scores["finished"] = r.state is RobotState.FINISHED
        scores["finished_at_start"] = scores["finished"] and _cell(r.x, r.y) == _cell(*self.start_xy)
        return scores

    def _final_reward(self, official: dict[str, Any]) -> float:
        if not official["finished_at_start"]:
            return 0.0
        ratio = official["map_score"] / max(official["map_max"], 1)
        return FINAL_SCALE / 2 * (ratio + official["path_score"])
