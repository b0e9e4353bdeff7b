"""The planning core in a child process that the node can stop.

The core honours its time budget in the search, but not while it builds stage workspaces: with
fine resolutions or thousands of obstacles that alone can take minutes, and a Python thread
cannot be interrupted. So every core call of the node runs here, in one long-lived child that
keeps its planner (and so the stage workspaces) between jobs; a job that overruns its deadline
gets the child killed and replaced, and the node answers ``unknown`` with what the child had
reached. The child imports only the core (no rclpy), and computing there also leaves the node
process's GIL to its executor, which keeps the topics responsive while a plan runs.

A child is ready once it has imported the core and prepared the search's compiled kernels
(``search_checker.prepare``: loaded from numba's cache, or compiled, seconds on the first run of
an install). That preparation is never charged to a job: a job's clock starts when the child is
ready, and a job never kills a child that is still preparing, so a compilation is never thrown
away half done. ``preparation_clock`` lets callers take the preparing time off their own clocks.
"""
from __future__ import annotations

import contextlib
import gc
import multiprocessing
import signal
import threading
import time
from dataclasses import dataclass

import numpy as np

# Started with 'spawn': forking the node would copy its DDS threads' locks in whatever state
# they are in.
_CONTEXT = multiprocessing.get_context("spawn")
# How long a fresh child may take to import numpy, shapely, scipy and the core and to prepare
# the kernels (compiling them takes seconds; a loaded 2-core machine may take several times that).
START_TIMEOUT_S = 300.0
# The child's own check of a planned trajectory stops this long after the job's budget, short
# of the node's grace (answers.KILL_GRACE_S), past which the node stops the child itself.
RECHECK_GRACE_S = 0.8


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
    seed: int = 0   # the search's random draws (FibrationPlanner.plan)
    # the budget the run is scheduled for (planning_timeout) when ``time_budget`` is less (what
    # is left after waiting): the same inputs keep the same answer (FibrationPlanner.plan)
    scheduled_budget: float | None = None


@dataclass(frozen=True)
class PrepareJob:
    """The planner for a scene built before its first plan (its checkers and the base stage's
    occupancy, which no start changes), so that the first plan costs what later ones do."""

    scene: object
    resolution: object


@dataclass(frozen=True)
class WorkspacesJob:
    """The stage workspaces R_1R..R_nR of the start's base component, for the markers
    (answered as StageCells)."""

    scene: object
    resolution: object
    start: tuple
    # build only R_1R..R_uptoR and answer how many were built (None: all, and answer them):
    # the markers build them stage by stage, so a request waits at most one lift
    upto: int | None = None


@dataclass(frozen=True)
class StageCells:
    """A stage workspace as the markers draw it: its lattice cells merged into rectangles, per
    det J branch. The planning process sends this instead of the workspace, whose fiber
    component and representatives make megabytes, and the rectangles cover exactly its cells
    with about 1/15 of the points (paper_5r: 70,704 cells, 746 rectangles)."""

    stage: int
    cell_count: int
    # branch (+1 elbow-up only, -1 elbow-down only, 0 both) -> (k, 4) rows x0, x1, y0, y1 (m)
    rectangles: dict


def stage_cells(workspace) -> StageCells:
    """The StageCells of a StageWorkspace."""
    up, down = workspace.elbow_up, workspace.elbow_down
    lattice = workspace.lattice
    rectangles = {}
    for branch, mask in ((0, up & down), (1, up & ~down), (-1, down & ~up)):
        # lattice rows are x and columns y (Lattice.centers)
        cells = merged_rectangles(mask) * lattice.cell - lattice.half_extent
        if len(cells):
            rectangles[branch] = cells
    return StageCells(workspace.stage, workspace.cell_count, rectangles)


