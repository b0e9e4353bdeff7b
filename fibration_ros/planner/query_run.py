"""One query, worked in the order of what an answer costs.

The stage-0 proofs and link 1's arc, one straight motion onto a goal configuration, the base
stage's proofs, a short bidirectional search, then the lifts (the proof attempt, ``chain_attempt``)
each followed by a search slice, so whichever answer is cheaper arrives first; once a chain is
complete its sets guide the search, and refinement passes (``refinement_passes``) take turns
with the search while the budget allows. When neither a verified trajectory nor a proof comes,
the answer is ``unknown`` with what each pass left undecided.

Every step that takes time is timed under its own key of ``stats["time_s"]`` (``step``), so the
listed steps add up to the total.

The proofs are ``proof_rules`` (each a Certificate or None), the answers ``outcomes``; this
module only schedules them against the ``Deadline``, whose clock counts work (core/work_clock):
every slice and every decision below is in nominal seconds, so the same scene, query and seed
take the same steps and give the same answer on every run, cached stages or not, unless the
wall clock cuts the run short (the Deadline's termination condition stops the long steps, and
then the run may end otherwise: ``stats["cut_by_wall"]``).
"""
from __future__ import annotations

import time
from contextlib import contextmanager
from dataclasses import asdict

import numpy as np

from fibration_ros.core.result import Certificate, PlanResult
from fibration_ros.core.scene import Query
from fibration_ros.core.termination import Terminated
from fibration_ros.planner import outcomes, proof_rules
from fibration_ros.planner.context import RunContext
from fibration_ros.planner.deadline import Deadline
from fibration_ros.planner.chain_attempt import FIRST_SLICE_SHARE, ChainAttempt
from fibration_ros.planner.refinement_passes import RefinementPasses
from fibration_ros.search.answer_search import AnswerSearch

# (nominal seconds of the work clock, about wall seconds on the reference machine)
# the bidirectional slice before the base stage (at most FIRST_SLICE_SHARE of the budget)
PRE_STAGE_SLICE_SECONDS = 0.005
# (wall seconds) the final verification of a path found by the deadline may run this far past
# it: the answer is found, and its check costs little beside the grace every caller is given
# (the node answers within planning_timeout + 1 s)
VERIFY_GRACE_SECONDS = 0.5

