"""The planner: scene -> base stage -> fiber lifts -> search -> lift -> verify -> result.

``FibrationPlanner`` holds one scene and caches what each stage depends on: the base occupancy
on the scene and grid, the stage workspaces on the start's base component, so moving the start
within its component or changing the goal reuses them. A query does its work in the order of
what an answer costs (``query_run.QueryRun``): the cheap proofs and the cheap searches first,
then the lifts interleaved with search slices, then finer chains restricted to the coarser ones
while the budget allows; when neither a verified trajectory nor a proof comes, it answers
``unknown`` with what each level left undecided. The run sees the planner only through a
``RunContext`` and its time only through a ``Deadline``.
"""
from __future__ import annotations

import math
import threading
import time
import numpy as np

from fibration_ros.core import verify
from fibration_ros.core.densify import densify
from fibration_ros.core.resolution import Resolution
from fibration_ros.core.result import PlanResult, Status, Trajectory
from fibration_ros.core.scene import Circle, PolygonObstacle, Query, Scene, SceneError
from fibration_ros.core.termination import Terminated, TerminationCondition, never
from fibration_ros.core.verify import VERIFY_EXACT_WITHIN, ArmChecker, far_obstacle_bound, verify_trajectory
from fibration_ros.planner.context import RunContext
from fibration_ros.planner.deadline import Deadline
from fibration_ros.planner.query_run import QueryRun
from fibration_ros.search import path_repair
from fibration_ros.stages import certificates
from fibration_ros.stages.chain import StageCache
from fibration_ros.stages.workspace import StageWorkspace

# the search certifies motions with clearance lower bounds beyond this distance (m)
SEARCH_EXACT_WITHIN = 0.3


def prepare_search() -> float:
    """Load or compile the search's kernels if this process has not yet (``search_checker.prepare``):
    the seconds that took now, 0 once prepared. Plans call it before their clock starts."""
    began = time.perf_counter()
    # imported here: the node's own process imports the planner package, never numba
    from fibration_ros.search import search_checker
    if search_checker.is_prepared():
        return 0.0
    search_checker.prepare()
    return time.perf_counter() - began   # numba's import included


def search_preparation() -> str:
    """How this process prepared the search's checks (``prepare_search`` first)."""
    from fibration_ros.search import search_checker
    return search_checker.prepare().describe()


def forget_shared_caches() -> None:
    """Empty the caches shared by every planner of an obstacle set (the checkers' compiled
    geometry, the goal-region overlay), so a benchmark's cold start pays for them."""
    verify._compiled.cache_clear()
    certificates._goal_region_sets.cache_clear()
    certificates.grown_union.cache_clear()


