"""The paper's back-propagation network, its training rule, and BPNNPolicy.

Two networks of the paper's shape (3 inputs, one hidden layer of log-sigmoid nodes, linear
outputs), trained by the same rule:

- the *membership* network, 3 -> 10 -> 18: the grades of membership of the 17 gesture classes
  and the open/closed state (the paper's 16 outputs for its 15 classes, and two for the use
  task's carried gun and switched-on flashlight; targets one-hot and the open state);
- the *fingertip* network, 3 -> 10 -> 15: the five fingertip positions relative to the wrist,
  expressed in the env's fingertip-action units (each coordinate normalized to its finger's
  workspace box, so +-1 spans the box; the paper does not give its output units, and these
  make the error threshold E < 0.01 mean "an RMS error of 10 % of the box half-size").

Two networks rather than one with 31 outputs: each is exactly the paper's shape, and a
classification head does not compete with a regression head for the ten hidden nodes.

Inputs (type 1-3, open state 0-1, envelope radius in m) are scaled to [-1, 1] with the
training set's minimum and maximum (as MATLAB's mapminmax), stored in the checkpoint.

Training (``optimizer="gdx"``, as MATLAB's traingdx): full-batch gradient descent with
momentum 0.8 and an adaptive learning rate: a step whose error grows by more than 4 % is
rejected and the rate cut by 0.7; a step that lowers the error raises the rate by 1.05. The
error E is the mean squared error over the outputs. Converged when E < 0.01 on 5 consecutive
iterations; failed after 5000. ``optimizer="adam"`` trains with Adam for comparison, judged
by the same rule.

The paper's robustness rules are reported by :meth:`BPNNPolicy.plan`: a largest membership
below 0.6 means the tool belongs to no style (``verdict="no style"``); several equal maxima
(within 0.01) mean the judgement is wrong (``verdict="ambiguous"``). Beside them, and not
from the paper, the plan says whether the features lie inside the ranges of the training
tools of the same style (``in_training_range``): outside, the log-sigmoid memberships
saturate with confidence and the 0.6 rule flags few of the wrong judgements.
"""

from __future__ import annotations

import dataclasses
import os
import pickle
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from hand_env.control.controllers import ActionCodec
from hand_env.sim.hand import FINGERS
from hand_env.sim.observation import features_from_observation
from hand_env.tasks import OBSERVATION_STRUCTURE
from policies.base import PolicyBase
from policies.planner.gestures import GESTURES, OPEN_THRESHOLD

__all__ = [
    "BPNN",
    "BPNNError",
    "BPNNPlan",
    "BPNNPolicy",
    "CHECKPOINT_FORMAT",
    "TrainConfig",
    "TrainResult",
    "train_network",
]

CHECKPOINT_FORMAT = ("toolgrasp-bpnn", 3)  # 2: per-style training ranges; 3: 17 gestures
RANGE_MARGIN = 0.05
"""Features within this fraction of a training range beyond its ends count as inside it."""
NO_STYLE_THRESHOLD = 0.6
TIE_TOLERANCE = 0.01
N_GESTURES = len(GESTURES)
N_MEMBERSHIP = N_GESTURES + 1  # the gestures + the open/closed state
N_FINGERTIP = 3 * len(FINGERS)


class BPNNError(ValueError):
    """A checkpoint or dataset the BPNN cannot use, or a training that failed."""


class BPNN(torch.nn.Module):
    """inputs -> hidden log-sigmoid nodes -> linear outputs."""

    def __init__(self, n_in: int, hidden: int, n_out: int) -> None:
        super().__init__()
        self.hidden = torch.nn.Linear(n_in, hidden)
        self.output = torch.nn.Linear(hidden, n_out)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.output(torch.sigmoid(self.hidden(x)))


