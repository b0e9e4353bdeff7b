"""The package as colcon installs it: what `ros2 run fibration_ros fibration_node` executes,
its manifest, its installed files, and start-up with parameters that cannot work."""
from __future__ import annotations

import ast
import os
import subprocess
from pathlib import Path

import pytest
from catkin_pkg.package import parse_package
from conftest import REPO, node_executable

MESSAGE_SUFFIXES = ("_msgs", "_srvs", "_interfaces")


def test_the_executable_is_where_ros2_run_looks(ros_install):
    from ament_index_python.packages import get_package_prefix, get_package_share_directory

    assert Path(get_package_prefix("fibration_ros")) == ros_install.prefix
    for name in ("fibration_node", "fibration-plan", "fibration-demo"):
        path = node_executable(name=name)
        assert path.is_file() and os.access(path, os.X_OK), path
    config = Path(get_package_share_directory("fibration_ros")) / "config"
    assert {p.name for p in config.glob("*.yaml")} >= {
        "paper_3r.yaml", "paper_5r.yaml", "paper_3r_scenario.yaml", "paper_5r_scenario.yaml"}


def test_the_manifest_declares_every_ros_package_the_code_imports():
    package = parse_package(REPO / "package.xml")
    assert package.package_format == 3
    assert [e.content for e in package.exports if e.tagname == "build_type"] == ["ament_python"]
    depends = {d.name for d in package.exec_depends}
    imported = set()
    for source in (REPO / "fibration_ros").glob("*.py"):
        for node in ast.walk(ast.parse(source.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module:
                imported.add(node.module.split(".")[0])
            elif isinstance(node, ast.Import):
                imported.update(a.name.split(".")[0] for a in node.names)
    ros = {m for m in imported if m.endswith(MESSAGE_SUFFIXES) or m in ("rclpy",
                                                                         "ament_index_python")}
    assert ros <= depends, f"missing exec_depend: {sorted(ros - depends)}"
    assert {"python3-numpy", "python3-shapely"} <= depends


@pytest.mark.parametrize("args, complaint", [
    (["-p", "link_lengths:=[1.0,-0.5,0.6]", "-p", "joint_names:=[a,b,c]"],
     "link_lengths[1] must be positive"),
    (["-p", "link_lengths:=[1.0]"], "at least 2 links"),
    (["-p", "obstacles_file:=/nonexistent/scene.yaml"], "cannot read"),
    (["-p", "base_grid:=4"], "out of range"),
])
def test_unusable_startup_parameters_exit_with_one_line(ros_install, domain_id, args,
                                                        complaint):
    run = subprocess.run([str(node_executable()), "--ros-args", *args], capture_output=True,
                         text=True, timeout=60,
                         env=dict(ros_install.env, ROS_DOMAIN_ID=str(domain_id)))
    assert run.returncode != 0
    lines = [line for line in run.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and complaint in lines[0], run.stderr
    assert "Traceback" not in run.stdout + run.stderr
