"""The planning session in a child process: one ``PlanningSession`` served there, one call at
a time, so that a long computation never holds the caller's GIL and can be stopped.

A call stops through its termination condition: the child asks, between its steps, whether the
call was cancelled (``cancel``: a newer request, ``close``: shutting down; one shared counter
the parent raises) and whether its wall deadline has passed. Only a call that does not answer
within KILL_GRACE_S of its deadline or of its cancellation gets the child killed and replaced
(the last resort, kept here: a step that asks no termination condition, such as a lift that
runs to its end); the new child's session starts from the last plan of the old one, which
every answer that changed it brought along.

A child is ready once it has imported the core and prepared the search's compiled kernels
(``search_checker.prepare``: loaded from numba's cache, or compiled, seconds on the first run of
an install). That preparation is never charged to a call: a call is sent only once the child is
ready, ``wait_ready`` says how long a caller waited for it, and a call never kills a child that
is still preparing, so a compilation is never thrown away half done.
"""
from __future__ import annotations

import contextlib
import gc
import itertools
import multiprocessing
import signal
import threading
import time

from fibration_ros.core.termination import TerminationCondition, Terminated, never

# Started with 'spawn': forking the node would copy its DDS threads' locks in whatever state
# they are in.
_CONTEXT = multiprocessing.get_context("spawn")
# How long a fresh child may take to import numpy, shapely, scipy and the core and to prepare
# the kernels (compiling them takes seconds; a loaded 2-core machine may take several times that).
START_TIMEOUT_S = 300.0
# A call that has not answered this long after its deadline or its cancellation is stopped by
# killing the child.
KILL_GRACE_S = 1.0
# Raising the shared counter to this stops every call.
_ALL = 2 ** 62
# What the child is doing in each call, for a timeout's answer ("reached: ...").
_PROGRESS = {"plan": "building the stage workspaces the search needs, and searching",
             "replan": "repairing the last trajectory, building the stage workspaces the search needs, "
                       "and searching",
             "recheck": "re-checking the last trajectory",
             "stage_cells": "building the stage workspaces R_1R..R_nR",
             "prepare": "preparing the planner for the obstacles"}


class PlanningTimeout(Exception):
    """A call overran its deadline and the child was killed; ``reached`` says how far it got."""

    def __init__(self, seconds: float, reached: str):
        super().__init__(f"no answer within {seconds:.3g} s ({reached})")
        self.seconds, self.reached = seconds, reached


class PlanningFailure(Exception):
    """The session raised in the child, or the child ended; the text says which."""


class Cancelled(Terminated):
    """The call was cancelled (``cancel`` or ``close``) before it answered."""


