"""The proofs' geometric primitives on dense, adversarial outlines, each against dense sampling
with the independent distances (shapely, the independent checker's segment distances).

A primitive that claims "every point of X lies in the obstacles (grown)" is refuted by one point
of X found outside; one that claims "blocked" by one free configuration found inside:
- ``disks_inside_one`` (the pose and joint goals' disks): sampled points of a claimed disk farther
  than the growth from every obstacle;
- the simplified erosions (``geometry._eroded``): sampled points of a candidate shallower than the
  depth or outside the polygon;
- the capped inner union (``certificates.capped_grown_union``): sampled points of it farther
  than the growth from every obstacle;
- ``blocked_orientations`` with the lift's erosion (``harness``'s rule): a free segment in a
  blocked (pivot disk, orientation bin);
- the base stage (``harness.base_cell_violations``): a free (q1, q2) in a blocked cell.

The outlines: star polygons with thousands of vertices in collinear runs, thin inward notches and
outward spikes (some at 32-edge run boundaries), combs of teeth and slots about a link's diameter
wide (+- 1e-9 .. 1e-3 m), holes.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import shapely

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from adversarial import harness  # noqa: E402
from oracles.independent_checker import segment_distances  # noqa: E402
from fibration_ros.core.scenario_file import Scenario  # noqa: E402
from fibration_ros.core.scene import Arm, Circle, PolygonObstacle, Query, Scene  # noqa: E402

RUN = 32


def _star_outline(rng, centre, size, count):
    k = int(rng.integers(5, 12))
    angles = np.sort(rng.uniform(0, 2 * math.pi, k))
    radii = size * rng.uniform(0.5, 1.0, k)
    shell = centre + radii[:, None] * np.stack([np.cos(angles), np.sin(angles)], 1)
    pieces = []
    per = max(1, count // k)
    for a, b in zip(shell, np.roll(shell, -1, axis=0)):
        m = int(rng.integers(max(1, per // 2), per + 1))
        pieces.append(a + (np.arange(m)[:, None] / m) * (b - a))
    outline = np.vstack(pieces)
    factors = np.ones(len(outline))
    notch = rng.choice(len(outline), size=max(1, len(outline) // 30), replace=False)
    factors[notch] = rng.uniform(0.3, 0.98, len(notch))
    spikes = list(np.arange(RUN - 1, len(outline), RUN)[:8]) + list(rng.choice(len(outline), 4, replace=False))
    factors[spikes] = rng.uniform(1.05, 1.6, len(spikes))
    return centre + factors[:, None] * (outline - centre)


def _comb(rng, centre, width, tooth, gap, teeth, depth, angle):
    """A comb: a back bar and ``teeth`` teeth ``tooth`` wide, ``gap`` apart, ``depth`` long, its
    outline's edges in collinear runs (every edge cut in pieces)."""
    xs = []
    x = 0.0
    for i in range(teeth):
        xs.append((x, x + tooth))
        x += tooth + gap
    total = x - gap
    points = [(0.0, 0.0), (total, 0.0)]
    top = [(0.0, width)]
    for a, b in xs:
        top += [(a, width), (a, width + depth), (b, width + depth), (b, width)]
    top += [(total, width)]
    ring = np.array(points + top[::-1][:-1] if False else points + list(reversed(top)))
    # collinear runs: each edge in 1-8 pieces
    out = []
    for a, b in zip(ring, np.roll(ring, -1, axis=0)):
        m = int(rng.integers(1, 9))
        out.append(a + (np.arange(m)[:, None] / m) * (b - a))
    ring = np.vstack(out)
    ring = ring - np.array([total / 2, 0.0])
    c, s = math.cos(angle), math.sin(angle)
    return centre + ring @ np.array([[c, s], [-s, c]])


