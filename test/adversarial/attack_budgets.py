"""The budget changes (obstacles out of reach pruned, long arms, rounding about the
foot of the perpendicular, the numpy fallback without numba) against referees that share none of
the planner's code.

PYTHONPATH=$PWD nice -n 19 .venv/bin/python test/adversarial/attack_budgets.py [--seed 0] [--count 12]
    [--budget 1.0] [--only CLASS]

Classes (each draws ``--count`` scenes from ``--seed``):
- float_goal:   the start's own tip put on the boundary of the goal disk as float arithmetic
                sees it, on the side away from the TRUE tip (the exact forward kinematics of the
                float angles, 70-digit Decimal). Half the draws use a straight arm whose float
                tip lies outside the true reach circle, so the goal disk lies wholly beyond the
                reach (|goal| - tol > sum of the lengths, exactly): a truly infeasible problem.
                Wrong: a feasible answer whose final configuration's true tip is farther than
                the tolerance from the goal.
- far_edge:     witness scenes (harness.witness_scene: feasible by construction) plus obstacles
                at the edge of the reach disk + link radius (+-1e-9..1e-3 m), huge polygons
                whose bounding circle is far but one vertex near the arm, rings (polygons with
                a hole) around the arm crossing the reach circle, far clutter, and stars of
                6000-24000 vertices near reach (the 20,000-vertex overlay cap). Every added
                obstacle keeps the witness free (re-checked). Wrong: infeasible; a feasible
                answer that fails the independent checker or the exact tip test.
- long_arm:     witness scenes scaled by 10..2000 (links 10 m - 6 km), some with joint limits,
                and goals moved just beyond the reach (by 0.1-0.9 tolerance) on a straight-arm
                witness. Wrong as for far_edge.
- far_graze:    a witness motion and a long polygon edge (1e3-1e4 m long, far vertices) set to
                pass 1e-8..1e-5 m (relative to the arm) beside the swept links. Wrong: infeasible;
                a feasible answer that collides.
- numba_off:    the same scenes planned in a child process where numba cannot be imported
                (a numba.py that raises ImportError first on the path) and here. Wrong: one
                answer feasible and the other infeasible, or any answer wrong by the referees.

Prints per class: draws, feasible, infeasible, unknown, wrong. Wrong answers are written as
YAML scenes to test/adversarial/float_goal/.
"""
from __future__ import annotations

import argparse
import collections
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import traceback
from decimal import Decimal as D
from pathlib import Path

import numpy as np
import shapely

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath
from adversarial import harness  # noqa: E402
from adversarial.attack_start_contact import true_points  # noqa: E402  (70-digit Decimal forward kinematics)
from oracles.independent_checker import check_trajectory, joint_positions  # noqa: E402
from fibration_ros.core.scenario_file import Scenario  # noqa: E402
from fibration_ros.core.scene import Arm, Circle, PolygonObstacle, Query, Scene  # noqa: E402

OUT = HERE / "float_goal"


# ---- referees ---------------------------------------------------------------------------------
def true_tip_excess(lengths, q, goal, tolerance) -> D:
    """(true distance from the tip of the float angles q to the float goal) - tolerance, exact to
    ~1e-60: > 0 means the configuration misses the goal disk."""
    x, y = true_points(lengths, [float(v) for v in q])[-1]
    dx, dy = x - D(float(goal[0])), y - D(float(goal[1]))
    return (dx * dx + dy * dy).sqrt() - D(float(tolerance))


def goal_disk_beyond_reach(scenario) -> bool:
    """Exactly: the goal disk lies outside the closed disk of radius sum(lengths) (truly infeasible)."""
    g = scenario.query.goal
    distance = (D(float(g[0])) ** 2 + D(float(g[1])) ** 2).sqrt()
    return distance - D(float(scenario.query.goal_tolerance)) > sum(D(float(v)) for v in scenario.scene.arm.link_lengths)


