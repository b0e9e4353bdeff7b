"""``fibration_node`` (``ros2 run fibration_ros fibration_node``): start the node, spin it, end
the process. Exits 2 with one line on stderr for arguments or parameters that cannot work."""
from __future__ import annotations

import contextlib
import gc
import os
import sys
import threading

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor

from fibration_ros.ros.node import MAX_CONCURRENT_CALLS, NODE_NAME, FibrationPlannerNode
from fibration_ros.ros.parameters import StartupError

# The executor's threads: one per waiting caller, and these for inputs, timers, parameters.
INPUT_THREADS = 5
# After SIGINT the node is gone within this, even if a callback is stuck in C code.
EXIT_WATCHDOG_S = 1.0


def main(args=None) -> int:
    try:
        rclpy.init(args=args)
    except Exception as error:  # noqa: BLE001 - e.g. malformed --ros-args: one line, exit 2
        return _refuse(f"{_requested_name(args)}: invalid arguments", error)
    try:
        node = FibrationPlannerNode()
    except (StartupError, ParameterException) as error:
        # bad start-up parameters: one line, no traceback, non-zero exit
        name = getattr(error, "node_name", None) or _requested_name(args)
        return _refuse(f"{name}: invalid parameters", error, rclpy.try_shutdown)
    _spin(node)
    return 0


def _refuse(what: str, error: Exception, then=lambda: None) -> int:
    print(f"{what}: {' '.join(str(error).split())}", file=sys.stderr)
    then()
    return 2


def _spin(node: FibrationPlannerNode) -> None:
    """Spin until SIGINT or an external shutdown, then leave within EXIT_WATCHDOG_S."""
    executor = MultiThreadedExecutor(num_threads=MAX_CONCURRENT_CALLS + INPUT_THREADS)
    executor.add_node(node)
    # what start-up made (the modules of rclpy, numpy, shapely and the core) stays out of the
    # collector's full scans, which hold the GIL while a message or an answer waits; its
    # garbage is collected first, once
    gc.collect()
    gc.freeze()
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        _exit_soon(0)
        # One SIGINT both shuts the context down (ExternalShutdownException) and raises
        # KeyboardInterrupt a moment later, which may land here.
        with contextlib.suppress(KeyboardInterrupt):
            executor.shutdown(timeout_sec=EXIT_WATCHDOG_S / 2)
            node.destroy_node()
        rclpy.try_shutdown()


def _requested_name(args) -> str:
    """The node's name as ``-r __node:=...`` sets it, for lines printed before the node exists."""
    name = NODE_NAME
    for token in (sys.argv if args is None else args):
        for rule in ("__node:=", "__name:="):  # also as <node>:__node:=<name>
            if token.startswith(rule) or f":{rule}" in token:
                name = token.split(rule, 1)[1] or name
    return name


def _exit_soon(code: int) -> None:
    """End the process after EXIT_WATCHDOG_S even if a thread is stuck (say, a callback in C
    deserializing a huge message): interpreter exit would otherwise wait for it."""
    def leave() -> None:
        with contextlib.suppress(Exception):
            sys.stdout.flush()
            sys.stderr.flush()
        os._exit(code)
    watchdog = threading.Timer(EXIT_WATCHDOG_S, leave)
    watchdog.daemon = True
    watchdog.start()


if __name__ == "__main__":
    sys.exit(main())
