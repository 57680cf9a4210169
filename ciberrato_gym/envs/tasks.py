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

**Years, variants and modes.** ``year`` picks the shipped preset folder (``rmi-2122``, ``rmi-2223``,
``rmi-2324``, ``rmi-2425``), ``challenge`` a variant of the task's challenge in that year (C1a, C2a,
C2-min, C3-min, C4XL; :func:`ciberrato_gym.resources.official_challenges`), and ``scoring`` the live
scoring mode, by default the one the year's challenge ran with (§8.5.1). In the line modes (4–7) the
tasks grade against the line years' 49 × 21 reference files (``mapping.out`` of mode 5,
``planning.out`` of mode 6, §8.5.6) with the year's script version (``2223`` in 2022/23, ``2311`` in
2023/24; ``script=`` names another, §8.5.8); agents write line maps with
:class:`ciberrato_gym.scoring.linemap.LineMap` and line paths with
:func:`ciberrato_gym.scoring.mapfile.format_path` (``scale=1``). Each year/variant is also a
registered id ``CiberRato-<challenge>-<yyyy>-v0`` (hyphens dropped: ``CiberRato-C2min-2324-v0``).

Rewards are ``sum(reward_weights[name] * info["rewards"][name])``; the weights' defaults are
each class's :meth:`~ChallengeEnv.default_config` and a ``reward_weights={...}`` kwarg
overrides any of them; ``env.unwrapped.config["reward_weights"]`` reads them back.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar

from ..formats import require_finite_run
from ..formats.errors import FormatError
from ..formats.lab import Lab
from ..physics.simulator import Scorer
from ..resources import DEFAULT_YEAR, challenge, challenge_base, preset
from ..scoring.cells import Cell, cell_of
from ..scoring.grading import grade_episode, map_ratio, year_script
from ..scoring.modes import MAPPING, MODES, PLANNING, SCORING_MODES, LapCounter, make_scorer, reference_text
from . import validation as check
from .ciberrato_env import CiberRatoEnv

YEAR = DEFAULT_YEAR
__all__ = ["C1ControlEnv", "C2MappingEnv", "C3PlanningEnv", "C4Env", "ChallengeEnv", "challenge_base"]


