"""Write each registered id's card, ``docs/envs/<id>.md``, generated from the env itself: its
spaces, its observation's slices and bounds, its phases, its keywords with their defaults and
documentation, the rules its task module documents, and the id's version history.

    python scripts/make_cards.py            # writes docs/envs/*.md
    python scripts/make_cards.py --check    # exits 1 when a committed card is not current
"""

from __future__ import annotations

import argparse
import dataclasses
import inspect
import re
import sys
import textwrap
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from hand_env.env import ToolGraspEnv
from hand_env.registration import ENV_IDS, VERSION_HISTORY
from hand_env.tasks import tool_use
from hand_env.tasks.tool_use import ToolUse
from policies.benchmark.cli import field_docs

CARDS = Path(__file__).resolve().parents[1] / "docs" / "envs"
_OWN_SECTIONS = ("Rewards", "Success", "Episode end")
_GENERATED = ("Action space", "Observation space", "Arguments", "Episode phases")

_ROLES = re.compile(r":(?:class|mod|func|meth|data|attr):`~?([\w.]+)`")


def markdown(docstring: str) -> str:
    """A docstring's reStructuredText roles and literals as Markdown."""
    text = _ROLES.sub(lambda m: f"`{m[1]}`", textwrap.dedent(docstring).strip())
    return text.replace("``", "`")


def _sections(docstring: str) -> dict[str, str]:
    """A docstring's ``## `` sections by title (its opening paragraphs under ``""``)."""
    parts = re.split(r"^## (.+)$", inspect.cleandoc(docstring), flags=re.M)
    sections = {"": parts[0].strip()}
    for title, body in zip(parts[1::2], parts[2::2], strict=True):
        sections[title.split(" (")[0].strip()] = body.strip()
    return sections


def _meanings(*docstrings: str) -> dict[str, tuple[str, str]]:
    """Each observation slice's meaning and bounds, from the docstrings' slice tables."""
    text = "\n".join(inspect.cleandoc(doc) for doc in docstrings)
    rows = re.findall(r"^\| ``(\w+)`` \| \d+ \| (.+?) \| (.+?) \|$", text, re.M)
    return {name: (meaning, bounds) for name, meaning, bounds in rows}


def _observation_table(env: ToolGraspEnv, meanings: dict[str, tuple[str, str]]) -> str:
    lines = ["| slice | indices | meaning (units) | bounds |", "|---|---|---|---|"]
    labels = list(dict.fromkeys(phase.label for phase in env.task.phases))
    meanings = {**meanings, "phase": ("one-hot " + ", ".join(labels), "0 .. 1")}
    for name, s in env.observation_structure.items():
        meaning, bounds = meanings.get(name, ("", ""))
        lines.append(f"| `{name}` | {s.start}-{s.stop - 1} | {markdown(meaning)} | {bounds} |")
    return "\n".join(lines)


def _action_table(env_id: str) -> str:
    lines = ["| action mode | shape | what each value commands |", "|---|---|---|"]
    for mode in ("joint", "fingertip"):
        env = ToolGraspEnv(**ENV_IDS[env_id], tools="paper", action_mode=mode)
        what = env.controller.what
        if mode == "joint":
            what += ": " + ", ".join(f"`{n}`" for n in env.joint_names)
        else:
            what += ": thumb, index, middle, ring, little, x y z each (wrist frame)"
        lines.append(f"| `{mode}` | {env.action_space.shape} | {what} |")
    return "\n".join(lines)


def _arguments_table(config: Any) -> str:
    docs = field_docs(type(config))
    lines = ["| keyword | default | meaning |", "|---|---|---|"]
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        shown = f"{value:.4g}" if isinstance(value, float) else repr(value)
        lines.append(f"| `{f.name}` | `{shown}` | {markdown(docs.get(f.name, ''))} |")
    return "\n".join(lines)


def _phase_table(env: ToolGraspEnv) -> str:
    counts: dict[str, int] = {}
    for phase in env.task.phases:
        counts[phase.label] = counts.get(phase.label, 0) + 1
    lines = ["| phase | control steps | seconds |", "|---|---|---|"]
    lines += [f"| `{name}` | {n} | {n * env.dt:.2f} |" for name, n in counts.items()]
    return "\n".join(lines)


_UNITS = {
    "open_angle": ("deg", 180 / np.pi),
    "barrel_angle": ("deg", 180 / np.pi),
    "head_density": ("kg/m^3", 1.0),
    "hinge_friction": ("N m", 1.0),
    "spring_torque": ("N m", 1.0),
    "switch_force": ("N", 1.0),
    "trigger_force": ("N", 1.0),
    "trigger": ("of its travel", 1.0),
}
_MOVING = {
    "clamp": "the hinge (its opening)",
    "gun": "the trigger",
    "flashlight": "the push switch",
}


