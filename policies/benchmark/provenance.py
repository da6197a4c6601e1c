"""Where a result came from: the code, the packages, the machine, the command and the seeds.

Every results file the scripts write carries :func:`provenance` (a ``"provenance"`` entry in
JSON, a footer in Markdown, text chunks in PNG figures), so that a number can be traced to
the commit and the command that produced it and rerun.
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import time
from importlib import metadata
from pathlib import Path
from typing import Any

__all__ = ["PACKAGES", "git_state", "markdown_footer", "provenance"]

PACKAGES = ("toolgrasp", "mujoco", "torch", "gymnasium", "stable-baselines3", "numpy", "ray")
"""The packages whose versions are recorded (``None`` when not installed)."""


def _git(args: list[str], folder: Path) -> str | None:
    try:
        done = subprocess.run(
            ["git", *args], cwd=folder, capture_output=True, text=True, timeout=10
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def git_state(folder: str | os.PathLike[str] | None = None) -> dict[str, Any]:
    """The commit checked out in ``folder``'s repository (default: this source tree's, else
    the working directory's) and whether its tracked files differ from it; ``None`` values
    outside a repository."""
    candidates = [Path(folder)] if folder is not None else [Path(__file__).parent, Path.cwd()]
    for place in candidates:
        commit = _git(["rev-parse", "HEAD"], place)
        if commit:
            status = _git(["status", "--porcelain", "--untracked-files=no"], place)
            return {
                "commit": commit,
                "dirty": bool(status),
                "repository": _git(["rev-parse", "--show-toplevel"], place),
            }
    return {"commit": None, "dirty": None, "repository": None}


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _version(package: str) -> str | None:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return None


def provenance(
    seeds: Any = None,
    started: float | None = None,
    git: dict[str, Any] | None = None,
    **extra: Any,
) -> dict[str, Any]:
    """The record of this run: git commit and dirty flag (``git``: as :func:`git_state`
    read when the run started; read now if not given), package versions, machine (CPU model,
    count), Python, the full command line, ``seeds``, and the wall time since ``started``
    (a ``time.time()``), plus any ``extra`` entries."""
    now = time.time()
    record: dict[str, Any] = {
        "git": git_state() if git is None else git,
        "packages": {name: _version(name) for name in PACKAGES},
        "machine": {
            "cpu": _cpu_model(),
            "cpu_count": os.cpu_count(),
            "platform": platform.platform(),
            "python": platform.python_version(),
        },
        "command": [Path(sys.argv[0]).name, *sys.argv[1:]] if sys.argv else [],
        "seeds": seeds,
        "finished_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(now)),
        "wall_s": None if started is None else round(now - started, 3),
    }
    record.update(extra)
    return record


def markdown_footer(record: dict[str, Any]) -> str:
    """A few Markdown lines stating ``record`` (for the end of a results table)."""
    git = record["git"]
    commit = git["commit"] or "unknown"
    dirty = " (with uncommitted changes)" if git["dirty"] else ""
    packages = ", ".join(f"{k} {v}" for k, v in record["packages"].items() if v)
    machine = record["machine"]
    wall = "" if record.get("wall_s") is None else f" in {record['wall_s']:.0f} s"
    return (
        f"\n---\nProduced by `{' '.join(record['command'])}` at commit `{commit}`{dirty}, "
        f"seeds {record['seeds']}, on {machine['cpu']} ({machine['cpu_count']} CPUs), "
        f"Python {machine['python']}{wall}, {record['finished_utc']}.\nPackages: {packages}.\n"
    )