def referee(scenario, result, witness=None) -> str | None:
    status = result.status.value
    if status == "feasible":
        wrong = harness.check_feasible(scenario, result)
        if wrong:
            return f"feasible but {wrong}"
        q = np.asarray(result.trajectory.positions, dtype=float)[-1]
        excess = true_tip_excess(scenario.scene.arm.link_lengths, q, scenario.query.goal,
                                 scenario.query.goal_tolerance)
        if excess > 0:
            truly = " (the goal disk lies wholly beyond the arm's reach: truly infeasible)" \
                if goal_disk_beyond_reach(scenario) else ""
            return (f"feasible but the final configuration's true tip (exact FK of the float angles) "
                    f"misses the goal by {float(excess):.3g} m beyond the tolerance{truly}")
        return None
    if status == "infeasible" and witness is not None:
        certificate = result.certificate
        return (f"infeasible ({certificate.reason.value}, stage {certificate.stage}) but a witness motion "
                f"of {len(witness)} points passes the independent checker")
    return None


def plan(scenario, budget):
    from fibration_ros.planner import FibrationPlanner
    return FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=budget)


# ---- float_goal -------------------------------------------------------------------------------
def float_goal(seed: int):
    from fibration_ros.core.kinematics import tip_position
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 6))
    scale = 10.0 ** rng.uniform(0, 3.9)
    lengths = tuple(float(v) for v in rng.uniform(0.3, 1.0, n) * scale / n)
    straight = seed % 2 == 0
    for _ in range(200):
        if straight:
            q = np.zeros(n)
            q[0] = rng.uniform(-math.pi, math.pi)
        else:
            q = rng.uniform(-math.pi, math.pi, n)
        tip = tip_position(lengths, q)
        x, y = true_points(lengths, q.tolist())[-1]
        true_tip = np.array([float(x), float(y)])
        if straight:
            radius = (D(float(tip[0])) ** 2 + D(float(tip[1])) ** 2).sqrt()
            if radius <= sum(D(v) for v in lengths):
                continue   # the float tip must lie outside the true reach circle
            away = tip / np.linalg.norm(tip)
        else:
            away = tip - true_tip
            if not np.any(away):
                continue
            away = away / np.linalg.norm(away)
        tolerance = float(10 ** rng.uniform(-20, -1) * scale) if not straight else float(10 ** rng.uniform(-4, -1) * scale)
        goal = tip + tolerance * away
        # out along ``away`` while the float test (the planner's: norm(tip - goal) <= tol) passes
        for _ in range(400):
            further = goal + away * np.abs(goal).max() * 2.3e-16
            if np.linalg.norm(tip_position(lengths, q) - further) <= tolerance:
                goal = further
            else:
                break
        if np.linalg.norm(tip_position(lengths, q) - goal) > tolerance:
            continue
        if true_tip_excess(lengths, q, goal, tolerance) <= 0:
            continue
        scenario = Scenario(f"float_goal_{'straight' if straight else 'bent'}_{n}r_{seed}", Scene(Arm(lengths), ()),
                            Query(tuple(map(float, q)), tuple(map(float, goal)), tolerance))
        if straight and not goal_disk_beyond_reach(scenario):
            continue
        return scenario, None
    return None


# ---- far_edge ---------------------------------------------------------------------------------
def _ring_polygon(centre, inner, outer, vertices):
    angle = np.linspace(0, 2 * math.pi, vertices, endpoint=False)
    u = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    shell = np.asarray(centre) + outer * u
    hole = np.asarray(centre) + inner * u[::-1]
    return PolygonObstacle(tuple(map(tuple, shell.tolist())), (tuple(map(tuple, hole.tolist())),), "ring")


def _star_polygon(rng, centre, size, vertices):
    angle = np.linspace(0, 2 * math.pi, vertices, endpoint=False)
    radius = size * np.where(np.arange(vertices) % 2 == 0, 1.0, rng.uniform(0.5, 0.95))
    shell = np.asarray(centre) + radius[:, None] * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    return PolygonObstacle(tuple(map(tuple, shell.tolist())), (), "star")