def render_tools() -> str:
    """The tool gallery: each kind, its style, the range of each size, its moving and gated
    parts and what the use task commands of it."""
    from hand_env.tasks import commanded_states, use_condition
    from hand_env.tools import KINDS, Stick
    from hand_env.tools.stick import STICK_VARIANTS

    lines = [
        "# The tools",
        "",
        "Every tool is procedural: a kind, its sizes drawn within these bounds (the splits draw "
        "from them: `hand_env.tools.tool_split`), in the hand's `tools=` or a reset's "
        '`options["tool"]`. `docs/tools.png` shows each kind in the hand.',
        "",
        "| kind | style | sizes (range) | moving part | gated parts | the use task commands |",
        "|---|---|---|---|---|---|",
    ]
    tools = [(name, cls()) for name, cls in KINDS.items() if name != "stick"]
    tools += [(f"stick/{v}", Stick(variant=v)) for v in STICK_VARIANTS]
    for name, tool in tools:
        sizes = []
        for field_name, (lo, hi) in type(tool).BOUNDS.items():
            unit, scale = _UNITS.get(field_name, ("mm", 1000.0))
            sizes.append(f"`{field_name}` {lo * scale:g}-{hi * scale:g} {unit}")
        moving = _MOVING.get(tool.kind) or _MOVING.get(getattr(tool, "variant", ""), "none")
        parts = ", ".join(f"`{p}`" for p in tool.part_geoms()) or "none"
        command = commanded_states(tool) or f"no state ({use_condition(tool, 0.0)})"
        style = tool.features().tool_type.name.lower()
        lines.append(
            f"| `{name}` | {style} | {'; '.join(sizes)} | {moving} | {parts} | {command} |"
        )
    return "\n".join(lines) + "\n"


def render_card(env_id: str) -> str:
    """The card of registered ``env_id``."""
    env = ToolGraspEnv(**ENV_IDS[env_id], tools="paper")
    task_module = sys.modules[type(env.task).__module__]
    in_hand = _sections(ToolGraspEnv.__doc__ or "")
    own = _sections(task_module.__doc__ or "")
    meanings = _meanings(ToolGraspEnv.__doc__ or "", task_module.__doc__ or "")
    rules = {k: own.get(k) or in_hand.get(k, "") for k in _OWN_SECTIONS}
    described = [own[""]] + [
        f"### {title}\n\n{body}"
        for title, body in own.items()
        if title and title not in _OWN_SECTIONS + _GENERATED
    ]
    if isinstance(getattr(env.task, "use", None), ToolUse):
        described.append(
            "### Contact gates and loads\n\n" + inspect.cleandoc(tool_use.__doc__ or "")
        )
    task_doc = markdown("\n\n".join(described))
    space = env.observation_space
    assert isinstance(space, gym.spaces.Box)
    low, high = space.low, space.high
    parts = [
        f"# {env_id}",
        "",
        "| | |",
        "|---|---|",
        f'| make | `gym.make("{env_id}")` (after `import hand_env`) |',
        f"| task | `{env.config.task}` (`{task_module.__name__}`) |",
        f"| observation | `Box({float(np.min(low)):g}, {float(np.max(high)):g}, "
        f"{space.shape}, float32)` |",
        f"| control | {env.task.length} steps of {env.dt:.2f} s |",
        "| tools | [the gallery](tools.md) |",
        *[
            f"| `{name}` | `{value!r}` (this id's; the Arguments table gives the default) |"
            for name, value in ENV_IDS[env_id].items()
            if name != "task"
        ],
        "",
        "## Description",
        "",
        task_doc,
        "",
        "## Phases",
        "",
        _phase_table(env),
        "",
        "## Action space",
        "",
        _action_table(env_id),
        "",
        "Every value is normalized to [-1, 1] (clipped); NaN, inf or a wrong shape raise "
        "`ValueError`.",
        "",
        "## Observation space",
        "",
        _observation_table(env, meanings),
    ]
    for title in ("Rewards", "Success", "Episode end"):
        parts += ["", f"## {title}", "", markdown(rules[title])]
    parts += [
        "",
        "## Arguments",
        "",
        _arguments_table(type(env.config)()),  # the defaults
        "",
        "## Version History",
        "",
        *[f"- {line}" for line in VERSION_HISTORY[env_id]],
        "",
    ]
    return "\n".join(parts)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare, do not write")
    args = parser.parse_args(argv)
    stale = []
    CARDS.mkdir(parents=True, exist_ok=True)
    for env_id in ENV_IDS:
        path = CARDS / f"{env_id}.md"
        card = render_card(env_id)
        if args.check:
            if not path.is_file() or path.read_text() != card:
                stale.append(str(path))
        else:
            path.write_text(card)
            print(f"wrote {path}")
    gallery = CARDS / "tools.md"
    if args.check:
        if not gallery.is_file() or gallery.read_text() != render_tools():
            stale.append(str(gallery))
    else:
        gallery.write_text(render_tools())
        print(f"wrote {gallery}")
    if stale:
        print(f"not current: {stale} (python scripts/make_cards.py writes them)")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