def dense_obstacles(rng, radius: float):
    """A few dense polygons (stars, combs whose slots are 2 radius +- a hair, stars with a hole)."""
    obstacles = []
    for index in range(int(rng.integers(1, 4))):
        centre = rng.uniform(-1.5, 1.5, 2)
        kind = rng.choice(["star", "comb", "holed"])
        if kind == "comb":
            hair = float(rng.choice([-1, 1])) * float(10 ** rng.uniform(-9, -3))
            gap = max(1e-4, 2 * radius + hair) if radius > 0 else float(10 ** rng.uniform(-4, -2))
            shell = _comb(rng, centre, 0.1, float(rng.uniform(0.01, 0.1)), gap, int(rng.integers(3, 40)),
                          float(rng.uniform(0.1, 0.6)), rng.uniform(-math.pi, math.pi))
            holes = ()
        else:
            shell = _star_outline(rng, centre, float(rng.uniform(0.2, 0.8)), int(rng.choice([300, 1000, 3000])))
            holes = ()
            if kind == "holed":
                hole = centre + 0.25 * (shell[:: max(1, len(shell) // 200)] - centre)
                if shapely.Polygon(shell, [hole]).is_valid:
                    holes = (tuple(map(tuple, hole.tolist())),)
        polygon = shapely.Polygon(shell, [list(h) for h in holes])
        if polygon.is_valid:
            obstacles.append(PolygonObstacle(tuple(map(tuple, shell.tolist())), holes, f"d{index}"))
    if rng.random() < 0.5:
        obstacles.append(Circle(tuple(rng.uniform(-1.5, 1.5, 2).tolist()), float(rng.uniform(0.05, 0.4)), "c"))
    return obstacles


def _union(obstacles):
    return shapely.union_all([o.geometry() if not isinstance(o, Circle) else
                              shapely.Point(o.center).buffer(o.radius, quad_segs=256) for o in obstacles])


def _distances(obstacles, points) -> np.ndarray:
    """Exact distance from points to the closed obstacles (0 inside): the independent checker's."""
    return segment_distances(tuple(obstacles), points, points)


def _boundary_points(rng, obstacles, count):
    points = []
    for o in obstacles:
        if isinstance(o, Circle):
            a = rng.uniform(0, 2 * math.pi, count)
            points.append(np.asarray(o.center) + o.radius * np.stack([np.cos(a), np.sin(a)], 1))
        else:
            ring = np.vstack([np.asarray(o.shell)] + [np.asarray(h) for h in o.holes])
            points.append(ring[rng.integers(0, len(ring), count)])
    return np.vstack(points)


def _disk_samples(rng, centre, radius, count=400):
    a = rng.uniform(0, 2 * math.pi, count)
    rho = radius * np.sqrt(rng.uniform(0, 1, count))
    rho[: count // 2] = radius
    return centre + rho[:, None] * np.stack([np.cos(a), np.sin(a)], 1)


# ---- the primitives against sampling ---------------------------------------------------------------
def disks_case(seed: int) -> tuple[int, list]:
    """(disks claimed, refutations) of disks_inside_one."""
    from fibration_ros.core.obstacle_union import disks_inside_one
    rng = np.random.default_rng(80_000 + seed)
    grow = float(rng.choice([0.0, 0.01, 0.05, 0.2]))
    obstacles = dense_obstacles(rng, grow / 2)
    base = _boundary_points(rng, obstacles, 200)
    points = base + rng.normal(0, 0.05, base.shape)
    radii = np.abs(rng.normal(0, 0.05, len(points))) + float(10 ** rng.uniform(-9, -3))
    claimed = np.flatnonzero(disks_inside_one(obstacles, grow, points, radii))
    wrong = []
    for i in claimed[:200]:
        samples = _disk_samples(rng, points[i], radii[i])
        d = _distances(obstacles, samples)
        if d.max() > grow + 1e-12:
            wrong.append(dict(point=points[i].tolist(), radius=float(radii[i]), grow=grow,
                              outside=samples[d.argmax()].tolist(), distance=float(d.max())))
    return len(claimed), wrong


def erosion_case(seed: int) -> tuple[int, list]:
    from fibration_ros.core import geometry
    rng = np.random.default_rng(81_000 + seed)
    obstacles = [o for o in dense_obstacles(rng, float(rng.choice([0.01, 0.05]))) if not isinstance(o, Circle)]
    wrong, checked = [], 0
    for o in obstacles:
        polygon = o.geometry()
        depth = float(10 ** rng.uniform(-3, -0.7))
        pieces = geometry._eroded(polygon, depth)
        for piece in pieces:
            # each ring's vertices and points along its edges: the shallowest lie there
            parts = []
            for ring in [piece.exterior, *piece.interiors]:
                xy = np.asarray(ring.coords)
                t = rng.uniform(0, 1, (len(xy) - 1, 1))
                parts += [xy, xy[:-1] + t * (xy[1:] - xy[:-1])]
            samples = np.vstack(parts)
            checked += len(samples)
            inside = shapely.contains_xy(polygon, samples[:, 0], samples[:, 1])
            depth_of = shapely.distance(shapely.points(samples), polygon.boundary)
            bad = np.flatnonzero(~inside | (depth_of < depth - 1e-12))
            if len(bad):
                wrong.append(dict(obstacle=o.name, vertices=len(o.shell), depth=depth, point=samples[bad[0]].tolist(),
                                  inside=bool(inside[bad[0]]), found=float(depth_of[bad[0]])))
    return checked, wrong


def union_case(seed: int) -> tuple[int, list]:
    from fibration_ros.stages.certificates import capped_grown_union
    rng = np.random.default_rng(82_000 + seed)
    grow = float(rng.choice([0.01, 0.05, 0.2]))
    obstacles = tuple(dense_obstacles(rng, grow / 2))
    union, used = capped_grown_union(obstacles, grow, math.inf)
    if union is None or union.is_empty:
        return 0, []
    # points of the union's boundary (its farthest points from the obstacles lie there)
    samples = []
    for part in getattr(union, "geoms", [union]):
        for ring in [part.exterior, *part.interiors]:
            xy = np.asarray(ring.coords)
            t = rng.uniform(0, 1, (len(xy) - 1, 1))
            samples += [xy, xy[:-1] + t * (xy[1:] - xy[:-1])]
    samples = np.vstack(samples)
    samples = samples[rng.choice(len(samples), size=min(len(samples), 20000), replace=False)]
    d = _distances(obstacles, samples)
    bad = np.flatnonzero(d > used + 1e-12)
    wrong = [dict(point=samples[i].tolist(), distance=float(d[i]), grow=used) for i in bad[:3]]
    return len(samples), wrong


def pairs_case(seed: int, samples_per_pair: int = 12, pivots: int = 300) -> tuple[int, list]:
    """harness.blocked_pair_violations's rule on the dense obstacles: pivots near their vertices."""
    from fibration_ros.core.geometry import ObstacleGeometry
    from fibration_ros.stages.base_stage import ARC_MARGIN
    rng = np.random.default_rng(83_000 + seed)
    radius = float(rng.choice([0.0, 0.02, 0.05]))
    obstacles = tuple(dense_obstacles(rng, radius))
    length = float(rng.uniform(0.1, 1.5))
    K = int(rng.choice([16, 32, 64]))
    cell = float(rng.choice([0.01, 0.04]))
    pivot_radius = cell / math.sqrt(2)
    half = math.pi / K
    uncertainty = pivot_radius + length * half
    geometry = ObstacleGeometry(obstacles, radius - uncertainty)
    near = _boundary_points(rng, obstacles, pivots)
    points = np.vstack([rng.uniform(-2, 2, (pivots, 2)), near + rng.normal(0, 0.3 * (radius + uncertainty) + 1e-3, near.shape)])
    blocked = geometry.blocked_orientations(points, length, K, arc_margin=ARC_MARGIN)
    p, k = np.nonzero(blocked)
    if not len(p):
        return 0, []
    phi = -math.pi + (k + 0.5) * (2 * math.pi / K)
    angle = rng.uniform(0, 2 * math.pi, (len(p), samples_per_pair))
    rho = pivot_radius * np.sqrt(rng.uniform(0, 1, (len(p), samples_per_pair)))
    rho[:, :4] = pivot_radius
    delta = rng.uniform(-half, half, (len(p), samples_per_pair))
    delta[:, :4] = np.array([-1, 1, -1, 1]) * half
    a = points[p][:, None] + rho[..., None] * np.stack([np.cos(angle), np.sin(angle)], -1)
    b = a + length * np.stack([np.cos(phi[:, None] + delta), np.sin(phi[:, None] + delta)], -1)
    d = segment_distances(obstacles, a.reshape(-1, 2), b.reshape(-1, 2)).reshape(len(p), -1)
    bad = np.argwhere(d > radius + 1e-12)
    wrong = [dict(pivot=points[p[i]].tolist(), bin=int(k[i]), K=K, length=length, radius=radius, cell=cell,
                  free_segment=[a[i, j].tolist(), b[i, j].tolist()], clearance=float(d[i, j] - radius))
             for i, j in bad[:3]]
    return len(p), wrong


def base_case(seed: int, samples: int = 20000) -> tuple[int, list]:
    rng = np.random.default_rng(84_000 + seed)
    radius = float(rng.choice([0.0, 0.02, 0.05]))
    obstacles = tuple(o for o in dense_obstacles(rng, radius))
    lengths = rng.uniform(0.5, 1.2, 2)
    arm = Arm(tuple(map(float, lengths)), link_radius=radius, joint_limits=(None, None))
    scenario = Scenario(f"dense_base_{seed}", Scene(arm, obstacles), Query((0.0, 0.0), (1.0, 0.0), 0.05))
    grid = int(rng.choice([64, 128, 256]))
    free, wrong = harness.base_cell_violations(scenario, grid, samples=samples, seed=seed)
    return free, [dict(q=w.tolist(), grid=grid) for w in wrong[:3]]


CASES = {"disks": disks_case, "erosion": erosion_case, "union": union_case, "pairs": pairs_case, "base": base_case}


def main(argv=None) -> int:
    import argparse
    import time
    parser = argparse.ArgumentParser()
    parser.add_argument("--count", type=int, default=20)
    parser.add_argument("--first", type=int, default=0)
    parser.add_argument("--only", default="")
    args = parser.parse_args(argv)
    import fibration_ros
    print("planner from", Path(fibration_ros.__file__).parent, flush=True)
    total = 0
    for name, case in CASES.items():
        if args.only and args.only not in name:
            continue
        began, checked, wrong, crashes = time.perf_counter(), 0, 0, 0
        for seed in range(args.first, args.first + args.count):
            try:
                n, w = case(seed)
            except Exception as error:   # a primitive the other tree lacks, or a crash
                crashes += 1
                print(f"CRASH {name} {seed}: {type(error).__name__}: {error}", flush=True)
                continue
            checked += n
            for item in w:
                print(f"WRONG {name} seed {seed}: {item}", flush=True)
            wrong += len(w)
        total += wrong
        print(name, dict(cases=args.count, checked=checked, wrong=wrong, crashes=crashes,
                         seconds=round(time.perf_counter() - began, 1)), flush=True)
    return 1 if total else 0


if __name__ == "__main__":
    sys.exit(main())