class PlanningProcess:
    """One child at a time. ``call`` and ``wait_ready`` belong to one thread (the node's
    worker); ``cancel`` and ``close`` may come from any thread."""

    def __init__(self):
        self._lock = threading.Lock()
        self._closed = False
        self._process = None
        self._conn = None
        self._ready = threading.Event()   # the current child has prepared (or failed to start)
        self._start_error: str | None = None
        self._started_at = 0.0
        self._stop = _CONTEXT.RawValue("q", 0)   # a call whose id is at most this stops
        self._ids = itertools.count(1)
        self._call_id = 0                        # the call running now (0: none)
        self._cancelled_at: float | None = None  # time.monotonic() of the running call's cancel
        self._last_plan = None   # the session's last plan, for a child that replaces this one
        self.preparation = ""       # the latest child's account of its preparation
        self.prepare_seconds = 0.0  # and how long it took, from its spawn
        self.reached = "idle"  # how far the latest call has got (read from other threads)

    @property
    def pid(self) -> int | None:
        process = self._process
        return process.pid if process is not None else None

    @property
    def preparing(self) -> bool:
        """A child is starting and preparing its kernels now."""
        return self._process is not None and not self._ready.is_set()

    def start(self) -> None:
        """Start preparing a child now (idempotent), so that it is ready when work comes."""
        if self._process is None or not self._process.is_alive():
            self._discard()
            self._spawn()

    def _spawn(self) -> None:
        """Start a child without waiting for it: it prepares while the caller does other work."""
        parent, child = _CONTEXT.Pipe()
        with self._lock:
            if self._closed:
                raise PlanningFailure("the node is shutting down")
            process = _CONTEXT.Process(target=_serve, args=(child, self._stop, self._last_plan),
                                       name="fibration_planning", daemon=True)
            process.start()
            ready = threading.Event()
            self._process, self._conn, self._ready = process, parent, ready
            self._start_error = None
            self._started_at = time.monotonic()
        child.close()
        # this thread alone reads the pipe until the child is ready; the calling thread after that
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
                if error is None:
                    self.preparation = message[1]
                    self.prepare_seconds = time.monotonic() - self._started_at
                else:
                    self._start_error = error
            ready.set()

    def wait_ready(self) -> float:
        """Start a child if there is none and wait until it is ready: the seconds waited (not
        charged to any call), or PlanningFailure if it cannot start."""
        began = time.monotonic()
        self.start()
        with self._lock:
            ready, process = self._ready, self._process
        ready.wait()
        with self._lock:
            error = (self._start_error if self._process is process
                     else "the planning process was stopped while it was starting")
        if error is not None:
            self._discard()
            raise PlanningFailure(error)
        return time.monotonic() - began

    def call(self, method: str, *args, wall_deadline: float, stop: TerminationCondition = never,
             **kwargs):
        """``PlanningSession.<method>(*args, **kwargs, cancelled=...)`` in the child: its answer;
        ``Cancelled`` when ``cancel``, ``close`` or the caller's own ``stop`` stopped it;
        ``PlanningTimeout`` when it did not answer within KILL_GRACE_S of ``wall_deadline``
        (time.monotonic()); PlanningFailure when the session raised or the child ended."""
        self.reached = "the call had not started"
        try:
            self.wait_ready()
            with self._lock:
                if stop() or self._closed:
                    raise Cancelled("cancelled before it was sent")
                self._call_id, self._cancelled_at = next(self._ids), None
                self._conn.send((self._call_id, method, args, kwargs))
                self.reached = _PROGRESS.get(method, method)
            return self._answer(wall_deadline, stop)
        except (EOFError, OSError):
            self._discard()
            raise PlanningFailure(f"the planning process ended ({self.reached})") from None
        finally:
            with self._lock:
                self._call_id = 0

    def _answer(self, wall_deadline: float, stop: TerminationCondition):
        """Read the running call's messages until its answer; kill the child once it is overdue."""
        began = time.monotonic()
        while True:
            if stop():
                self.cancel()
            with self._lock:
                cancelled_at = self._cancelled_at
            overdue = wall_deadline + KILL_GRACE_S if cancelled_at is None \
                else min(wall_deadline, cancelled_at) + KILL_GRACE_S
            now = time.monotonic()
            if now >= overdue:
                self._discard(respawn=True)
                if cancelled_at is not None:
                    raise Cancelled(f"cancelled while {self.reached}")
                raise PlanningTimeout(now - began, self.reached)
            if not self._conn.poll(min(0.05, overdue - now)):
                continue
            kind, *value = self._conn.recv()
            if kind == "error":
                raise PlanningFailure(value[0])
            elif kind == "terminated":
                raise Cancelled(value[0])
            else:
                answer, last_plan = value
                if last_plan is not None:
                    self._last_plan = last_plan
                return answer

    def cancel(self) -> None:
        """The running call, if any, stops at its next step (Cancelled)."""
        with self._lock:
            if self._call_id and self._cancelled_at is None:
                self._stop.value = max(self._stop.value, self._call_id)
                self._cancelled_at = time.monotonic()

    def close(self) -> None:
        """No more calls: the running one stops at its next step, and the child is killed
        within KILL_GRACE_S if it does not."""
        with self._lock:
            self._closed = True
            self._stop.value = _ALL
            if self._call_id and self._cancelled_at is None:
                self._cancelled_at = time.monotonic()

    def discard(self) -> None:
        """End the child (after ``close``, or to free it)."""
        self._discard()

    def _discard(self, respawn: bool = False) -> None:
        """Kill and reap the child, if any; ``respawn``: start the next one now, so that it is
        ready sooner for the next call."""
        with self._lock:
            process, conn, self._process, self._conn = self._process, self._conn, None, None
            self._ready = threading.Event()
        if process is not None:
            process.kill()
            process.join()
            conn.close()
        if respawn:
            with contextlib.suppress(PlanningFailure):
                self._spawn()


def _serve(conn, stop, last_plan) -> None:
    """The child's loop: one session, one call at a time."""
    # Ctrl-C in a terminal signals the whole process group; the node decides when this ends.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    from fibration_ros.planner.session import PlanningSession

    session = PlanningSession(last_plan)
    # ready once the search's kernels are prepared (loaded from numba's cache, or compiled):
    # no call's budget pays for them
    from fibration_ros.search import search_checker
    preparation = search_checker.prepare().describe()
    # the imports and kernels stay out of the collector's full scans, which would otherwise
    # fall in the middle of whichever call they met; their garbage is collected first, once
    gc.collect()
    gc.freeze()
    conn.send(("ready", preparation))
    while True:
        try:
            call_id, method, args, kwargs = conn.recv()
        except (EOFError, OSError):
            return  # the caller is gone
        before = session.last
        try:
            answer = getattr(session, method)(*args, cancelled=lambda: stop.value >= call_id, **kwargs)
        except Terminated as stopped:
            conn.send(("terminated", str(stopped)))
            continue
        except Exception as error:  # noqa: BLE001 - reported to the caller, which answers unknown
            conn.send(("error", repr(error)))
            continue
        conn.send(("done", answer, session.last if session.last is not before else None))
