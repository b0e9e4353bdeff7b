"""The pose and joint-configuration goals against referees that share none of the
planner's code.

PYTHONPATH=$PWD nice -n 19 .venv/bin/python test/adversarial/attack_goal_kinds.py [--seed 0] [--count 12]
    [--budget 1.0] [--only CLASS] [--rules] [--save]

Every class builds a witness: a motion checked by the independent checker (collisions) whose
final configuration satisfies the goal EXACTLY (70-digit Decimal: the tip of the float angles by
exact forward kinematics, angle differences modulo the exact 2 pi, limited joints inside their
limits). So every problem is feasible by construction, and

- an ``infeasible`` answer is wrong (the witness refutes its certificate);
- a ``feasible`` answer is wrong when its trajectory fails the independent checker or the limits,
  or its final configuration misses the goal exactly.

Classes:
- joint_edge:    witness scenes (harness.witness_scene: obstacles a hair from the swept links)
                 with a joint goal whose box holds the witness's end only at its edge (the target
                 pushed (1 - 1e-9) t away from the end on every joint, random signs), so most of the
                 box may collide or lie in another cell / bin / component.
- joint_limits:  the same with limits drawn tight around the motion: the end on a limit and the
                 target beyond it (the box partly outside the limits), limits near +-pi and
                 wider than 2 pi.
- joint_wrap:    continuous joints whose target is the end plus 2 pi k (k = +-1, +-3), targets
                 near +-pi (the end rotated so a joint sits at pi - 1e-12), tolerances from 1e-6
                 to 3 rad.
- pose_edge:     pose goals from the witness's end: the tip pushed (1 - 1e-9) t away, theta
                 pushed (1 - 1e-9) a away (a from 1e-6 to 4 rad, i.e. also >= pi), theta plus 2 pi k,
                 theta near +-pi; thick links; with and without limits.
- pose_wrist:    n >= 3 pose goals with a large orientation tolerance (1 .. 6 rad), so the wrist
                 disk t + l_n min(a, 2) is large and partly inside obstacles.
- joint_snapped / pose_snapped: witness scenes with lengths on lattice multiples and every link
                 on a fiber-bin edge (harness ``snapped``), gaps 1e-6..1e-4 m, tolerances down to
                 1e-12 rad / 1e-9 m: goal boxes on cell and bin edges.
- corner:        posts (circles) centred on the arm at the goal box's far corners / at the pose's
                 nominal last link, sized to clear the witness sweep by 1e-5..1e-3 m: the target
                 configuration (or nominal pose) collides, the witness end on the box's edge is
                 free (goal_in_collision / goal_last_link_blocked must need the WHOLE box).
- oracle_3r / oracle_2r: random scenes (harness.random_scene, no limits) with joint and pose
                 goals around a random certainly-free cell; an infeasible answer is refereed by a
                 path of the torus oracle's certainly-free cells (64^3, 256^2) into a cell whose
                 centre satisfies the goal, re-checked by the independent checker and the exact
                 goal test. Unknown answers with such a path are counted (completeness only).

``--rules``: the rules_* classes instead: each witness class's problems (and ``rules_tight``:
3-6R, 30 obstacles, gaps 1e-4..1e-3 m, long motions, limits, snapped) through every proof rule
directly (stage 0, the base stage, each stage of the default chain and of the next finer chain
restricted to it), so a rule is refereed even where the search finds the path first. Any
certificate is wrong (the witness exists).

Prints per class: draws, feasible, infeasible, unknown, wrong. Wrong answers are written as YAML
scenes (pose / joint goals) to test/adversarial/goal_kinds/ with the witness motion beside them.
"""
from __future__ import annotations

import argparse
import collections
import math
import sys
import time
import traceback
from decimal import Decimal as D, getcontext
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath
from adversarial import harness  # noqa: E402
from adversarial.attack_start_contact import true_points  # noqa: E402  (70-digit Decimal forward kinematics)
from oracles.independent_checker import check_trajectory, joint_positions  # noqa: E402
from fibration_ros.core.scenario_file import Scenario  # noqa: E402
from fibration_ros.core.scene import Arm, Circle, Query, Scene  # noqa: E402

getcontext().prec = 80
OUT = HERE / "goal_kinds"
PI = D("3.14159265358979323846264338327950288419716939937510582097494459230781640628620899")
TWO_PI = 2 * PI


