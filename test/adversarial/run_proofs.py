"""Sweep the proof attacks (attack_proofs.py) against whichever source tree's planner this Python
imports, and print the counts per class.

    .venv/bin/python test/adversarial/run_proofs.py --count 30 --budget 1
    # another tree's planner, these generators and referees:
    /path/to/other/.venv/bin/python test/adversarial/run_proofs.py --count 30

A wrong answer is printed (WRONG ...) and saved under test/adversarial/reproducers/ (scene YAML
and the witness motion as JSON).
"""
from __future__ import annotations

import argparse
import collections
import sys
import time
import traceback
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from adversarial import attack_proofs as ap  # noqa: E402


def _plan(scenario, budget):
    from fibration_ros.planner import FibrationPlanner
    return FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=budget)


def run_class(name, make, args, counts):
    seed = args.first
    tried = 0
    while counts["cases"] < args.count and tried < 4 * args.count + 20:
        made = make(seed)
        seed, tried = seed + 1, tried + 1
        if made is None:
            continue
        scenario, witness = made
        counts["cases"] += 1
        counts["with_witness"] += witness is not None
        try:
            began = time.perf_counter()
            result = _plan(scenario, args.budget)
            counts[result.status.value] += 1
            wall = time.perf_counter() - began
            counts["plan_s"] += wall
            counts["max_plan_s"] = round(max(counts["max_plan_s"], wall), 2)
            if wall > args.budget + 1.0:
                counts["overrun"] += 1
                print(f"OVERRUN {scenario.name} (seed {seed - 1}): {wall:.2f} s on a {args.budget} s budget", flush=True)
            if result.status.value == "infeasible":
                counts["reason:" + result.certificate.reason.value] += 1
                if witness is None and args.save_infeasible:
                    # for an oracle run elsewhere (referee_octree.py: the 4R/5R adaptive oracle)
                    folder = Path(args.save_infeasible)
                    folder.mkdir(parents=True, exist_ok=True)
                    text = ap.harness.scenario_yaml(scenario, result.certificate.reason.value) \
                        if scenario.query.kind == "point" else ap.scenario_yaml(scenario, result.certificate.reason.value)
                    (folder / f"{scenario.name}.yaml").write_text(text)
            wrong = [ap.judge(scenario, result, witness)]
            if args.cuts and counts["cases"] <= args.cuts:
                counts["cut_cases"] += 1
                wrong += ap.cut_then_plan(scenario, witness, budget=args.budget)
                if witness is not None:
                    wrong += ap.cut_update_plan(scenario, witness, budget=args.budget)
            wrong = [w for w in wrong if w]
        except Exception:
            counts["crash"] += 1
            wrong = [f"crash: {traceback.format_exc()}"]
        for w in wrong:
            counts["WRONG"] += 1
            print(f"WRONG {scenario.name}: {w}", flush=True)
            path = ap.save_reproducer(scenario, witness, w)
            print(f"WRONG {scenario.name} (seed {seed - 1}): {w}\n  saved {path}", flush=True)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--count", type=int, default=20)
    parser.add_argument("--first", type=int, default=0)
    parser.add_argument("--budget", type=float, default=1.0)
    parser.add_argument("--cuts", type=int, default=3, help="cases per class also planned cut, then again")
    parser.add_argument("--only", default="")
    parser.add_argument("--save-infeasible", default="", help="a folder for the infeasible answers no witness referees")
    args = parser.parse_args(argv)
    import fibration_ros
    print("planner from", Path(fibration_ros.__file__).parent, flush=True)
    total = 0
    for name, make in ap.CLASSES.items():
        if args.only and args.only not in name:
            continue
        counts = collections.Counter()
        began = time.perf_counter()
        run_class(name, make, args, counts)
        counts["plan_s"] = round(counts["plan_s"], 1)
        counts["seconds"] = round(time.perf_counter() - began, 1)
        total += counts["WRONG"]
        print(name, dict(sorted(counts.items())), flush=True)
    return 1 if total else 0


if __name__ == "__main__":
    sys.exit(main())
