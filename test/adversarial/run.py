"""Sweep the adversarial classes; print per-class counts and every wrong answer (saved as YAML).

.venv/bin/python test/adversarial/run.py --count 40 --budget 1.0
"""
from __future__ import annotations

import argparse
import collections
import sys
import time
import traceback
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import harness  # noqa: E402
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
    parser = argparse.ArgumentParser()
    parser.add_argument("--count", type=int, default=20)
    parser.add_argument("--first", type=int, default=0)
    parser.add_argument("--budget", type=float, default=1.0)
    parser.add_argument("--only", default="")
    parser.add_argument("--coarse", action="store_true")
    args = parser.parse_args(argv)
    out = HERE / "found"
    out.mkdir(exist_ok=True)
    summary = {}
    for name, make in classes().items():
        if args.only and args.only not in name:
            continue
        counts = collections.Counter()
        began = time.perf_counter()
        seed = args.first
        while counts["cases"] < args.count:
            made = make(seed)
            seed += 1
            if made is None:
                continue
            scenario, witness = made
            counts["cases"] += 1
            try:
                planner = FibrationPlanner(scenario.scene, COARSE) if args.coarse else FibrationPlanner(scenario.scene)
                result = planner.plan(scenario.query, time_budget=args.budget)
            except Exception:
                counts["crash"] += 1
                print(f"CRASH {scenario.name}\n{traceback.format_exc()}", flush=True)
                (out / f"crash_{scenario.name}.yaml").write_text(harness.scenario_yaml(scenario))
                continue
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
                counts["WRONG"] += 1
                print(f"WRONG {scenario.name}: {wrong}", flush=True)
                (out / f"{scenario.name}.yaml").write_text(harness.scenario_yaml(scenario, wrong))
                np.save(out / f"{scenario.name}_witness.npy", witness)
        counts["seconds"] = round(time.perf_counter() - began, 1)
        summary[name] = dict(counts)
        print(name, dict(counts), flush=True)
    return summary


if __name__ == "__main__":
    main()
