"""Long arms (links 20-500 m) in caged / trapped scenes, planner vs the torus oracle on
the unscaled and scaled scene (scale-invariant truth), and the planner's time against its budget.

PYTHONPATH=$PWD nice -n 19 .venv/bin/python test/adversarial/attack_long_arms.py [--count 4]
"""
from __future__ import annotations

import collections
import math
import sys
import time
import traceback
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath
from adversarial import harness  # noqa: E402
from adversarial import attack_edge_cases as edge_cases  # noqa: E402
from oracles import torus_oracle  # noqa: E402
from fibration_ros.planner import FibrationPlanner  # noqa: E402
from fibration_ros.core.scenario_file import Scenario  # noqa: E402
from fibration_ros.core.scene import Arm, Circle, PolygonObstacle, Query, Scene  # noqa: E402

OUT = HERE / "float_touch"


def scaled(scenario, s):
    sc, q = scenario.scene, scenario.query
    obs = []
    for o in sc.obstacles:
        if isinstance(o, Circle):
            obs.append(Circle((o.center[0] * s, o.center[1] * s), o.radius * s))
        else:
            obs.append(PolygonObstacle(tuple((x * s, y * s) for x, y in o.shell),
                                       tuple(tuple((x * s, y * s) for x, y in h) for h in o.holes)))
    arm = Arm(tuple(l * s for l in sc.arm.link_lengths), link_radius=sc.arm.link_radius * s)
    return Scenario(f"{scenario.name}_x{s:g}", Scene(arm, tuple(obs)),
                    Query(q.start, (q.goal[0] * s, q.goal[1] * s), q.goal_tolerance * s))


def bases(count, seed):
    out = []
    for fam in ("caged_link", "trapped_arm"):
        out += torus_oracle.generated_scenes(fam, count, first_seed=5000 + seed)
    rng = np.random.default_rng(55 + seed)
    made = 0
    while made < count:
        scene, start, goal, tol = edge_cases.caged_poly(rng)
        if edge_cases.start_free(scene, start) > 1e-6:
            made += 1
            out.append(Scenario(f"caged_poly_{seed}_{made}", scene,
                                Query(tuple(map(float, start)), tuple(map(float, goal)), float(tol))))
    return out


def main():
    import argparse
    p = argparse.ArgumentParser()
    p.add_argument("--count", type=int, default=4)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--budget", type=float, default=2.0)
    p.add_argument("--scales", default="20,100,500")
    a = p.parse_args()
    OUT.mkdir(exist_ok=True)
    counts = collections.Counter()
    wrong = []
    for base in bases(a.count, a.seed):
        oracle = torus_oracle.decide(base, 120)
        counts[f"oracle_{oracle}"] += 1
        for s in [1.0] + [float(x) for x in a.scales.split(",")]:
            sc = base if s == 1.0 else scaled(base, s)
            t0 = time.perf_counter()
            try:
                res = FibrationPlanner(sc.scene).plan(sc.query, time_budget=a.budget)
            except Exception as e:  # noqa: BLE001
                traceback.print_exc()
                counts["crash"] += 1
                harness.record_wrong(OUT, f"crash_{sc.name}", f"crash {e!r}", counts, sc)
                continue
            dt = time.perf_counter() - t0
            st = res.status.value
            reason = (res.certificate.reason.value + f"/s{res.certificate.stage}") if st == "infeasible" else (
                res.reason.value if res.reason else "")
            counts[f"{st}"] += 1
            problem = None
            if dt > 2 * a.budget:
                counts["overrun"] += 1
                print(f"  OVERRUN {sc.name} {dt:.1f}s", flush=True)
            if st == "feasible":
                ok, detail, worst = edge_cases.dense_check(sc.scene, sc.query, res.trajectory.positions)
                if not ok:
                    problem = f"feasible but dense check: {detail}"
            elif st == "infeasible" and oracle == "feasible":
                problem = f"infeasible ({reason}) but the torus oracle (unscaled scene) says feasible"
            elif st == "infeasible" and s != 1.0:
                o2 = torus_oracle.decide(sc, 120)
                if o2 == "feasible":
                    problem = f"infeasible ({reason}) but the torus oracle on the scaled scene says feasible"
            print(f"  {sc.name:34s} oracle {str(oracle):10s} {st:10s} {reason:28s} {dt:5.2f}s"
                  f"{'  WRONG ' + problem if problem else ''}", flush=True)
            if problem:
                wrong.append(f"{sc.name}: {problem}")
                harness.record_wrong(OUT, sc.name, problem, counts, sc)
    print(dict(sorted(counts.items())))
    print("TOTAL wrong", len(wrong))
    for w in wrong:
        print("WRONG", w)


if __name__ == "__main__":
    main()
