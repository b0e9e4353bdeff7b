"""Goal configurations drawn continuously across the goal's self-motion manifold.

The tip-at-goal configurations of a redundant arm form a manifold (one per det J branch of the
2R base, and more pieces where obstacles cut it). A fixed handful of them can all lie where the
start cannot go, so the sampler is called again and again while the search runs: each draw runs
batched damped Newton from fresh seeds -- the start and small perturbations of it, stage
representatives near the goal (hints), random points of the limit box in both det J branches,
and null-space walks from the goal configurations found so far (moves along the manifold) --
and returns the collision-free, in-limits configurations not close to earlier ones.

The first draw also solves from the start with its first k joints held (k = 1 .. n-1): those
links do not move at all, so a start whose base links sit in a slot a hair wider than they are
(clearance 1e-7) still gets the goal configurations that turn only the distal joints. A free
Newton step would move every joint a little and push those links into the slot's walls.
"""
from __future__ import annotations

import numpy as np

from fibration_ros.core.joint_space import JointSpace, joint_delta
from fibration_ros.core.kinematics import damped_pseudo_inverse, joint_positions, point_jacobian, tip_surely_within
from fibration_ros.core.verify import ArmChecker

NEWTON_ITERATIONS = 40
# a row whose tip error has not fallen by a tenth over this many iterations is given up: a seed
# that cannot reach the goal (held joints, a singular pose) stalls, while converging ones shrink
# their error by far more; without it the few stalled rows kept the batch iterating to the end
STALL_WINDOW = 6
# two goal configurations closer than this (rad, largest joint difference) count as one
DISTINCT = 0.05
# the second draw's seeds that also solve for the start's last-link angle (``_start_angle``): the
# first draw's straight motions answer most queries without them, and an easy query's first draw is
# most of its search
WRIST_SEEDS = 8


def newton_target(lengths, goal: np.ndarray, tolerance: float) -> tuple[np.ndarray, float]:
    """(the point the Newton aims the tip at, the error it accepts there): the goal, within a
    fifth of the tolerance; but a goal beyond the reach's outer circle by more than a tenth of
    the tolerance (the tolerance disk still reaching in), or inside its inner one by as much,
    is moved onto a reachable radius inside the tolerance disk. Aimed at such a goal itself the
    tip stalls at the straight (or folded) arm, a singular pose farther from the goal than the
    error it may accept (a 24 m arm and a goal 24.01 m out with a 0.02 m tolerance got no goal
    configuration at all, though the straight arm's tip lies 0.01 m from the goal). A goal on
    the circle is left where it is: the straight arm may reach it only at a corner of the joint
    limits, from which no point inside the circle on the goal's ray is reachable.

    Outer side, the goal d = |goal| from the base, the reach L, excess e = d - L < tol: the
    target lies at radius L - (tol - e) / 2 on the goal's ray, (tol + e) / 2 from the goal, and
    the accepted error (tol - e) / 4 (at most tol / 5) keeps every accepted tip within
    3 tol / 4 + e / 4 < tol of the goal; the inner circle likewise. A guide only: every goal
    configuration's tip is checked against the tolerance again before an answer is given."""
    lengths = np.asarray(lengths, dtype=float)
    goal = np.asarray(goal, dtype=float)
    total = float(lengths.sum())
    inner = max(0.0, 2 * float(lengths.max()) - total)
    distance = float(np.hypot(*goal))
    direction = goal / distance if distance > 0 else np.array([1.0, 0.0])
    accept = 0.2 * tolerance
    if total + 0.1 * tolerance < distance < total + tolerance:
        slack = tolerance - (distance - total)
        return direction * (total - 0.5 * slack), min(accept, 0.25 * slack)
    if inner - tolerance < distance < inner - 0.1 * tolerance:
        slack = tolerance - (inner - distance)
        return direction * (inner + 0.5 * slack), min(accept, 0.25 * slack)
    return goal, accept


