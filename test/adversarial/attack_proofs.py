"""Generated attacks on the proof rules of dense inputs and hard scenes.

Every scene here is built AROUND a witness: a joint motion the independent checker accepts whose
last configuration satisfies the goal exactly (``attack_goal_kinds.witness_ok``), so the problem
is feasible and any "infeasible" is a wrong proof; a "feasible" answer is held by the independent
checker on every published straight motion and by the exact goal test. Nothing here imports the
planner's geometry: the obstacles are sized with shapely distances to the witness's swept links.

The families aim at the rules the dense and hard work changed:
- ``dense_outline``: the witness scenes' polygons rewritten with thousands of vertices (collinear
  runs, thin inward notches that Douglas-Peucker fills, thin outward spikes reaching to within a
  hair of the witness, some at the 32-edge run boundaries of the compiled clearance), so the
  simplified erosion candidates, the edge index and the kernel's skipped runs decide the answers;
- ``pocket``: one obstacle whose free space is the witness's own sweep grown by the link radius
  plus a gap of 1e-5 .. 1e-3 m (a square with that hole, its outline GEOS's round offset of the
  sweep: thousands of concave vertices), the base inside the hole;
- ``goal_tangent``: pose and joint goals whose nominal configuration (the goal's centre) lies in
  obstacles while a configuration of the tolerance box (the witness's end) stays a hair clear of
  them: circles and squares centred on the nominal links and wrist, one alone and two that only
  together hold a disk, sized to the witness's exact clearance less 1e-9 .. 1e-4 m, so the
  signed-distance and union disk rules sit at their tangency;
- ``reach_edge``: point and pose goals just inside the reach annulus (|g| - t within 1e-12 ..
  1e-6 m of sum l, or |g| + t of the inner reach), the straight or folded arm their witness;
- ``limits_pi``: joint goals with limits at and beyond +-pi ([-pi, pi], [-3.5, 3.5], [-7, 7],
  a hair past pi), targets beyond a limit whose tolerance box straddles it, continuous joints'
  targets a whole turn away;
- ``cut_replan`` (``cut_then_plan``): a plan cut by a termination condition after k of its checks
  (mid base stage, mid lift, mid verification), then the same planner asked again: it must answer
  as a fresh planner does (a cut stage must never be cached), and never infeasible.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import shapely

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))  # test/: the helpers' root, as pytest's pythonpath
from adversarial import harness  # noqa: E402
from adversarial.attack_goal_kinds import referee, scenario_yaml, witness_ok  # noqa: E402
from oracles.independent_checker import joint_positions  # noqa: E402
from fibration_ros.core.scenario_file import Scenario  # noqa: E402
from fibration_ros.core.scene import Arm, Circle, PolygonObstacle, Query, Scene  # noqa: E402

REPRODUCERS = HERE / "reproducers"
RUN = 32   # the compiled clearance's run of edges


# ---- shared pieces ------------------------------------------------------------------------------
def swept_lines(lengths, motion) -> np.ndarray:
    return harness._swept(lengths, motion)


def sampling_slack(lengths, motion) -> float:
    """How far the arm can stray from the sampled links between two samples of ``motion``."""
    reach = np.asarray(lengths)[::-1].cumsum()[::-1]
    return float((np.abs(np.diff(motion, axis=0)) @ reach).max(initial=0.0)) / 2


def fine_motion(motion, step=0.002) -> np.ndarray:
    return harness._dense(np.asarray(motion), step)


def _with(scenario: Scenario, name: str, *, obstacles=None, query=None, arm=None) -> Scenario:
    scene = Scene(arm or scenario.scene.arm, tuple(scenario.scene.obstacles if obstacles is None else obstacles))
    return Scenario(name, scene, query or scenario.query, expect="feasible")


def _witness_base(seed: int, n: int, **kwargs):
    for attempt in range(20):
        made = harness.witness_scene(seed + 7919 * attempt, n, **kwargs)
        if made is not None:
            return made
    return None


def _goal_query(rng, scenario, end, kind: str):
    """A query of ``kind`` that the configuration ``end`` satisfies exactly (or None)."""
    arm = scenario.scene.arm
    start = scenario.query.start
    if kind == "point":
        return scenario.query
    if kind == "pose":
        t = float(rng.choice([1e-3, 0.02, 0.1]))
        a = float(rng.choice([1e-3, 0.05, 0.5, 2.5]))
        tip = joint_positions(arm.link_lengths, end)[-1]
        d = rng.uniform(-math.pi, math.pi)
        goal = tip + t * 0.999 * rng.choice([0.0, 1.0]) * np.array([math.cos(d), math.sin(d)])
        theta = float(np.sum(end)) + a * 0.999 * float(rng.choice([-1.0, 0.0, 1.0]))
        return Query.pose(start, float(goal[0]), float(goal[1]), theta, t, a)
    t = float(rng.choice([1e-3, 0.02, 0.1]))
    offset = t * 0.999 * rng.choice([-1.0, 0.0, 1.0], arm.n)
    target = np.asarray(end) + offset
    return Query(tuple(start), None, goal_joints=tuple(map(float, target)), goal_joint_tolerance=t)


# ---- dense outlines ------------------------------------------------------------------------------
def _densify_star(rng, shell, centre, count: int) -> np.ndarray:
    """The star polygon's outline with about ``count`` vertices: each edge cut in collinear
    pieces (exact fractions of the edge), every vertex's angle about the centre kept, so radial
    moves keep the outline simple."""
    shell = np.asarray(shell, dtype=float)
    following = np.roll(shell, -1, axis=0)
    per = max(1, count // len(shell))
    pieces = []
    for a, b in zip(shell, following):
        k = int(rng.integers(max(1, per // 2), per + 1))
        f = np.arange(k)[:, None] / k
        pieces.append(a + f * (b - a))
    return np.vstack(pieces)


def _radial(points, centre, factors):
    return centre + factors[:, None] * (points - centre)


def dense_polygon(rng, obstacle: PolygonObstacle, swept, want: float, count: int):
    """A dense rewrite of a star obstacle that stays ``want`` clear of the sweep: collinear runs,
    inward notches (1-3 vertices pulled 3-70 % in), and outward spikes (one vertex pushed out as
    far as ``want`` allows), a share of them at 32-edge run boundaries."""
    shell = np.asarray(obstacle.shell, dtype=float)
    centre = shell.mean(axis=0)
    if not shapely.Polygon(shell).contains(shapely.Point(centre)):
        return None
    outline = _densify_star(rng, shell, centre, count)
    factors = np.ones(len(outline))
    notches = rng.choice(len(outline), size=max(1, len(outline) // 40), replace=False)
    factors[notches] = rng.uniform(0.3, 0.97, len(notches))
    outline = _radial(outline, centre, factors)
    boundaries = np.arange(RUN - 1, len(outline), RUN)
    picks = list(rng.choice(boundaries, size=min(len(boundaries), 6), replace=False)) if len(boundaries) else []
    picks += list(rng.choice(len(outline), size=4, replace=False))
    near = swept[shapely.distance(swept, shapely.Point(centre)) < np.inf]
    for i in picks:
        low, high = 1.0, 4.0
        for _ in range(30):
            mid = 0.5 * (low + high)
            trial = outline.copy()
            trial[i] = centre + mid * (outline[i] - centre)
            spike = shapely.LineString([trial[i - 1], trial[i], trial[(i + 1) % len(trial)]])
            if float(shapely.distance(near, spike).min()) >= want:
                low = mid
            else:
                high = mid
        outline[i] = centre + low * (outline[i] - centre)
    polygon = shapely.Polygon(outline)
    if not polygon.is_valid or float(shapely.distance(swept, polygon).min()) < want:
        return None
    return PolygonObstacle(tuple(map(tuple, outline.tolist())), (), obstacle.name + "_dense")


def dense_outline(seed: int):
    rng = np.random.default_rng(10_000 + seed)
    n = int(rng.choice([2, 3, 4]))
    made = _witness_base(10_000 + seed, n, polygons=1.0, obstacles=10, gap=(1e-4, 3e-3),
                         radius=float(rng.choice([0.0, 0.02, 0.06])))
    if made is None:
        return None
    scenario, motion = made
    lengths = scenario.scene.arm.link_lengths
    swept = swept_lines(lengths, motion)
    want = scenario.scene.arm.link_radius + sampling_slack(lengths, motion) + 1e-6
    count = int(rng.choice([300, 1200, 4000]))
    obstacles = []
    for o in scenario.scene.obstacles:
        if isinstance(o, PolygonObstacle):
            o = dense_polygon(rng, o, swept, want, count) or o
        obstacles.append(o)
    kind = str(rng.choice(["point", "pose", "joints"]))
    s = _with(scenario, f"dense_outline_{n}r_{kind}_{seed}", obstacles=obstacles)
    s = _with(s, s.name, query=_goal_query(rng, s, motion[-1], kind))
    return (s, motion) if witness_ok(s, motion) else None


# ---- pockets: the free space is the witness's sweep ------------------------------------------------
def pocket(seed: int):
    rng = np.random.default_rng(20_000 + seed)
    n = int(rng.choice([2, 3]))
    lengths = rng.uniform(0.4, 1.0, n) * (2.0 / n)
    radius = float(rng.choice([0.0, 0.01, 0.05]))
    start = rng.uniform(-math.pi, math.pi, n)
    end = start + rng.uniform(-1.2, 1.2, n)
    motion = fine_motion(np.vstack([start, end]), 0.002)
    slack = sampling_slack(lengths, motion)
    gap = float(10 ** rng.uniform(-5, -3))
    quad = int(rng.choice([4, 16, 64]))
    grow = radius + slack + gap
    # GEOS's round joins put vertices on the offset circle and chords inside it: grown a little
    # more, the hole holds every point within radius + slack + gap of the sampled sweep
    grow /= math.cos(math.pi / (4 * quad))
    hole = shapely.union_all(shapely.buffer(swept_lines(lengths, motion), grow, quad_segs=quad))
    if hole.geom_type != "Polygon":
        return None
    # where the sweep closes round a region, that region is an island obstacle of its own
    total = float(np.sum(lengths)) + 1.0
    square = np.array([[-total, -total], [total, -total], [total, total], [-total, total]])
    ring = np.asarray(hole.exterior.coords)[:-1]
    obstacle = PolygonObstacle(tuple(map(tuple, square.tolist())), (tuple(map(tuple, ring.tolist())),), "pocket")
    islands = [PolygonObstacle(tuple(map(tuple, np.asarray(r.coords)[:-1].tolist())), (), f"island{i}")
               for i, r in enumerate(hole.interiors)]
    arm = Arm(tuple(map(float, lengths)), link_radius=radius, joint_limits=(None,) * n)
    goal = joint_positions(lengths, end)[-1]
    tolerance = float(rng.choice([1e-3, 0.01, 0.05]))
    base = Scenario("pocket", Scene(arm, (obstacle, *islands)), Query(tuple(map(float, start)), tuple(map(float, goal)), tolerance))
    kind = str(rng.choice(["point", "pose", "joints"]))
    s = _with(base, f"pocket_{n}r_{kind}_q{quad}_{seed}", query=_goal_query(rng, base, end, kind))
    return (s, motion) if witness_ok(s, motion) else None


# ---- goal disks at their tangency -------------------------------------------------------------------
def _clear_radius(swept, centre, radius, hair) -> float:
    return float(shapely.distance(swept, shapely.Point(centre)).min()) - radius - hair


def _nominal_points(arm: Arm, query: Query) -> np.ndarray:
    """Points of the goal's nominal configuration the disk rules test: a joint goal's links, a
    pose's last link and wrist."""
    if query.kind == "joints":
        joints = joint_positions(arm.link_lengths, np.asarray(query.goal_joints))
        t = np.linspace(0, 1, 9)[None, :, None]
        return (joints[:-1, None] + t * (joints[1:, None] - joints[:-1, None])).reshape(-1, 2)
    u = np.array([math.cos(query.goal_theta), math.sin(query.goal_theta)])
    s = np.linspace(0, arm.link_lengths[-1], 9)
    return np.asarray(query.goal) - s[:, None] * u


