"""Where independent jobs run: this machine's cores (a process pool) or a Ray cluster.

Both executors take a job function, its per-process initializer and a list of jobs, and yield
the results as they complete (in any order); callers that need an order sort by the job's
index, and callers that write files stream the results into them as they come.

- :class:`LocalExecutor` (the default; no service): ``workers`` spawned processes, each
  running the initializer once, jobs one at a time.
- :class:`RayExecutor` (``pip install ".[ray]"``): jobs go out in batches (one Ray task each,
  one CPU each; about four per CPU unless ``batch_size`` says) so that Ray's per-task
  overhead is amortised; the
  initializer runs once per Ray worker process. A worker that dies takes its batches with it,
  and Ray runs them again (``max_retries``), so nothing is lost and, since a job's result
  depends on the job alone, nothing differs or is duplicated.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Iterator, Sequence
from multiprocessing import get_context
from typing import Any

__all__ = [
    "EXECUTORS",
    "Executor",
    "ExecutorError",
    "LocalExecutor",
    "RayExecutor",
    "add_executor_arguments",
    "executor_from_arguments",
    "make",
]

EXECUTORS = ("local", "ray")


class ExecutorError(RuntimeError):
    """An executor that cannot start (Ray missing, a cluster that cannot be reached)."""


class Executor:
    """Runs ``fn(job)`` for every job; ``initializer()`` once in each worker process first."""

    @property
    def slots(self) -> int:
        """How many jobs run at once."""
        return 1

    def map_unordered(
        self, fn: Callable[[Any], Any], jobs: Sequence[Any], initializer: Callable[[], None]
    ) -> Iterator[Any]:
        raise NotImplementedError


class LocalExecutor(Executor):
    """``workers`` processes of this machine (1: in this process)."""

    def __init__(self, workers: int = 1) -> None:
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ExecutorError(f"workers = {workers!r}: expected a positive integer")
        self.workers = workers

    @property
    def slots(self) -> int:
        return self.workers

    def map_unordered(
        self, fn: Callable[[Any], Any], jobs: Sequence[Any], initializer: Callable[[], None]
    ) -> Iterator[Any]:
        if not jobs:
            return
        if self.workers == 1:
            initializer()
            for job in jobs:
                yield fn(job)
            return
        with get_context("spawn").Pool(self.workers, initializer=initializer) as pool:
            yield from pool.imap_unordered(fn, jobs)
            # all done: let the workers exit on their own (leaving the block terminates them,
            # which is what an interrupted caller gets)
            pool.close()
            pool.join()


_INITIALIZED: set[Any] = set()


def _run_batch(
    fn: Callable[[Any], Any], initializer: Callable[[], None], batch: list[Any]
) -> list[Any]:
    """One Ray task: the initializer once per worker process, then the batch's jobs."""
    if initializer not in _INITIALIZED:
        initializer()
        _INITIALIZED.add(initializer)
    return [fn(job) for job in batch]


class RayExecutor(Executor):
    """Batches of jobs as Ray tasks on a cluster.

    Args:
        address: ``"auto"`` joins a running cluster if there is one, else starts a local one
            (as many CPUs as this machine has); anything else is a cluster's address.
        batch_size: jobs per Ray task; None: enough for about four tasks per CPU of the
            cluster (the load stays balanced and Ray's per-task overhead is amortised).
        max_retries: how often Ray runs a task again whose worker died.
    """

    def __init__(
        self, address: str = "auto", batch_size: int | None = None, max_retries: int = 3
    ) -> None:
        if (batch_size is not None and batch_size < 1) or max_retries < 0:
            raise ExecutorError(
                f"batch_size = {batch_size!r}, max_retries = {max_retries!r}: expected >= 1 "
                "and >= 0"
            )
        try:
            import ray
        except ImportError as err:
            raise ExecutorError(
                '--executor ray needs Ray: pip install ".[ray]" (or pip install ray)'
            ) from err
        self._ray = ray
        self.batch_size = batch_size
        self.max_retries = max_retries
        if not ray.is_initialized():
            try:
                ray.init(address=address, log_to_driver=False)
            except ConnectionError:
                if address != "auto":
                    raise ExecutorError(f"no Ray cluster at {address!r}") from None
                ray.init(log_to_driver=False)  # no cluster running: a local one
        self._task = ray.remote(num_cpus=1, max_retries=max_retries)(_run_batch)

    @property
    def slots(self) -> int:
        return max(1, int(self._ray.cluster_resources().get("CPU", 1)))

    def map_unordered(
        self, fn: Callable[[Any], Any], jobs: Sequence[Any], initializer: Callable[[], None]
    ) -> Iterator[Any]:
        ray = self._ray
        size = self.batch_size
        if size is None:
            size = max(1, -(-len(jobs) // (4 * self.slots)))  # ceil: about four batches per CPU
        batches = [list(jobs[i : i + size]) for i in range(0, len(jobs), size)]
        pending = [self._task.remote(fn, initializer, batch) for batch in batches]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            yield from ray.get(done[0])


def make(
    kind: str, workers: int = 1, ray_address: str = "auto", batch_size: int | None = None
) -> Executor:
    """The executor named ``kind`` (:data:`EXECUTORS`)."""
    if kind == "local":
        return LocalExecutor(workers)
    if kind == "ray":
        return RayExecutor(ray_address, batch_size=batch_size)
    raise ExecutorError(f"executor = {kind!r}: expected one of {EXECUTORS}")


def add_executor_arguments(parser: argparse.ArgumentParser) -> None:
    """``--executor``, ``--ray-address`` and ``--batch-size`` (with ``--workers`` for the
    local executor, which the script defines)."""
    parser.add_argument("--executor", default="local", choices=EXECUTORS)
    parser.add_argument(
        "--ray-address",
        default="auto",
        help="Ray cluster to join (auto: a running one, else a local one)",
    )
    parser.add_argument(
        "--batch-size", type=int, default=None, help="jobs per Ray task (default: ~4 per CPU)"
    )


def executor_from_arguments(args: argparse.Namespace) -> Executor:
    if args.batch_size is not None and args.batch_size < 1:
        raise ExecutorError(f"--batch-size {args.batch_size}: expected at least 1")
    return make(args.executor, args.workers, args.ray_address, args.batch_size)
