"""The tool space: every tool the API accepts, as corners of the bounds or uniform samples.

Each tool class declares the range of its numeric fields (``BOUNDS``), the values of its other
fields (``CHOICES``) and cross-field rules (``_check``). :func:`bound_corners` lists every
corner of that box that the rules accept; :func:`sample_tool` draws uniformly inside it, drawing
again where a rule refuses. The stability tests and ``scripts/soak.py`` run episodes on both.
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
    bounds = cls.all_bounds()
    names = list(bounds) + list(cls.CHOICES)
    values = [bounds[n] for n in bounds] + [cls.CHOICES[n] for n in cls.CHOICES]
    for combo in itertools.product(*values):
        kwargs: dict[str, Any] = dict(zip(names, combo, strict=True))
        try:
            yield cls(**kwargs)
        except ToolSpecError:
            continue


def sample_tool(cls: type[ToolSpec], rng: np.random.Generator) -> ToolSpec:
    """A tool of ``cls`` drawn uniformly from its bounds and choices (redrawn where a
    cross-field rule refuses the draw)."""
    bounds = cls.all_bounds()
    for _ in range(_MAX_DRAWS):
        kwargs: dict[str, Any] = {n: float(rng.uniform(lo, hi)) for n, (lo, hi) in bounds.items()}
        kwargs.update({n: str(rng.choice(c)) for n, c in cls.CHOICES.items()})
        try:
            return cls(**kwargs)
        except ToolSpecError:
            continue
    raise ToolSpecError(f"{cls.__name__}: no draw in {_MAX_DRAWS} passed the cross-field rules")
