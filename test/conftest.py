"""Fixtures for the ROS tests: one colcon build per session, DDS isolated per node process.

Every node process and its test-side probe share a ROS domain id that domain_coordinator
reserves for them alone, and discovery stays on this machine, so tests neither see each other
nor anything else on the network.
"""
from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO.parent / "shared" / "scenarios"
JOINTS_5R = ["joint1", "joint2", "joint3", "joint4", "joint5"]
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_STATIC_PEERS", None)


class RosInstall:
    """A colcon install of this package, and the environment `ros2 run` would have."""

    def __init__(self, workspace: Path):
        self.workspace = workspace
        self.prefix = workspace / "install" / "fibration_ros"
        site = self.prefix / "lib" / f"python{sys.version_info[0]}.{sys.version_info[1]}" \
            / "site-packages"
        self.env = dict(os.environ)
        self.env["AMENT_PREFIX_PATH"] = os.pathsep.join(
            p for p in (str(self.prefix), os.environ.get("AMENT_PREFIX_PATH", "")) if p)
        # what sourcing install/setup.bash prepends: the installed copy, not the source tree
        self.env["PYTHONPATH"] = os.pathsep.join(
            p for p in (str(site), os.environ.get("PYTHONPATH", "")) if p)
        self.env["PYTHONUNBUFFERED"] = "1"


@pytest.fixture(scope="session")
def ros_install(tmp_path_factory) -> RosInstall:
    colcon = shutil.which("colcon", path=os.pathsep.join(
        [str(Path(sys.executable).parent), os.environ.get("PATH", "")]))
    if colcon is None:
        pytest.fail("colcon is not installed (pip install colcon-common-extensions)")
    workspace = tmp_path_factory.mktemp("colcon_ws")
    build = subprocess.run(
        [colcon, "--log-base", str(workspace / "log"), "build", "--base-paths", str(REPO),
         "--build-base", str(workspace / "build"), "--install-base", str(workspace / "install"),
         "--event-handlers", "console_direct-"],
        cwd=workspace, capture_output=True, text=True, timeout=300)
    if build.returncode != 0:
        pytest.fail(f"colcon build failed:\n{build.stdout[-3000:]}\n{build.stderr[-3000:]}")
    install = RosInstall(workspace)
    # get_package_prefix() in the test process finds the build, as `ros2 run` would
    os.environ["AMENT_PREFIX_PATH"] = install.env["AMENT_PREFIX_PATH"]
    return install


@pytest.fixture(scope="module")
def domain_id():
    from domain_coordinator import domain_id as reserve

    with reserve() as value:
        yield value


class Inbox:
    """Messages of one subscription, waited on with a predicate."""

    def __init__(self):
        self.messages: list = []
        self._condition = threading.Condition()

    def __call__(self, msg) -> None:
        with self._condition:
            self.messages.append(msg)
            self._condition.notify_all()

    def wait_for(self, predicate=lambda msg: True, timeout: float = 20.0, after: int = 0):
        """First message (from index ``after`` on) satisfying ``predicate``, or fail."""
        deadline = time.monotonic() + timeout
        with self._condition:
            while True:
                for msg in self.messages[after:]:
                    if predicate(msg):
                        return msg
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise AssertionError(f"no matching message within {timeout} s "
                                         f"({len(self.messages) - after} others arrived)")
                self._condition.wait(remaining)

    def mark(self) -> int:
        with self._condition:
            return len(self.messages)


