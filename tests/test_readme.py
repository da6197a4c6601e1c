"""The README's Python examples run as written (a synthetic BPNN checkpoint stands in for the
one the benchmark writes)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tests.policies.test_bpnn import synthetic

README = Path(__file__).resolve().parents[1] / "README.md"


def python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.DOTALL)


def test_ci_installs_and_tests_as_the_readme_says() -> None:
    """.ci/run must install the project exactly as the README's test command does, and run
    that command's pytest runs (CI would otherwise pass where a user's fresh machine fails)."""
    blocks = re.findall(r"```bash\n(.*?)```", README.read_text(), flags=re.DOTALL)
    test_command = next(b for b in blocks if "pytest" in b and "benchmark.py" not in b)
    steps = [step.strip() for step in test_command.strip().split("&&")]
    installs = [step for step in steps if step.startswith("pip install")]
    assert installs == [
        "pip install torch==2.13.0",
        'pip install -e ".[dev]" -c constraints.txt',
    ]
    ci = (README.parent / ".ci" / "run").read_text().splitlines()
    ci_installs = [line.replace(" -q", "") for line in ci if line.startswith("pip install")]
    assert ci_installs == installs
    tests = [step for step in steps if step.startswith("pytest")]
    assert tests and all(step in ci for step in tests)


def constraint_pins() -> dict[str, str]:
    """constraints.txt's pins: normalized package name -> version ("" for a line without
    one)."""
    pins = {}
    for line in (README.parent / "constraints.txt").read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            name, _, version = line.partition("==")
            pins[normalized(name)] = version
    return pins


def normalized(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def test_constraints_pin_every_dependency_the_readme_installs() -> None:
    """The README's installs take ``-c constraints.txt`` so that a rerun gets the published
    numbers: every dependency of the project and of its dev extra must be pinned there."""
    import tomllib

    project = tomllib.loads((README.parent / "pyproject.toml").read_text())["project"]
    wanted = project["dependencies"] + project["optional-dependencies"]["dev"]
    names = {re.split(r"[<>=!~\[; ]", req, maxsplit=1)[0] for req in wanted}
    pins = constraint_pins()
    unpinned = sorted(n for n in names if normalized(n) not in pins)
    assert not unpinned, f"constraints.txt pins no version of {unpinned}"
    assert all(pins.values()), "constraints.txt: expected name==version lines"


LEADERBOARD = README.parent / "docs" / "leaderboard.md"


def test_the_leaderboard_names_the_run_its_tables_come_from() -> None:
    """The commit the leaderboard names for its tables is the one ``docs/benchmark.json`` was
    produced at, and that run's packages are the ones ``constraints.txt`` pins (so a reader
    who installs the README's way reruns the published numbers)."""
    import json

    report = json.loads((README.parent / "docs" / "benchmark.json").read_text())
    named = re.search(r"fresh clone of commit `([0-9a-f]{7,40})`", LEADERBOARD.read_text())
    assert named, "the leaderboard names no commit for its tables"
    assert report["provenance"]["git"]["commit"].startswith(named[1])
    pins = constraint_pins()
    for package in ("mujoco", "gymnasium", "numpy"):
        assert report["provenance"]["packages"][package] == pins[package], package


def test_the_readme_is_a_user_document() -> None:
    """At most 200 lines, no commit hash, every registered id in its table with its card."""
    from hand_env.registration import ENV_IDS

    text = README.read_text()
    assert len(text.splitlines()) <= 200
    hashes = [h for h in re.findall(r"\b[0-9a-f]{7,40}\b", text) if re.search("[a-f]", h)]
    assert not hashes, f"the README cites commits {hashes}"
    for env_id in ENV_IDS:
        assert f"| `{env_id}` |" in text and f"docs/envs/{env_id}.md" in text, env_id


@pytest.mark.parametrize("index", range(len(python_blocks())))
def test_readme_example_runs(index: int, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from policies.bpnn.network import BPNNPolicy

    code = python_blocks()[index]
    if "results/bpnn.pt" in code:
        features, gestures, tips = synthetic()
        BPNNPolicy.fit(features, gestures, tips)[0].save(tmp_path / "results" / "bpnn.pt")
    monkeypatch.chdir(tmp_path)
    exec(compile(code, f"README.md python block {index}", "exec"), {"__name__": "readme"})


@pytest.mark.parametrize(
    ("page", "expected"),
    [(README, {"headline"}), (LEADERBOARD, {"headline", "test", "seeds"})],
    ids=["README", "leaderboard"],
)
def test_the_result_tables_are_what_their_json_renders(page: Path, expected: set[str]) -> None:
    """Every marked table (``<!-- table: docs/benchmark.json test -->``) equals the table that
    policies.benchmark.reporting renders from that committed run, so a table cannot drift
    from it."""
    import json

    from policies.benchmark.reporting import readme_tables, render

    tables = readme_tables(page.read_text())
    assert {which for _, which, _ in tables} >= expected
    for source, which, body in tables:
        report = json.loads((README.parent / source).read_text())
        assert body == render(report, which), f"{page.name} table {which} differs from {source}"
