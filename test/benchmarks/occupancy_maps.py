"""Occupancy maps end to end: the shared map_server scenes and their dense twins through
``fibration-plan --json``, and generated maps of every two-sided class against the oracle.

    .venv/bin/python test/benchmarks/occupancy_maps.py [--budget 2] [--runs 3] [--seeds 0] [--cells 128]

Part 1, per scene of ../shared/maps (10 cm, and the dense twin: 600 x 600 cells of 1 cm): each run
is a new ``fibration-plan SCENE --json --time-budget B`` process (its search kernels loaded from
the cache, outside the clock); printed: the answer, the CLI's total (reading the scenario and its
map, converting the cells, every model's run), the parts of it (map, conversion, each model's
planner run, the check of the free model's motion against the unknown cells), the process's
peak resident memory, and whether the answer is the label's.

Part 2 (``--seeds N``): the first N maps of each family of oracles/occupancy_maps.py, labelled by
oracles/occupancy_oracle.py, planned two-sided in this process, with their dense twins (10 x 10).

Numbers are measured on whatever machine runs it, under whatever load it has (printed).
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath

from repo_paths import REPO, SHARED  # noqa: E402

MAPS = SHARED / "maps"
SCENES = ["occ_3r_022_feasible", "occ_3r_006_infeasible", "occ_3r_020_unknown"]


# fibration-plan's main in a new process that reports its own peak resident memory (kB) last on stderr
CHILD = ("import resource, sys\nfrom fibration_ros.tools.cli import main\ncode = main(sys.argv[1:])\n"
         "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, file=sys.stderr)\nsys.exit(code)")


def plan_process(scenario: Path, budget: float) -> tuple[dict, float]:
    """One ``fibration-plan`` process: (its JSON answer, its peak RSS in MB)."""
    done = subprocess.run([sys.executable, "-c", CHILD, str(scenario), "--json", "--time-budget", str(budget)],
                          capture_output=True, text=True, cwd=REPO, timeout=600)
    if done.returncode != 0:
        raise RuntimeError(f"{scenario.name}: exit {done.returncode}: {done.stderr}")
    return json.loads(done.stdout), int(done.stderr.strip().splitlines()[-1]) / 1024


def _parts(answer: dict) -> dict:
    times = answer["stats"]["time_s"]
    sides = answer["stats"]["unknown_space"]["sides"]
    parts = {"total": times["total"], "load": times["load"], "grid_obstacles": times.get("grid_obstacles", 0.0)}
    for side in sides:
        parts[f"{side['unknown_cells']}_model"] = (side["time_s"] or 0.0) - (side["grid_obstacles_s"] or 0.0)
    parts["unknown_cells_check"] = times.get("unknown_cells_check", 0.0)
    return parts


def shared_scenes(budget: float, runs: int) -> None:
    print(f"budget {budget} s, {runs} runs per scene, load average {os.getloadavg()[0]:.2f}")
    print(f"{'scene':32s} {'answer':34s} {'label':10s} {'total s (median, max)':22s} {'parts (median, s)':100s} peak MB")
    for name in SCENES:
        label = json.loads((MAPS / f"{name}.label.json").read_text())["label"]
        for suffix in ("", "_dense"):
            answers, peaks = [], []
            for _ in range(runs):
                answer, peak = plan_process(MAPS / f"{name}{suffix}.yaml", budget)
                answers.append(answer)
                peaks.append(peak)
            totals = [a["stats"]["time_s"]["total"] for a in answers]
            statuses = {a["status"] + (f":{a['unknown']['reason']}" if a["unknown"] else "") for a in answers}
            parts = {key: statistics.median(_parts(a).get(key, 0.0) for a in answers) for key in _parts(answers[0])}
            text = ", ".join(f"{k} {v:.3f}" for k, v in parts.items() if k != "total")
            right = all(a["status"] == label for a in answers)
            print(f"{name + suffix:32s} {'/'.join(sorted(statuses)):34s} {label + ('' if right else ' WRONG'):10s} "
                  f"{statistics.median(totals):6.3f}, {max(totals):6.3f}{'':8s} {text:100s} {max(peaks):7.0f}",
                  flush=True)
    print(f"load average after: {os.getloadavg()[0]:.2f}")


def generated(seeds: int, cells: int, budget: float) -> int:
    from fibration_ros.core.occupancy_grid import classify, occupancy_grid
    from fibration_ros.core.scene import Scene
    from fibration_ros.planner.unknown_space import UnknownSpacePlanner
    from oracles.occupancy_maps import FAMILIES, dense_twin, generated_maps
    from oracles.occupancy_oracle import two_sided_label

    def answer(arm, query, data, resolution, origin):
        grid = occupancy_grid(resolution, origin, data.shape[1], data.shape[0], data.reshape(-1))
        began = time.perf_counter()
        result = UnknownSpacePlanner(Scene(arm), classify(grid)).plan(query, time_budget=budget)
        word = result.status.value + (f":{result.unknown_reason.value}" if result.unknown_reason else "")
        return word, time.perf_counter() - began

    wrong = 0
    print(f"\ngenerated maps, oracle at {cells} cells per joint, budget {budget} s, load {os.getloadavg()[0]:.2f}")
    for family in FAMILIES:
        for seed, (arm, query, data, resolution, origin) in generated_maps(family, seeds):
            label = two_sided_label(arm, query, data, resolution, origin, cells)
            coarse, seconds = answer(arm, query, data, resolution, origin)
            fine, step = dense_twin(data, resolution, 10, arm.total_length + arm.link_radius, origin, seed)
            dense, dense_seconds = answer(arm, query, fine, step, origin)
            want = {"unknown": "unknown:depends_on_unknown_space"}.get(label, label)
            contradiction = label is not None and (coarse.split(":")[0] not in (label, "unknown")
                                                   or dense.split(":")[0] not in (label, "unknown"))
            verdict = ("CONTRADICTION" if contradiction or coarse != dense else
                       "right" if coarse == want else "oracle undecided" if label is None else "planner undecided")
            wrong += verdict == "CONTRADICTION"
            print(f"{family:12s} seed {seed:3d}  oracle {str(label):10s} planner {coarse:34s} {seconds:5.2f} s  "
                  f"dense {dense:34s} {dense_seconds:5.2f} s  {verdict}", flush=True)
    return wrong


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=float, default=2.0)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--seeds", type=int, default=0, help="generated maps per family (0: none)")
    parser.add_argument("--cells", type=int, default=128, help="the oracle's cells per joint")
    args = parser.parse_args(argv)
    shared_scenes(args.budget, args.runs)
    return 1 if args.seeds and generated(args.seeds, args.cells, args.budget) else 0


if __name__ == "__main__":
    raise SystemExit(main())
