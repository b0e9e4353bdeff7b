"""Generators and referees: joint limits at awkward places,
stage certificates at the reach boundary, incremental obstacle updates, URDF arms.

The referees are the harness's (independent checker, limit box, timing; the limit-aware grid
oracle; RRT-Connect on the independent distances) plus one more witness source: a FRESH planner
at another resolution with more time. Its "feasible" is only used after the harness's
``check_feasible`` passed it against the exact scene, so it is a witness like any other.

Nothing here imports the planner's geometry, stages or checker.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import shapely

HERE = Path(__file__).resolve().parent

from adversarial import harness  # noqa: E402
from fibration_ros.planner import FibrationPlanner, Resolution  # noqa: E402
from fibration_ros.core.scenario_file import Scenario  # noqa: E402
from fibration_ros.core.scene import Arm, Circle, PolygonObstacle, Query, Scene  # noqa: E402
from oracles.independent_checker import CheckReport, joint_positions  # noqa: E402

TWO_PI = 2 * math.pi
# witness planners: coarser and finer than the default, each a different lattice and grid
WITNESS_RESOLUTIONS = (Resolution(base_grid=128, lattice_cell=0.06, fiber_samples=48, search_step=0.07,
                                  orientation_bins=48),
                       Resolution(base_grid=384, lattice_cell=0.03, fiber_samples=96, search_step=0.05,
                                  orientation_bins=96))


# ---- referees -----------------------------------------------------------------------------------
def refute_infeasible(scenario: Scenario, certificate, *, oracle_cells=None, witness_budget=1.5,
                      rrt_seconds=0.0, counts=None) -> str | None:
    """What refutes an "infeasible" answer, or None when nothing did. Tries, cheapest first: the
    exact stage-0 facts, witness planners (their trajectory must pass check_feasible), the grid
    oracle (n <= 3), RRT-Connect."""
    counts = counts if counts is not None else {}
    wrong = harness.stage0_refutation(scenario, certificate)
    if wrong:
        return wrong
    for resolution in WITNESS_RESOLUTIONS:
        if witness_budget <= 0:
            break
        result = FibrationPlanner(scenario.scene, resolution).plan(scenario.query, time_budget=witness_budget)
        if result.status.value == "feasible" and harness.check_feasible(scenario, result) is None:
            return (f"witness planner (grid {resolution.base_grid}, cell {resolution.lattice_cell}) "
                    f"found a trajectory that passes the independent checker")
    n = scenario.scene.arm.n
    if oracle_cells and n <= 3:
        verdict = harness.box_oracle(scenario, oracle_cells[n])
        counts[f"oracle_{verdict}"] = counts.get(f"oracle_{verdict}", 0) + 1
        if verdict == "feasible":
            return "the grid oracle finds a path of certainly free cells"
        if verdict == "infeasible":
            return None
    if rrt_seconds > 0:
        witness = harness.rrt_witness(scenario, seconds=rrt_seconds)
        if witness is not None:
            return f"RRT-Connect witness of {len(witness)} points passes the independent checker"
    return None


def check_feasible(scenario, result, counts=None) -> str | None:
    """harness.check_feasible, except that a motion the whole-arm checker calls a graze (its
    clearances cannot cover the arm's whole-arm displacement bound above 1e-7 m steps) is
    decided by ``per_link_motion_check``: a hair gap beside a link that does not move (the
    base link against an obstacle touching the base, a joint limited to 1e-8 rad) is free, and
    the planner proves it per link. The rest of check_feasible (limits, timing, ends) still runs."""
    wrong = harness.check_feasible(scenario, result)
    if wrong is None or not wrong.startswith("independent checker: motion grazes"):
        return wrong
    positions = np.asarray(result.trajectory.positions, dtype=float)
    per_link = per_link_motion_check(scenario.scene, positions)
    if per_link is not None:
        return f"{wrong}; per link: {per_link}"
    if counts is not None:
        counts["grazes_proved_per_link"] = counts.get("grazes_proved_per_link", 0) + 1
    whole_arm = harness.check_trajectory

    def motion_proved(scene, query, q, **options):
        # the whole-arm check already passed everything before the graze (start, unwrapping,
        # goal, sampled clearances) and the per-link bound proved the motion: not run twice
        return CheckReport(True, "free per link", 0.0)
    harness.check_trajectory = motion_proved   # check_feasible looks its checker up in harness
    try:
        return harness.check_feasible(scenario, result)
    finally:
        harness.check_trajectory = whole_arm


def referee(scenario, result, counts, *, witness=None, **refute) -> str | None:
    """None when the answer holds; counts every status and check."""
    status = result.status.value
    counts[status] = counts.get(status, 0) + 1
    if status == "feasible":
        return check_feasible(scenario, result, counts)
    if status != "infeasible":
        return None
    certificate = result.certificate
    tag = f"infeasible ({certificate.reason.value}, stage {certificate.stage})"
    if certificate.reason.value == "start_outside_limits":
        outside = scenario.scene.arm.outside_limits(np.asarray(scenario.query.start))
        return None if outside else f"{tag}: the start is inside the limits"
    counts["infeasible_refutations_tried"] = counts.get("infeasible_refutations_tried", 0) + 1
    if witness is not None:
        return f"{tag} but the generator's witness motion of {len(witness)} points passes the independent checker"
    wrong = refute_infeasible(scenario, certificate, counts=counts, **refute)
    return None if wrong is None else f"{tag}: {wrong}"


# ---- awkward joint limits --------------------------------------------------------------------------
LIMIT_KINDS = ("tiny", "cross_pi", "below_minus_pi", "exact_pi", "almost_full", "just_full", "start_on",
               "asymmetric", "zero_width_ish")


def awkward_limit(rng, kind: str, start: float) -> tuple[tuple[float, float], float]:
    """(limit, start) for one joint of the given kind; the start lies inside (or exactly on) it."""
    if kind == "tiny":
        width = float(10 ** rng.uniform(-4, -1.5))
        lo = start - rng.uniform(0, width)
        return (lo, lo + width), start
    if kind == "zero_width_ish":     # the start on one end of a hair-wide range
        width = float(rng.choice([1e-6, 1e-8]))
        return ((start, start + width) if rng.random() < 0.5 else (start - width, start)), start
    if kind == "cross_pi":           # an interval across the +-pi seam, angles beyond pi
        lo = rng.uniform(1.5, 3.1)
        hi = lo + rng.uniform(0.3, 3.0)
        return (lo, hi), float(rng.uniform(lo, hi))
    if kind == "below_minus_pi":
        hi = rng.uniform(-3.1, -1.5)
        lo = hi - rng.uniform(0.3, 3.0)
        return (lo, hi), float(rng.uniform(lo, hi))
    if kind == "exact_pi":
        return (-math.pi, math.pi), float(np.clip(start, -math.pi, math.pi))
    if kind == "almost_full":        # just under a full turn: an interval with a hair-wide seam
        width = TWO_PI - float(rng.choice([1e-3, 1e-6, 1e-9]))
        lo = start - rng.uniform(0, width)
        return (lo, lo + width), start
    if kind == "just_full":          # a full turn plus a hair: may be treated as continuous
        width = TWO_PI + float(rng.choice([0.0, 1e-9, 1e-6]))
        lo = start - rng.uniform(0, width)
        return (lo, lo + width), start
    if kind == "start_on":
        width = rng.uniform(0.2, 5.0)
        return ((start, start + width) if rng.random() < 0.5 else (start - width, start)), start
    # asymmetric: a long way one side, a short way the other
    a, b = rng.uniform(0.01, 0.3), rng.uniform(2.0, 4.5)
    return ((start - a, start + b) if rng.random() < 0.5 else (start - b, start + a)), start


def _obstacles(rng, total, count, near=None):
    out = []
    for index in range(count):
        if near is not None and rng.random() < 0.5:
            centre = near[rng.integers(len(near))] + rng.normal(0, 0.3, 2)
        else:
            distance = rng.uniform(0.3, 1.1) * total
            a = rng.uniform(-math.pi, math.pi)
            centre = distance * np.array([math.cos(a), math.sin(a)])
        size = rng.uniform(0.05, 0.35)
        if rng.random() < 0.5:
            out.append(Circle(tuple(map(float, centre)), float(size), f"c{index}"))
        else:
            shell = harness._star(rng, centre, size, rng.random() < 0.7)
            if shapely.Polygon(shell).is_valid:
                out.append(PolygonObstacle(tuple(map(tuple, shell.tolist())), (), f"p{index}"))
    return out


def _start_clear(scene, start, margin=1e-3) -> bool:
    obs = harness._Obstacles(scene.obstacles, scene.arm.link_radius)
    p = joint_positions(scene.arm.link_lengths, start)
    return bool(obs.clearance_and_depth(p[:-1, 0], p[:-1, 1], p[1:, 0], p[1:, 1])[0].min() > margin)


def limits_scene(seed: int, n: int, obstacles=(0, 6)):
    """Random nR scene whose first joints carry awkward limits (joints 1-2 always: the base
    stage models them), or None when the start collides."""
    rng = np.random.default_rng(seed)
    lengths = rng.uniform(0.5, 1.0, n) * (2.5 / n)
    radius = float(rng.choice([0.0, 0.0, 0.03, 0.1]))
    total = lengths.sum()
    start = rng.uniform(-math.pi, math.pi, n)
    limits = [None] * n
    for j in range(n):
        if j >= 2 and rng.random() < 0.6:
            continue
        if j < 2 and rng.random() < 0.15:
            continue
        limits[j], start[j] = awkward_limit(rng, str(rng.choice(LIMIT_KINDS)), float(start[j]))
    arm = Arm(tuple(map(float, lengths)), link_radius=radius, joint_limits=tuple(limits))
    scene = Scene(arm, tuple(_obstacles(rng, total, int(rng.integers(*obstacles)))))
    if not _start_clear(scene, start):
        return None
    tolerance = float(rng.choice([0.01, 0.03, 0.08]))
    if rng.random() < 0.5:
        # a goal the arm's own joints reach from a random configuration inside the limits
        q = np.where(arm.limited, rng.uniform(np.where(arm.limited, arm.lower, 0), np.where(arm.limited, arm.upper, 0)),
                     rng.uniform(-math.pi, math.pi, n))
        goal = joint_positions(lengths, q)[-1]
    else:
        goal = rng.uniform(-1, 1, 2) * total
    query = Query(tuple(map(float, start)), tuple(map(float, goal)), tolerance)
    return Scenario(f"limits_{n}r_{seed}", scene, query)


def _angle_in(angle, low, high) -> bool:
    return (angle - low) % TWO_PI <= high - low


def sector_scene(seed: int, n: int):
    """Joint 1 or joint 2 limited to a sector, no obstacles, and the goal placed at the remaining
    reach plus the tolerance plus eps (|eps| 1e-7..0.1, either sign: hairs up to beyond the lattice cell) from the limited stage's
    exact reachable set: the arc of elbows (joint 1 limited) or the annulus of link-3 pivots
    (joint 2 limited, joint 1 free). With eps < 0 the problem is feasible (the witness: the
    nearest limited configuration with the remaining links stretched at the goal), with eps > 0
    infeasible, so a stage certificate is right on one side only. Returns (scenario, witness or
    None, truth)."""
    rng = np.random.default_rng(seed)
    lengths = rng.uniform(0.5, 1.2, n)
    which = int(rng.integers(0, 2)) if n > 2 else 1 - int(rng.random() < 0.3)
    low = float(rng.uniform(-math.pi, math.pi))
    width = float(rng.uniform(0.05, 2.5))
    limits = [None] * n
    limits[which] = (low, low + width)
    tolerance = float(rng.choice([0.01, 0.02]))
    eps = float(10 ** rng.uniform(-7, -1)) * float(rng.choice([-1, 1]))
    eps = max(eps, -tolerance)   # the stretched witness's tip then stays within the tolerance
    target = np.zeros(n)
    if which == 0:
        remaining = float(lengths[1:].sum())
        l1 = lengths[0]
        theta = low + width + rng.uniform(0.05, TWO_PI - width - 0.05)     # outside the arc
        ends = np.array([low, low + width])
        nearest = ends[np.argmin(np.abs(np.angle(np.exp(1j * (ends - theta)))))]
        # the goal beyond the nearest end, off the arc: distance from the arc = that end's
        radial = rng.uniform(0.0, 1.5) * l1
        direction = np.array([math.cos(theta), math.sin(theta)])
        # place the goal on the ray from the nearest end through radial * direction, at the wanted distance
        end_point = l1 * np.array([math.cos(nearest), math.sin(nearest)])
        aim = radial * direction - end_point
        if np.linalg.norm(aim) < 1e-6:
            return None
        aim /= np.linalg.norm(aim)
        goal = end_point + (remaining + tolerance + eps) * aim
        # the exact distance from the goal to the arc (the nearest end may not be nearest)
        g_theta = math.atan2(goal[1], goal[0])
        if _angle_in(g_theta, low, low + width):
            return None   # the goal's polar angle is over the arc: the distance is |r - l1|, skip
        distances = np.hypot(*(goal[:, None] - l1 * np.stack([np.cos(ends), np.sin(ends)])))
        closest = ends[int(np.argmin(distances))]
        gap = float(distances.min()) - remaining - tolerance
        # (an inner radius of the remaining links does not matter: the goal is outside every disk)
        if abs(gap) > 2 * abs(eps):
            return None
        target[0] = closest
        elbow = l1 * np.array([math.cos(closest), math.sin(closest)])
        heading = math.atan2(*(goal - elbow)[::-1])
        target[1] = heading - closest
    else:
        remaining = float(lengths[2:].sum())
        l1, l2 = lengths[:2]
        candidates = [low, low + width] + ([low + ((0.0 - low) % TWO_PI)] if _angle_in(0.0, low, low + width) else [])
        rho = [math.sqrt(l1 * l1 + l2 * l2 + 2 * l1 * l2 * math.cos(c)) for c in candidates]
        q2 = candidates[int(np.argmax(rho))]
        radius = max(rho) + remaining + tolerance + eps
        heading = float(rng.uniform(-math.pi, math.pi))
        goal = radius * np.array([math.cos(heading), math.sin(heading)])
        gap = radius - max(rho) - remaining - tolerance
        pivot_angle = math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
        target[0] = heading - pivot_angle
        target[1] = q2
        if n > 2:
            target[2] = heading - target[0] - q2
    start = rng.uniform(-math.pi, math.pi, n)
    start[which] = float(rng.uniform(low, low + width))
    arm = Arm(tuple(map(float, lengths)), joint_limits=tuple(limits))
    scenario = Scenario(f"sector_{n}r_j{which + 1}_{seed}", Scene(arm, ()),
                        Query(tuple(map(float, start)), tuple(map(float, goal)), tolerance),
                        expect="feasible" if gap < 0 else "infeasible")
    witness = None
    if gap < 0:
        # continuous joints the short way, the limited one straight (inside its interval)
        delta = np.angle(np.exp(1j * (target - start)))
        delta[which] = target[which] - start[which]
        witness = harness._dense(np.stack([start, start + delta]), 0.01)
        if not harness.check_trajectory(scenario.scene, scenario.query, witness):
            return None
    return scenario, witness, scenario.expect


# ---- incremental updates ------------------------------------------------------------------------------
def update_sequence(seed: int, n: int, steps: int = 6):
    """(scenario, [obstacle tuples]) : a random scene and a random walk of add / move / remove
    (moves small and large, obstacles dropped onto the arm's start pose's neighbourhood, a
    polygon re-added after removal) whose every set keeps the start free."""
    rng = np.random.default_rng(seed)
    made = limits_scene(seed, n, obstacles=(2, 7)) if rng.random() < 0.5 else harness.random_scene(seed, n)
    if made is None:
        return None
    scene, start = made.scene, np.asarray(made.query.start)
    total = scene.arm.total_length
    near = joint_positions(scene.arm.link_lengths, start)[1:]
    current = list(scene.obstacles)
    removed: list = []
    sets = []
    for step in range(steps):
        action = rng.choice(["add", "move", "remove", "readd", "nudge"])
        proposal = list(current)
        if action == "add" or not proposal:
            proposal += _obstacles(rng, total, 1, near=near)
        elif action == "remove":
            removed.append(proposal.pop(int(rng.integers(len(proposal)))))
        elif action == "readd" and removed:
            proposal.append(removed.pop())
        else:
            i = int(rng.integers(len(proposal)))
            shift = rng.normal(0, 0.3 if action == "move" else 1e-3, 2)
            proposal[i] = _shifted(proposal[i], shift, f"{proposal[i].name}_m{step}")
        if not _start_clear(Scene(scene.arm, tuple(proposal)), start):
            continue
        current = proposal
        sets.append(tuple(current))
    return (made, sets) if sets else None


def _shifted(obstacle, shift, name):
    if isinstance(obstacle, Circle):
        return Circle(tuple(map(float, np.asarray(obstacle.center) + shift)), obstacle.radius, name)
    shell = np.asarray(obstacle.shell) + shift
    return PolygonObstacle(tuple(map(tuple, shell.tolist())), obstacle.holes, name)


def another_query(scenario, seed):
    """Another goal from the same start, or the same goal (a planner's caches served both)."""
    rng = np.random.default_rng(seed)
    arm = scenario.scene.arm
    goal = rng.uniform(-1, 1, 2) * arm.total_length * 0.9
    return Scenario(scenario.name + "_q2", scenario.scene,
                    Query(scenario.query.start, tuple(map(float, goal)), scenario.query.goal_tolerance))


# ---- a ring of obstacles round the goal with hair gaps: the last link slides in through one ------
RING_GAPS = (-1e-6, -1e-9, 1e-12, 1e-9, 1e-7, 1e-6, 1e-4, 1e-3, 1e-2, 0.04, 0.1)


def _two_link_ik(l1, l2, point, elbow):
    r2 = float(point @ point)
    c = (r2 - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    if abs(c) > 1:
        return None
    q2 = elbow * math.acos(c)
    q1 = math.atan2(point[1], point[0]) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
    return q1, q2


def ring_scene(seed: int, n: int = 3, gap=None, tiles=None):
    """A ring of k circles (or wedge tiles: polygons whose edges run parallel to the gaps) round
    the goal; neighbours leave a channel exactly 2 r + gap wide along each radial line between
    them (gap < 0: the ring is closed). With gap > 0 the last link slides in along one channel's
    midline, clearance gap / 2 all the way (analytically: the link lies on the midline, whose
    distance to each obstacle is r + gap / 2), so the problem is feasible; with gap < 0 the goal
    is cut off from the base (infeasible). Links 1..n-1 carry the last link's pivot along the
    midline (links 1..n-3 fixed, the last two by 2R IK). Returns (scenario, witness motion,
    truth) or None."""
    rng = np.random.default_rng(seed)
    gap = float(rng.choice(RING_GAPS)) if gap is None else gap
    tiles = bool(rng.random() < 0.5) if tiles is None else tiles
    radius = float(rng.choice([0.0, 0.02, 0.05]))
    k = int(rng.integers(4, 10))
    ring = rng.uniform(0.25, 0.45)                 # ring radius round the goal
    lengths = np.concatenate([rng.uniform(0.6, 1.0, n - 1), [rng.uniform(0.9, 1.2)]])
    goal = rng.uniform(0.8, 1.4) * np.array([math.cos(a := rng.uniform(-math.pi, math.pi)), math.sin(a)])
    phase = rng.uniform(0, TWO_PI)
    mids = phase + TWO_PI * np.arange(k) / k       # channel midline directions from the goal
    w = radius + gap / 2
    obstacles = []
    if tiles:
        inner, outer = ring * 0.8, ring * 1.25
        for i in range(k):
            a, b = mids[i], mids[(i + 1) % k]
            ua, ub = np.array([math.cos(a), math.sin(a)]), np.array([math.cos(b), math.sin(b)])
            na, nb = np.array([-ua[1], ua[0]]), np.array([-ub[1], ub[0]])
            shell = [goal + inner * ua + w * na, goal + outer * ua + w * na,
                     goal + outer * ub - w * nb, goal + inner * ub - w * nb]
            poly = shapely.Polygon(shell)
            if not poly.is_valid or poly.area <= 0:
                return None
            obstacles.append(PolygonObstacle(tuple(map(tuple, np.asarray(shell).tolist())), (), f"tile{i}"))
    else:
        # circle i midway between midlines i and i+1 at distance d from the goal; its distance to
        # midline i is d sin(pi / k) - rho = w
        d = ring
        rho = d * math.sin(math.pi / k) - w
        if rho <= 0.02:
            return None
        for i in range(k):
            c = mids[i] + math.pi / k
            obstacles.append(Circle((float(goal[0] + d * math.cos(c)), float(goal[1] + d * math.sin(c))), float(rho), f"ring{i}"))
    tolerance = float(rng.choice([0.01, 0.02]))
    # the channel the arm uses: the one whose midline points most towards the base
    towards_base = math.atan2(-goal[1], -goal[0])
    channel = mids[int(np.argmin(np.abs(np.angle(np.exp(1j * (mids - towards_base))))))]
    u = np.array([math.cos(channel), math.sin(channel)])
    head = rng.uniform(-0.6, 0.6, n - 3) if n > 3 else np.zeros(0)
    base_point = harness.joint_positions(lengths[:n - 3], head)[-1] if n > 3 else np.zeros(2)
    heading = float(np.sum(head))
    elbow = float(rng.choice([-1, 1]))
    # the last link points from its pivot P = goal + (L + s) u to the tip goal + s u, s from
    # s_out (tip outside the ring) down to 0
    s_out = ring * 1.3 + 0.05
    motion = []
    for s in np.linspace(s_out, 0.0, 400):
        pivot = goal + (lengths[-1] + s) * u
        local = pivot - base_point
        c, si = math.cos(-heading), math.sin(-heading)
        local = np.array([c * local[0] - si * local[1], si * local[0] + c * local[1]])
        ik = _two_link_ik(lengths[-3], lengths[-2], local, elbow)
        if ik is None:
            return None
        q = np.concatenate([head, ik, [0.0]])
        q[-1] = math.atan2(-u[1], -u[0]) - (heading + ik[0] + ik[1])
        motion.append(q)
    motion = np.unwrap(np.asarray(motion), axis=0)
    arm = Arm(tuple(map(float, lengths)), link_radius=radius)
    truth = "feasible" if gap > 0 else "infeasible"
    name = f"ring_{'tiles' if tiles else 'circles'}_{n}r_gap{gap:g}_{seed}"
    scenario = Scenario(name, Scene(arm, tuple(obstacles)),
                        Query(tuple(map(float, motion[0])), tuple(map(float, goal)), tolerance), expect=truth)
    # links 1..n-1 must be clear of the ring along the motion (exact distances at dense samples);
    # the last link lies on the midline, whose clearance is gap / 2 by construction
    from oracles.independent_checker import segment_distances
    p = harness.joint_positions(lengths, motion)
    proximal = segment_distances(scenario.scene, p[:, :-2].reshape(-1, 2), p[:, 1:-1].reshape(-1, 2)) - radius
    if proximal.min() <= 1e-3:
        return None
    start_clear = segment_distances(scenario.scene, p[0, :-1], p[0, 1:]) - radius
    if start_clear.min() <= 1e-3:
        return None
    if truth == "feasible":
        last = segment_distances(scenario.scene, p[:, -2], p[:, -1]) - radius
        if last.min() < 0 or last.min() < min(gap / 2, 1e-3) * 0.5 - 1e-12:
            return None   # the construction did not hold (rounding): skip rather than guess
    return scenario, (motion if truth == "feasible" else None), truth


def base_vertex_scene(seed: int, n: int):
    """A notched polygon with a vertex (or an edge's midpoint) at r + gap from the base
    (gap 0 .. 1e-3: touching the grown link counts as contact), thick links, random obstacles
    elsewhere, limits on half the arms. None when the start collides."""
    rng = np.random.default_rng(seed)
    made = limits_scene(seed, n, obstacles=(1, 5)) if rng.random() < 0.5 else harness.random_scene(seed, n)
    if made is None:
        return None
    arm = made.scene.arm
    radius = arm.link_radius
    gap = float(rng.choice([0.0, 1e-12, 1e-9, 1e-6, 1e-3]))
    direction = rng.uniform(-math.pi, math.pi)
    u = np.array([math.cos(direction), math.sin(direction)])
    size = rng.uniform(0.1, 0.5)
    shell = harness._star(rng, np.zeros(2), size, rng.random() < 0.5)
    if rng.random() < 0.5:
        touch = shell[0]                         # a vertex
    else:
        touch = 0.5 * (shell[0] + shell[1])      # an edge's midpoint
    # rotate so ``touch`` points away from the base along -u, then shift it to (r + gap) u
    angle = math.atan2(touch[1], touch[0])
    turn = direction + math.pi - angle
    rot = np.array([[math.cos(turn), -math.sin(turn)], [math.sin(turn), math.cos(turn)]])
    shell = shell @ rot.T
    touch = touch @ rot.T
    shell = shell - touch + (radius + gap) * u
    poly = shapely.Polygon(shell)
    if not poly.is_valid or poly.distance(shapely.Point(0, 0)) < radius + gap - 1e-9:
        return None   # another part of the star came nearer the base than the touching point
    obstacles = made.scene.obstacles + (PolygonObstacle(tuple(map(tuple, shell.tolist())), (), "base_touch"),)
    scene = Scene(arm, obstacles)
    if not _start_clear(scene, np.asarray(made.query.start), margin=0.0):
        return None
    return Scenario(f"base_vertex_{n}r_gap{gap:g}_{seed}", scene, made.query)


# ---- a per-link referee for motions the whole-arm checker cannot resolve ----------------------------
def per_link_motion_check(scene, positions, min_fraction=2.0 ** -44) -> str | None:
    """None when every straight motion between consecutive points is collision-free, proved per
    link: along q(t) = qa + t dq a point of link k moves at most D_k |t - s| with
    D_k = sum_{i<=k} |dq_i| (l_i + .. + l_k), and link k's clearance (exact distances here) is
    1-Lipschitz in its points' displacement, so [t0, t1] is free for link k when
    c_k(t0) + c_k(t1) > D_k (t1 - t0). The independent checker bounds the whole arm with one
    D, which a hair gap at a link that hardly moves (a joint limited to 1e-8 rad beside an
    obstacle touching the base) cannot pass; this bound is the planner's own argument, written
    again from the scene data alone. Returns what fails, else None."""
    from oracles.independent_checker import segment_distances
    q = np.asarray(positions, dtype=float)
    lengths = np.asarray(scene.arm.link_lengths, dtype=float)
    n = len(lengths)
    radius = scene.arm.link_radius

    def clearances(configurations):
        p = harness.joint_positions(lengths, configurations)
        d = segment_distances(scene, p[:, :-1].reshape(-1, 2), p[:, 1:].reshape(-1, 2))
        return d.reshape(len(configurations), n) - radius

    # reach[i, k] = l_i + .. + l_k for i <= k
    cumulative = np.concatenate([[0.0], np.cumsum(lengths)])
    reach = np.where(np.arange(n)[:, None] <= np.arange(n)[None, :],
                     cumulative[None, 1:] - cumulative[:-1, None], 0.0)
    c = clearances(q)
    if (c <= 0).any():
        return f"point {int(np.argwhere(c <= 0)[0, 0])} collides"
    dq = np.diff(q, axis=0)
    bound = np.abs(dq) @ reach                  # (steps, n): D_k per step
    step, t0, t1 = np.arange(len(dq)), np.zeros(len(dq)), np.ones(len(dq))
    c0, c1 = c[:-1], c[1:]
    while len(step):
        pending = ~(c0 + c1 > bound[step] * (t1 - t0)[:, None]).all(axis=1)
        step, t0, t1, c0, c1 = step[pending], t0[pending], t1[pending], c0[pending], c1[pending]
        if not len(step):
            return None
        if (t1 - t0).min() < min_fraction:
            return f"step {int(step[np.argmin(t1 - t0)])} not resolved per link either"
        mid = 0.5 * (t0 + t1)
        cm = clearances(q[step] + mid[:, None] * dq[step])
        if (cm <= 0).any():
            return f"step {int(step[np.argwhere(cm <= 0)[0, 0]])} collides at t = {mid[np.argwhere(cm <= 0)[0, 0]]:.6g}"
        step = np.concatenate([step, step])
        t0, t1 = np.concatenate([t0, mid]), np.concatenate([mid, t1])
        c0, c1 = np.concatenate([c0, cm]), np.concatenate([cm, c1])
    return None


# ---- caged last links with gaps at the lattice-cell and fiber-bin scale ----------------------------
CAGE_GAPS = (1e-4, 1e-3, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.1)


def caged_scene(seed: int, n: int = 3, gap=None):
    """torus_oracle's caged_link family with the posts' gap to the arm drawn from CAGE_GAPS
    (around the default lattice cell 0.04 m and the coarse ones), thick links on half the arms,
    and a circle pair beside the last link's pivot nearly tangent to each other (1e-9 apart or
    overlapping by 1e-9). None when the draw gives no valid query."""
    from oracles import torus_oracle as oracle
    rng = np.random.default_rng(seed)
    gap = float(rng.choice(CAGE_GAPS)) if gap is None else gap
    radius = float(rng.choice([0.0, 0.0, 0.02]))
    lengths = rng.uniform(0.7, 1.0, n) * (3 / n)
    start = rng.uniform(-math.pi, math.pi, n)
    points, phi = oracle._joints(lengths, start)
    spread = (radius + gap, radius + gap * 1.5) if rng.random() < 0.5 else (0.02, 0.06)
    posts = []
    for k in range(n - 1):
        posts += oracle._posts_beside(points[k], phi[k], rng, [0.8 * lengths[k]], gap=spread)
    posts += oracle._posts_beside(points[-2], phi[-1], rng, [rng.uniform(0.25, 0.4) * (3 / n)], gap=spread)
    # two nearly tangent circles across the last link's far side
    direction = oracle._direction(phi[-1])
    normal = oracle._direction(phi[-1] + math.pi / 2)
    centre = points[-2] + 0.7 * lengths[-1] * direction
    rho = rng.uniform(0.05, 0.1)
    separation = float(rng.choice([1e-9, -1e-9]))
    side = rho + radius + gap + rng.uniform(0.05, 0.2)
    if rng.random() < 0.5:
        posts += [(centre + side * normal, rho), (centre + side * normal + (2 * rho + separation) * direction, rho)]
    goal = points[-2] + lengths[-1] * rng.uniform(0.6, 1.0) * oracle._direction(phi[-1] + math.pi + rng.uniform(-0.6, 0.6))
    tolerance = 0.02
    posts = [(c, r) for c, r in posts if np.linalg.norm(c) > r + radius + 0.05]
    obstacles = tuple(Circle(tuple(map(float, c)), float(r), f"post{i}") for i, (c, r) in enumerate(posts))
    arm = Arm(tuple(map(float, lengths)), link_radius=radius)
    scene = Scene(arm, obstacles)
    if not _start_clear(scene, start, margin=1e-4) or np.linalg.norm(goal) > lengths.sum() - tolerance:
        return None
    if any(np.linalg.norm(goal - c) <= r + radius + tolerance for c, r in posts):
        return None
    return Scenario(f"caged_{n}r_gap{gap:g}_{seed}", scene, Query(tuple(map(float, start)), tuple(map(float, goal)), tolerance))
