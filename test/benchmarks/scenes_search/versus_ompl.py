"""Ours vs OMPL RRTConnect (+ simplifyMax) on the search scenes, in the same process, side by side.

    .venv/bin/python test/benchmarks/scenes_search/versus_ompl.py --runs 5 [--label after --out runs.jsonl] [names...]
    .venv/bin/python test/benchmarks/scenes_search/versus_ompl.py --summary runs.jsonl

Each run plans once with a new FibrationPlanner (cold, in-process: ``stats.time_s.total``) and
once with the compiled OMPL peer (test/benchmarks/ompl_peer.py, seeded by the run), interleaved,
so the load of the machine falls on both alike. Every path counts only if the independent
checker accepts it. Length: sum over steps of the largest joint change (rad). Prints medians per
scene; with ``--out`` each run is also appended as one JSON line under ``--label``, so runs of two
versions of the code (interleaved by the caller) can be summarised together with ``--summary``.
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[2]
sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # test/: the helpers' root, as pytest's pythonpath

from fibration_ros.planner import FibrationPlanner, forget_shared_caches  # noqa: E402
from fibration_ros.core.scenario_file import load_scenario  # noqa: E402
from oracles.independent_checker import check_trajectory  # noqa: E402

SCENES = {
    "paper_3r": ROOT / ".." / "shared" / "scenarios" / "paper_3r.yaml",
    "paper_5r": ROOT / ".." / "shared" / "scenarios" / "paper_5r.yaml",
    "slot_wide_5r": ROOT / ".." / "shared" / "scenarios" / "slot_wide_5r.yaml",
    "ompl_corridor_10": ROOT / "test" / "benchmarks" / "scenes" / "ompl_corridor_10.yaml",
    "ompl_constricted_10": ROOT / "test" / "benchmarks" / "scenes" / "ompl_constricted_10.yaml",
    "ompl_horn_10": ROOT / "test" / "benchmarks" / "scenes" / "ompl_horn_10.yaml",
}


def length(positions) -> float:
    return float(np.abs(np.diff(np.asarray(positions), axis=0)).max(axis=1).sum())


def accepted_length(scenario, positions) -> float | None:
    if positions is None or not check_trajectory(scenario.scene, scenario.query, positions).ok:
        return None
    return length(positions)


def one_run(name: str, scenario, run: int, budget: float, ompl_limit: float) -> dict:
    from benchmarks import ompl_peer
    forget_shared_caches()   # cold: nothing of an earlier run's scene is reused
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=budget)
    trajectory = None if result.trajectory is None else result.trajectory.positions
    record = {"scene": name, "run": run, "ours_status": result.status.value,
              "ours_total": result.stats["time_s"]["total"],
              "ours_shortcut": result.stats["time_s"].get("shortcut"),
              "ours_length": accepted_length(scenario, trajectory)}
    peer = ompl_peer.plan(scenario.scene, scenario.query, "RRTConnect", ompl_limit, 1000 + run)
    record.update(ompl_outcome=peer.outcome, ompl_first=peer.time_s,
                  ompl_simplified=peer.time_s + peer.simplify_s,
                  ompl_first_length=accepted_length(scenario, peer.positions),
                  ompl_length=accepted_length(scenario, peer.simplified))
    return record


def _median(values) -> float:
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else float("nan")


def summarise(records: list[dict]) -> None:
    groups = defaultdict(list)
    for record in records:
        groups[(record.get("label", ""), record["scene"])].append(record)
    print(f"{'label':8s} {'scene':22s} {'runs':>4s} {'ours':>9s} {'ours s':>7s} {'shortcut':>8s} "
          f"{'OMPL 1st':>8s} {'+simplify':>9s} {'ours rad':>8s} {'OMPL rad':>8s} {'ratio':>6s} "
          f"{'faster':>6s}")
    for (label, scene), rows in sorted(groups.items(), key=lambda item: (item[0][1], item[0][0])):
        ours_s, simplified_s = _median([r["ours_total"] for r in rows]), _median([r["ompl_simplified"] for r in rows])
        ours_rad, ompl_rad = _median([r["ours_length"] for r in rows]), _median([r["ompl_length"] for r in rows])
        answers = "/".join(sorted({r["ours_status"] for r in rows}))
        # per run: did ours beat OMPL + simplify of the same run
        faster = sum(r["ours_total"] < r["ompl_simplified"] for r in rows)
        print(f"{label:8s} {scene:22s} {len(rows):4d} {answers:>9s} {ours_s:7.3f} "
              f"{_median([r['ours_shortcut'] for r in rows]):8.3f} {_median([r['ompl_first'] for r in rows]):8.3f} "
              f"{simplified_s:9.3f} {ours_rad:8.2f} {ompl_rad:8.2f} {ours_rad / ompl_rad:6.2f} "
              f"{faster:3d}/{len(rows)}")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("names", nargs="*")
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--first-run", type=int, default=0, help="seed offset of OMPL's runs")
    parser.add_argument("--budget", type=float, default=10.0, help="our time budget (s)")
    parser.add_argument("--ompl-limit", type=float, default=10.0)
    parser.add_argument("--label", default="")
    parser.add_argument("--out", type=Path)
    parser.add_argument("--summary", type=Path, help="only summarise the JSON lines of this file")
    args = parser.parse_args()
    if args.summary:
        summarise([json.loads(line) for line in args.summary.read_text().splitlines() if line.strip()])
        return
    from benchmarks import ompl_peer
    ompl_peer.warm_up()
    ompl_peer.ou.RNG.setSeed(12345 + args.first_run)
    scenarios = {name: load_scenario(path) for name, path in SCENES.items() if not args.names or name in args.names}
    # one throwaway plan: the lazy imports and first-call costs fall on no measured run
    warm = load_scenario(ROOT / ".." / "shared" / "scenarios" / "paper_3r.yaml")
    FibrationPlanner(warm.scene).plan(warm.query, time_budget=args.budget)
    records = []
    for run in range(args.first_run, args.first_run + args.runs):
        for name, scenario in scenarios.items():
            record = {"label": args.label, **one_run(name, scenario, run, args.budget, args.ompl_limit)}
            records.append(record)
            if args.out:
                with args.out.open("a") as out:
                    out.write(json.dumps(record) + "\n")
    summarise(records)


if __name__ == "__main__":
    main()
