"""Witness motions against the stage sets: every configuration of a collision-free motion from
the start must lie in the start's stage sets (R_mR and the lifts' fiber components), the
invariant every stage certificate rests on. Also the same on a planner that first served
another start (the stage cache).

.venv/bin/python test/adversarial/run_stages.py --count 40
"""
from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath
from adversarial import harness  # noqa: E402
from fibration_ros.planner import FibrationPlanner, Resolution  # noqa: E402

COARSE = Resolution(base_grid=64, lattice_cell=0.08, fiber_samples=16, search_step=0.1, orientation_bins=16)


def classes():
    return {
        "stages_3r_tight": lambda s: harness.witness_scene(s, 3, radius=0.1, obstacles=30, gap=(1e-4, 1e-3), turn=2.5, pieces=3),
        "stages_5r_limits": lambda s: harness.witness_scene(s, 5, obstacles=30, limits="most", gap=(1e-4, 1e-3), turn=2.0, pieces=3),
        "stages_8r": lambda s: harness.witness_scene(s, 8, obstacles=30, gap=(1e-4, 1e-3), turn=1.5, pieces=3),
        "stages_3r_snapped": lambda s: harness.witness_scene(s, 3, radius=0.05, obstacles=30, gap=(1e-4, 1e-3), turn=2.0, pieces=3, snapped=True),
        "stages_6r_snapped_limits": lambda s: harness.witness_scene(s, 6, obstacles=30, gap=(1e-4, 1e-3), limits="most", turn=1.5, pieces=3, snapped=True),
        "stages_4r_thick": lambda s: harness.witness_scene(s, 4, radius=0.1, obstacles=30, gap=(1e-4, 1e-3), turn=2.5, pieces=4),
    }


def main(argv=None):
    args = harness.sweep_arguments(argv, budget=False)

    def case(made, counts, out, seed):
        scenario, motion = made
        for resolution, tag in ((COARSE, "coarse"), (Resolution(), "default")):
            planner = FibrationPlanner(scenario.scene, resolution)
            # the cache: first the motion's END as a start (another component, maybe), then the start
            planner.stage_workspaces(motion[-1])
            planner.stage_workspaces(motion[len(motion) // 2])
            stages = planner.stage_workspaces(scenario.query.start)
            wrong = harness.stage_violation(stages, scenario.scene.arm.link_lengths, motion)
            counts[f"{tag}_checked"] += 1
            if wrong:
                harness.record_wrong(out, f"{scenario.name}_{tag}", wrong, counts, scenario, motion)

    return harness.sweep(classes(), args, case, catch_crashes=False)


if __name__ == "__main__":
    main()
