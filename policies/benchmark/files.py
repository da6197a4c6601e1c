"""Atomic writes for results: a file is either its old version or its complete new one."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

__all__ = ["save_figure", "write_json", "write_text"]


def _temporary(path: Path) -> Path:
    """A sibling of ``path`` to write first (same folder, so ``os.replace`` is atomic; same
    suffix, so writers that pick a format from it still do)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    return path.with_name(f"{path.stem}.tmp{path.suffix}")


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file and ``os.replace`` (creating the
    parent folder)."""
    path = Path(path)
    tmp = _temporary(path)
    tmp.write_text(text)
    os.replace(tmp, path)
    return path


def write_json(path: str | os.PathLike[str], obj: Any) -> Path:
    """Write ``obj`` as indented JSON to ``path`` atomically (as :func:`write_text`)."""
    return write_text(path, json.dumps(obj, indent=2))


def save_figure(
    fig: Any,
    path: str | os.PathLike[str],
    dpi: int = 110,
    metadata: dict[str, str] | None = None,
) -> Path:
    """Save a matplotlib figure to ``path`` atomically (the format from its suffix), with
    ``metadata`` as the file's text entries (PNG text chunks: where it came from)."""
    path = Path(path)
    tmp = _temporary(path)
    fig.savefig(tmp, dpi=dpi, metadata=metadata)
    os.replace(tmp, path)
    return path
