"""Lines of code per module of the package (docstrings, comments and blank lines left out),
and of each class, largest first.

python scripts/dev/code_size.py            # modules over 400 lines, and ToolGraspEnv
python scripts/dev/code_size.py --all      # every module
"""

from __future__ import annotations

import argparse
import ast
import io
import tokenize
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("hand_env", "policies")


def code_lines(source: str, first: int = 1, last: int | None = None) -> int:
    """Lines between ``first`` and ``last`` (1-based, inclusive) holding code: not blank, not
    only a comment, not part of a docstring."""
    tree = ast.parse(source)
    doc_lines: set[int] = set()
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr):
            value = body[0].value
            if isinstance(value, ast.Constant) and isinstance(value.value, str):
                doc_lines.update(range(body[0].lineno, (body[0].end_lineno or 0) + 1))
        if isinstance(node, (ast.ClassDef, ast.Module)):
            # attribute docstrings: a string statement after an assignment
            for stmt in node.body[1:]:
                if (
                    isinstance(stmt, ast.Expr)
                    and isinstance(stmt.value, ast.Constant)
                    and isinstance(stmt.value.value, str)
                ):
                    doc_lines.update(range(stmt.lineno, (stmt.end_lineno or 0) + 1))
    lines: set[int] = set()
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type in (
            tokenize.COMMENT,
            tokenize.NL,
            tokenize.NEWLINE,
            tokenize.INDENT,
            tokenize.DEDENT,
            tokenize.ENDMARKER,
        ):
            continue
        for line in range(tok.start[0], tok.end[0] + 1):
            if line not in doc_lines:
                lines.add(line)
    last = last if last is not None else len(source.splitlines())
    return sum(1 for line in lines if first <= line <= last)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--all", action="store_true", help="every module, not only the big")
    parser.add_argument("--limit", type=int, default=400)
    args = parser.parse_args()
    rows = []
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            source = path.read_text()
            rows.append((code_lines(source), len(source.splitlines()), path.relative_to(ROOT)))
    rows.sort(reverse=True)
    print("| module | lines of code | lines |\n|---|---|---|")
    for code, total, path in rows:
        if args.all or code > args.limit:
            print(f"| {path} | {code} | {total} |")
    print(f"\nmodules over {args.limit} lines of code: {sum(c > args.limit for c, _, _ in rows)}")
    source = (ROOT / "hand_env" / "env.py").read_text()
    for node in ast.parse(source).body:
        if isinstance(node, ast.ClassDef) and node.name == "ToolGraspEnv":
            n = code_lines(source, node.lineno, node.end_lineno)
            print(f"ToolGraspEnv: {n} lines of code besides its docstring")


if __name__ == "__main__":
    main()
