"""fibration-demo: the node on the default 5R config, driven over DDS like a robot would.

Starts ``fibration_node`` with config/paper_5r.yaml as a subprocess, publishes one extra
obstacle on ~/obstacles, the arm's joint state and the goal, calls ~/plan, prints the answer
and draws what came back (trajectory, markers) into a PNG.
"""
from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np

from fibration_ros.ros.package_paths import resolve_path

CONFIG = "package://fibration_ros/config/paper_5r.yaml"
SCENARIO = "package://fibration_ros/config/paper_5r_scenario.yaml"
# One obstacle sent over ~/obstacles on top of the config's static ones: it sits beside the
# paper's path, so the plan has to respect it without the problem becoming a different one.
EXTRA_OBSTACLE_ID = 1
EXTRA_OBSTACLE = [(-0.35, -0.9), (0.05, -0.9), (0.05, -0.5), (-0.35, -0.5)]


def _draw(path: Path, scenario, extra, result_message: str, trajectory, markers) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, (left, right) = plt.subplots(1, 2, figsize=(13, 7.8), layout="constrained")
    for axis in (left, right):
        _draw_scene(axis, scenario, extra)
    _draw_stage(left, markers)
    _draw_trajectory(right, scenario, result_message, trajectory)
    for axis in (left, right):  # below the plot, never over the data
        axis.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3, fontsize=8,
                    frameon=False)
    figure.suptitle("fibration_planner on the paper's 5R arm (config/paper_5r.yaml)\n"
                    + textwrap.fill("~/plan: " + result_message, 150), fontsize=10)
    figure.savefig(path, dpi=110, bbox_inches="tight", pad_inches=0.2)  # the legends below
    plt.close(figure)


def _draw_scene(axis, scenario, extra) -> None:
    """The obstacles (the one sent on ~/obstacles apart), the goal, the arm's reach."""
    from matplotlib.patches import Circle as CirclePatch, Polygon as PolygonPatch

    from fibration_ros.core.scene import Circle

    reach = scenario.scene.arm.total_length * 1.05
    for obstacle in scenario.scene.obstacles:
        if isinstance(obstacle, Circle):
            axis.add_patch(CirclePatch(obstacle.center, obstacle.radius, color="tab:red"))
        else:
            axis.add_patch(PolygonPatch(obstacle.shell, color="tab:red"))
    axis.add_patch(PolygonPatch(extra, color="tab:orange", label="obstacle sent on ~/obstacles"))
    axis.plot(*scenario.query.goal, marker="*", color="gold", markersize=16,
              markeredgecolor="k", linestyle="none", label="goal")
    axis.set_xlim(-reach, reach)
    axis.set_ylim(-reach, reach)
    axis.set_aspect("equal")
    axis.set_xlabel("x [m]")
    axis.set_ylabel("y [m]")
    axis.grid(alpha=0.3)


def _draw_stage(axis, markers) -> None:
    """Stage 2 (the tip of link 2, the 2R base) as the node's markers show it: the stage where
    det J, the elbow branch, splits the reachable set."""
    from matplotlib.collections import PolyCollection

    colors = {(0.2, 0.6, 1.0): "elbow-up only (det J > 0)",
              (1.0, 0.3, 0.6): "elbow-down only (det J < 0)",
              (0.6, 0.6, 0.6): "both branches"}
    stages = [m for m in markers.markers if m.ns.startswith("stage_")] if markers else []
    if not stages:
        axis.set_title("no stage workspaces were published", fontsize=11)
        return
    last = min(stages, key=lambda m: abs(int(m.ns.split("_")[1]) - 2))
    # a TRIANGLE_LIST: three points per triangle, the triangle's colour on each
    triangles = np.array([(p.x, p.y) for p in last.points]).reshape(-1, 3, 2)
    rgb = [(round(c.r, 2), round(c.g, 2), round(c.b, 2)) for c in last.colors[::3]]
    for color, label in colors.items():
        mask = np.array([c == color for c in rgb])
        if mask.any():
            axis.add_collection(PolyCollection(triangles[mask], facecolors=color, edgecolors="none",
                                               antialiased=False, label=label, zorder=0))
    stage = last.ns.split("_")[1]
    axis.set_title(f"stage {stage} ($R_{{{stage}R}}$): where the tip of link {stage} can "
                   "be,\ncoloured by the sign of det J", fontsize=11)


