"""The planar arm a URDF describes: the chain of revolute/continuous joints from ``base_frame``
to ``tip_frame``, parsed with ``urdf_parser_py`` (the ``urdfdom-py`` package ROS itself uses).

The chain must be planar in the planner's sense: every joint axis along +z, every origin in the
base frame's xy plane (no z offset) and rotated about z only, nothing but revolute, continuous
and fixed joints, no branch between base and tip, and the first joint at the base frame's origin
(the planner's base; obstacles and goals are given in ``base_frame``, so a shifted base would
need every input moved: refused, with the joint named).

Choices where a planar chain leaves room:
- Fixed joints are folded into the geometry (a tip link on a fixed joint is the common case;
  so are fixed mounting frames between moving joints).
- Link lengths are the distances between consecutive joint origins, the last one to
  ``tip_frame``. Where the URDF's zero configuration is not straight along x (joint origins off
  a link's x axis, or yawed), the planner's angle differs from the URDF's by a constant:
  ``q_planner = q_urdf + joint_offsets``; ``to_planner`` / ``to_urdf`` convert, and the limits
  are moved by the same offsets.
- An axis of -z flips a joint's sense of rotation. It is refused, not converted: a node that
  forgot to negate would send the arm the wrong way, and flipping the axis in the URDF (and
  negating its limits) is a one-line fix.
- A joint whose origin puts two joints at the same place (a zero-length link) is refused.
- ``tip_frame`` None means the only leaf below ``base_frame``; a branch at the base itself (a
  camera mount beside the arm) is allowed when ``tip_frame`` is given.
"""
from __future__ import annotations

import math
import threading
from dataclasses import dataclass

import numpy as np

from fibration_ros.core.scene import Arm, SceneError

# URDF values are written with a few decimals: planarity is checked to this (m, and rotation
# matrix entries)
PLANAR_TOLERANCE = 1e-6
_parser_lock = threading.Lock()


@dataclass(frozen=True)
class UrdfArm:
    """A planar chain read from a URDF: the planner's arm and the conversions between URDF joint
    positions and the planner's relative angles."""

    arm: Arm                     # link lengths, the URDF's joint names, limits in planner angles
    velocity_limits: np.ndarray  # (n,) rad/s from the URDF's <limit velocity>, inf where none
    joint_offsets: np.ndarray    # (n,) rad: q_planner = q_urdf + joint_offsets
    base_frame: str
    tip_frame: str

    def to_planner(self, q_urdf) -> np.ndarray:
        """URDF joint positions (..., n) -> the planner's relative angles."""
        return np.asarray(q_urdf, dtype=float) + self.joint_offsets

    def to_urdf(self, q_planner) -> np.ndarray:
        """The planner's angles (..., n) -> URDF joint positions (velocities need no change)."""
        return np.asarray(q_planner, dtype=float) - self.joint_offsets


def _parse(xml: str):
    from lxml import etree
    from urdf_parser_py import urdf
    from urdf_parser_py.xml_reflection import core

    if not isinstance(xml, str) or not xml.strip():
        raise SceneError("robot_description is empty (it must be URDF XML)")
    warnings: list[str] = []
    with _parser_lock:
        # the parser writes unknown tags (<gazebo>, <ros2_control>) to stderr: keep them quiet
        saved, core.on_error = core.on_error, warnings.append
        try:
            return urdf.URDF.from_xml_string(xml)
        except etree.XMLSyntaxError as error:
            raise SceneError(f"robot_description is not valid XML: {error}") from None
        except Exception as error:  # the parser raises its own ParseError, AssertionError, ...
            reason = " ".join(str(error).split()) or type(error).__name__
            raise SceneError(f"robot_description is not a valid URDF: {reason}") from None
        finally:
            core.on_error = saved


