"""Where an answer's time went, for the node's log: a ~/plan answer's (debug level, ``plan
timing: ...``) and an automatic replan's (info level)."""
from __future__ import annotations

import time


def _ms(begin: float, end: float, digits: int = 1) -> str:
    return f"{(end - begin) * 1000:.{digits}f} ms"


class AnswerTiming:
    """The time.monotonic() of the steps of the answer under way (one thread: the worker's)."""

    def __init__(self, logger):
        self._logger = logger
        self._steps: dict = {}

    def refresh_began(self) -> None:
        self._steps = {"started": time.monotonic()}

    def checked(self) -> None:
        self._steps["checked"] = time.monotonic()

    def began(self) -> None:
        for step in ("plan_sent", "plan_done", "core", "again", "repair"):
            self._steps.pop(step, None)
        self._steps["began"] = time.monotonic()

    def plan_call(self, call):
        """``call()``, the session's plan, timed."""
        self._steps["plan_sent"] = time.monotonic()
        answer = call()
        self._steps["plan_done"] = time.monotonic()
        self._steps["core"] = answer.result.stats.get("time_s", {})
        self._steps["again"] = answer.again
        self._steps["repair"] = answer.result.stats.get("repair", {}).get("outcome", "not tried")
        return answer

    def log_answer(self, snapshot) -> None:
        """A ~/plan answer: from the call (its snapshot) to the worker, the plan call to the
        planning process and the core's share of it, and publishing; the caller's future is
        set right after."""
        steps, now = self._steps, time.monotonic()
        parts = [f"waiting {_ms(snapshot.taken_at, steps['began'])}"]
        sent, done = steps.get("plan_sent"), steps.get("plan_done")
        if steps.get("again"):
            parts.append(f"the same inputs' decided answer given again {_ms(steps['began'], now)}")
        elif sent is not None and done is not None:
            parts.append(f"plan job {_ms(sent, done)}")
            core = steps.get("core", {})
            parts += [f"core {name} {core[name] * 1000:.1f} ms" for name in ("total", "verify") if name in core]
            parts.append(f"publishing {_ms(done, now)}")
        parts.append(f"answered {_ms(snapshot.taken_at, now)} after the call")
        self._logger.debug(f"plan timing: {', '.join(parts)}")

    def log_replan(self, snapshot) -> None:
        """An automatic replan, from the change (its snapshot) to the trajectory's publication:
        waiting for the worker, the re-check of the last trajectory, the plan (in the planning
        process), and the core's share of the plan."""
        steps, now = self._steps, time.monotonic()
        taken = snapshot.taken_at
        core = steps.get("core", {})
        parts = [f"{name} {core[name] * 1000:.0f} ms" for name in
                 ("update_obstacles", "repair", "shortcut", "verify", "total") if name in core]
        started, checked = steps.get("started", taken), steps.get("checked", taken)
        self._logger.info(
            f"automatic replan for obstacles revision {snapshot.obstacles_revision}: published "
            f"{_ms(taken, now, 0)} after the change (waiting {_ms(taken, started, 0)}, re-check "
            f"{_ms(started, checked, 0)}, plan {_ms(steps.get('plan_sent', now), steps.get('plan_done', now), 0)}; "
            f"in the planning process: {', '.join(parts)}; repair: {steps.get('repair', 'not tried')})")
