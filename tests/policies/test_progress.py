"""Progress output: sparse whole lines in a log, one live line on a terminal."""

from __future__ import annotations

import io

import pytest

from policies.benchmark.progress import JobEstimate, Progress, each_kind_first


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_log_gets_a_line_every_tenth_and_at_the_end() -> None:
    log = io.StringIO()
    progress = Progress("train: plans", stream=log)
    for done in range(241):
        progress(done, 240)
    progress(240, 240)  # a repeated final call adds nothing
    lines = log.getvalue().splitlines()
    assert "\r" not in log.getvalue()
    assert len(lines) == 11  # 0, 24, 48, ... 240
    assert lines[0] == "  train: plans 0/240" and lines[-1].startswith("  train: plans 240/240")


def test_a_log_gets_a_line_when_time_passes(monkeypatch: pytest.MonkeyPatch) -> None:
    clock = iter([0.0, 0.0, 1.0, 31.0, 32.0])
    monkeypatch.setattr("policies.benchmark.progress.time.monotonic", lambda: next(clock))
    log = io.StringIO()
    progress = Progress("x", stream=log, every_fraction=1.0, every_seconds=30.0)
    for done in (0, 1, 2, 3):  # at 0, 1, 31 and 32 s
        progress(done, 1000)
    lines = log.getvalue().splitlines()
    assert [line.split()[1] for line in lines] == ["0/1000", "2/1000"]
    assert lines[1].endswith("(31 s, about 15469 s left)")  # 998 more at 15.5 s each


def test_a_terminal_gets_one_line_updated_in_place() -> None:
    term = Terminal()
    progress = Progress("test: plans", stream=term)
    for done in range(61):
        progress(done, 60)
    text = term.getvalue()
    assert text.count("\r") == 61 and text.count("\n") == 1 and text.endswith("\n")


def test_bad_settings_are_refused() -> None:
    with pytest.raises(ValueError, match="every_fraction = 0"):
        Progress("x", every_fraction=0)


def test_the_estimate_costs_each_kind_of_job_at_its_own_rate() -> None:
    jobs = {"plan0": ("planner", 10), "plan1": ("planner", 10), "net0": ("bpnn", 100)}
    estimate = JobEstimate(jobs, slots=2)
    assert estimate.seconds_left() is None  # nothing finished: no rate yet
    estimate.finished("plan0", 40.0)  # 4 s per episode
    # unseen kinds are costed at the mean rate: 10 x 4 s and 100 x 4 s, over two slots
    assert estimate.seconds_left() == pytest.approx(400.0)
    estimate.finished("net0", 10.0)  # the network: 0.1 s per episode
    # one planner job left: it runs alone, however many slots there are
    assert estimate.seconds_left() == pytest.approx(40.0)
    estimate.finished("plan1", 40.0)
    assert estimate.seconds_left() == 0.0
    with pytest.raises(ValueError, match="slots = 0"):
        JobEstimate(jobs, slots=0)


def test_the_first_job_of_each_kind_goes_first() -> None:
    jobs = ["plan0", "plan1", "net0", "net1", "agent0"]
    assert each_kind_first(jobs, lambda job: job[:-1]) == [
        "plan0",
        "net0",
        "agent0",
        "plan1",
        "net1",
    ]
