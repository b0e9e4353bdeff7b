"""ROS messages <-> planning core, and validation of everything the node is given.

No node state lives here: each function takes what it needs and returns a core object or a
message, or raises ``InputError`` (or the core's ``SceneError``) with a one-line reason that the
node logs, reports in its diagnostics and returns to the caller.
"""
from __future__ import annotations

import math
import os
import stat
import struct
import sys
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from fibration_ros.node_input_checks import InputError, check_frame, finite_number
from fibration_ros.node_robot import Robot, robot_from_parameters
from fibration_ros.planner import Resolution
from fibration_ros.scene import (MAX_COORDINATE, Arm, Obstacle, SceneError, parse_obstacles,
                                 polygon_obstacle)

DURABILITIES = ("volatile", "transient_local")
PACKAGE_URI = "package://"
# Defaults of the parameters that bound what a client can make the node read or check.
MAX_OBSTACLES_FILE_BYTES = 1 << 20
MAX_POLYGON_POINTS = 4096
# A file read that takes longer is given up (a hung network file system, say).
READ_TIMEOUT_S = 2.0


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
    max_polygon_points: int = MAX_POLYGON_POINTS
    max_obstacles_file_bytes: int = MAX_OBSTACLES_FILE_BYTES

    @property
    def arm(self) -> Arm:
        return self.robot.arm


class ObstaclesFileError(InputError):
    """obstacles_file cannot be used. ``str()`` is the full reason, for whoever started the node
    (its command line, its console); ``public`` reads the same for every file that cannot be
    used, whether it exists or not, so that a client on the network learns nothing about the
    machine's files from a refusal."""

    def __init__(self, path: str, detail: str, max_bytes: int):
        super().__init__(f"obstacles_file {path}: {detail}")
        self.public = (f"obstacles_file {path}: cannot read a scenario file there (a regular "
                       f"file of at most {max_bytes} bytes, YAML with an 'obstacles' list, "
                       "package:// paths inside their package); the node's console says why")


def _package_share(package: str) -> Path | None:
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory(package))
    except (LookupError, OSError, ValueError):
        # Outside a colcon workspace: a pip install puts setup.py's data_files in the prefix's
        # share/, and an editable install's source checkout is laid out like share/<package>.
        candidates = [Path(sys.prefix) / "share" / package]
        if package == "fibration_ros":
            candidates.append(Path(__file__).resolve().parents[1])
        return next((c for c in candidates if (c / "package.xml").is_file()), None)


def resolve_path(path: str) -> Path:
    """A file path, or ``package://<package>/<relative path>`` in the package's share folder.

    A package path stays inside that folder: ``..`` is refused before any file is looked at,
    and the resolved path (symlinks followed) must still lie inside, so a link cannot lead out."""
    if not path.startswith(PACKAGE_URI):
        return Path(path).expanduser()
    package, _, relative = path[len(PACKAGE_URI):].partition("/")
    parts = Path(relative).parts
    if not package or not relative or Path(relative).is_absolute() or ".." in parts:
        raise InputError(f"cannot resolve {path}: a package path is package://<package>/"
                         "<path inside its share directory>, without '..'")
    share = _package_share(package)
    if share is None:
        raise InputError(f"cannot resolve {path}: package '{package}' is neither in the "
                         f"ament index (AMENT_PREFIX_PATH) nor installed under {sys.prefix}")
    root = share.resolve()
    file = (root / relative).resolve()
    if not file.is_relative_to(root):
        raise InputError(f"cannot resolve {path}: it leads out of {root} (a symbolic link)")
    return file


