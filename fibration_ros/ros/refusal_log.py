"""Throttled refusal log lines: one per kind of refusal and period, with a count of the rest."""
from __future__ import annotations

import threading
import time
from collections import Counter

# Repeated refusals of one kind are logged at most this often (each still counts).
REFUSAL_LOG_PERIOD_S = 5.0


class RefusalLog:
    """Throttles refusal log lines by kind (input and what was wrong), not by exact text: a
    burst of refused ids is one line, then one every period saying how many were left out."""

    def __init__(self, period: float = REFUSAL_LOG_PERIOD_S):
        self._period = period
        self._lock = threading.Lock()
        self._last: dict[str, float] = {}
        self._skipped: Counter = Counter()

    def admit(self, kind: str) -> str | None:
        """None: skip this line; else a suffix to append (how many were skipped)."""
        now = time.monotonic()
        with self._lock:
            if now - self._last.get(kind, -self._period) < self._period:
                self._skipped[kind] += 1
                return None
            self._last[kind] = now
            skipped = self._skipped.pop(kind, 0)
        return f" ({skipped} more refused like it since the last line)" if skipped else ""
