"""Each registered id behaves as it did when its version was set (``fingerprint.py``)."""

from __future__ import annotations

import json
import math

from tests.hand_env.fingerprint import FINGERPRINT_PATH, fingerprint

RETURN_TOLERANCE = 1e-6
POSE_TOLERANCE = 2e-6  # (m, unit quaternion) two steps of the committed rounding


def differences(expected: dict, got: dict) -> list[str]:
    """What differs between two episodes' fingerprints (empty when they agree)."""
    out = []
    for key in ("success", "steps", "terminated", "use_condition"):
        if expected[key] != got[key]:
            out.append(f"{key} {expected[key]!r} -> {got[key]!r}")
    if not math.isclose(expected["return"], got["return"], abs_tol=RETURN_TOLERANCE):
        out.append(f"return {expected['return']!r} -> {got['return']!r}")
    for name, values in expected["pose"].items():
        theirs = got["pose"].get(name, [])
        if len(theirs) != len(values) or any(
            abs(a - b) > POSE_TOLERANCE for a, b in zip(values, theirs, strict=False)
        ):
            out.append(f"{name} {values} -> {theirs}")
    return out


def test_every_registered_id_behaves_as_its_version_says() -> None:
    expected = json.loads(FINGERPRINT_PATH.read_text())
    got = fingerprint()
    assert sorted(got) == sorted(expected), (
        "the registered ids, action modes or fingerprint episodes changed: run "
        "`python -m tests.hand_env.fingerprint --write` once the ids are versioned"
    )
    changed: dict[str, list[str]] = {}
    for key, values in expected.items():
        found = differences(values, got[key])
        if found:
            changed[key] = found
    ids = sorted({key.split("/")[0] for key in changed})
    assert not changed, (
        f"the behaviour of {', '.join(ids)} changed ({len(changed)} of {len(expected)} "
        "fingerprint episodes). A change of what an id simulates, observes, rewards or counts "
        "as success needs a new version of that id (ToolGrasp-v0 -> ToolGrasp-v1) and a "
        "CHANGELOG entry saying what changed; then `python -m tests.hand_env.fingerprint --write`. "
        + "; ".join(f"{k}: {', '.join(v)}" for k, v in sorted(changed.items())[:6])
    )