# ---- exact referees ---------------------------------------------------------------------------
def _wrapped_abs(x: D) -> D:
    """|x| modulo 2 pi into [0, pi], exactly (to ~1e-75)."""
    k = (x / TWO_PI).to_integral_value()
    r = x - k * TWO_PI
    while r > PI:
        r -= TWO_PI
    while r < -PI:
        r += TWO_PI
    return abs(r)


def goal_miss(arm: Arm, query: Query, q) -> str | None:
    """None when the float configuration q satisfies the goal exactly, else how it misses."""
    q = [float(v) for v in q]
    for i, (v, limit) in enumerate(zip(q, arm.joint_limits)):
        if limit is not None and not (D(limit[0]) <= D(v) <= D(limit[1])):
            return f"joint {i + 1} = {v!r} outside its limits {limit}"
    if query.kind == "joints":
        tol = D(float(query.goal_joint_tolerance))
        for i, (v, target) in enumerate(zip(q, query.goal_joints)):
            diff = D(v) - D(float(target))
            d = abs(diff) if arm.joint_limits[i] is not None else _wrapped_abs(diff)
            if d > tol:
                return f"joint {i + 1}: |q - target| = {d:.6e} exceeds the tolerance by {float(d - tol):.3g} rad"
        return None
    x, y = true_points(arm.link_lengths, q)[-1]
    dx, dy = x - D(float(query.goal[0])), y - D(float(query.goal[1]))
    excess = (dx * dx + dy * dy).sqrt() - D(float(query.goal_tolerance))
    if excess > 0:
        return f"true tip misses the goal disk by {float(excess):.3g} m"
    if query.kind == "pose":
        angle = _wrapped_abs(sum(D(v) for v in q) - D(float(query.goal_theta)))
        over = angle - D(float(query.goal_orientation_tolerance))
        if over > 0:
            return f"last link's true angle misses theta by {float(over):.3g} rad beyond the tolerance"
    return None


def collision_query(query: Query, final) -> Query:
    """A point query the independent checker can read (it checks a point goal only): the final
    tip as the goal with a wide tolerance; the goal itself is refereed by ``goal_miss``."""
    return Query(tuple(query.start), (0.0, 0.0), 1e6)


def referee(scenario: Scenario, result, witness) -> str | None:
    """A wrong answer in words, or None (an infeasible answer is wrong only beside a witness)."""
    status = result.status.value
    arm, query = scenario.scene.arm, scenario.query
    if status == "feasible":
        trajectory = result.trajectory
        if trajectory is None:
            return "feasible without a trajectory"
        q = np.asarray(trajectory.positions, dtype=float)
        shadow = Scenario(scenario.name, scenario.scene, collision_query(query, q[-1]))
        wrong = harness.check_feasible(shadow, result)
        if wrong:
            return f"feasible but {wrong}"
        miss = goal_miss(arm, query, q[-1])
        if miss:
            return f"feasible but the final configuration {q[-1].tolist()} misses the goal exactly: {miss}"
        return None
    if status == "infeasible" and witness is not None:
        certificate = result.certificate
        return (f"infeasible ({certificate.reason.value}, stage {certificate.stage}: {certificate.explanation}) "
                f"but a witness motion of {len(witness)} points passes the independent checker and ends "
                f"exactly inside the goal")
    return None


def witness_ok(scenario: Scenario, motion) -> bool:
    arm = scenario.scene.arm
    shadow = collision_query(scenario.query, motion[-1])
    if not check_trajectory(scenario.scene, shadow, motion):
        return False
    lower, upper = arm.lower, arm.upper
    if np.any(motion < lower) or np.any(motion > upper):
        return False
    return goal_miss(arm, scenario.query, motion[-1]) is None