class Probe:
    """The test's own rclpy node, in its own context on the test's domain, spun in a thread."""

    def __init__(self, domain: int):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node("fibration_test_probe", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self.executor.spin, daemon=True)
        self._thread.start()


    def subscribe(self, msg_type, topic: str, qos=10) -> Inbox:
        inbox = Inbox()
        self.node.create_subscription(msg_type, topic, inbox, qos)
        return inbox

    def publisher(self, msg_type, topic: str, qos=10):
        publisher = self.node.create_publisher(msg_type, topic, qos)
        deadline = time.monotonic() + 10.0
        while publisher.get_subscription_count() == 0 and time.monotonic() < deadline:
            time.sleep(0.05)  # publishing before discovery completes would drop the message
        return publisher

    def call(self, srv_type, name: str, request=None, timeout: float = 60.0):
        client = self.node.create_client(srv_type, name)
        try:
            assert client.wait_for_service(timeout_sec=20.0), f"service {name} not available"
            done = threading.Event()
            future = client.call_async(request if request is not None else srv_type.Request())
            future.add_done_callback(lambda _: done.set())
            assert done.wait(timeout), f"service {name} did not answer within {timeout} s"
            return future.result()
        finally:
            self.node.destroy_client(client)

    def close(self) -> None:
        import rclpy

        self.executor.shutdown(timeout_sec=5.0)
        # the spin thread may be inside spin_once still: destroying the node under it raised
        # InvalidHandle from the thread at the end of a benchmark run
        self._thread.join(timeout=5.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@pytest.fixture(scope="module")
def probe(domain_id):
    probe = Probe(domain_id)
    yield probe
    probe.close()


class NodeProcess:
    """The installed fibration_node executable, run as `ros2 run` would run it."""

    def __init__(self, executable: Path, env: dict, domain: int, args: list[str], log: Path):
        self.log = log
        env = dict(env, ROS_DOMAIN_ID=str(domain))
        self._log_file = open(log, "w")
        self.process = subprocess.Popen([str(executable), "--ros-args", *args], env=env,
                                        stdout=self._log_file, stderr=subprocess.STDOUT)

    def output(self) -> str:
        self._log_file.flush()
        return self.log.read_text()

    def stop(self) -> int:
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self._log_file.close()
        return self.process.returncode


def node_executable(package: str = "fibration_ros", name: str = "fibration_node") -> Path:
    """Where `ros2 run fibration_ros fibration_node` looks: <prefix>/lib/<package>/<name>."""
    from ament_index_python.packages import get_package_prefix

    return Path(get_package_prefix(package)) / "lib" / package / name


def parameter_args(params: dict) -> list[str]:
    args = []
    for key, value in params.items():
        if isinstance(value, bool):
            value = str(value).lower()
        elif isinstance(value, (list, tuple)):
            value = "[" + ",".join(str(v) for v in value) + "]"
        args += ["-p", f"{key}:={value}"]
    return args


@pytest.fixture(scope="module")
def start_node(ros_install, domain_id, probe, tmp_path_factory):
    """start_node(params_file=..., **params) -> a running node whose ~/plan answers."""
    processes = []
    logs = tmp_path_factory.mktemp("node_logs")

    def start(params_file: str | None = None, node_name: str = "fibration_planner",
              extra_env: dict | None = None, **params) -> NodeProcess:
        args = (["--params-file", params_file] if params_file else []) + parameter_args(params)
        args += ["-r", f"__node:={node_name}"]
        node = NodeProcess(node_executable(), dict(ros_install.env, **(extra_env or {})),
                           domain_id, args, logs / f"node{len(processes)}.log")
        processes.append(node)
        from std_srvs.srv import Trigger

        client = probe.node.create_client(Trigger, f"/{node_name}/plan")
        try:
            # ~/plan is offered once the planning process has prepared its kernels: on an
            # empty cache they compile, several seconds on a loaded 2-core machine
            deadline = time.monotonic() + 180.0
            while not client.wait_for_service(timeout_sec=0.2):
                if node.process.poll() is not None or time.monotonic() > deadline:
                    raise AssertionError(f"node did not come up:\n{node.output()}")
        finally:
            probe.node.destroy_client(client)
        return node

    yield start
    for node in processes:
        node.stop()


def installed_config(ros_install: RosInstall, name: str) -> str:
    return str(ros_install.prefix / "share" / "fibration_ros" / "config" / name)


@pytest.fixture(scope="session")
def scenarios() -> Path:
    if not SCENARIOS.is_dir():
        pytest.fail(f"the shared scenarios are missing: {SCENARIOS}")
    return SCENARIOS


@pytest.fixture(scope="module")
def paper(scenarios):
    """The default scene of the node tests; a module needing another defines its own."""
    from fibration_ros.core.scenario_file import load_scenario

    return load_scenario(scenarios / "paper_3r.yaml")


@pytest.fixture(scope="module")
def paper5(scenarios):
    """The paper's 5R scene, for the modules whose node runs the default 5R config."""
    from fibration_ros.core.scenario_file import load_scenario

    return load_scenario(scenarios / "paper_5r.yaml")


@pytest.fixture(scope="module")
def io(start_node, ros_install, probe, paper):
    """A node on the paper's 3R config, fed the scenario's start as its joint state."""
    start_node(installed_config(ros_install, "paper_3r.yaml"))
    io = PlannerIO(probe, ["joint1", "joint2", "joint3"])
    io.set_start(paper.query.start)
    return io


# --------------------------------------------------------------------------- node I/O

def diagnostic_values(status) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


class PlannerIO:
    """Subscriptions and publishers for one node under test, with a joint state stream."""

    def __init__(self, probe: Probe, joint_names, node: str = "/fibration_planner",
                 markers: bool = True):
        """``markers``: subscribe to ~/markers (the node builds its pictures only for a
        subscriber)."""
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
        from geometry_msgs.msg import PointStamped, PolygonInstanceStamped
        from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile,
                               ReliabilityPolicy, qos_profile_sensor_data)
        from sensor_msgs.msg import JointState
        from trajectory_msgs.msg import JointTrajectory
        from visualization_msgs.msg import MarkerArray

        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.probe = probe
        self.node = node
        self.joint_names = list(joint_names)
        self.trajectories = probe.subscribe(JointTrajectory, node + "/trajectory")
        # the node keeps one status for late joiners (its depth 1); this reader keeps ten, so a
        # warning followed within milliseconds by the replan's OK is not overwritten in its queue
        # before the executor takes it (a fast repair made that happen in test_node_autoreplan)
        statuses = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.infeasibility = probe.subscribe(DiagnosticStatus, node + "/infeasibility", statuses)
        self.diagnostics = probe.subscribe(DiagnosticArray, "/diagnostics")
        self.markers = probe.subscribe(MarkerArray, node + "/markers", latched) if markers \
            else None
        self._goal = probe.publisher(PointStamped, node + "/goal")
        # as the node's subscription: every obstacle change arrives, a flood is slowed down
        self._obstacles = probe.publisher(PolygonInstanceStamped, node + "/obstacles",
                                          QoSProfile(history=HistoryPolicy.KEEP_ALL,
                                                     reliability=ReliabilityPolicy.RELIABLE))
        self._joint_states = probe.node.create_publisher(JointState, "joint_states",
                                                         qos_profile_sensor_data)
        self.start = None
        self.extra_joints = {}
        # like a robot driver: the joint state streams whether or not anyone listens
        probe.node.create_timer(0.05, self.publish_joint_state)

    def publish_joint_state(self) -> None:
        """One joint state now (the stream sends one every 50 ms)."""
        from sensor_msgs.msg import JointState

        if self.start is None:
            return
        names = list(self.extra_joints) + self.joint_names[::-1]
        positions = list(self.extra_joints.values()) + list(self.start)[::-1]
        self._joint_states.publish(JointState(name=names, position=positions))

    def inputs(self, predicate, timeout: float = 10.0) -> dict[str, str]:
        """Wait until the node's /diagnostics 'inputs' entry satisfies predicate(values)."""
        name = self.node.rsplit("/", 1)[-1] + ": inputs"  # /diagnostics is shared

        def matches(array):
            return any(s.name == name and predicate(diagnostic_values(s)) for s in array.status)
        array = self.diagnostics.wait_for(matches, timeout, after=self.diagnostics.mark())
        return next(diagnostic_values(s) for s in array.status if s.name == name)

    def set_start(self, start) -> None:
        self.start = [float(v) for v in start]
        expected = str(self.start)
        self.inputs(lambda v: v["start"] == expected)

    def set_goal(self, x: float, y: float, frame: str = "base_link") -> None:
        from geometry_msgs.msg import PointStamped

        msg = PointStamped()
        msg.header.frame_id = frame
        msg.point.x, msg.point.y = float(x), float(y)
        self._goal.publish(msg)

    def obstacle(self, obstacle_id: int, points, frame: str = "base_link",
                 stamp_sec: int = 0) -> None:
        from geometry_msgs.msg import Point32, PolygonInstanceStamped

        msg = PolygonInstanceStamped()
        msg.header.frame_id = frame
        msg.header.stamp.sec = stamp_sec
        msg.polygon.id = obstacle_id
        msg.polygon.polygon.points = [Point32(x=float(x), y=float(y)) for x, y in points]
        self._obstacles.publish(msg)

    def name(self, relative: str) -> str:
        return f"{self.node}/{relative}"

    def plan(self):
        from std_srvs.srv import Trigger

        return self.probe.call(Trigger, self.name("plan"))

    def plan_async(self):
        """Send ~/plan and return its future at once (the client lives as long as the io)."""
        from std_srvs.srv import Trigger

        if not hasattr(self, "_plan_client"):
            self._plan_client = self.probe.node.create_client(Trigger, self.name("plan"))
            assert self._plan_client.wait_for_service(timeout_sec=20.0)
        return self._plan_client.call_async(Trigger.Request())