def _planar_origin(joint) -> tuple[float, float, float]:
    """(x, y, yaw) of a joint's origin; SceneError unless it lies in the plane, rotated about z."""
    origin = joint.origin
    xyz = np.zeros(3) if origin is None or origin.xyz is None else np.asarray(origin.xyz, dtype=float)
    rpy = np.zeros(3) if origin is None or origin.rpy is None else np.asarray(origin.rpy, dtype=float)
    if abs(xyz[2]) > PLANAR_TOLERANCE:
        raise SceneError(f"joint '{joint.name}': origin is off the plane (z = {xyz[2]:g} m); "
                         "the planner needs every joint in the base frame's xy plane")
    roll, pitch, yaw = rpy
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(yaw), math.sin(yaw))
    # the image of z under R = Rz(yaw) Ry(pitch) Rx(roll) must be z
    z_image = np.array([cy * sp * cr + sy * sr, sy * sp * cr - cy * sr, cp * cr])
    if np.abs(z_image[:2]).max() > PLANAR_TOLERANCE or z_image[2] < 0:
        raise SceneError(f"joint '{joint.name}': origin is rotated other than about z (rpy = "
                         f"{rpy.tolist()}); the planner needs every joint axis vertical")
    # R maps x to (cos a, sin a, 0): a is the rotation about z
    x_image = np.array([cy * cp, sy * cp])
    return float(xyz[0]), float(xyz[1]), math.atan2(x_image[1], x_image[0])


def _chain(robot, base_frame: str, tip_frame: str | None) -> tuple[list, str]:
    """The joints from base to tip (URDF objects, in order) and the tip frame."""
    links = set(robot.link_map)
    if base_frame not in links:
        raise SceneError(f"base_frame '{base_frame}' is not a link of the URDF (links: {sorted(links)})")
    children = {parent: [joint for joint, _ in entries] for parent, entries in robot.child_map.items()}
    if tip_frame is None:
        below, frontier = [], [base_frame]
        while frontier:
            link = frontier.pop()
            below += [child for _, child in robot.child_map.get(link, [])]
            frontier += [child for _, child in robot.child_map.get(link, [])]
        leaves = sorted(link for link in below if not robot.child_map.get(link))
        if len(leaves) != 1:
            raise SceneError(f"the URDF has {len(leaves)} leaf links below base_frame '{base_frame}' "
                             f"({leaves}): set tip_frame to the arm's tip")
        tip_frame = leaves[0]
    if tip_frame not in links:
        raise SceneError(f"tip_frame '{tip_frame}' is not a link of the URDF (links: {sorted(links)})")
    joints, link = [], tip_frame
    while link != base_frame:
        if link not in robot.parent_map or len(joints) > len(robot.joints):   # a root, or a cycle
            raise SceneError(f"tip_frame '{tip_frame}' is not below base_frame '{base_frame}' in the URDF")
        joint_name, parent = robot.parent_map[link]
        joints.append(robot.joint_map[joint_name])
        if parent != base_frame and len(children.get(parent, [])) > 1:
            raise SceneError(f"link '{parent}' branches between base and tip (joints "
                             f"{sorted(children[parent])}): the arm must be a single chain")
        link = parent
    return joints[::-1], tip_frame