def goal_tangent(seed: int):
    """A pose or joint goal whose nominal configuration is offset within its tolerance from the
    witness's end, and obstacles centred on the nominal links (or wrist) sized to the witness's
    end exactly (less a hair of 1e-9 .. 1e-5 m) and to the rest of the motion with its slack."""
    rng = np.random.default_rng(30_000 + seed)
    n = int(rng.choice([2, 3, 4, 5]))
    made = _witness_base(30_000 + seed, n, obstacles=int(rng.integers(0, 6)),
                         radius=float(rng.choice([0.0, 0.02, 0.05])))
    if made is None:
        return None
    scenario, motion = made
    arm = scenario.scene.arm
    motion = fine_motion(motion, 0.002)
    kind = str(rng.choice(["pose", "joints"]))
    end = motion[-1]
    if kind == "pose":
        t, a = float(rng.choice([0.05, 0.2])), float(rng.choice([0.2, 0.6, 2.5]))
        tip = joint_positions(arm.link_lengths, end)[-1]
        d = rng.uniform(-math.pi, math.pi)
        goal = tip + t * 0.999 * np.array([math.cos(d), math.sin(d)])
        query = Query.pose(scenario.query.start, float(goal[0]), float(goal[1]),
                           float(np.sum(end)) + a * 0.999 * float(rng.choice([-1.0, 1.0])), t, a)
    else:
        t = float(rng.choice([0.1, 0.25]))
        target = end + t * 0.999 * rng.choice([-1.0, 1.0], arm.n)
        query = Query(tuple(scenario.query.start), None, goal_joints=tuple(map(float, target)), goal_joint_tolerance=t)
    # the end configuration exactly, the rest of the motion with its sampling slack
    end_links = swept_lines(arm.link_lengths, end[None])
    rest = swept_lines(arm.link_lengths, motion[:-1])
    slack = sampling_slack(arm.link_lengths, motion)

    def room(centre, hair):
        exact = float(shapely.distance(end_links, shapely.Point(centre)).min()) - arm.link_radius - hair
        near = float(shapely.distance(rest, shapely.Point(centre)).min()) - arm.link_radius - slack - hair
        return min(exact, near)

    points = _nominal_points(arm, query)
    hair = float(10 ** rng.uniform(-9, -5))
    added = []
    for i in rng.choice(len(points), size=min(len(points), int(rng.integers(1, 4))), replace=False):
        centre = points[i]
        size = room(centre, hair)
        if size <= 1e-4:
            continue
        shape = rng.choice(["circle", "square", "pair"])
        if shape == "circle":
            added.append(Circle(tuple(map(float, centre)), size, f"t{i}"))
        elif shape == "square":   # inscribed in the clear disk
            angle = rng.uniform(0, math.pi / 2)
            corners = centre + size * np.stack([np.cos(angle + np.arange(4) * math.pi / 2),
                                                np.sin(angle + np.arange(4) * math.pi / 2)], axis=1)
            added.append(PolygonObstacle(tuple(map(tuple, corners.tolist())), (), f"s{i}"))
        else:   # two overlapping circles, each sized to the witness: only their union holds the centre's disk
            d = rng.uniform(-math.pi, math.pi)
            for sign in (1, -1):
                c = centre + sign * 0.5 * size * np.array([math.cos(d), math.sin(d)])
                r = room(c, hair)
                if r > 1e-4:
                    added.append(Circle(tuple(map(float, c)), r, f"u{i}{sign}"))
    if not added:
        return None
    s = _with(scenario, f"goal_tangent_{n}r_{kind}_{seed}", obstacles=list(scenario.scene.obstacles) + added,
              query=query)
    return (s, motion) if witness_ok(s, motion) else None