class ChallengeEnv(CiberRatoEnv):
    """What the challenge tasks share: presets by year, the scorer by mode, submissions, weights.

    ## Arguments
    As :class:`CiberRatoEnv`, plus ``year`` (the shipped preset folder, e.g. ``"rmi-2425"``;
    ``lab``/``grid``/``params`` override its files), ``challenge`` (a variant of the task's
    challenge in that year, e.g. ``"C1a"``, ``"C2-min"``, ``"C4XL"``; default the challenge
    itself), ``scoring`` (the live scoring mode 0–7 of §8, a row of
    :data:`ciberrato_gym.scoring.modes.MODES`: its scorer and its map kind; default the mode that year's challenge used,
    :func:`ciberrato_gym.resources.challenge`), ``script`` (the scoring-script version that grades
    the files, :data:`ciberrato_gym.scoring.scripts.SCRIPTS`; default the year's,
    :func:`ciberrato_gym.scoring.grading.year_script`, else the mode's row) and ``reward_weights`` (overrides
    of :meth:`default_config`). ``info["score"]`` is the live score.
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
        challenge: str | None = None,
        script: str | None = None,
        **kwargs: Any,
    ) -> None:
        checked_scoring = check.check_scoring(scoring, SCORING_MODES)  # before anything is built
        defaults = self.default_config()["reward_weights"]
        overrides = check.check_weights(reward_weights or {}, defaults, type(self).__name__)
        variant = self.challenge if challenge is None else challenge
        if challenge_base(variant) != self.challenge:
            raise ValueError(f"challenge {variant!r} is not a {self.challenge} challenge; make the "
                             f"CiberRato-{challenge_base(variant)}-v0 task for it")  # fmt: skip
        if lab is None or grid is None or params is None:
            lab_p, grid_p, param_p = preset(year, variant)
            lab = lab_p if lab is None else lab
            grid = grid_p if grid is None else grid
            params = param_p if params is None else params
        self._lab_source = lab.name if isinstance(lab, Lab) else str(lab)
        super().__init__(lab=lab, grid=grid, params=params, leds=self.default_leds if leds is None else leds, **kwargs)
        self.year, self.variant = year, variant
        self.scoring = self._official_scoring(year, variant) if checked_scoring is None else checked_scoring
        self.maps = MODES[self.scoring].maps if self.scoring is not None else MODES[0].maps  # cells or lines
        mode_script = MODES[self.scoring].script if self.scoring is not None else None
        self.script = script if script is not None else year_script(year) or mode_script
        weights = {**defaults, **overrides}
        self.reward_weights = weights
        self.config.update(
            challenge=variant, year=year, scoring=self.scoring, script=self.script, reward_weights=dict(weights)
        )
        require_finite_run(self.params, f"the {self.challenge} task (scored at the episode's end)")
        self._submitted: dict[str, str] = {}
        self._references: dict[str, str] = {}

    @classmethod
    def _official_scoring(cls, year: str, variant: str) -> int | None:
        """The scoring mode the year's challenge ran with (§8.5.1); the class's own if not shipped."""
        try:
            return challenge(year, variant).scoring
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
        """Hand in the agent's ``.map`` and/or ``.path`` (text or files); returns the grade once the episode has ended.

        Returns:
            After the episode's end (terminated or truncated): the official grade of the files,
            at once (the natural loop: run the episode, then hand in the files); the final
            reward is not paid again. **While the episode runs: ``None``**, by design and not an
            error: the files are kept and graded at the end, in ``info["official"]`` of the last
            step and in its final reward terms (``map``, ``path``), so that an agent can hand in
            its map before its last step and be rewarded for it. A later ``submit`` during the
            same episode replaces the earlier text; ``reset()`` forgets it.
        """
        if map_file is not None:
            map_text = Path(map_file).read_text()
        if path_file is not None:
            path_text = Path(path_file).read_text()
        if map_text is not None:
            self._submitted["map"] = map_text
        if path_text is not None:
            self._submitted["path"] = path_text
        # The episode has ended iff its outcome is kept for repeating (CiberRatoEnv._step_end sets
        # it, reset clears it): no flag of the task's own, so no _step_end override (~0.4 µs a step).
        return self.official_scores() if self._over is not None else None

    # --- hooks ---------------------------------------------------------------------------------

    def _make_scorer(self) -> Scorer | None:
        if self.scoring is None:
            return None
        return self._checked_scorer()

    def _checked_scorer(self, order: str | None = None) -> Scorer:
        """The mode's scorer; a lab without the mode's loop (4, 7) fails naming the lab file (§8.5.2)."""
        assert self.scoring is not None
        try:
            return make_scorer(self.scoring, self.lab, self.params, grid=self.grid, order=order, world=self.sim.world)
        except FormatError as err:
            raise type(err)(f"{self._lab_source} (--scoring {self.scoring})", err.message) from None

    def _task_info(self) -> dict[str, Any]:
        robot = self._robot  # not the property: asked for in step() and reset(), after the robot is placed
        assert robot is not None
        return {"score": robot.score.score}

    def _reset_task(self) -> None:
        robot = self._robot  # not the property: reset() has just placed it
        assert robot is not None
        self._submitted = {}
        self._visited_cells: set[Cell] = {cell_of(robot.x, robot.y)}
        self._last_collisions = 0
        self._targets_found: set[int] = {robot.ground} if robot.ground >= 0 else set()

    def _exploration_terms(self) -> dict[str, float]:
        """``explore``: cells entered for the first time; ``target``: targets first stood on
        (ground sensor); ``collision``: collision episodes begun (rising edges), this cycle."""
        robot = self._robot
        assert robot is not None  # the terms are asked for in step(), after a reset
        cell = cell_of(robot.x, robot.y)
        visited = self._visited_cells
        explore = target = 0.0  # branches, not flags turned into floats afterwards
        if cell not in visited:
            visited.add(cell)
            explore = 1.0
        ground = robot.ground
        if ground >= 0 and ground not in self._targets_found:
            self._targets_found.add(ground)
            target = 1.0
        total = robot.collisions
        collisions, self._last_collisions = total - self._last_collisions, total
        return {"explore": explore, "target": target, "collision": float(collisions)}

    def _graded_files(self, map_reference: str | None, path_reference: str | None) -> dict[str, Any]:
        submitted = self._submitted
        return grade_episode(
            *self._grade_facts(),
            map_reference,
            path_reference,
            submitted.get("map"),
            submitted.get("path"),
            self.script,
        )

    # --- references (built on first use, the lab never changes) -------------------------------

    def _reference(self, name: str) -> str:
        """Reference file ``name`` of this lab and start in the mode's map kind (the table of modes):
        the cell years' form (§8.2–8.3) or, in the line modes, the line years' (§8.5.6)."""
        text = self._references.get(name)  # read at every episode's end: one lookup
        if text is None:
            text = self._references[name] = reference_text(self.maps, name, self.lab, self.start_xy)
        return text

    @property
    def reference_map(self) -> str:
        """``mapping.out`` for this lab and start (§8.2; the 49 × 21 line map in the line modes)."""
        return self._reference(MAPPING)

    @property
    def reference_planning(self) -> str:
        """``planning.out`` for this lab and start (§8.3; the line map and tour in the line modes)."""
        return self._reference(PLANNING)


class C1ControlEnv(ChallengeEnv):
    """C1, control: drive laps of the maze's loop as fast as possible without collisions.

    ## Action space
    ``Box(-1, 1, (2,))``: left/right motor power × 0.15 (Finish is not offered: in C1 it wipes
    the score, spec §8.1; pass ``leds=("end",)`` to get it anyway).
    ## Observation space
    As :class:`CiberRatoEnv` with the C1 config: IR, ground, collision (no compass, GPS, beacons);
    in the line labs also ``line``, the 7-element line sensor (official noise:
    LineSensorTrueProb 0.98).
    ## Rewards
    One term, ``score``: the official live score's change this cycle, weight 1, so the
    cumulative reward is the live score at every cycle, in any mode (mode 1: +10 per next loop
    cell entered in order, −CollisionWallPenalty (5) per collision episode; the line years'
    mode 4: +10 per next 1 × 1 loop cell, −10 per cycle off the loop, §8.5.3; mode 7 the same
    on the 45° loop of points 0.5 apart, §8.5.4; modes 5/6: +10 per cycle away from the lines).
    ## Starting state
    The grid's slot 1 pose; ``info["score"]`` is the live score from then on.
    ## Episode end
    Truncated at SimTime (5000 cycles). ``info["official"]``: ``score`` (the live score),
    ``loop_cells`` (the loop's cells, or points in mode 7), ``laps`` (completed laps, as the
    mode's scorer counts the loop points it paid; 0 after Finish), ``collisions``,
    ``cycles`` and ``finished``.
    ## Arguments
    As :class:`ChallengeEnv`, plus ``loop_order`` ("2425": straight/right/left, or "2122":
    right/straight/left, §8.1; default the year's challenge's,
    :attr:`ciberrato_gym.resources.Challenge.loop_order`, else mode 1's in
    :data:`ciberrato_gym.scoring.modes.MODES`: never guessed from a path).
    ``scoring=4`` or ``7`` works with any lab; one without a loop
    of the mode fails at ``reset`` with :class:`~ciberrato_gym.scoring.line_control.NoLoopError`
    naming the lab file.
    ## Registered configurations
    * ``CiberRato-C1-v0``: ``year="rmi-2425"`` (loop order 2425).
    * ``CiberRato-C1-2122-v0``: ``year="rmi-2122", loop_order="2122"``.
    * ``CiberRato-C1-2223-v0``: ``year="rmi-2223"`` (line loop of 116 cells, scoring mode 4, §8.5.3).
    * ``CiberRato-C1-2324-v0``: ``year="rmi-2324"`` (45° line loop of 228 points, scoring mode 7, §8.5.4).
    * ``CiberRato-C1a-2324-v0``: ``year="rmi-2324", challenge="C1a"`` (the C1a lab, C1 grid and
      config; 220 points, mode 7).
    """

    challenge = "C1"
    default_scoring = 1
    default_leds = ()

    @classmethod
    def default_config(cls) -> dict[str, Any]:
        return {"reward_weights": {"score": 1.0}}

    def __init__(self, loop_order: str | None = None, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.loop_order = loop_order or self._official_loop_order(self.year, self.variant)
        self.config["loop_order"] = self.loop_order

    @staticmethod
    def _official_loop_order(year: str, variant: str) -> str:
        """The turn order of the year's challenge (:class:`~ciberrato_gym.resources.Challenge`),
        else mode 1's default (the table of modes), never a guess from a file name."""
        try:
            official = challenge(year, variant).loop_order
        except FileNotFoundError:
            official = None
        default = MODES[1].loop_order
        assert default is not None
        return official or default

    def _make_scorer(self) -> Scorer | None:
        return self._checked_scorer(self.loop_order if self.scoring == 1 else None)

    def _reset_task(self) -> None:
        super()._reset_task()
        self._last_score = self.robot.score.score

    def _reward_terms(self, official: dict[str, Any] | None) -> dict[str, float]:
        score = self.robot.score.score
        delta, self._last_score = float(score - self._last_score), score
        return {"score": delta}

    @property
    def loop(self) -> list[Cell]:
        """The C1 loop of absolute cells from this start (§8.1)."""
        if "_loop" not in self.__dict__:
            from ..scoring.control import c1_loop

            self._loop = c1_loop(self.lab, self.start_xy, self.loop_order)
        return self._loop

    def official_scores(self) -> dict[str, Any]:
        grade = {**super().official_scores(), "score": self.robot.score.score}
        if self.scoring is None or MODES[self.scoring].loop is None:
            return grade  # modes 0, 2, 3, 5, 6 have no loop: the live score only
        scorer: LapCounter = self.sim.scorer  # type: ignore[assignment]
        # The scorer counts the loop points paid; after Finish no lap counts (§8.1, §8.5.2).
        return {**grade, "loop_cells": len(scorer.loop_for(self.start_xy)), "laps": scorer.laps(self.robot.id)}


class C2MappingEnv(ChallengeEnv):
    """C2, mapping: explore the maze with GPS and compass and hand in its map.

    ## Action space
    ``Box(-1, 1, (3,))``: left/right motor power × 0.15, then Finish (EndLed) when > 0.
    ## Observation space
    C2 config: IR, compass, beacon, ground, collision and GPS (with its per-run offset); in
    the line labs also ``line`` (the line sensor, official noise kept).
    ## Rewards
    ``explore`` (weight 1) per cell entered for the first time, ``collision`` (weight −1) per
    collision episode; at the episode's end ``map`` (weight 100): map score / maximum of the
    submitted map (official mapping_score.awk rules against ``mapping.out``).
    ## Starting state
    The grid's slot 1 pose; the live score is the mode-2 one (collision penalties, §8.2); in
    mode 5 it counts up, +10 per cycle away from the lines (§8.5.7), and is not graded.
    ## Episode end
    Terminated on Finish, truncated at SimTime. ``info["official"]``: ``map_score``,
    ``map_max``, ``map_submitted``, ``script``, ``finished``, ``collisions``, ``cycles``.
    ## Arguments
    As :class:`ChallengeEnv`; submit the map with ``env.unwrapped.submit(map_text=...)``. In
    mode 5 the map is the 49 × 21 line map (:class:`~ciberrato_gym.scoring.linemap.LineMap`),
    graded against the line ``mapping.out`` with the year's script (§8.5.8).
    ## Registered configurations
    * ``CiberRato-C2-v0``: ``year="rmi-2425"``.
    * ``CiberRato-C2-2223-v0``: ``year="rmi-2223"`` (line map, mode 5, script 2223).
    * ``CiberRato-C2a-2223-v0``: ``year="rmi-2223", challenge="C2a"`` (mode 5, script 2223).
    * ``CiberRato-C2-2324-v0``: ``year="rmi-2324"`` (45° line map, mode 5, script 2311).
    * ``CiberRato-C2min-2324-v0``: ``year="rmi-2324", challenge="C2-min"`` (the small lab, mode 5,
      script 2311).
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
    C3 config: IR, compass, beacons, ground, collision and GPS; in the line labs also ``line``.
    ## Rewards
    ``explore`` (weight 1) per new cell, ``target`` (10) per target first stood on,
    ``collision`` (−1) per collision episode; at the end ``path`` (100): the official path
    score (planning_score.awk, maximum 1) of the submitted path.
    ## Starting state
    The grid's slot 1 pose; the live score is the mode-3 one (collision penalties, §8.3); in
    mode 6 the §8.5.7 one (+10 per cycle away from the lines, not graded).
    ## Episode end
    Terminated on Finish, truncated at SimTime. ``info["official"]``: ``path_score``,
    ``path_max``, ``path_error``, ``path_submitted``, ``script``, ``finished``, ``collisions``,
    ``cycles``.
    ## Arguments
    As :class:`ChallengeEnv`; submit with ``env.unwrapped.submit(path_text=...)``. In mode 6
    the path is of line nodes (units, every 2, relative to the start node; ``format_path(nodes,
    scale=1)``), graded against the line ``planning.out`` with the year's script (§8.5.8).
    ## Registered configurations
    * ``CiberRato-C3-v0``: ``year="rmi-2425"``.
    * ``CiberRato-C3-2223-v0``: ``year="rmi-2223"`` (line tour, mode 6, script 2223).
    * ``CiberRato-C3-2324-v0``: ``year="rmi-2324"`` (45° line tour, mode 6, script 2311).
    * ``CiberRato-C3min-2324-v0``: ``year="rmi-2324", challenge="C3-min"`` (the small lab, mode 6,
      script 2311).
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
    C4 config: IR (σ 0.1), compass (σ 2°), beacons (σ 2°), ground, collision; motors 1.5 %;
    in the line labs also ``line``.
    ## Rewards
    ``explore`` (weight 1) per new cell, ``target`` (10) per target first stood on,
    ``collision`` (−1) per collision episode; at the end ``map`` (50): map score / maximum and
    ``path`` (50): path score of the submitted files, both 0 unless the robot finished inside
    the start cell.
    ## Starting state
    The grid's slot 1 pose; the live score is the mode-3 one (§8.4: "same simulator mode"),
    in the line years the mode-6 one (§8.5.7).
    ## Episode end
    Terminated on Finish, truncated at SimTime. ``info["official"]``: map and path scores
    (both against ``planning.out``, the line one in mode 6), ``script``, ``collisions``,
    ``cycles``, ``finished`` and ``finished_at_start``.
    ## Arguments
    As :class:`ChallengeEnv`; submit with ``env.unwrapped.submit(map_text=..., path_text=...)``.
    ## Registered configurations
    * ``CiberRato-C4-v0``: ``year="rmi-2425"`` (beacons on).
    * ``CiberRato-C4-2122-v0``: ``year="rmi-2122"``.
    * ``CiberRato-C4-2223-v0``: ``year="rmi-2223"`` (line map and tour, mode 6, script 2223).
    * ``CiberRato-C4XL-2223-v0``: ``year="rmi-2223", challenge="C4XL"`` (the XL lab, mode 6,
      script 2223).
    * ``CiberRato-C4-2324-v0``: ``year="rmi-2324"`` (45° lines, mode 6, script 2311).
    """

    challenge = "C4"
    default_scoring = 3

    @classmethod
    def default_config(cls) -> dict[str, Any]:
        return {"reward_weights": {"explore": 1.0, "target": 10.0, "collision": -1.0, "map": 50.0, "path": 50.0}}

    def official_scores(self) -> dict[str, Any]:
        planning = self._reference(PLANNING)
        return self._graded_files(planning, planning)

    def _reward_terms(self, official: dict[str, Any] | None) -> dict[str, float]:
        terms = self._exploration_terms()
        graded = official is not None and official["finished_at_start"]
        terms["map"] = map_ratio(official) if graded else 0.0  # type: ignore[arg-type]
        terms["path"] = official["path_score"] if graded else 0.0  # type: ignore[index]
        return terms
