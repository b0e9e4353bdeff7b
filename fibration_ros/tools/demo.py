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
    from matplotlib.collections import PolyCollection
    from matplotlib.patches import Circle as CirclePatch, Polygon as PolygonPatch

    from fibration_ros.core.kinematics import joint_positions, tip_path
    from fibration_ros.core.scene import Circle

    arm = scenario.scene.arm
    reach = arm.total_length * 1.05
    figure, (left, right) = plt.subplots(1, 2, figsize=(13, 7.8), layout="constrained")
    for axis in (left, right):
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

    # left: stage 2 (the tip of link 2, the 2R base) as the node's markers show it: the stage
    # where det J, the elbow branch, splits the reachable set
    colors = {(0.2, 0.6, 1.0): "elbow-up only (det J > 0)",
              (1.0, 0.3, 0.6): "elbow-down only (det J < 0)",
              (0.6, 0.6, 0.6): "both branches"}
    stages = [m for m in markers.markers if m.ns.startswith("stage_")] if markers else []
    if stages:
        last = min(stages, key=lambda m: abs(int(m.ns.split("_")[1]) - 2))
        # a TRIANGLE_LIST: three points per triangle, the triangle's colour on each
        triangles = np.array([(p.x, p.y) for p in last.points]).reshape(-1, 3, 2)
        rgb = [(round(c.r, 2), round(c.g, 2), round(c.b, 2)) for c in last.colors[::3]]
        for color, label in colors.items():
            mask = np.array([c == color for c in rgb])
            if mask.any():
                left.add_collection(PolyCollection(triangles[mask], facecolors=color,
                                                   edgecolors="none", antialiased=False,
                                                   label=label, zorder=0))
        stage = last.ns.split("_")[1]
        left.set_title(f"stage {stage} ($R_{{{stage}R}}$): where the tip of link {stage} can "
                       "be,\ncoloured by the sign of det J", fontsize=11)
    else:
        left.set_title("no stage workspaces were published", fontsize=11)

    # right: the trajectory the node published
    start = np.array(scenario.query.start)
    joints = joint_positions(arm.link_lengths, start)
    right.plot(*joints.T, "-o", color="tab:blue", lw=3, label="arm at the start")
    if trajectory is not None:
        positions = np.array([list(p.positions) for p in trajectory.points])
        for q in positions[:: max(1, len(positions) // 12)]:
            right.plot(*joint_positions(arm.link_lengths, q).T, color="tab:blue", alpha=0.15)
        right.plot(*joint_positions(arm.link_lengths, positions[-1]).T, "-o",
                   color="tab:green", lw=3, label="arm at the end")
        right.plot(*tip_path(arm.link_lengths, positions).T, color="tab:green", lw=1.5,
                   label="tip path")
    status = result_message.split(":", 1)[0]
    right.set_title(f"the answer: {status}" + (", the published trajectory"
                                               if trajectory is not None else ""), fontsize=11)
    for axis in (left, right):  # below the plot, never over the data
        axis.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3, fontsize=8,
                    frameon=False)
    figure.suptitle("fibration_planner on the paper's 5R arm (config/paper_5r.yaml)\n"
                    + textwrap.fill("~/plan: " + result_message, 150), fontsize=10)
    figure.savefig(path, dpi=110, bbox_inches="tight", pad_inches=0.2)  # the legends below
    plt.close(figure)


class _Inbox:
    def __init__(self):
        self.latest = None
        self.count = 0
        self.event = threading.Event()

    def __call__(self, msg) -> None:
        self.latest, self.count = msg, self.count + 1
        self.event.set()


def run(output: Path, timeout: float) -> int:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from geometry_msgs.msg import Point32, PointStamped, PolygonInstanceStamped
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from std_srvs.srv import Trigger
    from trajectory_msgs.msg import JointTrajectory
    from visualization_msgs.msg import MarkerArray

    from fibration_ros.core.scenario_file import load_scenario

    scenario = load_scenario(resolve_path(SCENARIO))
    config = resolve_path(CONFIG)
    print(f"starting fibration_node with {config}")
    node_process = subprocess.Popen([sys.executable, "-m", "fibration_ros.ros.main", "--ros-args",
                                     "--params-file", str(config)])
    rclpy.init()
    node = rclpy.create_node("fibration_demo")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    try:
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        trajectories, infeasibility, markers, diagnostics = _Inbox(), _Inbox(), _Inbox(), _Inbox()
        node.create_subscription(JointTrajectory, "/fibration_planner/trajectory", trajectories, 10)
        node.create_subscription(DiagnosticStatus, "/fibration_planner/infeasibility",
                                 infeasibility, latched)
        node.create_subscription(MarkerArray, "/fibration_planner/markers", markers, latched)
        node.create_subscription(DiagnosticArray, "/diagnostics", diagnostics, 10)
        obstacles = node.create_publisher(PolygonInstanceStamped, "/fibration_planner/obstacles", 10)
        goals = node.create_publisher(PointStamped, "/fibration_planner/goal", 10)
        joint_states = node.create_publisher(JointState, "/joint_states", 10)
        plan = node.create_client(Trigger, "/fibration_planner/plan")
        if not plan.wait_for_service(timeout_sec=timeout):
            print("the node did not come up", file=sys.stderr)
            return 1
        deadline = time.monotonic() + timeout
        while obstacles.get_subscription_count() == 0 or goals.get_subscription_count() == 0:
            if time.monotonic() > deadline:
                print("the node's subscriptions were not discovered", file=sys.stderr)
                return 1
            time.sleep(0.05)

        obstacle = PolygonInstanceStamped()
        obstacle.header.frame_id = "base_link"
        obstacle.polygon.id = EXTRA_OBSTACLE_ID
        obstacle.polygon.polygon.points = [Point32(x=x, y=y) for x, y in EXTRA_OBSTACLE]
        obstacles.publish(obstacle)
        goal = PointStamped()
        goal.header.frame_id = "base_link"
        goal.point.x, goal.point.y = scenario.query.goal
        goals.publish(goal)
        state = JointState(name=list(scenario.scene.arm.joint_names),
                           position=list(scenario.query.start))
        print(f"sent obstacle id {EXTRA_OBSTACLE_ID}, goal {list(scenario.query.goal)}, "
              f"joint state {list(scenario.query.start)}")

        def inputs_arrived() -> bool:
            array = diagnostics.latest
            for status in array.status if array else ():
                values = {kv.key: kv.value for kv in status.values}
                if status.name.endswith(": inputs") and values.get("start") != "none" \
                        and values.get("dynamic_obstacles") == "1":
                    return True
            return False

        while not inputs_arrived():  # the node reports what it has at 1 Hz
            if time.monotonic() > deadline:
                print("the node did not report the inputs", file=sys.stderr)
                return 1
            joint_states.publish(state)  # a driver streams the joint state
            diagnostics.event.clear()
            diagnostics.event.wait(0.1)

        before = trajectories.count
        future = plan.call_async(Trigger.Request())
        while not future.done():
            joint_states.publish(state)
            time.sleep(0.1)
        response = future.result()
        print(f"~/plan: success={response.success}: {response.message}")
        trajectory = None
        if response.success:
            while trajectories.count == before and time.monotonic() < deadline:
                time.sleep(0.05)
            trajectory = trajectories.latest
            last = trajectory.points[-1]
            print(f"trajectory: {len(trajectory.points)} points over "
                  f"{last.time_from_start.sec + 1e-9 * last.time_from_start.nanosec:.2f} s "
                  f"for joints {list(trajectory.joint_names)}")
        elif infeasibility.event.wait(5.0):
            for kv in infeasibility.latest.values:
                print(f"  {kv.key}: {kv.value}")
        # the markers of this plan (tens of thousands of cells) may arrive after its answer
        wanted = "tip_path" if response.success else "stage_"
        settle = time.monotonic() + 10.0
        while time.monotonic() < settle and not (markers.latest and any(
                m.ns.startswith(wanted) for m in markers.latest.markers)):
            time.sleep(0.05)
        _draw(output, scenario, EXTRA_OBSTACLE, response.message, trajectory, markers.latest)
        print(f"wrote {output}")
        return 0 if response.success else 1
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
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
