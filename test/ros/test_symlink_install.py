"""The package as ``colcon build --symlink-install`` installs it, the habit of most ROS
developers: its share folder links into the source tree, and the shipped configs run (their
``package://`` obstacles file resolves into the package's source); a link that leads anywhere
else is still refused, with the reason a plain install gives."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from ros_harness.node_process import JOINTS_5R, NodeProcess, RosInstall
from ros_harness.planner_io import PlannerIO

from fibration_ros.core.scenario_file import load_scenario
from repo_paths import REPO, SCENARIOS


@pytest.fixture(scope="module")
def symlink_install(tmp_path_factory) -> RosInstall:
    """A --symlink-install workspace of a copy of the package (its links then point into the
    copy, never into the repository's own tree)."""
    colcon = shutil.which("colcon", path=os.pathsep.join([str(Path(sys.executable).parent),
                                                          os.environ.get("PATH", "")]))
    workspace = tmp_path_factory.mktemp("symlink_ws")
    source = workspace / "src" / "fibration_ros"
    shutil.copytree(REPO, source, ignore=shutil.ignore_patterns(".git", ".venv", "test", "__pycache__", "*.egg-info",
                                                                "build", "install", "log"))
    build = subprocess.run(
        [colcon, "--log-base", str(workspace / "log"), "build", "--symlink-install", "--base-paths",
         str(workspace / "src"), "--build-base", str(workspace / "build"), "--install-base",
         str(workspace / "install"), "--event-handlers", "console_direct-"],
        cwd=workspace, capture_output=True, text=True, timeout=300)
    assert build.returncode == 0, f"{build.stdout[-3000:]}\n{build.stderr[-3000:]}"
    install = RosInstall(workspace)
    assert (install.prefix / "share" / "fibration_ros" / "package.xml").is_symlink()
    return install


def node(install: RosInstall, domain: int, log: Path, *args: str) -> NodeProcess:
    return NodeProcess(install.prefix / "lib" / "fibration_ros" / "fibration_node", install.env, domain,
                       list(args), log)


def test_the_shipped_config_runs_and_plans_from_a_symlink_install(symlink_install, domain_id, probe, tmp_path):
    config = symlink_install.prefix / "share" / "fibration_ros" / "config" / "paper_5r.yaml"
    assert config.is_symlink()
    started = node(symlink_install, domain_id, tmp_path / "node.log", "--ros-args", "--params-file", str(config))
    try:
        io = PlannerIO(probe, JOINTS_5R)
        io.set_start(load_scenario(SCENARIOS / "paper_5r.yaml").query.start)
        response = io.plan()
        assert response.message.startswith("feasible"), (response.message, started.output())
    finally:
        assert started.stop() == 0, started.output()


def test_a_link_out_of_the_package_is_refused_as_in_a_plain_install(symlink_install, domain_id, tmp_path):
    outside = tmp_path / "elsewhere.yaml"
    outside.write_text("obstacles: []\n")
    link = symlink_install.prefix / "share" / "fibration_ros" / "config" / "elsewhere.yaml"
    link.symlink_to(outside)
    env = dict(symlink_install.env, ROS_DOMAIN_ID=str(domain_id))
    refused = subprocess.run(
        [str(symlink_install.prefix / "lib" / "fibration_ros" / "fibration_node"), "--ros-args", "-p",
         "obstacles_file:=package://fibration_ros/config/elsewhere.yaml"],
        env=env, capture_output=True, text=True, timeout=60)
    assert refused.returncode == 2, refused.stderr
    assert "leads out of" in refused.stderr and "(a symbolic link)" in refused.stderr, refused.stderr
