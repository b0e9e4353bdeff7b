"""The planner: scene -> base stage -> fiber lifts -> search -> lift -> verify -> result.

``FibrationPlanner`` holds one scene and caches what each stage depends on: the base occupancy
on the scene and grid, the stage workspaces on the start's base component, so moving the start
within its component or changing the goal reuses them. A query does its work in the order of
what an answer costs (``_plan``): the cheap proofs and the cheap searches first, then the lifts
interleaved with search slices, then finer resolutions while the budget allows; when neither a
verified trajectory nor a proof comes, it answers ``unknown`` with what was tried.
"""
from __future__ import annotations

import math
import threading
import time
from dataclasses import asdict, dataclass

import numpy as np

from . import certificates
from .lift import densify
from .result import Certificate, PlanResult, Reason, Status, Trajectory
from .scene import Circle, PolygonObstacle, Query, Scene, SceneError
from .answer_search import AnswerSearch
from .search_checker import SearchChecker
from .kinematics import tip_position
from .verify import ArmChecker, verify_trajectory
from .stages import StageCache
from .workspace import StageWorkspace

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
# a refined level halves the lattice cell and doubles the grid and fiber: about 8x the stage work
REFINEMENT_COST = 8.0

RESOLUTION_LIMITS = {
    "base_grid": (32, 2048),
    "lattice_cell": (0.005, 0.5),
    "fiber_samples": (16, 1024),
    "search_step": (0.005, 0.5),
    "orientation_bins": (16, 1024),
}


@dataclass(frozen=True)
class Resolution:
    base_grid: int = 256          # N x N cells over (q1, q2)
    lattice_cell: float = 0.04    # m, workspace lattice of the stage sets
    fiber_samples: int = 64       # orientations per S^1 fiber in the lifts
    search_step: float = 0.1      # m, pivot lattice of the reduced-space search
    orientation_bins: int = 64    # fiber bins of the last link in the search

    def __post_init__(self) -> None:
        for name, (low, high) in RESOLUTION_LIMITS.items():
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and low <= value <= high):
                raise SceneError(f"resolution {name} must be in [{low}, {high}], got {value!r}")

    def refined(self) -> "Resolution":
        """Twice as fine everywhere, clamped to the limits."""
        def clamp(name, value):
            low, high = RESOLUTION_LIMITS[name]
            return type(getattr(self, name))(min(high, max(low, value)))
        return Resolution(clamp("base_grid", self.base_grid * 2),
                          clamp("lattice_cell", self.lattice_cell / 2),
                          clamp("fiber_samples", self.fiber_samples * 2),
                          clamp("search_step", self.search_step / 2),
                          clamp("orientation_bins", self.orientation_bins * 2))


