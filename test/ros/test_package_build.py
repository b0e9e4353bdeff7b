"""The package as colcon installs it: what `ros2 run fibration_ros fibration_node` executes,
its manifest, its installed files, and start-up with parameters that cannot work."""
from __future__ import annotations

import ast
import os
from pathlib import Path

from catkin_pkg.package import parse_package
from repo_paths import REPO
from ros_harness.node_process import node_executable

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
    for source in (REPO / "fibration_ros").rglob("*.py"):
        for node in ast.walk(ast.parse(source.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module:
                imported.add(node.module.split(".")[0])
            elif isinstance(node, ast.Import):
                imported.update(a.name.split(".")[0] for a in node.names)
    ros = {m for m in imported if m.endswith(MESSAGE_SUFFIXES) or m in ("rclpy",
                                                                         "ament_index_python")}
    assert ros <= depends, f"missing exec_depend: {sorted(ros - depends)}"
    assert {"python3-numpy", "python3-shapely"} <= depends
