"""Copy a main job's baselines into the package (``policies/shipped/``) with their manifest.

    python scripts/dev/ship_baselines.py --run results --data data

Takes the use task's training knowledge base, the BPNN of every seed, the table's wrist head
and each agent's kept model (``best_model.zip``) of both envs, and writes
``policies/shipped/manifest.json``: each file's env id, seed, sha256 and bytes, the residual's
scale, the test split's headline that seed gave in the run, and the package, MuJoCo and commit
the run was made with. The files of an earlier run are removed: the networks are trained
again, and an older id's agents acted on the old ones.
"""

from __future__ import annotations

import argparse
import hashlib
import importlib.metadata
import json
import shutil
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "policies" / "shipped"
IN_HAND = "ToolGrasp-v0"
LIMIT = 20 * 2**20  # (bytes) what the package may carry


def _headline(report: dict[str, Any], env_id: str, name: str, seed: int) -> float | None:
    spread = report["envs"].get(env_id, {}).get("seeds", {}).get(name, {}).get("test")
    if not spread or seed not in spread["seeds"]:
        return None
    return float(spread["success_rate"][spread["seeds"].index(seed)])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", type=Path, required=True, help="the main job's --out")
    parser.add_argument("--data", type=Path, required=True, help="the main job's --data")
    args = parser.parse_args(argv)
    report = json.loads((args.run / "benchmark.json").read_text())
    record = report["provenance"]
    tables = [e for e, part in report["envs"].items() if part.get("task") == "table"]
    if len(tables) != 1:
        print(f"error: the run has table envs {tables}: expected one", file=sys.stderr)
        return 2
    table = tables[0]
    seeds = report["envs"][IN_HAND]["seeds"]["bpnn"]["test"]["seeds"]
    wanted: list[tuple[str, str, int, Path]] = [
        ("knowledge_base", IN_HAND, 0, args.data / "use" / "train.npz"),
        ("wrist_head", table, 0, args.run / "table_head.json"),
    ]
    for seed in seeds:
        name = "bpnn.pt" if seed == report["seed"] else f"bpnn_seed{seed}.pt"
        wanted.append(("bpnn", IN_HAND, seed, args.run / name))
        for env_id, runs in ((IN_HAND, args.run / "runs"), (table, args.run / "runs" / "table")):
            for kind in ("bpnn+ppo", "ppo"):
                folder = runs / kind.replace("+", "_") / f"seed{seed}"
                wanted.append((kind, env_id, seed, folder / "best_model.zip"))
    missing = [str(p) for *_, p in wanted if not p.is_file()]
    if missing:
        print(f"error: the run lacks {missing}", file=sys.stderr)
        return 2
    files = []
    SHIPPED.mkdir(parents=True, exist_ok=True)
    for kind, env_id, seed, source in wanted:
        target = f"{kind.replace('+', '_')}_{env_id}_seed{seed}{source.suffix}"
        shutil.copyfile(source, SHIPPED / target)
        data = (SHIPPED / target).read_bytes()
        entry: dict[str, Any] = {
            "kind": kind,
            "env_id": env_id,
            "seed": seed,
            "file": target,
            "sha256": hashlib.sha256(data).hexdigest(),
            "bytes": len(data),
        }
        if kind == "bpnn+ppo":
            config = json.loads((source.parent / "config.json").read_text())
            entry["residual_scale"] = float(config["residual_scale"])
        for env in (IN_HAND, table) if kind == "bpnn" else (env_id,):
            headline = _headline(report, env, kind, seed)
            if headline is not None:
                entry.setdefault("test_mean_over_conditions", {})[env] = headline
        files.append(entry)
    shipping = {e["file"] for e in files}
    for stale in sorted(SHIPPED.glob("*_seed*.*")):  # an earlier run's, of an older id
        if stale.name not in shipping:
            stale.unlink()
    total = sum(e["bytes"] for e in files)
    if total > LIMIT:
        print(f"error: {total} bytes to ship, over {LIMIT}", file=sys.stderr)
        return 2
    manifest = {
        "package": importlib.metadata.version("toolgrasp"),
        "mujoco": record["packages"]["mujoco"],
        "commit": record["git"]["commit"],
        "rl_steps": report["steps"],
        "files": files,
    }
    (SHIPPED / "manifest.json").write_text(json.dumps(manifest, indent=1) + "\n")
    from policies import shipped

    shipped.manifest.cache_clear()
    manifest["quick"] = shipped.quick_check()  # the reference of toolgrasp-eval --quick
    (SHIPPED / "manifest.json").write_text(json.dumps(manifest, indent=1) + "\n")
    print(f"shipped {len(files)} files, {total / 2**20:.1f} MB, into {SHIPPED}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