class BatchedNewton:
    """The damped Newton the samplers solve with, batched over seeds, inside ``space``'s limits;
    it counts its work (``newton_iterations``, ``newton_work``) for the work clock."""

    space: JointSpace
    newton_iterations: int
    newton_work: int

    def _newton_on(self, q: np.ndarray, held: np.ndarray, lengths, target, accept) -> np.ndarray:
        """Batched damped Newton onto the goal; the rows that reach it (within a fifth of the
        tolerance). Only unconverged rows iterate; a held joint's Jacobian column is zero, so
        it does not move; limited joints are kept in their box. The tip and its 2 x n Jacobian
        come from one cumulative sum of the absolute angles (the general kinematics functions
        cost 3x more here, and this runs 40 times per draw)."""
        q = self._nearest_in_limits(q)
        free = ~held
        done = np.zeros(len(q), dtype=bool)
        given_up = np.zeros(len(q), dtype=bool)
        checkpoint = np.full(len(q), np.inf)
        damping = 0.01 ** 2
        for iteration in range(NEWTON_ITERATIONS):
            live = np.nonzero(~(done | given_up))[0]
            if not len(live):
                break
            self.newton_iterations += 1
            self.newton_work += len(live) * q.shape[1]
            phi = np.cumsum(q[live], axis=1)
            x, y = lengths * np.cos(phi), lengths * np.sin(phi)
            error_x, error_y = target[0] - x.sum(axis=1), target[1] - y.sum(axis=1)
            error = np.hypot(error_x, error_y)
            converged = error < accept
            done[live[converged]] = True
            if iteration % STALL_WINDOW == STALL_WINDOW - 1:
                given_up[live[~converged & (error > 0.9 * checkpoint[live])]] = True
                checkpoint[live] = error
            keep = ~converged
            live, x, y, error_x, error_y = live[keep], x[keep], y[keep], error_x[keep], error_y[keep]
            if not len(live):
                break
            # column i of J: the sum over k >= i of l_k (-sin phi_k, cos phi_k)
            jx = -np.cumsum(y[:, ::-1], axis=1)[:, ::-1] * free[live]
            jy = np.cumsum(x[:, ::-1], axis=1)[:, ::-1] * free[live]
            a = (jx * jx).sum(axis=1) + damping
            b = (jx * jy).sum(axis=1)
            c = (jy * jy).sum(axis=1) + damping
            determinant = a * c - b * b
            # step = J^T (J J^T + damping I)^-1 error
            u = (c * error_x - b * error_y) / determinant
            v = (a * error_y - b * error_x) / determinant
            step = jx * u[:, None] + jy * v[:, None]
            step *= np.minimum(1.0, 0.3 / np.maximum(np.abs(step).max(axis=1, keepdims=True), 1e-12))
            # q is inside the box and a step is at most 0.3 rad, so the plain clip is the
            # nearest limit (a 2 pi shift first would send a step past the lower limit to the
            # upper one)
            q[live] = self.space.clip(q[live] + step)
        return q[done]

    def _nearest_in_limits(self, q: np.ndarray) -> np.ndarray:
        """Each limited angle's copy inside its limits, or else the limit nearest round the
        circle: the copy within pi of the limits' middle, clipped (past the upper limit on that
        copy is nearer to it than to the lower one)."""
        if not self.space.any_limited:
            return np.array(q, dtype=float)
        space = self.space
        q = space.into_limits(q)[0]
        middle = 0.5 * (np.where(space.limited, space.lower, 0.0) + np.where(space.limited, space.upper, 0.0))
        centred = middle + (q - middle + np.pi) % (2 * np.pi) - np.pi
        outside = space.limited & ((q < space.lower) | (q > space.upper))
        return space.clip(np.where(outside, centred, q))


