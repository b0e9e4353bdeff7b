"""The node's one worker thread in front of the planning session: every job that asks the session
runs here, one at a time, so none runs on the executor and none overlaps.

Three kinds of job, in this order:
- ~/plan requests: answered within planning_timeout of their arrival (the budget's wall
  deadline: the planning process stops its calls there, and kills its child only for one that
  does not stop within a grace period). Requests for the same inputs share one plan and one
  answer; at most ``max_waiting`` distinct ones wait, and one beyond that, or one whose time ran
  out while it waited, is answered ``busy``. A caller waits on its own thread and withdraws its
  request when its deadline comes before the request's turn. The time the planning process
  spends preparing its kernels (after a restart) is charged to no request: the budgets of the
  waiting ones move by it;
- background work after inputs settle (the refresh: ``answering.refresh``), only the newest;
- an answer's markers, only the newest, after a pause (``MARKERS_DELAY_S``).
A request that comes while background work or markers run cancels them, and they run again
afterwards unless newer ones came meanwhile -- unless they build the very stage workspaces the
request needs: then they go on, as the request would only start the same work again, and a
request still waiting for them at its deadline is answered ``unknown: timeout`` saying how far
they got. An input change cancels the running background work for good (the work for the new
inputs follows). Cancelling is the job's termination condition: the planning session asks it
between its steps.
"""
from __future__ import annotations

import threading
import time
from collections import deque
from concurrent.futures import Future, TimeoutError as FutureTimeout
from dataclasses import dataclass, field
from typing import Callable

from fibration_ros.planner.deadline import Budget
from fibration_ros.planner.planning_process import Cancelled, PlanningFailure, PlanningProcess
from fibration_ros.ros.answering import Answering
from fibration_ros.ros.input_state import Snapshot
from fibration_ros.ros.outcome import OutcomeMessages
from fibration_ros.ros.pictures import Picture

MAX_WAITING_PLANS = 16
# A request whose turn comes with less than this much of its planning_timeout left is answered
# busy instead of starting a plan that could only time out.
MIN_BUDGET_S = 0.05
# An answer's markers wait this long after it: the next call of a burst would otherwise wait
# for their lifts, or for rclpy converting their triangles; a request within it goes first.
MARKERS_DELAY_S = 0.3


def plan_key(snapshot: Snapshot) -> tuple:
    """Requests with equal keys would be planned and answered identically: they share one."""
    return (snapshot.scene, snapshot.grid, snapshot.settings, snapshot.start, snapshot.goal,
            snapshot.obstacles_revision, snapshot.obstacles_stamp)


def stage_key(snapshot: Snapshot) -> tuple:
    """What the stage workspaces of a snapshot depend on."""
    return (snapshot.scene, snapshot.settings.resolution, snapshot.occupancy)


@dataclass(eq=False)
class _Request:
    key: tuple
    snapshot: Snapshot
    budget: Budget      # moved later by the planning process's preparation while it waits
    future: Future = field(default_factory=Future)


@dataclass(eq=False)
class _Job:
    run: Callable   # run(cancelled) -> the picture whose markers are due, or None
    stages: tuple | None = None   # the stage key it builds, None when it is not just that
    markers: bool = False
    not_before: float = 0.0  # time.monotonic() before which it does not start
    cancelled: bool = False
    dropped: bool = False    # cancelled for good: newer inputs' work follows


