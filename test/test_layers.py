"""The package's layers, read from its folders: a module imports only its own layer and the
layers below it (tools -> ros -> planner -> search -> stages -> core); nothing below the ROS
layer imports rclpy or a message package, and the node's own process does not load numba (the
search's compiled kernels load in the planning child only)."""
from __future__ import annotations

import ast
import subprocess
import sys

from repo_paths import REPO

PACKAGE = REPO / "fibration_ros"
LAYERS = ("core", "stages", "search", "planner", "ros", "tools")
ROS_MODULES = ("rclpy", "rcl_interfaces", "ament_index_python", "builtin_interfaces")
ROS_SUFFIXES = ("_msgs", "_srvs", "_interfaces")


def _modules():
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(REPO).with_suffix("").parts
        yield path, parts if parts[-1] != "__init__" else parts[:-1]


def _imports(path, name):
    """Every module the file imports (relative imports resolved), at any depth of the file."""
    package = name if path.name == "__init__.py" else name[:-1]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = package[:len(package) - node.level + 1] if node.level else ()
            module = ".".join(base + tuple(filter(None, [node.module])))
            yield module
            # `from fibration_ros.stages import certificates` imports a module of that layer
            yield from (f"{module}.{a.name}" for a in node.names)


def _layer(dotted: str) -> int | None:
    parts = dotted.split(".")
    if parts[0] != "fibration_ros" or len(parts) < 2 or parts[1] not in LAYERS:
        return None
    return LAYERS.index(parts[1])


def test_every_module_lives_in_a_layer():
    loose = [str(p.relative_to(REPO)) for p, name in _modules()
             if len(name) > 1 and name[1] not in LAYERS]
    assert not loose, f"modules outside the layers' folders: {loose}"


def test_imports_run_down_the_layers_only():
    wrong = []
    for path, name in _modules():
        own = _layer(".".join(name)) if len(name) > 1 else 0   # the package's __init__: the core
        for imported in _imports(path, name):
            layer = _layer(imported)
            if layer is not None and layer > own:
                wrong.append(f"{path.relative_to(REPO)} imports {imported}")
    assert not wrong, "imports up the layers:\n" + "\n".join(sorted(set(wrong)))


def test_nothing_below_the_ros_layer_imports_ros():
    ros_layer = LAYERS.index("ros")
    wrong = []
    for path, name in _modules():
        if len(name) > 1 and _layer(".".join(name)) >= ros_layer:
            continue
        for imported in _imports(path, name):
            top = imported.split(".")[0]
            if top in ROS_MODULES or top.endswith(ROS_SUFFIXES):
                wrong.append(f"{path.relative_to(REPO)} imports {imported}")
    assert not wrong, "\n".join(sorted(set(wrong)))


def _loaded_after(code: str) -> set[str]:
    done = subprocess.run([sys.executable, "-c", code + "\nimport sys; print(' '.join(sys.modules))"],
                          capture_output=True, text=True, timeout=120, cwd=REPO)
    assert done.returncode == 0, done.stderr
    return set(done.stdout.split())


def test_importing_every_module_below_ros_loads_no_rclpy():
    below = [".".join(name) for _, name in _modules()
             if len(name) > 1 and _layer(".".join(name)) < LAYERS.index("ros")]
    loaded = _loaded_after("\n".join(f"import {m}" for m in below))
    assert not {m for m in loaded if m.split(".")[0] == "rclpy"}


def test_the_node_process_does_not_load_numba():
    # what `ros2 run fibration_ros fibration_node` imports before it spins
    loaded = _loaded_after("import fibration_ros.ros.main")
    assert "fibration_ros.ros.node" in loaded and "fibration_ros.ros.main" in loaded
    assert not {m for m in loaded if m.split(".")[0] == "numba"}


def test_the_public_import_paths_stay():
    from fibration_ros.core import scenario_file, scene
    from fibration_ros.core.resolution import Resolution as CoreResolution
    from fibration_ros.planner import FibrationPlanner, Resolution, forget_shared_caches
    from fibration_ros.scene import Query, load_scenario

    assert load_scenario is scenario_file.load_scenario and Query is scene.Query
    assert Resolution is CoreResolution
    assert callable(forget_shared_caches) and FibrationPlanner.__module__.startswith("fibration_ros.planner")
