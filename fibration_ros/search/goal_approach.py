"""The approach to a goal configuration along its last link's own axis.

A goal configuration whose last link lies in a pocket or a slot barely wider than the link can be
left only by moving that link along its axis: the tip backs out while the link keeps its angle
and links 1..n-1 carry its pivot straight back. Random tree samples almost never do that (a
straight joint motion turns the pivot off the line, and the link into the walls). So the goal
side of the search gets, with each goal configuration it roots at, the chain of configurations
that back it out (``retraction``), each motion certified like any tree edge; the trees then meet
outside the pocket. It is a guide only: a chain that fails a certification, leaves the limits or
cannot keep up is cut where it fails.
"""
from __future__ import annotations

import numpy as np

from fibration_ros.core.joint_space import JointSpace
from fibration_ros.core.kinematics import damped_pseudo_inverse, joint_positions, point_jacobian

# the chain backs the tip out by the last link's length, in this many steps: a straight joint
# motion between two of them turns the pivot off the axis by about the square of its step over
# the arm's reach (8 steps of 0.1 m: about 1 mm, as wide as a pocket's play; 32 steps: 0.1 mm)
RETRACTION_STEPS = 32
NEWTON_ITERATIONS = 6
# the pivot's error the continuation accepts (m): the certified motions decide, not this
PIVOT_ERROR = 1e-6


def retraction(lengths: np.ndarray, space: JointSpace, goals: np.ndarray,
               steps: int = RETRACTION_STEPS) -> tuple[np.ndarray, np.ndarray, int]:
    """(chains (steps + 1, G, n): each goal backing its last link out along its axis, valid
    (steps + 1, G): which configurations of each chain exist (a prefix: a chain stops where the
    first n-1 links cannot carry the pivot or it leaves the limits), the Newton iterations it
    took (batched over the goals))."""
    lengths = np.asarray(lengths, dtype=float)
    n = len(lengths)
    q = np.array(goals, dtype=float).reshape(-1, n)
    angle = q.sum(axis=1)
    axis = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    pivot = joint_positions(lengths[:-1], q[:, :-1])[:, -1]
    chains, valid = [q.copy()], [np.ones(len(q), dtype=bool)]
    alive, iterations = valid[0].copy(), 0
    for s in np.arange(1, steps + 1) * (lengths[-1] / steps):
        target = pivot - s * axis
        for _ in range(NEWTON_ITERATIONS):
            iterations += 1
            error = target - joint_positions(lengths[:-1], q[:, :-1])[:, -1]
            # a chain already cut stays cut: its rows would only spend the iterations
            moving = alive & (np.linalg.norm(error, axis=1) >= PIVOT_ERROR)
            if not moving.any():
                break
            step = damped_pseudo_inverse(point_jacobian(lengths, q[moving], n - 1), 1e-4) @ error[moving][:, :, None]
            q[moving, :-1] += step[:, :, 0]
        error = target - joint_positions(lengths[:-1], q[:, :-1])[:, -1]
        q[:, -1] = angle - q[:, :-1].sum(axis=1)
        alive &= (np.linalg.norm(error, axis=1) < PIVOT_ERROR) & space.inside(q)
        chains.append(q.copy())
        valid.append(alive.copy())
    return np.array(chains), np.array(valid), iterations