def merged_rectangles(mask: np.ndarray) -> np.ndarray:
    """(k, 4) row_begin, row_end, col_begin, col_end (ends exclusive) of disjoint rectangles
    whose union is ``mask``'s True cells: each row's runs, a run continued downwards while the
    next row has a run of the same columns."""
    padded = np.zeros((mask.shape[0], mask.shape[1] + 2), dtype=np.int8)
    padded[:, 1:-1] = mask
    steps = np.diff(padded, axis=1)
    rows, begins = np.nonzero(steps == 1)
    _, ends = np.nonzero(steps == -1)   # row-major, so each run's end pairs with its begin
    if not len(rows):
        return np.zeros((0, 4), dtype=np.int64)
    order = np.lexsort((rows, ends, begins))
    rows, begins, ends = rows[order], begins[order], ends[order]
    first = np.ones(len(rows), dtype=bool)
    first[1:] = ~((begins[1:] == begins[:-1]) & (ends[1:] == ends[:-1])
                  & (rows[1:] == rows[:-1] + 1))
    heads = np.nonzero(first)[0]
    tails = np.append(heads[1:] - 1, len(rows) - 1)
    return np.stack([rows[heads], rows[tails] + 1, begins[heads], ends[heads]], axis=1)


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
        self._ready = threading.Event()   # the current child has prepared (or failed to start)
        self._start_error: str | None = None
        self._started_at = 0.0
        self._prepared_s = 0.0      # preparing time of the children that became ready
        self.preparation = ""       # the latest child's account of its preparation
        self.prepare_seconds = 0.0  # and how long it took, from its spawn
        self.reached = "idle"  # how far the latest job has got (read from other threads)

    @property
    def pid(self) -> int | None:
        process = self._process
        return process.pid if process is not None else None

    @property
    def preparing(self) -> bool:
        """A child is starting and preparing its kernels now."""
        return self._process is not None and not self._ready.is_set()

    def preparation_clock(self) -> float:
        """Seconds spent preparing children so far, the current preparation included: a caller's
        clock minus the change of this over its wait is the time it waited for work."""
        with self._lock:
            ongoing = time.monotonic() - self._started_at if self.preparing else 0.0
            return self._prepared_s + ongoing

    def start(self) -> None:
        """Start preparing a child now (idempotent), so that it is ready when work comes."""
        if self._process is None or not self._process.is_alive():
            self.discard()
            self._spawn()

    def _spawn(self) -> None:
        """Start a child without waiting for it: it prepares while the node does other work."""
        parent, child = _CONTEXT.Pipe()
        with self._lock:
            if self._closed:
                raise PlanningFailure("the node is shutting down")
            process = _CONTEXT.Process(target=_serve, args=(child,), name="fibration_planning",
                                       daemon=True)
            process.start()
            ready = threading.Event()
            self._process, self._conn, self._ready = process, parent, ready
            self._start_error = None
            self._started_at = time.monotonic()
        child.close()
        # this thread alone reads the pipe until the child is ready; the job thread after that
        threading.Thread(target=self._await_ready, args=(process, parent, ready),
                         name="fibration_prepare", daemon=True).start()

    def _await_ready(self, process, conn, ready: threading.Event) -> None:
        error = None
        try:
            if not conn.poll(START_TIMEOUT_S):
                error = f"the planning process did not start within {START_TIMEOUT_S:g} s"
            else:
                message = conn.recv()
                if message[0] != "ready":
                    error = f"the planning process did not start ({message!r})"
        except (EOFError, OSError):
            error = "the planning process ended while it was starting"
        with self._lock:
            if self._process is process:
                # the time went to preparing whether or not it ended ready: a caller's clock
                # stopped for it, and must not jump back when a child dies while preparing
                elapsed = time.monotonic() - self._started_at
                self._prepared_s += elapsed
                if error is None:
                    self.preparation, self.prepare_seconds = message[1], elapsed
                else:
                    self._start_error = error
            # set under the lock: preparation_clock() never sees the elapsed time both added
            # and still ongoing (the clock would run 'elapsed' ahead, then jump back)
            ready.set()

    def wait_ready(self) -> None:
        """Start a child if there is none and wait until it is ready (PlanningFailure if it
        cannot start). Not charged to any job, and never interrupted by one."""
        self.start()
        with self._lock:
            ready, process = self._ready, self._process
        ready.wait()
        with self._lock:
            error = (self._start_error if self._process is process
                     else "the planning process was stopped while it was starting")
        if error is not None:
            self.discard()
            raise PlanningFailure(error)

    def run(self, job, timeout: float, stop=None):
        """The job's answer, or PlanningTimeout after ``timeout`` s (Preempted once the time
        ``stop()`` returns, a time.monotonic() value read as the job runs, has come). The
        clock starts once the child is ready: waiting for its preparation is not charged."""
        reached = self.reached = "the job had not started"
        try:
            self.wait_ready()
            began = time.monotonic()
            deadline = began + timeout
            if stop is not None and stop() <= began:
                raise Preempted(0.0, reached)   # stopped while the child prepared: never sent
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
            if process is not None and not self._ready.is_set():
                self._prepared_s += time.monotonic() - self._started_at   # it was preparing
            self._ready = threading.Event()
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
    from fibration_ros.core.termination import Terminated
    from fibration_ros.core.verify import Verification, verify_trajectory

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

    def workspaces(scene, resolution, start, upto=None):
        if upto is not None:
            conn.send(("progress", f"building the stage workspaces R_1R..R_{upto}R"))
            return len(planner_for(scene, resolution).stage_workspaces(start, upto=upto))
        conn.send(("progress", "building the stage workspaces R_1R..R_nR"))
        built = planner_for(scene, resolution).stage_workspaces(start)
        cells = ", ".join(str(w.cell_count) for w in built) or "none: the start cell is blocked"
        conn.send(("progress", f"stage workspaces built (lattice cells per stage: {cells})"))
        return [stage_cells(w) for w in built]

    # ready once the search's kernels are prepared (about 0.4 s from numba's cache, seconds
    # when they compile): no job's budget pays for them
    from fibration_ros.search import search_checker
    preparation = search_checker.prepare().describe()
    # the imports and kernels (about 120,000 objects, 78,000 of them from preparing the
    # kernels) stay out of the collector's full scans: one took about 0.1 s, in the middle of
    # whichever job it fell on; their garbage is collected first, once
    gc.collect()
    gc.freeze()
    conn.send(("ready", preparation))
    while True:
        try:
            job = conn.recv()
        except (EOFError, OSError):
            return  # the node is gone
        received = time.monotonic()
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
                budgets = dict(time_budget=max(job.time_budget, job.scheduled_budget or 0.0),
                               wall_budget=job.time_budget)
                if job.previous_positions is None:
                    result = planner.plan(job.query, seed=job.seed, **budgets, **limits)
                else:
                    result = planner.replan(job.query, job.previous_positions,
                                            previous_obstacles=job.previous_obstacles,
                                            seed=job.seed, **budgets, **limits)
                verdict = None
                if result.trajectory is not None:
                    conn.send(("progress", "verifying the trajectory"))
                    began = time.perf_counter()
                    # within the grace the node allows: cut short, it is no verdict (unknown),
                    # never a stopped planning process
                    wall_at = received + job.time_budget + RECHECK_GRACE_S
                    try:
                        verdict = verify_trajectory(job.scene, result.trajectory.positions,
                                                    lambda: time.monotonic() >= wall_at)
                    except Terminated:
                        verdict = Verification(False, 0.0, None, 0, "the node's own check of it ran out of "
                                               f"time ({RECHECK_GRACE_S:g} s after planning_timeout)")
                    timings["node_verify"] = time.perf_counter() - began
                result.stats.setdefault("time_s", {}).update(timings)
                answer = (result, verdict)
            elif isinstance(job, WorkspacesJob):
                answer = workspaces(job.scene, job.resolution, job.start, job.upto)
            elif isinstance(job, PrepareJob):
                planner_for(job.scene, job.resolution).stages.base_occupancy(
                    job.resolution.base_grid, {"stage_link_checks": 0})
                answer = None
            else:
                answer = verify_trajectory(job.scene, job.positions)
        except Exception as error:  # noqa: BLE001 - reported to the node, which answers unknown
            conn.send(("error", repr(error)))
            continue
        conn.send(("done", answer))
