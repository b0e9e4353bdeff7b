"""Occupancy-grid updates replanned with auto_replan, over real DDS, with a client node.

Starts the venv's ``fibration_node`` for the shared map occ_3r_022_feasible_dense (600 x 600
cells of 1 cm, the 3R arm) with auto_replan, publishes the map on ~/occupancy_grid (reliable,
transient local, as a costmap does) and the scenario's start, and prints:
- the first trajectory: from the joint state to the trajectory (the node's first plan);
- grid updates that change 1 % of the cells (a 0.6 m square object of 60 x 60 occupied cells,
  3,600 of the 360,000), --moves times: the object appears at a place within the arm's reach
  clear of the current trajectory (checked by the independent checker against the cell
  squares), then goes again: from each grid message to the node's answer for it (the
  kept-trajectory status naming that obstacle revision, or a new trajectory), median and worst,
  appearing and going apart;
- the object appearing across the first trajectory where a detour exists (asked of the
  planning session in-process first), --cuts times: from the message to the warning and to the
  new trajectory, which the independent checker must accept against the cell squares (every
  occupied and unknown cell), then the object going again and the first trajectory planned
  afresh (another goal, then the goal again);
and the load average at the start and the end.

    .venv/bin/python test/benchmarks/node_grid_update.py [--moves 10] [--cuts 5] [--timeout 5.0]

Numbers are measured on whatever machine runs it, under whatever load it has: read them as such.
"""
from __future__ import annotations

import argparse
import dataclasses
import gc
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(HERE.parent))  # test/: the helpers' root, as pytest's pythonpath
sys.path.insert(0, str(HERE))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

from node_replan import Arrivals, quiet, summary  # noqa: E402
from oracles.independent_checker import check_trajectory  # noqa: E402
from oracles.occupancy_maps import squares_scene  # noqa: E402
from ros_harness.dds import Probe  # noqa: E402
from ros_harness.grids import grid_message, latched_qos  # noqa: E402
from ros_harness.planner_io import PlannerIO, diagnostic_values, trajectory_positions  # noqa: E402

from fibration_ros.core.kinematics import joint_positions  # noqa: E402
from fibration_ros.core.scenario_file import load_scenario  # noqa: E402

SCENARIO = REPO.parent / "shared" / "maps" / "occ_3r_022_feasible_dense.yaml"
JOINTS = ["joint1", "joint2", "joint3"]
SIDE = 60   # cells of the object's side: 60 x 60 = 1 % of 600 x 600


class Map:
    """The scenario's grid and the object placed on it."""

    def __init__(self, scenario):
        self.scenario = scenario
        grid = scenario.occupancy.grid
        self.base, self.resolution = grid.data.copy(), grid.resolution
        self.origin = (grid.origin_x, grid.origin_y, grid.origin_yaw)
        self.grid = grid
        # the map's cell squares the arm can reach, once (the independent checker's scene): cells
        # whose centre lies within the reach plus a cell's half diagonal
        arm = scenario.scene.arm
        rows, columns = np.indices(self.base.shape)
        centres = grid.to_plane(np.stack([columns + 0.5, rows + 0.5], axis=-1))
        near = np.hypot(centres[..., 0], centres[..., 1]) <= arm.total_length + arm.link_radius + self.resolution
        self._near = near
        self._base_scene = squares_scene(arm, ((self.base >= 65) | (self.base < 0)) & near, self.resolution,
                                         self.origin)

    def with_object(self, centre) -> np.ndarray | None:
        """The map with the object about ``centre`` (m), None if it would leave the map."""
        column, row = np.floor(self.grid.to_grid(np.asarray(centre))).astype(int) - SIDE // 2
        if not (0 <= row <= self.base.shape[0] - SIDE and 0 <= column <= self.base.shape[1] - SIDE):
            return None
        data = self.base.copy()
        data[row:row + SIDE, column:column + SIDE] = 100
        return data

    def blocked(self, data):
        """The independent checker's scene of ``data``: the base map's squares and those that differ."""
        changed = (data != self.base) & self._near
        if not changed.any():
            return self._base_scene
        extra = squares_scene(self._base_scene.arm, changed & ((data >= 65) | (data < 0)), self.resolution, self.origin)
        return dataclasses.replace(self._base_scene, obstacles=self._base_scene.obstacles + extra.obstacles)

    def message(self, data, stamp: int):
        return grid_message(data, self.resolution, self.origin, stamp_sec=stamp)


