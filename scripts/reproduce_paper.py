"""The paper's scenarios through the BPNN and the IK, beside the paper's Tables 2 and 4.

    MUJOCO_GL=egl python scripts/reproduce_paper.py --checkpoint results/bpnn.pt --out results/paper

For each scenario of the paper (a cylinder, a square box, a plate; the clamp closed at 0.9 deg
with Table 1's sizes and open at 21 deg with Table 3's) the BPNN plans fingertip targets, the
IK turns them into joint angles, and the hand grasps the tool in ToolGrasp-v0 (fingertip
mode; the use task, where each clamp's opening is its commanded state, 0.03 and 0.7 of the
widest; ``--task hold``: the hold task, where it is only the clamp's starting opening).
Prints the joint angles of joints 1-3 of fingers 1-5 (finger 1 = thumb), beside the paper's
tables for the clamps, then the change from the closed clamp's grasp to the open one's, joint
by joint, beside the paper's (differences cancel the joint zeros, which the paper does not
give), and writes a PNG of each grasp at the end of the close phase.

Joint correspondence. The paper's fingers have three flexion joints; ours have an abduction
joint besides. Fingers 2-5 (index to little): joints 1-3 = MCP flexion, PIP, DIP. Finger 1
(thumb): joints 1-3 = CMC opposition (``thumb_cmc_abd``), MCP flexion, IP. The paper does not
give its joint zeros; ours are the straight hand (thumb: its rest frame, 40 % of the way from
lying beside the palm to facing the fingers).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np

from hand_env import ToolGraspEnv, tool_split
from hand_env.control.ik import FingertipIK
from hand_env.sim.hand import FINGERS, load_hand_model
from hand_env.tasks import IN_HAND_TASKS, commanded_states
from policies.benchmark.files import write_text
from policies.benchmark.provenance import markdown_footer, provenance
from policies.bpnn.network import BPNNPolicy
from policies.registry import PolicyError, PolicySpec, build_policy

SCENARIOS = ("cylinder", "square box", "plate", "clamp closed 0.9 deg", "clamp open 21 deg")
PAPER_TABLES = {  # degrees, joints 1-3 of fingers 1-5 (Table 2: closed, Table 4: open)
    "clamp closed 0.9 deg": [
        [103.3, 98.4, 88.6],
        [25.1, 68.9, 100.2],
        [29.6, 70.4, 90.4],
        [15.1, 69.8, 80.2],
        [10.3, 40.2, 90.7],
    ],
    "clamp open 21 deg": [
        [102.9, 98.2, 89.1],
        [-5.2, 29.8, 90.4],
        [0.3, 27.6, 89.7],
        [5.4, 0.1, 88.9],
        [5.1, 0.3, 10.2],
    ],
}
PAPER_JOINTS = {
    "thumb": ("thumb_cmc_abd", "thumb_mcp", "thumb_ip"),
    **{f: (f"{f}_mcp", f"{f}_pip", f"{f}_dip") for f in FINGERS[1:]},
}


def paper_angles(joint_names: tuple[str, ...], q: np.ndarray) -> np.ndarray:
    """(5, 3) degrees of the joints that correspond to the paper's joints 1-3."""
    index = {n[3:]: i for i, n in enumerate(joint_names)}
    return np.degrees([[q[index[j]] for j in PAPER_JOINTS[f]] for f in FINGERS])