# ---- scenario files ---------------------------------------------------------------------------
def scenario_yaml(scenario: Scenario, description: str) -> str:
    import yaml
    arm, query = scenario.scene.arm, scenario.query
    obstacles = []
    for o in scenario.scene.obstacles:
        if isinstance(o, Circle):
            obstacles.append({"circle": {"center": [float(v) for v in o.center], "radius": float(o.radius)}})
        else:
            entry = {"polygon": [[float(x), float(y)] for x, y in o.shell]}
            if o.holes:
                entry["holes"] = [[[float(x), float(y)] for x, y in h] for h in o.holes]
            obstacles.append(entry)
    data = {"name": scenario.name, "description": description, "expect": "feasible",
            "robot": {"link_lengths": [float(v) for v in arm.link_lengths], "link_radius": float(arm.link_radius),
                      "joint_limits": [None if l is None else [float(l[0]), float(l[1])] for l in arm.joint_limits]},
            "obstacles": obstacles, "start": [float(v) for v in query.start]}
    if query.kind == "joints":
        data["goal_joints"] = [float(v) for v in query.goal_joints]
        data["goal_joint_tolerance"] = float(query.goal_joint_tolerance)
    else:
        data["goal"] = {"x": float(query.goal[0]), "y": float(query.goal[1]), "theta": float(query.goal_theta)}
        data["goal_tolerance"] = float(query.goal_tolerance)
        data["goal_orientation_tolerance"] = float(query.goal_orientation_tolerance)
    return yaml.safe_dump(data, sort_keys=False)


# ---- generators -------------------------------------------------------------------------------
def _base(seed: int, n: int, limits: str, radius=None):
    made = harness.witness_scene(70_000 + seed, n, radius=radius, limits=limits, obstacles=8, pieces=2, turn=1.3)
    if made is None:
        return None
    return made


def _with_query(scenario, query, name):
    return Scenario(name, scenario.scene, query, expect="feasible")


def _joint_target(rng, arm, end, tol, beyond_limits: bool):
    """A target whose box holds ``end`` near its edge (the end (1 - 1e-9) t from the target on
    every joint); with ``beyond_limits`` a limited joint sitting on a limit gets its target
    beyond the limit."""
    sign = rng.choice([-1.0, 1.0], size=arm.n)
    target = np.array(end, dtype=float)
    for j in range(arm.n):
        limit = arm.joint_limits[j]
        push = sign[j]
        if beyond_limits and limit is not None:
            # the target on the side of the nearer limit, outside it when the end is on it
            push = 1.0 if (limit[1] - end[j]) < (end[j] - limit[0]) else -1.0
        target[j] = end[j] + push * tol * (1 - 1e-9) * float(rng.choice([1.0, 1.0, 0.5, 1e-3]))
    return target


def joint_edge(seed: int):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 5))
    made = _base(seed, n, "none")
    if made is None:
        return None
    scenario, motion = made
    tol = float(rng.choice([1e-6, 1e-3, 0.01, 0.05, 0.3]))
    target = _joint_target(rng, scenario.scene.arm, motion[-1], tol, False)
    s = _with_query(scenario, Query.joints(scenario.query.start, tuple(map(float, target)), tol),
                    f"joint_edge_{n}r_{seed}")
    return (s, motion) if witness_ok(s, motion) else None


def joint_limits(seed: int):
    rng = np.random.default_rng(1000 + seed)
    n = int(rng.integers(2, 5))
    made = _base(1000 + seed, n, str(rng.choice(["some", "all"])))
    if made is None:
        return None
    scenario, motion = made
    arm = scenario.scene.arm
    # snap the end onto the limits it is near: the witness already ends inside them
    tol = float(rng.choice([1e-6, 1e-3, 0.01, 0.05, 0.3]))
    target = _joint_target(rng, arm, motion[-1], tol, True)
    s = _with_query(scenario, Query.joints(scenario.query.start, tuple(map(float, target)), tol),
                    f"joint_limits_{n}r_{seed}")
    return (s, motion) if witness_ok(s, motion) else None


def joint_wrap(seed: int):
    rng = np.random.default_rng(2000 + seed)
    n = int(rng.integers(2, 5))
    made = _base(2000 + seed, n, "none")
    if made is None:
        return None
    scenario, motion = made
    end = motion[-1]
    tol = float(rng.choice([1e-6, 1e-3, 0.01, 0.2, 1.0, 3.0]))
    target = _joint_target(rng, scenario.scene.arm, end, tol, False)
    for j in range(n):
        choice = rng.random()
        if choice < 0.4:
            target[j] += 2 * math.pi * float(rng.choice([-3, -1, 1, 3]))
        elif choice < 0.7:
            # target at +-pi exactly (float), the end within t of it across the seam
            wrapped = (end[j] + math.pi) % (2 * math.pi) - math.pi
            side = math.pi if wrapped > 0 else -math.pi
            if abs(wrapped - side) < tol * (1 - 1e-9):
                target[j] = -side
    s = _with_query(scenario, Query.joints(scenario.query.start, tuple(map(float, target)), tol),
                    f"joint_wrap_{n}r_{seed}")
    return (s, motion) if witness_ok(s, motion) else None


