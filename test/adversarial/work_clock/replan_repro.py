"""replan after an obstacle is added across the planned path: fresh planners (each planned the
same path first, then updated) give the same replanned trajectory, and the call keeps its
budget on the wall.   python test/adversarial/work_clock/replan_repro.py"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[3]
from fibration_ros.core.kinematics import joint_positions  # noqa: E402
from fibration_ros.core.scenario_file import load_scenario  # noqa: E402
from fibration_ros.core.scene import Circle  # noqa: E402
from fibration_ros.planner import FibrationPlanner  # noqa: E402

differ = total = 0
for path in [ROOT / "../shared/scenarios/paper_5r.yaml", ROOT / "../shared/scenarios/slot_wide_5r.yaml",
             ROOT / "test/benchmarks/scenes/ompl_corridor_10.yaml", ROOT / "test/benchmarks/scenes/cluttered_04r_711.yaml"]:
    scenario = load_scenario(path)
    scene, query = scenario.scene, scenario.query
    for budget in (0.5, 3.0):
        outs = []
        for _ in range(3):
            planner = FibrationPlanner(scene)
            first = planner.plan(query, time_budget=3.0)
            previous = np.asarray(first.trajectory.positions)
            mid = previous[len(previous) // 2]
            tip = joint_positions(np.asarray(scene.arm.link_lengths), mid)[-2]
            planner.update_obstacles(scene.obstacles + (Circle(tuple(map(float, tip)), 0.05, "blocker"),))
            began = time.perf_counter()
            result = planner.replan(query, previous, time_budget=budget, previous_obstacles=scene.obstacles)
            wall = time.perf_counter() - began
            outs.append((result.status.value, None if result.trajectory is None else np.asarray(result.trajectory.positions),
                         wall, result.stats.get("repair", {}).get("outcome")))
        total += 1
        same = all(o[0] == outs[0][0] and ((o[1] is None and outs[0][1] is None) or
                   (o[1] is not None and outs[0][1] is not None and o[1].shape == outs[0][1].shape
                    and np.array_equal(o[1], outs[0][1]))) for o in outs)
        differ += not same
        print(path.stem, budget, [(o[0], None if o[1] is None else len(o[1]), round(o[2], 2), o[3]) for o in outs],
              "SAME" if same else "DIFFER", flush=True)
print(f"{total} replans x 3: {differ} differ")
