"""The options ``reset`` takes, checked."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["RESET_OPTIONS", "parse_reset_options"]

RESET_OPTIONS = ("tool", "target_state")
"""``tool``: a ToolSpec or a split name; ``target_state``: the command, a number in [0, 1]."""


def parse_reset_options(options: dict[str, Any] | None) -> tuple[Any, float | None]:
    """(the requested tool or None, the requested target state or None) from ``options``;
    ``ValueError`` for anything else."""
    options = {} if options is None else options
    if not isinstance(options, dict):
        raise ValueError(f"options = {options!r}: expected a dict or None")
    unknown = sorted(set(options) - set(RESET_OPTIONS))
    if unknown:
        raise ValueError(
            f"unknown reset option(s) {unknown}: expected any of {list(RESET_OPTIONS)}"
        )
    target = options.get("target_state")
    if target is not None and (
        isinstance(target, bool)
        or not isinstance(target, (int, float, np.floating))
        or not 0.0 <= float(target) <= 1.0
    ):
        raise ValueError(f"options['target_state'] = {target!r}: expected a number in [0, 1]")
    return options.get("tool"), None if target is None else float(target)