def _pose_query(rng, arm, start, end, t, a):
    tip = joint_positions(arm.link_lengths, end)[-1]
    direction = rng.uniform(-math.pi, math.pi)
    push = t * (1 - 1e-9) * float(rng.choice([1.0, 0.5, 0.0]))
    goal = tip + push * np.array([math.cos(direction), math.sin(direction)])
    phi = float(np.sum(end))
    theta = phi + float(rng.choice([-1.0, 1.0])) * a * (1 - 1e-9) * float(rng.choice([1.0, 0.5, 0.0]))
    k = rng.random()
    if k < 0.3:
        theta += 2 * math.pi * float(rng.choice([-2, -1, 1, 2]))
    elif k < 0.6:
        theta = (theta + math.pi) % (2 * math.pi) - math.pi
    return Query.pose(start, float(goal[0]), float(goal[1]), theta, t, a)


def pose_edge(seed: int):
    rng = np.random.default_rng(3000 + seed)
    n = int(rng.integers(2, 6))
    made = _base(3000 + seed, n, str(rng.choice(["none", "some"])),
                 radius=float(rng.choice([0.0, 0.02, 0.1])))
    if made is None:
        return None
    scenario, motion = made
    t = float(rng.choice([1e-6, 1e-3, 0.02, 0.1]))
    a = float(rng.choice([1e-6, 1e-3, 0.02, 0.5, 2.5, math.pi, 4.0]))
    query = _pose_query(rng, scenario.scene.arm, scenario.query.start, motion[-1], t, a)
    s = _with_query(scenario, query, f"pose_edge_{n}r_{seed}")
    return (s, motion) if witness_ok(s, motion) else None


def pose_wrist(seed: int):
    rng = np.random.default_rng(4000 + seed)
    n = int(rng.integers(3, 6))
    made = _base(4000 + seed, n, "none", radius=float(rng.choice([0.0, 0.05])))
    if made is None:
        return None
    scenario, motion = made
    t = float(rng.choice([0.01, 0.05]))
    a = float(rng.choice([1.0, 1.9, 2.0, 2.1, 3.0, math.pi, 6.0]))
    query = _pose_query(rng, scenario.scene.arm, scenario.query.start, motion[-1], t, a)
    s = _with_query(scenario, query, f"pose_wrist_{n}r_{seed}")
    return (s, motion) if witness_ok(s, motion) else None


CLASSES = {"joint_edge": joint_edge, "joint_limits": joint_limits, "joint_wrap": joint_wrap,
           "pose_edge": pose_edge, "pose_wrist": pose_wrist}


def plan(scenario, budget):
    from fibration_ros.planner import FibrationPlanner
    return FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=budget)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--count", type=int, default=12)
    parser.add_argument("--budget", type=float, default=1.0)
    parser.add_argument("--only", default="")
    parser.add_argument("--save", action="store_true", help="write wrong answers to goal_kinds/")
    parser.add_argument("--rules", action="store_true", help="run the proof rules directly (rules_* classes)")
    args = parser.parse_args(argv)
    OUT.mkdir(exist_ok=True)
    if args.rules:
        return 1 if rules_main(args) else 0
    total_wrong = 0
    for name, make in CLASSES.items():
        if args.only and args.only not in name:
            continue
        counts = collections.Counter()
        began = time.perf_counter()
        seed, tries = args.seed, 0
        while counts["draws"] < args.count and tries < 20 * args.count:
            tries += 1
            made = make(seed)
            seed += 1
            if made is None:
                continue
            scenario, witness = made
            counts["draws"] += 1
            try:
                result = plan(scenario, args.budget)
            except Exception:
                counts["crash"] += 1
                print(f"CRASH {scenario.name}\n{traceback.format_exc()}", flush=True)
                continue
            counts[result.status.value] += 1
            if witness is None and result.status.value == "infeasible":
                witness = oracle_witness(scenario)
                if witness is not None and not witness_ok(scenario, witness):
                    counts["oracle_witness_failed"] += 1
                    witness = None
            if witness is None and result.status.value == "unknown" and scenario.name.startswith("oracle"):
                counts["unknown_with_oracle_path"] += oracle_witness(scenario) is not None
            wrong = referee(scenario, result, witness) if (witness is not None or result.status.value == "feasible") else None
            if wrong:
                counts["wrong"] += 1
                total_wrong += 1
                print(f"WRONG {scenario.name}: {wrong}", flush=True)
                if args.save:
                    (OUT / f"{scenario.name}.yaml").write_text(scenario_yaml(scenario, wrong))
                    np.save(OUT / f"{scenario.name}_witness.npy", witness)
        counts["seconds"] = round(time.perf_counter() - began, 1)
        print(name, {k: counts[k] for k in ("draws", "feasible", "infeasible", "unknown", "wrong", "crash", "oracle_witness_failed", "unknown_with_oracle_path", "seconds")},
              flush=True)
    return 1 if total_wrong else 0



