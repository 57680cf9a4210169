"""The RMI challenges as tasks: ``CiberRato-C1-v0`` … ``CiberRato-C4-v0`` and their year variants.

Each task is the faithful simulation of :class:`CiberRatoEnv` with a challenge's official lab,
grid and parameters (shipped in the package, chosen by ``year``; any of them overridable by
kwargs), the challenge's live scorer (spec §8, chosen by ``scoring``), named reward terms and
the official grade. A task is a handful of explicit hooks that ``reset`` and ``step`` call
(never a constructor): ``_make_scorer``, ``_reset_task``, ``_reward_terms``, ``_task_info`` and
``official_scores``. Years and scoring modes are *registrations* with ``kwargs`` (see
``ciberrato_gym.ENV_SPECS`` and each class's "Registered configurations"), not subclasses.

The official grades of C2–C4 come offline from the agent's map and path files: an agent hands
them to the env with :meth:`ChallengeEnv.submit` (text or file paths), before the last step or
after it (then ``submit`` returns the grade), and ``info["official"]`` of the last step
carries the official-equivalent scores, from :func:`ciberrato_gym.scoring.grading.grade_episode`.

Rewards are ``sum(reward_weights[name] * info["rewards"][name])``; the weights' defaults are
each class's :meth:`~ChallengeEnv.default_config` and a ``reward_weights={...}`` kwarg
overrides any of them; ``env.unwrapped.config["reward_weights"]`` reads them back.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar

from ..physics.simulator import Scorer
from ..resources import DEFAULT_YEAR, challenge, preset
from ..scoring.cells import Cell, cell_of
from ..scoring.grading import grade_episode, map_ratio
from ..scoring.live import make_scorer
from .ciberrato_env import CiberRatoEnv

YEAR = DEFAULT_YEAR


class ChallengeEnv(CiberRatoEnv):
    """What the challenge tasks share: presets by year, the scorer by mode, submissions, weights.

    ## Arguments
    As :class:`CiberRatoEnv`, plus ``year`` (the shipped preset folder, e.g. ``"rmi-2425"``;
    ``lab``/``grid``/``params`` override its files), ``scoring`` (the live scoring mode 0–7 of
    §8, from :func:`ciberrato_gym.scoring.live.make_scorer`; default the mode that year's
    challenge used, :func:`ciberrato_gym.resources.challenge`) and ``reward_weights``
    (overrides of :meth:`default_config`).
    """

    challenge: ClassVar[str] = ""
    default_scoring: ClassVar[int | None] = None
    default_leds: ClassVar[tuple[str, ...]] = ("end",)

    @classmethod
    def default_config(cls) -> dict[str, Any]:
        """The task's documented defaults: ``reward_weights`` by term name."""
        return {"reward_weights": {}}

    def __init__(
        self,
        year: str = YEAR,
        lab: Any = None,
        grid: Any = None,
        params: Any = None,
        leds: Any = None,
        scoring: int | None = None,
        reward_weights: Mapping[str, float] | None = None,
        **kwargs: Any,
    ) -> None:
        if lab is None or grid is None or params is None:
            lab_p, grid_p, param_p = preset(year, self.challenge)
            lab = lab_p if lab is None else lab
            grid = grid_p if grid is None else grid
            params = param_p if params is None else params
        super().__init__(lab=lab, grid=grid, params=params, leds=self.default_leds if leds is None else leds, **kwargs)
        self.year = year
        self.scoring = self._official_scoring(year) if scoring is None else int(scoring)
        weights = dict(self.default_config()["reward_weights"])
        unknown = sorted(set(reward_weights or {}) - set(weights))
        if unknown:
            raise ValueError(f"unknown reward term(s) {unknown}; {type(self).__name__} has {sorted(weights)}")
        weights.update({k: float(v) for k, v in (reward_weights or {}).items()})
        self.reward_weights = weights
        self.config.update(challenge=self.challenge, year=year, scoring=self.scoring, reward_weights=dict(weights))
        self._submitted: dict[str, str] = {}
        self._ended = False
        self._references: dict[str, str] = {}

    @classmethod
    def _official_scoring(cls, year: str) -> int | None:
        """The scoring mode the year's challenge ran with (§8.5.1); the class's own if not shipped."""
        try:
            return challenge(year, cls.challenge).scoring
        except FileNotFoundError:
            return cls.default_scoring

    # --- submissions ---------------------------------------------------------------------------

    def submit(
        self,
        map_text: str | None = None,
        path_text: str | None = None,
        map_file: str | os.PathLike | None = None,
        path_file: str | os.PathLike | None = None,
    ) -> dict[str, Any] | None:
        """Hand in the agent's ``.map`` and/or ``.path`` (text or files).

        During the episode they are graded at its end (``info["official"]`` of the last step,
        and the final reward terms). After the end, ``submit`` grades them at once and returns
        the official grade (the natural loop: run the episode, then hand in the files); the
        final reward is not paid again. Returns ``None`` while the episode runs.
        """
        if map_file is not None:
            map_text = Path(map_file).read_text()
        if path_file is not None:
            path_text = Path(path_file).read_text()
        if map_text is not None:
            self._submitted["map"] = map_text
        if path_text is not None:
            self._submitted["path"] = path_text
        return self.official_scores() if self._ended else None

    # --- hooks ---------------------------------------------------------------------------------

    def _make_scorer(self) -> Scorer | None:
        if self.scoring is None:
            return None
        return make_scorer(self.scoring, self.lab, self.params, grid=self.grid, world=self.sim.world)

    def _reset_task(self) -> None:
        robot = self.robot
        self._submitted = {}
        self._ended = False
        self._visited_cells: set[Cell] = {cell_of(robot.x, robot.y)}
        self._last_collisions = 0
        self._targets_found: set[int] = {robot.ground} if robot.ground >= 0 else set()

    def step(self, action):
        result = super().step(action)
        self._ended = result[2] or result[3]
        return result

    def _exploration_terms(self) -> dict[str, float]:
        """``explore``: cells entered for the first time; ``target``: targets first stood on
        (ground sensor); ``collision``: collision episodes begun (rising edges), this cycle."""
        robot = self.robot
        cell = cell_of(robot.x, robot.y)
        new_cell = cell not in self._visited_cells
        self._visited_cells.add(cell)
        new_target = robot.ground >= 0 and robot.ground not in self._targets_found
        if new_target:
            self._targets_found.add(robot.ground)
        collisions = robot.collisions - self._last_collisions
        self._last_collisions = robot.collisions
        return {"explore": float(new_cell), "target": float(new_target), "collision": float(collisions)}

    def _graded_files(self, map_reference: str | None, path_reference: str | None) -> dict[str, Any]:
        return grade_episode(
            **self._grade_facts(),
            map_reference=map_reference,
            path_reference=path_reference,
            map_text=self._submitted.get("map"),
            path_text=self._submitted.get("path"),
        )

    # --- references (built on first use, the lab never changes) -------------------------------

    @property
    def reference_map(self) -> str:
        """``mapping.out`` for this lab and start (§8.2)."""
        if "mapping" not in self._references:
            from ..scoring.reference import mapping_out

            self._references["mapping"] = mapping_out(self.lab, self.start_xy)
        return self._references["mapping"]

    @property
    def reference_planning(self) -> str:
        """``planning.out`` for this lab and start (§8.3)."""
        if "planning" not in self._references:
            from ..scoring.reference import planning_out

            self._references["planning"] = planning_out(self.lab, self.start_xy)
        return self._references["planning"]


