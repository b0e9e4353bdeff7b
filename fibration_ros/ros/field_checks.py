"""The refusal every input of the node can meet, and the field checks its inputs share.

Each check raises ``InputError`` with a one-line reason that the node logs, reports in its
diagnostics and returns to the caller. No node state lives here, nor in the modules that use
these checks for their messages (``start_and_goal``, ``obstacle_messages``), their
obstacles file (``obstacles_file``) or their parameters (``settings``).
"""
from __future__ import annotations

import math
from typing import Any


class InputError(ValueError):
    """A message or parameter the node cannot use; the text says which field and why."""


def finite_number(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def check_frame(frame_id: str, base_frame: str, what: str) -> None:
    """Inputs must be in the arm's base frame; an empty frame is taken to mean it."""
    if frame_id and frame_id != base_frame:
        raise InputError(f"{what} is in frame '{frame_id}' but the planner works in "
                         f"'{base_frame}' (no transforms are applied)")