def _draw_trajectory(axis, scenario, result_message: str, trajectory) -> None:
    """The arm at the start, and the trajectory the node published."""
    from fibration_ros.core.kinematics import joint_positions, tip_path

    lengths = scenario.scene.arm.link_lengths
    axis.plot(*joint_positions(lengths, np.array(scenario.query.start)).T, "-o", color="tab:blue", lw=3,
              label="arm at the start")
    if trajectory is not None:
        positions = np.array([list(p.positions) for p in trajectory.points])
        for q in positions[:: max(1, len(positions) // 12)]:
            axis.plot(*joint_positions(lengths, q).T, color="tab:blue", alpha=0.15)
        axis.plot(*joint_positions(lengths, positions[-1]).T, "-o", color="tab:green", lw=3, label="arm at the end")
        axis.plot(*tip_path(lengths, positions).T, color="tab:green", lw=1.5, label="tip path")
    status = result_message.split(":", 1)[0]
    axis.set_title(f"the answer: {status}" + (", the published trajectory" if trajectory is not None else ""),
                   fontsize=11)


class _Inbox:
    def __init__(self):
        self.latest = None
        self.count = 0
        self.event = threading.Event()

    def __call__(self, msg) -> None:
        self.latest, self.count = msg, self.count + 1
        self.event.set()


class _Client:
    """The demo's own rclpy node, spun in a thread: what a robot's driver and a caller of the
    planner do, over DDS."""

    def __init__(self, timeout: float):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
        from geometry_msgs.msg import PointStamped, PolygonInstanceStamped
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import JointState
        from std_srvs.srv import Trigger
        from trajectory_msgs.msg import JointTrajectory
        from visualization_msgs.msg import MarkerArray

        rclpy.init()
        self.node = node = rclpy.create_node("fibration_demo")
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(node)
        threading.Thread(target=self.executor.spin, daemon=True).start()
        self.deadline = time.monotonic() + timeout
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.trajectories, self.infeasibility, self.markers, self.diagnostics = _Inbox(), _Inbox(), _Inbox(), _Inbox()
        node.create_subscription(JointTrajectory, "/fibration_planner/trajectory", self.trajectories, 10)
        node.create_subscription(DiagnosticStatus, "/fibration_planner/infeasibility", self.infeasibility, latched)
        node.create_subscription(MarkerArray, "/fibration_planner/markers", self.markers, latched)
        node.create_subscription(DiagnosticArray, "/diagnostics", self.diagnostics, 10)
        self.obstacles = node.create_publisher(PolygonInstanceStamped, "/fibration_planner/obstacles", 10)
        self.goals = node.create_publisher(PointStamped, "/fibration_planner/goal", 10)
        self.joint_states = node.create_publisher(JointState, "/joint_states", 10)
        self.plan = node.create_client(Trigger, "/fibration_planner/plan")

    def node_up(self, timeout: float) -> str:
        """Why the node cannot be used (empty once ~/plan and its subscriptions are there)."""
        if not self.plan.wait_for_service(timeout_sec=timeout):
            return "the node did not come up"
        while self.obstacles.get_subscription_count() == 0 or self.goals.get_subscription_count() == 0:
            if time.monotonic() > self.deadline:
                return "the node's subscriptions were not discovered"
            time.sleep(0.05)
        return ""

    def send(self, scenario) -> None:
        """The extra obstacle and the goal; the joint state follows as a stream (``state``)."""
        from geometry_msgs.msg import Point32, PointStamped, PolygonInstanceStamped
        from sensor_msgs.msg import JointState

        obstacle = PolygonInstanceStamped()
        obstacle.header.frame_id = "base_link"
        obstacle.polygon.id = EXTRA_OBSTACLE_ID
        obstacle.polygon.polygon.points = [Point32(x=x, y=y) for x, y in EXTRA_OBSTACLE]
        self.obstacles.publish(obstacle)
        goal = PointStamped()
        goal.header.frame_id = "base_link"
        goal.point.x, goal.point.y = scenario.query.goal
        self.goals.publish(goal)
        self.state = JointState(name=list(scenario.scene.arm.joint_names), position=list(scenario.query.start))
        print(f"sent obstacle id {EXTRA_OBSTACLE_ID}, goal {list(scenario.query.goal)}, "
              f"joint state {list(scenario.query.start)}")

    def inputs_arrived(self) -> bool:
        """The node reported the joint state and the obstacle (it reports what it has at 1 Hz),
        or the time is over (False then); the joint state streams meanwhile, as from a driver."""
        while time.monotonic() < self.deadline:
            array = self.diagnostics.latest
            for status in array.status if array else ():
                values = {kv.key: kv.value for kv in status.values}
                if status.name.endswith(": inputs") and values.get("start") != "none" \
                        and values.get("dynamic_obstacles") == "1":
                    return True
            self.joint_states.publish(self.state)
            self.diagnostics.event.clear()
            self.diagnostics.event.wait(0.1)
        return False

    def call_plan(self):
        """~/plan's response, and the trajectory it published (None when it published none)."""
        from std_srvs.srv import Trigger

        before = self.trajectories.count
        future = self.plan.call_async(Trigger.Request())
        while not future.done():
            self.joint_states.publish(self.state)
            time.sleep(0.1)
        response = future.result()
        if not response.success:
            return response, None
        while self.trajectories.count == before and time.monotonic() < self.deadline:
            time.sleep(0.05)
        return response, self.trajectories.latest

    def markers_of(self, response):
        """The markers of this answer, which arrive after it (their stage workspaces are built
        once the caller is answered), or the latest ones after 10 s."""
        wanted = "tip_path" if response.success else "stage_"
        settle = time.monotonic() + 10.0
        while time.monotonic() < settle and not (self.markers.latest and any(
                m.ns.startswith(wanted) for m in self.markers.latest.markers)):
            time.sleep(0.05)
        return self.markers.latest

    def close(self) -> None:
        import rclpy

        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown()


def run(output: Path, timeout: float) -> int:
    from fibration_ros.core.scenario_file import load_scenario

    scenario = load_scenario(resolve_path(SCENARIO))
    config = resolve_path(CONFIG)
    print(f"starting fibration_node with {config}")
    node_process = subprocess.Popen([sys.executable, "-m", "fibration_ros.ros.main", "--ros-args",
                                     "--params-file", str(config)])
    client = _Client(timeout)
    try:
        problem = client.node_up(timeout)
        if problem:
            print(problem, file=sys.stderr)
            return 1
        client.send(scenario)
        if not client.inputs_arrived():
            print("the node did not report the inputs", file=sys.stderr)
            return 1
        response, trajectory = client.call_plan()
        print(f"~/plan: success={response.success}: {response.message}")
        if trajectory is not None:
            last = trajectory.points[-1]
            print(f"trajectory: {len(trajectory.points)} points over "
                  f"{last.time_from_start.sec + 1e-9 * last.time_from_start.nanosec:.2f} s "
                  f"for joints {list(trajectory.joint_names)}")
        elif client.infeasibility.event.wait(5.0):
            for kv in client.infeasibility.latest.values:
                print(f"  {kv.key}: {kv.value}")
        _draw(output, scenario, EXTRA_OBSTACLE, response.message, trajectory, client.markers_of(response))
        print(f"wrote {output}")
        return 0 if response.success else 1
    finally:
        client.close()
        node_process.send_signal(signal.SIGINT)
        try:
            node_process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            node_process.kill()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path, default=Path("fibration_demo.png"),
                        help="where to write the picture (default: %(default)s)")
    parser.add_argument("--timeout", type=float, default=60.0,
                        help="seconds to wait for the node at each step (default: %(default)s)")
    args = parser.parse_args(argv)
    # keep the demo's DDS traffic on this machine unless the user chose otherwise
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    try:
        return run(args.output, args.timeout)
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
