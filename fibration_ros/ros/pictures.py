"""What ~/markers shows: the latest picture of the inputs and the answer (``Picture``), and its
markers (``MarkerPublisher``), made only while someone watches. A picture with the stage
workspaces needs their cells from the planning session first (``cells_for``)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fibration_ros.ros.grid_markers import crossed_markers, grid_markers
from fibration_ros.ros.input_state import Snapshot
from fibration_ros.ros.markers import markers_msg
from fibration_ros.ros.start_and_goal import goal_kind


@dataclass(frozen=True, eq=False)
class Picture:
    """The inputs, the trajectory's positions (None: none), whether with the start's stage
    workspaces, and the grid's cells the answer's motion crosses (``Outcome.marked_cells``)."""

    snapshot: Snapshot
    positions: np.ndarray | None
    stages: bool
    marked: tuple | None = None

    @property
    def cells_key(self) -> tuple:
        """What its stage workspaces depend on."""
        settings = self.snapshot.settings
        return (self.snapshot.scene, settings.resolution, self.snapshot.occupancy, self.snapshot.start)


class MarkerPublisher:
    """~/markers, sent only when the picture changed. The stage workspaces' markers (thousands
    of triangles) are built once per set of workspaces and reused while it stays, so a new
    trajectory among the same stages costs only its own markers."""

    def __init__(self, publisher, clock):
        self._publisher, self._clock = publisher, clock
        self._key = None  # what the latest ~/markers showed
        self._cells: tuple | None = None  # (workspaces, frame, their markers)
        self._grid: tuple | None = None   # (what the grid's markers show, their markers)

    @property
    def watched(self) -> bool:
        """Does anyone subscribe to ~/markers (RViz, a recorder)? Pictures are made only then."""
        return self._publisher.get_subscription_count() > 0

    def publish(self, snapshot: Snapshot, workspaces, positions=None, marked=None) -> None:
        settings = snapshot.settings
        # Repeated requests on unchanged inputs give the same picture: building and sending
        # the workspaces' triangles again would only cost time (latched anyway).
        key = (snapshot.scene, snapshot.occupancy, settings.resolution, settings.base_frame,
               settings.goal_tolerance, snapshot.start, goal_kind(snapshot.goal), snapshot.goal, len(workspaces),
               None if positions is None else positions.tobytes(), marked)
        if key == self._key:
            return
        self._key = key
        stamp = self._clock.now().to_msg()
        message = markers_msg(settings.base_frame, stamp, settings.arm,
                              settings.static_obstacles, snapshot.dynamic, snapshot.start,
                              snapshot.goal, settings.goal_tolerance, (), positions)
        # after the obstacles, before goal, arm and path: markers_msg's own order
        first = 1 + sum(1 for m in message.markers[1:] if m.ns.startswith("obstacles_"))
        cells = self._grid_markers(snapshot, stamp, marked) + self._stage_markers(workspaces, settings, stamp)
        message.markers = message.markers[:first] + cells + message.markers[first:]
        self._publisher.publish(message)

    def _stage_markers(self, workspaces, settings, stamp) -> list:
        """The stage workspaces' markers, built once per set of workspaces."""
        if not workspaces:
            return []
        if self._cells is None or self._cells[0] is not workspaces or self._cells[1] != settings.base_frame:
            cells = markers_msg(settings.base_frame, stamp, settings.arm, (), (), None, None,
                                settings.goal_tolerance, workspaces).markers[1:]
            self._cells = (workspaces, settings.base_frame, cells)
        return self._restamped(self._cells[2], stamp)

    def _grid_markers(self, snapshot: Snapshot, stamp, marked) -> list:
        """The grid's occupied and unknown cells, built once per grid, and the cells crossed."""
        occupancy, settings = snapshot.occupancy, snapshot.settings
        if occupancy is None:
            return []
        arm = settings.arm
        shown = (occupancy, settings.base_frame, arm.total_length + arm.link_radius)
        if self._grid is None or self._grid[0] != shown:
            self._grid = (shown, grid_markers(settings.base_frame, stamp, occupancy.grid, occupancy.occupied_threshold,
                                              occupancy.free_threshold, shown[2]))
        return self._restamped(self._grid[1], stamp) + crossed_markers(settings.base_frame, stamp, occupancy.grid,
                                                                       marked)

    @staticmethod
    def _restamped(markers: list, stamp) -> list:
        for marker in markers:
            marker.header.stamp = stamp
        return list(markers)


class Pictures:
    """The latest picture, and the stage cells last drawn (reused while scene, resolution and
    start stay: no call to the session, no new triangles)."""

    def __init__(self, markers: MarkerPublisher):
        self.markers = markers
        self.latest: Picture | None = None
        self._cells: tuple | None = None   # (cells_key, the session's StageCells)

    def show(self, picture: Picture) -> Picture | None:
        """Make ``picture`` the latest. Sent at once without stage workspaces; with them it is
        returned, to be drawn later (``draw``), after the caller was answered and once the
        calls pause: its thousands of triangles cost the node's GIL while rclpy converts
        them. Nothing is sent while ~/markers has no subscriber; one that appears gets the
        latest picture (``latest``)."""
        self.latest = picture
        if not self.markers.watched:
            return None
        if picture.stages:
            return picture
        self.draw(picture, ())
        return None

    def cells_for(self, picture: Picture):
        """The picture's stage cells, if drawn before."""
        if not picture.stages or self._cells is None or self._cells[0] != picture.cells_key:
            return None
        return self._cells[1]

    def current(self, picture: Picture) -> bool:
        """Still the picture to show, to someone watching: an older one is never drawn over
        a newer (a kept trajectory's, sent at once)."""
        return picture is self.latest and self.markers.watched

    def draw(self, picture: Picture, cells) -> None:
        if picture.stages and cells:
            self._cells = (picture.cells_key, cells)
        self.markers.publish(picture.snapshot, cells if picture.stages else (), picture.positions, picture.marked)
