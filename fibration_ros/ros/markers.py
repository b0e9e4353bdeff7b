"""The ~/markers picture for RViz: obstacles, stage workspaces, goal (a disk, a pose's arrow or a
joint goal's arm), start pose, tip path."""
from __future__ import annotations

import math
from typing import Any, Iterable, Sequence

import numpy as np
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from fibration_ros.core.kinematics import joint_positions, tip_path
from fibration_ros.core.scene import Arm, Obstacle

_OBSTACLE_STATIC = ColorRGBA(r=0.8, g=0.1, b=0.1, a=1.0)
_OBSTACLE_DYNAMIC = ColorRGBA(r=1.0, g=0.55, b=0.0, a=1.0)
_ARM = ColorRGBA(r=0.1, g=0.3, b=0.9, a=1.0)
_TIP_PATH = ColorRGBA(r=0.0, g=0.7, b=0.2, a=1.0)
_GOAL = ColorRGBA(r=0.9, g=0.8, b=0.0, a=0.8)
# det J sign of the 2R base: elbow-up only, elbow-down only, both branches
BRANCH_COLORS = {1: ColorRGBA(r=0.2, g=0.6, b=1.0, a=0.35),
                 -1: ColorRGBA(r=1.0, g=0.3, b=0.6, a=0.35),
                 0: ColorRGBA(r=0.6, g=0.6, b=0.6, a=0.25)}


def _points(xy: Iterable[Sequence[float]], z: float = 0.0) -> list[Point]:
    return [Point(x=float(x), y=float(y), z=z) for x, y in xy]


def _triangles(rectangles: np.ndarray, z: float) -> list[Point]:
    """Two triangles per rectangle (x0, x1, y0, y1), counter-clockwise seen from +z."""
    x0, x1, y0, y1 = np.asarray(rectangles, dtype=float).T
    xs = np.stack([x0, x1, x1, x0, x1, x0], axis=1).ravel().tolist()
    ys = np.stack([y0, y0, y1, y0, y1, y1], axis=1).ravel().tolist()
    return [Point(x=x, y=y, z=z) for x, y in zip(xs, ys)]


def _marker(frame_id: str, stamp, ns: str, marker_id: int, kind: int, color: ColorRGBA,
            width: float) -> Marker:
    marker = Marker(ns=ns, id=marker_id, type=kind, action=Marker.ADD, color=color)
    marker.header.frame_id = frame_id
    marker.header.stamp = stamp
    marker.pose.orientation.w = 1.0
    marker.scale.x = marker.scale.y = marker.scale.z = width
    return marker


def _rings(obstacle: Obstacle) -> list[np.ndarray]:
    polygon = obstacle.geometry()
    rings = [polygon.exterior] + list(polygon.interiors)
    return [np.asarray(ring.coords)[:, :2] for ring in rings]


def _goal_markers(frame_id: str, stamp, arm: Arm, goal, goal_tolerance: float, line: float) -> list[Marker]:
    """The goal: a point as a disk of its tolerance; a pose as that disk and an arrow from the
    wrist to the tip along theta (the last link's length, so it shows where the last link must
    lie); a joint goal as the goal arm (links and joints, in the goal colour)."""
    if goal is None:
        return []
    kind = getattr(goal, "kind", "point")
    if kind == "joints":
        if len(goal) != arm.n:
            return []
        joints = joint_positions(arm.link_lengths, np.asarray(goal, dtype=float))
        links = _marker(frame_id, stamp, "goal", 0, Marker.LINE_STRIP, _GOAL, max(line, 2 * arm.link_radius))
        links.points = _points(joints, z=0.01)
        spheres = _marker(frame_id, stamp, "goal", 1, Marker.SPHERE_LIST, _GOAL, 3 * line)
        spheres.points = _points(joints, z=0.01)
        return [links, spheres]
    disk = _marker(frame_id, stamp, "goal", 0, Marker.CYLINDER, _GOAL, 2 * goal_tolerance)
    disk.scale.z = 0.01
    disk.pose.position.x, disk.pose.position.y = goal[0], goal[1]
    if kind != "pose":
        return [disk]
    theta, length = goal[2], arm.link_lengths[-1]
    tip = np.array([goal[0], goal[1]])
    wrist = tip - length * np.array([math.cos(theta), math.sin(theta)])
    arrow = _marker(frame_id, stamp, "goal", 1, Marker.ARROW, _GOAL, line)
    arrow.scale.x, arrow.scale.y, arrow.scale.z = 2 * line, 4 * line, 6 * line   # shaft, head width, head
    arrow.points = _points([wrist, tip], z=0.01)
    return [disk, arrow]


def markers_msg(frame_id: str, stamp, arm: Arm, static: Sequence[Obstacle],
                dynamic: Sequence[Obstacle], start: Sequence[float] | None,
                goal: tuple[float, float] | None, goal_tolerance: float,
                workspaces: Sequence[Any] = (), path: np.ndarray | None = None) -> MarkerArray:
    """Everything the planner knows, for RViz; the first marker clears the previous picture.
    ``workspaces``: the stages' StageCells (planner/stage_cells)."""
    clear = Marker(action=Marker.DELETEALL)
    clear.header.frame_id = frame_id
    markers = [clear]
    line = max(0.01, 0.005 * arm.total_length)
    for ns, obstacles, color in (("obstacles_static", static, _OBSTACLE_STATIC),
                                 ("obstacles_dynamic", dynamic, _OBSTACLE_DYNAMIC)):
        ring_id = 0
        for obstacle in obstacles:
            for ring in _rings(obstacle):
                marker = _marker(frame_id, stamp, ns, ring_id, Marker.LINE_STRIP, color, line)
                marker.points = _points(ring)
                markers.append(marker)
                ring_id += 1
    for cells in workspaces:
        # one namespace per stage so RViz can toggle them; the cells merged into rectangles
        # (StageCells), as rclpy's conversion costs per point and holds the node's GIL
        marker = _marker(frame_id, stamp, f"stage_{cells.stage}_workspace", 0,
                         Marker.TRIANGLE_LIST, BRANCH_COLORS[0], 1.0)
        points, colors = [], []
        for branch, rectangles in cells.rectangles.items():
            triangles = _triangles(rectangles, -0.01 * cells.stage)
            points += triangles
            colors += [BRANCH_COLORS[branch]] * len(triangles)
        marker.points, marker.colors = points, colors
        markers.append(marker)
    markers += _goal_markers(frame_id, stamp, arm, goal, goal_tolerance, line)
    if start is not None:
        joints = joint_positions(arm.link_lengths, np.asarray(start, dtype=float))
        marker = _marker(frame_id, stamp, "arm_start", 0, Marker.LINE_STRIP, _ARM,
                         max(line, 2 * arm.link_radius))
        marker.points = _points(joints, z=0.01)
        markers.append(marker)
        marker = _marker(frame_id, stamp, "arm_start", 1, Marker.SPHERE_LIST, _ARM, 3 * line)
        marker.points = _points(joints, z=0.01)
        markers.append(marker)
    if path is not None:
        marker = _marker(frame_id, stamp, "tip_path", 0, Marker.LINE_STRIP, _TIP_PATH, line)
        marker.points = _points(tip_path(arm.link_lengths, path), z=0.02)
        markers.append(marker)
    return MarkerArray(markers=markers)
