"""The re-check of the last trajectory after an obstacle change: the part the arm has still to
travel (``remaining_path``), verified among the new obstacles (``verify_rest``), and the verdict
(``Recheck``): kept, invalidated (where it first collides), or nothing to keep."""
from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

from fibration_ros.core.joint_space import joint_delta
from fibration_ros.core.scene import Scene
from fibration_ros.core.verify import Verification, verify_trajectory
from fibration_ros.core.verify_interpolated import with_interpolation
from fibration_ros.planner.plan_request import PlanRequest

# How far (rad, any joint) the arm may be from a trajectory and still be on it.
ON_TRAJECTORY_RAD = 0.05


@dataclass(frozen=True)
class LastPlan:
    """The trajectory a session answered with last (``positions``, None when that answer was
    none), what it was planned for, and the obstacle set it is known to be valid for."""

    scene: Scene
    positions: np.ndarray | None
    request: PlanRequest
    # positions[verified_from:] (and the motions among them) are verified among scene's
    # obstacles: all of a new trajectory, the rest from where the arm was for a kept one
    verified_from: int = 0
    # (times, positions, velocities, accelerations) as answered (Trajectory.motion): a re-check
    # verifies the controller's interpolation of them too, not only the straight motions
    motion: tuple | None = None

    def interpolation_from(self, scene: Scene, verdict: Verification, first: int) -> Verification:
        """``verdict`` joined with the interpolated motion's, from interval ``first`` on."""
        if self.motion is None:
            return verdict
        return with_interpolation(scene, verdict, *self.motion, first=max(first, 0))


class Verdict(str, Enum):
    NOTHING = "nothing"          # no trajectory of this arm to re-check, or no change to check
    VALID = "valid"              # still valid, but not kept (its goal, settings or the arm moved on)
    KEPT = "kept"                # valid from where the arm is, and kept as the answer
    INVALIDATED = "invalidated"  # the new obstacles block it


@dataclass(frozen=True)
class Recheck:
    """A re-check's answer: the verdict, and for a kept trajectory where the arm rejoins it,
    for an invalidated one where it fails (``from_arm``: its rest from where the arm is was
    checked, not all of it)."""

    verdict: Verdict
    positions: np.ndarray | None = None      # the kept trajectory
    rejoined_at: tuple[float, ...] | None = None
    failed_segment: int | None = None
    min_clearance: float | None = None
    from_arm: bool = False


def remaining_path(positions: np.ndarray, q, limited: np.ndarray | None = None,
                   tolerance: float = ON_TRAJECTORY_RAD):
    """What is left of a trajectory for an arm at q: q, the trajectory's earliest point within
    ``tolerance`` of q (max-joint; continuous joints modulo 2 pi, ``limited`` ones as they are:
    a turn away is not on the trajectory for them), and the waypoints after it; None when no
    point of it is that close (the arm is not on it, so nothing is left to keep).
    The earliest close point, not the closest: should the trajectory pass near q twice, the
    path from the first pass on contains the rest from wherever the arm really is, so
    checking it is the safe side."""
    positions = np.asarray(positions, dtype=float)
    q = np.asarray(q, dtype=float)
    if len(positions) == 1:
        offsets, segments = np.zeros(1), np.zeros(1, dtype=int)
    else:
        steps = np.abs(np.diff(positions, axis=0)).max(axis=1)
        counts = np.maximum(1, np.ceil(steps / (tolerance / 2)).astype(int))
        segments = np.repeat(np.arange(len(counts)), counts)
        offsets = np.concatenate([np.arange(c) / c for c in counts])
        segments, offsets = np.append(segments, len(counts) - 1), np.append(offsets, 1.0)
    ends = np.minimum(segments + 1, len(positions) - 1)
    samples = positions[segments] + offsets[:, None] * (positions[ends] - positions[segments])
    wrapped = joint_delta(samples, q, limited)
    near = np.flatnonzero(np.abs(wrapped).max(axis=1) <= tolerance)
    if not near.size:
        return None
    first = near[0]
    here = samples[first] + wrapped[first]  # q, as the angle next to the trajectory
    return np.vstack([here, samples[first], positions[segments[first] + 1:]])


def verify_rest(last: LastPlan, rest, scene: Scene) -> tuple[Verification, int]:
    """The verdict on the rest (all of the trajectory when rest is None) among ``scene``'s
    obstacles, and the index of the trajectory's positions that the rest rejoins: its straight
    motions first (``straight_rest``), then what the controller executes, the published
    interpolation from the interval the arm is in on (interval joined - 1 ends at
    positions[joined]). Where only obstacles were removed since it was last verified, the
    interpolation stays verified (it met none of a larger set)."""
    verdict, joined, added = straight_rest(last, rest, scene)
    if verdict.ok and added:
        verdict = last.interpolation_from(scene, verdict, joined - 1)
    return verdict, joined


def straight_rest(last: LastPlan, rest, scene: Scene) -> tuple[Verification, int, bool]:
    """The verdict on the rest's straight motions, the index it rejoins, and whether ``scene``
    holds obstacles the trajectory was not verified among.

    rest[2:] is positions[joined:]: the same numbers, known valid among last.scene's obstacles
    from verified_from on. When the rest rejoins there, only the obstacles not in last.scene can
    make those motions collide (the arm meets a set of obstacles only where it meets one of
    them), so they alone are checked; the first motions, from where the arm is onto the
    trajectory, are new and checked against all."""
    if rest is None:
        return verify_trajectory(scene, last.positions), 0, True
    joined = len(last.positions) - (len(rest) - 2)
    if scene.arm != last.scene.arm or joined < last.verified_from or len(rest) < 4:
        return verify_trajectory(scene, rest), joined, True
    head = verify_trajectory(scene, rest[:3])
    known = set(last.scene.obstacles)
    added = tuple(o for o in scene.obstacles if o not in known)
    if not head.ok or not added:
        return head, joined, bool(added)
    tail = verify_trajectory(Scene(scene.arm, added), rest[2:])
    return Verification(tail.ok, min(head.min_clearance, tail.min_clearance),
                        None if tail.ok else tail.failed_segment + 2,
                        head.link_checks + tail.link_checks, tail.detail), joined, True