def _keeps_witness(scene, query, motion, obstacle) -> bool:
    trial = Scene(scene.arm, (*scene.obstacles, obstacle))
    return bool(check_trajectory(trial, query, motion))


def far_edge(seed: int):
    rng = np.random.default_rng(10_000 + seed)
    n = int(rng.integers(2, 6))
    made = harness.witness_scene(20_000 + seed, n, radius=float(rng.choice([0.0, 0.02, 0.08, 0.2])),
                                 limits=str(rng.choice(["none", "some"])), obstacles=4, pieces=2, turn=1.2)
    if made is None:
        return None
    scenario, motion = made
    scene, query = scenario.scene, scenario.query
    arm = scene.arm
    total, radius = arm.total_length, arm.link_radius
    points = joint_positions(arm.link_lengths, motion)
    swept_reach = float(np.hypot(points[..., 0], points[..., 1]).max())
    extra = []
    kinds = rng.choice(["edge_circle", "huge_vertex", "ring", "clutter", "big_star"],
                       size=int(rng.integers(2, 5)))
    for kind in kinds:
        angle = rng.uniform(-math.pi, math.pi)
        u = np.array([math.cos(angle), math.sin(angle)])
        if kind == "edge_circle":
            rc = float(rng.uniform(0.05, 1.0) * total)
            delta = float(rng.choice([-1e-3, 0.0, 1e-9, 1e-6, 1e-3, 2e-3, 0.05]))
            centre = (total + radius + rc + delta + float(rng.choice([0, 1e-9, 2e-9]))) * u
            extra.append(Circle(tuple(centre.tolist()), rc, "edge_circle"))
        elif kind == "huge_vertex":
            # a thin triangle 1e3 m across, one vertex near the arm's reach, the rest far away
            near = (float(rng.uniform(0.8, 1.05)) * total + radius) * u
            span = float(rng.uniform(500, 3000))
            w = np.array([-u[1], u[0]])
            far1 = near + span * u + rng.uniform(5, 50) * w
            far2 = near + span * u - rng.uniform(5, 50) * w
            extra.append(PolygonObstacle(tuple(map(tuple, np.array([near, far1, far2]).tolist())), (), "huge"))
        elif kind == "ring":
            inner = float(rng.uniform(swept_reach + radius + 0.01, max(swept_reach + radius + 0.02, 1.3 * total)))
            width = float(rng.uniform(0.01, 2.0) * total)
            centre = rng.normal(0, 0.003, 2) if rng.random() < 0.5 else np.zeros(2)
            extra.append(_ring_polygon(centre, inner, inner + width, int(rng.choice([16, 64, 512, 3000]))))
        elif kind == "clutter":
            for _ in range(int(rng.integers(3, 12))):
                a = rng.uniform(-math.pi, math.pi)
                d = float(rng.uniform(1.5, 20) * total)
                extra.append(_star_polygon(rng, d * np.array([math.cos(a), math.sin(a)]),
                                           float(rng.uniform(0.1, 0.45) * d), int(rng.choice([8, 256, 2048]))))
        else:
            d = float(rng.uniform(0.9, 1.4) * total + radius)
            size = float(rng.uniform(0.05, 0.4) * total)
            extra.append(_star_polygon(rng, (d + size) * u, size, int(rng.choice([6000, 12000, 24000]))))
    kept = []
    for obstacle in extra:
        if _keeps_witness(Scene(arm, tuple(kept) + scene.obstacles), query, motion, obstacle):
            kept.append(obstacle)
    if not kept:
        return None
    scene = Scene(arm, scene.obstacles + tuple(kept))
    if not check_trajectory(scene, query, motion):
        return None
    tags = "-".join(sorted({o.name for o in kept}))
    return Scenario(f"far_edge_{n}r_{seed}_{tags}", scene, query, expect="feasible"), motion


