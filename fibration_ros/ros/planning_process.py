"""The planning core in a child process that the node can stop.

The core honours its time budget in the search, but not while it builds stage workspaces: with
fine resolutions or thousands of obstacles that alone can take minutes, and a Python thread
cannot be interrupted. So every core call of the node runs here, in one long-lived child that
keeps its planner (and so the stage workspaces) between jobs; a job that overruns its deadline
gets the child killed and replaced, and the node answers ``unknown`` with what the child had
reached. The child imports only the core (no rclpy), and computing there also leaves the node
process's GIL to its executor, which keeps the topics responsive while a plan runs.
"""
from __future__ import annotations

import contextlib
import multiprocessing
import signal
import threading
import time
from dataclasses import dataclass

# Started with 'spawn': forking the node would copy its DDS threads' locks in whatever state
# they are in.
_CONTEXT = multiprocessing.get_context("spawn")
# How long a fresh child may take to import numpy, shapely, scipy and the core.
START_TIMEOUT_S = 60.0


class PlanningTimeout(Exception):
    """A job overran its deadline; ``reached`` says how far the child had got."""

    def __init__(self, seconds: float, reached: str):
        super().__init__(f"no answer within {seconds:.3g} s ({reached})")
        self.seconds, self.reached = seconds, reached


class PlanningFailure(Exception):
    """The core raised in the child; the text is the child's repr of the exception."""


@dataclass(frozen=True)
class PlanJob:
    """A plan (or, with ``previous_positions``, a replan) for the planning process."""

    scene: object
    resolution: object
    query: object
    time_budget: float
    max_joint_velocity: object      # rad/s, a number or one per joint
    max_joint_acceleration: object = None  # rad/s^2, likewise; None: the timing's default
    # the path the arm is on (from the query's start to its goal), planned among
    # previous_obstacles: the planner first repairs it (FibrationPlanner.replan)
    previous_positions: object = None
    previous_obstacles: object = None


@dataclass(frozen=True)
class WorkspacesJob:
    """The stage workspaces R_1R..R_nR of the start's base component, for the markers."""

    scene: object
    resolution: object
    start: tuple


@dataclass(frozen=True)
class VerifyJob:
    """A re-verification of positions among the scene's obstacles."""

    scene: object
    positions: object


class Preempted(PlanningTimeout):
    """The job was stopped early by its ``stop`` time (for a request that could not wait)."""


# How often a running job looks at its stop time.
_POLL_S = 0.02


class PlanningProcess:
    """One child at a time. ``run`` and ``discard`` belong to one thread (the node's worker);
    ``close`` may come from any thread, and ends a job in progress at once."""

    def __init__(self):
        self._lock = threading.Lock()
        self._closed = False
        self._process = None
        self._conn = None
        self._ready = False
        self._started_at = 0.0
        self.reached = "idle"  # how far the latest job has got (read from other threads)

    @property
    def pid(self) -> int | None:
        process = self._process
        return process.pid if process is not None else None

    def _spawn(self) -> None:
        """Start a child without waiting for it: it imports while the node does other work."""
        parent, child = _CONTEXT.Pipe()
        with self._lock:
            if self._closed:
                raise PlanningFailure("the node is shutting down")
            process = _CONTEXT.Process(target=_serve, args=(child,), name="fibration_planning",
                                       daemon=True)
            process.start()
            self._process, self._conn, self._ready = process, parent, False
            self._started_at = time.monotonic()
        child.close()

    def _ensure_started(self, deadline: float) -> None:
        if self._process is None or not self._process.is_alive():
            self.discard()
            self._spawn()
        if self._ready:
            return
        # the start counts against the job's deadline: a request is never held up longer
        give_up = min(deadline, self._started_at + START_TIMEOUT_S)
        while not self._conn.poll(max(0.0, min(_POLL_S, give_up - time.monotonic()))):
            if time.monotonic() >= give_up:
                if give_up < self._started_at + START_TIMEOUT_S:
                    raise PlanningTimeout(deadline - self._started_at,
                                          "the planning process was still starting")
                self.discard()
                raise PlanningFailure(f"the planning process did not start within "
                                      f"{START_TIMEOUT_S:g} s")
        if self._conn.recv() != ("ready",):
            self.discard()
            raise PlanningFailure("the planning process did not start")
        self._ready = True

    def run(self, job, timeout: float, stop=None):
        """The job's answer, or PlanningTimeout after ``timeout`` s (Preempted once the time
        ``stop()`` returns, a time.monotonic() value read as the job runs, has come)."""
        began = time.monotonic()
        deadline = began + timeout
        reached = self.reached = "the job had not started"
        try:
            self._ensure_started(deadline if stop is None else min(deadline, stop()))
            self._conn.send(job)
            while True:
                stop_at = deadline if stop is None else min(deadline, stop())
                now = time.monotonic()
                if now >= stop_at:
                    self.discard(respawn=True)  # the only way to interrupt the core
                    if stop_at < deadline:
                        raise Preempted(now - began, reached)
                    raise PlanningTimeout(timeout, reached)
                if not self._conn.poll(min(_POLL_S, stop_at - now)):
                    continue
                kind, value = self._conn.recv()
                if kind == "progress":
                    reached = self.reached = value
                elif kind == "error":
                    raise PlanningFailure(value)
                else:
                    return value
        except (EOFError, OSError):
            self.discard()
            raise PlanningFailure(f"the planning process ended ({reached})") from None

    def close(self) -> None:
        """No more jobs; a running one fails now (its child is killed)."""
        with self._lock:
            self._closed = True
            if self._process is not None:
                self._process.kill()

    def discard(self, respawn: bool = False) -> None:
        """Kill and reap the child, if any; ``respawn``: start the next one now, so that it is
        ready sooner for the next job."""
        with self._lock:
            process, conn, self._process, self._conn = self._process, self._conn, None, None
            self._ready = False
        if process is not None:
            process.kill()
            process.join()
            conn.close()
        if respawn:
            with contextlib.suppress(PlanningFailure):
                self._spawn()


