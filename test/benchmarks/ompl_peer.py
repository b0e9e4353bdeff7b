"""OMPL at its best on our problems, with our validity model (benchmark-only; needs `ompl`, `numba`).

- State space: n SO(2) joints (continuous, like ours), OMPL's compound L1 metric.
- Validity: test/oracles/independent_checker.py's collision predicate compiled with numba
  (compiled_collision.py; test/benchmarks/test_bench_peer.py checks they agree): exact segment geometry,
  closed obstacles, thick links, no self-collision. About 1-2 us per state through the binding.
- Motions: a custom MotionValidator that checks a whole motion in one compiled call, at states so
  close that no arm point moves more than MOTION_STEP (the independent checker's own sampling
  step) between neighbours, end state first and then coarse to fine. Sampled, not proved: every
  path OMPL returns counts only after the independent checker accepts it.
- Goal: the tip within the goal tolerance, as a GoalSampleableRegion whose samples come from
  inverse kinematics, so RRTConnect grows its second tree from goal configurations; a pose goal
  likewise (PoseIKGoal: IK of links 1..n-1 onto the wrist), a joint goal as a GoalState.
- After the first solution, `PathSimplifier.simplifyMax` (what MoveIt does to OMPL's paths by
  default); first-solution time and solution-plus-simplification time are reported apart.
- Scenes with joint limits are not run: SO(2) has no bounds (an interval space would be a
  different peer).

PRM is not offered: its solve() checks for solutions in a second thread, which calls the Python
validity checker while the binding's solve() holds the GIL, and deadlocks. The 2.0.1 bindings have
no multilevel planner (QRRT).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from benchmarks.compiled_collision import CompiledModel
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from fibration_ros.core.scene import Query, Scene

MOTION_STEP = 0.002  # metres an arm point may move between checked states: the checker's max_point_step
PLANNERS = {"RRTConnect": og.RRTConnect, "RRT": og.RRT}
CONFIGURATION = (
    "OMPL 2.0.1 (PyPI) {planner} on n SO(2) joints with a goal region sampled by IK, the collision "
    "predicate compiled with numba (about 1-2 us per state), each motion checked in one compiled "
    f"call at states {1000 * MOTION_STEP:g} mm of arm movement apart, then "
    "PathSimplifier.simplifyMax")

ou.setLogLevel(ou.LOG_NONE)


def _values(state, n: int) -> list[float]:
    return [state[i].value for i in range(n)]


def _tip_pose(lengths, state) -> tuple[float, float, float]:
    """The tip (x, y) and the last link's absolute angle of an OMPL state (plain floats: the
    goal's distance is asked once per sample)."""
    x = y = angle = 0.0
    for i, value in enumerate(_values(state, len(lengths))):
        angle += value
        x += lengths[i] * math.cos(angle)
        y += lengths[i] * math.sin(angle)
    return x, y, angle


class BatchedMotionValidator(ob.MotionValidator):
    """One compiled call per motion; the motion is OMPL's: each joint the short way round."""

    def __init__(self, si, model: CompiledModel, n: int):
        super().__init__(si)
        self.model, self.n = model, n

    def checkMotion(self, s1, s2, last_valid=None):  # noqa: N802 (OMPL's name)
        a = np.array(_values(s1, self.n))
        delta = (np.array(_values(s2, self.n)) - a + math.pi) % (2 * math.pi) - math.pi
        # RRTConnect and the simplifier call the two-state form only; the form that reports the
        # last valid state would need OMPL's pair type, so it is refused rather than half-served.
        if last_valid is not None:
            raise NotImplementedError("checkMotion with lastValid is not used by the peers run here")
        return self.model.motion_free(a, a + delta, MOTION_STEP)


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

    def distanceGoal(self, state):  # noqa: N802
        x, y, _ = _tip_pose(self.lengths, state)
        return math.hypot(x - self.goal[0], y - self.goal[1])

    def maxSampleCount(self):  # noqa: N802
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
            low, high = math.acos(min(max(c_hi, -1.0), 1.0)), math.acos(min(max(c_lo, -1.0), 1.0))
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

    def sampleGoal(self, state):  # noqa: N802
        angles = None
        while angles is None:  # targets outside the reach annulus are drawn again
            angles = self.sample_angles()
        for i, value in enumerate(angles):
            state[i].value = value


class PoseIKGoal(ob.GoalSampleableRegion):
    """A tip pose: the tip within the tolerance of the goal and the last link's absolute angle
    within the orientation tolerance of theta. Samples: an angle theta' within 0.9 of the
    orientation tolerance, then an exact IK sample of links 1..n-1 onto the wrist
    goal - l_n u(theta') (IKGoal's sampler, its target drawn in 0.9 of the tolerance disk), and
    the last joint turning link n to theta'. The distance is the tolerance times the larger of
    the two errors' fractions of their tolerances, so the threshold is met exactly inside both."""

    def __init__(self, si, lengths, goal, tolerance, theta, orientation_tolerance, rng: np.random.Generator):
        super().__init__(si)
        self.setThreshold(tolerance)
        self.lengths = list(lengths)
        self.goal = np.asarray(goal, dtype=float)
        self.theta, self.orientation_tolerance = float(theta), float(orientation_tolerance)
        self.rng = rng
        self.wrist = IKGoal(si, self.lengths[:-1], self.goal, tolerance, rng)

    def distanceGoal(self, state):  # noqa: N802
        x, y, angle = _tip_pose(self.lengths, state)
        miss = math.hypot(x - self.goal[0], y - self.goal[1])
        turn = abs((angle - self.theta + math.pi) % (2 * math.pi) - math.pi)
        return self.getThreshold() * max(miss / self.getThreshold(), turn / self.orientation_tolerance)

    def maxSampleCount(self):  # noqa: N802
        return 10 ** 9

    def sampleGoal(self, state):  # noqa: N802
        for _ in range(10000):
            theta = self.theta + self.rng.uniform(-0.9, 0.9) * self.orientation_tolerance
            self.wrist.goal = self.goal - self.lengths[-1] * np.array([math.cos(theta), math.sin(theta)])
            angles = self.wrist.sample_angles()
            if angles is not None:
                break
        else:
            angles = [0.0] * (len(self.lengths) - 1)
        last = theta - sum(angles)
        for i, value in enumerate(list(angles) + [(last + math.pi) % (2 * math.pi) - math.pi]):
            state[i].value = value