class GoalSampler(BatchedNewton):
    """Goal configurations, drawn again and again while the search runs: each one collision-free,
    inside the limits, with the tip within the tolerance of the goal, and not close to one found
    before (seeds from both det J branches)."""

    def __init__(self, checker: ArmChecker, space: JointSpace, goal, tolerance: float, start: np.ndarray,
                 rng: np.random.Generator, reached=None):
        """``reached(q)``: the goal's own test (``Query.reached``) for a pose or joint goal;
        None: the tip within ``tolerance`` of ``goal``."""
        self.checker, self.space, self.rng = checker, space, rng
        self._reached = reached
        self.lengths = checker.lengths
        self.goal = np.asarray(goal, dtype=float)
        self.tolerance = tolerance
        self.start = np.asarray(start, dtype=float)
        self.target, self.accept = newton_target(self.lengths, self.goal, tolerance)
        self.found = np.zeros((0, len(self.lengths)))
        self.tight_clearance = 0.0   # see ``_free``
        self.draws = 0
        self.seeds_tried = 0
        # the draws' cost (see work_clock): Newton iterations, and (row, joint) pairs they stepped
        self.newton_iterations = 0
        self.newton_work = 0

    @property
    def branches(self) -> dict[str, int]:
        """How many goal configurations lie in each det J branch of the 2R base."""
        up = int((np.sin(self.found[:, 1]) >= 0).sum())
        return {"elbow_up": up, "elbow_down": len(self.found) - up}

    def _seeds(self, count: int, hints: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """(seeds, held): held[i, j] keeps joint j of seed i where it is during the Newton."""
        n = len(self.lengths)
        parts = [np.zeros((0, n)) if hints is None else np.asarray(hints, dtype=float).reshape(-1, n)]
        held = np.zeros((0, n), dtype=bool)
        if self.draws == 0:
            # the start with its first k joints held, k = 1 .. n-1 (first rows: see ``_newton``)
            held = np.arange(n)[None, :] < np.arange(1, n)[:, None]
            parts.insert(0, np.repeat(self.start[None], len(held), axis=0))
            parts.append(self.start[None])
            parts.append(self.start + self.rng.normal(0.0, 0.5, (count // 2, n)))
        elif len(self.found):
            # walks along the manifold: random null-space moves from known goal configurations
            origin = self.found[self.rng.integers(0, len(self.found), count // 2)]
            jacobian = point_jacobian(self.lengths, origin, n)
            move = self.rng.normal(0.0, 0.6, origin.shape)
            move -= np.einsum("bkj,bj->bk", damped_pseudo_inverse(jacobian, 1e-3), np.einsum("bjk,bk->bj", jacobian, move))
            parts.append(origin + move)
        random = self.space.sample(self.rng, max(0, count - sum(len(p) for p in parts)))
        # both det J branches of the 2R base get seeds
        random[1::2, 1] = -random[1::2, 1]
        parts.append(self.space.clip(random))
        seeds = np.vstack(parts)
        return seeds, np.vstack([held, np.zeros((len(seeds) - len(held), n), dtype=bool)])

    def draw(self, count: int = 64, hints: np.ndarray | None = None, limit: int | None = None) -> np.ndarray:
        """New goal configurations (the nearest copies to the start, inside the limits), the
        ones whose arm lies closest to the start's first; at most ``limit``."""
        q, held = self._seeds(count, hints)
        self.draws += 1
        self.seeds_tried += len(q)
        q = self._newton(q, held)
        if not len(q):
            return q
        q = self._free(q)
        q = self.space.toward(self.start, q)     # nearest copy on continuous joints
        q, inside = self._into_limits(q)
        q = q[inside]
        # the answer's own test of the tip, on these very angles (2 pi shifts move a float tip):
        # the Newton's sum can round onto a goal the final check misses (a 1e-300 tolerance
        # took a path search and its polish to a final verification that failed)
        q = q[self.satisfied(q)]
        if len(q) and len(self.found):
            close = self._close(self.found, q).any(axis=1)
            q = q[~close]
        if len(q) > 1:
            # distinct among themselves: greedily, in order, over one table of the pairs
            close = self._close(q, q)
            keep = np.ones(len(q), dtype=bool)
            for i in range(1, len(q)):
                keep[i] = not (close[i, :i] & keep[:i]).any()
            q = q[keep]
        points = joint_positions(self.lengths, q)[:, 1:]
        spread = np.abs(points - joint_positions(self.lengths, self.start)[1:]).sum(axis=(1, 2))
        q = q[np.argsort(spread)][:limit]
        self.found = np.vstack([self.found, q])
        return q

    def _free(self, q: np.ndarray) -> np.ndarray:
        """The configurations free by the checker's safety margin; of those free only closer
        than it, the largest clearance is kept (``tight_clearance``): a goal set that lies that
        close to the obstacles (a pocket barely wider than the link) needs a smaller margin."""
        clearance = self.checker.link_clearances(q).min(axis=1) if len(q) else np.zeros(0)
        margin = self.checker.radius - self.checker.scene.arm.link_radius
        tight = clearance[(clearance <= 0) & (clearance + margin > 0)] + margin
        if len(tight):
            self.tight_clearance = max(self.tight_clearance, float(tight.max()))
        return q[clearance > 0]

    def _into_limits(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A tip goal's configurations on limited joints: the copy inside the limits (an angle
        and its 2 pi copies are one pose)."""
        return self.space.into_limits(q)

    def _close(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(len(b), len(a)) bool: b[i] within DISTINCT of a[j] on every joint (by ``delta``).
        Joint by joint, on the pairs still close: most pairs part on the first joints, where the
        whole (pairs x joints) table cost a 100R draw 16 ms."""
        close = np.zeros((len(b), len(a)), dtype=bool)
        rows, cols = (index.ravel() for index in np.indices(close.shape))
        limited = self.space.limited if self.space.any_limited else None
        for k in range(a.shape[1]):
            if not len(rows):
                return close
            step = joint_delta(a[cols, k], b[rows, k], None if limited is None else limited[k])
            near = np.abs(step) < DISTINCT
            rows, cols = rows[near], cols[near]
        close[rows, cols] = True
        return close

    def satisfied(self, q: np.ndarray) -> np.ndarray:
        """(...,) bool: the answer's own goal test on these very angles (``Query.reached``)."""
        if self._reached is not None:
            return self._reached(q)
        return tip_surely_within(self.lengths, q, self.goal, self.tolerance)

    def _newton(self, q: np.ndarray, held: np.ndarray) -> np.ndarray:
        found = self._newton_on(q, held, self.lengths, self.target, self.accept)
        if self.draws != 2 or len(self.lengths) < 3:
            return found
        return np.vstack([found, self._start_angle(q[:WRIST_SEEDS])])

    def _start_angle(self, seeds: np.ndarray) -> np.ndarray:
        """Goal configurations whose last link keeps the start's angle (links 1..n-1 onto the
        wrist point that angle leaves, the last joint setting the angle): the arm whose last
        link sits in a slot or pocket needs no turn of it, only the way along its axis."""
        n = len(self.lengths)
        angle = float(self.start.sum())
        wrist = self.goal - self.lengths[-1] * np.array([np.cos(angle), np.sin(angle)])
        target, accept = newton_target(self.lengths[:-1], wrist, self.tolerance)
        space, self.space = self.space, _Proximal(self.space, n - 1)
        try:
            proximal = self._newton_on(seeds[:, :n - 1], np.zeros((len(seeds), n - 1), dtype=bool),
                                       self.lengths[:-1], target, accept)
        finally:
            self.space = space
        return np.hstack([proximal, (angle - proximal.sum(axis=1))[:, None]])

class PoseGoalSampler(GoalSampler):
    """Goal configurations of a tip-pose goal (tip within ``tolerance`` of ``goal``, the last
    link's absolute angle within ``orientation_tolerance`` of ``theta``): the first n-1 links'
    Newton aims their tip at the wrist ``goal - l_n (cos theta, sin theta)``, and the last joint
    then sets the last link's angle to theta exactly (q_n = theta - q_1 - .. - q_(n-1)), so the
    tip misses the goal by what the wrist misses the wrist point. The seeds, limits, distinct
    test and ordering are the point sampler's; the test is the pose's."""

    def __init__(self, checker: ArmChecker, space: JointSpace, goal, tolerance: float, theta: float,
                 orientation_tolerance: float, start: np.ndarray, rng: np.random.Generator, reached):
        super().__init__(checker, space, goal, tolerance, start, rng, reached)
        self.theta, self.orientation_tolerance = float(theta), float(orientation_tolerance)
        self.wrist = self.goal - self.lengths[-1] * np.array([np.cos(self.theta), np.sin(self.theta)])
        self.wrist_target, self.wrist_accept = newton_target(self.lengths[:-1], self.wrist, tolerance)

    def _newton(self, q: np.ndarray, held: np.ndarray) -> np.ndarray:
        """Both solvers from every seed (after the first draw): the pose's own Newton (tip and angle, every free joint
        taking its least share of the turn, so the arm near the start stays near it) and the
        wrist's (links 1..n-1 onto the wrist, the last joint taking the whole turn)."""
        n = len(self.lengths)
        q = np.array(q, dtype=float)
        whole = self._pose_newton(q.copy(), held)
        if n == 2:
            # two joints cannot turn the tip onto the goal and the last link onto theta at once:
            # the tip's solutions whose angle lies within the tolerance are the pose's
            # (``draw`` keeps only those that satisfy it)
            return np.vstack([whole, self._newton_on(q.copy(), held, self.lengths, self.target, self.accept)])
        if self.draws <= 1:
            # the first draw (the direct motion's): the least turns from the start only, at
            # half the cost; the wrist's solutions join from the next draw on
            return whole
        keep = ~held[:, :n - 1].all(axis=1)   # a seed with all of links 1..n-1 held cannot move
        q, held = q[keep], held[keep]
        proximal = self._newton_on_proximal(q, held)
        if not len(proximal):
            return whole
        last = self.theta - proximal.sum(axis=1)
        return np.vstack([whole, np.hstack([proximal, last[:, None]])])

    def _pose_newton(self, q: np.ndarray, held: np.ndarray) -> np.ndarray:
        """Batched damped Newton on the pose's three equations (tip x, y and the last link's
        angle, whose Jacobian row is 1 for every free joint); the rows that reach it (the tip
        within a fifth of the tolerance, the angle within a fifth of its tolerance)."""
        lengths = self.lengths
        q = self._nearest_in_limits(q)
        free = (~held).astype(float)
        done = np.zeros(len(q), dtype=bool)
        damping = 0.01 ** 2
        for _ in range(NEWTON_ITERATIONS):
            live = np.nonzero(~done)[0]
            if not len(live):
                break
            self.newton_iterations += 1
            self.newton_work += len(live) * q.shape[1]
            phi = np.cumsum(q[live], axis=1)
            x, y = lengths * np.cos(phi), lengths * np.sin(phi)
            error = np.stack([self.target[0] - x.sum(axis=1), self.target[1] - y.sum(axis=1),
                              (self.theta - phi[:, -1] + np.pi) % (2 * np.pi) - np.pi], axis=1)
            converged = ((np.hypot(error[:, 0], error[:, 1]) < self.accept)
                         & (np.abs(error[:, 2]) < 0.2 * self.orientation_tolerance))
            done[live[converged]] = True
            keep = ~converged
            live, x, y, error = live[keep], x[keep], y[keep], error[keep]
            if not len(live):
                break
            jacobian = np.stack([-np.cumsum(y[:, ::-1], axis=1)[:, ::-1], np.cumsum(x[:, ::-1], axis=1)[:, ::-1],
                                 np.ones_like(x)], axis=1) * free[live][:, None, :]
            system = jacobian @ jacobian.transpose(0, 2, 1) + damping * np.eye(3)
            step = np.einsum("bkj,bk->bj", jacobian, np.linalg.solve(system, error[:, :, None])[:, :, 0])
            step *= np.minimum(1.0, 0.3 / np.maximum(np.abs(step).max(axis=1, keepdims=True), 1e-12))
            q[live] = self.space.clip(q[live] + step)
        return q[done]

    def _newton_on_proximal(self, q: np.ndarray, held: np.ndarray) -> np.ndarray:
        n = len(self.lengths)
        # the limits of joints 1..n-1 only: the last joint is set afterwards (into_limits checks it)
        space, self.space = self.space, _Proximal(self.space, n - 1)
        try:
            return self._newton_on(q[:, :n - 1], held[:, :n - 1], self.lengths[:-1], self.wrist_target,
                                   self.wrist_accept)
        finally:
            self.space = space


class _Proximal:
    """The first ``k`` joints of a JointSpace (what the Newton reads of it)."""

    def __init__(self, space: JointSpace, k: int):
        self.limited, self.lower, self.upper = space.limited[:k], space.lower[:k], space.upper[:k]
        self.any_limited = bool(self.limited.any())

    def into_limits(self, q):
        return JointSpace.into_limits(self, q)

    def inside(self, q):
        return JointSpace.inside(self, q)

    def clip(self, q):
        return JointSpace.clip(self, q)


class JointGoalSampler(GoalSampler):
    """Goal configurations of a joint goal: the start when it already meets the goal, the target
    itself (the copy nearest the start on continuous joints), then random points of the
    tolerance box; every one clipped into the limits (a box straddling a limit keeps its part
    inside) and tested like any goal configuration (free, inside the limits, inside the box).

    A limited joint's goal is that joint value, not an angle: its 2 pi copies are other states of
    the joint (a joint limited to [-3.5, 3.5] at 3.0 is not at 3.0 - 2 pi), so they are never
    shifted by whole turns (``_into_limits``)."""

    def __init__(self, checker: ArmChecker, space: JointSpace, target, tolerance: float, start: np.ndarray,
                 rng: np.random.Generator, tip_goal, tip_tolerance: float, reached):
        super().__init__(checker, space, tip_goal, tip_tolerance, start, rng, reached)
        self.target_q = np.asarray(target, dtype=float)
        self.joint_tolerance = float(tolerance)

    def _seeds(self, count: int, hints: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        n = len(self.lengths)
        box = self.target_q + self.rng.uniform(-0.9, 0.9, (max(1, count // 4), n)) * self.joint_tolerance
        seeds = np.vstack([self.start[None], self.target_q[None], box]) if self.draws == 0 else box
        return self.space.clip(seeds), np.zeros(seeds.shape, dtype=bool)

    def _into_limits(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return q, self.space.inside(q)

    def _newton(self, q: np.ndarray, held: np.ndarray) -> np.ndarray:
        return np.array(q, dtype=float)


def goal_configurations(checker: ArmChecker, goal: np.ndarray, tolerance: float, start: np.ndarray,
                        count: int, rng: np.random.Generator, seeds: int = 192,
                        hints: np.ndarray | None = None) -> np.ndarray:
    """One draw of at most ``count`` goal configurations (the closest to the start first)."""
    sampler = GoalSampler(checker, JointSpace(checker.scene.arm), goal, tolerance, start, rng)
    return sampler.draw(seeds, hints, limit=count)
