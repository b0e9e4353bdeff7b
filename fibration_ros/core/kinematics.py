"""Forward kinematics, Jacobians and displacement bounds of a planar serial arm.

Joint i rotates link i relative to link i-1, so link k's absolute orientation is q_1 + ... + q_k.
All functions broadcast over leading axes of ``q``.
"""
from __future__ import annotations

import math

import numpy as np


def wrap_angle(angle):
    """The angle in [-pi, pi) (broadcast)."""
    return (np.asarray(angle, dtype=float) + math.pi) % (2 * math.pi) - math.pi


def absolute_angles(q: np.ndarray) -> np.ndarray:
    return np.cumsum(np.asarray(q, dtype=float), axis=-1)


def joint_positions(link_lengths, q) -> np.ndarray:
    """Positions (..., n+1, 2): the base at index 0, the tip of link k at index k."""
    lengths = np.asarray(link_lengths, dtype=float)
    phi = absolute_angles(q)
    steps = lengths * np.stack([np.cos(phi), np.sin(phi)], axis=-1).swapaxes(-1, -2)
    points = np.cumsum(steps.swapaxes(-1, -2), axis=-2)
    base = np.zeros(points.shape[:-2] + (1, 2))
    return np.concatenate([base, points], axis=-2)


def tip_position(link_lengths, q) -> np.ndarray:
    return joint_positions(link_lengths, q)[..., -1, :]


def det_j(l1: float, l2: float, q2) -> np.ndarray:
    """Jacobian determinant of the 2R base: its sign is the elbow branch."""
    return l1 * l2 * np.sin(q2)


def point_jacobian(link_lengths, q: np.ndarray, links: int) -> np.ndarray:
    """(..., 2, links) Jacobian of the tip of link ``links`` w.r.t. q_1..q_links."""
    lengths = np.asarray(link_lengths, dtype=float)[:links]
    phi = absolute_angles(np.asarray(q, dtype=float)[..., :links])
    # column i: sum over k >= i of l_k * (-sin phi_k, cos phi_k)
    dx = np.flip(np.cumsum(np.flip(-lengths * np.sin(phi), -1), axis=-1), -1)
    dy = np.flip(np.cumsum(np.flip(lengths * np.cos(phi), -1), axis=-1), -1)
    return np.stack([dx, dy], axis=-2)


def damped_pseudo_inverse(jacobian: np.ndarray, damping: float) -> np.ndarray:
    """J^T (J J^T + damping^2 I)^-1 over stacks of Jacobians: bounded steps near singularities."""
    transpose = np.swapaxes(jacobian, -1, -2)
    rows = jacobian.shape[-2]
    if rows != 2:
        return transpose @ np.linalg.inv(jacobian @ transpose + damping ** 2 * np.eye(rows))
    # planar points: the 2 x 2 inverse in closed form (a stacked np.linalg.inv costs 3x more)
    a = np.einsum("...k,...k->...", jacobian[..., 0, :], jacobian[..., 0, :]) + damping ** 2
    b = np.einsum("...k,...k->...", jacobian[..., 0, :], jacobian[..., 1, :])
    c = np.einsum("...k,...k->...", jacobian[..., 1, :], jacobian[..., 1, :]) + damping ** 2
    determinant = a * c - b * b
    inverse = np.stack([np.stack([c, -b], axis=-1), np.stack([-b, a], axis=-1)], axis=-2)
    return transpose @ (inverse / determinant[..., None, None])


def chain_reach(link_lengths) -> np.ndarray:
    """R[i, k] = l_i + ... + l_k (0-based, i <= k): a bound on |joint i -> any point of link k|."""
    lengths = np.asarray(link_lengths, dtype=float)
    cumulative = np.concatenate([[0.0], np.cumsum(lengths)])
    reach = cumulative[None, 1:] - cumulative[:-1, None]
    return np.where(reach > 0, reach, 0.0)


def link_displacement_bounds(link_lengths, dq: np.ndarray) -> np.ndarray:
    """(..., n) bound on how far any point of link k moves along the straight joint motion dq.

    Moving joint i by |dq_i| moves a point at distance d from joint i by at most |dq_i| d, and the
    distance from joint i to any point of link k is at most R[i, k].
    """
    return np.abs(dq) @ chain_reach(link_lengths)


# unit roundoff of float64
_UNIT_ROUNDOFF = 2.0 ** -53


def rounding_bound(link_lengths, q: np.ndarray) -> np.ndarray:
    """(...,) bound (m) on how far the float ``joint_positions`` of q, and a float distance
    measured from them, may lie from the true ones.

    The k-th absolute angle sums k joint values (error <= n u sum|q_i|), cos and sin add an ulp,
    a link's end moves l_k times the angle error, and summing the n steps adds n u L: in all
    about u L (n sum|q_i| + n + 2), taken 4x with room for the distance evaluation. A clearance
    at or below this proves neither freedom nor contact.
    """
    lengths = np.asarray(link_lengths, dtype=float)
    q = np.asarray(q, dtype=float)
    n = lengths.size
    return 4.0 * _UNIT_ROUNDOFF * lengths.sum() * (n * np.abs(q).sum(axis=-1) + n + 8.0)


def tip_surely_within(link_lengths, q: np.ndarray, goal, tolerance: float) -> np.ndarray:
    """(...,) bool: the true tip of q (exact forward kinematics of the float angles) lies within
    ``tolerance`` of ``goal``. The float distance must clear the tolerance by the tip's rounding
    (``rounding_bound``) and the distance's own (16 units of roundoff of the coordinates'
    magnitude): a float tip on the disk's float boundary may truly lie outside it (a goal disk
    wholly beyond the arm's reach was once met that way). Errs on the side of 'not within'."""
    lengths = np.asarray(link_lengths, dtype=float)
    q = np.asarray(q, dtype=float)
    goal = np.asarray(goal, dtype=float)
    distance = np.linalg.norm(tip_position(lengths, q) - goal, axis=-1)
    scale = lengths.sum() + np.abs(goal).max()
    slack = rounding_bound(lengths, q) + 16.0 * _UNIT_ROUNDOFF * (scale + tolerance)
    return distance <= tolerance - slack


def angle_rounding(magnitude) -> np.ndarray:
    """Bound (rad) on the rounding of a float sum or difference of angles whose magnitudes add up
    to ``magnitude``, wrapped into (-pi, pi]: an angle test clears its tolerance by this."""
    return 8.0 * _UNIT_ROUNDOFF * (np.asarray(magnitude, dtype=float) + 2.0 * np.pi)


def tip_path(link_lengths, positions: np.ndarray, per_step: int = 8) -> np.ndarray:
    """Tip positions along the straight joint-space steps (a curve in the plane)."""
    positions = np.asarray(positions, dtype=float)
    if len(positions) < 2:
        return joint_positions(link_lengths, positions)[..., -1, :]
    t = np.linspace(0.0, 1.0, per_step, endpoint=False)
    steps = np.diff(positions, axis=0)
    dense = (positions[:-1, None, :] + t[None, :, None] * steps[:, None, :]).reshape(
        -1, positions.shape[1])
    dense = np.vstack([dense, positions[-1:]])
    return joint_positions(link_lengths, dense)[:, -1, :]
