"""The committed env cards (``docs/envs/<id>.md``) are what ``scripts/make_cards.py`` renders
from the envs now."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from hand_env.registration import ENV_IDS

ROOT = Path(__file__).resolve().parents[1]


def _cards_module():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("make_cards", ROOT / "scripts" / "make_cards.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("env_id", list(ENV_IDS))
def test_each_registered_id_has_a_current_card(env_id: str) -> None:
    card = ROOT / "docs" / "envs" / f"{env_id}.md"
    assert card.is_file(), f"{card} is missing: python scripts/make_cards.py writes it"
    rendered = _cards_module().render_card(env_id)
    assert card.read_text() == rendered, f"{card} is not current: python scripts/make_cards.py"
    for section in ("## Action space", "## Observation space", "## Version History"):
        assert section in rendered


def test_the_tool_gallery_is_current_and_names_every_kind() -> None:
    gallery = ROOT / "docs" / "envs" / "tools.md"
    rendered = _cards_module().render_tools()
    assert gallery.is_file() and gallery.read_text() == rendered, (
        f"{gallery} is not current: python scripts/make_cards.py"
    )
    for kind in ("clamp", "gun", "cylinder", "box", "plate", "stick/flashlight", "stick/hammer"):
        assert f"| `{kind}` |" in rendered