def goal_overlap(seed: int):
    """``goal_tangent``'s scenes with the added obstacles grown past the witness's end by
    1e-6 .. 1e-2 m: the goal box may now collide everywhere or not; no witness. Its goal rules'
    claims are held by ``goal_rule_refutation`` (a free configuration sampled in the box)."""
    made = goal_tangent(seed)
    if made is None:
        return None
    scenario, _ = made
    rng = np.random.default_rng(35_000 + seed)
    grow = float(10 ** rng.uniform(-6, -2))
    obstacles = []
    for o in scenario.scene.obstacles:
        if isinstance(o, Circle) and o.name[:1] in "tu":
            o = Circle(o.center, o.radius + grow, o.name)
        elif isinstance(o, PolygonObstacle) and o.name.startswith("s"):
            shell = np.asarray(o.shell)
            c = shell.mean(axis=0)
            shell = c + (shell - c) * (1 + grow / np.hypot(*(shell[0] - c)))
            o = PolygonObstacle(tuple(map(tuple, shell.tolist())), (), o.name)
        obstacles.append(o)
    s = _with(scenario, scenario.name.replace("goal_tangent", "goal_overlap"), obstacles=obstacles)
    from oracles.independent_checker import check_trajectory
    if not check_trajectory(s.scene, Query(tuple(s.query.start), (0.0, 0.0), 1e6), np.asarray([s.query.start])):
        return None
    return s, None