def change_agreement(ours_closed: np.ndarray, ours_open: np.ndarray) -> tuple[int, int, str]:
    """Opening the clamp, joint by joint: how many of the joints of fingers 2-5 that move more
    than 5 deg in the paper (Table 4 - Table 2) move the paper's way by at least a third of its
    change in ours; returns (agreeing, counted, a Markdown table). Differences cancel the joint
    zeros, which the paper does not give."""
    paper = np.array(PAPER_TABLES["clamp open 21 deg"]) - np.array(
        PAPER_TABLES["clamp closed 0.9 deg"]
    )
    ours = np.asarray(ours_open) - np.asarray(ours_closed)
    lines = [
        "| finger | joint | paper: open - closed (deg) | ours | counted | agrees |",
        "|---|---|---|---|---|---|",
    ]
    agreeing = counted = 0
    for f, finger in enumerate(FINGERS):
        for j in range(3):
            p, o = float(paper[f, j]), float(ours[f, j])
            count = f > 0 and abs(p) > 5.0
            agree = count and np.sign(o) == np.sign(p) and abs(o) >= abs(p) / 3
            counted += count
            agreeing += agree
            mark = ("yes" if agree else "no") if count else "-"
            lines.append(
                f"| {f + 1} {finger} | {j + 1} | {p:+.1f} | {o:+.1f} | {'yes' if count else 'no'} "
                f"| {mark} |"
            )
    return agreeing, counted, "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", type=Path, required=True, help="BPNN checkpoint")
    parser.add_argument("--out", type=Path, default=Path("results/paper"))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--task", choices=IN_HAND_TASKS, default="use", help="the env's task")
    args = parser.parse_args(argv)
    started = time.time()
    spec = PolicySpec(
        "bpnn",
        bpnn=str(args.checkpoint),
        task=args.task,
        servo=False,  # the network's own fingertips, as the paper drives them
        env_kwargs={"render_mode": "rgb_array", "width": 480, "height": 360},
    )
    try:
        policy, env = build_policy(spec)
    except PolicyError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    assert isinstance(policy, BPNNPolicy) and isinstance(env, ToolGraspEnv)
    args.out.mkdir(parents=True, exist_ok=True)
    lines = [
        "| scenario | finger | ours: joint 1, 2, 3 (deg) | paper | deviation |",
        "|---|---|---|---|---|",
    ]
    planned: dict[str, np.ndarray] = {}
    ik = FingertipIK(load_hand_model())
    for name, tool in zip(SCENARIOS, tool_split("paper"), strict=True):
        options: dict[str, object] = {"tool": tool}
        if args.task == "use" and commanded_states(tool):
            options["target_state"] = tool.open_state()  # the scenario's opening, commanded
        obs, _ = env.reset(seed=args.seed, options=options)
        features = env.task.features(env.tool, env.target_state)  # what the network reads
        plan = policy.plan(features.as_array().astype(np.float64))
        solved = ik.solve(plan.fingertips)
        angles = planned[name] = paper_angles(env.joint_names, solved.qpos)
        action, _ = policy.predict(obs)
        image = None
        success = False
        for step in range(env.schedule.length):
            obs, _, terminated, truncated, info = env.step(action)
            if step == env.schedule.reference_step - 1:
                image = env.render()
            if terminated or truncated:
                success = bool(info["is_success"])
                break
        print(
            f"\n{name}: R = {1000 * features.envelope_radius:.1f} mm, gesture {plan.gesture} "
            f"({plan.verdict}), IK residual {1000 * solved.error.max():.1f} mm, "
            f"episode success {success}"
        )
        paper = PAPER_TABLES.get(name)
        for f, finger in enumerate(FINGERS):
            ours = ", ".join(f"{a:6.1f}" for a in angles[f])
            if paper is None:
                lines.append(f"| {name} | {f + 1} {finger} | {ours} | - | - |")
            else:
                dev = ", ".join(f"{a - p:+6.1f}" for a, p in zip(angles[f], paper[f], strict=True))
                ref = ", ".join(f"{p:6.1f}" for p in paper[f])
                lines.append(f"| {name} | {f + 1} {finger} | {ours} | {ref} | {dev} |")
        if image is not None:
            from PIL import Image

            png = args.out / f"{name.replace(' ', '_').replace('.', '_')}.png"
            Image.fromarray(image).save(png)
    agreeing, counted, change = change_agreement(
        planned["clamp closed 0.9 deg"], planned["clamp open 21 deg"]
    )
    summary = (
        f"Opening the clamp: {agreeing} of the {counted} joints of fingers 2-5 that move more "
        "than 5 deg in the paper move its way by at least a third of its change in ours."
    )
    table = "\n".join(lines) + "\n\n" + change + "\n\n" + summary
    print("\n" + table)
    footer = markdown_footer(provenance(None, started))
    write_text(args.out / "joint_angles.md", table + "\n" + footer)
    print(f"\nwrote {args.out}/joint_angles.md and one PNG per scenario")
    return 0


if __name__ == "__main__":
    sys.exit(main())