@dataclass(frozen=True)
class TrainConfig:
    """Training settings (defaults: the paper's and MATLAB traingdx's).

    Attributes:
        hidden: hidden nodes (the paper: 10).
        max_iters: iterations before the training counts as failed (5000).
        goal: error threshold E (the paper's 0.01), to be met on ``goal_streak`` consecutive
            iterations, of the membership network.
        fingertip_goal: the same threshold for the fingertip network (0.002). The paper does
            not say in what units its E is; in ours (each output in its finger's workspace
            box, [-1, 1], boxes 60-150 mm wide) E < 0.01 stops the fingertip network at
            about 6 mm RMS on the knowledge base, where grasps miss; E < 0.002 is about
            2.5 mm. ``fingertip_goal=0.01`` is the paper's threshold for both.
        goal_streak: consecutive iterations below the goal that count as converged (the
            paper's 5).
        lr: initial learning rate.
        momentum: the momentum constant (the paper's 0.8).
        lr_inc, lr_dec, max_perf_inc: the adaptive-rate constants of traingdx.
        optimizer: ``gdx`` (the paper's rule) or ``adam``.
        seed: weight initialization.
    """

    hidden: int = 10
    max_iters: int = 5000
    goal: float = 0.01
    fingertip_goal: float = 0.002
    goal_streak: int = 5
    lr: float = 0.01
    momentum: float = 0.8
    lr_inc: float = 1.05
    lr_dec: float = 0.7
    max_perf_inc: float = 1.04
    optimizer: str = "gdx"
    seed: int = 0

    def __post_init__(self) -> None:
        if self.optimizer not in ("gdx", "adam"):
            raise BPNNError(f"optimizer = {self.optimizer!r}: expected 'gdx' or 'adam'")
        if self.hidden < 1 or self.max_iters < 1 or self.goal_streak < 1:
            raise BPNNError("hidden, max_iters and goal_streak must be positive integers")
        if not (0 <= self.momentum < 1 and self.lr > 0 and self.goal > 0):
            raise BPNNError(
                f"momentum = {self.momentum!r} (expected [0, 1)), lr = {self.lr!r} and "
                f"goal = {self.goal!r} (expected > 0)"
            )
        if not self.fingertip_goal > 0:
            raise BPNNError(f"fingertip_goal = {self.fingertip_goal!r}: expected > 0")


@dataclass
class TrainResult:
    """How one network's training went."""

    converged: bool
    iterations: int
    error: float  # E at the end
    seconds: float
    history: list[float] = field(default_factory=list)  # E after every iteration


def train_network(
    net: BPNN, inputs: torch.Tensor, targets: torch.Tensor, config: TrainConfig
) -> TrainResult:
    """Train ``net`` in place on the full batch by the paper's rule (or Adam)."""
    t0 = time.perf_counter()
    params = list(net.parameters())
    history: list[float] = []
    streak = 0

    def error() -> torch.Tensor:
        return torch.mean((net(inputs) - targets) ** 2)

    if config.optimizer == "adam":
        opt = torch.optim.Adam(params, lr=config.lr * 2)
        for it in range(1, config.max_iters + 1):
            opt.zero_grad()
            loss = error()
            loss.backward()
            opt.step()
            with torch.no_grad():
                e = float(error())
            history.append(e)
            streak = streak + 1 if e < config.goal else 0
            if streak >= config.goal_streak:
                return TrainResult(True, it, e, time.perf_counter() - t0, history)
        return TrainResult(False, config.max_iters, history[-1], time.perf_counter() - t0, history)

    lr = config.lr
    velocity = [torch.zeros_like(p) for p in params]
    loss = error()
    grads = torch.autograd.grad(loss, params)
    e = float(loss.detach())
    for it in range(1, config.max_iters + 1):
        with torch.no_grad():
            saved = [p.detach().clone() for p in params]
            for p, v, g in zip(params, velocity, grads, strict=True):
                v.mul_(config.momentum).add_(g, alpha=-(1 - config.momentum) * lr)
                p.add_(v)
        new_loss = error()
        e_new = float(new_loss.detach())
        if e_new > e * config.max_perf_inc:
            # the error grew too much: reject the step, cut the rate, drop the momentum
            with torch.no_grad():
                for p, s in zip(params, saved, strict=True):
                    p.copy_(s)
                for v in velocity:
                    v.zero_()
            lr *= config.lr_dec
        else:
            if e_new < e:
                lr *= config.lr_inc
            e = e_new
            grads = torch.autograd.grad(new_loss, params)
        history.append(e)
        streak = streak + 1 if e < config.goal else 0
        if streak >= config.goal_streak:
            return TrainResult(True, it, e, time.perf_counter() - t0, history)
    return TrainResult(False, config.max_iters, e, time.perf_counter() - t0, history)