def _serve(conn) -> None:
    """The child's loop: one job at a time, the planner kept while scene and resolution hold."""
    # Ctrl-C in a terminal signals the whole process group; the node decides when this ends.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    from fibration_ros.planner import FibrationPlanner
    from fibration_ros.core.verify import verify_trajectory

    planner, key = None, None

    def planner_for(scene, resolution, timings=None, defer_stages=False):
        nonlocal planner, key
        if key == (scene, resolution):
            return planner
        began = time.perf_counter()
        if planner is not None and key[0].arm == scene.arm and key[1] == resolution:
            # only the obstacles changed: the core recomputes what the change reaches, not
            # every stage (a SceneError leaves the planner on its old set, and the key with it)
            planner.update_obstacles(scene.obstacles, defer_stages=defer_stages)
            if timings is not None:
                timings["update_obstacles"] = time.perf_counter() - began
        else:
            planner = FibrationPlanner(scene, resolution)
        key = (scene, resolution)
        return planner

    def workspaces(scene, resolution, start):
        conn.send(("progress", "building the stage workspaces R_1R..R_nR"))
        built = planner_for(scene, resolution).stage_workspaces(start)
        cells = ", ".join(str(w.cell_count) for w in built) or "none: the start cell is blocked"
        conn.send(("progress", f"stage workspaces built (lattice cells per stage: {cells})"))
        return built

    conn.send(("ready",))
    # the search's compiled kernels load while the node waits for its inputs (about 0.4 s
    # with numba's cache, a few seconds on the first run of an install)
    from fibration_ros.search import clearance_kernel
    clearance_kernel.warm_up()
    while True:
        try:
            job = conn.recv()
        except (EOFError, OSError):
            return  # the node is gone
        try:
            if isinstance(job, PlanJob):
                # the plan first: it builds only the stages it needs (an easy detour needs
                # few), and the stage workspaces for the markers come in a job of their own
                # once the answer is out
                timings = {}
                # a repair needs no stage: they catch up if the plan falls back to them, or
                # when the markers' job asks for them after the answer is out
                planner = planner_for(job.scene, job.resolution, timings,
                                      defer_stages=job.previous_positions is not None)
                conn.send(("progress", "building the stage workspaces the search needs, "
                           "and searching"))
                limits = dict(max_joint_velocity=job.max_joint_velocity,
                              max_joint_acceleration=job.max_joint_acceleration)
                if job.previous_positions is None:
                    result = planner.plan(job.query, time_budget=job.time_budget, **limits)
                else:
                    result = planner.replan(job.query, job.previous_positions, job.time_budget,
                                            previous_obstacles=job.previous_obstacles, **limits)
                verdict = None
                if result.trajectory is not None:
                    conn.send(("progress", "verifying the trajectory"))
                    began = time.perf_counter()
                    verdict = verify_trajectory(job.scene, result.trajectory.positions)
                    timings["node_verify"] = time.perf_counter() - began
                result.stats.setdefault("time_s", {}).update(timings)
                answer = (result, verdict)
            elif isinstance(job, WorkspacesJob):
                answer = workspaces(job.scene, job.resolution, job.start)
            else:
                answer = verify_trajectory(job.scene, job.positions)
        except Exception as error:  # noqa: BLE001 - reported to the node, which answers unknown
            conn.send(("error", repr(error)))
            continue
        conn.send(("done", answer))
