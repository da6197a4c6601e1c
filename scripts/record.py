"""Record ToolGrasp episodes as a video (MP4, or GIF), with the phase and the gates on them.

    MUJOCO_GL=egl python scripts/record.py --policy planner --task use --tool gun \\
        --target-state 0 --out gun_carry.mp4
    MUJOCO_GL=egl python scripts/record.py --policy bpnn --bpnn results/bpnn.pt --tool test:5 \\
        --out bpnn.gif
    MUJOCO_GL=egl python scripts/record.py --policy bpnn+ppo --bpnn results/bpnn.pt \\
        --agent results/runs/residual/seed0 --tool test:5 --out residual.mp4

Every policy is built by :func:`policies.registry.build_policy`, as the benchmark builds it
(an agent is its run's ``best_model.zip``). Needs the ``video`` extra (``pip install
".[video]"``: moviepy, which also makes Gymnasium's ``RecordVideo`` work). ``--tool`` is a kind
(``clamp``, ``gun``, ``stick/flashlight``, ..., with its default sizes) or ``SPLIT:INDEX`` (a
tool of a named split); ``--then TOOL=STATE`` (repeatable) appends a further episode of that
tool under that command (``TOOL=`` for the default), one after the other in the same file.
Each frame shows the phase and time, the tool's state against the command, every contact gate
of the use task and whether the episode counts as a success so far. The file is written atomically.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

from hand_env import ToolGraspEnv, tool_split  # noqa: E402
from hand_env.tasks import TASK_NAMES, commanded_states  # noqa: E402
from hand_env.tools import KINDS, SPLITS, Stick, ToolSpec  # noqa: E402

POLICIES = ("random", "scripted", "planner", "bpnn", "bpnn+ppo", "ppo")


def tool_from_text(text: str) -> ToolSpec:
    """A tool named by its kind (default sizes) or ``SPLIT:INDEX``."""
    if ":" in text:
        split, _, index = text.partition(":")
        if split not in SPLITS or not index.isdigit():
            raise ValueError(f"--tool {text!r}: expected SPLIT:INDEX with SPLIT one of {SPLITS}")
        tools = tool_split(split)
        if int(index) >= len(tools):
            raise ValueError(f"--tool {text!r}: the {split} split has {len(tools)} tools")
        return tools[int(index)]
    if text.startswith("stick/"):
        return Stick(variant=text.split("/", 1)[1])
    if text in KINDS:
        return KINDS[text]()
    raise ValueError(f"--tool {text!r}: expected one of {sorted(KINDS)}, stick/VARIANT or SPLIT:I")


def make_policy(args: argparse.Namespace) -> tuple[Any, gym.Env]:
    """The policy and its env, built by the registry as the benchmark builds them (the
    planner and the BPNN with the trigger servo; an agent's run's ``best_model.zip``)."""
    from policies.registry import PolicyError, PolicySpec, build_policy

    scale, agent = 0.0, ""
    if args.policy in ("bpnn", "bpnn+ppo") and args.bpnn is None:
        raise ValueError(f"--policy {args.policy} needs --bpnn CHECKPOINT")
    if args.policy in ("bpnn+ppo", "ppo"):
        from policies.rl.training import saved_run_config

        saved = None if args.agent is None else saved_run_config(args.agent)
        if saved is None:
            raise ValueError(
                f"--policy {args.policy} needs --agent RUN_FOLDER (a finetune_sb3.py run's "
                "folder, with its best_model.zip and config.json)"
            )
        agent = str(Path(args.agent) / "best_model.zip")
        scale = float(saved.get("residual_scale", 0.0))
    spec = PolicySpec(
        args.policy,
        seed=args.seed,
        bpnn=str(args.bpnn or ""),
        head=str(args.head or ""),
        agent=agent,
        residual_scale=scale,
        task=args.task,
        env_kwargs={"width": args.width, "height": args.height, "render_mode": "rgb_array"},
    )
    try:
        return build_policy(spec)
    except PolicyError as err:
        raise ValueError(str(err)) from None


def overlay(frame: np.ndarray, lines: list[str]) -> np.ndarray:
    """The frame with ``lines`` written in its top-left corner on a dark band."""
    from PIL import Image, ImageDraw

    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image)
    height = 12 * len(lines) + 6
    draw.rectangle([0, 0, image.width, height], fill=(0, 0, 0))
    for i, line in enumerate(lines):
        draw.text((4, 3 + 12 * i), line, fill=(255, 255, 255))
    return np.asarray(image)


def caption(env: ToolGraspEnv, info: dict[str, Any], step: int) -> list[str]:
    state = f"state {info['tool_state']:.2f}"
    if "use_condition" in info and commanded_states(env.tool):
        state += f" -> {info['target_state']:.2f} ({info['use_condition']})"
    gates = info.get("gates", {})
    gate_text = " ".join(f"{name} {'ok' if ok else 'NO'}" for name, ok in gates.items())
    return [
        f"{info['phase']}  t = {step * env.dt:.2f} s  {env.tool.topology}",
        state + ("" if not gate_text else f"  {gate_text}"),
        f"success {info['is_success']}  held {info['held']}",
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", required=True, choices=POLICIES)
    parser.add_argument("--task", default="use", choices=TASK_NAMES)
    parser.add_argument("--tool", default="gun", help="a kind, stick/VARIANT or SPLIT:INDEX")
    parser.add_argument("--target-state", type=float, default=None, help="the command")
    parser.add_argument("--bpnn", type=Path, help="BPNN checkpoint (bpnn, bpnn+ppo)")
    parser.add_argument("--head", type=Path, help="the BPNN's wrist head (--task table)")
    parser.add_argument("--agent", type=Path, help="an agent's run folder (bpnn+ppo, ppo)")
    parser.add_argument(
        "--then",
        action="append",
        default=[],
        metavar="TOOL=STATE",
        help="a further episode: its tool and command (repeatable)",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--width", type=int, default=320)
    parser.add_argument("--height", type=int, default=240)
    parser.add_argument("--frame-step", type=int, default=1, help="keep every n-th frame")
    parser.add_argument("--out", type=Path, required=True, help="x.mp4 or x.gif")
    args = parser.parse_args(argv)
    if args.out.suffix not in (".mp4", ".gif"):
        parser.error(f"--out {args.out}: expected a .mp4 or .gif path")
    if args.frame_step < 1:
        parser.error(f"--frame-step {args.frame_step}: expected at least 1")
    try:
        from moviepy import ImageSequenceClip
    except ImportError:
        print('error: recording needs the video extra: pip install ".[video]"', file=sys.stderr)
        return 2
    episodes: list[tuple[str, float | None]] = [(args.tool, args.target_state)]
    for text in args.then:
        name, sep, state = text.rpartition("=")
        try:
            episodes.append((name, float(state) if state else None))
        except ValueError:
            sep = ""
        if not sep or not name:
            parser.error(f"--then {text!r}: expected TOOL=STATE, e.g. test:5=0 (or test:5=)")
    try:
        tools = [tool_from_text(text) for text, _ in episodes]
        policy, env = make_policy(args)
        base: Any = env.unwrapped
        frames: list[np.ndarray] = []
        conditions: list[str] = []
        for tool, (_, target) in zip(tools, episodes, strict=True):
            options: dict[str, Any] = {"tool": tool}
            if target is not None:
                options["target_state"] = target
            obs, info = env.reset(seed=args.seed, options=options)
            getattr(policy, "reset", lambda: None)()  # an SB3 agent has no episode state
            frames.append(overlay(base.render(), caption(base, info, 0)))
            step = 0
            while True:
                start = np.array([step == 0])
                action, _ = policy.predict(obs, episode_start=start, deterministic=True)
                obs, _, terminated, truncated, info = env.step(action)
                step += 1
                frames.append(overlay(base.render(), caption(base, info, step)))
                if terminated or truncated:
                    break
            conditions.append(f"{info.get('use_condition', '')} success {info['is_success']}")
    except ValueError as err:
        parser.error(str(err))
    frames = frames[:: args.frame_step]
    fps = 1.0 / (base.dt * args.frame_step)
    clip = ImageSequenceClip(frames, fps=fps)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_name(f"{args.out.stem}.tmp{args.out.suffix}")
    if args.out.suffix == ".gif":
        clip.write_gif(str(tmp), fps=fps, logger=None)
    else:
        clip.write_videofile(str(tmp), fps=fps, codec="libx264", audio=False, logger=None)
    os.replace(tmp, args.out)
    print(f"{args.out}: {len(frames)} frames at {fps:g} Hz; " + "; ".join(conditions))
    return 0


if __name__ == "__main__":
    sys.exit(main())