class FibrationPlanner:
    """A planner for one scene (arm and obstacles) at one resolution. ``plan`` answers a query
    with ``feasible`` (a trajectory that passed the reference verification and the joint
    limits), ``infeasible`` (a certificate: the proof that no path exists for the continuous
    problem) or ``unknown`` (what was tried); it never answers infeasible without a proof nor
    feasible without a verified trajectory. The stages it builds are kept for later queries
    (moving the start within its base component or changing the goal reuses them) and updated
    incrementally by ``update_obstacles``. One query at a time: calls from several threads wait
    for each other."""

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
            raise SceneError("update_obstacles takes Circle and PolygonObstacle obstacles "
                             "(see scenario_file.parse_obstacles)")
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
    def stage_workspaces(self, start, resolution: Resolution | None = None,
                         upto: int | None = None) -> list[StageWorkspace]:
        """R_1R .. R_nR (R_uptoR) for the start's base component (for plots and diagnostics);
        built once, so building them stage by stage costs what building them at once does."""
        work = {"time_s": {}, "stage_link_checks": 0}
        with self._lock:
            chain = self.stages.chain(resolution or self.resolution, start, work)
            self._resolutions_built.add(resolution or self.resolution)
            if chain is None:
                return []
            return [chain.get(m, work) for m in range(1, (upto or self.scene.arm.n) + 1)]

    @property
    def link_checks(self) -> int:
        return self.validity.link_checks + sum(c.link_checks for c in self._search_checkers.values())

    def _search_checker(self, start_clearance: float) -> ArmChecker:
        """A start closer than the margin still gets a plan: the margin shrinks to fit it (in
        0.1 mm steps, so the cache of checkers stays small however many queries come)."""
        # imported here: numba's import (0.12 s) then falls on the processes that search, not
        # on the node, which imports this module for its parameters
        from fibration_ros.search.search_checker import search_checker
        if not math.isfinite(start_clearance):   # no obstacle at all
            return self._search_checkers.setdefault(self.safety_margin, search_checker(self.scene, self.safety_margin))
        margin = min(self.safety_margin, math.floor(0.5 * start_clearance / 1e-4) * 1e-4)
        if margin not in self._search_checkers:
            self._search_checkers[margin] = search_checker(self.scene, margin, exact_within=SEARCH_EXACT_WITHIN)
        return self._search_checkers[margin]

    # ---- planning ---------------------------------------------------------------------------
    def plan(self, query: Query, time_budget: float = 2.0, max_joint_velocity=1.0,
             max_joint_step: float = 0.05, max_joint_acceleration=None, seed: int = 0,
             wall_budget: float | None = None) -> PlanResult:
        """``max_joint_velocity`` / ``max_joint_acceleration``: a scalar or one value per joint.
        ``seed`` seeds the search's random draws (goal configurations, tree samples, shortcuts).
        The run's steps are scheduled on a work clock (core/work_clock), so the same scene,
        query, seed, resolution and ``time_budget`` give the same answer and trajectory on
        every call, on any machine, with its stages cached or not, unless the wall clock cuts
        the run short: the search, the stages' chunks and the final verification also stop
        when the wall budget has passed (a loaded or slow machine, or steps that cost more than
        their count), and such a run answers ``unknown`` or with what it found before the cut
        (verified), which can differ; ``stats["cut_by_wall"]`` says so. ``wall_budget``: the
        wall seconds the run may take when fewer than ``time_budget`` (a caller that waited
        passes what is left): the schedule stays ``time_budget``'s, so the answer does too
        unless the wall ends the run first."""
        query.check_against(self.scene.arm)
        limits = (max_joint_velocity,) + (() if max_joint_acceleration is None else (max_joint_acceleration,))
        if not (all(np.all(np.asarray(v, dtype=float) > 0) for v in limits) and max_joint_step > 0
                and time_budget > 0):
            raise SceneError("time_budget, max_joint_velocity, max_joint_acceleration and max_joint_step "
                             "must be positive")
        timing = (max_joint_velocity, max_joint_acceleration)
        prepare_seconds = prepare_search()   # before the clock: a cost of the process, not of this plan
        wall = time_budget if wall_budget is None else min(time_budget, wall_budget)
        with self._lock:
            result = self._plan(query, time_budget, timing, max_joint_step, seed, wall)
        if prepare_seconds:
            result.stats.setdefault("time_s", {})["prepare"] = prepare_seconds
        return result

    def _plan(self, query: Query, time_budget, timing, max_joint_step, seed: int = 0,
              wall_budget: float | None = None) -> PlanResult:
        return QueryRun(self._run_context(), query, Deadline(time_budget, wall_budget), timing, max_joint_step,
                        seed).run()

    def _run_context(self) -> RunContext:
        """What a query run may use of this planner (under the planner's lock)."""
        return RunContext(self.scene, self.resolution, self.max_refinements, self.validity, self._heuristics,
                          self._resolutions_built, stage_cache=lambda: self.stages,
                          near_link1=lambda: self.obstacles_near_link1, search_checker=self._search_checker,
                          trajectory=self._trajectory, link_checks=lambda: self.link_checks)

    def _trajectory(self, path, query: Query, timing, max_joint_step, timings,
                    stop: TerminationCondition = never) -> PlanResult | None:
        """The verified, timed trajectory along ``path``, or None when it fails the reference
        verification or the goal's test; Terminated when ``stop`` cuts the verification short."""
        lift_began = time.perf_counter()
        positions = densify(path, max_joint_step)
        timings["lift"] = time.perf_counter() - lift_began
        verify_began = time.perf_counter()
        try:
            check = verify_trajectory(self.scene, positions, stop)
        finally:
            timings["verify"] = time.perf_counter() - verify_began
        self.validity.link_checks += check.link_checks
        if not check.ok or not bool(query.reached(self.scene.arm, positions[-1])):
            return None   # the goal's own test: the tip (point), tip and angle (pose), every joint
        if self.scene.arm.outside_limits(positions.min(axis=0)) or self.scene.arm.outside_limits(positions.max(axis=0)):
            return None   # every point inside the box: so is every straight motion between them
        trajectory = Trajectory.timed(self.scene.arm.joint_names, positions, *timing)
        return PlanResult(Status.FEASIBLE, self.scene.arm.joint_names, trajectory=trajectory,
                          message=f"feasible: verified trajectory of {len(trajectory.positions)} points, "
                                  f"{trajectory.time_from_start[-1]:.2f} s, min clearance {check.min_clearance:.3f} m")

    def _verified_by(self, query: Query, timing, max_joint_step, wall_at: float):
        """``(path, timings) -> PlanResult | None``: ``_trajectory`` whose verification stops at
        ``wall_at`` (time.monotonic), a verification cut short answering None."""
        def verified(path, timings):
            try:
                return self._trajectory(path, query, timing, max_joint_step, timings,
                                        lambda: time.monotonic() >= wall_at)
            except Terminated:
                return None
        return verified

    # ---- replanning after an obstacle change ------------------------------------------------
    def replan(self, query: Query, previous_positions, time_budget: float = 2.0, max_joint_velocity=1.0,
               max_joint_step: float = 0.05, max_joint_acceleration=None, previous_obstacles=None,
               repair_seconds: float | None = None, seed: int = 0, wall_budget: float | None = None) -> PlanResult:
        """``plan`` for an arm on ``previous_positions`` (a path from the query's start to its
        goal, planned among ``previous_obstacles``, None: unknown): first its repair
        (``path_repair``: the part the obstacles added since block is bridged, the rest kept,
        for at most ``repair_seconds`` (None: path_repair.REPAIR_SECONDS) or half the budget),
        verified as every answer is; when that yields no verified trajectory, ``plan`` with the
        rest of the budget (a colliding start, or arguments plan() refuses, go to it at once).
        ``wall_budget`` as in ``plan``."""
        prepare_search()   # before the clock, as in plan()
        began = time.monotonic()
        wall = time_budget if wall_budget is None else min(time_budget, wall_budget)
        repair_seconds = path_repair.REPAIR_SECONDS if repair_seconds is None else repair_seconds
        done = {"outcome": "not tried"}
        # the repair keeps a path ending at the tip goal; a pose or joint goal plans afresh
        if max_joint_step > 0 and time_budget > 0 and query.kind == "point":
            repair_seconds = min(repair_seconds, time_budget / 2)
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
                        self._verified_by(query, timing, max_joint_step, began + wall),
                        max_joint_step, repair_seconds, seed, wall_seconds=min(repair_seconds, wall))
                    if result is not None:
                        return result
            # what the repair was allowed, not what it took: the plan's budget, and so its
            # answer, is the same on every run
            time_budget -= repair_seconds
        result = self.plan(query, time_budget, max_joint_velocity, max_joint_step, max_joint_acceleration, seed,
                           wall_budget=max(1e-3, wall - (time.monotonic() - began)))
        result.stats["repair"] = done
        return result