def ring_places(count: int = 48) -> list[tuple[float, float]]:
    """Candidate centres within the 3R arm's reach (2.4 m), on rings about the base."""
    return [(r * np.cos(a), r * np.sin(a)) for r in (1.2, 1.7, 2.1)
            for a in np.linspace(0, 2 * np.pi, count // 3, endpoint=False)]


def far_places(world: Map, query, positions, enough: int = 8) -> list[tuple[float, float]]:
    """Up to ``enough`` candidate places where the object leaves the trajectory clear."""
    places = []
    for place in ring_places():
        data = world.with_object(place)
        if data is not None and check_trajectory(world.blocked(data), query, positions).ok:
            places.append(place)
            if len(places) == enough:
                break
    return places


def detour_place(world: Map, query, positions):
    """A place on the trajectory's tip or wrist path where the object leaves a detour (the
    session in-process finds one), or None."""
    from fibration_ros.core.occupancy_grid import occupancy_grid
    from fibration_ros.core.resolution import Resolution
    from fibration_ros.planner.deadline import Budget
    from fibration_ros.planner.plan_request import GridInput, PlanRequest
    from fibration_ros.planner.session import PlanningSession

    arm = world.scenario.scene.arm
    for fraction, joint in ((0.5, -1), (0.4, -1), (0.6, -1), (0.3, -1), (0.7, -1), (0.5, -2), (0.35, -2), (0.65, -2),
                            (0.2, -1), (0.8, -1)):
        tip = joint_positions(arm.link_lengths, positions[int(fraction * (len(positions) - 1))])[joint]
        data = world.with_object(tip)
        if data is None or check_trajectory(world.blocked(data), query, positions).ok:
            continue
        grid = occupancy_grid(world.resolution, world.origin, data.shape[1], data.shape[0], data.reshape(-1))
        request = PlanRequest(world.scenario.scene, Resolution(), query, 1.0, budget=Budget.starting_now(5.0),
                              occupancy=GridInput(grid))
        if PlanningSession().plan(request).result.status.value == "feasible":
            return tip
    return None


class Run:
    """The node, its client and what the client receives."""

    def __init__(self, probe: Probe, world: Map):
        from diagnostic_msgs.msg import DiagnosticStatus
        from nav_msgs.msg import OccupancyGrid
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from trajectory_msgs.msg import JointTrajectory

        statuses = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.statuses = Arrivals(probe, DiagnosticStatus, "/fibration_planner/infeasibility", statuses)
        self.trajectories = Arrivals(probe, JointTrajectory, "/fibration_planner/trajectory", 10)
        self.grids = probe.publisher(OccupancyGrid, "/fibration_planner/occupancy_grid", latched_qos())
        self.io = PlannerIO(probe, JOINTS, markers=False)
        self.world, self.revision, self.stamp = world, 0, 0

    def publish(self, data) -> float:
        """Publish a grid (a new obstacle set): the time it was sent."""
        self.stamp += 1
        message = self.world.message(data, self.stamp)
        sent = time.monotonic()
        self.grids.publish(message)
        self.revision += 1
        return sent

    def answered(self, sent: float, timeout: float = 10.0) -> float | None:
        """Seconds from ``sent`` to the kept status for the latest revision or a new trajectory."""
        kept_at, _ = self.statuses.first(lambda s, r=self.revision: diagnostic_values(s).get(
            "verified_for_revision") == str(r), sent, timeout=timeout)
        new_at, _ = self.trajectories.first(lambda m: True, sent, timeout=0.0)
        times = [t for t in (kept_at, new_at) if t is not None]
        return min(times) - sent if times else None


def moves(run: Run, query, count: int) -> tuple[list, list, int]:
    """The object appearing clear of the trajectory and going again, ``count`` times."""
    world = run.world
    current = trajectory_positions(run.trajectories.last())
    places = far_places(world, query, current)
    appear, vanish, unanswered = [], [], 0
    quiet(0.5)
    for k in range(count):
        for times, data in ((appear, world.with_object(places[(7 * k) % len(places)])), (vanish, world.base)):
            took = run.answered(run.publish(data))
            if took is None:
                unanswered += 1
            else:
                times.append(took)
            quiet(0.5)
    return appear, vanish, unanswered


def back_to_the_first_trajectory(run: Run, query) -> None:
    """Another goal and then the goal again: the node plans its first trajectory afresh (the same
    inputs and seed give the same trajectory), so every cut is made on it."""
    for goal in ((query.goal[0] + 0.1, query.goal[1]), query.goal):
        sent = time.monotonic()
        run.io.set_goal(*goal)
        run.trajectories.first(lambda m: True, sent, timeout=30.0)


def cuts(run: Run, query, count: int) -> tuple[list, list, int, int]:
    """The object appearing across the first trajectory (where a detour exists), then going
    again and the first trajectory planned afresh, ``count`` times."""
    from diagnostic_msgs.msg import DiagnosticStatus

    warned, detoured, rejected = [], [], 0
    place = detour_place(run.world, query, trajectory_positions(run.trajectories.last()))
    if place is None:
        return warned, detoured, rejected, count
    data = run.world.with_object(place)
    for _ in range(count):
        quiet(0.5)
        sent = run.publish(data)
        warn_at, _ = run.statuses.first(lambda s: s.level == DiagnosticStatus.WARN, sent)
        new_at, new = run.trajectories.first(lambda m: True, sent)
        if warn_at:
            warned.append(warn_at - sent)
        if new is not None:
            detoured.append(new_at - sent)
            rejected += not check_trajectory(run.world.blocked(data), query, trajectory_positions(new)).ok
        quiet(0.5)
        run.answered(run.publish(run.world.base), timeout=30.0)
        back_to_the_first_trajectory(run, query)
    return warned, detoured, rejected, 0


def start_node(domain: int, world: Map, timeout: float):
    arm, query = world.scenario.scene.arm, world.scenario.query
    params = {"link_lengths": "[" + ",".join(map(str, arm.link_lengths)) + "]", "link_radius": arm.link_radius,
              "goal": f"[{query.goal[0]},{query.goal[1]}]", "goal_tolerance": query.goal_tolerance,
              "auto_replan": "true", "planning_timeout": timeout}
    args = [item for key, value in params.items() for item in ("-p", f"{key}:={value}")]
    log = open(f"/tmp/node_grid_update_{os.getpid()}.log", "w")
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), PYTHONUNBUFFERED="1")
    return subprocess.Popen([str(Path(sys.executable).parent / "fibration_node"), "--ros-args", *args],
                            env=env, stdout=log, stderr=subprocess.STDOUT)


