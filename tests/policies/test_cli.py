"""Command lines derived from the configs: every field is a flag, with its default and doc."""

from __future__ import annotations

import argparse
import dataclasses
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from hand_env.tasks import TableConfig, UseConfig
from policies.benchmark.cli import add_config_arguments, config_from_arguments, field_docs, flag_of
from policies.bpnn.network import TrainConfig
from policies.rl.training import RunConfig

ROOT = Path(__file__).resolve().parents[2]


@dataclass(frozen=True)
class Example:
    """An example.

    Attributes:
        size: how big (m).
        low, high: the range.
    """

    size: float = 0.5
    low: int = 1
    high: int = 3
    name: str | None = None
    """an optional name."""
    loud: bool = True


def parse(*argv: str) -> Example:
    parser = argparse.ArgumentParser()
    add_config_arguments(parser, Example, choices={"name": ("a", "b")})
    return config_from_arguments(Example, parser.parse_args(list(argv)))


def test_flags_take_each_fields_type_default_and_doc() -> None:
    assert parse() == Example()
    assert parse("--size", "2", "--high", "7", "--name", "b", "--no-loud") == Example(
        2.0, 1, 7, "b", False
    )
    assert parse("--name", "none").name is None
    with pytest.raises(SystemExit):
        parse("--high", "seven")  # not an int
    with pytest.raises(SystemExit):
        parse("--name", "c")  # not a choice
    docs = field_docs(Example)
    assert docs["size"] == "how big (m)." and docs["low"] == docs["high"] == "the range."
    assert docs["name"] == "an optional name."
    assert flag_of("n_envs") == "--n-envs"


@pytest.mark.parametrize(
    ("script", "config", "set_by_script"),
    [
        ("finetune_sb3.py", RunConfig, ()),
        ("train_bpnn.py", TrainConfig, ()),
        ("evaluate.py", UseConfig, ("tools", "action_mode")),
        ("evaluate.py", TableConfig, ("tools", "action_mode")),
    ],
)
def test_every_config_field_is_a_documented_flag_of_its_script(
    script: str, config: type, set_by_script: tuple[str, ...]
) -> None:
    result = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / script), "--help"],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert result.returncode == 0, result.stderr
    text = " ".join(result.stdout.split())
    docs = field_docs(config)
    for f in dataclasses.fields(config):
        if f.name in set_by_script:
            continue
        assert flag_of(f.name) in result.stdout, f"{script} lacks {flag_of(f.name)}"
        assert docs[f.name], f"{config.__name__}.{f.name} has no documentation"
        assert " ".join(docs[f.name].split()[:4]) in text, f"{script}: {f.name}'s doc"
