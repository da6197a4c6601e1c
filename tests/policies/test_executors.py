"""Executors: the same knowledge base on this machine's cores and on a Ray cluster, and a
build that survives losing a Ray node."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from hand_env.tools import tool_split
from policies.benchmark.evaluation import EpisodeResult
from policies.benchmark.executors import ExecutorError, LocalExecutor, make
from policies.benchmark.jobs import EvaluationJob, no_setup, run_evaluation
from policies.planner.knowledge_base import GraspDataset, build_dataset
from policies.registry import PolicySpec

ray = pytest.importorskip("ray")
from ray.cluster_utils import Cluster  # noqa: E402

from policies.benchmark.executors import RayExecutor  # noqa: E402

N_TOOLS = 3


def assert_same(a: GraspDataset, b: GraspDataset) -> None:
    assert a.meta == b.meta
    assert set(a.arrays) == set(b.arrays)
    for name in a.arrays:
        if name != "seconds":  # wall times differ from run to run
            np.testing.assert_array_equal(a[name], b[name], err_msg=name)


@pytest.fixture(scope="module")
def local_build(tmp_path_factory: pytest.TempPathFactory) -> GraspDataset:
    return build_dataset("paper", N_TOOLS, tmp_path_factory.mktemp("local") / "d.npz")


@pytest.fixture
def cluster() -> Iterator[Cluster]:
    """A head without CPUs and two worker nodes of one CPU each, on this machine."""
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 0})
    for _ in range(2):
        cluster.add_node(num_cpus=1)
    cluster.wait_for_nodes()
    yield cluster
    ray.shutdown()
    cluster.shutdown()


def evaluation_jobs() -> list[EvaluationJob]:
    tools = tuple(t.to_dict() for t in tool_split("paper"))
    return [
        EvaluationJob((kind,), PolicySpec(kind, seed=1), tools, seed=5, episodes_per_tool=2)
        for kind in ("random", "scripted")
    ]


@pytest.mark.integration
def test_ray_builds_and_evaluations_equal_local_ones(
    cluster: Cluster, local_build: GraspDataset, tmp_path: Path
) -> None:
    executor = RayExecutor(cluster.address, batch_size=1)
    assert len(ray.nodes()) == 3
    built = build_dataset("paper", N_TOOLS, tmp_path / "ray.npz", executor=executor)
    assert_same(built, local_build)

    def strip(results: list[EpisodeResult]) -> list[EpisodeResult]:
        return [dataclasses.replace(r, seconds_per_plan=0.0) for r in results]  # wall times

    local = dict(LocalExecutor(1).map_unordered(run_evaluation, evaluation_jobs(), no_setup))
    on_ray = dict(executor.map_unordered(run_evaluation, evaluation_jobs(), no_setup))
    assert set(on_ray) == {("random",), ("scripted",)}
    for key, results in local.items():
        assert len(results) == 10 and strip(on_ray[key]) == strip(results)


@pytest.mark.integration
def test_a_build_survives_losing_a_node(
    cluster: Cluster, local_build: GraspDataset, tmp_path: Path
) -> None:
    executor = RayExecutor(cluster.address, batch_size=1, max_retries=3)
    workers = [node for node in cluster.list_all_nodes() if node is not cluster.head_node]
    removed = []

    def remove_a_node(done: int, total: int) -> None:
        if done == 1 and not removed:  # mid-build: one plan in, two on their way
            cluster.remove_node(workers[0])
            removed.append(workers[0])

    built = build_dataset(
        "paper", N_TOOLS, tmp_path / "ray.npz", executor=executor, progress=remove_a_node
    )
    assert removed, "the build finished before a node could be removed"
    assert_same(built, local_build)  # nothing lost, nothing duplicated, the same plans


def test_executors_are_checked() -> None:
    with pytest.raises(ExecutorError, match="workers = 0"):
        LocalExecutor(0)
    with pytest.raises(ExecutorError, match="executor = 'dask'"):
        make("dask")
    assert list(LocalExecutor(1).map_unordered(abs, [-1, 2], lambda: None)) == [1, 2]