# ---- long_arm ---------------------------------------------------------------------------------
def _scaled(scenario, s):
    sc, q = scenario.scene, scenario.query
    obstacles = []
    for o in sc.obstacles:
        if isinstance(o, Circle):
            obstacles.append(Circle((o.center[0] * s, o.center[1] * s), o.radius * s))
        else:
            obstacles.append(PolygonObstacle(tuple((x * s, y * s) for x, y in o.shell),
                                             tuple(tuple((x * s, y * s) for x, y in h) for h in o.holes)))
    arm = Arm(tuple(v * s for v in sc.arm.link_lengths), link_radius=sc.arm.link_radius * s,
              joint_limits=sc.arm.joint_limits)
    return Scenario(f"{scenario.name}_x{s:g}", Scene(arm, tuple(obstacles)),
                    Query(q.start, (q.goal[0] * s, q.goal[1] * s), q.goal_tolerance * s))


def long_arm(seed: int):
    rng = np.random.default_rng(30_000 + seed)
    n = int(rng.integers(2, 5))
    s = float(rng.choice([10.0, 100.0, 500.0, 2000.0]))
    made = harness.witness_scene(40_000 + seed, n, radius=float(rng.choice([0.0, 0.02, 0.1])),
                                 limits=str(rng.choice(["none", "some", "tight"])), obstacles=6, pieces=2)
    if made is None:
        return None
    base, motion = made
    scenario = _scaled(base, s)
    if seed % 3 == 0:
        # straighten the witness's last configuration: the goal just beyond the reach, by a
        # share of the tolerance, on the straight arm's ray (witness: the motion to the straight arm)
        end = motion[-1].copy()
        straight = end.copy()
        straight[1:] = 0.0
        tail = harness._dense(np.array([end, straight]), 0.01)[1:]
        full = np.vstack([motion, tail])
        arm = scenario.scene.arm
        if any(l is not None and not (l[0] <= v <= l[1]) for l, v in zip(arm.joint_limits, straight)):
            return None
        tip = joint_positions(arm.link_lengths, straight)[-1]
        tol = scenario.query.goal_tolerance
        share = float(rng.uniform(0.1, 0.9))
        goal = tip / np.linalg.norm(tip) * (arm.total_length + share * tol)
        query = Query(scenario.query.start, tuple(map(float, goal)), tol)
        if not check_trajectory(scenario.scene, query, full):
            return None
        return Scenario(scenario.name + "_beyond", scenario.scene, query, expect="feasible"), full
    if not check_trajectory(scenario.scene, scenario.query, motion):
        return None
    return scenario, motion


# ---- far_graze --------------------------------------------------------------------------------
def far_graze(seed: int):
    rng = np.random.default_rng(50_000 + seed)
    n = int(rng.integers(2, 5))
    made = harness.witness_scene(60_000 + seed, n, radius=float(rng.choice([0.0, 0.05])), obstacles=3, pieces=1,
                                 turn=1.0)
    if made is None:
        return None
    scenario, motion = made
    scene, query = scenario.scene, scenario.query
    arm = scene.arm
    # a long polygon: a far vertex pair (1e3-1e4 m away), its near edge's line set beside the swept links
    angle = rng.uniform(-math.pi, math.pi)
    normal = np.array([math.cos(angle), math.sin(angle)])
    along = np.array([-normal[1], normal[0]])
    # the motion's extreme along the normal, refined around its sampled maximum (1e-6 rad
    # steps: the arm bulges less than ~1e-11 m between them)
    reach_along = (joint_positions(arm.link_lengths, motion) @ normal).max(axis=1)
    i = int(reach_along.argmax())
    around = harness._dense(motion[max(0, i - 1):i + 2], 1e-6)
    extent = float((joint_positions(arm.link_lengths, around) @ normal).max())
    gap = float(10 ** rng.uniform(-8, -5)) + arm.link_radius
    # the sampled motion's sweep between samples: keep the witness's own slack
    offset = extent + gap
    length = float(rng.uniform(1e3, 9e3))
    shift = float(rng.uniform(-0.5, 0.5) * length)
    a = offset * normal + (shift - length / 2) * along
    b = offset * normal + (shift + length / 2) * along
    depth = float(rng.uniform(1, 100))
    shell = np.array([a, b, b + depth * normal, a + depth * normal])
    if np.abs(shell).max() > 9.9e3:
        return None
    obstacle = PolygonObstacle(tuple(map(tuple, shell.tolist())), (), "far_edge")
    trial = Scene(arm, scene.obstacles + (obstacle,))
    if not check_trajectory(trial, query, motion):
        return None
    return Scenario(f"far_graze_{n}r_{seed}", trial, query, expect="feasible"), motion


