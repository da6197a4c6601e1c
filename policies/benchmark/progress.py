"""Progress output that fits where it goes: a live bar on a terminal, sparse lines in a log.

Each line gives the work done, the time it took and, from the rate so far, about how long the
rest will take. On a terminal, :class:`Progress` draws one line that it updates in place.
Piped to a file (CI, nohup, a cluster job), where ``\\r`` would pile hundreds of updates onto
one line, it prints a whole line only when the work has advanced by ``every_fraction`` of the
total or ``every_seconds`` have passed since the last line, and always at the end.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Hashable, Sequence
from typing import TextIO, TypeVar

T = TypeVar("T")

__all__ = ["JobEstimate", "Progress", "each_kind_first"]


class Progress:
    """A ``(done, total)`` progress callback for one stage of work.

    Args:
        label: what is counted, e.g. ``"train: plans"``.
        stream: where to write (default ``sys.stdout``); a terminal gets the live line.
        every_fraction: in a log, a line each time this fraction of the total is done.
        every_seconds: in a log, a line at least this often (s) while work advances.
    """

    def __init__(
        self,
        label: str,
        stream: TextIO | None = None,
        every_fraction: float = 0.1,
        every_seconds: float = 30.0,
    ) -> None:
        if not 0.0 < every_fraction <= 1.0 or every_seconds <= 0.0:
            raise ValueError(
                f"every_fraction = {every_fraction!r}, every_seconds = {every_seconds!r}: "
                "expected a fraction in (0, 1] and a positive number of seconds"
            )
        self.label = label
        self.stream = sys.stdout if stream is None else stream
        self.live = bool(getattr(self.stream, "isatty", lambda: False)())
        self.every_fraction = every_fraction
        self.every_seconds = every_seconds
        self._start = time.monotonic()
        self._last_time = self._start
        self._last_done = -1
        self._finished = False

    def __call__(self, done: int, total: int) -> None:
        now = time.monotonic()
        finished = total > 0 and done >= total
        if self.live:
            end = "\n" if finished else ""
            self.stream.write(
                f"\r  {self.label} {done}/{total}{self._timing(done, total, now)}{end}"
            )
            self.stream.flush()
        else:
            step = max(1, round(self.every_fraction * total))
            crossed = self._last_done < 0 or done // step > self._last_done // step
            late = now - self._last_time >= self.every_seconds and done != self._last_done
            if (crossed or late or finished) and not self._finished:
                self.stream.write(
                    f"  {self.label} {done}/{total}{self._timing(done, total, now)}\n"
                )
                self.stream.flush()
                self._last_time = now
        self._last_done = done
        self._finished = self._finished or finished

    def _timing(self, done: int, total: int, now: float) -> str:
        """`` (elapsed s, about N s left)``: the rest estimated at the rate so far."""
        if not done:
            return ""
        elapsed = now - self._start
        if done >= total:
            return f" ({elapsed:.0f} s)"
        left = elapsed / done * (total - done)
        return f" ({elapsed:.0f} s, about {left:.0f} s left)"


class JobEstimate:
    """About how long the unfinished jobs of a stage will take, when jobs differ in cost.

    Each job has a kind (a policy on an env, an agent) and a size (its episodes, its steps).
    A kind's cost per unit of size is learnt from its finished jobs; a kind none of whose
    jobs has finished is costed at the mean of all finished jobs. The unfinished jobs' cost
    is shared by ``slots`` jobs at a time (the executor's workers), and takes no less than
    the longest of them alone.
    """

    def __init__(self, jobs: dict[Hashable, tuple[Hashable, float]], slots: int) -> None:
        if slots < 1:
            raise ValueError(f"slots = {slots!r}: expected a positive number of workers")
        self._jobs = dict(jobs)  # key -> (kind, size)
        self._left = set(self._jobs)
        self._slots = slots
        self._seconds: dict[Hashable, float] = {}  # kind -> compute seconds of its finished jobs
        self._size: dict[Hashable, float] = {}  # kind -> their total size

    def finished(self, key: Hashable, seconds: float) -> None:
        """Job ``key`` took ``seconds`` of compute."""
        kind, size = self._jobs[key]
        self._left.discard(key)
        self._seconds[kind] = self._seconds.get(kind, 0.0) + seconds
        self._size[kind] = self._size.get(kind, 0.0) + size

    def seconds_left(self) -> float | None:
        """The unfinished jobs' estimated wall time (s); None before any job has finished."""
        if not self._seconds:
            return None
        overall = sum(self._seconds.values()) / max(sum(self._size.values()), 1e-12)
        costs = [0.0]
        for key in self._left:
            kind, size = self._jobs[key]
            known = kind in self._size
            rate = self._seconds[kind] / max(self._size[kind], 1e-12) if known else overall
            costs.append(rate * size)
        # shared by the slots, but no sooner than the longest job alone
        return max(sum(costs) / self._slots, max(costs))


def each_kind_first(jobs: Sequence[T], kind: Callable[[T], Hashable]) -> list[T]:
    """``jobs`` with the first job of each kind moved to the front (the order otherwise
    kept), so that a :class:`JobEstimate` soon knows every kind's cost."""
    seen: set[Hashable] = set()
    first: list[T] = []
    rest: list[T] = []
    for job in jobs:
        (rest if kind(job) in seen else first).append(job)
        seen.add(kind(job))
    return first + rest