class C1ControlEnv(ChallengeEnv):
    """C1, control: drive laps of the maze's loop as fast as possible without collisions.

    ## Action space
    ``Box(-1, 1, (2,))``: left/right motor power × 0.15 (Finish is not offered: in C1 it wipes
    the score, spec §8.1; pass ``leds=("end",)`` to get it anyway).
    ## Observation space
    As :class:`CiberRatoEnv` with the C1 config: IR, ground, collision (no compass, GPS, beacons).
    ## Rewards
    One term, ``score``: the official live score's change this cycle, weight 1 (in scoring
    mode 1: +10 per next loop cell entered in order, −CollisionWallPenalty (5) per collision
    episode; the line years' modes 4 and 7 score their loops as §8.5 says).
    ## Starting state
    The grid's slot 1 pose; ``info["score"]`` is the live score from then on.
    ## Episode end
    Truncated at SimTime (5000 cycles). ``info["official"]``: ``score`` (the live score),
    ``loop_cells``, ``laps`` (completed laps), ``collisions``, ``cycles`` and ``finished``.
    ## Arguments
    As :class:`ChallengeEnv`, plus ``loop_order`` ("2425": straight/right/left, or "2122":
    right/straight/left, §8.1).
    ## Registered configurations
    * ``CiberRato-C1-v0``: ``year="rmi-2425"`` (loop order 2425).
    * ``CiberRato-C1-2122-v0``: ``year="rmi-2122", loop_order="2122"``.
    * ``CiberRato-C1-2223-v0``: ``year="rmi-2223"`` (line loop, scoring mode 4, §8.5.3; the
      grade has the live ``score`` but no ``laps``).
    * ``CiberRato-C1-2324-v0``: ``year="rmi-2324"`` (45° line loop, scoring mode 7, §8.5.4).
    """

    challenge = "C1"
    default_scoring = 1
    default_leds = ()

    @classmethod
    def default_config(cls) -> dict[str, Any]:
        return {"reward_weights": {"score": 1.0}}

    def __init__(self, loop_order: str = "2425", **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.loop_order = loop_order
        self.config["loop_order"] = loop_order

    def _make_scorer(self) -> Scorer | None:
        assert self.scoring is not None
        order = self.loop_order if self.scoring == 1 else None
        return make_scorer(self.scoring, self.lab, self.params, grid=self.grid, order=order, world=self.sim.world)

    def _reset_task(self) -> None:
        super()._reset_task()
        self._last_score = self.robot.score.score

    def _reward_terms(self, official: dict[str, Any] | None) -> dict[str, float]:
        score = self.robot.score.score
        delta, self._last_score = float(score - self._last_score), score
        return {"score": delta}

    def _task_info(self) -> dict[str, Any]:
        return {"score": self.robot.score.score}

    @property
    def loop(self) -> list[Cell]:
        """The C1 loop of absolute cells from this start (§8.1)."""
        if "_loop" not in self.__dict__:
            from ..scoring.control import c1_loop

            self._loop = c1_loop(self.lab, self.start_xy, self.loop_order)
        return self._loop

    def official_scores(self) -> dict[str, Any]:
        from ..scoring.control import CONTROL_CELL_REWARD

        grade = {**super().official_scores(), "score": self.robot.score.score}
        if self.scoring != 1:  # the line modes (4, 7) count their own way: the live score only
            return grade
        # The live score is +10 per loop cell minus the penalty per collision episode (§8.1);
        # after Finish only the penalty is left, and so no lap counts.
        penalty = self.params.collision_wall_penalty * grade["collisions"]
        cells = 0 if self.robot.end_led else round((grade["score"] + penalty) / CONTROL_CELL_REWARD)
        return {**grade, "loop_cells": len(self.loop), "laps": cells // len(self.loop)}


class C2MappingEnv(ChallengeEnv):
    """C2, mapping: explore the maze with GPS and compass and hand in its map.

    ## Action space
    ``Box(-1, 1, (3,))``: left/right motor power × 0.15, then Finish (EndLed) when > 0.
    ## Observation space
    C2 config: IR, compass, beacon, ground, collision and GPS (with its per-run offset).
    ## Rewards
    ``explore`` (weight 1) per cell entered for the first time, ``collision`` (weight −1) per
    collision episode; at the episode's end ``map`` (weight 100): map score / maximum of the
    submitted map (official mapping_score.awk rules against ``mapping.out``).
    ## Starting state
    The grid's slot 1 pose; the live score is the mode-2 one (collision penalties, §8.2).
    ## Episode end
    Terminated on Finish, truncated at SimTime. ``info["official"]``: ``map_score``,
    ``map_max``, ``map_submitted``, ``finished``, ``collisions``, ``cycles``.
    ## Arguments
    As :class:`ChallengeEnv`; submit the map with ``env.unwrapped.submit(map_text=...)``.
    ## Registered configurations
    * ``CiberRato-C2-v0``: ``year="rmi-2425"``.
    """

    challenge = "C2"
    default_scoring = 2

    @classmethod
    def default_config(cls) -> dict[str, Any]:
        return {"reward_weights": {"explore": 1.0, "collision": -1.0, "map": 100.0}}

    def official_scores(self) -> dict[str, Any]:
        return self._graded_files(self.reference_map, None)

    def _reward_terms(self, official: dict[str, Any] | None) -> dict[str, float]:
        terms = self._exploration_terms()
        del terms["target"]  # C2 has no targets to find
        terms["map"] = map_ratio(official) if official is not None else 0.0
        return terms


class C3PlanningEnv(ChallengeEnv):
    """C3, planning: find the targets and hand in the shortest closed tour through them.

    ## Action space
    ``Box(-1, 1, (3,))``: left/right motor power × 0.15, then Finish (EndLed) when > 0.
    ## Observation space
    C3 config: IR, compass, beacons, ground, collision and GPS.
    ## Rewards
    ``explore`` (weight 1) per new cell, ``target`` (10) per target first stood on,
    ``collision`` (−1) per collision episode; at the end ``path`` (100): the official path
    score (planning_score.awk, maximum 1) of the submitted path.
    ## Starting state
    The grid's slot 1 pose; the live score is the mode-3 one (collision penalties, §8.3).
    ## Episode end
    Terminated on Finish, truncated at SimTime. ``info["official"]``: ``path_score``,
    ``path_max``, ``path_error``, ``path_submitted``, ``finished``, ``collisions``, ``cycles``.
    ## Arguments
    As :class:`ChallengeEnv`; submit with ``env.unwrapped.submit(path_text=...)``.
    ## Registered configurations
    * ``CiberRato-C3-v0``: ``year="rmi-2425"``.
    """

    challenge = "C3"
    default_scoring = 3

    @classmethod
    def default_config(cls) -> dict[str, Any]:
        return {"reward_weights": {"explore": 1.0, "target": 10.0, "collision": -1.0, "path": 100.0}}

    def official_scores(self) -> dict[str, Any]:
        return self._graded_files(None, self.reference_planning)

    def _reward_terms(self, official: dict[str, Any] | None) -> dict[str, float]:
        terms = self._exploration_terms()
        terms["path"] = official["path_score"] if official is not None else 0.0
        return terms


class C4Env(ChallengeEnv):
    """C4, localisation + mapping + planning, without GPS: the hardest challenge (§8.4).

    ## Action space
    ``Box(-1, 1, (3,))``: left/right motor power × 0.15, then Finish (EndLed) when > 0. The
    agent must return to the start and Finish.
    ## Observation space
    C4 config: IR (σ 0.1), compass (σ 2°), beacons (σ 2°), ground, collision; motors 1.5 %.
    ## Rewards
    ``explore`` (weight 1) per new cell, ``target`` (10) per target first stood on,
    ``collision`` (−1) per collision episode; at the end ``map`` (50): map score / maximum and
    ``path`` (50): path score of the submitted files, both 0 unless the robot finished inside
    the start cell.
    ## Starting state
    The grid's slot 1 pose; the live score is the mode-3 one (§8.4: "same simulator mode").
    ## Episode end
    Terminated on Finish, truncated at SimTime. ``info["official"]``: map and path scores
    (both against ``planning.out``), ``collisions``, ``cycles``, ``finished`` and
    ``finished_at_start``.
    ## Arguments
    As :class:`ChallengeEnv`; submit with ``env.unwrapped.submit(map_text=..., path_text=...)``.
    ## Registered configurations
    * ``CiberRato-C4-v0``: ``year="rmi-2425"`` (beacons on).
    * ``CiberRato-C4-2122-v0``: ``year="rmi-2122"``.
    """

    challenge = "C4"
    default_scoring = 3

    @classmethod
    def default_config(cls) -> dict[str, Any]:
        return {"reward_weights": {"explore": 1.0, "target": 10.0, "collision": -1.0, "map": 50.0, "path": 50.0}}

    def official_scores(self) -> dict[str, Any]:
        return self._graded_files(self.reference_planning, self.reference_planning)

    def _reward_terms(self, official: dict[str, Any] | None) -> dict[str, float]:
        terms = self._exploration_terms()
        graded = official is not None and official["finished_at_start"]
        terms["map"] = map_ratio(official) if graded else 0.0  # type: ignore[arg-type]
        terms["path"] = official["path_score"] if graded else 0.0  # type: ignore[index]
        return terms
