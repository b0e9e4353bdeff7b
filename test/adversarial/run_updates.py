"""Incremental obstacle updates: one planner walks through a random sequence of obstacle sets
(add, move far, nudge by ~1e-3 m, remove, re-add what was removed; awkward joint limits on half
the arms) and answers three queries after every update (the same, another goal, another start); a fresh planner on each set answers the
same queries. Every answer is refereed against the exact scene (feasible: check_feasible;
infeasible: the other planner's verified trajectory, then the witness planners and the grid
oracle). The two may differ only as unknown vs decided, never feasible vs infeasible. The stage
sets of the updated planner must equal the fresh planner's (incremental.py promises a rebuild's
sets bit for bit); a difference is recorded as "stage sets differ".

PYTHONPATH=$PWD /work/main/.venv/bin/python test/adversarial/run_updates.py --count 20 --budget 0.4 [--first 0] [--only 3r] [--steps 6]
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath
from adversarial import attack  # noqa: E402
from adversarial import harness  # noqa: E402
from adversarial import run_random  # noqa: E402
from fibration_ros.planner import FibrationPlanner, Resolution  # noqa: E402
from fibration_ros.core.scenario_file import Scenario  # noqa: E402
from fibration_ros.core.scene import Scene  # noqa: E402

ORACLE_CELLS = {2: 120, 3: 40}
# a small resolution keeps a sweep's many plans and stage comparisons quick
SMALL = Resolution(base_grid=96, lattice_cell=0.06, fiber_samples=32, search_step=0.1, orientation_bins=32)


def stage_difference(a: FibrationPlanner, b: FibrationPlanner, start) -> str | None:
    sa, sb = a.stage_workspaces(start), b.stage_workspaces(start)
    if len(sa) != len(sb):
        return f"stage sets differ: {len(sa)} vs {len(sb)} stages"
    for m, (x, y) in enumerate(zip(sa, sb), start=1):
        for name in ("elbow_up", "elbow_down"):
            if not np.array_equal(getattr(x, name), getattr(y, name)):
                count = int((getattr(x, name) != getattr(y, name)).sum())
                return f"stage sets differ: R_{m}R {name} in {count} cells (updated vs fresh)"
        if x.certifiable != y.certifiable:
            return f"stage sets differ: R_{m}R certifiable {x.certifiable} vs {y.certifiable}"
    return None


def run_sequence(made, counts, out, budget, resolution=SMALL, compare_stages=True, record=True):
    scenario, sets = made
    arm, query = scenario.scene.arm, scenario.query
    updated = FibrationPlanner(scenario.scene, resolution)
    updated.plan(query, time_budget=budget)            # fill the caches on the first set
    wrongs = []
    for step, obstacles in enumerate(sets):
        scene = Scene(arm, obstacles)
        updated.update_obstacles(obstacles)
        fresh = FibrationPlanner(scene, resolution)
        counts["updates"] += 1
        here = Scenario(f"{scenario.name}_s{step}", scene, query)
        # the same query, another goal, and another start (maybe in another base component:
        # the stage cache keys on the start's component, kept across the update)
        cases = [here, attack.another_query(here, 1000 + step), run_random.second_query(here, 2000 + step)]
        cases = [case for case in cases if case is not None]
        for case in cases:
            answers = {"updated": updated.plan(case.query, time_budget=budget),
                       "fresh": fresh.plan(case.query, time_budget=budget)}
            statuses = {k: r.status.value for k, r in answers.items()}
            counts[f"pair_{statuses['updated']}_{statuses['fresh']}"] += 1
            verified = {k: r for k, r in answers.items()
                        if r.status.value == "feasible" and attack.check_feasible(case, r) is None}
            refuted = {}   # one refutation per case serves both planners' proofs
            for who, result in answers.items():
                other = "fresh" if who == "updated" else "updated"
                witness = verified[other].trajectory.positions if other in verified else None
                if result.status.value == "infeasible" and witness is None and "done" in refuted:
                    counts["infeasible"] += 1
                    wrong = refuted["done"]
                else:
                    wrong = attack.referee(case, result, counts, witness=witness, oracle_cells=ORACLE_CELLS,
                                           witness_budget=budget)
                    if result.status.value == "infeasible" and witness is None:
                        refuted["done"] = wrong
                if wrong:
                    wrongs.append((f"{case.name}_{who}", f"{who} planner: {wrong}", case))
        if compare_stages:
            counts["stage_comparisons"] += 1
            difference = stage_difference(updated, fresh, query.start)
            if difference:
                wrongs.append((f"{scenario.name}_s{step}_stages", difference, Scenario(scenario.name, scene, query)))
    for name, wrong, case in wrongs:
        if record:
            harness.record_wrong(out, name, wrong, counts, case)
        else:
            counts["WRONG"] += 1
    return wrongs


def classes(steps):
    return {f"updates_{n}r": (lambda n: lambda s: attack.update_sequence(s, n, steps))(n) for n in (2, 3, 4, 5)}


def main(argv=None):
    import argparse
    extra = argparse.ArgumentParser(add_help=False)
    extra.add_argument("--steps", type=int, default=6)
    known, rest = extra.parse_known_args(argv)
    args = harness.sweep_arguments(rest)
    return harness.sweep(classes(known.steps), args,
                         lambda made, counts, out, seed: run_sequence(made, counts, out, args.budget))


if __name__ == "__main__":
    main()
