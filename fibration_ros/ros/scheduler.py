"""Job scheduling: one worker thread feeds the planning process, so planner calls never run on
the executor and never overlap.

Two kinds of job: plan requests (``~/plan``) and background work (after inputs settle:
re-checking the last trajectory, building stage workspaces for the markers, automatic replans).
A request is answered within planning_timeout of its arrival plus the planning process's
grace, whatever else is queued:
- requests go before background work, and a request arriving while background work runs
  stops it if it is still running PREEMPT_GRACE_S later (stopped work runs again afterwards,
  unless newer work came meanwhile: only the newest background work runs) -- unless that work
  is building the very stage workspaces the request needs: then it goes on, as the request
  would only start the same work again;
- a request still waiting when its planning_timeout has passed is answered then, by a watcher
  thread: ``unknown: timeout`` saying how far those stage workspaces got, or ``busy`` when it
  waited behind other requests;
- a request's clock stops while the planning process prepares its kernels (the first start of
  an install compiles them, seconds): its deadline moves by the time spent preparing since it
  arrived, so the preparation never makes an answer ``unknown``;
- requests for an identical snapshot (same scene, start, goal, settings and obstacle revision)
  share one plan and one answer, whether the first is still waiting or already running;
- a request gets what is left of its planning_timeout when its turn comes; at most
  ``max_waiting`` distinct requests wait, and one beyond that, or one whose time ran out while
  it waited, is answered ``unknown: busy`` at once. Nobody is dropped;
- a request's answer is decided once: whoever publishes for it (the worker, its trajectory or
  status; the watcher, its timeout status) first claims its future
  (``Future.set_running_or_notify_cancel``), and the caller's own guard may only give up on a
  future it can still cancel (``Future.cancel``, false once claimed). So a caller is told
  feasible exactly when its trajectory went out, never unknown about a published one;
- the markers of an answer (its stage workspaces, built one lift per job) come after the
  caller's future is set, as background work of their own that waiting requests and input
  changes go before: they yield between their steps, and only the newest markers are due.
"""
from __future__ import annotations

import math
import threading
import time
from collections import deque
from concurrent.futures import CancelledError, Future, InvalidStateError
from dataclasses import dataclass, field
from typing import Callable

from fibration_ros.ros.inputs import Snapshot
from fibration_ros.ros.planning_process import PlanningProcess, Preempted

MAX_WAITING_PLANS = 16
# A request whose turn comes with less than this much of its planning_timeout left is
# answered busy instead of starting a plan that could only time out.
MIN_BUDGET_S = 0.05
# Background work a request does not need may finish within this before the request stops
# it: stopping means killing the planning process (its caches lost, a restart to pay), which
# costs more than the usual short rebuild.
PREEMPT_GRACE_S = 0.5
# An answer's markers wait this long after it: their stage workspaces take the planning
# process 0.2-0.6 s of lifts (paper_5r, a loaded 2-core machine), and the next call of a burst
# would wait for the lift under way; a request within it drops them (the newest answer's
# markers follow once the calls pause).
MARKERS_DELAY_S = 0.3


def plan_key(snapshot: Snapshot) -> tuple:
    """Requests with equal keys would be planned identically, so they share one plan."""
    return (snapshot.scene, snapshot.settings, snapshot.start, snapshot.goal,
            snapshot.obstacles_revision, snapshot.obstacles_stamp)


def stage_key(snapshot: Snapshot) -> tuple:
    """What the stage workspaces of a snapshot depend on."""
    return (snapshot.scene, snapshot.settings.resolution)


@dataclass(eq=False)
class _Request:
    key: tuple
    snapshot: Snapshot
    arrived: float
    deadline: float       # without the planning process's preparation since it arrived
    prepared_mark: float  # the core's preparation_clock() at its arrival
    future: Future = field(default_factory=Future)

    def due(self, core: PlanningProcess) -> float:
        """Its deadline with the time the core spent preparing since it arrived added."""
        return self.deadline + core.preparation_clock() - self.prepared_mark

    def claim(self) -> bool:
        """May its answer go out? True once this request's future is claimed for publishing
        (then nobody can cancel it); False when its caller gave up on it first."""
        return claim(self.future)


