"""The benchmark's stages, each a function: the knowledge base, the networks, the table's
wrist head, the RL agents, the evaluation and the written results.

:func:`run_benchmark` runs them in order for a :class:`BenchmarkConfig` on an executor
(``scripts/benchmark.py`` is its command line). Each stage builds only what is missing where
the config says so (the knowledge base is resumable; ``use_saved`` keeps trained agents and a
head), and a stage that cannot go on raises :class:`BenchmarkError` naming what to do.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from hand_env import tool_split
from hand_env.registration import HOLD_ENV_ID, id_keywords
from policies.benchmark.evaluation import EpisodeResult, mean_over_groups, summarise
from policies.benchmark.executors import Executor, LocalExecutor
from policies.benchmark.jobs import evaluation_part, no_setup, run_timed_evaluation, train_run
from policies.benchmark.plan import BenchmarkConfig, BenchmarkError, EnvPlan, Trained, env_plans
from policies.benchmark.progress import JobEstimate, Progress, each_kind_first
from policies.benchmark.provenance import git_state, provenance
from policies.benchmark.results import summarise_run, write_results
from policies.bpnn.network import BPNNPolicy, TrainConfig
from policies.bpnn.table import HeadError, WristHead, build_head, head_source
from policies.planner.knowledge_base import GraspDataset, build_dataset, describe
from policies.registry import PolicySpec
from policies.rl.training import (
    RunConfig,
    TrainingError,
    saved_run_config,
)

__all__ = [
    "PLANNER_PART_TOOLS",
    "BenchmarkConfig",
    "BenchmarkError",
    "Stages",
    "build_knowledge_base",
    "build_wrist_head",
    "evaluate_policies",
    "run_benchmark",
    "train_agents",
    "train_networks",
]

PLANNER_PART_TOOLS = {"use": 20, "hold": 20, "table": 10}
"""Tools per evaluation job of the live planners, by task (about a minute of planning)."""


class Stages:
    """Prints each stage's heading and keeps its wall time (s)."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self._current: tuple[str, float] | None = None

    def __call__(self, text: str) -> None:
        self.stop()
        print(f"\n== {text} ({time.strftime('%H:%M:%S')})", flush=True)
        self._current = (text.split(" (")[0].split(",")[0], time.perf_counter())

    def stop(self) -> None:
        if self._current is not None:
            name, start = self._current
            self.seconds[name] = round(time.perf_counter() - start, 1)
            self._current = None


def _so_far(done: int, total: int, seconds: float, what: str, estimate: JobEstimate) -> str:
    """`` (3/12 runs, 40 s, about 120 s left)``: the rest estimated from the finished jobs'
    costs (:class:`~policies.benchmark.progress.JobEstimate`)."""
    left = estimate.seconds_left()
    rest = f", about {left:.0f} s left" if left is not None and done < total else ""
    return f" ({done}/{total} {what}, {seconds:.0f} s{rest})"


def build_knowledge_base(
    config: BenchmarkConfig, executor: Executor
) -> tuple[dict[str, Path], GraspDataset]:
    """The planner's datasets (resumable): the training split's, and for the hold task the
    test split's (the use task's planner plans each test episode's command itself, so only
    the hold task replays stored test plans). Returns their paths and the training data."""
    dataset_paths = {}
    kb_splits = [("train", config.train_tools)]
    if config.task == "hold":
        kb_splits.append(("test", config.test_tools))
    train = None
    for split, n in kb_splits:
        name = f"{split}.npz" if n is None else f"{split}_{n}.npz"
        path = config.data / config.task / name
        data = build_dataset(
            split,
            n,
            path,
            workers=config.workers,
            seed=config.seed,
            progress=Progress(f"{split}: plans"),
            executor=executor,
            task=config.task,
        )
        print(f"  {path}: {describe(data)}")
        dataset_paths[split] = path
        if split == "train":
            train = data
    assert train is not None
    return dataset_paths, train


