"""ROS messages <-> planning core, and validation of everything the node is given.

No node state lives here: each function takes what it needs and returns a core object or a
message, or raises ``InputError`` (or the core's ``SceneError``) with a one-line reason that the
node logs, reports in its diagnostics and returns to the caller.
"""
from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np
from builtin_interfaces.msg import Duration
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from visualization_msgs.msg import Marker, MarkerArray

from fibration_ros.kinematics import joint_positions
from fibration_ros.node_robot import Robot, robot_from_parameters
from fibration_ros.planner import Resolution
from fibration_ros.result import PlanResult, Status, Trajectory
from fibration_ros.scene import (MAX_COORDINATE, Arm, Obstacle, SceneError, parse_obstacles,
                                 polygon_obstacle)

DURABILITIES = ("volatile", "transient_local")
PACKAGE_URI = "package://"


class InputError(ValueError):
    """A message or parameter the node cannot use; the text says which field and why."""


# --------------------------------------------------------------------------- parameters

@dataclass(frozen=True)
class Settings:
    """The node's validated parameters: only ever replaced whole, by a set that passed."""

    robot: Robot  # the arm, its limits and joint offsets (node_robot)
    base_frame: str
    obstacles_file: str
    static_obstacles: tuple[Obstacle, ...]
    goal: tuple[float, float] | None
    goal_tolerance: float
    resolution: Resolution
    auto_replan: bool
    obstacles_durability: str
    planning_timeout: float
    max_obstacles: int

    @property
    def arm(self) -> Arm:
        return self.robot.arm


def resolve_path(path: str) -> Path:
    """A file path, or ``package://<package>/<relative path>`` in the package's share folder."""
    if not path.startswith(PACKAGE_URI):
        return Path(path).expanduser()
    package, _, relative = path[len(PACKAGE_URI):].partition("/")
    try:
        from ament_index_python.packages import get_package_share_directory
        share = Path(get_package_share_directory(package))
    except (LookupError, OSError):
        # Outside a colcon workspace: a pip install puts setup.py's data_files in the prefix's
        # share/, and an editable install's source checkout is laid out like share/<package>.
        candidates = [Path(sys.prefix) / "share" / package]
        if package == "fibration_ros":
            candidates.append(Path(__file__).resolve().parents[1])
        share = next((c for c in candidates if (c / "package.xml").is_file()), None)
        if share is None:
            raise InputError(f"cannot resolve {path}: package '{package}' is neither in the "
                             f"ament index (AMENT_PREFIX_PATH) nor installed under {sys.prefix}")
    return share / relative


def load_static_obstacles(path: str) -> tuple[Obstacle, ...]:
    """The ``obstacles:`` list of a scenario-format YAML file ('' means none)."""
    if not path:
        return ()
    import yaml

    file = resolve_path(path)
    try:
        data = yaml.safe_load(file.read_text())
    except OSError as error:
        raise InputError(f"obstacles_file {path}: cannot read {file}: "
                         f"{error.strerror or error}") from None
    except yaml.YAMLError as error:
        raise InputError(f"obstacles_file {path} is not valid YAML: "
                         f"{str(error).splitlines()[0]}") from None
    if not isinstance(data, dict) or "obstacles" not in data:
        raise InputError(f"obstacles_file {path} has no 'obstacles' list (scenario format)")
    try:
        return parse_obstacles(data["obstacles"])
    except SceneError as error:
        raise InputError(f"obstacles_file {path}: {error}") from None


