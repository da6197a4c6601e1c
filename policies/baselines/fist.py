"""The scripted baseline: close every finger, then hold.

It ignores the tool: from the first step it commands every flexion joint to its upper limit,
every finger abduction to the middle of its range, and the thumb to full opposition, and keeps
that command. Position servos stop at contact and squeeze with their force limits.
"""

from __future__ import annotations

import numpy as np

from policies.base import PolicyBase

__all__ = ["ScriptedClosePolicy", "closed_hand_action"]


def closed_hand_action(joint_names: tuple[str, ...]) -> np.ndarray:
    """(21,) normalized joint action of the closed hand for ``env.unwrapped.joint_names``:
    +1 (upper limit) for every flexion and the thumb's opposition, 0 (mid-range) for the
    abductions of the fingers and of the thumb's MCP."""
    spread = [n.endswith("_abd") and "cmc" not in n for n in joint_names]
    return np.where(spread, 0.0, 1.0).astype(np.float32)


class ScriptedClosePolicy(PolicyBase):
    """Close all fingers and hold, with an SB3-like ``predict``."""

    def __init__(self, joint_names: tuple[str, ...]) -> None:
        self.action = closed_hand_action(joint_names)

    def compute_action(self, observation: np.ndarray, first: bool) -> np.ndarray:
        """The closed-hand action for one observation (shape (82,)) or a batch (n, 82)."""
        if observation.ndim == 1:
            return self.action.copy()
        return np.tile(self.action, (observation.shape[0], 1))
