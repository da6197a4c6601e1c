"""The tools an env draws its episodes from."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hand_env.tasks import TaskConfigError
from hand_env.tools.base import ToolSpec, compiled_tool
from hand_env.tools.splits import SPLITS, tool_split

__all__ = ["ToolPool"]


class ToolPool:
    """``EnvConfig.tools`` resolved to a list of tools, each compiled once (its small model,
    its envelope: about 1 ms per tool, so that a reset only copies numbers into a world), and
    the draw of an episode's tool, from the pool or from a split a reset names.

    Args:
        tools: a split name, a ToolSpec or a non-empty list of ToolSpec.
    """

    def __init__(self, tools: object) -> None:
        self.tools = _resolve(tools)
        for tool in self.tools:
            compiled_tool(tool)
            tool.features()
        self._splits: dict[str, list[ToolSpec]] = {}

    def pick(self, choice: object, rng: np.random.Generator) -> ToolSpec:
        """The episode's tool for ``options["tool"]`` (``choice``): None draws from the
        pool, a split name from that split, a ToolSpec is taken as it is."""
        if choice is None:
            pool = self.tools
        elif isinstance(choice, ToolSpec):
            return choice
        elif isinstance(choice, str) and choice in SPLITS:
            if choice not in self._splits:
                self._splits[choice] = tool_split(choice)
            pool = self._splits[choice]
        else:
            raise ValueError(
                f"options['tool'] = {choice!r}: expected a ToolSpec or a split name {SPLITS}"
            )
        return pool[int(rng.integers(len(pool)))]


def _resolve(tools: object) -> list[ToolSpec]:
    if isinstance(tools, str):
        if tools not in SPLITS:
            raise TaskConfigError(f"tools = {tools!r}: expected a split name {SPLITS}")
        return tool_split(tools)
    if isinstance(tools, ToolSpec):
        return [tools]
    if isinstance(tools, Sequence) and tools and all(isinstance(t, ToolSpec) for t in tools):
        return list(tools)
    raise TaskConfigError(
        f"tools = {tools!r}: expected a split name {SPLITS}, a ToolSpec or a non-empty "
        "list of ToolSpec"
    )