# ---- numba_off ---------------------------------------------------------------------------------
CHILD = r"""
import json, sys
from fibration_ros.search import search_checker
from fibration_ros.planner import FibrationPlanner
from fibration_ros.core.scenario_file import load_scenario
import numpy as np
out = []
for path in {paths!r}:
    sc = load_scenario(path)
    r = FibrationPlanner(sc.scene).plan(sc.query, time_budget={budget!r})
    out.append(dict(path=path, status=r.status.value,
                    reason=(r.certificate.reason.value if r.certificate is not None else None),
                    positions=(np.asarray(r.trajectory.positions).tolist() if r.trajectory is not None else None)))
print("NUMBA_COMPILED", search_checker.prepare().compiled)
print("RESULT" + json.dumps(out))
"""


def numba_off_batch(scenes, budget, counts, wrong):
    from fibration_ros.core.result import Status
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "numba.py").write_text("raise ImportError('numba blocked by attack_budgets')\n")
        paths = []
        for i, (scenario, _) in enumerate(scenes):
            path = Path(tmp) / f"s{i}.yaml"
            path.write_text(harness.scenario_yaml(scenario))
            paths.append(str(path))
        code = CHILD.format(paths=paths, budget=budget)
        env = dict(os.environ, PYTHONPATH=f"{tmp}:{HERE.parent.parent}")
        child = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                               timeout=60 + 10 * budget * len(paths))
        lines = child.stdout.splitlines()
        compiled = [l for l in lines if l.startswith("NUMBA_COMPILED")]
        result_line = [l for l in lines if l.startswith("RESULT")]
        if not result_line:
            raise RuntimeError(f"child failed: {child.stderr[-2000:]}")
        if compiled and compiled[0].split()[-1] != "False":
            raise RuntimeError("numba was not blocked in the child")
        without = json.loads(result_line[0][len("RESULT"):])
    for (scenario, witness), other in zip(scenes, without):
        counts["draws"] += 1
        mine = plan(scenario, budget)
        counts[mine.status.value] += 1
        counts[f"no_numba_{other['status']}"] += 1
        problems = []
        p = referee(scenario, mine, witness)
        if p:
            problems.append(f"with numba: {p}")

        class _Result:   # the child's answer, refereed the same way
            pass
        if other["status"] == "feasible":
            from fibration_ros.core.result import Trajectory
            names = scenario.scene.arm.joint_names
            traj = Trajectory.timed(names, np.asarray(other["positions"]), 1.0, None)
            res = _Result()
            res.status, res.trajectory = Status.FEASIBLE, traj
            p = referee(scenario, res, witness)
            if p:
                problems.append(f"without numba: {p}")
        elif other["status"] == "infeasible" and witness is not None:
            problems.append(f"without numba: infeasible ({other['reason']}) but a witness passes the independent checker")
        if {mine.status.value, other["status"]} == {"feasible", "infeasible"}:
            problems.append(f"with numba {mine.status.value}, without {other['status']}")
        if mine.status.value != other["status"]:
            counts["disagree"] += 1
            print(f"  disagree {scenario.name}: numba {mine.status.value}, numpy {other['status']}", flush=True)
        if problems:
            counts["wrong"] += 1
            wrong.append(f"{scenario.name}: {'; '.join(problems)}")
            save(scenario, "; ".join(problems), witness)


