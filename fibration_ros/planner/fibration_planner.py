"""The planner: scene -> base stage -> fiber lifts -> search -> lift -> verify -> result.

``FibrationPlanner`` holds one scene and caches what each stage depends on: the base occupancy
on the scene and grid, the stage workspaces on the start's base component, so moving the start
within its component or changing the goal reuses them. A query does its work in the order of
what an answer costs (``_QueryRun``, one method per step): the cheap proofs and the cheap searches
first, then the lifts interleaved with search slices, then finer chains restricted to the coarser
ones while the budget allows; when neither a verified trajectory nor a proof comes, it answers
``unknown`` with what each level left undecided.
"""
from __future__ import annotations

import math
import threading
import time
from dataclasses import asdict

import numpy as np

from fibration_ros.stages import certificates
from fibration_ros.search import path_repair
from fibration_ros.core import verify
from fibration_ros.core.densify import densify
from fibration_ros.core.resolution import Resolution
from fibration_ros.core.result import Certificate, PlanResult, Reason, Status, Trajectory
from fibration_ros.core.scene import Circle, PolygonObstacle, Query, Scene, SceneError
from fibration_ros.search.answer_search import AnswerSearch
from fibration_ros.core.kinematics import tip_position
from fibration_ros.core.verify import VERIFY_EXACT_WITHIN, ArmChecker, far_obstacle_bound, verify_trajectory
from fibration_ros.stages.chain import StageCache
from fibration_ros.stages.workspace import StageWorkspace

# the search certifies motions with clearance lower bounds beyond this distance (m)
SEARCH_EXACT_WITHIN = 0.3
# the reduced-space A* gets this share of the remaining time (at most SEARCH_SECONDS) once a
# chain is complete (0.03 s: paper_5r warm 0.15 -> 0.09 s, corridor 0.19 -> 0.13 s cold)
SEARCH_SHARE = 0.3
SEARCH_SECONDS = 0.03
# bidirectional slices before the base stage and right after it (at most this share of the budget)
PRE_STAGE_SLICE_SECONDS = 0.005
FIRST_SLICE_SECONDS = 0.015
FIRST_SLICE_SHARE = 0.1
# after each lift the search gets this share of the lift's time, so a proof costs at most
# 1.5x its stages and an answer the search finds costs at most 3x its search
SLICE_PER_LIFT = 0.5
MIN_SLICE_SECONDS = 0.003
# a finer chain is built for a proof (the search already had a third of the time): smaller slices
REFINED_SLICE_PER_LIFT = 0.2
# A refined level halves the lattice cell and doubles the grid and fiber, but its lifts stay
# inside the coarser level's sets: about 3x the coarser level's stage work (caged_04r_612: base
# 4.4x, lift 3 4.6x, and it proves at stage 3, 1.2x the coarser chain; a global refinement
# is 8x). It follows when that fits this share of the remaining time.
REFINEMENT_COST = 3.0
REFINEMENT_SHARE = 2 / 3
# a start side of this many nodes once a chain is complete and its searches ran: not one
# motion out of the start was certified (caged_04r_612), so a finer chain is the better use of
# the time (paper_5r's start side, which the guide or the slices lead out, has 2-4 by then)
STUCK_START_NODES = 1

