"""The code an episode ran: the git commit of the source tree and whether it was dirty."""

from __future__ import annotations

import subprocess
from dataclasses import dataclass
from functools import cache
from pathlib import Path

__all__ = ["Provenance", "provenance"]


@dataclass(frozen=True)
class Provenance:
    """The code an episode ran: git commit (None outside a checkout) and uncommitted changes."""

    commit: str | None
    dirty: bool | None


@cache
def provenance() -> Provenance:
    """The git state of the trajgen source tree (cached per process)."""
    root = Path(__file__).resolve().parents[3]
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, check=True,
            timeout=10,
        ).stdout.strip()  # fmt: skip
        status = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
            capture_output=True, text=True, check=True, timeout=10,
        ).stdout  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return Provenance(None, None)
    return Provenance(commit or None, bool(status.strip()))