class QueryRun:
    """One query against one planner's context, answered once (``run``): a verified feasible
    trajectory, an infeasibility certificate, or ``unknown`` with what was tried. It never runs
    a step it expects to end past the deadline, and every step returns the answer it found or
    None."""

    def __init__(self, context: RunContext, query: Query, deadline: Deadline, limits, max_joint_step,
                 seed: int = 0):
        # ``query``: the point goal every proof and guide of the point goals reads (a pose or a
        # joint goal's tip relaxation, whose goal set holds the goal's: its proofs hold for the
        # goal); ``target``: the goal itself, which adds its own proofs, draws its own goal
        # configurations and decides the answer's end (None for a point goal)
        self.context, self.scene, self.query = context, context.scene, query.tip_relaxation(context.scene.arm)
        self.goal_query = query
        self.target = None if query.kind == "point" else query
        self.deadline, self.limits, self.max_joint_step = deadline, limits, max_joint_step
        self.seed = seed   # the search's random draws
        self.timings: dict[str, float] = {}
        self.checks_before = context.link_checks()
        self.stats: dict = {"time_s": self.timings, "stage_link_checks": 0, "resolution": asdict(context.resolution)}
        self.start = np.asarray(query.start, dtype=float)
        self.tried: list[dict] = []
        self.search: AnswerSearch | None = None
        self.base_checked = False   # the base stage's proofs were tried (on cached stages)
        self.first_slice = True     # the first slice after R_2R is still to come
        self.search_spent = 0.0     # nominal seconds the bidirectional slices have had
        self.timings["setup"] = deadline.elapsed()   # the run's own preparation, from the budget's start

    def run(self) -> PlanResult:
        return (self.trivial_proofs() or self.cheap_searches() or self.stage_attempts()
                or self.unknown())

    @contextmanager
    def step(self, name: str):
        """Time what runs inside under ``stats["time_s"][name]`` (added up over the run)."""
        began = time.perf_counter()
        try:
            yield
        finally:
            self.timings[name] = self.timings.get(name, 0.0) + time.perf_counter() - began

    # ---- answers ---------------------------------------------------------------------------
    def finish(self, result: PlanResult) -> PlanResult:
        self.timings["total"] = self.deadline.elapsed()
        self.stats["work_clock_s"] = self.deadline.spent()   # the schedule's time (core/work_clock)
        # the wall clock stopped or skipped a step the count would have run: only then can the
        # same inputs and seed give another answer on another run
        self.stats["cut_by_wall"] = self.deadline.clock.cut_by_wall
        context = self.context
        self.stats["collision_checks"] = self.stats["stage_link_checks"] + context.link_checks() - self.checks_before
        n, samples = self.scene.arm.n, context.resolution.fiber_samples
        self.stats["full_grid_link_checks"] = n * float(samples) ** n
        result.stats = self.stats
        return result

    def infeasible(self, certificate: Certificate | None) -> PlanResult | None:
        if certificate is None:
            return None
        with self.step("answer"):
            certificate.evidence.setdefault("goal_kind", self.goal_query.kind)
            result = outcomes.infeasible(self.scene.arm, certificate, self.goal_query)
        return self.finish(result)

    def answer(self, path) -> PlanResult | None:
        """The verified trajectory of a found path (None, noted, when it fails verification)."""
        if path is None:
            return None
        # when the search had its first path (raw, as a sampling planner's first solution)
        self.stats.setdefault("first_path_s", self.deadline.elapsed())
        search_seconds = self.deadline.spent()
        with self.step("shortcut"):
            if not self.deadline.clock.out_of_time():   # past the wall limit the raw path is checked at once
                path = self.search.polish(path, search_seconds, self.deadline.at)
        with self.step("answer"):
            self.stats["search"] = self.search.summary()
        result = _verified_trajectory(self, path)
        return None if result is None else self.finish(result)

    def grow(self, seconds: float) -> PlanResult | None:
        """A bidirectional search slice of ``seconds`` (never past the deadline)."""
        began = self.deadline.spent()
        with self.step("search"):
            path = self.search.grow(self.deadline.within(seconds))
        self.search_spent += self.deadline.spent() - began
        return self.answer(path)

    # ---- the cheap proofs ------------------------------------------------------------------
    def trivial_proofs(self) -> PlanResult | None:
        """Stage 0 (reach, start, limits, goal region), link 1's arc, and the stages this
        planner has cached already."""
        context, scene, query = self.context, self.scene, self.query
        with self.step("trivial_checks"):
            float_clearance = context.validity.float_clearances(self.start)[0]
            start_clearance = context.validity.certain_clearances(float_clearance, self.start)
            certificate = proof_rules.stage_zero(context, query, self.start, float_clearance, self.target)
        if certificate:
            return self.infeasible(certificate)
        if not (start_clearance > 0).all():
            return self.finish(outcomes.start_in_near_contact(scene.arm, self.tried, float_clearance,
                                                              start_clearance))
        if context.resolution in context.resolutions_built:
            # this planner built stages before: the ones already cached prove for free
            chain = _cached_chain(self)
            self.base_checked = chain is not None
            for m in range(1, (chain.built if chain else 0) + 1):
                with self.step("stage_proofs"):
                    certificate = proof_rules.stage(scene, query, chain.get(m, self.stats), context.resolution,
                                                    self.target)
                if certificate:
                    return self.infeasible(certificate)
        with self.step("search"):
            checker = context.search_checker(float(start_clearance.min()))
            self.search = AnswerSearch(checker, query.goal, query.goal_tolerance, self.start, seed=self.seed,
                                       heuristics=context.heuristics, target=self.target, clock=self.deadline.clock)
        return None

    def base_proofs(self) -> PlanResult | None:
        """The base stage's proofs, once per run (not again where cached stages were tried)."""
        if self.base_checked:
            return None
        self.base_checked = True
        began, occupancy_before = time.perf_counter(), self.timings.get("base_occupancy", 0.0)
        try:
            certificate = proof_rules.base_component(self.context, self.query, self.start, self.stats, self.timings,
                                                     self.target, self.deadline.terminated)
        except Terminated:
            certificate = None   # the occupancy ran out of time: the stages will say so
        # the occupancy it built is timed apart: the rest is the proofs' own time
        occupancy = self.timings.get("base_occupancy", 0.0) - occupancy_before
        self.timings["base_proofs"] = self.timings.get("base_proofs", 0.0) + time.perf_counter() - began - occupancy
        return self.infeasible(certificate)

    # ---- the cheap searches ----------------------------------------------------------------
    def cheap_searches(self) -> PlanResult | None:
        """One straight motion onto a goal configuration, 2 ms of bidirectional search, the
        base stage's proofs, 3 ms more search, before any lattice stage: many queries need no
        more. The motion goes first: it answers the easy feasible queries at the cost of the
        goal draw; the first 2 ms of search answer most of the rest before the occupancy, for
        a small delay of the base stage's proofs (docs/performance.md: what the tuning
        constants rest on); a pinned link 1 was proved before either."""
        slice_seconds = min(PRE_STAGE_SLICE_SECONDS, FIRST_SLICE_SHARE * self.deadline.budget)
        with self.step("search"):
            direct = self.search.direct()
        return (self.answer(direct) or self.grow(0.4 * slice_seconds)
                or self.base_proofs() or self.grow(0.6 * slice_seconds) or self._tighten_margin())

    # ---- the stages ------------------------------------------------------------------------
    def stage_attempts(self) -> PlanResult | None:
        """The chain at the planner's resolution with search slices between its lifts
        (``ChainAttempt``), then refinement passes where it leaves the answer undecided
        (``RefinementPasses``), taking turns with the search."""
        result, chain = ChainAttempt(self).run()
        if result is not None or chain is None or self.deadline.passed():
            return result
        return self._tighten_margin() or RefinementPasses(self, chain).run()

    # ---- neither ---------------------------------------------------------------------------
    def _tighten_margin(self) -> PlanResult | None:
        """When every goal configuration drawn was free only closer to the obstacles than the
        search's safety margin (a pocket barely wider than the link), search again with a margin
        that fits them, from its straight motions on: the motions stay certified, with less room
        to spare. Its answer, if those motions give one."""
        sampler = self.search.sampler
        if len(sampler.found) or sampler.tight_clearance <= 0:
            return None
        with self.step("search"):
            clearance = min(sampler.tight_clearance, float(self.context.validity.link_clearances(self.start).min()))
            checker = self.context.search_checker(clearance)
            self.search = AnswerSearch(checker, self.query.goal, self.query.goal_tolerance, self.start, seed=self.seed,
                                       heuristics=self.context.heuristics, target=self.target,
                                       clock=self.deadline.clock)
        self.tried.append({"outcome": f"every goal configuration drawn was free by less than the safety margin: "
                                      f"searched again with a margin below {clearance:.4f} m"})
        with self.step("search"):
            path = self.search.direct()
        return self.answer(path)

    def unknown(self) -> PlanResult:
        """The rest of the budget to the search (unless the stages ran out of it), then
        ``unknown`` with what each resolution tried and how far the search came."""
        if not self.deadline.passed():
            # nothing left to refine (or no finer stage fits): the search keeps the rest of the budget
            result = self._tighten_margin()
            if result:
                return result
            with self.step("search"):
                path = self.search.grow(self.deadline.at)
            result = self.answer(path)
            if result:
                return result
        with self.step("answer"):
            summary = self.search.summary()
            self.stats["search"] = summary
            timed_out = self.deadline.passed() or self.deadline.remaining() <= 1e-3
            result = outcomes.unknown(self.scene.arm, self.tried, summary, timed_out)
        return self.finish(result)


def _verified_trajectory(run: QueryRun, path) -> PlanResult | None:
    """The run's context's verified answer through ``path``, its verification given
    VERIFY_GRACE_SECONDS past the deadline; None, noted in ``tried``, when it fails or is cut."""
    try:
        result = run.context.trajectory(path, run.goal_query, run.limits, run.max_joint_step, run.timings,
                                        run.deadline.termination_after(VERIFY_GRACE_SECONDS))
    except Terminated:
        # a verification cut short verified nothing: no answer from this path
        run.tried.append({**asdict(run.context.resolution), "outcome": "time ran out verifying a found path"})
        return None
    if result is None:
        run.tried.append({**asdict(run.context.resolution), "outcome": "path failed final verification"})
    return result


def _cached_chain(run: QueryRun):
    """The chain of the stages cached for the run's start (None when its base cell is blocked,
    or when building what is missing of its base stage ran out of time)."""
    try:
        return run.context.stages.chain(run.context.resolution, run.start, run.stats, stop=run.deadline.terminated)
    except Terminated:
        return None
