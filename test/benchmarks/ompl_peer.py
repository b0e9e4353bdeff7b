"""OMPL's sampling planners on our problems, with our validity model (benchmark-only; needs `ompl`).

- State space: n SO(2) joints (continuous, like ours), OMPL's compound L1 metric.
- Validity: the independent checker's collision predicate for one configuration (exact segment
  geometry, closed obstacles, thick links via distance <= link_radius), no self-collision.
- Motion checks: OMPL's discrete validator, at a resolution such that no arm point moves more than
  MOTION_STEP between checked states (moving joints by an L1 distance d moves no point more than
  d * total length). Its answers are still re-checked: a returned path counts only after
  the independent checker accepts it.
- Goal: the tip within the goal tolerance, as a GoalSampleableRegion whose samples come from
  inverse kinematics, so bidirectional planners (RRTConnect, PRM) can grow trees from the goal.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import shapely
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from fibration_ros.scene import Query, Scene
from independent_checker import Clearance

MOTION_STEP = 0.005  # metres an arm point may move between OMPL's motion-check samples
# PRM is left out: its solve() checks for solutions in a second thread, which calls our Python
# validity checker while the binding's solve() still holds the GIL, and deadlocks. No multilevel
# planner (QRRT) is in the 2.0.1 bindings.
PLANNERS = {"RRTConnect": og.RRTConnect, "RRT": og.RRT}

ou.setLogLevel(ou.LOG_NONE)


class CollisionModel:
    """Does one configuration collide? The same predicate as test/independent_checker.py."""

    def __init__(self, scene: Scene):
        # the checker's compiled obstacles; this class only adds OMPL's fast one-state test
        model = Clearance(scene)
        self.lengths, self.radius, self.polygons = model.lengths, model.radius, model.polygons
        self.centers, self.reach = model.centers, model.circle_radii + model.radius
        self.link_checks = 0

    def points(self, q) -> np.ndarray:
        angles = np.cumsum(q)
        steps = np.stack([np.cos(angles), np.sin(angles)], axis=1) * self.lengths[:, None]
        return np.vstack([np.zeros((1, 2)), np.cumsum(steps, axis=0)])

    def collides(self, q) -> bool:
        self.link_checks += len(self.lengths)
        p = self.points(q)
        a, ab = p[:-1], p[1:] - p[:-1]
        if len(self.reach):
            ap = self.centers[None, :, :] - a[:, None, :]
            t = np.clip(np.einsum("lcd,ld->lc", ap, ab) / np.einsum("ld,ld->l", ab, ab)[:, None], 0, 1)
            gap = ap - t[..., None] * ab[:, None, :]
            if np.any(np.einsum("lcd,lcd->lc", gap, gap) <= self.reach[None, :] ** 2):
                return True
        if len(self.polygons):
            links = shapely.linestrings(np.stack([a, p[1:]], axis=1))
            test = (shapely.dwithin(links[:, None], self.polygons[None, :], self.radius)
                    if self.radius > 0 else shapely.intersects(links[:, None], self.polygons[None, :]))
            if np.any(test):
                return True
        return False


def _values(state, n: int) -> list[float]:
    return [state[i].value for i in range(n)]


class IKGoal(ob.GoalSampleableRegion):
    """Tip within tolerance of the goal; samples are random exact inverse-kinematics solutions."""

    def __init__(self, si, lengths, goal, tolerance, rng: np.random.Generator):
        super().__init__(si)
        self.setThreshold(tolerance)
        self.lengths = list(lengths)
        self.goal = np.asarray(goal, dtype=float)
        self.rng = rng
        n = len(self.lengths)
        # Annulus of tip positions the links after k can reach: [inner_k, outer_k].
        self.outer = [sum(self.lengths[k:]) for k in range(n + 1)]
        self.inner = [max(0.0, 2 * max(self.lengths[k:], default=0.0) - self.outer[k])
                      for k in range(n + 1)]
        # No IK solution at all (goal disk outside the reach annulus): offer no goal samples,
        # so the planners search until their time limit instead of waiting on the sampler.
        distance = float(np.hypot(*self.goal))
        self.samples = 10 ** 9 if (distance - 0.9 * tolerance <= self.outer[0]
                                   and distance + 0.9 * tolerance >= self.inner[0]) else 0

    def distanceGoal(self, state):
        n = len(self.lengths)
        x = y = angle = 0.0
        for i, value in enumerate(_values(state, n)):
            angle += value
            x += self.lengths[i] * math.cos(angle)
            y += self.lengths[i] * math.sin(angle)
        return math.hypot(x - self.goal[0], y - self.goal[1])

    def maxSampleCount(self):
        return self.samples  # a continuum of IK solutions, or none

    def sample_angles(self) -> list[float] | None:
        n = len(self.lengths)
        # Aim at a random point of the tolerance disk (the goal itself may lie just beyond reach).
        radius, angle = 0.9 * self.getThreshold() * math.sqrt(self.rng.random()), self.rng.uniform(0, 2 * math.pi)
        target = self.goal + radius * np.array([math.cos(angle), math.sin(angle)])
        if not self.inner[0] <= float(np.hypot(*target)) <= self.outer[0]:
            return None
        point, absolute = np.zeros(2), []
        for k in range(n - 2):
            # Link k+1's absolute angle theta keeps the goal within the annulus the remaining
            # links reach iff cos(theta - phi) lies in [c_lo, c_hi] (law of cosines); sample that
            # arc directly, so near-singular goals (at full reach) never stall the sampler.
            d_vec = target - point
            d, phi, l = float(np.hypot(*d_vec)) + 1e-12, math.atan2(d_vec[1], d_vec[0]), self.lengths[k]
            c_lo = (d * d + l * l - self.outer[k + 1] ** 2) / (2 * d * l)
            c_hi = (d * d + l * l - self.inner[k + 1] ** 2) / (2 * d * l)
            if c_lo > 1.0 + 1e-9 or c_hi < -1.0 - 1e-9:  # slack for goals at full reach
                return None
            low, high = math.acos(min(c_hi, 1.0)), math.acos(max(c_lo, -1.0))
            theta = phi + self.rng.choice([-1.0, 1.0]) * self.rng.uniform(low, high)
            point = point + l * np.array([math.cos(theta), math.sin(theta)])
            absolute.append(theta)
        a, b = self.lengths[-2], self.lengths[-1]
        d = target - point
        distance = float(np.hypot(*d))
        cos_elbow = (distance ** 2 - a * a - b * b) / (2 * a * b)
        if abs(cos_elbow) > 1 + 1e-9:
            return None
        elbow = self.rng.choice([-1.0, 1.0]) * math.acos(max(-1.0, min(1.0, cos_elbow)))
        first = math.atan2(d[1], d[0]) - math.atan2(b * math.sin(elbow), a + b * math.cos(elbow))
        absolute += [first, first + elbow]
        relative = np.diff(np.concatenate([[0.0], absolute]))
        return list((relative + math.pi) % (2 * math.pi) - math.pi)

    def sampleGoal(self, state):
        angles = None
        while angles is None:  # targets outside the reach annulus are drawn again
            angles = self.sample_angles()
        for i, value in enumerate(angles):
            state[i].value = value


@dataclass
class PeerRun:
    planner: str
    outcome: str            # "feasible" (to be checked) | "timeout" | "gave_up"
    time_s: float
    link_checks: int
    positions: np.ndarray | None
    detail: str = ""


def plan(scene: Scene, query: Query, planner: str, time_limit: float, seed: int) -> PeerRun:
    """One OMPL run; the caller re-checks ``positions`` with the independent checker."""
    n = scene.arm.n
    model = CollisionModel(scene)
    space = ob.CompoundStateSpace()
    for _ in range(n):
        space.addSubspace(ob.SO2StateSpace(), 1.0)
    space.lock()
    setup = og.SimpleSetup(space)
    setup.setStateValidityChecker(lambda state: not model.collides(_values(state, n)))
    si = setup.getSpaceInformation()
    si.setStateValidityCheckingResolution(MOTION_STEP / scene.arm.total_length / space.getMaximumExtent())
    start = space.allocState()
    for i, value in enumerate(query.start):
        start[i].value = value
    space.enforceBounds(start)  # OMPL's SO(2) lives in [-pi, pi); we restore the start's winding
    setup.setStartState(start)
    goal = IKGoal(si, scene.arm.link_lengths, query.goal, query.goal_tolerance,
                  np.random.default_rng(seed))
    setup.setGoal(goal)
    setup.setPlanner(PLANNERS[planner](si))
    began = time.perf_counter()
    status = setup.solve(time_limit)
    elapsed = time.perf_counter() - began
    if not setup.haveExactSolutionPath():
        # Stopping well before the limit means OMPL gave up (e.g. no goal state to sample).
        outcome = "timeout" if elapsed >= 0.9 * time_limit else "gave_up"
        return PeerRun(planner, outcome, elapsed, model.link_checks, None, str(status))
    path = setup.getSolutionPath()
    raw = np.array([_values(path.getState(i), n) for i in range(path.getStateCount())])
    # OMPL interpolates each joint the short way round; unwrapping makes that the straight
    # joint-space motion, and the offset puts the first point back on the given start.
    unwrapped = np.unwrap(raw, axis=0)
    unwrapped += np.asarray(query.start) - unwrapped[0]
    unwrapped[0] = query.start
    return PeerRun(planner, "feasible", elapsed, model.link_checks, unwrapped)
