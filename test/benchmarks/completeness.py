"""Issue 9, complete at its resolution: the planner against the whole-torus oracle and OMPL.

    cd test/benchmarks && PYTHONPATH=../.. ../../.venv/bin/python completeness.py
    (options: --links 3 4 --count 12 4 --cells 360 160 --budget 10 --ompl-limit 1)

For each nR arm (n = 3, 4) and each generated family of test/oracles/torus_oracle.py (caged_link,
trapped_arm, cluttered), on the first ``count`` scenes:
- the oracle (test/oracles/torus_oracle.py: a conservative grid over the whole torus, sharing no code with
  the planner) at ``cells`` per joint: 360 for 3R is 1 degree (4.7e7 cells); for 4R the grid is
  one byte per cell, so 160 (2.25 degrees, 6.6e8 cells, 0.7 GB) is about 45 s a scene here;
- the planner, cold (its shared caches forgotten), with a ``budget`` s time budget; a feasible
  answer counts only if the independent checker accepts its trajectory;
- OMPL RRTConnect (test/benchmarks/ompl_peer.py, the same validity model) with a 1 s limit; it
  counts as solved only if the independent checker accepts its first path.

Prints a row per scene, then per n the counts against the completeness targets: oracle-decided scenes
the planner left unknown, contradictions (answers that disagree with the oracle or with a checked
OMPL path, and planner trajectories the checker rejects; must be 0), OMPL-solved scenes the
planner left unknown, and the planner's median and largest time on the oracle-decided scenes.
Exits 1 on any contradiction.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath

from fibration_ros.planner import FibrationPlanner, forget_shared_caches  # noqa: E402
from oracles.independent_checker import check_trajectory  # noqa: E402
from oracles.torus_oracle import decide, generated_scenes  # noqa: E402

FAMILIES = ("caged_link", "trapped_arm", "cluttered")


def run_scene(scenario, cells: int, budget: float, ompl_limit: float, seed: int) -> dict:
    from benchmarks import ompl_peer
    began = time.perf_counter()
    oracle = decide(scenario, cells)
    oracle_s = time.perf_counter() - began
    forget_shared_caches()
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=budget)
    planner = result.status.value
    if planner == "feasible" and not check_trajectory(scenario.scene, scenario.query,
                                                      result.trajectory.positions).ok:
        planner = "REJECTED"
    peer = ompl_peer.plan(scenario.scene, scenario.query, "RRTConnect", ompl_limit, seed)
    ompl = peer.outcome
    if ompl == "feasible":
        ompl = "solved" if check_trajectory(scenario.scene, scenario.query, peer.positions).ok else "rejected"
    truth = oracle or ("feasible" if ompl == "solved" else None)
    wrong = planner == "REJECTED" or (truth is not None and planner not in (truth, "unknown"))
    return {"name": scenario.name, "oracle": oracle, "oracle_s": oracle_s, "planner": planner,
            "planner_s": result.stats["time_s"]["total"], "ompl": ompl, "ompl_s": peer.time_s,
            "wrong": wrong, "message": result.message}


def summarise(n: int, cells: int, rows: list[dict]) -> bool:
    decided = [r for r in rows if r["oracle"]]
    solved = [r for r in rows if r["ompl"] == "solved"]
    times = [r["planner_s"] for r in decided]
    print(f"\n{n}R, oracle at {cells} cells per joint ({360 / cells:.2f} degrees, {cells ** n:.2g} cells): "
          f"{len(rows)} scenes, {len(decided)} decided by the oracle, {len(solved)} solved by OMPL in its limit")
    print(f"  oracle-decided left unknown by the planner: {sum(r['planner'] == 'unknown' for r in decided)}"
          f" / {len(decided)}")
    print(f"  contradictions (must be 0): {sum(r['wrong'] for r in rows)}")
    print(f"  OMPL-solved left unknown by the planner: {sum(r['planner'] == 'unknown' for r in solved)}"
          f" / {len(solved)}")
    if times:
        print(f"  planner time on oracle-decided scenes: median {statistics.median(times):.2f} s, "
              f"max {max(times):.2f} s (targets 2 s, 10 s)")
    decided_by_planner = [r for r in rows if r["planner"] in ("feasible", "infeasible")]
    print(f"  planner decided {len(decided_by_planner)} / {len(rows)}, of which the oracle left "
          f"{sum(r['oracle'] is None for r in decided_by_planner)} undecided")
    for r in rows:
        if r["planner"] == "unknown" and (r["oracle"] or r["ompl"] == "solved"):
            print(f"  left unknown: {r['name']}: {r['message']}")
    return not any(r["wrong"] for r in rows)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--links", type=int, nargs="+", default=[3, 4], help="n of the nR arms (3 4)")
    parser.add_argument("--count", type=int, nargs="+", default=[12, 4], help="scenes per family, per n (12 4)")
    parser.add_argument("--cells", type=int, nargs="+", default=[360, 160], help="oracle cells per joint, per n")
    parser.add_argument("--families", nargs="+", default=list(FAMILIES))
    parser.add_argument("--budget", type=float, default=10.0, help="planner time budget, s (10)")
    parser.add_argument("--ompl-limit", type=float, default=1.0, help="OMPL RRTConnect limit, s (1)")
    args = parser.parse_args(argv)
    from benchmarks import ompl_peer
    ompl_peer.warm_up()
    ompl_peer.ou.RNG.setSeed(12345)
    ok = True
    for n, count, cells in zip(args.links, args.count, args.cells):
        # one throwaway plan and oracle call: first-call and compile costs fall on no measured run
        warm = generated_scenes(FAMILIES[0], 1, n=n)[0]
        decide(warm, 8)
        FibrationPlanner(warm.scene).plan(warm.query, time_budget=args.budget)
        print(f"\n{'scene':20s} {'oracle':>10s} {'s':>6s} {'planner':>10s} {'s':>6s} {'OMPL':>8s} {'s':>5s}")
        rows = []
        for family in args.families:
            for index, scenario in enumerate(generated_scenes(family, count, n=n)):
                row = run_scene(scenario, cells, args.budget, args.ompl_limit, seed=1000 + index)
                rows.append(row)
                print(f"{row['name']:20s} {str(row['oracle']):>10s} {row['oracle_s']:6.1f} {row['planner']:>10s} "
                      f"{row['planner_s']:6.2f} {row['ompl']:>8s} {row['ompl_s']:5.2f}"
                      f"{'  CONTRADICTION' if row['wrong'] else ''}", flush=True)
        ok &= summarise(n, cells, rows)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
