"""Render docs/cli.md, the command-line reference, from the `trajgen` command's own help.

Every subcommand that `trajgen --help` lists (and each command of a group among them) is
run with `--help` through the entry point
that pyproject.toml declares (`[project.scripts] trajgen`), so the page shows exactly the
options and help text the command has; nothing here is written by hand. The help is
rendered plain (the layout a narrow terminal gets, not rich's boxes), in a fixed width,
without API keys or trajgen settings in the environment, so the page is the same on every
machine.

    python scripts/cli_reference.py           # rewrite docs/cli.md
    python scripts/cli_reference.py --check   # exit 1 if docs/cli.md is not up to date
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import tomllib
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAGE = ROOT / "docs" / "cli.md"
WIDTH = "100"
"""Terminal columns the help is rendered at (click wraps at 80 within it)."""

_COMMAND_ROW = re.compile(r"^  (?P<name>[a-z][a-z0-9-]*)\s")
_KEPT_ENV = ("PATH", "HOME", "LANG", "LC_ALL", "SYSTEMROOT", "TMPDIR")

HEADER = """\
# Command-line reference

Every `trajgen` command with its options, as `trajgen COMMAND --help` prints them. This
page is generated from the command itself (`make cli-reference` rewrites it; a test fails
when it differs from what the command prints), so it cannot fall behind the options.
"""


def entry_point() -> tuple[str, str]:
    """(module, function) of the `trajgen` console script declared in pyproject.toml."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    target = project["scripts"]["trajgen"]
    module, _, function = target.partition(":")
    if not function:
        raise SystemExit(f"pyproject.toml: the trajgen script {target!r} is not module:function")
    return module, function


def _environment() -> dict[str, str]:
    """A neutral environment: no keys, no TRAJGEN_* settings; this interpreter's sys.path."""
    env = {k: v for k, v in os.environ.items() if k in _KEPT_ENV}
    env.update(
        COLUMNS=WIDTH,
        TYPER_USE_RICH="0",
        NO_COLOR="1",
        TERM="dumb",
        MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"),
        PYTHONPATH=os.pathsep.join(p for p in sys.path if p),
    )
    return env


def help_text(*args: str) -> str:
    """What `trajgen ARGS --help` prints, run through the declared entry point."""
    module, function = entry_point()
    code = f"import sys; sys.argv[0] = 'trajgen'; from {module} import {function}; {function}()"
    with tempfile.TemporaryDirectory() as cwd:
        done = subprocess.run(
            [sys.executable, "-c", code, *args, "--help"],
            cwd=cwd,
            env=_environment(),
            capture_output=True,
            text=True,
            timeout=120,
            check=False,
        )
    if done.returncode != 0:
        raise SystemExit(f"trajgen {' '.join(args)} --help failed:\n{done.stderr}")
    return "\n".join(line.rstrip() for line in done.stdout.strip("\n").splitlines())


def subcommands(root_help: str) -> list[str]:
    """The command names listed under "Commands:" in the root help, in its order."""
    lines = root_help.splitlines()
    try:
        start = lines.index("Commands:") + 1
    except ValueError:
        raise SystemExit("trajgen --help lists no 'Commands:' section") from None
    names = []
    for line in lines[start:]:
        if line and not line.startswith(" "):
            break
        if match := _COMMAND_ROW.match(line):
            names.append(match["name"])
    return names


def _summary(text: str) -> str:
    """The first paragraph of a command's help (after its usage line), on one line."""
    paragraphs = [p for p in text.split("\n\n")[1:] if p.strip()]
    return " ".join(paragraphs[0].split()).replace("|", "\\|") if paragraphs else ""


def render() -> str:
    """The whole page."""
    root = help_text()
    names = subcommands(root)
    with ThreadPoolExecutor(max_workers=4) as pool:
        helps = dict(zip(names, pool.map(help_text, names), strict=True))
    out = [HEADER, "| command | what it does |", "|---|---|"]
    out += [f"| [`trajgen {n}`](#trajgen-{n}) | {_summary(helps[n])} |" for n in names]
    out += ["", "## trajgen", "", "```text", root, "```", ""]
    for name in names:
        out += [f"## trajgen {name}", "", "```text", helps[name], "```", ""]
        if "\nCommands:\n" in helps[name]:  # a group: each of its commands too
            for sub in subcommands(helps[name]):
                out += [f"## trajgen {name} {sub}", "", "```text", help_text(name, sub), "```", ""]
    return "\n".join(out)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only compare with docs/cli.md")
    args = parser.parse_args()
    page = render()
    if args.check:
        if not PAGE.exists() or PAGE.read_text() != page:
            print(f"{PAGE.relative_to(ROOT)} is out of date: run make cli-reference")
            return 1
        return 0
    PAGE.write_text(page)
    print(f"wrote {PAGE.relative_to(ROOT)} ({len(page.splitlines())} lines)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