class _QueryRun:
    """One query, worked in the order of what an answer costs (``run``): the stage-0 proofs and
    link 1's arc, one straight motion onto a goal configuration, the base stage's proofs, a
    short bidirectional search, then the lifts (the proof attempt) each followed by a search
    slice, so whichever answer is cheaper arrives first; once a chain is complete its sets guide
    the search, and finer chains follow while the budget allows. Every step returns the answer
    it found or None."""

    def __init__(self, planner: "FibrationPlanner", query: Query, time_budget: float, timing, max_joint_step):
        self.planner, self.scene, self.query = planner, planner.scene, query
        self.time_budget, self.timing, self.max_joint_step = time_budget, timing, max_joint_step
        self.began = time.perf_counter()
        self.deadline = time.monotonic() + time_budget
        self.timings: dict[str, float] = {}
        self.checks_before = planner.link_checks
        self.stats: dict = {"time_s": self.timings, "stage_link_checks": 0, "resolution": asdict(planner.resolution)}
        self.start = np.asarray(query.start, dtype=float)
        self.tried: list[dict] = []
        self.search: AnswerSearch | None = None
        self.base_checked = False   # the base stage's proofs were tried (on cached stages)
        self.first_slice = True     # the first slice after R_2R is still to come

    def run(self) -> PlanResult:
        return (self.trivial_proofs() or self.cheap_searches() or self.stage_attempts()
                or self.unknown())

    # ---- outcomes --------------------------------------------------------------------------
    def finish(self, result: PlanResult) -> PlanResult:
        self.timings["total"] = time.perf_counter() - self.began
        planner = self.planner
        self.stats["collision_checks"] = self.stats["stage_link_checks"] + planner.link_checks - self.checks_before
        n, samples = self.scene.arm.n, planner.resolution.fiber_samples
        self.stats["full_grid_link_checks"] = n * float(samples) ** n
        result.stats = self.stats
        return result

    def infeasible(self, certificate: Certificate | None) -> PlanResult | None:
        if certificate is None:
            return None
        return self.finish(PlanResult(Status.INFEASIBLE, self.scene.arm.joint_names, certificate=certificate,
                                      message=f"infeasible: {certificate.explanation} "
                                              f"[stage {certificate.stage}, {certificate.reason.value}]"))

    def answer(self, path) -> PlanResult | None:
        """The verified trajectory of a found path (None, noted, when it fails verification)."""
        if path is None:
            return None
        search_seconds = time.perf_counter() - self.began
        shortcut_began = time.perf_counter()
        path = self.search.polish(path, search_seconds, self.deadline)
        self.timings["shortcut"] = time.perf_counter() - shortcut_began
        self.stats["search"] = self.search.summary()
        result = self.planner._trajectory(path, self.query, self.timing, self.max_joint_step, self.timings)
        if result is None:
            self.tried.append({**asdict(self.planner.resolution), "outcome": "path failed final verification"})
            return None
        return self.finish(result)

    def grow(self, seconds: float) -> PlanResult | None:
        """A bidirectional search slice of ``seconds`` (never past the deadline)."""
        return self.answer(self.search.grow(min(self.deadline, time.monotonic() + seconds)))

    # ---- the cheap proofs ------------------------------------------------------------------
    def trivial_proofs(self) -> PlanResult | None:
        """Stage 0 (reach, start, limits, goal region), link 1's arc, and the stages this
        planner has cached already."""
        planner, scene, query = self.planner, self.scene, self.query
        float_clearance = planner.validity.float_clearances(self.start)[0]
        start_clearance = planner.validity.certain_clearances(float_clearance, self.start)
        certificate = (certificates.check_reach(scene, query)
                       or certificates.check_start(planner.validity.link_contacts(self.start)[0], float_clearance)
                       or planner._check_start_limits(self.start)
                       or certificates.check_goal_region(scene, query)
                       or self._link1_proof())
        self.timings["trivial_checks"] = time.perf_counter() - self.began
        if certificate:
            return self.infeasible(certificate)
        if not (start_clearance > 0).all():
            return self.start_in_near_contact(float_clearance, start_clearance)
        if planner.resolution in planner._resolutions_built:
            # this planner built stages before: the ones already cached prove for free
            chain = planner.stages.chain(planner.resolution, self.start, self.stats)
            self.base_checked = chain is not None
            for m in range(1, (chain.built if chain else 0) + 1):
                result = self.infeasible(certificates.check_stage(scene, query, chain.get(m, self.stats),
                                                                  asdict(planner.resolution)))
                if result:
                    return result
        checker = planner._search_checker(float(start_clearance.min()))
        self.search = AnswerSearch(checker, query.goal, query.goal_tolerance, self.start,
                                   heuristics=planner._heuristics)
        return None

    def _link1_proof(self) -> Certificate | None:
        """R_1R from link 1 alone: one link's row of the base grid, about a millisecond, and it
        proves every query whose link 1 is pinned (the base stage's component lies over it)."""
        grid = self.planner.resolution.base_grid
        lengths = self.scene.arm.link_lengths
        if not self.planner.obstacles_near_link1:
            # nothing within link 1's reach: it turns all the way round, and a full circle of
            # elbows proves nothing that stage 0's reach rules do not
            return None
        start_elbow = lengths[0] * np.array([math.cos(self.start[0]), math.sin(self.start[0])])
        if np.linalg.norm(start_elbow - np.asarray(self.query.goal)) - self.query.goal_tolerance <= sum(lengths[1:]):
            # the disk of the start's cell holds the start's own elbow, from which the goal is
            # in reach: no arc can prove it, so the row is not worth computing
            return None
        centres = self.planner.stages.link1_arc(grid, float(self.start[0]))
        if centres is None:
            return None
        l1 = self.scene.arm.link_lengths[0]
        elbows = l1 * np.stack([np.cos(centres), np.sin(centres)], axis=1)
        return certificates.check_stage_disks(
            self.scene, self.query, 1, elbows, l1 * math.pi / grid,
            {"stage_link1_arc_cells": len(centres), **asdict(self.planner.resolution)},
            f"link 1 alone turns through {len(centres)} of {grid} cells of q1 from the start")

    def base_proofs(self) -> PlanResult | None:
        """R_1R and R_2R from the base component's cells as disks: the base stage's proofs at
        the cost of its occupancy, before any workspace lattice is marked."""
        if self.base_checked:
            return None
        self.base_checked = True
        began = time.perf_counter()
        samples = self.planner.stages.base_samples(self.planner.resolution.base_grid, self.start, self.stats)
        self.timings["base_occupancy"] = time.perf_counter() - began
        if samples is None:
            return None
        evidence = {"stage_component_cells": len(samples.cells), **asdict(self.planner.resolution)}
        return self.infeasible(
            certificates.check_stage_disks(self.scene, self.query, 1, samples.elbows, samples.elbow_uncertainty,
                                           evidence, "the elbows of the start's base component")
            or certificates.check_stage_disks(self.scene, self.query, 2, samples.tips, samples.tip_uncertainty,
                                              evidence, "the tips of link 2 over the start's base component"))

    # ---- the cheap searches ----------------------------------------------------------------
    def cheap_searches(self) -> PlanResult | None:
        """One straight motion onto a goal configuration, 2 ms of bidirectional search, the
        base stage's proofs, 3 ms more search, before any lattice stage: many queries need no
        more. The motion goes first: it answers the easy feasible queries at the cost of the
        goal draw; the first 2 ms of search answer most of the rest before the occupancy's
        13 ms at 256^2 (paper_3r 25 -> 8 ms, slot_wide_5r 47 -> 24 ms, interleaved medians of 7)
        and cost the base stage's proofs about 3 ms (caged_03r_602 6 -> 9 ms); a pinned link 1
        was proved before either."""
        slice_seconds = min(PRE_STAGE_SLICE_SECONDS, FIRST_SLICE_SHARE * self.time_budget)
        return (self.answer(self.search.direct()) or self.grow(0.4 * slice_seconds)
                or self.base_proofs() or self.grow(0.6 * slice_seconds))

    # ---- the stage attempts ----------------------------------------------------------------
    def stage_attempts(self) -> PlanResult | None:
        """The chain at the planner's resolution, then finer ones while they fit the budget,
        each restricted to the one before (a local refinement: its work and its sets stay
        inside the coarser sets, so it only ever closes the gap between them and the goal)."""
        resolution, coarser, coarser_resolution = self.planner.resolution, None, None
        for level in range(self.planner.max_refinements + 1):
            within = coarser if coarser is not None and StageCache.nests(resolution, coarser_resolution) else None
            result, refine, chain = self.stage_attempt(resolution, level, within)
            if result or not refine or time.monotonic() >= self.deadline:
                return result
            coarser, coarser_resolution, resolution = chain, resolution, resolution.refined()
        return None

    def stage_attempt(self, resolution: Resolution, level: int, within) -> tuple[PlanResult | None, bool, object]:
        """One chain: its proofs with search slices between the lifts, then the searches it
        guides. Returns (answer, whether a finer chain should follow, the chain); notes in
        ``tried`` what the level left undecided."""
        planner, scene, query, stats = self.planner, self.scene, self.query, self.stats
        entry = {**asdict(resolution), "level": level, "within_level": None if within is None else level - 1}

        def expected(m: int) -> float:
            """A finer stage costs about REFINEMENT_COST times the coarser one (a stage not
            built at the coarser level, or the first level, is only started before the
            deadline): a stage that would not fit is not started, so no lift overruns the
            budget by more than that estimate's error."""
            return 0.0 if within is None else REFINEMENT_COST * within.stage_seconds(m)

        if within is not None and time.monotonic() + expected(2) > self.deadline:
            self.tried.append({**entry, "outcome": f"not started: its base stage (about {expected(2):.2f} s) "
                                                   f"would overrun the budget"})
            return None, False, None
        stage_began = time.perf_counter()
        chain = planner.stages.chain(resolution, self.start, stats, within=within)
        planner._resolutions_built.add(resolution)
        self.timings["stages"] = self.timings.get("stages", 0.0) + time.perf_counter() - stage_began
        if chain is None:
            # the exact check said the start is free, yet its whole cell counts as blocked:
            # only possible through rounding, so claim nothing
            self.tried.append({**entry, "outcome": "start cell blocked"})
            return None, False, None
        for m in range(1, scene.arm.n + 1):
            lifting = chain.built < m
            # a lift is the unit of stage work that can be skipped when the budget is gone
            if lifting and time.monotonic() + expected(m) > self.deadline:
                stats["stage_cells"] = [stage.cell_count for stage in chain.stages]
                built = f"R_1R..R_{chain.built}R of R_{scene.arm.n}R"
                outcome = (f"time ran out after building {built}" if time.monotonic() > self.deadline else
                           f"stopped after building {built}: the next lift (about {expected(m):.2f} s) "
                           f"would overrun the budget")
                self.tried.append({**entry, **self._closest(chain.stages), "outcome": outcome})
                return None, False, chain
            stage_began = time.perf_counter()
            stage = chain.get(m, stats)
            lift_seconds = time.perf_counter() - stage_began
            certificate = certificates.check_stage(scene, query, stage, asdict(resolution))
            self.timings["stages"] += time.perf_counter() - stage_began
            result = self.infeasible(certificate) or self._slice_after(m, lifting, lift_seconds, level)
            if result:
                return result, False, chain
        stats["stage_cells"] = [stage.cell_count for stage in chain.stages]
        result, refine = self.guided_searches(chain, resolution, level)
        if result is None:
            self.tried.append({**entry, **self._closest(chain.stages), "outcome": "no verified path in the time given"})
        return result, refine, chain

    def _closest(self, stages) -> dict:
        """What stayed undecided at this level: per stage built, how far its set is from the
        goal (m) and the remaining reach a proof must exceed (plus the tolerance)."""
        lengths, goal = self.scene.arm.link_lengths, self.query.goal
        certifiable = [s for s in stages if s.certifiable]
        return {"stage_distances": [round(s.distance_to(goal), 4) for s in certifiable],
                "remaining_reaches": [round(float(sum(lengths[s.stage:])), 4) for s in certifiable]}

    def _slice_after(self, m: int, lifting: bool, lift_seconds: float, attempt: int) -> PlanResult | None:
        """The search slice that follows stage m's proof attempt."""
        if m == 2 and self.first_slice:
            # R_1R and R_2R came with the base stage: their proofs are cheap, so they go
            # before the first search slice
            self.first_slice = False
            return self.grow(min(FIRST_SLICE_SECONDS, FIRST_SLICE_SHARE * self.time_budget))
        if lifting and m > 2:
            share = SLICE_PER_LIFT if attempt == 0 else REFINED_SLICE_PER_LIFT
            return self.grow(max(MIN_SLICE_SECONDS, share * lift_seconds))
        return None

    def guided_searches(self, chain, resolution: Resolution, attempt: int) -> tuple[PlanResult | None, bool]:
        """The complete chain guides the search: goal seeds from its sets, then the A* inside
        the start's R_(n-1)R. Then the search gets a third of the remaining time (half when a
        stage sample comes near the goal, where a path is likelier) and finer stages follow when
        they (about REFINEMENT_COST times this chain) fit in REFINEMENT_SHARE of the remaining
        time, and always when the search is stuck at the start. A stage sample near the goal is
        a cell centre, not a reachable arm: keeping all the time for the search there left
        3 of 36 caged 3R scenes unknown after 10 s that the finer chain proves in 0.1 s."""
        n, search, stats = self.scene.arm.n, self.search, self.stats
        tips, pivots = chain.get(n, stats), chain.get(n - 1, stats)
        result = self.answer(search.guide(tips, pivots))
        if result:
            return result, False
        remaining = self.deadline - time.monotonic()
        result = self.answer(search.reduced(resolution, self._a_star_seconds(), self.deadline, pivots))
        if result:
            return result, False
        finer_possible = attempt < self.planner.max_refinements
        if finer_possible and len(search.repair.start_nodes) <= STUCK_START_NODES:
            # the search is stuck at the start even after the A*: the time gains it nothing, so
            # the finer chain takes it whatever it costs (its lifts stop before the deadline,
            # and slices between them give the search its turns)
            return None, True
        refine = finer_possible and REFINEMENT_COST * chain.build_seconds < REFINEMENT_SHARE * remaining
        # a stage sample near the goal makes a path likely: the search gets half the time first
        share = 1 / 2 if self.planner._goal_sampled(search, tips, self.query) else 1 / 3
        search_seconds = share * remaining if refine else self.deadline - time.monotonic()
        result = self.grow(search_seconds)
        if result:
            return result, False
        return None, refine

    def _a_star_seconds(self) -> float:
        return min(SEARCH_SECONDS, SEARCH_SHARE * max(0.0, self.deadline - time.monotonic()))

    # ---- neither ---------------------------------------------------------------------------
    @staticmethod
    def _tried_line(entry: dict) -> str:
        level = "" if "level" not in entry else (
            f"level {entry['level']}" + ("" if entry.get("within_level") is None else
                                         f" within level {entry['within_level']}'s sets") + ": ")
        line = (f"{level}grid {entry['base_grid']}, cell {entry['lattice_cell']:g} m, fiber {entry['fiber_samples']}, "
                f"step {entry['search_step']:g} m: {entry['outcome']}")
        if entry.get("stage_distances"):
            count = len(entry["stage_distances"])
            line += (f", undecided: R_1R..R_{count}R lie "
                     + ", ".join(f"{d:.3f}" for d in entry["stage_distances"]) + " m from the goal, a proof needs more than "
                     + ", ".join(f"{r:.3f}" for r in entry["remaining_reaches"]) + " m (+ the tolerance)")
        return line


    def start_in_near_contact(self, float_clearances: np.ndarray, certain: np.ndarray) -> PlanResult:
        """Neither free nor colliding: a link lies within the float positions' and distances'
        rounding of an obstacle without meeting it, where no computed clearance decides."""
        link = int(np.argmin(certain))
        bound = float(float_clearances[link] - certain[link])
        self.tried.append({"outcome": f"link {link + 1} of the start is within {bound:.2g} m (float rounding) "
                                      f"of an obstacle: neither free nor colliding"})
        return self.finish(PlanResult(Status.UNKNOWN, self.scene.arm.joint_names,
                                      unknown_reason=Reason.START_IN_NEAR_CONTACT, tried=self.tried,
                                      message=f"unknown: {self.tried[-1]['outcome']}"))

    def unknown(self) -> PlanResult:
        """The rest of the budget to the search (unless the stages ran out of it), then
        ``unknown`` with what each resolution tried and how far the search came."""
        if time.monotonic() < self.deadline:
            # nothing left to refine (or no finer stage fits): the search keeps the rest of the budget
            result = self.answer(self.search.grow(self.deadline))
            if result:
                return result
        summary = self.search.summary()
        self.stats["search"] = summary
        timed_out = time.monotonic() >= self.deadline - 1e-3
        reason = Reason.TIMEOUT if timed_out else Reason.SEARCH_EXHAUSTED
        stages = "; ".join(self._tried_line(t) for t in self.tried)
        undecided = (f"search: {summary['start_tree_nodes']} start-side and {summary['goal_tree_nodes']} goal-side "
                     f"nodes, {summary['goal_configurations']} goal configurations "
                     f"(elbow up {summary['goal_branches']['elbow_up']}, down {summary['goal_branches']['elbow_down']}), "
                     f"the start side's tip came within {summary['closest_tip_distance']:.3f} m of the goal")
        return self.finish(PlanResult(Status.UNKNOWN, self.scene.arm.joint_names, unknown_reason=reason,
                                      tried=self.tried,
                                      message=f"unknown: no verified trajectory and no proof ({stages}; {undecided})"))