def measure(probe: Probe, world: Map, options) -> int:
    query = world.scenario.query
    run = Run(probe, world)
    sent = run.publish(world.base)
    run.io.inputs(lambda v: v["occupancy_grid"] != "none", timeout=30.0)
    began = time.monotonic()
    run.io.start = list(query.start)
    run.io.publish_joint_state()
    arrival, first = run.trajectories.first(lambda m: True, began, timeout=120)
    if first is None:
        print("no first trajectory within 120 s")
        return 1
    print(f"first trajectory (the node's first plan, the map sent {began - sent:.2f} s before): joint state -> "
          f"trajectory {(arrival - began) * 1000:.0f} ms")
    warned, detoured, rejected, no_place = cuts(run, query, options.cuts)
    appear, vanish, unanswered = moves(run, query, options.moves)
    print(f"1 % of the cells changed away from the trajectory: message -> answer: object appears {summary(appear)}; "
          f"object goes {summary(vanish)} ({unanswered} unanswered)")
    print(f"1 % of the cells changed across the trajectory: message -> warning {summary(warned)}; message -> new "
          f"trajectory {summary(detoured)} ({rejected} rejected by the independent checker"
          f"{'; no place for it on the first trajectory' if no_place else ''})")
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--moves", type=int, default=10)
    parser.add_argument("--cuts", type=int, default=5)
    parser.add_argument("--timeout", type=float, default=5.0, help="the node's planning_timeout")
    options = parser.parse_args()
    from domain_coordinator import domain_id as reserve
    from std_srvs.srv import Trigger

    gc.disable()   # the client collects its garbage in the quiet spells only (node_replan.quiet)
    print(f"load average at the start: {os.getloadavg()[0]:.2f}")
    world = Map(load_scenario(SCENARIO))
    with reserve() as domain:
        node = start_node(domain, world, options.timeout)
        probe = Probe(domain)
        try:
            client = probe.node.create_client(Trigger, "/fibration_planner/plan")
            if not client.wait_for_service(timeout_sec=120.0):
                print("the node did not offer ~/plan within 120 s")
                return 1
            probe.node.destroy_client(client)
            status = measure(probe, world, options)
            print(f"load average at the end: {os.getloadavg()[0]:.2f}")
            return status
        finally:
            probe.close()
            node.send_signal(signal.SIGINT)
            node.wait(timeout=15)


if __name__ == "__main__":
    sys.exit(main())
