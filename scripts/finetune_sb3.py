"""Train an SB3 agent on ToolGrasp-v0: a residual on the BPNN's plan, or from scratch.

    python scripts/finetune_sb3.py --mode residual --bpnn results/bpnn.pt --steps 200000 \\
        --out runs/ppo_residual
    python scripts/finetune_sb3.py --mode fingertip --steps 200000 --out runs/ppo_fingertip

The command line of :func:`policies.rl.training.train` (see that module for what a run writes
in --out): every field of :class:`~policies.rl.training.RunConfig` is a flag, with its default
and its documentation (``--help``). Running the same command again resumes from the last
checkpoint, and a larger --steps extends a finished run, keeping its logs and evaluations; a
command with other settings for the same --out is refused with the difference named.
"""

from __future__ import annotations

import argparse
import json
import sys

from hand_env.tools import SPLITS
from policies.benchmark.cli import add_config_arguments, config_from_arguments
from policies.rl.training import ALGOS, MODES, RunConfig, TrainingError, train


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_config_arguments(
        parser,
        RunConfig,
        choices={"mode": MODES, "algo": ALGOS, "train_tools": SPLITS, "eval_tools": SPLITS},
    )
    # the earlier spelling of --no-progress-bar
    parser.add_argument(
        "--no-progress", dest="progress_bar", action="store_false", help=argparse.SUPPRESS
    )
    args = parser.parse_args(argv)
    try:
        summary = train(config_from_arguments(RunConfig, args))
    except TrainingError as err:
        parser.error(str(err))
    print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