def _goal(si, space, scene: Scene, query: Query, seed: int):
    """OMPL's goal for a query of any kind: IKGoal (a tip point), PoseIKGoal (a tip pose), or a
    GoalState with the joint tolerance as threshold (the compound SO(2) distance is the sum of
    the joints' distances, so within it every joint is within the tolerance)."""
    rng = np.random.default_rng(seed)
    if query.kind == "pose":
        return PoseIKGoal(si, scene.arm.link_lengths, query.goal, query.goal_tolerance, query.goal_theta,
                          query.goal_orientation_tolerance, rng)
    if query.kind == "joints":
        goal = ob.GoalState(si)
        state = space.allocState()
        for i, value in enumerate(query.goal_joints):
            state[i].value = value
        space.enforceBounds(state)
        goal.setState(state)
        goal.setThreshold(query.goal_joint_tolerance)
        return goal
    return IKGoal(si, scene.arm.link_lengths, query.goal, query.goal_tolerance, rng)


@dataclass
class PeerRun:
    planner: str
    outcome: str                   # "feasible" (to be checked) | "timeout" | "gave_up" | "not_run"
    time_s: float                  # solve() until the first solution (or the limit)
    simplify_s: float = 0.0        # simplifyMax on top of that
    states_checked: int = 0        # configurations the compiled predicate evaluated
    positions: np.ndarray | None = None     # the first solution, unwrapped from the start
    simplified: np.ndarray | None = None    # after simplifyMax
    detail: str = ""


def _unwrapped(path, n: int, start) -> np.ndarray:
    raw = np.array([_values(path.getState(i), n) for i in range(path.getStateCount())])
    # OMPL interpolates each joint the short way round; unwrapping makes that the straight
    # joint-space motion, and the offset puts the first point back on the given start.
    unwrapped = np.unwrap(raw, axis=0)
    unwrapped += np.asarray(start) - unwrapped[0]
    unwrapped[0] = start
    return unwrapped


def warm_up() -> float:
    """Load (or compile) the numba functions once per process, so no run pays for it."""
    from fibration_ros.core.scene import Arm, circle_obstacle, polygon_obstacle
    began = time.perf_counter()
    scene = Scene(Arm((1.0, 1.0)), (circle_obstacle((5.0, 0.0), 0.1),
                                     polygon_obstacle([(4, 4), (5, 4), (5, 5)])))
    model = CompiledModel(scene)
    model.collides([0.0, 0.0])
    model.motion_free(np.zeros(2), np.ones(2), MOTION_STEP)
    return time.perf_counter() - began


def plan(scene: Scene, query: Query, planner: str, time_limit: float, seed: int) -> PeerRun:
    """One OMPL run; the caller re-checks ``positions`` and ``simplified`` with the independent checker."""
    n = scene.arm.n
    if scene.arm.limited.any():
        return PeerRun(planner, "not_run", 0.0, detail="joint limits: the SO(2) peer has none")
    model = CompiledModel(scene)
    space = ob.CompoundStateSpace()
    for _ in range(n):
        space.addSubspace(ob.SO2StateSpace(), 1.0)
    space.lock()
    setup = og.SimpleSetup(space)
    setup.setStateValidityChecker(lambda state: not model.collides(_values(state, n)))
    si = setup.getSpaceInformation()
    si.setMotionValidator(BatchedMotionValidator(si, model, n))
    start = space.allocState()
    for i, value in enumerate(query.start):
        start[i].value = value
    space.enforceBounds(start)  # OMPL's SO(2) lives in [-pi, pi); we restore the start's winding
    setup.setStartState(start)
    setup.setGoal(_goal(si, space, scene, query, seed))
    setup.setPlanner(PLANNERS[planner](si))
    setup.setup()
    began = time.perf_counter()
    status = setup.solve(time_limit)
    elapsed = time.perf_counter() - began
    if not setup.haveExactSolutionPath():
        # Stopping well before the limit means OMPL gave up (e.g. no goal state to sample).
        outcome = "timeout" if elapsed >= 0.9 * time_limit else "gave_up"
        return PeerRun(planner, outcome, elapsed, states_checked=model.states_checked, detail=str(status))
    path = setup.getSolutionPath()
    first = _unwrapped(path, n, query.start)
    began = time.perf_counter()
    og.PathSimplifier(si).simplifyMax(path)
    simplify = time.perf_counter() - began
    return PeerRun(planner, "feasible", elapsed, simplify, model.states_checked, first,
                   _unwrapped(path, n, query.start))