def read_bounded(file: Path, max_bytes: int, timeout: float = READ_TIMEOUT_S) -> bytes:
    """At most ``max_bytes`` of a regular file, or OSError/ValueError saying why not.

    Opened non-blocking and checked with fstat before any read, so a FIFO, a device such as
    /dev/zero or a directory is refused at once; the read itself runs in a helper thread, so a
    file system that hangs costs the caller ``timeout`` seconds, not forever."""
    def read() -> bytes:
        fd = os.open(file, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
        try:
            info = os.fstat(fd)
            if not stat.S_ISREG(info.st_mode):
                raise ValueError("not a regular file")
            if info.st_size > max_bytes:
                raise ValueError(f"larger than {max_bytes} bytes")
            with os.fdopen(os.dup(fd), "rb") as stream:
                data = stream.read(max_bytes + 1)
        finally:
            os.close(fd)
        if len(data) > max_bytes:  # it grew after fstat
            raise ValueError(f"larger than {max_bytes} bytes")
        return data

    result: dict[str, Any] = {}

    def run() -> None:
        try:
            result["data"] = read()
        except (OSError, ValueError) as error:
            result["error"] = error

    reader = threading.Thread(target=run, name="obstacles_file_read", daemon=True)
    reader.start()
    reader.join(timeout)
    if reader.is_alive():
        raise ValueError(f"reading took longer than {timeout:g} s")
    if "error" in result:
        raise result["error"]
    return result["data"]


def load_static_obstacles(path: str, max_bytes: int = MAX_OBSTACLES_FILE_BYTES,
                          max_points: int = MAX_POLYGON_POINTS) -> tuple[Obstacle, ...]:
    """The ``obstacles:`` list of a scenario-format YAML file ('' means none)."""
    if not path:
        return ()
    import yaml

    def refuse(detail: str) -> ObstaclesFileError:
        return ObstaclesFileError(path, detail, max_bytes)

    try:
        file = resolve_path(path)
    except InputError as error:
        raise refuse(str(error)) from None
    try:
        text = read_bounded(file, max_bytes)
    except OSError as error:
        raise refuse(f"cannot read {file}: {error.strerror or error}") from None
    except ValueError as error:
        raise refuse(f"cannot read {file}: {error}") from None
    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml: a 1 MiB file in ms
    try:
        data = yaml.load(text, Loader=loader)  # noqa: S506 - a safe loader
    except yaml.YAMLError as error:
        raise refuse(f"is not valid YAML: {str(error).splitlines()[0]}") from None
    if not isinstance(data, dict) or not isinstance(data.get("obstacles"), list):
        raise refuse("has no 'obstacles' list (scenario format)")
    for entry in data["obstacles"]:
        rings = [entry.get("polygon")] + list(entry.get("holes") or []) \
            if isinstance(entry, dict) else []
        if any(isinstance(r, list) and len(r) > max_points for r in rings):
            raise refuse(f"obstacle {entry.get('name', '?')!r} has more than "
                         f"max_polygon_points ({max_points}) points")
    try:
        return parse_obstacles(data["obstacles"])
    except SceneError as error:
        raise refuse(str(error)) from None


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
    tolerance = finite_number(values["goal_tolerance"], "goal_tolerance")
    if tolerance <= 0.0:
        raise InputError(f"goal_tolerance must be positive, got {tolerance}")
    durability = values["obstacles_durability"]
    if durability not in DURABILITIES:
        raise InputError(f"obstacles_durability must be one of {list(DURABILITIES)}, "
                         f"got {durability!r}")
    max_obstacles = _positive_int(values["max_obstacles"], "max_obstacles")
    max_points = _positive_int(values.get("max_polygon_points", MAX_POLYGON_POINTS),
                               "max_polygon_points")
    max_bytes = _positive_int(values.get("max_obstacles_file_bytes", MAX_OBSTACLES_FILE_BYTES),
                              "max_obstacles_file_bytes")
    timeout = finite_number(values["planning_timeout"], "planning_timeout")
    if timeout <= 0.0:
        raise InputError("planning_timeout must be positive")
    resolution = Resolution(base_grid=int(values["base_grid"]),
                            lattice_cell=finite_number(values["lattice_cell"], "lattice_cell"),
                            fiber_samples=int(values["fiber_samples"]),
                            search_step=finite_number(values["search_step"], "search_step"))
    return Settings(robot=robot, base_frame=base_frame,
                    obstacles_file=str(values["obstacles_file"]),
                    static_obstacles=load_static_obstacles(str(values["obstacles_file"]),
                                                           max_bytes, max_points),
                    goal=goal, goal_tolerance=tolerance, resolution=resolution,
                    auto_replan=bool(values["auto_replan"]),
                    obstacles_durability=durability, planning_timeout=timeout,
                    max_obstacles=max_obstacles, max_polygon_points=max_points,
                    max_obstacles_file_bytes=max_bytes)


def _positive_int(value: Any, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise InputError(f"{name} must be a positive integer, got {value!r}")
    return value


# --------------------------------------------------------------------------- inputs

def check_goal(x: Any, y: Any, what: str) -> tuple[float, float]:
    point = (finite_number(x, f"{what} x"), finite_number(y, f"{what} y"))
    if max(abs(point[0]), abs(point[1])) > MAX_COORDINATE:
        raise InputError(f"{what} has a coordinate beyond {MAX_COORDINATE:g} m: {point}")
    return point


def goal_from_point(msg, base_frame: str) -> tuple[float, float]:
    """geometry_msgs/PointStamped -> planar goal (z is ignored: the arm is planar)."""
    check_frame(msg.header.frame_id, base_frame, "goal")
    return check_goal(msg.point.x, msg.point.y, "goal")


def obstacle_from_polygon(msg, base_frame: str, max_points: int = MAX_POLYGON_POINTS
                          ) -> tuple[int, Obstacle | None]:
    """geometry_msgs/PolygonInstanceStamped -> (id, obstacle), or (id, None) to remove it.

    The cheap checks run on all points at once (numpy) before the core's own validation, so a
    large bad polygon is refused in milliseconds; more than ``max_points`` points are refused,
    never simplified (a simplified outline could cut a corner off the obstacle)."""
    key = msg.polygon.id
    check_frame(msg.header.frame_id, base_frame, f"obstacle id {key}")
    points = msg.polygon.polygon.points
    if not points:
        return key, None
    if len(points) > max_points:
        raise InputError(too_many_points(key, len(points), max_points))
    xy = np.array([(p.x, p.y) for p in points], dtype=float)
    if not np.isfinite(xy).all():
        raise InputError(f"obstacle 'id {key}' point {int(np.flatnonzero(~np.isfinite(xy).all(1))[0])} "
                         "must be finite")
    if np.abs(xy).max() > MAX_COORDINATE:
        raise InputError(f"obstacle 'id {key}' has a coordinate beyond {MAX_COORDINATE:g}")
    try:
        return key, polygon_obstacle(xy.tolist(), name=f"id {key}")
    except SceneError as error:
        raise InputError(str(error)) from None


def too_many_points(key, count: int, max_points: int) -> str:
    return (f"obstacle id {key} has {count} points, more than max_polygon_points "
            f"({max_points}); it is refused, not simplified")


# CDR encapsulations (first two bytes of a serialized message) whose layout polygon_size
# reads: XCDR1 aligns 8-byte fields to 8, XCDR2 to 4.
_CDR = {b"\x00\x00": (">", 8), b"\x00\x01": ("<", 8), b"\x00\x06": (">", 4),
        b"\x00\x07": ("<", 4)}


def polygon_size(data: bytes) -> tuple[int | None, int] | None:
    """(id, point count) of a serialized PolygonInstanceStamped, read from its bytes without
    deserializing it, so an oversized polygon costs nothing; None if the layout is not known
    (the caller then bounds the message by its byte size)."""
    layout = _CDR.get(bytes(data[:2]))
    if layout is None or len(data) < 16:
        return None
    order, align8 = layout
    body = memoryview(data)[4:]

    def aligned(offset: int, size: int) -> int:
        return -(-offset // size) * size

    try:
        (frame_length,) = struct.unpack_from(order + "I", body, 8)  # after stamp sec, nanosec
        offset = aligned(12 + frame_length, 4)
        (count,) = struct.unpack_from(order + "I", body, offset)
        end = aligned(offset + 4 + 12 * count, align8)  # Point32 x, y, z; then int64 id
        key = struct.unpack_from(order + "q", body, end)[0] if end + 8 <= len(body) else None
    except struct.error:
        return None
    return key, count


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
