"""Job scheduling: one worker thread feeds the planning process, so planner calls never run on
the executor and never overlap."""
from __future__ import annotations

from concurrent.futures import Future, ThreadPoolExecutor

from fibration_ros.planning_process import PlanningProcess


class Scheduler:
    def __init__(self, core: PlanningProcess):
        self._core = core
        self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="fibration_planning")

    def submit(self, job, *args, **kwargs) -> Future:
        return self._worker.submit(job, *args, **kwargs)

    def close(self) -> None:
        # Killing the planning process ends a long core call at once; the worker then sees it
        # fail, and finishes its job before the node's handles go.
        self._core.close()
        self._worker.shutdown(wait=True, cancel_futures=True)
        self._core.discard()
