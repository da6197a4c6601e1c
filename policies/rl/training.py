"""Stable-Baselines3 training on ToolGrasp-v0: a residual on the BPNN's plan, or from scratch.

``train(RunConfig(...))`` runs one training run (what ``scripts/finetune_sb3.py`` and the
benchmark call). Modes: ``residual`` (BPNNResidualWrapper on fingertip mode), ``fingertip``
and ``joint`` (the same algorithm from scratch on the plain action modes, the baselines).
Every run writes, in ``config.out``: ``config.json`` (the run's configuration), ``monitor/``
(episode returns and success), ``eval/evaluations.npz`` (the evaluation callback on the eval
split, before the first step and every ``eval_every`` steps, each time on the same
presentations) and ``eval/models/`` (the model each evaluation judged), ``tb/``
(TensorBoard), ``checkpoints/`` (the model, its step count and an off-policy model's replay
buffer, written atomically every ``checkpoint_every`` steps), and at the end ``model.zip``
(the last model), ``best_model.zip`` (the evaluated model of the highest success on the eval
split, then of the highest mean return: :func:`best_evaluation`) and ``summary.json``.

Training again in the same folder resumes from the last checkpoint, and a larger ``steps``
extends a finished run. A resumed run keeps what the interrupted one logged: the monitor files
are appended to, and the evaluations up to the checkpoint's step stay in ``evaluations.npz``,
whose schedule (every ``eval_every`` steps) goes on where it was. Only the settings in
``RESUMABLE_SETTINGS`` may change between the two; any other difference is refused
(:class:`TrainingError`) with a message naming it.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

from hand_env.tasks import TASK_NAMES
from hand_env.tools.splits import SPLITS
from policies.benchmark.files import write_json
from policies.benchmark.provenance import provenance

__all__ = [
    "ALGOS",
    "MODES",
    "RESUMABLE_SETTINGS",
    "RunConfig",
    "TrainingError",
    "best_evaluation",
    "check_resumable",
    "configure_torch",
    "learning_curve",
    "make_env",
    "ppo_settings",
    "saved_run_config",
    "train",
    "zero_action_layer",
]

MODES = ("residual", "fingertip", "joint")
ALGOS = ("ppo", "sac")


class TrainingError(ValueError):
    """A training run that cannot start: bad settings, a missing or unreadable BPNN
    checkpoint, or a saved run in the folder that these settings cannot resume."""


@dataclass
class RunConfig:
    """One training run."""

    mode: str = "residual"
    """``residual``, ``fingertip`` or ``joint``."""
    algo: str = "ppo"
    """``ppo`` or ``sac``."""
    steps: int = 200_000
    """environment steps in total (all envs together)."""
    n_envs: int = 1
    """parallel envs (SubprocVecEnv when more than one)."""
    seed: int = 0
    """seed of the agent, the envs and the evaluations."""
    bpnn: str | None = None
    """BPNN checkpoint (residual mode)."""
    head: str | None = None
    """the BPNN's wrist head (residual mode on the table task; scripts/make_table_head.py)."""
    residual_scale: float = 0.2
    """residual scale in fingertip units."""
    log_std_init: float | None = None
    """initial log standard deviation of PPO's Gaussian actions; None: -2.5 in residual mode,
    SB3's 0 otherwise: the residual's exploration noise is drawn anew every step, and a wider
    one jitters the BPNN's grasps so much that the agent learns to grasp through its own
    noise while its deterministic policy decays (``docs/notes/measurements.md``)."""
    learning_rate: float | None = None
    """PPO's learning rate; None: 1e-4 in residual mode (fine-tuning a good policy), SB3's
    3e-4 otherwise."""
    zero_last_layer: bool = False
    """start the actor's action layer at zero (PPO's mean, SAC's mean before its squashing),
    so that the untrained agent's deterministic action is 0: in residual mode the BPNN's
    action exactly (SB3's own initialisation gives small, nonzero residuals)."""
    gamma: float = 0.99
    """the discount (SB3's default)."""
    normalize_reward: bool = False
    """scale the training rewards by a running estimate of the discounted return's spread
    (SB3's ``VecNormalize`` on rewards only: the observations, the evaluations and the saved
    model are unchanged; its statistics are checkpointed with the model)."""
    critic_warmup_steps: int = 0
    """PPO: for this many first steps only the value function learns, the actor's
    parameters held (in residual mode the rollouts are then the BPNN's, with the residual's
    initial noise), so that the actor's first updates follow a critic that knows the base
    policy's returns."""
    residual_penalty: float = 0.0
    """residual mode: each training step's reward less this times the residual action's mean
    square (in [-1, 1] units), which keeps the agent near the BPNN unless moving off it pays;
    the evaluations are not penalized."""
    task: str = "use"
    """the env's task (:data:`hand_env.tasks.TASK_NAMES`: ``use`` or ``hold`` in
    ToolGrasp-v0, ``table`` in ToolGraspTable-v0, where residual mode acts on the BPNN's
    table policy in joint mode)."""
    env_id: str = ""
    """the registered id the agent trains in, of the same task (``ToolGraspTable-v1``);
    empty: ToolGraspTable-v0 for the table task, ToolGrasp-v0 for the others."""
    train_tools: str = "train"
    """the split the agent trains on."""
    eval_tools: str = "train"
    """the split the periodic evaluations use, and with them the choice of the model kept
    (``best_model.zip``): by default the training tools, on presentations of their own
    (seeds from ``seed + EVAL_SEED_OFFSET``), so that a split a benchmark reports never picks it."""
    eval_every: int = 10_000
    """evaluate on the eval split every this many steps (and before the first step)."""
    eval_episodes: int = 20
    """episodes per evaluation: the same presentations at every evaluation."""
    checkpoint_every: int = 20_000
    """write an atomic checkpoint every this many steps."""
    out: str = "runs/ppo_residual"
    """the run's folder (config, logs, evaluations, checkpoints, model)."""
    progress_bar: bool = True
    """show SB3's progress bar."""
    tensorboard: bool = True
    """write TensorBoard logs."""
    torch_threads: int = 1
    """torch threads of the learner (a 64 x 64 MLP runs fastest on one; the envs need the
    other cores)."""

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise TrainingError(f"RunConfig.mode = {self.mode!r}: expected one of {MODES}")
        if self.algo not in ALGOS:
            raise TrainingError(f"RunConfig.algo = {self.algo!r}: expected one of {ALGOS}")
        counts = ("steps", "n_envs", "eval_every", "eval_episodes", "checkpoint_every")
        for name in (*counts, "torch_threads"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise TrainingError(f"RunConfig.{name} = {value!r}: expected a positive integer")
        if self.task not in TASK_NAMES:
            raise TrainingError(f"RunConfig.task = {self.task!r}: expected one of {TASK_NAMES}")
        if self.env_id:
            from hand_env.registration import ENV_IDS

            fixed = ENV_IDS.get(self.env_id, {}).get("task", "use")
            table_ids = [i for i, k in ENV_IDS.items() if k.get("task") == "table"]
            if self.env_id not in ENV_IDS or (fixed == "table") != (self.task == "table"):
                raise TrainingError(
                    f"RunConfig.env_id = {self.env_id!r} with task = {self.task!r}: expected "
                    f"one of {table_ids} for the table task, ToolGrasp-v0 or ToolGraspHold-v0 "
                    "for the others"
                )
        for name in ("train_tools", "eval_tools"):
            if getattr(self, name) not in SPLITS:
                raise TrainingError(
                    f"RunConfig.{name} = {getattr(self, name)!r}: expected a split name, one "
                    f"of {SPLITS}"
                )
        if not (math.isfinite(self.residual_scale) and self.residual_scale > 0):
            raise TrainingError(
                f"RunConfig.residual_scale = {self.residual_scale!r}: expected a positive number"
            )
        if not (math.isfinite(self.gamma) and 0.0 < self.gamma <= 1.0):
            raise TrainingError(f"RunConfig.gamma = {self.gamma!r}: expected a number in (0, 1]")
        if not (math.isfinite(self.residual_penalty) and self.residual_penalty >= 0.0):
            raise TrainingError(
                f"RunConfig.residual_penalty = {self.residual_penalty!r}: expected a number >= 0"
            )
        if self.residual_penalty > 0 and self.mode != "residual":
            raise TrainingError(
                f"RunConfig.residual_penalty = {self.residual_penalty!r} with mode = "
                f"{self.mode!r}: the penalty is on a residual's size (mode = 'residual')"
            )
        warmup = self.critic_warmup_steps
        if isinstance(warmup, bool) or not isinstance(warmup, int) or warmup < 0:
            raise TrainingError(
                f"RunConfig.critic_warmup_steps = {warmup!r}: expected an integer >= 0"
            )
        if warmup and self.algo != "ppo":
            raise TrainingError(
                f"RunConfig.critic_warmup_steps = {warmup} with algo = {self.algo!r}: the "
                "warm-up holds PPO's actor (SAC's actor learns from its critic from the start)"
            )


RESUMABLE_SETTINGS = (
    "steps",
    "eval_every",
    "checkpoint_every",
    "out",
    "progress_bar",
    "tensorboard",
    "torch_threads",
)
"""RunConfig fields that may differ between a run and the command that resumes it."""


def check_resumable(saved: dict[str, Any], config: RunConfig, done_steps: int) -> None:
    """Refuse (:class:`TrainingError`) to resume a run of configuration ``saved`` that has trained
    ``done_steps`` steps with ``config``: every field outside ``RESUMABLE_SETTINGS`` must be
    equal, and ``config.steps`` must not be below both the saved run's ``steps`` and
    ``done_steps`` (PPO trains whole rollouts, so a run may end past its ``steps``)."""
    current = dataclasses.asdict(config)
    # a run saved before a field existed ran at that field's default
    defaults = {f.name: f.default for f in dataclasses.fields(RunConfig)}
    changed = [
        f"{key} {saved.get(key, defaults[key])!r} -> {value!r}"
        for key, value in current.items()
        if key not in RESUMABLE_SETTINGS and saved.get(key, defaults[key]) != value
    ]
    if changed:
        raise TrainingError(
            f"{config.out} holds a run with other settings ({'; '.join(changed)}); "
            f"resuming may change only {', '.join(RESUMABLE_SETTINGS)}: choose another output "
            "folder for a new run"
        )
    planned = int(saved.get("steps", done_steps))
    if config.steps < min(planned, done_steps):
        raise TrainingError(
            f"{config.out} holds a run of {planned} steps ({done_steps} trained), more than "
            f"the {config.steps} steps asked for: choose another output folder for a shorter "
            "run, or more steps to extend this one"
        )


def saved_run_config(folder: str | os.PathLike[str]) -> dict[str, Any] | None:
    """The configuration a run in ``folder`` was started with (its ``config.json``, as
    :func:`train` writes it), or None when there is none."""
    path = Path(folder) / "config.json"
    return json.loads(path.read_text()) if path.is_file() else None


EVAL_SEED_OFFSET = 10_000
"""A run's eval env is seeded ``seed + EVAL_SEED_OFFSET`` (its training envs ``seed + rank``),
so that its presentations are never the training episodes'."""


def _next_multiple(steps: int, every: int) -> int:
    """The first multiple of ``every`` above ``steps``: when a step schedule fires next."""
    return (steps // every + 1) * every


def configure_torch(threads: int) -> None:
    """Learner-side torch settings: ``threads`` CPU threads, and no argument validation in
    torch.distributions (SB3 builds a distribution every step; the checks cost more than
    the 64 x 64 policy's forward pass and never fire on its own outputs)."""
    import torch

    torch.set_num_threads(threads)
    torch.distributions.Distribution.set_default_validate_args(False)


def ppo_settings(n_envs: int) -> dict[str, Any]:
    """PPO's settings here (SB3 defaults otherwise): 1024 steps per rollout over all envs,
    minibatches of 128, 5 epochs."""
    return {"n_steps": max(64, 1024 // n_envs), "batch_size": 128, "n_epochs": 5}


def make_env(
    config: RunConfig,
    tools: str,
    rank: int,
    monitor_dir: Path | None,
    append: bool = False,
    training: bool = False,
) -> Callable[[], gym.Env]:
    """A thunk building one env: ToolGrasp-v0 -> Monitor -> (residual wrapper) -> (with
    ``training``, the residual's penalty). The monitor writes
    ``monitor_dir/env{rank}.monitor.csv`` (appending with ``append``)."""

    def thunk() -> gym.Env:
        from stable_baselines3.common.monitor import Monitor

        import hand_env  # noqa: F401  (a fresh subprocess registers the env here)
        from policies.rl.residual import BPNNResidualWrapper, ResidualPenalty

        table = config.task == "table"
        # the table residual acts on the BPNN's table policy, which commands joint targets
        joint = config.mode == "joint" or (table and config.mode == "residual")
        action_mode = "joint" if joint else "fingertip"
        env_id = config.env_id or ("ToolGraspTable-v0" if table else "ToolGrasp-v0")
        env = gym.make(env_id, tools=tools, action_mode=action_mode, task=config.task)
        if monitor_dir is not None:
            monitor_dir.mkdir(parents=True, exist_ok=True)
        filename = str(monitor_dir / f"env{rank}") if monitor_dir is not None else None
        env = Monitor(env, filename, info_keywords=("is_success",), override_existing=not append)
        if config.mode == "residual":
            from policies.registry import PolicySpec, residual_base

            spec = PolicySpec(
                "bpnn+ppo",
                bpnn=str(config.bpnn),
                head=str(config.head or ""),
                task=config.task,
                residual_scale=config.residual_scale,
            )
            env = BPNNResidualWrapper(env, residual_base(spec, env), config.residual_scale)
            if training and config.residual_penalty > 0:
                env = ResidualPenalty(env, config.residual_penalty)
        env.reset(seed=config.seed + rank)
        return env

    return thunk


class ResumableEvaluation(EvalCallback):
    """SB3's EvalCallback on a schedule of steps, not calls: it evaluates before a new run's
    first step and each time the step count reaches a multiple of ``every`` (so a resumed run
    evaluates where the interrupted one would have), each time on the same presentations
    (the eval env reseeded with ``seed``), so that two evaluations differ by the model alone.
    It saves each evaluated model to ``folder/models/<steps>.zip``, then writes
    ``folder/evaluations.npz``, both atomically. It starts from the evaluations in that file
    up to ``resume_at`` steps (those of the run it resumes; None for a new run)."""

    def __init__(
        self,
        eval_env: Any,
        every: int,
        episodes: int,
        folder: Path,
        resume_at: int | None,
        seed: int = 0,
    ) -> None:
        super().__init__(
            eval_env,
            n_eval_episodes=episodes,
            eval_freq=1,  # every call that _on_step lets through evaluates
            log_path=str(folder),
            best_model_save_path=None,
            deterministic=True,
            verbose=0,
        )
        self.every = every
        self.eval_seed = seed
        self.models = folder / "models"
        self.path = folder / "evaluations.npz"
        self.log_path = str(folder / "evaluations.tmp")
        self._written = Path(self.log_path + ".npz")  # np.savez appends .npz
        self._next_evaluation = every
        if resume_at is not None and self.path.is_file():
            with np.load(self.path) as saved:
                keep = saved["timesteps"] <= resume_at
                self.evaluations_timesteps = saved["timesteps"][keep].tolist()
                self.evaluations_results = saved["results"][keep].tolist()
                self.evaluations_length = saved["ep_lengths"][keep].tolist()
                if "successes" in saved:
                    self.evaluations_successes = saved["successes"][keep].tolist()

    def _on_training_start(self) -> None:
        self._next_evaluation = _next_multiple(self.model.num_timesteps, self.every)
        if self.model.num_timesteps == 0 and 0 not in self.evaluations_timesteps:
            self._evaluate()  # the model before training: for a residual, the BPNN's plans

    def _on_step(self) -> bool:
        if self.num_timesteps < self._next_evaluation:
            return True
        self._next_evaluation = _next_multiple(self.num_timesteps, self.every)
        return self._evaluate()

    def _evaluate(self) -> bool:
        self.eval_env.seed(self.eval_seed)  # the same presentations at every evaluation
        self.models.mkdir(parents=True, exist_ok=True)
        tmp = self.models / "evaluated.tmp.zip"
        self.model.save(tmp)
        keep_going = super()._on_step()
        os.replace(tmp, self.models / f"{self.num_timesteps}.zip")
        if self._written.is_file():
            os.replace(self._written, self.path)
        return keep_going


def best_evaluation(run: str | os.PathLike[str]) -> tuple[Path, int, float]:
    """The evaluated model of a run with the highest success rate on its eval split, of
    equal rates the one of the highest mean return (SB3's own criterion for a best model),
    of equal both the earliest; as (its file, its step count, its success rate). Raises
    :class:`TrainingError` when the run has no evaluation with a saved model."""
    folder = Path(run) / "eval"
    path = folder / "evaluations.npz"
    saved: list[tuple[float, float, int]] = []
    if path.is_file():
        with np.load(path) as data:
            if "successes" in data:
                success, returns = data["successes"].mean(axis=1), data["results"].mean(axis=1)
                for k, step in enumerate(data["timesteps"].tolist()):
                    if (folder / "models" / f"{step}.zip").is_file():
                        saved.append((float(success[k]), float(returns[k]), -step))
    if not saved:
        raise TrainingError(
            f"{run} has no evaluated model in {folder / 'models'} (a run trained before "
            "models were kept at each evaluation): train it again in a new folder"
        )
    rate, _, negative_step = max(saved)
    return folder / "models" / f"{-negative_step}.zip", -negative_step, rate


class AtomicCheckpoint:
    """Saves the model to ``folder/latest.zip`` atomically (``every``: the steps between
    saves, for :class:`Checkpointing`). An off-policy model's replay buffer goes beside it,
    ``latest_replay_buffer.pkl``, so that a resumed SAC run keeps its experience, and so do
    the reward normalizer's statistics, ``latest_vecnormalize.pkl``."""

    def __init__(self, folder: Path, every: int) -> None:
        self.folder, self.every = folder, every
        self.model_path = folder / "latest.zip"
        self.buffer_path = folder / "latest_replay_buffer.pkl"
        self.normalizer_path = folder / "latest_vecnormalize.pkl"
        folder.mkdir(parents=True, exist_ok=True)

    def save(self, model: Any) -> None:
        if getattr(model, "replay_buffer", None) is not None:
            tmp_buffer = self.folder / "latest_replay_buffer.tmp.pkl"
            model.save_replay_buffer(tmp_buffer)
            os.replace(tmp_buffer, self.buffer_path)
        normalizer = model.get_vec_normalize_env()
        if normalizer is not None:
            tmp_stats = self.folder / "latest_vecnormalize.tmp.pkl"
            normalizer.save(str(tmp_stats))
            os.replace(tmp_stats, self.normalizer_path)
        tmp = self.folder / "latest.tmp.zip"
        model.save(tmp)
        os.replace(tmp, self.model_path)
        write_json(self.folder / "latest.json", {"num_timesteps": int(model.num_timesteps)})

    def restore_replay_buffer(self, model: Any) -> None:
        """Load the saved replay buffer into an off-policy ``model`` (if one was saved)."""
        if getattr(model, "replay_buffer", None) is not None and self.buffer_path.is_file():
            model.load_replay_buffer(self.buffer_path)
            print(f"replay buffer: {model.replay_buffer.size()} transitions restored")


class Checkpointing(BaseCallback):
    """Saves the model through ``checkpoints`` each time the step count reaches a multiple
    of ``checkpoints.every`` (counted from step 0, so a resumed run keeps the schedule)."""

    def __init__(self, checkpoints: AtomicCheckpoint) -> None:
        super().__init__()
        self.checkpoints = checkpoints
        self._next_save = checkpoints.every

    def _on_training_start(self) -> None:
        self._next_save = _next_multiple(self.model.num_timesteps, self.checkpoints.every)

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next_save:
            self._next_save = _next_multiple(self.num_timesteps, self.checkpoints.every)
            self.checkpoints.save(self.model)
        return True


def zero_action_layer(model: Any) -> None:
    """Set the last layer of ``model``'s actor (PPO's ``action_net``, SAC's ``actor.mu``) to
    zero, weights and bias: its deterministic action is then 0 for every observation."""
    import torch

    policy = model.policy
    layer = policy.action_net if hasattr(policy, "action_net") else policy.actor.mu
    with torch.no_grad():
        layer.weight.zero_()
        layer.bias.zero_()


class CriticWarmup(BaseCallback):
    """Holds a PPO actor's parameters (its hidden layers, its action layer, its log standard
    deviation) for the updates of the rollouts that end within the first ``steps`` steps:
    those update the value function alone."""

    def __init__(self, steps: int) -> None:
        super().__init__()
        self.steps = steps

    def _actor_parameters(self) -> list[Any]:
        policy: Any = self.model.policy
        held = [*policy.mlp_extractor.policy_net.parameters(), *policy.action_net.parameters()]
        log_std = getattr(policy, "log_std", None)
        return held + ([log_std] if log_std is not None else [])

    def _on_rollout_end(self) -> None:
        if self.steps:
            learning = self.num_timesteps > self.steps
            for parameter in self._actor_parameters():
                parameter.requires_grad_(learning)

    def _on_training_end(self) -> None:
        if self.steps:
            for parameter in self._actor_parameters():
                parameter.requires_grad_(True)

    def _on_step(self) -> bool:
        return True


def train(config: RunConfig) -> dict[str, Any]:
    """Run (or resume) one training run; returns its summary (``steps``, ``seconds``,
    ``steps_per_s`` of this call's training). Raises :class:`TrainingError` before any env
    starts when the BPNN checkpoint is unreadable or the folder holds a run these settings
    cannot resume."""
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import CallbackList
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    if config.mode == "residual":
        from policies.bpnn.network import BPNNError, BPNNPolicy

        if not config.bpnn:
            raise TrainingError(
                "residual mode needs a BPNN checkpoint (RunConfig.bpnn, --bpnn; "
                "scripts/train_bpnn.py writes one)"
            )
        try:
            BPNNPolicy.load(config.bpnn)  # refused here, not inside an env worker
        except BPNNError as err:
            raise TrainingError(f"bpnn (--bpnn): {err}") from None
        if config.task == "table":
            from policies.bpnn.table import HeadError, WristHead

            if not config.head:
                raise TrainingError(
                    "residual mode on the table task needs the BPNN's wrist head "
                    "(RunConfig.head, --head; scripts/make_table_head.py writes one)"
                )
            try:
                WristHead.load(config.head)
            except HeadError as err:
                raise TrainingError(f"head (--head): {err}") from None
    out = Path(config.out)
    latest = out / "checkpoints" / "latest.zip"
    resuming = latest.is_file()
    if resuming:
        saved = saved_run_config(out)
        if saved is None:
            raise TrainingError(
                f"{out} holds a checkpoint but no config.json to check these settings "
                "against: choose another output folder, or delete its checkpoints/"
            )
        # the step count saved with the checkpoint: settings are checked before any env starts
        count = out / "checkpoints" / "latest.json"
        done = int(json.loads(count.read_text())["num_timesteps"]) if count.is_file() else 0
        check_resumable(saved, config, done)
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "config.json", dataclasses.asdict(config))
    configure_torch(config.torch_threads)

    thunks = [
        make_env(config, config.train_tools, i, out / "monitor", append=resuming, training=True)
        for i in range(config.n_envs)
    ]
    venv: Any = SubprocVecEnv(thunks) if config.n_envs > 1 else DummyVecEnv(thunks)
    eval_env: Any = DummyVecEnv([make_env(config, config.eval_tools, EVAL_SEED_OFFSET, None)])
    algo: type[PPO] | type[SAC] = PPO if config.algo == "ppo" else SAC
    checkpoints = AtomicCheckpoint(out / "checkpoints", config.checkpoint_every)
    if config.normalize_reward:
        from stable_baselines3.common.vec_env import VecNormalize

        if resuming and checkpoints.normalizer_path.is_file():
            venv = VecNormalize.load(str(checkpoints.normalizer_path), venv)
        else:
            venv = VecNormalize(venv, norm_obs=False, norm_reward=True, gamma=config.gamma)
        # the evaluations see the env's own rewards
        eval_env = VecNormalize(eval_env, norm_obs=False, norm_reward=False, training=False)
    tb = str(out / "tb") if config.tensorboard else None
    if resuming:
        model = algo.load(latest, env=venv, device="cpu", tensorboard_log=tb)
        checkpoints.restore_replay_buffer(model)
        print(f"resuming from {latest} at step {model.num_timesteps}")
    else:
        kwargs: dict[str, Any] = {
            "seed": config.seed,
            "device": "cpu",
            "tensorboard_log": tb,
            "gamma": config.gamma,
        }
        if config.algo == "ppo":
            kwargs.update(ppo_settings(config.n_envs))
            residual = config.mode == "residual"
            log_std = config.log_std_init
            if log_std is None:
                log_std = -2.5 if residual else 0.0
            kwargs["policy_kwargs"] = {"log_std_init": log_std}
            rate = config.learning_rate
            kwargs["learning_rate"] = rate if rate is not None else (1e-4 if residual else 3e-4)
        else:  # SAC: a buffer no larger than the run (SB3's default of 1M preallocates ~1 GB)
            kwargs["buffer_size"] = min(1_000_000, config.steps)
        model = algo("MlpPolicy", venv, verbose=0, **kwargs)
        if config.zero_last_layer:
            zero_action_layer(model)

    evaluation = ResumableEvaluation(
        eval_env,
        config.eval_every,
        config.eval_episodes,
        out / "eval",
        resume_at=model.num_timesteps if resuming else None,
        seed=config.seed + EVAL_SEED_OFFSET,
    )
    remaining = config.steps - model.num_timesteps
    t0 = time.perf_counter()
    if remaining > 0:
        model.learn(
            total_timesteps=remaining,
            callback=CallbackList(
                [evaluation, Checkpointing(checkpoints), CriticWarmup(config.critic_warmup_steps)]
            ),
            reset_num_timesteps=False,
            progress_bar=config.progress_bar,
            tb_log_name=f"{config.algo}_{config.mode}",
        )
    seconds = time.perf_counter() - t0
    checkpoints.save(model)
    final = out / "model.tmp.zip"
    model.save(final)
    os.replace(final, out / "model.zip")
    venv.close()
    eval_env.close()
    best, best_step, best_rate = best_evaluation(out)
    chosen = out / "best_model.tmp.zip"
    shutil.copyfile(best, chosen)
    os.replace(chosen, out / "best_model.zip")
    summary = {
        "steps": int(model.num_timesteps),
        "seconds": seconds,
        "steps_per_s": max(0, remaining) / seconds if seconds > 0 and remaining > 0 else None,
        "best_model": {"steps": best_step, "eval_success": best_rate},
    }
    write_json(out / "summary.json", summary | {"provenance": provenance({"seed": config.seed})})
    return summary


def learning_curve(run: str | os.PathLike[str]) -> tuple[np.ndarray, np.ndarray]:
    """(steps, success rate) of a run's evaluations on the eval split (empty before the first
    evaluation)."""
    path = Path(run) / "eval" / "evaluations.npz"
    if not path.is_file():
        return np.zeros(0), np.zeros(0)
    with np.load(path) as data:
        steps = data["timesteps"]
        success = data["successes"].mean(axis=1) if "successes" in data else np.zeros(len(steps))
    return steps, success