class FibrationPlanner:
    def __init__(self, scene: Scene, resolution: Resolution = Resolution(), max_refinements: int = 2,
                 safety_margin: float = 0.002):
        self.scene = scene
        self.resolution = resolution
        self.max_refinements = max_refinements
        # searched motions keep this distance (m) from obstacles where the start allows it
        self.safety_margin = safety_margin
        self.validity = ArmChecker(scene)
        self._search_checkers: dict[float, ArmChecker] = {}
        self._lock = threading.Lock()
        self.stages = StageCache(scene)
        # the search heuristic's distance fields, per goal (for these obstacles: updates clear them)
        self._heuristics: dict = {}
        self._resolutions_built: set[Resolution] = set()

    # ---- obstacle changes -------------------------------------------------------------------
    def update_obstacles(self, obstacles) -> dict:
        """Plan among ``obstacles`` from now on (the arm and resolution stay).

        Waits for a running plan (the planner's lock), so a plan sees one obstacle set from its
        start to its end. The stages keep their blocked fibers per pivot, updated only within
        reach of the obstacles added, moved or removed; every set built from them and every
        cache of obstacle distances (checkers, heuristics) is rebuilt for the new set. Returns
        what the change touched ({} when nothing changed).
        """
        obstacles = tuple(obstacles)
        if not all(isinstance(o, (Circle, PolygonObstacle)) for o in obstacles):
            raise SceneError("update_obstacles takes Circle and PolygonObstacle obstacles (see scene.parse_obstacles)")
        scene = Scene(self.scene.arm, obstacles)
        with self._lock:
            if scene == self.scene:
                return {}
            try:
                touched = self.stages.update_obstacles(scene)
            except BaseException:
                # half-updated caches would be stale for both sets: drop them, stay on the old set
                self.stages = StageCache(self.scene)
                self._resolutions_built.clear()
                raise
            self.scene = scene
            checks = self.link_checks
            self.validity = ArmChecker(scene)
            self.validity.link_checks = checks   # the counter stays monotonic across updates
            self._search_checkers.clear()
            self._heuristics.clear()
            self._resolutions_built.clear()   # no stage of the new set is built yet
            return touched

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
        """Work in the order of what an answer costs: the stage-0 proofs, one straight motion
        onto a goal configuration, the base stage's proofs, a short bidirectional search, then
        the lifts (the proof attempt) each followed by a search slice, so whichever answer is
        cheaper arrives first; once a chain is complete its sets guide the search, and finer
        chains follow while the budget allows."""
        began = time.perf_counter()
        deadline = time.monotonic() + time_budget
        timings: dict[str, float] = {}
        checks_before = self.link_checks
        names = self.scene.arm.joint_names
        stats: dict = {"time_s": timings, "stage_link_checks": 0, "resolution": asdict(self.resolution)}

        def finish(result: PlanResult) -> PlanResult:
            timings["total"] = time.perf_counter() - began
            stats["collision_checks"] = stats["stage_link_checks"] + self.link_checks - checks_before
            n, samples = self.scene.arm.n, self.resolution.fiber_samples
            stats["full_grid_link_checks"] = n * float(samples) ** n
            result.stats = stats
            return result

        def infeasible(certificate: Certificate) -> PlanResult:
            return finish(PlanResult(Status.INFEASIBLE, names, certificate=certificate,
                                     message=f"infeasible: {certificate.explanation} "
                                             f"[stage {certificate.stage}, {certificate.reason.value}]"))

        start = np.asarray(query.start, dtype=float)
        start_clearance = self.validity.link_clearances(start)[0]
        certificate = certificates.check_reach(self.scene, query)
        certificate = certificate or certificates.check_start(self.scene, start_clearance)
        certificate = certificate or self._check_start_limits(start)
        certificate = certificate or certificates.check_goal_region(self.scene, query)
        timings["trivial_checks"] = time.perf_counter() - began
        if certificate:
            return infeasible(certificate)

        if self.resolution in self._resolutions_built:
            # this planner built stages before: the ones already cached prove for free
            chain = self.stages.chain(self.resolution, start, stats)
            for m in range(1, (chain.built if chain else 0) + 1):
                certificate = certificates.check_stage(self.scene, query, chain.get(m, stats), asdict(self.resolution))
                if certificate:
                    return infeasible(certificate)
        checker = self._search_checker(float(start_clearance.min()))
        search = AnswerSearch(checker, query.goal, query.goal_tolerance, start, heuristics=self._heuristics)
        tried: list[dict] = []

        def answer(path) -> PlanResult | None:
            """The verified trajectory of a found path, or None (noted) when it fails verification."""
            search_seconds = time.perf_counter() - began
            shortcut_began = time.perf_counter()
            path = search.polish(path, search_seconds, deadline)
            timings["shortcut"] = time.perf_counter() - shortcut_began
            stats["search"] = search.summary()
            result = self._trajectory(path, query, timing, max_joint_step, timings)
            if result is None:
                tried.append({**asdict(self.resolution), "outcome": "path failed final verification"})
            return result

        def sliced(path_or_none):
            return None if path_or_none is None else answer(path_or_none)

        result = sliced(search.direct())
        if result:
            return finish(result)
        # a few ms of bidirectional search before any stage: many queries need no more
        result = sliced(search.grow(time.monotonic() + min(PRE_STAGE_SLICE_SECONDS, FIRST_SLICE_SHARE * time_budget)))
        if result:
            return finish(result)

        resolution = self.resolution
        first_slice = True
        for attempt in range(self.max_refinements + 1):
            stage_began = time.perf_counter()
            chain = self.stages.chain(resolution, start, stats)
            self._resolutions_built.add(resolution)
            timings["stages"] = timings.get("stages", 0.0) + time.perf_counter() - stage_began
            if chain is None:
                # the exact check said the start is free, yet its whole cell counts as blocked:
                # only possible through rounding, so claim nothing
                tried.append({**asdict(resolution), "outcome": "start cell blocked"})
                break
            out_of_time = False
            for m in range(1, self.scene.arm.n + 1):
                lifting = chain.built < m
                # a lift is the unit of stage work that can be skipped when the budget is gone
                if lifting and time.monotonic() > deadline:
                    out_of_time = True
                    break
                stage_began = time.perf_counter()
                stage = chain.get(m, stats)
                lift_seconds = time.perf_counter() - stage_began
                certificate = certificates.check_stage(self.scene, query, stage, asdict(resolution))
                timings["stages"] += time.perf_counter() - stage_began
                if certificate:
                    return infeasible(certificate)
                if m == 2 and first_slice:
                    # R_1R and R_2R came with the base stage: their proofs are cheap, so they go
                    # before the first search slice
                    first_slice = False
                    slice_seconds = min(FIRST_SLICE_SECONDS, FIRST_SLICE_SHARE * time_budget)
                elif lifting and m > 2:
                    share = SLICE_PER_LIFT if attempt == 0 else REFINED_SLICE_PER_LIFT
                    slice_seconds = max(MIN_SLICE_SECONDS, share * lift_seconds)
                else:
                    continue
                result = sliced(search.grow(min(deadline, time.monotonic() + slice_seconds)))
                if result:
                    return finish(result)
            stats["stage_cells"] = [stage.cell_count for stage in chain.stages]
            if out_of_time:
                tried.append({**asdict(resolution), "outcome": f"time ran out after building R_1R.."
                                                               f"R_{chain.built}R of R_{self.scene.arm.n}R"})
                break

            # The complete chain guides the search: goal seeds from its sets, then the A* inside
            # the start's R_(n-1)R. A finer chain can only help a proof where the goal is reached
            # through the sets' margins alone: when a stage sample comes near the goal, the
            # search keeps all the time; otherwise finer stages follow when they (about
            # REFINEMENT_COST times this chain) fit in half the remaining time.
            tips = chain.get(self.scene.arm.n, stats)
            pivots = chain.get(self.scene.arm.n - 1, stats)
            result = sliced(search.guide(tips, pivots))
            if result:
                return finish(result)
            remaining = deadline - time.monotonic()
            refine = (attempt < self.max_refinements and not self._goal_sampled(search, tips, query)
                      and REFINEMENT_COST * chain.build_seconds < remaining / 2)
            a_star_seconds = min(SEARCH_SECONDS, SEARCH_SHARE * max(0.0, remaining))
            result = sliced(search.reduced(resolution, a_star_seconds, deadline, pivots))
            if result:
                return finish(result)
            search_deadline = time.monotonic() + remaining / 3 if refine else deadline
            result = sliced(search.grow(min(deadline, search_deadline)))
            if result:
                return finish(result)
            tried.append({**asdict(resolution), "outcome": "no verified path in the time given"})
            if not refine or time.monotonic() >= deadline:
                break
            resolution = resolution.refined()

        if time.monotonic() < deadline and not tried[-1]["outcome"].startswith("time ran out"):
            # nothing left to refine: the search keeps the rest of the budget
            result = sliced(search.grow(deadline))
            if result:
                return finish(result)
        summary = search.summary()
        stats["search"] = summary
        timed_out = time.monotonic() >= deadline - 1e-3
        reason = Reason.TIMEOUT if timed_out else Reason.SEARCH_EXHAUSTED
        stages = "; ".join(f"grid {t['base_grid']}, cell {t['lattice_cell']:g} m, fiber {t['fiber_samples']}, "
                           f"step {t['search_step']:g} m: {t['outcome']}" for t in tried)
        undecided = (f"search: {summary['start_tree_nodes']} start-side and {summary['goal_tree_nodes']} goal-side "
                     f"nodes, {summary['goal_configurations']} goal configurations "
                     f"(elbow up {summary['goal_branches']['elbow_up']}, down {summary['goal_branches']['elbow_down']}), "
                     f"the start side's tip came within {summary['closest_tip_distance']:.3f} m of the goal")
        return finish(PlanResult(Status.UNKNOWN, names, unknown_reason=reason, tried=tried,
                                 message=f"unknown: no verified trajectory and no proof ({stages}; {undecided})"))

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
        from . import path_repair   # here: the repair is this method's alone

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