def train_networks(config: BenchmarkConfig, train: GraspDataset) -> dict[int, Path]:
    """One BPNN per seed from the knowledge base's successful plans (the first seed's is
    ``bpnn.pt``)."""
    out = config.out
    checkpoints = {
        s: out / ("bpnn.pt" if s == config.seed else f"bpnn_seed{s}.pt") for s in config.seeds
    }
    ok = train["success"]
    for s, checkpoint in checkpoints.items():
        policy, result_m, result_f = BPNNPolicy.fit(
            train["features"][ok],
            train["gesture"][ok],
            train["fingertips"][ok],
            TrainConfig(seed=s),
        )
        policy.save(checkpoint)
        print(
            f"  seed {s}: membership {result_m.iterations} iterations (converged "
            f"{result_m.converged}); fingertips {result_f.iterations} (converged "
            f"{result_f.converged}); {checkpoint}",
            flush=True,
        )
    return checkpoints


def build_wrist_head(
    config: BenchmarkConfig, executor: Executor, head_path: Path, env_id: str
) -> dict[str, Any]:
    """The BPNN's wrist head for the table id ``env_id``, from the table planner on
    ``head_tools`` training tools in that id's env (kept with ``use_saved`` when it was built
    from the same). Returns its summary for ``benchmark.json``."""
    env_kwargs = id_keywords(env_id)
    if config.use_saved and head_path.is_file():
        try:
            saved = WristHead.load(head_path)
        except HeadError as err:
            raise BenchmarkError(f"--use-saved: {err}") from None
        wanted = head_source("train", config.head_tools, env_kwargs)
        if saved.source != wanted:
            raise BenchmarkError(
                f"--use-saved: {head_path} was built from {saved.source}; this run's head is "
                f"built from {wanted} (delete it, or pick another --out)"
            )
        print(f"  {head_path}: kept ({sum(saved.plans.values())} plans)")
        return {"kept": True, "plans": saved.plans}
    built = build_head("train", config.head_tools, executor, Progress("table plans"), env_kwargs)
    if built.head is None:
        raise BenchmarkError(
            f"none of the {len(built.success)} table plans succeeded; no wrist head, so the "
            "table's BPNN cannot be evaluated (try more --head-tools)"
        )
    built.head.save(head_path)
    summary = {
        "plans": int(len(built.success)),
        "succeeded": int(built.success.sum()),
        "seconds_per_plan": float(np.median(built.seconds)),
    }
    print(
        f"  {head_path}: {summary['succeeded']} of {summary['plans']} plans succeeded, "
        f"{summary['seconds_per_plan']:.1f} s per plan (median)"
    )
    return summary


