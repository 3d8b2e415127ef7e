"""Counts of the source's shape (not a test): functions over 60 lines, functions with
10 or more parameters, `# fmt: skip` lines, and the lines of the longest modules.

A function's lines run from its `def` to its last line; its parameters leave out self
and cls. Over src/trajgen by default.

python scripts/code_counts.py [--json] [ROOT]
"""

from __future__ import annotations

import argparse
import ast
import json
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "src" / "trajgen"


def _params(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    a = fn.args
    names = [x.arg for x in (*a.posonlyargs, *a.args, *a.kwonlyargs)]
    return len([n for n in names if n not in ("self", "cls")])


def counts(root: Path) -> dict[str, object]:
    """The shape of every module under root."""
    long_fns: list[str] = []
    many_params: list[str] = []
    skips = 0
    modules: list[tuple[int, str]] = []
    for path in sorted(root.rglob("*.py")):
        text = path.read_text()
        rel = str(path.relative_to(root.parent))
        skips += len(re.findall(r"#\s*fmt:\s*skip", text))
        modules.append((text.count("\n"), rel))
        for node in ast.walk(ast.parse(text)):
            if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                continue
            where = f"{rel}:{node.lineno} {node.name}"
            lines = (node.end_lineno or node.lineno) - node.lineno + 1
            if lines > 60:
                long_fns.append(f"{where} ({lines} lines)")
            if _params(node) >= 10:
                many_params.append(f"{where} ({_params(node)} parameters)")
    return {
        "functions_over_60_lines": len(long_fns),
        "functions_with_10_or_more_parameters": len(many_params),
        "fmt_skip": skips,
        "long_functions": long_fns,
        "many_parameters": many_params,
        "longest_modules": [f"{n} {m}" for n, m in sorted(modules, reverse=True)[:10]],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("root", nargs="?", type=Path, default=ROOT)
    args = ap.parse_args()
    out = counts(args.root)
    if args.json:
        print(json.dumps(out))
        return
    for key, value in out.items():
        if isinstance(value, list):
            print(f"{key}:")
            for item in value:
                print(f"  {item}")
        else:
            print(f"{key}: {value}")


if __name__ == "__main__":
    main()
