"""The options ``reset`` takes, checked."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["RESET_OPTIONS", "parse_reset_options"]

RESET_OPTIONS = ("tool", "target_state")
"""The options every task takes. ``tool``: a ToolSpec or a split name; ``target_state``: the
command, a number in [0, 1]. A task may take more (``Task.reset_options``: the table task's
``rest_pose``)."""


def parse_reset_options(
    options: dict[str, Any] | None, task_options: tuple[str, ...] = ()
) -> tuple[Any, float | None, dict[str, Any]]:
    """(the requested tool or None, the requested target state or None, the task's own
    options) from ``options``; ``ValueError`` for an option neither every task nor this one
    (``task_options``) takes, and for a bad target state."""
    options = {} if options is None else options
    if not isinstance(options, dict):
        raise ValueError(f"options = {options!r}: expected a dict or None")
    known = RESET_OPTIONS + task_options
    unknown = sorted(set(options) - set(known))
    if unknown:
        raise ValueError(f"unknown reset option(s) {unknown}: expected any of {list(known)}")
    target = options.get("target_state")
    if target is not None and (
        isinstance(target, bool)
        or not isinstance(target, (int, float, np.floating))
        or not 0.0 <= float(target) <= 1.0
    ):
        raise ValueError(f"options['target_state'] = {target!r}: expected a number in [0, 1]")
    own = {k: v for k, v in options.items() if k in task_options}
    return options.get("tool"), None if target is None else float(target), own
