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

import threading
import time
from functools import partial

from fibration_ros.core import verify
from fibration_ros.core.resolution import Resolution
from fibration_ros.core.result import PlanResult
from fibration_ros.core.termination import TerminationCondition, never
from fibration_ros.core.scene import Circle, PolygonObstacle, Query, Scene, SceneError
from fibration_ros.core.time_parameterization import joint_limits
from fibration_ros.core.verify import VERIFY_EXACT_WITHIN, ArmChecker, far_obstacle_bound
from fibration_ros.planner.context import RunContext
from fibration_ros.planner.deadline import Budget, Deadline
from fibration_ros.planner.query_run import QueryRun
from fibration_ros.planner.repair_attempt import repair_attempt
from fibration_ros.planner.search_checkers import SearchCheckers
from fibration_ros.planner.trajectory_step import verified_answer
from fibration_ros.search import path_repair
from fibration_ros.stages import certificates
from fibration_ros.stages.chain import StageCache
from fibration_ros.stages.workspace import StageWorkspace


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
        self.safety_margin = safety_margin   # see SearchCheckers
        # the reference checker (shapely decides inside): its clearances decide the start-collision
        # certificate, and the search checker's even-odd ray count can misplace a point 1e-12 m
        # from a long edge. Far from a polygon a lower bound: clearance 0 is exact all the same
        self.validity = ArmChecker(scene, exact_within=VERIFY_EXACT_WITHIN)
        self._checkers = SearchCheckers(scene, safety_margin)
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
            self._checkers = SearchCheckers(scene, self.safety_margin)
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
        return self.validity.link_checks + self._checkers.link_checks

    def _search_checker(self, start_clearance: float) -> ArmChecker:
        return self._checkers.for_start(start_clearance)

    # ---- planning ---------------------------------------------------------------------------
    def plan(self, query: Query, time_budget: float | Budget = 2.0, max_joint_velocity=1.0,
             max_joint_step: float = 0.05, max_joint_acceleration=None, seed: int = 0,
             terminate: TerminationCondition = never, max_joint_jerk=None) -> PlanResult:
        """``max_joint_velocity`` / ``max_joint_acceleration`` / ``max_joint_jerk`` (None: no jerk
        limit): a scalar or one value per joint. ``seed`` seeds the search's random draws.
        The run's steps are scheduled on a work clock (core/work_clock), so the same scene,
        query, seed, resolution and ``time_budget`` give the same answer and trajectory on
        every call, on any machine, with its stages cached or not, unless the wall clock or
        ``terminate`` cuts the run short: the search, the stages' chunks and the final
        verification also stop when the wall budget has passed (a loaded or slow machine, or
        steps that cost more than their count), and such a run answers ``unknown`` or with what
        it found before the cut (verified), which can differ; ``stats["cut_by_wall"]`` says so.
        ``time_budget``: seconds from now, or a ``Budget`` (a caller that waited passes its own:
        the schedule stays its seconds', so the answer does too unless the wall ends the run
        first). ``terminate``: the run's termination condition besides the budget (a newer
        request, a shutdown; core/termination), asked between its steps."""
        query.check_against(self.scene.arm)
        seconds = time_budget.seconds if isinstance(time_budget, Budget) else time_budget
        if not (max_joint_step > 0 and seconds > 0):
            raise SceneError("time_budget and max_joint_step must be positive")
        limits = joint_limits(self.scene.arm.n, max_joint_velocity, max_joint_acceleration, max_joint_jerk)
        prepare_seconds = prepare_search()   # before the clock: a cost of the process, not of this plan
        budget = time_budget if isinstance(time_budget, Budget) else Budget.starting_now(time_budget)
        with self._lock:
            result = QueryRun(self._run_context(), query, Deadline(budget, terminate), limits, max_joint_step,
                              seed).run()
        if prepare_seconds:
            result.stats.setdefault("time_s", {})["prepare"] = prepare_seconds
        return result

    def _run_context(self) -> RunContext:
        """What a query run may use of this planner (under the planner's lock)."""
        return RunContext(self.scene, self.resolution, self.max_refinements, self.validity, self._heuristics,
                          self._resolutions_built, stage_cache=lambda: self.stages,
                          near_link1=lambda: self.obstacles_near_link1, search_checker=self._search_checker,
                          trajectory=partial(verified_answer, self.scene, self.validity, margin=self.safety_margin),
                          link_checks=lambda: self.link_checks)

    # ---- replanning after an obstacle change ------------------------------------------------
    def replan(self, query: Query, previous_positions, time_budget: float | Budget = 2.0, max_joint_velocity=1.0,
               max_joint_step: float = 0.05, max_joint_acceleration=None, previous_obstacles=None,
               repair_seconds: float | None = None, seed: int = 0,
               terminate: TerminationCondition = never, max_joint_jerk=None) -> PlanResult:
        """``plan`` for an arm on ``previous_positions`` (a path from the query's start to its
        goal, planned among ``previous_obstacles``, None: unknown): first its repair
        (``repair``); when that yields no verified trajectory, ``plan`` with the rest of the
        budget (a colliding start, or arguments plan() refuses, go to it at once).
        ``time_budget`` and ``terminate`` as in ``plan``."""
        result, done, budget = self.repair(query, previous_positions, time_budget, max_joint_velocity,
                                           max_joint_step, max_joint_acceleration, previous_obstacles,
                                           repair_seconds, seed, terminate, max_joint_jerk)
        if result is not None:
            return result
        result = self.plan(query, budget, max_joint_velocity, max_joint_step, max_joint_acceleration, seed,
                           terminate=terminate, max_joint_jerk=max_joint_jerk)
        result.stats["repair"] = done
        return result

    def repair(self, query: Query, previous_positions, time_budget: float | Budget = 2.0, max_joint_velocity=1.0,
               max_joint_step: float = 0.05, max_joint_acceleration=None, previous_obstacles=None,
               repair_seconds: float | None = None, seed: int = 0, terminate: TerminationCondition = never,
               max_joint_jerk=None, blocking=None) -> tuple[PlanResult | None, dict, Budget]:
        """The repair of ``previous_positions`` (``path_repair``: the part the obstacles added
        since block is bridged, the rest kept, for at most ``repair_seconds`` (None:
        path_repair.REPAIR_SECONDS) or half the budget), verified as every answer is: (the
        answer or None, what was done, the budget left for a plan). ``blocking``: the obstacles
        the path is split at (default: those not among ``previous_obstacles``); the split only
        steers the repair, whose answer is verified in full."""
        prepare_search()   # before the clock, as in plan()
        budget = time_budget if isinstance(time_budget, Budget) else Budget.starting_now(time_budget)
        repair_seconds = path_repair.REPAIR_SECONDS if repair_seconds is None else repair_seconds
        # the repair keeps a path ending at the tip goal; a pose or joint goal plans afresh
        if not (max_joint_step > 0 and budget.seconds > 0 and query.kind == "point"):
            return None, {"outcome": "not tried"}, budget
        repair_seconds = min(repair_seconds, budget.seconds / 2)
        query.check_against(self.scene.arm)
        limits = joint_limits(self.scene.arm.n, max_joint_velocity, max_joint_acceleration, max_joint_jerk)
        with self._lock:
            result, done = repair_attempt(self._run_context(), query, previous_positions, previous_obstacles,
                                          limits, max_joint_step, repair_seconds,
                                          min(repair_seconds, max(0.0, budget.wall_left())), seed, terminate,
                                          blocking)
        # what the repair was allowed, not what it took: the plan's budget, and so its answer,
        # is the same on every run
        return result, done, budget.less(repair_seconds)