@dataclass(frozen=True)
class BPNNPlan:
    """The network's plan for one tool.

    Attributes:
        gesture: gesture number 1..17 (the largest membership).
        memberships: (17,) membership grades of the gestures.
        open_state: the last membership output, the open/closed state (0 closed .. 1 open).
        fingertips: (5, 3) fingertip targets (m, wrist frame), thumb first.
        verdict: ``ok``, ``no style`` (largest membership < 0.6) or ``ambiguous`` (several
            equal maxima).
        in_training_range: the open state and envelope radius lie inside the ranges of the
            training tools of the same style (``RANGE_MARGIN`` of slack); when False the
            network extrapolates, and its verdict is less to be trusted.
    """

    gesture: int
    memberships: np.ndarray
    open_state: float
    fingertips: np.ndarray
    verdict: str
    in_training_range: bool

    @property
    def is_open(self) -> bool:
        return self.open_state >= OPEN_THRESHOLD


@dataclass
class _Weights:
    """Both networks as numpy arrays, for fast inference."""

    w1: np.ndarray  # (3, 2h): both hidden layers side by side
    b1: np.ndarray  # (2h,)
    w2_m: np.ndarray  # (h, 18)
    b2_m: np.ndarray
    w2_f: np.ndarray  # (h, 15)
    b2_f: np.ndarray
    hidden: int