# ---- oracle_3r: random 3R scenes refereed by the whole-torus grid -----------------------------
ORACLE_CELLS = 64


def _oracle_free(scene: Scene, N: int) -> np.ndarray:
    """(N, N, N) bool: certainly free cells of the torus oracle (its own geometry)."""
    from oracles import torus_oracle
    shadow = Scenario("oracle", scene, Query((0.0,) * scene.arm.n, (0.0, 0.0), 0.01))
    status = torus_oracle._cell_status(shadow, N)
    return ((status & torus_oracle.FREE) != 0).reshape((N,) * scene.arm.n)


def _centres_reaching(arm: Arm, query: Query, N: int) -> np.ndarray:
    """(N,)*n bool: cells whose CENTRE satisfies the goal with a 1e-7 margin (float numpy)."""
    h = math.pi / N
    centres = -math.pi + (np.arange(N) + 0.5) * 2 * h
    grids = np.meshgrid(*([centres] * arm.n), indexing="ij")
    q = np.stack([g.ravel() for g in grids], axis=1)
    if query.kind == "joints":
        d = np.abs((q - np.asarray(query.goal_joints) + math.pi) % (2 * math.pi) - math.pi)
        ok = (d <= query.goal_joint_tolerance - 1e-7).all(axis=1)
    else:
        phi = np.cumsum(q, axis=1)
        lengths = np.asarray(arm.link_lengths)
        tip = np.stack([(lengths * np.cos(phi)).sum(1), (lengths * np.sin(phi)).sum(1)], axis=1)
        ok = np.hypot(*(tip - np.asarray(query.goal)).T) <= query.goal_tolerance - 1e-7
        angle = np.abs((phi[:, -1] - query.goal_theta + math.pi) % (2 * math.pi) - math.pi)
        ok &= angle <= query.goal_orientation_tolerance - 1e-7
    return ok.reshape((N,) * arm.n)