def forget_shared_caches() -> None:
    """Empty the caches shared by every planner of an obstacle set (the checkers' compiled
    geometry, the goal-region overlay), so a benchmark's cold start pays for them."""
    verify._compiled.cache_clear()
    certificates._goal_region_sets.cache_clear()


class FibrationPlanner:
    def __init__(self, scene: Scene, resolution: Resolution = Resolution(), max_refinements: int = 2,
                 safety_margin: float = 0.002):
        self.scene = scene
        self.resolution = resolution
        self.max_refinements = max_refinements
        # searched motions keep this distance (m) from obstacles where the start allows it
        self.safety_margin = safety_margin
        # the reference checker (shapely decides inside): its clearances decide the start-collision
        # certificate, and the search checker's even-odd ray count can misplace a point 1e-12 m
        # from a long edge. Far from a polygon a lower bound: clearance 0 is exact all the same
        self.validity = ArmChecker(scene, exact_within=VERIFY_EXACT_WITHIN)
        self._search_checkers: dict[float, ArmChecker] = {}
        self._lock = threading.Lock()
        self._stages = StageCache(scene)
        self.stages_touched: dict = {}
        self._near_link1: bool | None = None   # obstacles_near_link1, found when first asked
        # the search heuristic's distance fields, per goal (for these obstacles: updates clear them)
        self._heuristics: dict = {}
        self._resolutions_built: set[Resolution] = set()

    # ---- obstacle changes -------------------------------------------------------------------
    def update_obstacles(self, obstacles, defer_stages: bool = False) -> dict:
        """Plan among ``obstacles`` from now on (the arm and resolution stay).

        Waits for a running plan (the planner's lock), so a plan sees one obstacle set from its
        start to its end. The stages keep their blocked fibers per pivot, updated only within
        reach of the obstacles added, moved or removed; every set built from them and every
        cache of obstacle distances (checkers, heuristics) is rebuilt for the new set. Returns
        what the change touched ({} when nothing changed). ``defer_stages``: the stages catch
        up when a query first needs them (a path repair needs none), and the return says only
        that they were deferred.
        """
        obstacles = tuple(obstacles)
        if not all(isinstance(o, (Circle, PolygonObstacle)) for o in obstacles):
            raise SceneError("update_obstacles takes Circle and PolygonObstacle obstacles (see scene.parse_obstacles)")
        scene = Scene(self.scene.arm, obstacles)
        with self._lock:
            if scene == self.scene:
                return {}
            touched = {"stages": "deferred"} if defer_stages else self._update_stages(scene)
            self.scene = scene
            checks = self.link_checks
            self.validity = ArmChecker(scene, exact_within=VERIFY_EXACT_WITHIN)
            self.validity.link_checks = checks   # the counter stays monotonic across updates
            self._search_checkers.clear()
            self._heuristics.clear()
            self._near_link1 = None
            self._resolutions_built.clear()   # no stage of the new set is built yet
            return touched

    def _update_stages(self, scene: Scene) -> dict:
        try:
            self.stages_touched = self._stages.update_obstacles(scene)   # the latest update's, deferred or not
            return self.stages_touched
        except BaseException:
            # half-updated caches would be stale for both sets: drop them, stay on the old set
            self._stages = StageCache(self._stages.scene)
            self._resolutions_built.clear()
            raise

    @property
    def obstacles_near_link1(self) -> bool:
        """Can some obstacle meet link 1 at any q1 (within l1 + the link radius of the base)?"""
        if self._near_link1 is None:
            arm = self.scene.arm
            near, _ = far_obstacle_bound(self.scene.obstacles, arm.link_lengths[0], arm.link_radius)
            self._near_link1 = bool(near)
        return self._near_link1

    @property
    def stages(self) -> StageCache:
        """The stage cache, on this planner's obstacles (a deferred update is applied now)."""
        if self._stages.scene != self.scene:
            try:
                self._update_stages(self.scene)
            except Exception:   # noqa: BLE001 - the stages start again on the planner's set
                self._stages = StageCache(self.scene)
        return self._stages

    # ---- stage workspaces -------------------------------------------------------------------
    def stage_workspaces(self, start, resolution: Resolution | None = None) -> list[StageWorkspace]:
        """R_1R .. R_nR for the start's base component (for plots and diagnostics)."""
        work = {"time_s": {}, "stage_link_checks": 0}
        with self._lock:
            chain = self.stages.chain(resolution or self.resolution, start, work)
            self._resolutions_built.add(resolution or self.resolution)
            if chain is None:
                return []
            return [chain.get(m, work) for m in range(1, self.scene.arm.n + 1)]

    @property
    def link_checks(self) -> int:
        return self.validity.link_checks + sum(c.link_checks for c in self._search_checkers.values())

    def _search_checker(self, start_clearance: float) -> ArmChecker:
        """A start closer than the margin still gets a plan: the margin shrinks to fit it (in
        0.1 mm steps, so the cache of checkers stays small however many queries come)."""
        # imported here: numba's import (0.12 s) then falls on the processes that search, not
        # on the node, which imports this module for its parameters
        from fibration_ros.search.search_checker import SearchChecker
        if not math.isfinite(start_clearance):   # no obstacle at all
            return self._search_checkers.setdefault(self.safety_margin, SearchChecker(self.scene, self.safety_margin))
        margin = min(self.safety_margin, math.floor(0.5 * start_clearance / 1e-4) * 1e-4)
        if margin not in self._search_checkers:
            self._search_checkers[margin] = SearchChecker(self.scene, margin, exact_within=SEARCH_EXACT_WITHIN)
        return self._search_checkers[margin]

    # ---- planning ---------------------------------------------------------------------------
    def plan(self, query: Query, time_budget: float = 2.0, max_joint_velocity=1.0,
             max_joint_step: float = 0.05, max_joint_acceleration=None) -> PlanResult:
        """``max_joint_velocity`` / ``max_joint_acceleration``: a scalar or one value per joint."""
        query.check_against(self.scene.arm)
        limits = (max_joint_velocity,) + (() if max_joint_acceleration is None else (max_joint_acceleration,))
        if not (all(np.all(np.asarray(v, dtype=float) > 0) for v in limits) and max_joint_step > 0
                and time_budget > 0):
            raise SceneError("time_budget, max_joint_velocity, max_joint_acceleration and max_joint_step "
                             "must be positive")
        timing = (max_joint_velocity, max_joint_acceleration)
        with self._lock:
            return self._plan(query, time_budget, timing, max_joint_step)

    def _plan(self, query: Query, time_budget, timing, max_joint_step) -> PlanResult:
        return _QueryRun(self, query, time_budget, timing, max_joint_step).run()

    def _check_start_limits(self, start: np.ndarray) -> Certificate | None:
        outside = self.scene.arm.outside_limits(start)
        if not outside:
            return None
        arm = self.scene.arm
        joints = [arm.joint_names[i] for i in outside]
        detail = ", ".join(f"{arm.joint_names[i]} = {start[i]:.4f} not in [{arm.lower[i]:g}, {arm.upper[i]:g}]"
                           for i in outside)
        return Certificate(0, Reason.START_OUTSIDE_LIMITS,
                           {"joints": joints, "positions": [float(start[i]) for i in outside],
                            "limits": [list(arm.joint_limits[i]) for i in outside]},
                           f"the start is outside the joint limits ({detail})")

    def _goal_sampled(self, search: AnswerSearch, tips: StageWorkspace, query: Query) -> bool:
        """Does a representative's tip come within its own drift bound (plus a cell) of the goal?"""
        hints = search.representative_hints(tips)
        if not len(hints):
            return False
        reach = (self.scene.arm.n - 1) * tips.cell_size / math.sqrt(2.0) + tips.cell_size + query.goal_tolerance
        distance = np.linalg.norm(tip_position(self.scene.arm.link_lengths, hints) - np.asarray(query.goal), axis=1)
        return bool(distance.min() <= reach)

    def _trajectory(self, path, query: Query, timing, max_joint_step, timings) -> PlanResult | None:
        lift_began = time.perf_counter()
        positions = densify(path, max_joint_step)
        timings["lift"] = time.perf_counter() - lift_began
        verify_began = time.perf_counter()
        check = verify_trajectory(self.scene, positions)
        self.validity.link_checks += check.link_checks
        timings["verify"] = time.perf_counter() - verify_began
        tip = tip_position(self.scene.arm.link_lengths, positions[-1])
        if not check.ok or np.linalg.norm(tip - np.asarray(query.goal)) > query.goal_tolerance:
            return None
        if self.scene.arm.outside_limits(positions.min(axis=0)) or self.scene.arm.outside_limits(positions.max(axis=0)):
            return None   # every point inside the box: so is every straight motion between them
        trajectory = Trajectory.timed(self.scene.arm.joint_names, positions, *timing)
        return PlanResult(Status.FEASIBLE, self.scene.arm.joint_names, trajectory=trajectory,
                          message=f"feasible: verified trajectory of {len(trajectory.positions)} points, "
                                  f"{trajectory.time_from_start[-1]:.2f} s, min clearance {check.min_clearance:.3f} m")

    # ---- replanning after an obstacle change ------------------------------------------------
    def replan(self, query: Query, previous_positions, time_budget: float = 2.0, max_joint_velocity=1.0,
               max_joint_step: float = 0.05, max_joint_acceleration=None, previous_obstacles=None,
               repair_seconds: float | None = None) -> PlanResult:
        """``plan`` for an arm on ``previous_positions`` (a path from the query's start to its
        goal, planned among ``previous_obstacles``, None: unknown): first its repair
        (``path_repair``: the part the obstacles added since block is bridged, the rest kept,
        for at most ``repair_seconds`` (None: path_repair.REPAIR_SECONDS) or half the budget),
        verified as every answer is; when that yields no verified trajectory, ``plan`` with the
        rest of the budget (a colliding start, or arguments plan() refuses, go to it at once)."""
        began = time.monotonic()
        repair_seconds = path_repair.REPAIR_SECONDS if repair_seconds is None else repair_seconds
        done = {"outcome": "not tried"}
        if max_joint_step > 0 and time_budget > 0:
            query.check_against(self.scene.arm)
            timing = (max_joint_velocity, max_joint_acceleration)
            with self._lock:
                start_clearance = float(self.validity.link_clearances(np.asarray(query.start, dtype=float)).min())
                if start_clearance > 0:
                    # the split only steers the repair (its answer is verified in full), so it
                    # looks at the obstacles the previous path was not planned among alone
                    planned_among = set(previous_obstacles or ())
                    added = tuple(o for o in self.scene.obstacles if o not in planned_among)
                    split_checker = ArmChecker(Scene(self.scene.arm, added), exact_within=SEARCH_EXACT_WITHIN)
                    result, done = path_repair.repair(
                        query, previous_positions, split_checker,
                        self._search_checker(start_clearance), self._heuristics,
                        lambda path, timings: self._trajectory(path, query, timing, max_joint_step, timings),
                        max_joint_step, min(repair_seconds, time_budget / 2))
                    if result is not None:
                        return result
            time_budget = max(time_budget / 2, time_budget - (time.monotonic() - began))
        result = self.plan(query, time_budget, max_joint_velocity, max_joint_step, max_joint_acceleration)
        result.stats["repair"] = done
        return result
