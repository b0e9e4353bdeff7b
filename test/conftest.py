"""Fixtures for every test: one colcon build per session, DDS isolated per node process, the
shared scenarios.

Every node process and its test-side probe share a ROS domain id that domain_coordinator
reserves for them alone, and discovery stays on this machine, so tests neither see each other
nor anything else on the network. The helpers the fixtures hand out live in ros_harness/;
every helper imports from test/ as its root (setup.cfg: pytest's pythonpath).
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from repo_paths import REPO, SCENARIOS
from ros_harness.dds import Probe
from ros_harness.node_process import NodeProcess, RosInstall, installed_config, node_executable, \
    parameter_args
from ros_harness.planner_io import PlannerIO

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_STATIC_PEERS", None)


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


@pytest.fixture(scope="module")
def probe(domain_id):
    probe = Probe(domain_id)
    yield probe
    probe.close()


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