def _cell_of(q, N):
    return tuple(int(((v + math.pi) % (2 * math.pi)) // (2 * math.pi / N)) % N for v in q)


def oracle_witness(scenario: Scenario, N: int | None = None):
    """A motion start -> centre -> neighbouring centres (certainly free cells, wrap-around) -> a
    cell centre satisfying the goal, or None; re-checked by the referees before use."""
    import collections as _c
    arm = scenario.scene.arm
    N = N or (256 if arm.n == 2 else ORACLE_CELLS)
    free = _oracle_free(scenario.scene, N)
    goal = _centres_reaching(arm, scenario.query, N) & free
    start = _cell_of(scenario.query.start, N)
    if not free[start] or not goal.any():
        return None
    parent = {start: None}
    queue = _c.deque([start])
    found = None
    while queue:
        cell = queue.popleft()
        if goal[cell]:
            found = cell
            break
        for axis in range(arm.n):
            for step in (-1, 1):
                other = list(cell)
                other[axis] = (other[axis] + step) % N
                other = tuple(other)
                if other not in parent and free[other]:
                    parent[other] = (cell, axis, step)
                    queue.append(other)
    if found is None:
        return None
    chain = []
    cell = found
    while parent[cell] is not None:
        prev, axis, step = parent[cell]
        chain.append((axis, step))
        cell = prev
    chain.reverse()
    h2 = 2 * math.pi / N
    q0 = np.asarray(scenario.query.start, dtype=float)
    centre = np.array([-math.pi + (c + 0.5) * h2 for c in start])
    # the start's cell centre as the unwrapped value nearest the start
    centre = q0 + ((centre - q0 + math.pi) % (2 * math.pi) - math.pi)
    points = [q0, centre.copy()]
    for axis, step in chain:
        centre[axis] += step * h2
        points.append(centre.copy())
    dense = [points[0]]
    for a, b in zip(points[:-1], points[1:]):
        count = max(1, int(math.ceil(np.abs(b - a).max() / 0.01)))
        for i in range(1, count + 1):
            dense.append(a + (b - a) * (i / count))
    return np.asarray(dense)


def oracle_2r(seed: int):
    return oracle_3r(seed, n=2)


def oracle_3r(seed: int, n: int = 3):
    rng = np.random.default_rng(5000 + seed + 100_000 * (3 - n))
    scenario = harness.random_scene(5000 + seed + 100_000 * (3 - n), n, near_base=bool(seed % 3 == 0))
    if scenario is None:
        return None
    arm = scenario.scene.arm
    free = _oracle_free(scenario.scene, ORACLE_CELLS)
    for _ in range(50):
        q = rng.uniform(-math.pi, math.pi, n)
        if free[_cell_of(q, ORACLE_CELLS)]:
            break
    else:
        return None
    if rng.random() < 0.5:
        tol = float(rng.choice([0.06, 0.1, 0.2, 0.5]))
        target = q + rng.choice([-1.0, 1.0], n) * tol * 0.9 + 2 * math.pi * rng.integers(-1, 2, n)
        query = Query.joints(scenario.query.start, tuple(map(float, target)), tol)
    else:
        t = float(rng.choice([0.05, 0.1, 0.2]))
        a = float(rng.choice([0.1, 0.3, 1.0, 2.5, 4.0]))
        query = _pose_query(rng, arm, scenario.query.start, q, t * 0.9 / (1 - 1e-9), a * 0.9 / (1 - 1e-9))
        query = Query.pose(query.start, *query.goal, query.goal_theta, t, a)
    s = Scenario(f"oracle_{n}r_{query.kind}_{seed}", scenario.scene, query)
    return s, None


CLASSES["oracle_3r"] = oracle_3r
CLASSES["oracle_2r"] = oracle_2r


# ---- snapped: ends on lattice lines and fiber-bin edges, hair gaps, tiny tolerances ------------
def _snapped(seed: int, n: int, limits: str):
    made = harness.witness_scene(80_000 + seed, n, limits=limits, obstacles=10, pieces=1, turn=1.0,
                                 gap=(1e-6, 1e-4), snapped=True)
    return made


def joint_snapped(seed: int):
    rng = np.random.default_rng(6000 + seed)
    n = int(rng.integers(2, 5))
    made = _snapped(6000 + seed, n, str(rng.choice(["none", "some"])))
    if made is None:
        return None
    scenario, motion = made
    tol = float(rng.choice([1e-12, 1e-9, 1e-6, 1e-3]))
    target = _joint_target(rng, scenario.scene.arm, motion[-1], tol, bool(rng.random() < 0.5))
    if rng.random() < 0.3:
        target = np.array(motion[-1])
    s = _with_query(scenario, Query.joints(scenario.query.start, tuple(map(float, target)), tol),
                    f"joint_snapped_{n}r_{seed}")
    return (s, motion) if witness_ok(s, motion) else None


def pose_snapped(seed: int):
    rng = np.random.default_rng(7000 + seed)
    n = int(rng.integers(2, 5))
    made = _snapped(7000 + seed, n, str(rng.choice(["none", "some"])))
    if made is None:
        return None
    scenario, motion = made
    t = float(rng.choice([1e-9, 1e-6, 1e-3]))
    a = float(rng.choice([1e-9, 1e-6, 1e-3, 2.0, math.pi]))
    query = _pose_query(rng, scenario.scene.arm, scenario.query.start, motion[-1], t, a)
    s = _with_query(scenario, query, f"pose_snapped_{n}r_{seed}")
    return (s, motion) if witness_ok(s, motion) else None


CLASSES["joint_snapped"] = joint_snapped
CLASSES["pose_snapped"] = pose_snapped


# ---- rules: every proof rule run on witness problems, whatever the search does ----------------
def all_rule_certificates(scenario: Scenario):
    """Every certificate the planner's proof rules give for the problem (stage 0, the base
    stage, each stage of the default chain and of the chain one level finer restricted to it):
    the rules run directly, so a rule's claim is refereed even when the search would have found
    a path first. Returns [(where, certificate)]."""
    from fibration_ros.planner import FibrationPlanner
    from fibration_ros.planner import proof_rules
    from fibration_ros.planner.deadline import Budget, Deadline
    from fibration_ros.planner.query_run import QueryRun
    from fibration_ros.stages.chain import StageCache
    planner = FibrationPlanner(scenario.scene)
    context = planner._run_context()
    run = QueryRun(context, scenario.query, Deadline(Budget.starting_now(30.0)), (1.0, None), 0.05)
    start, target = run.start, run.target
    found = []
    float_clearance = context.validity.float_clearances(start)[0]
    c = proof_rules.stage_zero(context, run.query, start, float_clearance, target)
    if c:
        found.append(("stage_zero", c))
    c = proof_rules.base_component(context, run.query, start, run.stats, run.timings, target)
    if c:
        found.append(("base_component", c))
    resolution = context.resolution
    chain = context.stages.chain(resolution, start, run.stats)
    chains = [(resolution, chain)]
    finer = resolution.refined()
    if chain is not None and StageCache.nests(finer, resolution):
        for m in range(1, scenario.scene.arm.n + 1):
            chain.get(m, run.stats)
        chains.append((finer, context.stages.chain(finer, start, run.stats, within=chain)))
    for res, ch in chains:
        if ch is None:
            continue
        for m in range(1, scenario.scene.arm.n + 1):
            c = proof_rules.stage(scenario.scene, run.query, ch.get(m, run.stats), res, target)
            if c:
                found.append((f"stage {m} grid {res.base_grid}", c))
    return found


def _goal_at_end(rng, scenario, motion, kind, name):
    arm = scenario.scene.arm
    end = motion[-1]
    if kind == "joints":
        tol = float(rng.choice([1e-9, 1e-6, 1e-3, 0.02]))
        target = _joint_target(rng, arm, end, tol, bool(rng.random() < 0.5))
        query = Query.joints(scenario.query.start, tuple(map(float, target)), tol)
    else:
        t = float(rng.choice([1e-6, 1e-3, 0.02]))
        a = float(rng.choice([1e-6, 1e-3, 0.02, 1.0, 2.5, 4.0]))
        query = _pose_query(rng, arm, scenario.query.start, end, t, a)
    return _with_query(scenario, query, name)


def rules_tight(seed: int):
    rng = np.random.default_rng(9000 + seed)
    n = int(rng.integers(3, 7))
    kind = "joints" if seed % 2 == 0 else "pose"
    made = harness.witness_scene(90_000 + seed, n, radius=float(rng.choice([0.0, 0.05, 0.1])), obstacles=30,
                                 gap=(1e-4, 1e-3), turn=2.5, pieces=3,
                                 limits=str(rng.choice(["none", "some", "most"])),
                                 snapped=bool(rng.random() < 0.4))
    if made is None:
        return None
    scenario, motion = made
    s = _goal_at_end(rng, scenario, motion, kind, f"rules_tight_{kind}_{n}r_{seed}")
    return (s, motion) if witness_ok(s, motion) else None


RULE_CLASSES = {"rules_tight": rules_tight}


def rules_main(args) -> int:
    wrong_total = 0
    for name, make in RULE_CLASSES.items():
        if args.only and args.only not in name:
            continue
        counts = collections.Counter()
        began = time.perf_counter()
        seed, tries = args.seed, 0
        while counts["draws"] < args.count and tries < 20 * args.count:
            tries += 1
            made = make(seed)
            seed += 1
            if made is None:
                continue
            scenario, witness = made
            counts["draws"] += 1
            try:
                found = all_rule_certificates(scenario)
            except Exception:
                counts["crash"] += 1
                print(f"CRASH {scenario.name}\n{traceback.format_exc()}", flush=True)
                continue
            counts["certificates"] += len(found)
            if found:
                counts["wrong"] += 1
                wrong_total += 1
                where, c = found[0]
                wrong = (f"the proof rule at {where} claims infeasible ({c.reason.value}: {c.explanation}) but a "
                         f"witness motion of {len(witness)} points passes the independent checker and ends exactly "
                         f"inside the goal")
                print(f"WRONG {scenario.name}: {wrong}", flush=True)
                if args.save:
                    (OUT / f"{scenario.name}.yaml").write_text(scenario_yaml(scenario, wrong))
                    np.save(OUT / f"{scenario.name}_witness.npy", witness)
        counts["seconds"] = round(time.perf_counter() - began, 1)
        print(name, {k: counts[k] for k in ("draws", "certificates", "wrong", "crash", "seconds")}, flush=True)
    return wrong_total


def _posts_at(rng, scenario, motion, configurations, count=3):
    """Circles centred on points of the arm at ``configurations`` (the goal box's far side),
    sized to stay clear of the witness's swept links (dense sweep + its sampling bound + a gap
    of 1e-5..1e-3 m): the goal set is then mostly blocked, its free part holding the witness end."""
    import shapely
    arm = scenario.scene.arm
    lengths = np.asarray(arm.link_lengths)
    swept = harness._swept(lengths, motion)
    reach = lengths[::-1].cumsum()[::-1]
    sampling = float((np.abs(np.diff(motion, axis=0)) @ reach).max()) / 2 if len(motion) > 1 else 0.0
    obstacles = list(scenario.scene.obstacles)
    for q in configurations:
        points = joint_positions(lengths, q)
        for _ in range(count):
            k = int(rng.integers(0, arm.n))
            tau = float(rng.uniform(0.3, 1.0))
            centre = points[k] + tau * (points[k + 1] - points[k])
            clearance = harness._distance(swept, shapely.Point(centre))
            radius = clearance - arm.link_radius - sampling - float(10 ** rng.uniform(-5, -3))
            if radius > 1e-3:
                obstacles.append(Circle(tuple(map(float, centre)), float(radius), "post"))
    return Scenario(scenario.name, Scene(arm, tuple(obstacles)), scenario.query, expect="feasible")


def rules_corner(seed: int):
    """Witness scenes whose goal's far side is blocked by posts: a joint goal whose target
    (and the box's far corners) collide while the witness end, on the box's edge, is free; a
    pose goal whose nominal last link (theta) and tip are blocked while the end's last link,
    turned by almost the orientation tolerance and its tip almost t away, is free."""
    rng = np.random.default_rng(9500 + seed)
    n = int(rng.integers(2, 6))
    kind = "joints" if seed % 2 == 0 else "pose"
    made = harness.witness_scene(95_000 + seed, n, radius=float(rng.choice([0.0, 0.03, 0.1])), obstacles=12,
                                 gap=(1e-4, 1e-3), turn=1.5, pieces=2,
                                 limits=str(rng.choice(["none", "some", "most"])))
    if made is None:
        return None
    scenario, motion = made
    arm = scenario.scene.arm
    end = motion[-1]
    if kind == "joints":
        tol = float(rng.choice([0.02, 0.05, 0.1, 0.3]))
        target = _joint_target(rng, arm, end, tol, False)
        query = Query.joints(scenario.query.start, tuple(map(float, target)), tol)
        far = [target, 2 * target - end] + [target + tol * rng.choice([-1.0, 1.0], n) for _ in range(3)]
    else:
        t = float(rng.choice([0.02, 0.05, 0.1]))
        a = float(rng.choice([0.1, 0.3, 1.0, 2.0]))
        tip = joint_positions(arm.link_lengths, end)[-1]
        direction = rng.uniform(-math.pi, math.pi)
        goal = tip + t * (1 - 1e-9) * np.array([math.cos(direction), math.sin(direction)])
        sign = float(rng.choice([-1.0, 1.0]))
        theta = float(np.sum(end)) + sign * a * (1 - 1e-9)
        query = Query.pose(scenario.query.start, float(goal[0]), float(goal[1]), theta, t, a)
        # configurations with the last link at theta and beyond, the tip at the goal's far side
        far = []
        for extra in (0.0, a, 0.5 * a):
            q = np.array(end, dtype=float)
            q[-1] += sign * (a + extra)
            far.append(q)
    scenario = _with_query(scenario, query, f"rules_corner_{kind}_{n}r_{seed}")
    scenario = Scenario(scenario.name, scenario.scene, query, expect="feasible")
    s = _posts_at(rng, scenario, motion, far)
    return (s, motion) if witness_ok(s, motion) else None


RULE_CLASSES["rules_corner"] = rules_corner
CLASSES["corner"] = rules_corner
# the planner classes' witness problems through the rules as well
for _name in ("joint_edge", "joint_limits", "joint_wrap", "pose_edge", "pose_wrist", "joint_snapped", "pose_snapped"):
    RULE_CLASSES[f"rules_{_name}"] = CLASSES[_name]


if __name__ == "__main__":
    sys.exit(main())
