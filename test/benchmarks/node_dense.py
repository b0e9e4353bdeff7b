"""The dense scene classes of dense_inputs.py through the node: does every ~/plan answer come
within planning_timeout + 1 s, and does the node stay under 1 GB?

    .venv/bin/python test/benchmarks/node_dense.py [--seeds 3] [--check] [class ...]

Per class, starts the venv's ``fibration_node`` (its arm and link radius, planning_timeout the
class's budget, max_polygon_points and max_obstacles_file_bytes raised to hold the class) in a
domain of its own, streams the start as the joint state, and per seed sets obstacles_file to
the seed's scene (written as a scenario file), publishes its goal (~/goal, ~/goal_pose or
~/goal_joints), waits until the node shows that goal, and times one ~/plan call from the call to
its response. Prints each answer's time, its first words and the node's own breakdown of it
(its ``plan timing`` debug line), and at the end the peak resident memory (VmHWM) of the node
and of its planning process. ``--check``: every feasible answer's published trajectory is
checked by the independent checker after it is timed (a minute or more each on these scenes).

Numbers are measured on whatever machine runs it, under whatever load it has: read them as such.
"""
from __future__ import annotations

import argparse
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

from benchmarks import dense_inputs  # noqa: E402
from benchmarks.node_latency import TIMING_LINE, call  # noqa: E402
from ros_harness.dds import Probe  # noqa: E402
from ros_harness.planner_io import PlannerIO  # noqa: E402


def peak_memory(pid: int) -> int:
    """VmHWM (bytes) of a process: its resident set's high-water mark."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) * 1024
    return 0


def children(pid: int) -> list[int]:
    found = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        found += [int(c) for c in (task / "children").read_text().split()]
    return found


class DenseIO(PlannerIO):
    """PlannerIO with the pose and joint goal topics."""

    def __init__(self, probe, joint_names):
        from geometry_msgs.msg import PoseStamped
        from sensor_msgs.msg import JointState

        super().__init__(probe, joint_names, markers=False)
        self._pose = probe.publisher(PoseStamped, self.node + "/goal_pose")
        self._joints = probe.publisher(JointState, self.node + "/goal_joints")

    def set_query_goal(self, query) -> None:
        from geometry_msgs.msg import PoseStamped
        from sensor_msgs.msg import JointState

        if query.kind == "joints":
            self._joints.publish(JointState(name=self.joint_names, position=list(query.goal_joints)))
            return
        if query.kind == "point":
            self.set_goal(*query.goal)
            return
        msg = PoseStamped()
        msg.header.frame_id = "base_link"
        msg.pose.position.x, msg.pose.position.y = query.goal
        msg.pose.orientation.z = math.sin(query.goal_theta / 2)
        msg.pose.orientation.w = math.cos(query.goal_theta / 2)
        self._pose.publish(msg)


def set_parameters(probe, **values) -> None:
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter

    request = SetParameters.Request(parameters=[Parameter(k, value=v).to_parameter_msg() for k, v in values.items()])
    result = probe.call(SetParameters, "/fibration_planner/set_parameters", request)
    assert all(r.successful for r in result.results), [r.reason for r in result.results]


def checked(scenario, io, mark) -> str:
    """The independent checker's verdict on the trajectory the node published after ``mark``."""
    from oracles.independent_checker import check_trajectory
    from ros_harness.planner_io import trajectory_positions

    positions = trajectory_positions(io.trajectories.wait_for(after=mark, timeout=30))
    report = check_trajectory(scenario.scene, scenario.query, positions)
    return "checker ok" if report.ok else f"CHECKER FAILED: {report.detail}"


def run_class(name: str, seeds: int, folder: Path, check: bool = False) -> list[float]:
    from std_srvs.srv import Trigger
    from domain_coordinator import domain_id as reserve

    scenarios = [dense_inputs.scenario_of(name, seed) for seed in range(1 if name == "hole_318" else seeds)]
    files = []
    for seed, (scenario, _) in enumerate(scenarios):
        path = folder / f"{name}_{seed}.yaml"
        data = yaml.safe_load(Path(scenario.source).read_text()) if scenario.source else dense_inputs.dense_scene(name, seed)
        path.write_text(yaml.safe_dump(data, default_flow_style=None))
        files.append(path)
    scenario, budget = scenarios[0]
    arm = scenario.scene.arm
    points = max([len(o.shell) for o in scenario.scene.polygons] + [3])
    args = ["-p", f"link_lengths:={list(arm.link_lengths)}", "-p", f"link_radius:={arm.link_radius}",
            "-p", f"planning_timeout:={budget}", "-p", f"max_polygon_points:={max(points, 4096)}",
            "-p", f"max_obstacles_file_bytes:={64 << 20}", "-p", f"obstacles_file:={files[0]}"]
    walls = []
    with reserve() as domain:
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain), PYTHONUNBUFFERED="1")
        log = open(folder / f"{name}.log", "w")
        node = subprocess.Popen([str(Path(sys.executable).parent / "fibration_node"), "--ros-args", *args,
                                 "--log-level", "fibration_planner:=debug"],
                                env=env, stdout=log, stderr=subprocess.STDOUT)
        probe = Probe(domain)
        try:
            io = DenseIO(probe, list(arm.joint_names))
            io.set_start(scenario.query.start)
            client = probe.node.create_client(Trigger, "/fibration_planner/plan")
            assert client.wait_for_service(timeout_sec=180.0), "~/plan not offered in 180 s"
            for seed, ((scenario, budget), path) in enumerate(zip(scenarios, files)):
                if seed:
                    set_parameters(probe, obstacles_file=str(path))
                    io.set_start(scenario.query.start)
                io.set_query_goal(scenario.query)
                time.sleep(1.0)   # the goal's message and the file's preparation arrive first
                mark = io.trajectories.mark()
                response, wall = call(client, budget + 30.0)
                walls.append(wall - budget)
                answer = response.message.split(";")[0][:90] if response else "no answer"
                if check and response is not None and response.success:
                    answer += f" ({checked(scenario, io, mark)})"
                log.flush()
                timing = TIMING_LINE.findall((folder / f"{name}.log").read_text())
                print(f"{name}_{seed}: {wall:.2f} s on a {budget:g} s budget (over by "
                      f"{max(0.0, wall - budget):.2f} s): {answer}\n  node: {timing[-1] if timing else '?'}",
                      flush=True)
            worker = children(node.pid)
            memory = ", ".join(f"planning process {peak_memory(c) / 2**20:.0f} MB" for c in worker)
            print(f"== {name}: worst wall - budget {max(walls):+.2f} s; peak node "
                  f"{peak_memory(node.pid) / 2**20:.0f} MB, {memory}", flush=True)
        finally:
            probe.close()
            node.send_signal(signal.SIGINT)
            node.wait(timeout=30)
    return walls


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--keep", metavar="DIR", help="write the scenes and the nodes' logs there (kept)")
    parser.add_argument("--check", action="store_true", help="check every feasible answer's trajectory")
    parser.add_argument("names", nargs="*", help="classes to run (default all)")
    args = parser.parse_args(argv)
    print(f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f}", flush=True)
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(args.keep or scratch)
        folder.mkdir(parents=True, exist_ok=True)
        for name in args.names or [*dense_inputs.CLASSES, "hole_318"]:
            run_class(name, args.seeds, folder, args.check)
    print(f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
