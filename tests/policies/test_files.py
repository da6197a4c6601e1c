"""Atomic result files: complete or absent, never half written, no temporary left behind."""

from __future__ import annotations

import json
from pathlib import Path

from policies.benchmark.files import save_figure, write_json, write_text


def test_text_and_json_are_written_through_a_replaced_temporary(tmp_path: Path) -> None:
    path = write_text(tmp_path / "new" / "table.md", "| a |\n")
    assert path.read_text() == "| a |\n"
    write_text(path, "| b |\n")  # replaces the old version
    assert path.read_text() == "| b |\n"
    write_json(tmp_path / "new" / "numbers.json", {"rate": 0.5})
    assert json.loads((tmp_path / "new" / "numbers.json").read_text()) == {"rate": 0.5}
    assert sorted(p.name for p in (tmp_path / "new").iterdir()) == ["numbers.json", "table.md"]


def test_figures_keep_the_format_of_their_suffix(tmp_path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    path = save_figure(fig, tmp_path / "curve.png")
    plt.close(fig)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir()] == ["curve.png"]
