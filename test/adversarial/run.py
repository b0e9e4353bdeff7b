"""Sweep the adversarial classes; print per-class counts and every wrong answer (saved as YAML).

.venv/bin/python test/adversarial/run.py --count 40 --budget 1.0
"""
from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath
from adversarial import harness  # noqa: E402
from fibration_ros.planner import FibrationPlanner, Resolution  # noqa: E402

COARSE = Resolution(base_grid=96, lattice_cell=0.08, fiber_samples=32, search_step=0.1, orientation_bins=32)


def classes():
    """name -> generator(seed) returning (scenario, witness or None)."""
    return {
        "witness_3r_thick": lambda s: harness.witness_scene(s, 3),
        "witness_3r_tight_gap": lambda s: harness.witness_scene(s, 3, radius=0.1, gap=(1e-4, 2e-4), obstacles=14),
        "witness_4r_limits": lambda s: harness.witness_scene(s, 4, limits="most"),
        "witness_3r_limits": lambda s: harness.witness_scene(s, 3, limits="most", obstacles=10),
        "witness_2r_limits": lambda s: harness.witness_scene(s, 2, limits="most", obstacles=10),
        "witness_6r": lambda s: harness.witness_scene(s, 6, obstacles=12),
        "witness_8r_limits": lambda s: harness.witness_scene(s, 8, limits="some", obstacles=12),
        "witness_10r": lambda s: harness.witness_scene(s, 10, obstacles=14, turn=1.0),
        "dense_3r_thick": lambda s: harness.witness_scene(s, 3, obstacles=40, gap=(1e-4, 5e-3)),
        "dense_5r_limits": lambda s: harness.witness_scene(s, 5, obstacles=40, limits="most", gap=(1e-4, 5e-3)),
        "maze_3r": lambda s: harness.witness_scene(s, 3, obstacles=80, gap=(1e-4, 2e-3), pieces=5, turn=2.5),
        "maze_5r_limits": lambda s: harness.witness_scene(s, 5, obstacles=80, limits="most", gap=(1e-4, 2e-3), pieces=5, turn=2.0),
        "dense_7r": lambda s: harness.witness_scene(s, 7, obstacles=40, gap=(1e-4, 5e-3), pieces=3),
    }


def main(argv=None):
    args = harness.sweep_arguments(argv, coarse=True)

    def case(made, counts, out, seed):
        scenario, witness = made
        planner = FibrationPlanner(scenario.scene, COARSE) if args.coarse else FibrationPlanner(scenario.scene)
        result = planner.plan(scenario.query, time_budget=args.budget)
        status = result.status.value
        counts[status] += 1
        wrong = None
        if status == "feasible":
            wrong = harness.check_feasible(scenario, result)
        elif status == "infeasible":
            counts["refuted_by_witness_attempts"] += 1
            wrong = f"infeasible ({result.certificate.reason.value}, stage {result.certificate.stage}) " \
                    f"but the witness motion of {len(witness)} points passes the independent checker"
        if wrong:
            harness.record_wrong(out, scenario.name, wrong, counts, scenario, witness)

    return harness.sweep(classes(), args, case)


if __name__ == "__main__":
    main()