class BPNNPolicy(PolicyBase):
    """The two networks with their input scaling and output layout.

    Build with :meth:`fit` or :meth:`load`. ``plan`` maps tool features to a
    :class:`BPNNPlan`; ``predict`` maps ToolGrasp-v0 observations to fingertip-mode actions,
    batched, as SB3 policies do.
    """

    def __init__(
        self,
        membership: BPNN,
        fingertip: BPNN,
        input_low: np.ndarray,
        input_high: np.ndarray,
        style_ranges: np.ndarray,
        training: dict[str, Any] | None = None,
    ) -> None:
        """``style_ranges``: (3, 2, 3) per style (type 1-3), the low and high training
        features (:meth:`style_ranges_of`). Fingertip outputs are in the units of the hand's
        :class:`~hand_env.control.controllers.ActionCodec` (the env's fingertip action)."""
        self.membership = membership.double().eval()
        self.fingertip = fingertip.double().eval()
        self.input_low = np.asarray(input_low, dtype=np.float64)
        self.input_high = np.asarray(input_high, dtype=np.float64)
        self.codec = ActionCodec.for_hand()
        self.observation_structure: Mapping[str, slice] = OBSERVATION_STRUCTURE
        """The layout of the observations :meth:`predict` reads (the in-hand tasks')."""
        self.training = training or {}
        self.style_ranges = np.asarray(style_ranges, dtype=np.float64)
        if self.style_ranges.shape != (3, 2, 3):
            raise BPNNError(f"style_ranges of shape {self.style_ranges.shape}: expected (3, 2, 3)")
        self.sync_weights()

    # -- data preparation -------------------------------------------------------------------

    def scale_inputs(self, features: np.ndarray) -> np.ndarray:
        span = np.where(self.input_high > self.input_low, self.input_high - self.input_low, 1.0)
        return 2.0 * (np.asarray(features, dtype=np.float64) - self.input_low) / span - 1.0

    def tips_to_units(self, fingertips: np.ndarray) -> np.ndarray:
        """(n, 5, 3) metres -> (n, 15) workspace-box units (the env's fingertip action)."""
        tips = np.asarray(fingertips, dtype=np.float64).reshape(-1, len(FINGERS), 3)
        return self.codec.targets_to_units(tips)

    def units_to_tips(self, units: np.ndarray) -> np.ndarray:
        """(n, 15) workspace-box units -> (n, 5, 3) metres (wrist frame)."""
        return self.codec.units_to_targets(np.asarray(units).reshape(-1, N_FINGERTIP))

    @staticmethod
    def style_ranges_of(features: np.ndarray) -> np.ndarray:
        """(3, 2, 3) the low and high features of each style among (n, 3) features; a style
        without samples gets an empty range (low > high), so every tool of it is outside."""
        f = np.asarray(features, dtype=np.float64)
        out = np.empty((3, 2, 3))
        for s in range(3):
            rows = f[np.round(f[:, 0]) == s + 1]
            if len(rows):
                out[s] = rows.min(axis=0), rows.max(axis=0)
            else:
                out[s, 0], out[s, 1] = np.inf, -np.inf
        return out

    def in_training_range(self, features: np.ndarray) -> np.ndarray:
        """(n,) bool: each tool's features inside its style's training ranges (see
        :class:`BPNNPlan`)."""
        f = np.asarray(features, dtype=np.float64).reshape(-1, 3)
        # the type column is checked too, so a type that is not 1, 2 or 3 comes out outside
        style = np.clip(np.round(f[:, 0]).astype(int), 1, 3) - 1
        low, high = self.style_ranges[style, 0], self.style_ranges[style, 1]
        slack = RANGE_MARGIN * np.maximum(high - low, 0.0) + 1e-9
        return np.asarray(np.all((f >= low - slack) & (f <= high + slack), axis=1))

    @staticmethod
    def membership_targets(gestures: np.ndarray, open_states: np.ndarray) -> np.ndarray:
        """(n, 18): one-hot gestures (numbers 1..17) and the open state."""
        out = np.zeros((len(gestures), N_MEMBERSHIP))
        out[np.arange(len(gestures)), np.asarray(gestures) - 1] = 1.0
        out[:, -1] = open_states
        return out

    # -- training ---------------------------------------------------------------------------

    @classmethod
    def fit(
        cls,
        features: np.ndarray,
        gestures: np.ndarray,
        fingertips: np.ndarray,
        config: TrainConfig | None = None,
    ) -> tuple[BPNNPolicy, TrainResult, TrainResult]:
        """Train both networks on (n, 3) features, (n,) gesture numbers and (n, 5, 3)
        fingertips (m, wrist frame). Returns the policy and each network's result."""
        config = config or TrainConfig()
        features = np.asarray(features, dtype=np.float64)
        if features.ndim != 2 or features.shape[1] != 3 or len(features) < 2:
            raise BPNNError(f"features of shape {features.shape}: expected (n >= 2, 3)")
        if np.asarray(fingertips).shape != (len(features), len(FINGERS), 3):
            raise BPNNError(
                f"fingertips of shape {np.asarray(fingertips).shape}: expected "
                f"({len(features)}, 5, 3)"
            )
        torch.manual_seed(config.seed)
        membership = BPNN(3, config.hidden, N_MEMBERSHIP).double()
        fingertip = BPNN(3, config.hidden, N_FINGERTIP).double()
        policy = cls(
            membership,
            fingertip,
            features.min(axis=0),
            features.max(axis=0),
            cls.style_ranges_of(features),
        )
        x = torch.from_numpy(policy.scale_inputs(features))
        y_m = torch.from_numpy(policy.membership_targets(gestures, features[:, 1]))
        y_f = torch.from_numpy(policy.tips_to_units(fingertips))
        result_m = train_network(policy.membership, x, y_m, config)
        result_f = train_network(
            policy.fingertip, x, y_f, dataclasses.replace(config, goal=config.fingertip_goal)
        )
        policy.training = {
            "optimizer": config.optimizer,
            "goal": config.goal,
            "fingertip_goal": config.fingertip_goal,
            "hidden": config.hidden,
            "samples": len(features),
            "membership_iterations": result_m.iterations,
            "fingertip_iterations": result_f.iterations,
            "membership_error": result_m.error,
            "fingertip_error": result_f.error,
            "converged": result_m.converged and result_f.converged,
        }
        policy.sync_weights()
        return policy, result_m, result_f

    # -- inference ----------------------------------------------------------------------------

    def sync_weights(self) -> None:
        """Copy the networks' weights into the numpy arrays that inference runs on (done on
        construction and after training; call it after changing the torch weights in
        place)."""
        m, f = self.membership, self.fingertip
        with torch.no_grad():
            self._weights = _Weights(
                w1=np.concatenate([m.hidden.weight.numpy().T, f.hidden.weight.numpy().T], 1),
                b1=np.concatenate([m.hidden.bias.numpy(), f.hidden.bias.numpy()]),
                w2_m=m.output.weight.numpy().T.copy(),
                b2_m=m.output.bias.numpy().copy(),
                w2_f=f.output.weight.numpy().T.copy(),
                b2_f=f.output.bias.numpy().copy(),
                hidden=m.hidden.out_features,
            )

    def outputs(self, features: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Raw outputs for (n, 3) features: (n, 18) memberships + state, (n, 15) box units."""
        w = self._weights
        x = self.scale_inputs(features)
        h = 1.0 / (1.0 + np.exp(-(x @ w.w1 + w.b1)))
        k = w.hidden
        return h[..., :k] @ w.w2_m + w.b2_m, h[..., k:] @ w.w2_f + w.b2_f

    def plan(self, features: np.ndarray) -> BPNNPlan:
        """The plan for one tool's features ``[type, open state, envelope radius]``."""
        f = np.asarray(features, dtype=np.float64)
        if f.shape != (3,) or not np.all(np.isfinite(f)):
            raise BPNNError(f"features {features!r}: expected 3 finite numbers")
        m, units = self.outputs(f)
        grades = m[:N_GESTURES]
        best = int(np.argmax(grades))
        top = grades[best]
        if top < NO_STYLE_THRESHOLD:
            verdict = "no style"
        elif int(np.sum(grades >= top - TIE_TOLERANCE)) > 1:
            verdict = "ambiguous"
        else:
            verdict = "ok"
        return BPNNPlan(
            gesture=best + 1,
            memberships=grades.copy(),
            open_state=float(m[N_GESTURES]),
            fingertips=self.units_to_tips(units)[0],
            verdict=verdict,
            in_training_range=bool(self.in_training_range(f)[0]),
        )

    def verdicts(self, features: np.ndarray) -> np.ndarray:
        """(n,) verdict strings of the robustness rules, batched."""
        m, _ = self.outputs(np.asarray(features, dtype=np.float64).reshape(-1, 3))
        grades = m[:, :N_GESTURES]
        top = grades.max(axis=1, keepdims=True)
        ties = (grades >= top - TIE_TOLERANCE).sum(axis=1) > 1
        out = np.where(
            top[:, 0] < NO_STYLE_THRESHOLD, "no style", np.where(ties, "ambiguous", "ok")
        )
        return out

    def compute_action(self, observation: np.ndarray, first: bool) -> np.ndarray:
        """Fingertip-mode actions (float32, clipped to [-1, 1]) for one observation (82,) or
        a batch (n, 82)."""
        features = features_from_observation(observation, self.observation_structure)
        _, units = self.outputs(features)
        return np.clip(units, -1.0, 1.0).astype(np.float32)

    # -- checkpoints ----------------------------------------------------------------------------

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the checkpoint atomically."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        payload = {
            "format": CHECKPOINT_FORMAT[0],
            "version": CHECKPOINT_FORMAT[1],
            "hidden": self._weights.hidden,
            "membership": self.membership.state_dict(),
            "fingertip": self.fingertip.state_dict(),
            "input_low": torch.from_numpy(self.input_low),
            "input_high": torch.from_numpy(self.input_high),
            "workspace": torch.from_numpy(np.asarray(self.codec.workspace, dtype=np.float64)),
            "style_ranges": torch.from_numpy(self.style_ranges),
            "inputs": ["tool_type", "open_state", "envelope_radius"],
            "membership_outputs": [g.name for g in GESTURES] + ["open_state"],
            "fingertip_outputs": [f"{f}_{a}" for f in FINGERS for a in "xyz"],
            "fingertip_units": "normalized to the workspace box (-1 low, +1 high)",
            "training": {k: v for k, v in self.training.items()},
        }
        tmp = path.with_name(path.name + ".tmp")
        torch.save(payload, tmp)
        os.replace(tmp, path)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> BPNNPolicy:
        """Read a checkpoint (``torch.load(weights_only=True)``), checking what it holds."""
        path = Path(path)
        if not path.is_file():
            raise BPNNError(f"no BPNN checkpoint at {path}; train one with scripts/train_bpnn.py")
        try:
            payload = torch.load(path, weights_only=True, map_location="cpu")
        except Exception as err:  # truncated zip, bad pickle, not a torch file
            if isinstance(err, pickle.UnpicklingError):  # torch's text is advice on weights_only
                detail = "not a torch file, or one holding more than tensors and plain values"
            else:
                detail = (str(err).strip().splitlines() or [""])[0]
            raise BPNNError(
                f"{path} is not a readable BPNN checkpoint (corrupt or truncated?): "
                f"{type(err).__name__}: {detail}"
            ) from err
        if not isinstance(payload, dict) or payload.get("format") != CHECKPOINT_FORMAT[0]:
            raise BPNNError(f"{path} is not a ToolGrasp BPNN checkpoint")
        if payload.get("version") != CHECKPOINT_FORMAT[1]:
            raise BPNNError(
                f"{path} has checkpoint version {payload.get('version')!r}; this ToolGrasp "
                f"reads version {CHECKPOINT_FORMAT[1]} (train it again with "
                "scripts/train_bpnn.py)"
            )
        needed = [
            "hidden",
            "membership",
            "fingertip",
            "input_low",
            "input_high",
            "style_ranges",
            "workspace",
        ]
        missing = [k for k in needed if k not in payload]
        if missing:
            raise BPNNError(f"{path} lacks {missing}: an incomplete BPNN checkpoint")
        if payload.get("membership_outputs") != [g.name for g in GESTURES] + ["open_state"]:
            raise BPNNError(f"{path} was trained for other gesture classes than this ToolGrasp's")
        hidden = int(payload["hidden"])
        membership = BPNN(3, hidden, N_MEMBERSHIP).double()
        fingertip = BPNN(3, hidden, N_FINGERTIP).double()
        try:
            membership.load_state_dict(payload["membership"])
            fingertip.load_state_dict(payload["fingertip"])
        except (RuntimeError, KeyError) as err:
            raise BPNNError(f"{path} holds weights of another shape: {err}") from err
        try:
            ActionCodec.for_hand().check_workspace(payload["workspace"].numpy(), str(path))
        except ValueError as err:
            raise BPNNError(str(err)) from err
        return cls(
            membership,
            fingertip,
            payload["input_low"].numpy(),
            payload["input_high"].numpy(),
            payload["style_ranges"].numpy(),
            dict(payload.get("training", {})),
        )