def claim(future: Future) -> bool:
    """Claim a future for publishing its answer (idempotent): False if it was cancelled."""
    if future.running() or future.done():   # claimed already (set_running_... would log)
        return not future.cancelled()
    try:
        return future.set_running_or_notify_cancel()
    except RuntimeError:   # claimed or set meanwhile (only the worker and watcher claim)
        return not future.cancelled()


def settle(future: Future, outcome=None, error: BaseException | None = None) -> None:
    """Set a future's outcome unless its caller gave up on it (cancelled) or it is set."""
    try:
        if error is not None:
            future.set_exception(error)
        else:
            future.set_result(outcome)
    except InvalidStateError:
        pass


@dataclass(eq=False)
class _Background:
    run: Callable  # run(stop): stop() is the time.monotonic() at which it must stop
    stages: tuple | None  # the stage key it builds, None when it is not just that
    stop_at: float = math.inf
    markers: bool = False  # the markers of an answer already given: it yields to requests
    not_before: float = 0.0  # time.monotonic() before which it does not start


class Scheduler:
    """The one worker thread in front of the planning process: ~/plan requests first (each answered
    within its planning_timeout, coalesced when they ask for the same inputs), then background
    work for input changes, which a request may preempt."""

    def __init__(self, core: PlanningProcess, plan: Callable, busy: Callable,
                 overdue: Callable, max_waiting: int = MAX_WAITING_PLANS):
        """``plan(snapshot, budget, claim) -> outcome`` plans, asking ``claim()``
        (``_Request.claim``) before it publishes anything and answering None when it says no;
        ``busy(snapshot, why) -> outcome`` is the answer for a request that gets no plan;
        ``overdue(snapshot, reached) -> outcome`` for one whose time ran out while its stage
        workspaces were being built."""
        self._core, self._plan, self._busy, self._overdue = core, plan, busy, overdue
        self._max_waiting = max_waiting
        self._condition = threading.Condition()
        self._requests: deque[_Request] = deque()
        self._background: deque[_Background] = deque()
        self._markers: _Background | None = None  # the newest answer's markers, when due
        self._running: _Request | _Background | None = None
        self._closed = False
        self._thread = threading.Thread(target=self._work, name="fibration_planning",
                                        daemon=True)
        self._thread.start()
        self._watcher = threading.Thread(target=self._watch, name="fibration_deadlines",
                                         daemon=True)
        self._watcher.start()

    def request_plan(self, snapshot: Snapshot) -> Future:
        """A future of the request's outcome; it is always set, within the bound above."""
        key, now = plan_key(snapshot), time.monotonic()
        with self._condition:
            running = self._running
            for request in ([running] if isinstance(running, _Request) else []) \
                    + list(self._requests):
                if request.key == key:
                    return request.future
            if self._closed or len(self._requests) >= self._max_waiting:
                future = Future()
                why = ("the node is shutting down" if self._closed else
                       f"{len(self._requests)} other plan requests are already waiting "
                       "(the bound); try again")
                future.set_result(self._busy(snapshot, why))
                return future
            request = _Request(key, snapshot, now, now + snapshot.settings.planning_timeout,
                               self._core.preparation_clock())
            self._requests.append(request)
            if isinstance(running, _Background) and running.stages != stage_key(snapshot):
                running.stop_at = min(running.stop_at, now + PREEMPT_GRACE_S)
            self._condition.notify_all()
        return request.future

    def background(self, run: Callable, stages: tuple | None = None,
                   markers: bool = False, delay: float = MARKERS_DELAY_S) -> None:
        """Queue ``run(stop)``; ``markers``: an answer's markers, run when nothing else waits
        (only the newest) and ``delay`` s have passed, ``run(stop, yielding)`` with
        ``yielding()`` true while a request or other background work waits, to be checked
        between its steps."""
        with self._condition:
            if not self._closed:
                if markers:
                    self._markers = _Background(run, stages, markers=True,
                                                not_before=time.monotonic() + delay)
                else:
                    self._background.append(_Background(run, stages))
                self._condition.notify_all()  # the worker and the watcher wait on it

    def work_waiting(self) -> bool:
        """A request or newer background work waits: the markers now running yield to it
        (a change of inputs makes them stale, and its own work brings new ones)."""
        return bool(self._requests or self._background)

    def _work(self) -> None:
        while True:
            with self._condition:
                while not (self._requests or self._background or self._closed):
                    if self._markers is None:
                        self._condition.wait()
                        continue
                    wait = self._markers.not_before - time.monotonic()
                    if wait <= 0:
                        break
                    self._condition.wait(wait)
                if self._closed:
                    return
                if self._requests:
                    job = self._requests.popleft()
                elif self._background:
                    # only the newest background work: it is for the inputs as they are now,
                    # and checks the last trajectory against the newest obstacles
                    job = self._background.pop()
                    self._background.clear()
                else:
                    job, self._markers = self._markers, None
                self._running = job
            try:
                if isinstance(job, _Request):
                    self._answer(job)
                else:
                    self._run_background(job)
            finally:
                with self._condition:
                    self._running = None

    def _watch(self) -> None:
        """Answer the requests still waiting at their deadline (the worker is busy)."""
        while True:
            with self._condition:
                if self._closed:
                    return
                now = time.monotonic()
                due = [r for r in self._requests if r.due(self._core) <= now]
                for request in due:
                    self._requests.remove(request)
                running = self._running
                if not due:
                    nearest = min((r.due(self._core) for r in self._requests), default=now + 1.0)
                    if self._core.preparing:   # the deadlines move while it prepares
                        nearest = min(nearest, now + 0.1)
                    self._condition.wait(max(0.005, nearest - now))
                    continue
            for request in due:
                if not request.claim():
                    continue   # its caller gave up on it: nothing may be published for it
                try:
                    if isinstance(running, _Background) \
                            and running.stages == stage_key(request.snapshot):
                        outcome = self._overdue(request.snapshot, self._core.reached)
                    else:
                        outcome = self._busy(request.snapshot, "the request waited behind "
                                             "other plan requests until its planning_timeout "
                                             "was over; try again")
                except BaseException as error:  # noqa: BLE001 - the caller must hear of it
                    settle(request.future, error=error)
                    continue
                settle(request.future, outcome)

    def _answer(self, request: _Request) -> None:
        if request.future.cancelled():
            return   # its caller gave up on it before its turn
        try:
            self._core.wait_ready()   # not charged: the deadline moves with the preparation
        except Exception:   # noqa: BLE001 - the plan reports the failure to start
            pass
        budget = request.due(self._core) - time.monotonic()
        try:
            if budget < MIN_BUDGET_S:
                waited = time.monotonic() - request.arrived
                outcome = self._busy(request.snapshot, f"the request waited {waited:.1f} s "
                                     "behind other plan requests, which used up its "
                                     "planning_timeout; try again")
            else:
                # the plan claims the request (request.claim) before it publishes anything
                outcome = self._plan(request.snapshot, budget, claim=request.claim)
        except BaseException as error:  # noqa: BLE001 - the caller must hear of it
            settle(request.future, error=error)
            return
        if outcome is None:   # nothing went out: its caller gave up on it first
            settle(request.future, error=CancelledError())
            return
        settle(request.future, outcome)

    def _run_background(self, job: _Background) -> None:
        try:
            if job.markers:
                job.run(lambda: job.stop_at, self.work_waiting)
            else:
                job.run(lambda: job.stop_at)
        except Preempted:
            with self._condition:
                job.stop_at = math.inf
                if job.markers:
                    if self._markers is None:   # else newer markers replace these
                        job.not_before = time.monotonic() + MARKERS_DELAY_S
                        self._markers = job
                elif not self._background:  # else newer work replaces it
                    self._background.append(job)  # after the requests that stopped it

    def close(self) -> None:
        """Stop: the planning process is killed, the worker ends, waiting requests are told."""
        with self._condition:
            self._closed = True
            waiting, self._requests = list(self._requests), deque()
            self._background.clear()
            self._markers = None
            self._condition.notify_all()
        self._core.close()
        self._thread.join(timeout=2.0)
        self._watcher.join(timeout=1.0)
        for request in waiting:
            if request.claim():
                settle(request.future, self._busy(request.snapshot, "the node is shutting down"))
        self._core.discard()
