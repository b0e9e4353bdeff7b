"""Seeded 3R pose-goal and joint-goal problems for the oracle tests (test/soundness/test_goal_kinds.py),
made from torus_oracle's generated scenes: the same arms and obstacles, a goal drawn from a
random collision-free configuration (its joints, or its tip pose), so some lie in the start's
component and some in another (caged links, trapped arms)."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from oracles.torus_oracle import _arm_clearance, _joints, generated_scene

FAMILIES = ("caged_link", "trapped_arm", "cluttered")


def _obstacles(scenario):
    return [(np.asarray(o.center), o.radius) for o in scenario.scene.obstacles]


def free_configuration(scenario, rng, clearance: float = 0.03):
    """A random configuration every link of which clears the obstacles by ``clearance``."""
    lengths = scenario.scene.arm.link_lengths
    obstacles = _obstacles(scenario)
    for _ in range(500):
        q = rng.uniform(-math.pi, math.pi, len(lengths))
        if not obstacles or _arm_clearance(lengths, q, obstacles) > clearance:
            return q
    return None


def near_configuration(scenario, rng, clearance: float = 0.03):
    """The start with one joint (the last one half the time) turned by 0.5 to pi rad either
    way, when that clears the obstacles by ``clearance``: a goal close to the start whose link
    may have to cross a post (a cage) to get there, the case only the component rules prove."""
    lengths = scenario.scene.arm.link_lengths
    obstacles = _obstacles(scenario)
    n = len(lengths)
    for _ in range(200):
        q = np.array(scenario.query.start, dtype=float)
        joint = n - 1 if rng.random() < 0.5 else int(rng.integers(0, n))
        q[joint] += rng.choice([-1.0, 1.0]) * rng.uniform(0.5, math.pi)
        if not obstacles or _arm_clearance(lengths, q, obstacles) > clearance:
            return q
    return None


def goal_case(kind: str, family: str, seed: int, flip: bool = False, near: bool = False):
    """A scenario of ``family``'s scene ``seed`` with a ``kind`` ("joints" / "pose") goal drawn
    from a free configuration; ``flip``: the pose's angle turned by pi (its tip point kept), the
    case a point goal would answer feasible and the pose may not. None when the draw fails."""
    from fibration_ros.core.scene import Query
    base = generated_scene(family, seed)
    if base is None:
        return None
    rng = np.random.default_rng(10_000 + seed)
    q = near_configuration(base, rng) if near else free_configuration(base, rng)
    if q is None:
        return None
    start = base.query.start
    if kind == "joints":
        query = Query.joints(start, tuple(float(v) for v in q), 0.01)
    else:
        points, phi = _joints(base.scene.arm.link_lengths, q)
        theta = float(phi[-1] + (math.pi if flip else 0.0))
        theta = (theta + math.pi) % (2 * math.pi) - math.pi
        query = Query.pose(start, float(points[-1][0]), float(points[-1][1]), theta, 0.02, 0.02)
    suffix = ("_flipped" if flip else "") + ("_near" if near else "")
    return replace(base, name=f"{base.name}_{kind}{suffix}", query=query)
