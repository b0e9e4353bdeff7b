"""The chain of stage workspaces at the planner's resolution worked for a query (``ChainAttempt``):
its proofs with a search slice after each lift (half as long as the lift), so whichever answer is
cheaper arrives first; once the chain is complete its sets guide the search (goal seeds, then the
reduced-space A* inside the start's R_(n-1)R). A step of the query run (query_run.QueryRun),
whose deadline, search and notes it uses; where the chain leaves the answer undecided the
refinement passes follow (refinement_passes). Every slice and every "does it fit" is in nominal
seconds of the run's work clock."""
from __future__ import annotations

import math
from dataclasses import asdict

from fibration_ros.core.result import PlanResult
from fibration_ros.core.termination import Terminated
from fibration_ros.planner import outcomes, proof_rules
from fibration_ros.stages.chain import StageChain, base_stage_seconds

# (all times here are nominal seconds of the work clock, about wall seconds on the reference
# machine) the reduced-space A* gets this share of the remaining time (at most SEARCH_SECONDS)
# once a chain is complete (docs/performance.md: the search slices)
SEARCH_SHARE = 0.3
SEARCH_SECONDS = 0.03
# the bidirectional slice right after the base stage (at most this share of the budget, as the
# one before it: query_run)
FIRST_SLICE_SECONDS = 0.015
FIRST_SLICE_SHARE = 0.1
# after each lift the search gets this share of the lift's time, so a proof costs at most
# 1.5x its stages and an answer the search finds costs at most 3x its search
SLICE_PER_LIFT = 0.5
MIN_SLICE_SECONDS = 0.003


class ChainAttempt:
    """The chain of one query run (``run``: the answer or None, and the chain, None when the
    start's base cell counts as blocked); it never starts a lift it expects to end past the
    deadline, and notes in the run's ``tried`` what the chain left undecided."""

    def __init__(self, query_run):
        self.query_run = query_run
        self.entry = {**asdict(query_run.context.resolution), "level": 0}

    def run(self) -> tuple[PlanResult | None, StageChain | None]:
        run = self.query_run
        context, resolution = run.context, run.context.resolution
        # the base stage's time goes to ``time_s["base_stage"]`` when it is built (StageCache)
        try:
            chain = context.stages.chain(resolution, run.start, run.stats, stop=run.deadline.terminated)
        except Terminated:   # a base stage cut short is not kept: claim nothing
            run.tried.append({**self.entry, "outcome": "time ran out building the base stage"})
            return None, None
        context.resolutions_built.add(resolution)
        run.deadline.charge(base_stage_seconds(resolution.base_grid))
        if chain is None:
            # the exact check said the start is free, yet its whole cell counts as blocked:
            # only possible through rounding, so claim nothing
            run.tried.append({**self.entry, "outcome": "start cell blocked"})
            return None, None
        for m in range(1, run.scene.arm.n + 1):
            result, go_on = self._stage(chain, m)
            if result is not None or not go_on:
                return result, chain if go_on else None
        run.stats["stage_cells"] = [stage.cell_count for stage in chain.stages]
        result = self.guided_searches(chain)
        if result is None:
            run.tried.append({**self.entry, **outcomes.closest(run.scene.arm, run.query, chain.stages),
                              "outcome": "no verified path in the time given"})
        return result, chain

    def _stage(self, chain: StageChain, m: int) -> tuple[PlanResult | None, bool]:
        """Stage m's lift (when it fits), its proof and the slice after it: (answer, go on)."""
        run = self.query_run
        lift_seconds = chain.stage_seconds(m) if m >= 3 else 0.0
        # a lift is the unit of stage work that can be skipped when the budget is gone; one the
        # deadline stops midway is not kept
        fits = m < 3 or run.deadline.fits(lift_seconds, self._wall_estimate(chain, m))
        stage = self._built(chain, m) if fits else None
        if stage is None:
            run.stats["stage_cells"] = [stage.cell_count for stage in chain.stages]
            built = f"R_1R..R_{m - 1}R of R_{run.scene.arm.n}R"
            outcome = (f"time ran out after building {built}" if not run.deadline.fits(0.0) else
                       f"stopped after building {built}: the next lift (about {lift_seconds:.2f} s) "
                       f"would overrun the budget")
            run.tried.append({**self.entry, **outcomes.closest(run.scene.arm, run.query, chain.stages[:m - 1]),
                              "outcome": outcome})
            return None, False
        run.deadline.charge(lift_seconds)
        with run.step("stage_proofs"):
            certificate = proof_rules.stage(run.scene, run.query, stage, run.context.resolution, run.target)
        return run.infeasible(certificate) or self._slice_after(m, lift_seconds), True

    def _built(self, chain: StageChain, m: int):
        """Stage m of ``chain``, or None when the deadline stopped its lift."""
        try:
            return chain.get(m, self.query_run.stats, self.query_run.deadline.terminated)
        except Terminated:
            return None

    @staticmethod
    def _wall_estimate(chain: StageChain, m: int) -> float:
        """What lifting stage m is expected to take on the wall, from what the stages before it
        took (0 where already built): the lift before it times the square root of how many more
        cells it lifts (the full ratio overshot 3x on a 24 m 4R arm), the first lift about the
        base stage. Only the wall-side check reads it, so it decides alone only where the wall
        budget is short, the one case where the schedule may differ between runs."""
        if chain.built >= m:
            return 0.0
        if m == 3:
            return chain.measured_seconds(2)
        stages = chain.stages
        return chain.measured_seconds(m - 1) * math.sqrt(stages[m - 2].cell_count / max(1, stages[m - 3].cell_count))

    def _slice_after(self, m: int, lift_seconds: float) -> PlanResult | None:
        """The search slice that follows stage m's proof attempt (its lift's nominal cost
        ``lift_seconds``, cached or not)."""
        run = self.query_run
        if m == 2 and run.first_slice:
            # R_1R and R_2R came with the base stage: their proofs are cheap, so they go
            # before the first search slice
            run.first_slice = False
            return run.grow(min(FIRST_SLICE_SECONDS, FIRST_SLICE_SHARE * run.deadline.budget))
        if m > 2:
            return run.grow(max(MIN_SLICE_SECONDS, SLICE_PER_LIFT * lift_seconds))
        return None

    def guided_searches(self, chain: StageChain) -> PlanResult | None:
        """The complete chain guides the search: goal seeds from its sets, then the A* inside
        the start's R_(n-1)R (at most SEARCH_SECONDS, SEARCH_SHARE of the remaining time)."""
        run = self.query_run
        n, search = run.scene.arm.n, run.search
        tips, pivots = chain.get(n, run.stats), chain.get(n - 1, run.stats)
        with run.step("search"):
            path = search.guide(tips, pivots)
        result = run.answer(path)
        if result:
            return result
        seconds = min(SEARCH_SECONDS, SEARCH_SHARE * max(0.0, run.deadline.remaining()))
        with run.step("search"):
            path = search.reduced(run.context.resolution, seconds, run.deadline.at, pivots)
        return run.answer(path)
