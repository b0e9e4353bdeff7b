"""The node's worker (ros/worker): identical requests share one plan, a request cancels the
background work and the markers under way (which run again afterwards), an input change ends
the background work for good, a request that waits past its deadline is answered busy, the
number of waiting requests is bounded, only the newest markers are drawn. Fast: the jobs are
the test's own, the planning process a stand-in that records cancellations; the last test runs
the real planning process while it compiles its kernels."""
from __future__ import annotations

import threading
import time
from types import SimpleNamespace

import pytest

from fibration_ros.planner.deadline import Budget
from fibration_ros.planner.planning_process import Cancelled
from fibration_ros.ros.worker import Worker


class Process:
    """What the worker asks of the planning process; ``cancel`` sets the event the jobs watch."""

    preparing = False
    reached = "idle"

    def __init__(self):
        self.cancels = 0
        self.cancelled = threading.Event()

    def wait_ready(self) -> float:
        return 0.0

    def cancel(self) -> None:
        self.cancels += 1
        self.cancelled.set()

    def close(self) -> None:
        self.cancelled.set()

    def discard(self) -> None:
        pass


class Jobs:
    """The worker's jobs: plans that wait for ``release``, background work that runs until it is
    cancelled, markers that record what they drew."""

    def __init__(self, process: Process):
        self.process = process
        self.release = threading.Event()
        self.planned, self.refreshed, self.drawn = [], [], []
        self.refresh_started = threading.Event()

    def plan(self, snapshot, budget):
        self.planned.append(snapshot.name)
        self.release.wait(5.0)
        return ("planned", snapshot.name), None

    def busy(self, snapshot, why):
        return ("busy", why)

    def overdue(self, snapshot, reached):
        return ("overdue", reached)

    def refresh(self, changes, snapshot, cancelled):
        self.refresh_started.set()
        while not cancelled():
            time.sleep(0.005)
        self.process.cancelled.clear()
        self.refreshed.append((snapshot.name, "stopped"))
        raise Cancelled("stopped")

    def markers(self, picture, cancelled):
        self.drawn.append(picture.name)


@pytest.fixture
def make_worker():
    """make_worker(max_waiting=...) -> (a worker, its jobs, its planning process), closed after."""
    made = []

    def make(max_waiting: int = 16):
        process = Process()
        jobs = Jobs(process)
        made.append((Worker(jobs, process, max_waiting=max_waiting), jobs))
        return made[-1][0], jobs, process
    yield make
    for running, jobs in made:
        jobs.release.set()
        running.close()


def snap(name: str, timeout: float = 5.0, scene: str | None = None, auto_replan: bool = True):
    """A snapshot as far as the worker reads it (``auto_replan``: its refresh replans)."""
    settings = SimpleNamespace(planning_timeout=timeout, resolution="default", auto_replan=auto_replan)
    return SimpleNamespace(name=name, scene=scene or name, settings=settings, start=(0.0,), goal=(1.0, 0.0),
                           obstacles_revision=0, obstacles_stamp="none", grid=None, occupancy=None)


def picture(name: str):
    return SimpleNamespace(name=name, snapshot=snap(name), stages=False)


def answer_in_thread(worker: Worker, snapshot, seconds: float = 5.0):
    box = {}
    thread = threading.Thread(target=lambda: box.setdefault("answer", worker.answer(
        snapshot, Budget.starting_now(seconds))))
    thread.start()
    return thread, box


def wait_until(predicate, timeout: float = 5.0) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.01)


def test_identical_requests_share_one_plan_and_distinct_ones_queue(make_worker):
    worker, jobs, process = make_worker()
    first, a = answer_in_thread(worker, snap("a"))
    wait_until(lambda: jobs.planned == ["a"])
    again, b = answer_in_thread(worker, snap("a"))      # the same inputs, while it plans
    other, c = answer_in_thread(worker, snap("c"))
    time.sleep(0.1)
    jobs.release.set()
    for thread in (first, again, other):
        thread.join(5.0)
    assert a["answer"] == b["answer"] == ("planned", "a")
    assert c["answer"] == ("planned", "c")
    assert jobs.planned == ["a", "c"]


def test_a_request_cancels_the_background_work_which_runs_again_after_it(make_worker):
    worker, jobs, process = make_worker()
    jobs.release.set()
    worker.refresh({"obstacles"}, snap("inputs"))
    assert jobs.refresh_started.wait(5.0)
    jobs.refresh_started.clear()
    assert worker.answer(snap("request"), Budget.starting_now(5.0)) == ("planned", "request")
    assert process.cancels == 1 and jobs.refreshed == [("inputs", "stopped")]
    assert jobs.refresh_started.wait(5.0), "the background work did not run again"


