"""Random scenes refereed by the limit-aware grid oracle; each planner also answers a second
query (another start, another goal) after the first, so cached stages serve a start that may lie
in another component.

.venv/bin/python test/adversarial/run_random.py --count 40 --budget 1.0
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath
from adversarial import harness  # noqa: E402
from fibration_ros.planner import FibrationPlanner  # noqa: E402
from fibration_ros.core.scenario_file import Scenario  # noqa: E402
from fibration_ros.core.scene import Query  # noqa: E402

CELLS = {2: 600, 3: 96}


def classes():
    return {
        "random_2r_limits": lambda s: harness.random_scene(s, 2, limits="most"),
        "random_3r": lambda s: harness.random_scene(s, 3),
        "random_3r_base": lambda s: harness.random_scene(s, 3, near_base=True),
        "random_3r_limits": lambda s: harness.random_scene(s, 3, limits="most"),
        "random_2r_base": lambda s: harness.random_scene(s, 2, near_base=True, obstacles=(4, 12)),
    }


def second_query(scenario, seed):
    """Another start (free, inside the limits) and goal on the same scene, or None."""
    rng = np.random.default_rng(10_000 + seed)
    arm = scenario.scene.arm
    for _ in range(50):
        start = np.where(arm.limited, rng.uniform(np.where(arm.limited, arm.lower, -np.pi),
                                                  np.where(arm.limited, arm.upper, np.pi)),
                         rng.uniform(-np.pi, np.pi, arm.n))
        made = Scenario(scenario.name + "_B", scenario.scene,
                        Query(tuple(map(float, start)), tuple(map(float, rng.uniform(-1, 1, 2) * arm.total_length * 0.8)),
                              scenario.query.goal_tolerance))
        obs = harness._Obstacles(scenario.scene.obstacles, arm.link_radius)
        p = harness.joint_positions(arm.link_lengths, start)
        if obs.clearance_and_depth(p[:-1, 0], p[:-1, 1], p[1:, 0], p[1:, 1])[0].min() > 1e-3:
            return made
    return None


def referee(scenario, result, counts, out, tag):
    status = result.status.value
    counts[f"{tag}{status}"] += 1
    wrong = None
    if status == "feasible":
        wrong = harness.check_feasible(scenario, result)
    elif status == "infeasible" and result.certificate.reason.value not in ("start_outside_limits",):
        counts["oracle_refutations_tried"] += 1
        wrong = harness.stage0_refutation(scenario, result.certificate)
        verdict = harness.box_oracle(scenario, CELLS[scenario.scene.arm.n])
        counts[f"oracle_{verdict}"] += 1
        if verdict == "feasible" and not wrong:
            wrong = f"infeasible ({result.certificate.reason.value}, stage {result.certificate.stage}) " \
                    f"but the grid oracle finds a path of certainly free cells"
    if wrong:
        harness.record_wrong(out, scenario.name, wrong, counts, scenario)


def main(argv=None):
    args = harness.sweep_arguments(argv)

    def case(scenario, counts, out, seed):
        planner = FibrationPlanner(scenario.scene)
        referee(scenario, planner.plan(scenario.query, time_budget=args.budget), counts, out, "")
        other = second_query(scenario, seed)
        if other is not None:
            counts["cache_cases"] += 1
            referee(other, planner.plan(other.query, time_budget=args.budget), counts, out, "cached_")

    return harness.sweep(classes(), args, case)


if __name__ == "__main__":
    main()
