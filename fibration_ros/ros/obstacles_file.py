"""The obstacles_file parameter: the static obstacles of a scenario-format YAML file.

The file is named by whoever may set the node's parameters, possibly a client on the network,
so it is read only as a regular file of bounded size, within a bounded time, and a refusal
tells that client nothing about the machine's files (``ObstaclesFileError.public``)."""
from __future__ import annotations

import os
import stat
import threading
from pathlib import Path
from typing import Any

from fibration_ros.ros.field_checks import InputError
from fibration_ros.ros.package_paths import resolve_path
from fibration_ros.core.scenario_file import check_scenario_keys, parse_obstacles
from fibration_ros.core.scene import Obstacle, SceneError

# Default of the parameter max_obstacles_file_bytes, which bounds what a client can make the
# node read.
MAX_OBSTACLES_FILE_BYTES = 1 << 20
# A file read that takes longer is given up (a hung network file system, say).
READ_TIMEOUT_S = 2.0
# scenario keys the node does not read from the file: refused, not ignored (the static obstacles
# would be planned as if the map were empty)
UNREAD_KEYS = {key: "the node reads only the file's obstacles, not an occupancy grid: planned without it, "
                    "the scene would be planned as if the map were empty; give the obstacles as circles and "
                    "polygons" for key in ("occupancy", "unknown_space")}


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


def read_bounded(file: Path, max_bytes: int) -> bytes:
    """At most ``max_bytes`` of a regular file, or OSError/ValueError saying why not.

    Opened non-blocking and checked with fstat before any read, so a FIFO, a device such as
    /dev/zero or a directory is refused at once; the read itself runs in a helper thread, so a
    file system that hangs costs the caller READ_TIMEOUT_S seconds, not forever."""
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
    reader.join(READ_TIMEOUT_S)
    if reader.is_alive():
        raise ValueError(f"reading took longer than {READ_TIMEOUT_S:g} s")
    if "error" in result:
        raise result["error"]
    return result["data"]


def load_static_obstacles(path: str, max_bytes: int, max_points: int) -> tuple[Obstacle, ...]:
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
    if isinstance(data, dict):
        try:   # every key known: a misspelt 'obstacles' would otherwise read as no obstacles at all
            check_scenario_keys(data, "the file", unread=UNREAD_KEYS)
        except SceneError as error:
            raise refuse(str(error)) from None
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
