"""Time to decide the hard classes: generated caged last links (3R-5R), thick-link pockets
(3R, 4R), and the reproducers that stayed unknown (2R pose goals, joint goals on wide and
straddled limits), each in a warm process (kernels prepared, one plan before) with a cold
planner (shared caches forgotten, a new FibrationPlanner each run); side by side with another
source tree's planner (``--baseline DIR``: e.g. ``git archive main | tar -x -C DIR``, the
coarse-to-fine schedule that rebuilds whole chains at 2x and 4x) run the same way in a process
of its own; and (``--node``) one scene of each class through the installed node over DDS.

    .venv/bin/python test/benchmarks/hard_classes.py [--count 5] [--runs 3] [--budget 5]
        [--baseline DIR] [--node]

Labels: caged last links by the adaptive whole-box oracle (oracles/torus_octree.py, cached by
scene content in hard_labels.json beside this script); pockets a few millimetres wider than the
link by their witness motion (the independent checker accepts it: feasible), narrower ones by
the oracle where it decides; the reproducers by their saved witnesses. A row counts an answer
as decided when it is feasible (verified) or infeasible, and wrong when it contradicts the label.
Numbers are measured on whatever machine runs it, under whatever load it has (printed).
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
TEST = HERE.parent
REPO = TEST.parent
if "--worker" not in sys.argv:
    sys.path.insert(0, str(REPO))
sys.path.insert(1, str(TEST))   # the helpers' root (oracles.*), after a baseline's own package

LABELS = HERE / "hard_labels.json"
SHARED = REPO.parent / "shared"


def specs(count: int) -> list[dict]:
    """The scenes, as what rebuilds them: a generator's (kind, n, seed, clearance) or a file."""
    from oracles.hard_scenes import caged_last_link, thick_link_pocket
    rows = []
    for n in (3, 4, 5):
        seed = 0
        while sum(r["class"] == f"caged last link {n}R" for r in rows) < count:
            if caged_last_link(n, seed) is not None:
                rows.append({"class": f"caged last link {n}R", "kind": "caged", "n": n, "seed": seed})
            seed += 1
    for n, clearance in ((3, 0.01), (3, 0.004), (4, 0.01), (4, 0.004), (3, -0.01)):
        seed, name = 0, f"pocket {n}R, {clearance * 1000:+.0f} mm"
        while sum(r["class"] == name for r in rows) < max(1, count // 2):
            if thick_link_pocket(n, seed, clearance) is not None:
                rows.append({"class": name, "kind": "pocket", "n": n, "seed": seed, "clearance": clearance})
            seed += 1
    for path in sorted((TEST / "adversarial" / "goal_kinds").glob("unknown_oracle_2r_pose_*.yaml")):
        rows.append({"class": "2R pose reproducer", "kind": "file", "path": str(path), "expect": "feasible"})
    for name in ("unknown_wide_limit_joint_goal", "unknown_limit_straddle_joint_goal"):
        rows.append({"class": "joint goal on limits", "kind": "file", "path": str(SHARED / "adversarial" / f"{name}.yaml"),
                     "expect": "feasible"})
    return rows


def build(spec: dict):
    """(scenario, witness or None) of a spec."""
    from oracles.hard_scenes import caged_last_link, thick_link_pocket
    if spec["kind"] == "caged":
        return caged_last_link(spec["n"], spec["seed"]), None
    if spec["kind"] == "pocket":
        return thick_link_pocket(spec["n"], spec["seed"], spec["clearance"])
    from fibration_ros.core.scenario_file import load_scenario
    return load_scenario(spec["path"]), None


def label(spec: dict, cache: dict) -> str | None:
    """The spec's label (see the module docstring), the oracle's cached by scene content."""
    scenario, witness = build(spec)
    if spec.get("expect"):
        return spec["expect"]
    if witness is not None:
        return "feasible"
    key = hashlib.sha256(repr((scenario.scene, scenario.query)).encode()).hexdigest()[:16]
    if key not in cache:
        from oracles import torus_octree
        began = time.perf_counter()
        verdict = torus_octree.decide(scenario, max_depth=6, max_nodes=30_000_000)
        cache[key] = {"name": scenario.name, "expect": verdict.answer, "depth": verdict.depth,
                      "oracle_s": round(time.perf_counter() - began, 1)}
        LABELS.write_text(json.dumps(cache, indent=1, sort_keys=True) + "\n")
    return cache[key]["expect"]


def time_plans(rows: list[dict], runs: int, budget: float) -> list[dict]:
    """Each spec planned ``runs`` times by a cold planner in this (warm) process."""
    from fibration_ros.planner import FibrationPlanner, forget_shared_caches, prepare_search
    prepare_search()
    out = []
    for spec in rows:
        scenario, _ = build(spec)
        times, statuses = [], []
        for _ in range(runs):
            forget_shared_caches()
            began = time.perf_counter()
            result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=budget)
            times.append(time.perf_counter() - began)
            statuses.append(result.status.value)
        out.append({"seconds": times, "statuses": statuses})
    return out


def worker() -> None:
    """Plan the specs on stdin (JSON) and print the timings (JSON): a baseline's process."""
    request = json.loads(sys.stdin.read())
    print(json.dumps(time_plans(request["rows"], request["runs"], request["budget"])))