def goal_rule_refutation(scenario: Scenario, certificate, samples: int = 20000, seed: int = 0) -> str | None:
    """A configuration the certificate says cannot be free, found free by the independent
    distances: for ``goal_in_collision`` a configuration of the joint box (its corners, faces and
    inside), for ``goal_last_link_blocked`` a last link with its tip in the tolerance disk and
    its angle in the interval."""
    from oracles.independent_checker import segment_distances
    rng = np.random.default_rng(seed)
    arm, query = scenario.scene.arm, scenario.query
    reason = certificate.reason.value
    if reason == "goal_in_collision":
        t = query.goal_joint_tolerance
        u = rng.uniform(-1, 1, (samples, arm.n))
        u[: samples // 2] = np.sign(u[: samples // 2])   # the box's corners and edges
        q = np.asarray(query.goal_joints) + t * u
        q = q[np.all((q >= arm.lower) & (q <= arm.upper), axis=1)]
        points = joint_positions(arm.link_lengths, q)
        d = segment_distances(scenario.scene, points[:, :-1].reshape(-1, 2), points[:, 1:].reshape(-1, 2))
        clear = d.reshape(len(q), -1).min(axis=1) - arm.link_radius
        if len(clear) and clear.max() > 1e-12:
            return f"goal_in_collision but {q[clear.argmax()].tolist()} in the box has clearance {clear.max():.3g}"
    if reason == "goal_last_link_blocked":
        angle = rng.uniform(0, 2 * math.pi, samples)
        rho = query.goal_tolerance * np.sqrt(rng.uniform(0, 1, samples))
        tips = np.asarray(query.goal) + rho[:, None] * np.stack([np.cos(angle), np.sin(angle)], 1)
        a = min(query.goal_orientation_tolerance, math.pi)
        phi = query.goal_theta + a * rng.uniform(-1, 1, samples)
        pivots = tips - arm.link_lengths[-1] * np.stack([np.cos(phi), np.sin(phi)], 1)
        clear = segment_distances(scenario.scene, pivots, tips) - arm.link_radius
        if clear.max() > 1e-12:
            return f"goal_last_link_blocked but a last link {pivots[clear.argmax()].tolist()} -> " \
                   f"{tips[clear.argmax()].tolist()} has clearance {clear.max():.3g}"
    return None


# ---- goals at the edge of the reach --------------------------------------------------------------
def reach_edge(seed: int):
    rng = np.random.default_rng(40_000 + seed)
    n = int(rng.choice([2, 3, 4, 6]))
    lengths = rng.uniform(0.2, 1.0, n)
    if rng.random() < 0.5:
        lengths[0] = lengths[1:].sum() + rng.uniform(0.05, 0.5)   # an inner hole in the reach
    inner = max(0.0, 2 * lengths.max() - lengths.sum())
    outer_side = rng.random() < 0.5 or inner == 0
    t = float(rng.choice([1e-9, 1e-6, 1e-3, 0.05]))
    eps = float(rng.choice([0.0, 1e-15, 1e-12, 1e-9, 1e-6]))
    angle = rng.uniform(-math.pi, math.pi)
    if outer_side:
        end = np.zeros(n)
        end[0] = angle
        distance = lengths.sum() + t - eps
    else:
        big = int(np.argmax(lengths))
        end = np.zeros(n)
        # the big link straight out, every other folded back against it
        end[big] = math.pi if big else 0.0
        if big + 1 < n:
            end[big + 1] = math.pi
        end[0] += angle
        distance = inner - t + eps if inner > t else 0.0
    tip = joint_positions(lengths, end)[-1]
    direction = tip / max(np.hypot(*tip), 1e-300)
    goal = direction * distance
    start = end + rng.uniform(-1.0, 1.0, n)
    motion = fine_motion(np.vstack([start, end]), 0.01)
    arm = Arm(tuple(map(float, lengths)), link_radius=float(rng.choice([0.0, 0.05])), joint_limits=(None,) * n)
    obstacles = []
    if rng.random() < 0.5:   # a far post, so the scene has obstacles
        obstacles.append(Circle((float(-direction[0] * 3 * lengths.sum()), float(-direction[1] * 3 * lengths.sum())), 0.2, "far"))
    if rng.random() < 0.5:
        query = Query.pose(tuple(map(float, start)), float(goal[0]), float(goal[1]), float(np.sum(end)), t,
                           float(rng.choice([1e-6, 0.1])))
    else:
        query = Query(tuple(map(float, start)), (float(goal[0]), float(goal[1])), t)
    s = Scenario(f"reach_edge_{n}r_{'outer' if outer_side else 'inner'}_{seed}", Scene(arm, tuple(obstacles)), query,
                 expect="feasible")
    return (s, motion) if witness_ok(s, motion) else (s, None)


# ---- joint limits at and beyond +-pi ----------------------------------------------------------------
def limits_pi(seed: int):
    rng = np.random.default_rng(50_000 + seed)
    n = int(rng.choice([2, 3, 4]))
    made = _witness_base(50_000 + seed, n, obstacles=int(rng.integers(0, 8)), turn=2.0,
                         radius=float(rng.choice([0.0, 0.03])))
    if made is None:
        return None
    scenario, motion = made
    arm = scenario.scene.arm
    # start the witness near +-pi, so the limits below bite
    shift = np.where(rng.random(n) < 0.6, math.pi - motion.max(axis=0) - rng.uniform(0, 0.05, n), 0.0)
    rotated_scene = scenario.scene
    if shift[0]:
        # turning joint 1 turns the whole arm: turn the obstacles with it
        c, s_ = math.cos(shift[0]), math.sin(shift[0])
        rot = np.array([[c, -s_], [s_, c]])
        turned = []
        for o in scenario.scene.obstacles:
            if isinstance(o, Circle):
                turned.append(Circle(tuple((rot @ np.asarray(o.center)).tolist()), o.radius, o.name))
            else:
                turned.append(PolygonObstacle(tuple(map(tuple, (np.asarray(o.shell) @ rot.T).tolist())), (), o.name))
        rotated_scene = Scene(arm, tuple(turned))
    shift[1:] = 0.0   # distal joints keep the relative angles the witness was built for
    motion = motion + shift
    low, high = motion.min(axis=0), motion.max(axis=0)
    limits = []
    for j in range(n):
        kind = rng.choice(["none", "pi", "pi_hair", "3.5", "7", "tight"])
        if kind == "none":
            limits.append(None)
            continue
        lo, hi = {"pi": (-math.pi, math.pi), "pi_hair": (-math.pi - 1e-9, math.pi + 1e-9),
                  "3.5": (-3.5, 3.5), "7": (-7.0, 7.0), "tight": (low[j], high[j])}[kind]
        lo, hi = min(lo, low[j]), max(hi, high[j])
        limits.append((float(lo), float(hi)))
    arm = Arm(arm.link_lengths, link_radius=arm.link_radius, joint_limits=tuple(limits))
    end = motion[-1]
    t = float(rng.choice([1e-3, 0.05, 0.3]))
    target = end.copy()
    for j in range(n):
        r = rng.random()
        if limits[j] is None and r < 0.4:
            target[j] += 2 * math.pi * rng.choice([-1, 1])   # a continuous joint's target a turn away
        elif limits[j] is not None and r < 0.5:
            # the box straddles the limit nearest the end: the target beyond it, the end inside
            near_high = limits[j][1] - end[j] < end[j] - limits[j][0]
            bound = limits[j][1] if near_high else limits[j][0]
            if abs(bound - end[j]) < t:
                target[j] = end[j] + (t * 0.999 if near_high else -t * 0.999)
        else:
            target[j] += rng.uniform(-0.999, 0.999) * t
    query = Query(tuple(map(float, motion[0])), None, goal_joints=tuple(map(float, target)), goal_joint_tolerance=t)
    s = Scenario(f"limits_pi_{n}r_{seed}", Scene(arm, rotated_scene.obstacles), query, expect="feasible")
    return (s, motion) if witness_ok(s, motion) else None


# ---- a hair-thin spike across the straight motion ----------------------------------------------------
def spike_across(seed: int):
    """A dense star polygon beside the straight joint motion from start to goal, one of its
    vertices (at a 32-edge run boundary, or one off) drawn out into a spike 1e-4 .. 1e-2 m wide
    at its base that crosses that motion's sweep by 1e-6 .. 1e-2 m: the straight motion collides,
    and only a check that reads the spike's two edges sees it. No witness (a detour may or may
    not exist): a "feasible" is held by the checker, an "infeasible" by the grid oracle (2R)."""
    rng = np.random.default_rng(60_000 + seed)
    n = int(rng.choice([2, 3]))
    lengths = rng.uniform(0.4, 1.0, n) * (2.0 / n)
    radius = float(rng.choice([0.0, 0.02]))
    start = rng.uniform(-math.pi, math.pi, n)
    end = start + rng.uniform(-1.0, 1.0, n)
    motion = fine_motion(np.vstack([start, end]), 0.01)
    swept = swept_lines(lengths, motion)
    sweep = shapely.union_all(swept)
    # a centre 0.2 .. 0.6 m off the sweep, the star sized to stay clear of it, then the spike
    for _ in range(50):
        centre = rng.uniform(-1.2, 1.2, 2) * lengths.sum()
        clear = float(shapely.distance(sweep, shapely.Point(centre)))
        if 0.2 < clear < 0.8:
            break
    else:
        return None
    size = 0.6 * (clear - radius)
    angles = np.sort(rng.uniform(0, 2 * math.pi, int(rng.integers(5, 10))))
    shell = centre + size * rng.uniform(0.6, 1.0, len(angles))[:, None] * np.stack([np.cos(angles), np.sin(angles)], 1)
    outline = _densify_star(rng, shell, centre, int(rng.choice([100, 600, 3000])))
    nearest = np.asarray(shapely.shortest_line(shapely.Point(centre), sweep).coords)[1]
    bearing = math.atan2(*(nearest - centre)[::-1])
    around = np.arctan2(outline[:, 1] - centre[1], outline[:, 0] - centre[0])
    i = int(np.argmin(np.abs((around - bearing + math.pi) % (2 * math.pi) - math.pi)))
    boundary = max(RUN, int(round(i / RUN)) * RUN) + int(rng.choice([-1, 0, 1]))
    i = boundary % len(outline)
    width = float(10 ** rng.uniform(-4, -2))
    depth = float(10 ** rng.uniform(-6, -2))
    tip = nearest + (nearest - centre) / np.hypot(*(nearest - centre)) * (depth + radius * float(rng.choice([0.0, 1.0])))
    # the spike: the vertex i becomes the tip, its neighbours pulled to half the width's base
    outline[i] = tip
    base = centre + (clear - radius) * 0.55 * (nearest - centre) / np.hypot(*(nearest - centre))
    side = np.array([-(nearest - centre)[1], (nearest - centre)[0]]) / np.hypot(*(nearest - centre))
    outline[(i - 1) % len(outline)] = base - 0.5 * width * side
    outline[(i + 1) % len(outline)] = base + 0.5 * width * side
    polygon = shapely.Polygon(outline)
    if not polygon.is_valid:
        return None
    arm = Arm(tuple(map(float, lengths)), link_radius=radius, joint_limits=(None,) * n)
    goal = joint_positions(lengths, end)[-1]
    obstacle = PolygonObstacle(tuple(map(tuple, outline.tolist())), (), "spiked")
    s = Scenario(f"spike_across_{n}r_{seed}", Scene(arm, (obstacle,)),
                 Query(tuple(map(float, start)), tuple(map(float, goal)), 0.01))
    if float(shapely.distance(swept_lines(lengths, start[None]), polygon).min()) <= radius + 1e-3:
        return None
    return s, None


# ---- gaps about as wide as the link ------------------------------------------------------------------
def thin_gap(seed: int):
    """Two posts flanking a link (the last, or any) at a moment of the witness motion, each sized
    to the sweep (its exact distance, less a share of the sampling slack and a hair of 1e-9 ..
    1e-4 m): the gap between them the link's diameter plus a hair; the share is the least the
    independent checker accepts. With ``narrow`` (a third of the seeds) the posts then grow by
    1e-6 .. 1e-3 m past the link: no witness (the motion through the gap collides), a
    "feasible" held by the checker, an "infeasible" by the oracles (run_proofs.py saves those)."""
    rng = np.random.default_rng(70_000 + seed)
    n = int(rng.choice([3, 4, 5]))
    made = _witness_base(70_000 + seed, n, obstacles=int(rng.integers(0, 5)), turn=1.2,
                         radius=float(rng.choice([0.01, 0.03, 0.08])))
    if made is None:
        return None
    scenario, motion = made
    arm = scenario.scene.arm
    # a motion sampled finer, or posts closer, costs the independent checker gigabytes
    motion = fine_motion(motion, 0.01)
    lengths = arm.link_lengths
    lines = swept_lines(lengths, motion)
    slack = sampling_slack(lengths, motion)
    narrow = rng.random() < 1 / 3
    sweep = shapely.union_all(lines)
    # post centres 0.02 .. 0.3 m off the sweep's points (its links' ends along the motion)
    ends = joint_positions(lengths, motion[:: max(1, len(motion) // 40)])[:, 1:].reshape(-1, 2)
    centres = []
    for p in ends[rng.choice(len(ends), size=min(len(ends), int(rng.integers(4, 9))), replace=False)]:
        d = rng.uniform(-math.pi, math.pi)
        c = p + rng.uniform(0.02, 0.3) * np.array([math.cos(d), math.sin(d)])
        if float(shapely.distance(sweep, shapely.Point(c))) > arm.link_radius + 0.01:
            centres.append(c)
    if len(centres) < 2:
        return None
    hair = float(10 ** rng.uniform(-5, -3.5))   # closer, the checker's bisection at the pass costs minutes
    distances = np.array([float(shapely.distance(lines, shapely.Point(c)).min()) for c in centres])
    for share in (0.5, 1.0):
        posts = [Circle(tuple(map(float, c)), float(d - arm.link_radius - share * slack - hair), f"post{i}")
                 for i, (c, d) in enumerate(zip(centres, distances))]
        s = _with(scenario, f"thin_gap_{n}r_{'narrow_' if narrow else ''}{seed}",
                  obstacles=list(scenario.scene.obstacles) + posts)
        if witness_ok(s, motion):
            break
    else:
        return None
    if not narrow:
        return s, motion
    grown = [Circle(o.center, o.radius + float(10 ** rng.uniform(-6, -3)), o.name) if o.name.startswith("post") else o
             for o in s.scene.obstacles]
    narrowed = _with(s, s.name, obstacles=grown)
    from oracles.independent_checker import check_trajectory
    if not check_trajectory(narrowed.scene, Query(tuple(motion[0]), (0.0, 0.0), 1e6), motion[:1]):
        return None   # the start itself touches a grown post
    return narrowed, None


# ---- long chains ----------------------------------------------------------------------------------
def long_chain(seed: int):
    """20R .. 100R witness scenes (the lifts through pivots, the chain walked back): the goal
    kinds at the witness's end, joint limits on some joints."""
    rng = np.random.default_rng(90_000 + seed)
    n = int(rng.choice([20, 50, 100]))
    made = _witness_base(90_000 + seed, n, obstacles=20, limits="some", turn=0.3)
    if made is None:
        return None
    scenario, motion = made
    kind = str(rng.choice(["point", "pose", "joints"]))
    s = _with(scenario, f"long_chain_{n}r_{kind}_{seed}", query=_goal_query(rng, scenario, motion[-1], kind))
    return (s, motion) if witness_ok(s, motion) else None


CLASSES = {"dense_outline": dense_outline, "pocket": pocket, "goal_tangent": goal_tangent,
           "reach_edge": reach_edge, "limits_pi": limits_pi, "spike_across": spike_across,
           "thin_gap": thin_gap, "long_chain": long_chain, "goal_overlap": goal_overlap}


# ---- plans cut short, then asked again --------------------------------------------------------------
class CutAfter:
    """A termination condition that says stop at its k-th question."""

    def __init__(self, k: int):
        self.k, self.asked = k, 0

    def __call__(self) -> bool:
        self.asked += 1
        return self.asked >= self.k


def _cut_runs(planner, cuts, walls):
    """(label, a plan call cut short) for each cut this tree's plan() takes: a termination
    condition that stops at its k-th question, or a wall budget of so many seconds."""
    import inspect
    parameters = inspect.signature(planner.plan).parameters
    runs = []
    if "terminate" in parameters:
        runs += [(f"terminate after {k}", dict(terminate=CutAfter(k))) for k in cuts]
    if "wall_budget" in parameters:
        runs += [(f"wall budget {w:g} s", dict(wall_budget=w)) for w in walls]
    return runs


def cut_then_plan(scenario: Scenario, witness, cuts=(1, 2, 5, 20, 100, 1000),
                  walls=(1e-4, 1e-3, 0.01, 0.05, 0.2), budget: float = 1.0):
    """Wrong answers (in words) of a planner asked with its plans cut short (by a termination
    condition after k questions, or by a short wall budget: mid base stage, mid lift, mid
    verification), then uncut, beside a fresh planner's uncut answer: the same work-clock
    schedule must give the same status unless the wall cut either run."""
    import time
    from fibration_ros.planner import FibrationPlanner

    def timed(planner, **options):
        began = time.perf_counter()
        result = planner.plan(scenario.query, time_budget=budget, **options)
        # a run the wall cut may answer otherwise (hard's stats do not say so: the wall does)
        result.stats["walled"] = bool(result.stats.get("cut_by_wall")) or time.perf_counter() - began > budget
        return result

    wrong = []
    fresh = timed(FibrationPlanner(scenario.scene))
    w = referee(scenario, fresh, witness)
    if w:
        wrong.append(f"fresh: {w}")
    planner = FibrationPlanner(scenario.scene)
    for label, options in _cut_runs(planner, cuts, walls):
        result = timed(planner, **options)
        w = referee(scenario, result, witness)
        if w:
            wrong.append(f"{label}: {w}")
        again = timed(planner)
        w = referee(scenario, again, witness)
        if w:
            wrong.append(f"after a cut ({label}): {w}")
        if again.status != fresh.status and not (again.stats["walled"] or fresh.stats["walled"]):
            wrong.append(f"after a cut ({label}): {again.status.value}, a fresh planner {fresh.status.value}")
    return wrong


def blockers(scenario: Scenario, witness, count: int, seed: int = 0) -> list:
    """``count`` small circles on the witness's sweep (its links' points mid-motion): a scene
    with them is another problem, without them the witness's."""
    rng = np.random.default_rng(seed)
    points = joint_positions(scenario.scene.arm.link_lengths, witness[len(witness) // 3: 2 * len(witness) // 3 + 1])
    points = points[:, 1:].reshape(-1, 2)
    picks = points[rng.choice(len(points), size=count, replace=count > len(points))]
    return [Circle(tuple(map(float, p + rng.normal(0, 1e-3, 2))), float(rng.uniform(0.005, 0.05)), f"blocker{i}")
            for i, p in enumerate(picks)]


def cut_update_plan(scenario: Scenario, witness, counts=(1, 70), walls=(1e-3, 0.02), budget: float = 1.0):
    """Wrong answers of a planner that planned (cut short by the wall, then whole) among the
    witness's obstacles and blockers on its sweep, then had the blockers removed
    (``update_obstacles``: a few, row by row; more than 64, started again): it must not prove
    the witness's problem infeasible, and must answer as a fresh planner does where the wall
    cut neither."""
    import inspect
    import time
    from fibration_ros.planner import FibrationPlanner
    wrong = []
    for count in counts:
        blocked = list(scenario.scene.obstacles) + blockers(scenario, witness, count, count)
        planner = FibrationPlanner(Scene(scenario.scene.arm, tuple(blocked)))
        options = [dict(wall_budget=w) for w in walls] if "wall_budget" in inspect.signature(planner.plan).parameters \
            else [dict(terminate=CutAfter(k)) for k in (2, 50)]
        for option in options + [{}]:
            planner.plan(scenario.query, time_budget=budget, **option)
        planner.update_obstacles(scenario.scene.obstacles)
        began = time.perf_counter()
        after = planner.plan(scenario.query, time_budget=budget)
        walled = bool(after.stats.get("cut_by_wall")) or time.perf_counter() - began > budget
        w = referee(scenario, after, witness)
        if w:
            wrong.append(f"after {count} blockers removed: {w}")
        began = time.perf_counter()
        fresh = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=budget)
        walled |= bool(fresh.stats.get("cut_by_wall")) or time.perf_counter() - began > budget
        if fresh.status != after.status and not walled:
            wrong.append(f"after {count} blockers removed: {after.status.value}, a fresh planner {fresh.status.value}")
    return wrong


def judge(scenario: Scenario, result, witness, search_seconds: float = 10.0) -> str | None:
    """``referee``, and where no witness is known an infeasible answer (point goals) against a
    witness search of our own (RRT-Connect on the independent distances, ``harness.rrt_witness``)
    and the limit-aware grid oracle (2R at 256 cells a joint, 3R at 64): a path either finds
    refutes it."""
    wrong = referee(scenario, result, witness)
    if wrong or witness is not None or result.status.value != "infeasible":
        return wrong
    refuted = goal_rule_refutation(scenario, result.certificate)
    if refuted:
        return refuted
    if scenario.query.kind != "point":
        return None
    reason = result.certificate.reason.value
    found = harness.rrt_witness(scenario, seconds=search_seconds) if search_seconds > 0 else None
    if found is not None:
        return f"infeasible ({reason}) but a witness search finds a motion of {len(found)} points"
    if scenario.scene.arm.n <= 3:
        verdict = harness.box_oracle(scenario, 256 if scenario.scene.arm.n == 2 else 64)
        if verdict == "feasible":
            return f"infeasible ({reason}) but the grid oracle finds a free path"
    return None


def save_reproducer(scenario: Scenario, witness, wrong: str) -> Path:
    import fibration_ros
    REPRODUCERS.mkdir(exist_ok=True)
    tree = Path(fibration_ros.__file__).resolve().parents[1].name   # whose planner answered
    path = REPRODUCERS / f"{scenario.name}_{tree}.yaml"
    text = harness.scenario_yaml(scenario, wrong[:2000]) if scenario.query.kind == "point" else \
        scenario_yaml(scenario, wrong[:2000])
    path.write_text(text)
    if witness is not None:
        import json
        (REPRODUCERS / f"{scenario.name}_{tree}.witness.json").write_text(json.dumps({"positions": np.asarray(witness).tolist()}))
    return path