def fresh_call(probe: "Probe", index: int, timeout: float = 60.0, prefix: str = "client",
               node: str = "/fibration_planner"):
    """One ~/plan call from a client node of its own, spun by an executor of its own (a node
    destroyed while a shared executor spins it can kill that executor's thread): (response or
    None, seconds)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from std_srvs.srv import Trigger

    client_node = rclpy.create_node(f"{prefix}_{index}", context=probe.context)
    executor = SingleThreadedExecutor(context=probe.context)
    executor.add_node(client_node)
    client = client_node.create_client(Trigger, f"{node}/plan")
    try:
        if not client.wait_for_service(timeout_sec=60.0):
            return None, float("nan")
        began = time.monotonic()
        future = client.call_async(Trigger.Request())
        executor.spin_until_future_complete(future, timeout_sec=timeout)
        if not future.done():
            return None, time.monotonic() - began
        return future.result(), time.monotonic() - began
    finally:
        executor.shutdown()
        client_node.destroy_client(client)
        client_node.destroy_node()


def square(cx: float, cy: float, half: float):
    return [(cx - half, cy - half), (cx + half, cy - half), (cx + half, cy + half),
            (cx - half, cy + half)]


def trajectory_positions(msg):
    import numpy as np

    return np.array([list(p.positions) for p in msg.points])


def dynamic_rings(markers_msg) -> list:
    """The dynamic obstacle outlines a MarkerArray shows, as lists of (x, y)."""
    return [[(p.x, p.y) for p in m.points] for m in markers_msg.markers
            if m.ns == "obstacles_dynamic"]


def wait_dynamic(io: PlannerIO, predicate, timeout: float = 10.0):
    """Wait until the node's markers show dynamic obstacles satisfying predicate(rings)."""
    return io.markers.wait_for(lambda m: predicate(dynamic_rings(m)), timeout)


# --------------------------------------------------------------------------- processes

def rss_kib(pid: int) -> int:
    """Resident memory of one process (VmRSS, KiB)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise AssertionError(f"no VmRSS for process {pid}")


def child_pids(pid: int) -> list[int]:
    """Direct children of a process (the node's planning process)."""
    children = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue  # ended while we looked
        if int(fields[1]) == pid:
            children.append(int(stat.parent.name))
    return children


def planning_process_pid(node_pid: int) -> int:
    """The node's planning process (multiprocessing's resource tracker is a child too)."""
    found = [pid for pid in child_pids(node_pid)
             if b"spawn_main" in Path(f"/proc/{pid}/cmdline").read_bytes()]
    assert len(found) == 1, f"expected one planning process, found {found}"
    return found[0]


def repeat_while(probe: Probe, publisher, msg, period: float = 0.1):
    """Publish msg every period until the returned timer is cancelled: one best-effort sample
    may be lost, a stream of them is not."""
    publisher.publish(msg)
    return probe.node.create_timer(period, lambda: publisher.publish(msg))
