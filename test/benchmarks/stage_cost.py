"""Issue 9's linear stage cost: the whole connected-lift chain (base stage and all n-1 lifts) of
the seeded family scenes, cold (shared caches forgotten), built directly through the planner's
StageCache with no search or proof stopping it early.

    .venv/bin/python test/benchmarks/stage_cost.py [--runs 3] [scene.yaml ...]

Prints per scene the median and each run's seconds and the last stage's cell count. Numbers are
measured on whatever machine runs it, under whatever load it has: read them as such.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath

from fibration_ros.planner import FibrationPlanner, forget_shared_caches  # noqa: E402
from fibration_ros.core.scenario_file import load_scenario  # noqa: E402

DEFAULT = [HERE / "scenes" / f"family_{n}r_feasible.yaml" for n in ("05", "20", "50", "100")]


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="*", type=Path, default=DEFAULT)
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args(argv)
    for path in args.scenes:
        scenario = load_scenario(path)
        n, seconds = scenario.scene.arm.n, []
        for _ in range(args.runs):
            forget_shared_caches()
            planner = FibrationPlanner(scenario.scene)
            work = {"stage_link_checks": 0, "time_s": {}}
            began = time.perf_counter()
            chain = planner.stages.chain(planner.resolution, np.asarray(scenario.query.start, dtype=float), work)
            for m in range(1, n + 1):
                stage = chain.get(m, work)
            seconds.append(time.perf_counter() - began)
        print(f"{scenario.name}: {n}R, base stage and {n - 1} connected lifts: median {statistics.median(seconds):.3f} s "
              f"(runs {', '.join(f'{s:.3f}' for s in seconds)}), R_{n}R holds {stage.cell_count} cells")


if __name__ == "__main__":
    main()