class Worker:
    """The worker thread and its queues; ``answer``, ``refresh``, ``markers``, ``inputs_changed``
    and ``close`` come from the executor's threads."""

    def __init__(self, answering: Answering, process: PlanningProcess, max_waiting: int = MAX_WAITING_PLANS):
        self._answering, self._process, self._max_waiting = answering, process, max_waiting
        self._condition = threading.Condition()
        self._requests: deque[_Request] = deque()
        self._background: _Job | None = None
        self._markers: _Job | None = None
        self._running: _Request | _Job | None = None
        self._closed = False
        self._thread = threading.Thread(target=self._work, name="fibration_planning", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ from the executor

    def answer(self, snapshot: Snapshot, budget: Budget) -> OutcomeMessages:
        """The messages of the request's answer, once it is answered (on the caller's own thread)."""
        request = self._submit(snapshot, budget)
        while True:
            left = request.budget.wall_left()
            try:
                return request.future.result(timeout=min(1.0, left) if left > 0 else 0.1)
            except FutureTimeout:
                if left <= 0 and self._withdraw(request):
                    return request.future.result()

    def _submit(self, snapshot: Snapshot, budget: Budget) -> _Request:
        key = plan_key(snapshot)
        with self._condition:
            running = self._running
            for request in ([running] if isinstance(running, _Request) else []) + list(self._requests):
                if request.key == key:
                    return request
            request = _Request(key, snapshot, budget)
            if self._closed or len(self._requests) >= self._max_waiting:
                why = ("the node is shutting down" if self._closed else
                       f"{len(self._requests)} other plan requests are already waiting (the bound); try again")
                request.future.set_result(self._answering.busy(snapshot, why))
                return request
            self._requests.append(request)
            if isinstance(running, _Job) and running.stages != stage_key(snapshot):
                self._cancel(running)
            self._condition.notify_all()
        return request

    def _withdraw(self, request: _Request) -> bool:
        """Answer a request still waiting at its deadline: True unless the worker took it (it
        is then answered by the worker, within its deadline and the planning process's grace)
        or the planning process is preparing (the deadline then moves)."""
        with self._condition:
            if request not in self._requests or self._process.preparing:
                return request.future.done()
            self._requests.remove(request)
            running = self._running
        if isinstance(running, _Job) and running.stages == stage_key(request.snapshot):
            request.future.set_result(self._answering.overdue(request.snapshot, self._process.reached))
        else:
            request.future.set_result(self._answering.busy(
                request.snapshot, "the request waited behind other plan requests until its planning_timeout "
                "was over; try again"))
        return True

    def refresh(self, changes: set[str], snapshot: Snapshot) -> None:
        """Queue the refresh after ``changes`` for the inputs of ``snapshot``: it replaces any
        still waiting, and the markers now drawn yield to it."""
        with self._condition:
            if not self._closed:
                # an automatic replan is more than building stages: a request stops it
                stages = None if snapshot.settings.auto_replan else stage_key(snapshot)
                self._background = _Job(lambda cancelled: self._answering.refresh(changes, snapshot, cancelled),
                                        stages)
                if isinstance(self._running, _Job) and self._running.markers:
                    self._cancel(self._running)
                self._condition.notify_all()

    def markers(self, picture: Picture, delay: float = MARKERS_DELAY_S) -> None:
        """Queue the markers of ``picture`` (only the newest are drawn), after ``delay`` s."""
        with self._condition:
            if not self._closed:
                self._markers = _Job(lambda cancelled: self._answering.markers(picture, cancelled),
                                     stage_key(picture.snapshot) if picture.stages else None, markers=True,
                                     not_before=time.monotonic() + delay)
                self._condition.notify_all()

    def inputs_changed(self) -> None:
        """The running background work is for inputs that are no more: it stops for good (the
        refresh for the new inputs follows). Markers stop too, and are drawn again unless a
        newer picture comes."""
        with self._condition:
            if isinstance(self._running, _Job):
                self._running.dropped = not self._running.markers
                self._cancel(self._running)

    def _cancel(self, job: _Job) -> None:
        job.cancelled = True
        self._process.cancel()

    def close(self) -> None:
        """Stop: the running call stops, the worker ends, waiting requests are told."""
        with self._condition:
            self._closed = True
            waiting, self._requests = list(self._requests), deque()
            self._background = self._markers = None
            self._condition.notify_all()
        self._process.close()
        self._thread.join(timeout=2.0)
        for request in waiting:
            if not request.future.done():
                request.future.set_result(self._answering.busy(request.snapshot, "the node is shutting down"))
        self._process.discard()

    # ------------------------------------------------------------------ the worker thread

    def _next(self) -> _Request | _Job | None:
        """The next job (under the lock), waiting for one; None once closed."""
        while not self._closed:
            if self._requests:
                return self._requests.popleft()
            if self._background is not None:
                job, self._background = self._background, None
                return job
            if self._markers is not None and self._markers.not_before <= time.monotonic():
                job, self._markers = self._markers, None
                return job
            wait = None if self._markers is None else self._markers.not_before - time.monotonic()
            self._condition.wait(wait)
        return None

    def _work(self) -> None:
        while True:
            with self._condition:
                job = self._running = self._next()
            if job is None:
                return
            self._prepared(job)
            try:
                if isinstance(job, _Request):
                    self._answer(job)
                else:
                    self._run(job)
            finally:
                with self._condition:
                    self._running = None

    def _prepared(self, job: _Request | _Job) -> None:
        """Wait for the planning process to be ready; the budgets of ``job`` and of the waiting
        requests move by the time it spent preparing (a cost of the process, never of a request)."""
        try:
            waited = self._process.wait_ready()
        except PlanningFailure:
            return   # the next call says what failed
        if waited > 0:
            with self._condition:
                for request in [job, *self._requests]:
                    if isinstance(request, _Request):
                        request.budget = request.budget.postponed(waited)

    def _answer(self, request: _Request) -> None:
        picture = None
        try:
            if request.budget.wall_left() < MIN_BUDGET_S:
                messages = self._answering.busy(request.snapshot, "the request waited behind other plan "
                                                "requests, which used up its planning_timeout; try again")
            else:
                messages, picture = self._answering.plan(request.snapshot, request.budget)
        except Cancelled:   # the node is shutting down
            messages = self._answering.busy(request.snapshot, "the node is shutting down")
        except BaseException as error:  # noqa: BLE001 - the caller must hear of it
            request.future.set_exception(error)
            return
        request.future.set_result(messages)
        if picture is not None:
            self.markers(picture)

    def _run(self, job: _Job) -> None:
        try:
            picture = job.run(lambda: job.cancelled or self._closed)
        except Cancelled:
            with self._condition:
                if not (job.dropped or self._closed):
                    job.cancelled = False
                    if job.markers and self._markers is None:   # else newer markers replace these
                        job.not_before = time.monotonic() + MARKERS_DELAY_S
                        self._markers = job
                    elif not job.markers and self._background is None:   # else newer work replaces it
                        self._background = job
            return
        if picture is not None:
            self.markers(picture)