def arm_from_urdf(xml: str, base_frame: str, tip_frame: str | None = None) -> UrdfArm:
    """The planar arm of the URDF chain from ``base_frame`` to ``tip_frame``; SceneError naming
    the joint or link that makes it unusable."""
    robot = _parse(xml)
    joints, tip_frame = _chain(robot, base_frame, tip_frame)
    moving, vectors, headings = _moving_joints(joints)
    if len(moving) < 2:
        raise SceneError(f"the chain from '{base_frame}' to '{tip_frame}' has {len(moving)} revolute "
                         "joints; the planner needs at least 2")
    if math.hypot(*vectors[0]) > PLANAR_TOLERANCE:
        raise SceneError(f"joint '{moving[0].name}' is at ({vectors[0][0]:g}, {vectors[0][1]:g}) in "
                         f"'{base_frame}', not at its origin: the planner's base joint is at the base "
                         "frame's origin (use the joint's parent link as base_frame)")
    links = np.array(vectors[1:])          # link k in joint k's frame
    lengths = np.hypot(links[:, 0], links[:, 1])
    for k, length in enumerate(lengths):
        if length <= PLANAR_TOLERANCE:
            after = f"joint '{moving[k + 1].name}'" if k + 1 < len(moving) else f"tip_frame '{tip_frame}'"
            raise SceneError(f"joint '{moving[k].name}' and {after} are at the same place: a link "
                             "needs a positive length")
    # the planner's angle at the URDF's zero: link k's direction in joint k's frame (beta_k),
    # plus the turn from joint k-1's frame to joint k's, minus beta_(k-1)
    beta = np.arctan2(links[:, 1], links[:, 0])
    offsets = np.angle(np.exp(1j * (np.array(headings) + beta - np.concatenate([[0.0], beta[:-1]]))))
    limits, velocity = _limits(moving, offsets)
    arm = Arm(tuple(lengths), tuple(joint.name for joint in moving), 0.0, tuple(limits))
    return UrdfArm(arm, np.array(velocity, dtype=float), offsets, base_frame, tip_frame)


def _moving_joints(joints) -> tuple[list, list, list]:
    """The chain's revolute and continuous joints, each one's (x, y) and heading in the frame of
    the moving joint before it (the first in the base frame), and the last joint's vector to the
    tip, at the URDF's zero configuration; fixed joints are folded into the geometry. Kept per
    link, so lengths come out of the URDF's numbers."""
    x = y = heading = 0.0
    moving, vectors, headings = [], [], []
    for joint in joints:
        if joint.type not in ("revolute", "continuous", "fixed"):
            raise SceneError(f"joint '{joint.name}' is {joint.type}: only revolute, continuous and "
                             "fixed joints make a planar n-R arm")
        if joint.mimic is not None:
            raise SceneError(f"joint '{joint.name}' mimics '{joint.mimic.joint}': coupled joints are not supported")
        ox, oy, yaw = _planar_origin(joint)
        x, y = x + math.cos(heading) * ox - math.sin(heading) * oy, y + math.sin(heading) * ox + math.cos(heading) * oy
        heading += yaw
        if joint.type == "fixed":
            continue
        axis = np.array([1.0, 0.0, 0.0] if joint.axis is None else joint.axis, dtype=float)
        norm = np.linalg.norm(axis)
        if not norm > 0 or np.abs(axis[:2]).max() > PLANAR_TOLERANCE * norm:
            raise SceneError(f"joint '{joint.name}': axis {axis.tolist()} is not along z"
                             + (" (the URDF default is x)" if joint.axis is None else ""))
        if axis[2] < 0:
            raise SceneError(f"joint '{joint.name}': axis is -z (clockwise); the planner's angles turn "
                             "about +z: flip the axis to 0 0 1 and negate the joint's limits")
        moving.append(joint)
        vectors.append((x, y))
        headings.append(heading)
        x = y = heading = 0.0
    vectors.append((x, y))     # last joint -> tip_frame
    return moving, vectors, headings


def _limits(moving, offsets) -> tuple[list, list]:
    """Each moving joint's limits in the planner's angles (None: continuous) and its velocity
    limit (inf where the URDF gives none)."""
    limits, velocity = [], []
    for joint, offset in zip(moving, offsets):
        limit = joint.limit
        if joint.type == "revolute":
            if limit is None or limit.lower is None or limit.upper is None:
                raise SceneError(f"revolute joint '{joint.name}' has no <limit lower upper> "
                                 "(use type continuous for an unlimited joint)")
            limits.append((limit.lower + offset, limit.upper + offset))
        else:
            limits.append(None)     # URDF ignores lower/upper of a continuous joint
        given = None if limit is None else limit.velocity
        velocity.append(given if given is not None and given > 0 else math.inf)
    return limits, velocity
