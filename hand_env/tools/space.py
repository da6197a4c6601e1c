"""The tool space: every tool the API accepts, as corners of the bounds or uniform samples.

Each tool class declares the range of its numeric fields (``BOUNDS``, narrowed for some choices
by ``CHOICE_BOUNDS``), the values of its other fields (``CHOICES``) and cross-field rules
(``_check``). :func:`bound_corners` lists every
corner of that box that the rules accept; :func:`sample_tool` draws uniformly inside it, drawing
again where a rule refuses. The stability tests and ``scripts/dev/soak.py`` run episodes on both.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from typing import Any

import numpy as np

from hand_env.tools.base import ToolSpec, ToolSpecError

__all__ = ["bound_corners", "sample_tool"]

_MAX_DRAWS = 1000


def bound_corners(cls: type[ToolSpec]) -> Iterator[ToolSpec]:
    """Every tool of ``cls`` with each numeric field at one end of its bounds and each choice
    field at each of its values, skipping the combinations a cross-field rule refuses (a
    stick shorter than four radii, say)."""
    choice_names = list(cls.CHOICES)
    for picked in itertools.product(*(cls.CHOICES[n] for n in choice_names)):
        choices = dict(zip(choice_names, picked, strict=True))
        bounds = cls.bounds_for(choices)
        for combo in itertools.product(*bounds.values()):
            kwargs: dict[str, Any] = dict(zip(bounds, combo, strict=True)) | choices
            try:
                yield cls(**kwargs)
            except ToolSpecError:
                continue


def sample_tool(cls: type[ToolSpec], rng: np.random.Generator) -> ToolSpec:
    """A tool of ``cls`` drawn uniformly from its bounds and choices (redrawn where a
    cross-field rule refuses the draw)."""
    for _ in range(_MAX_DRAWS):
        choices = {n: str(rng.choice(c)) for n, c in cls.CHOICES.items()}
        bounds = cls.bounds_for(choices)
        kwargs: dict[str, Any] = {n: float(rng.uniform(lo, hi)) for n, (lo, hi) in bounds.items()}
        kwargs.update(choices)
        try:
            return cls(**kwargs)
        except ToolSpecError:
            continue
    raise ToolSpecError(f"{cls.__name__}: no draw in {_MAX_DRAWS} passed the cross-field rules")
