"""Referee saved infeasible answers (run_proofs.py --save-infeasible DIR) with the adaptive
whole-box oracle for arms up to 5R (``oracles/torus_octree.py``, where a tree has it):

    PYTHONPATH=TREE/test TREE/.venv/bin/python test/adversarial/referee_octree.py DIR

A scene the oracle calls feasible (its witness path of certainly free cells, re-checked here by
the independent checker) was proved infeasible wrongly.
"""
import sys
from pathlib import Path

import numpy as np


def main(argv=None) -> int:
    from fibration_ros.core.scenario_file import load_scenario
    from oracles import torus_octree
    from oracles.independent_checker import check_trajectory
    folder = Path((argv or sys.argv[1:])[0])
    wrong = 0
    for path in sorted(folder.glob("*.yaml")):
        scenario = load_scenario(path)
        if scenario.scene.arm.n > 5:
            print(path.name, "skipped: more than 5 joints")
            continue
        verdict = torus_octree.decide(scenario, max_depth=6, max_nodes=4_000_000)
        line = f"{path.name}: oracle {verdict.answer} at depth {verdict.depth} ({verdict.nodes} nodes)"
        if verdict.answer == "feasible":
            q = np.asarray(verdict.path)
            checked = check_trajectory(scenario.scene, scenario.query, q) if scenario.query.kind == "point" else None
            line += f"; witness {len(q)} points, independent checker: {checked.detail if checked else checked}"
            wrong += 1
            print("WRONG", line, flush=True)
        else:
            print(line, flush=True)
    return 1 if wrong else 0


if __name__ == "__main__":
    sys.exit(main())