# ---- driver -----------------------------------------------------------------------------------
def save(scenario, problem, witness=None):
    OUT.mkdir(exist_ok=True)
    (OUT / f"{scenario.name}.yaml").write_text(harness.scenario_yaml(scenario, problem))
    if witness is not None:
        np.save(OUT / f"{scenario.name}_witness.npy", witness)


CLASSES = {"float_goal": float_goal, "far_edge": far_edge, "long_arm": long_arm, "far_graze": far_graze}


def main(argv=None):
    parser = argparse.ArgumentParser()
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--count", type=int, default=12)
    parser.add_argument("--budget", type=float, default=1.0)
    parser.add_argument("--only", default="")
    parser.add_argument("--save", action="store_true", help="write wrong answers' scenes to float_goal/")
    args = parser.parse_args(argv)
    all_wrong = []
    for name in [*CLASSES, "numba_off"]:
        if args.only and args.only != name:
            continue
        counts = collections.Counter()
        wrong = []
        began = time.perf_counter()
        if name == "numba_off":
            scenes, seed = [], args.seed
            # quick generators: witness scenes (a free path known) and random scenes (none known)
            makers = [lambda s: harness.witness_scene(70_000 + s, 2 + s % 4, limits=("none", "some")[s % 2]),
                      lambda s: (lambda r: None if r is None else (r, None))(
                          harness.random_scene(80_000 + s, 2 + s % 4, limits=("none", "some")[s % 2]))]
            while len(scenes) < args.count and seed < args.seed + 20 * args.count:
                made = makers[seed % len(makers)](seed)
                seed += 1
                if made is not None:
                    scenes.append(made)
            numba_off_batch(scenes, args.budget, counts, wrong)
        else:
            make = CLASSES[name]
            seed = args.seed
            while counts["draws"] < args.count and seed < args.seed + 50 * args.count:
                try:
                    made = make(seed)
                except Exception:   # noqa: BLE001  a generator's failure skips the seed
                    traceback.print_exc()
                    made = None
                seed += 1
                if made is None:
                    continue
                scenario, witness = made
                counts["draws"] += 1
                t0 = time.perf_counter()
                try:
                    result = plan(scenario, args.budget)
                except Exception as error:  # noqa: BLE001
                    counts["crash"] += 1
                    wrong.append(f"{scenario.name}: crash {error!r}")
                    if args.save:
                        save(scenario, f"crash {error!r}", witness)
                    continue
                seconds = time.perf_counter() - t0
                counts[result.status.value] += 1
                if seconds > 2 * args.budget + 1:
                    counts["overrun"] += 1
                problem = referee(scenario, result, witness)
                tag = result.certificate.reason.value if result.status.value == "infeasible" else \
                    (result.unknown_reason.value if getattr(result, "unknown_reason", None) else "")
                print(f"  {scenario.name:34s} {result.status.value:10s} {tag:26s} {seconds:5.2f}s"
                      f"{'  WRONG ' + problem if problem else ''}", flush=True)
                if problem:
                    counts["wrong"] += 1
                    wrong.append(f"{scenario.name}: {problem}")
                    if args.save:
                        save(scenario, problem, witness)
        counts["seconds"] = round(time.perf_counter() - began, 1)
        for w in wrong:
            print(f"WRONG [{name}] {w}", flush=True)
        summary = {k: counts.get(k, 0) for k in ("draws", "feasible", "infeasible", "unknown", "wrong")}
        print(name, summary, dict(sorted((k, v) for k, v in counts.items() if k not in summary)), flush=True)
        all_wrong += wrong
    print("TOTAL wrong", len(all_wrong))
    return all_wrong


if __name__ == "__main__":
    main()
