"""The built wheel carries the MJCF assets, and an installed hand loads from any directory."""

from __future__ import annotations

import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-q",
            "-w",
            str(out),
            str(ROOT),
        ],
        check=True,
        capture_output=True,
    )
    (path,) = out.glob("toolgrasp-*.whl")
    return path


@pytest.mark.integration
def test_wheel_lists_the_assets(wheel: Path) -> None:
    names = set(zipfile.ZipFile(wheel).namelist())
    for asset in ("hand.xml", "scene.xml", "README.md"):
        assert f"hand_env/assets/hand/{asset}" in names
    assert "hand_env/py.typed" in names
    assert any(n.startswith("policies/") for n in names)


@pytest.mark.integration
def test_unpacked_wheel_loads_the_hand_elsewhere(wheel: Path, tmp_path: Path) -> None:
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    code = (
        "import hand_env, hand_env.sim.hand as h; "
        f"assert str(h.assets_dir()).startswith({str(site)!r}), h.assets_dir(); "
        "m = h.load_hand_model(scene=True); print(m.nu)"
    )
    # -S: no site processing, so no editable-install finder can shadow the unpacked wheel;
    # the dependencies come from this interpreter's site-packages, added by hand.
    paths = [str(site), sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]]
    result = subprocess.run(
        [sys.executable, "-S", "-c", f"import sys; sys.path[:0] = {paths!r}; {code}"],
        cwd=elsewhere,
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "21"


@pytest.mark.integration
def test_the_wheel_ships_the_baselines_and_the_papers_example_runs_from_it(
    wheel: Path, tmp_path: Path
) -> None:
    """Installed from the wheel, the shipped BPNN plans the paper's clamp with no training."""
    names = set(zipfile.ZipFile(wheel).namelist())
    assert "policies/shipped/manifest.json" in names
    assert any(n.startswith("policies/shipped/bpnn_ToolGrasp-v0_seed0") for n in names)
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    code = (
        "import numpy as np; from hand_env import Clamp; "
        "from policies.bpnn.network import BPNNPolicy; "
        "from policies.shipped import SHIPPED, baseline_file; "
        f"assert str(SHIPPED).startswith({str(site)!r}), SHIPPED; "
        "tool = Clamp(size_x=0.0083, size_y=0.0147, open_angle=np.radians(0.9)); "
        "plan = BPNNPolicy.load(baseline_file('bpnn')).plan(tool.features().as_array()); "
        "print(plan.verdict)"
    )
    paths = [str(site), sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]]
    result = subprocess.run(
        [sys.executable, "-S", "-c", f"import sys; sys.path[:0] = {paths!r}; {code}"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "ok"  # the paper's closed clamp belongs to the clamp style