def baseline(rows: list[dict], runs: int, budget: float, source: Path) -> list[dict]:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(source), str(TEST)]))
    done = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--worker"], env=env, check=True,
                          input=json.dumps({"rows": rows, "runs": runs, "budget": budget}), capture_output=True,
                          text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def _scenario_yaml(scenario, path: Path) -> None:
    """The scene's arm and obstacles in the scenario format (the node's obstacles_file)."""
    import yaml
    arm = scenario.scene.arm
    obstacles = [({"circle": {"center": list(o.center), "radius": o.radius}} if hasattr(o, "radius")
                  else {"polygon": [list(p) for p in o.shell]}) for o in scenario.scene.obstacles]
    data = {"name": scenario.name, "robot": {"link_lengths": list(arm.link_lengths), "link_radius": arm.link_radius},
            "obstacles": obstacles, "start": list(scenario.query.start), "goal": list(scenario.query.goal)}
    path.write_text(yaml.safe_dump(data))


def node_plans(rows: list[dict], budget: float) -> dict[str, tuple[float, str]]:
    """The first point-goal scene of each class through the installed node: ~/plan's time from
    the call to its response (a node per scene, its planning process ready first), and the
    answer's first word."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    from domain_coordinator import domain_id as reserve
    from std_srvs.srv import Trigger
    from ros_harness.dds import Probe
    from ros_harness.planner_io import PlannerIO
    answers, seen = {}, set()
    for spec in rows:
        if spec["class"] in seen or spec["kind"] == "file":
            continue
        seen.add(spec["class"])
        scenario, _ = build(spec)
        n = scenario.scene.arm.n
        scene_file = Path(f"/tmp/hard_classes_{os.getpid()}.yaml")
        _scenario_yaml(scenario, scene_file)
        args = ["-p", f"link_lengths:={list(scenario.scene.arm.link_lengths)}",
                "-p", f"joint_names:={[f'joint{i + 1}' for i in range(n)]}",
                "-p", f"link_radius:={scenario.scene.arm.link_radius}", "-p", f"obstacles_file:={scene_file}",
                "-p", f"goal:={list(scenario.query.goal)}", "-p", f"goal_tolerance:={scenario.query.goal_tolerance}",
                "-p", f"planning_timeout:={budget}"]
        with reserve() as domain:
            env = dict(os.environ, ROS_DOMAIN_ID=str(domain), PYTHONUNBUFFERED="1")
            node = subprocess.Popen([str(Path(sys.executable).parent / "fibration_node"), "--ros-args", *args],
                                    env=env, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
            probe = Probe(domain)
            try:
                io = PlannerIO(probe, [f"joint{i + 1}" for i in range(n)], markers=False)
                io.set_start(scenario.query.start)
                client = probe.node.create_client(Trigger, "/fibration_planner/plan")
                if not client.wait_for_service(timeout_sec=180.0):
                    answers[spec["class"]] = (float("nan"), "not offered")
                    continue
                time.sleep(0.5)   # the joint state streams in
                began = time.monotonic()
                response = probe.call(Trigger, "/fibration_planner/plan", timeout=budget + 30)
                answers[spec["class"]] = (time.monotonic() - began, response.message.split(":")[0])
            finally:
                probe.close()
                node.terminate()
                node.wait(timeout=15)
    return answers


def table(rows: list[dict], labels: list, runs: dict[str, list[dict]], node: dict) -> str:
    lines = ["| class | scenes | labels | " + " | ".join(f"{name}: decided, wrong, median / max s" for name in runs)
             + (" | node ~/plan s, answer" if node else "") + " |",
             "| --- | --- | --- | " + " | ".join("---" for _ in runs) + (" | ---" if node else "") + " |"]
    for name in dict.fromkeys(r["class"] for r in rows):
        chosen = [i for i, r in enumerate(rows) if r["class"] == name]
        found = [labels[i] for i in chosen]
        cells = []
        for result in runs.values():
            times = [t for i in chosen for t in result[i]["seconds"]]
            statuses = [result[i]["statuses"][0] for i in chosen]
            decided = sum(s in ("feasible", "infeasible") for s in statuses)
            wrong = sum(label is not None and s in ("feasible", "infeasible") and s != label
                        for s, label in zip(statuses, found))
            cells.append(f"{decided}/{len(chosen)}, {wrong}, {statistics.median(times):.3f} / {max(times):.3f}")
        label_text = ", ".join(f"{found.count(v)} {v or 'unlabelled'}" for v in dict.fromkeys(found))
        node_cell = ""
        if node:
            seconds, answer = node.get(name, (float("nan"), "-"))
            node_cell = f" | {seconds:.3f}, {answer}"
        lines.append(f"| {name} | {len(chosen)} | {label_text} | " + " | ".join(cells) + node_cell + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=5, help="caged scenes per arm size (pockets: half)")
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--budget", type=float, default=5.0)
    parser.add_argument("--baseline", type=Path, help="another source tree's planner, side by side")
    parser.add_argument("--node", action="store_true", help="one scene per class through the node")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        worker()
        return 0
    print(f"load average at start: {os.getloadavg()[0]:.2f}", flush=True)
    rows = specs(args.count)
    cache = json.loads(LABELS.read_text()) if LABELS.exists() else {}
    labels = [label(spec, cache) for spec in rows]
    runs = {"this tree": time_plans(rows, args.runs, args.budget)}
    if args.baseline:
        runs[f"baseline {args.baseline.name}"] = baseline(rows, args.runs, args.budget, args.baseline)
    node = node_plans(rows, args.budget) if args.node else {}
    print(table(rows, labels, runs, node))
    print(f"load average at end: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