def test_work_building_the_stages_a_request_needs_goes_on_and_the_request_is_told_how_far_it_got(make_worker):
    worker, jobs, process = make_worker()
    worker.refresh({"settings"}, snap("stages", scene="scene", auto_replan=False))
    assert jobs.refresh_started.wait(5.0)
    answer = worker.answer(snap("request", timeout=0.3, scene="scene"), Budget.starting_now(0.3))
    assert answer == ("overdue", "idle") and process.cancels == 0, answer
    # a request for other stages stops it
    jobs.release.set()
    assert worker.answer(snap("other", scene="another"), Budget.starting_now(5.0)) == ("planned", "other")
    assert process.cancels == 1


def test_an_input_change_ends_the_background_work_for_good(make_worker):
    worker, jobs, process = make_worker()
    worker.refresh({"obstacles"}, snap("old"))
    assert jobs.refresh_started.wait(5.0)
    jobs.refresh_started.clear()
    worker.inputs_changed()
    wait_until(lambda: jobs.refreshed == [("old", "stopped")])
    assert not jobs.refresh_started.wait(0.3), "work for inputs that are no more ran again"


def test_a_request_still_waiting_at_its_deadline_is_answered_busy_and_never_planned(make_worker):
    worker, jobs, process = make_worker()
    first, _ = answer_in_thread(worker, snap("slow"))
    wait_until(lambda: jobs.planned == ["slow"])
    began = time.monotonic()
    answer = worker.answer(snap("late", timeout=0.3), Budget.starting_now(0.3))
    assert answer[0] == "busy" and "waited behind other plan requests" in answer[1], answer
    assert 0.25 < time.monotonic() - began < 1.5
    jobs.release.set()
    first.join(5.0)
    time.sleep(0.1)
    assert jobs.planned == ["slow"]


def test_requests_beyond_the_bound_are_answered_busy_at_once(make_worker):
    worker, jobs, process = make_worker(max_waiting=2)
    threads = [answer_in_thread(worker, snap(f"r{i}"))[0] for i in range(3)]   # one runs, two wait
    wait_until(lambda: jobs.planned == ["r0"])
    wait_until(lambda: len(worker._requests) == 2)   # the two others are waiting (threads start late under load)
    answer = worker.answer(snap("beyond"), Budget.starting_now(5.0))
    assert answer[0] == "busy" and "already waiting" in answer[1], answer
    jobs.release.set()
    for thread in threads:
        thread.join(5.0)
    assert jobs.planned == ["r0", "r1", "r2"]


def test_only_the_newest_markers_are_drawn_after_their_delay(make_worker):
    worker, jobs, process = make_worker()
    worker.markers(picture("older"), delay=0.2)
    worker.markers(picture("newer"), delay=0.2)
    time.sleep(0.1)
    assert jobs.drawn == []
    wait_until(lambda: jobs.drawn == ["newer"])
    time.sleep(0.3)
    assert jobs.drawn == ["newer"]


def test_a_request_waiting_for_a_preparing_process_is_not_timed_out(tmp_path, monkeypatch):
    """The planning process compiles its kernels for seconds (an empty cache): a request with a
    planning_timeout far shorter than that is planned, its budget moved by the preparation."""
    from fibration_ros.core.resolution import Resolution
    from fibration_ros.core.scenario_file import load_scenario
    from fibration_ros.planner.plan_request import PlanRequest
    from fibration_ros.planner.planning_process import PlanningProcess
    from repo_paths import SCENARIOS

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba_cache"))
    scenario = load_scenario(SCENARIOS / "paper_3r.yaml")
    process = PlanningProcess()

    class Planning:
        def plan(self, snapshot, budget):
            request = PlanRequest(scenario.scene, Resolution(), scenario.query, 1.0, budget=budget)
            answer = process.call("plan", request, wall_deadline=budget.wall_deadline)
            return ("planned", answer.result.message), None

        def busy(self, snapshot, why):
            return ("busy", why)

    process.start()
    worker = Worker(Planning(), process)
    try:
        assert process.preparing
        kind, message = worker.answer(snap("paper_3r", timeout=0.5), Budget.starting_now(0.5))
        assert kind == "planned" and message.startswith("feasible"), message
    finally:
        worker.close()