def train_agents(
    config: BenchmarkConfig, envs: list[EnvPlan], trained: Trained, executor: Executor
) -> None:
    """Every RL agent of every env and seed (``trained.runs``), and the residuals' scales,
    which their evaluation acts at (``trained.residual_scale``)."""
    steps = config.steps
    trained.runs = runs = {
        (plan.env_id, name, seed): RunConfig(
            mode=plan.agents[name][0],
            algo=plan.agents[name][1],
            # a SAC residual's own initialisation moves the BPNN's grasps from the start
            zero_last_layer=plan.agents[name] == ("residual", "sac"),
            task=plan.task,
            env_id=plan.env_id,
            steps=steps,
            seed=seed,
            bpnn=str(trained.checkpoints[seed]),
            head=str(trained.head_path) if plan.task == "table" else None,
            out=str(plan.runs_dir / name.replace("+", "_") / f"seed{seed}"),
            eval_every=min(steps, max(500, steps // plan.curve_points)),
            eval_episodes=20,
            checkpoint_every=max(5000, steps // 4),
        )
        for plan in envs
        for name in plan.agents
        for seed in config.seeds
    }
    # the seeds in turn: every agent's first run comes early, for the estimate of the rest
    todo = {
        key: run
        for key, run in sorted(runs.items(), key=lambda item: (item[0][2], item[0][:2]))
        if not (config.use_saved and (Path(run.out) / "best_model.zip").is_file())
    }
    # each run is one process on one core (SB3 on one torch thread), or one Ray task of one
    # CPU: the seeds of both agents train side by side, each exactly as it would alone
    trainer = (
        LocalExecutor(min(config.workers, max(1, len(todo))))
        if isinstance(executor, LocalExecutor)
        else executor
    )
    # an agent's cost per step is learnt from its finished runs
    estimate = JobEstimate(
        {run.out: ((env_id, name), run.steps) for (env_id, name, _), run in todo.items()},
        trainer.slots,
    )
    t0, done = time.perf_counter(), 0
    try:
        for run_out, summary in trainer.map_unordered(train_run, list(todo.values()), no_setup):
            done += 1
            estimate.finished(run_out, summary["seconds"])
            so_far = _so_far(done, len(todo), time.perf_counter() - t0, "runs", estimate)
            print(f"  {run_out}: {summary['steps_per_s'] or 0:.0f} steps/s{so_far}", flush=True)
    except TrainingError as refusal:  # a saved run that this one cannot resume
        raise BenchmarkError(
            f"{refusal}\n(benchmark: --use-saved evaluates the saved agents as they are; or "
            f"delete {config.out / 'runs'}, or pick another --out)"
        ) from None
    residuals = {(plan.env_id, name) for plan in envs for name in plan.residuals}
    for (env_id, name, seed), run in runs.items():
        if (env_id, name) not in residuals:
            continue
        saved = saved_run_config(run.out)
        if saved is None:
            raise BenchmarkError(f"{run.out} has a model but no config")
        trained.residual_scale[(env_id, name, seed)] = float(saved["residual_scale"])


def policy_spec(
    config: BenchmarkConfig, trained: Trained, plan: EnvPlan, name: str, seed: int, split: str
) -> PolicySpec:
    """The registry's spec of one evaluated policy."""
    task = plan.task
    env = id_keywords(plan.env_id)  # what the id fixes beyond its task (v1's rest poses)
    head = str(trained.head_path) if task == "table" else ""
    # the hold task's test plans are the knowledge base's; the use task's commands are drawn
    # per episode, and the table's tools lie anywhere, so there the planner plans each one
    if name == "planner" and split == "test" and task == "hold":
        dataset = str(trained.dataset_paths["test"])
        return PolicySpec("stored_plans", dataset=dataset, task=task, env_kwargs=env)
    if name in ("random", "scripted", "planner"):
        return PolicySpec(name, seed=config.seed, task=task, env_kwargs=env)
    bpnn = str(trained.checkpoints[seed])
    if name == "bpnn":
        return PolicySpec(name, bpnn=bpnn, task=task, head=head, env_kwargs=env)
    agent = str(Path(trained.runs[(plan.env_id, name, seed)].out) / "best_model.zip")
    # the registry's agent kinds load a model of any SB3 algorithm: "bpnn+ppo" a residual on
    # the BPNN, "ppo" an agent from scratch
    if name in plan.residuals:
        scale = trained.residual_scale[(plan.env_id, name, seed)]
        return PolicySpec(
            "bpnn+ppo",
            bpnn=bpnn,
            agent=agent,
            residual_scale=scale,
            task=task,
            head=head,
            env_kwargs=env,
        )
    return PolicySpec("ppo", agent=agent, task=task, env_kwargs=env)


def evaluate_policies(
    config: BenchmarkConfig, envs: list[EnvPlan], trained: Trained, executor: Executor
) -> dict[tuple[str, ...], list[EpisodeResult]]:
    """Every policy of every env on every split: (env id, policy, seed, split) -> its
    episodes in tool order."""
    # the test tools are the ones the hold task's test knowledge base planned
    split_tools = {
        split: tool_split(split, n=n, seed=config.seed if split == "test" else 0)
        for split, n in config.split_sizes.items()
    }
    jobs = []
    for plan in envs:
        for name in plan.policies:
            for seed in config.seeds if name in plan.seeded else (config.seed,):
                for split, tools in split_tools.items():
                    spec = policy_spec(config, trained, plan, name, seed, split)
                    # the live planners plan every tool: split into parts of about a minute's
                    # planning each, their jobs keep both workers busy to the end (a part's
                    # episodes get the seeds and commands they get in the whole split);
                    # others: one part
                    part = PLANNER_PART_TOOLS[plan.task] if spec.kind == "planner" else len(tools)
                    for k, first in enumerate(range(0, len(tools), part)):
                        key: tuple[str, ...] = (plan.env_id, name, str(seed), split, str(k))
                        jobs.append(
                            evaluation_part(
                                key,
                                spec,
                                tools,
                                first,
                                first + part,
                                config.seed,
                                plan.episodes_per_tool,
                            )
                        )
    # the live planners' jobs are the longest: started first, they do not finish last alone;
    # one job of every other policy goes with them, so that the estimate knows its cost
    jobs.sort(key=lambda job: job.spec.kind != "planner")
    jobs = each_kind_first(jobs, lambda job: job.key[:2])
    # a policy's cost per episode on an env is learnt from its finished jobs
    estimate = JobEstimate(
        {job.key: (job.key[:2], len(job.tools) * job.episodes_per_tool) for job in jobs},
        executor.slots,
    )
    t0 = time.perf_counter()
    parts_done: dict[tuple[str, ...], list[EpisodeResult]] = {}
    for key, results, seconds in executor.map_unordered(run_timed_evaluation, jobs, no_setup):
        parts_done[key] = results
        estimate.finished(key, seconds)
        rate = summarise(results)["all"].success_rate
        headline = mean_over_groups(summarise(results, by="use_condition"))
        print(
            f"  {key[0]:17s} {key[1]:9s} seed {key[2]} {key[3]:5s} part {key[4]}: "
            f"{100 * rate:5.1f}% of {len(results)}"
            + (f", {100 * headline:5.1f}% over conditions" if key[0] != HOLD_ENV_ID else "")
            + _so_far(len(parts_done), len(jobs), time.perf_counter() - t0, "jobs", estimate),
            flush=True,
        )
    evaluated: dict[tuple[str, ...], list[EpisodeResult]] = {}
    for key in sorted(parts_done, key=lambda k: (*k[:4], int(k[4]))):
        evaluated.setdefault(key[:4], []).extend(parts_done[key])
    return evaluated


def run_benchmark(config: BenchmarkConfig, executor: Executor) -> tuple[str, Path]:
    """Every stage in order; returns the tables (markdown) and the JSON's path."""
    config.out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    started = time.time()
    code = git_state()  # the code this run starts with (a later commit does not change it)
    stage = Stages()
    envs = env_plans(config)
    seeds = list(config.seeds)

    stage("knowledge base (the planner; built once, resumable)")
    dataset_paths, train = build_knowledge_base(config, executor)
    stage(
        "BPNN (the paper's training rule; fingertip network to "
        f"E < {TrainConfig().fingertip_goal}, see TrainConfig; seeds {seeds})"
    )
    trained = Trained(dataset_paths, train_networks(config, train), config.out / "table_head.json")
    if config.with_table:
        stage(f"wrist head (the table planner on {config.head_tools} training tools)")
        table_id = next(p.env_id for p in envs if p.task == "table")
        trained.head_summary = build_wrist_head(config, executor, trained.head_path, table_id)
    stage(f"RL agents, {config.steps} steps each, seeds {seeds}")
    train_agents(config, envs, trained, executor)
    stage("evaluation")
    evaluated = evaluate_policies(config, envs, trained, executor)
    parts = summarise_run(config, envs, trained, evaluated)

    stage("writing results")
    stage.stop()
    record = provenance(
        seeds={
            "seed": config.seed,
            "rl": seeds,
            "bpnn": seeds,
            "evaluation": "seed + i * k + j for presentation j of tool i, k per tool",
            "commands": "the task's evaluation_commands(tool, ordinal, k, seed)",
            "planning": "10^12 + 10 * (seed + i) + k (see TeacherConfig); the table "
            "planner's from 7 * 10^6 (TABLE_PLANNING_SEEDS)",
        },
        started=started,
        git=code,
        stage_seconds=stage.seconds,
    )
    seconds = time.perf_counter() - t_start
    return write_results(config, envs, trained, parts, record, seconds)