def _number(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def settings_from_parameters(values: Mapping[str, Any]) -> Settings:
    """Validate a complete set of parameter values (None = not set) into ``Settings``."""
    try:
        robot = robot_from_parameters(values)
    except SceneError as error:
        raise InputError(str(error)) from None
    base_frame = str(values["base_frame"]).strip()
    if not base_frame:
        raise InputError("base_frame must not be empty")
    goal = values["goal"]
    if goal is not None and len(goal) == 0:
        goal = None  # an empty array is how a parameter client clears the goal
    if goal is not None:
        if len(goal) != 2:
            raise InputError(f"goal must be [x, y], got {list(goal)}")
        goal = check_goal(goal[0], goal[1], "goal")
    tolerance = _number(values["goal_tolerance"], "goal_tolerance")
    if tolerance <= 0.0:
        raise InputError(f"goal_tolerance must be positive, got {tolerance}")
    durability = values["obstacles_durability"]
    if durability not in DURABILITIES:
        raise InputError(f"obstacles_durability must be one of {list(DURABILITIES)}, "
                         f"got {durability!r}")
    max_obstacles = values["max_obstacles"]
    if isinstance(max_obstacles, bool) or not isinstance(max_obstacles, int) or max_obstacles < 1:
        raise InputError(f"max_obstacles must be a positive integer, got {max_obstacles!r}")
    timeout = _number(values["planning_timeout"], "planning_timeout")
    if timeout <= 0.0:
        raise InputError("planning_timeout must be positive")
    resolution = Resolution(base_grid=int(values["base_grid"]),
                            lattice_cell=_number(values["lattice_cell"], "lattice_cell"),
                            fiber_samples=int(values["fiber_samples"]),
                            search_step=_number(values["search_step"], "search_step"))
    return Settings(robot=robot, base_frame=base_frame,
                    obstacles_file=str(values["obstacles_file"]),
                    static_obstacles=load_static_obstacles(str(values["obstacles_file"])),
                    goal=goal, goal_tolerance=tolerance, resolution=resolution,
                    auto_replan=bool(values["auto_replan"]),
                    obstacles_durability=durability, planning_timeout=timeout,
                    max_obstacles=max_obstacles)


def format_resolution(resolution: Resolution) -> str:
    return (f"base_grid={resolution.base_grid} lattice_cell={resolution.lattice_cell:g} "
            f"fiber_samples={resolution.fiber_samples} search_step={resolution.search_step:g}")


# --------------------------------------------------------------------------- inputs

def check_frame(frame_id: str, base_frame: str, what: str) -> None:
    """Inputs must be in the arm's base frame; an empty frame is taken to mean it."""
    if frame_id and frame_id != base_frame:
        raise InputError(f"{what} is in frame '{frame_id}' but the planner works in "
                         f"'{base_frame}' (no transforms are applied)")


def check_goal(x: Any, y: Any, what: str) -> tuple[float, float]:
    point = (_number(x, f"{what} x"), _number(y, f"{what} y"))
    if max(abs(point[0]), abs(point[1])) > MAX_COORDINATE:
        raise InputError(f"{what} has a coordinate beyond {MAX_COORDINATE:g} m: {point}")
    return point


def goal_from_point(msg, base_frame: str) -> tuple[float, float]:
    """geometry_msgs/PointStamped -> planar goal (z is ignored: the arm is planar)."""
    check_frame(msg.header.frame_id, base_frame, "goal")
    return check_goal(msg.point.x, msg.point.y, "goal")


def obstacle_from_polygon(msg, base_frame: str) -> tuple[int, Obstacle | None]:
    """geometry_msgs/PolygonInstanceStamped -> (id, obstacle), or (id, None) to remove it."""
    check_frame(msg.header.frame_id, base_frame, f"obstacle id {msg.polygon.id}")
    points = msg.polygon.polygon.points
    if not points:
        return msg.polygon.id, None
    xy = [(p.x, p.y) for p in points]
    try:
        return msg.polygon.id, polygon_obstacle(xy, name=f"id {msg.polygon.id}")
    except SceneError as error:
        raise InputError(str(error)) from None


def start_from_joint_state(msg, joint_names: Sequence[str]) -> tuple[float, ...]:
    """sensor_msgs/JointState -> start configuration, matched by name (extra joints ignored).

    The message's own rule is that every array has one entry per name, or is empty: a message
    that breaks it pairs names and values in a way its sender did not mean, so it is refused
    whole, even when only velocity or effort is off."""
    if not msg.name:
        raise InputError("joint_states message is empty (no joint names)")
    if len(msg.position) != len(msg.name):
        raise InputError(f"joint_states has {len(msg.name)} names but "
                         f"{len(msg.position)} positions")
    for field_name in ("velocity", "effort"):
        values = getattr(msg, field_name)
        if len(values) and len(values) != len(msg.name):
            raise InputError(f"joint_states has {len(msg.name)} names but {len(values)} "
                             f"{field_name} entries")
    index: dict[str, int] = {}
    for i, name in enumerate(msg.name):
        if name in index:
            raise InputError(f"joint_states names joint '{name}' twice")
        index[name] = i
    missing = [name for name in joint_names if name not in index]
    if missing:
        raise InputError(f"joint_states lacks joints {missing} (it has {list(msg.name)})")
    start = tuple(float(msg.position[index[name]]) for name in joint_names)
    if not all(math.isfinite(v) for v in start):
        raise InputError(f"joint_states has non-finite positions for {list(joint_names)}: "
                         f"{list(start)}")
    return start


def ignored_joints(msg, joint_names: Sequence[str]) -> list[str]:
    """Joints of an accepted joint state that the arm does not have (other robots' joints)."""
    ours = set(joint_names)
    return [name for name in msg.name if name not in ours]


# --------------------------------------------------------------------------- outputs

def _duration(seconds: float) -> Duration:
    nanoseconds = int(round(seconds * 1e9))
    return Duration(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


def trajectory_to_msg(trajectory: Trajectory, frame_id: str,
                      joint_offsets: Sequence[float] | None = None) -> JointTrajectory:
    """A JointTrajectory for a joint_trajectory_controller: stamp zero means 'start now'.
    ``joint_offsets``: planner angle = controller angle + offset (a URDF's zero pose)."""
    msg = JointTrajectory()
    msg.header.frame_id = frame_id
    msg.joint_names = list(trajectory.joint_names)
    positions = trajectory.positions
    if joint_offsets is not None:
        positions = positions - np.asarray(joint_offsets, dtype=float)
    accelerations = trajectory.accelerations
    if accelerations is None:
        accelerations = [()] * len(positions)
    for q, qd, qdd, t in zip(positions, trajectory.velocities, accelerations,
                             trajectory.time_from_start):
        msg.points.append(JointTrajectoryPoint(positions=[float(v) for v in q],
                                               velocities=[float(v) for v in qd],
                                               accelerations=[float(v) for v in qdd],
                                               time_from_start=_duration(float(t))))
    return msg


@dataclass(frozen=True)
class Outcome:
    """One planning answer as the node reports it, also for answers the planner never saw (such
    as 'no joint state yet'). ``message`` is one line starting with the status word, as the
    ~/plan contract says."""

    status: Status
    reason: str
    message: str
    goal: tuple[float, float] | None
    resolution: Resolution
    stage: int | None = None
    evidence: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def unknown(cls, reason: str, text: str, goal, resolution: Resolution,
                evidence: dict[str, Any] | None = None) -> "Outcome":
        return cls(Status.UNKNOWN, reason, f"unknown: {text}", goal, resolution,
                   evidence=evidence or {})

    @property
    def level(self) -> bytes:
        return {Status.FEASIBLE: DiagnosticStatus.OK, Status.INFEASIBLE: DiagnosticStatus.ERROR,
                Status.UNKNOWN: DiagnosticStatus.WARN}[self.status]


def outcome_from_result(result: PlanResult, goal, resolution: Resolution) -> Outcome:
    reason = result.reason.value if result.reason else ""
    message = " ".join(result.message.split()) or reason
    if not message.startswith(result.status.value):
        message = f"{result.status.value}: {message}"
    if result.certificate is not None:
        certificate = result.certificate.to_dict()
        evidence = {k: v for k, v in certificate.items() if k not in ("stage", "reason")}
        return Outcome(result.status, reason, message, goal, resolution,
                       stage=result.certificate.stage, evidence=evidence)
    evidence = {"tried": result.tried} if result.tried else {}
    return Outcome(result.status, reason, message, goal, resolution, evidence=evidence)


def _text(value: Any) -> str:
    if isinstance(value, str):
        return value
    return json.dumps(value, default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o))


def key_values(items: Iterable[tuple[str, Any]]) -> list[KeyValue]:
    return [KeyValue(key=str(k), value=_text(v)) for k, v in items]


def outcome_status(outcome: Outcome, name: str, hardware_id: str) -> DiagnosticStatus:
    """The ~/infeasibility message (and the planning entry of /diagnostics)."""
    goal = list(outcome.goal) if outcome.goal is not None else "none"
    values = [("status", outcome.status.value), ("reason", outcome.reason or "none"),
              ("stage", outcome.stage if outcome.stage is not None else "none"),
              ("goal", goal), ("resolution", format_resolution(outcome.resolution))]
    values += sorted(outcome.evidence.items())
    return DiagnosticStatus(level=outcome.level, name=name, message=outcome.message,
                            hardware_id=hardware_id, values=key_values(values))


# --------------------------------------------------------------------------- markers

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


def tip_path(link_lengths: Sequence[float], positions: np.ndarray, per_step: int = 8) -> np.ndarray:
    """Tip positions along the straight joint-space steps (a curve in the plane)."""
    positions = np.asarray(positions, dtype=float)
    if len(positions) < 2:
        return joint_positions(link_lengths, positions)[..., -1, :]
    t = np.linspace(0.0, 1.0, per_step, endpoint=False)
    steps = np.diff(positions, axis=0)
    dense = (positions[:-1, None, :] + t[None, :, None] * steps[:, None, :]).reshape(-1, positions.shape[1])
    dense = np.vstack([dense, positions[-1:]])
    return joint_positions(link_lengths, dense)[:, -1, :]


def markers_msg(frame_id: str, stamp, arm: Arm, static: Sequence[Obstacle],
                dynamic: Sequence[Obstacle], start: Sequence[float] | None,
                goal: tuple[float, float] | None, goal_tolerance: float,
                workspaces: Sequence[Any] = (), path: np.ndarray | None = None) -> MarkerArray:
    """Everything the planner knows, for RViz; the first marker clears the previous picture."""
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
    for workspace in workspaces:
        # one namespace per stage so RViz can toggle them; cubes sized like the lattice cells
        marker = _marker(frame_id, stamp, f"stage_{workspace.stage}_workspace", 0,
                         Marker.CUBE_LIST, BRANCH_COLORS[0], float(workspace.cell_size))
        marker.scale.z = 0.001
        marker.points = _points(workspace.centers, z=-0.01 * workspace.stage)
        marker.colors = [BRANCH_COLORS[int(b)] for b in workspace.branch]
        markers.append(marker)
    if goal is not None:
        marker = _marker(frame_id, stamp, "goal", 0, Marker.CYLINDER, _GOAL, 2 * goal_tolerance)
        marker.scale.z = 0.01
        marker.pose.position.x, marker.pose.position.y = goal
        markers.append(marker)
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
