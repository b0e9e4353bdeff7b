"""The package as colcon installs it and the node process as `ros2 run` starts it, with the
process facts the load tests read (/proc)."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

JOINTS_5R = ["joint1", "joint2", "joint3", "joint4", "joint5"]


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


def installed_config(ros_install: RosInstall, name: str) -> str:
    return str(ros_install.prefix / "share" / "fibration_ros" / "config" / name)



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


