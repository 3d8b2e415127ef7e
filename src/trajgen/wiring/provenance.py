"""What ran an episode, and where: the git state of the source tree, trajgen's and the
packages' versions, Python, the platform, the CPU model and the GL renderer."""

from __future__ import annotations

import platform
import subprocess
import sys
from functools import cache
from importlib import metadata
from pathlib import Path

from trajgen import __version__
from trajgen.agent.record import Provenance
from trajgen.sim.gl_info import gl_renderer

__all__ = ["PACKAGES", "Provenance", "provenance"]

PACKAGES: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("mujoco", ("mujoco",)),
    ("numpy", ("numpy",)),
    ("opencv", ("opencv-python-headless", "opencv-python", "opencv-contrib-python")),
    ("openai", ("openai",)),
    ("anthropic", ("anthropic",)),
    ("torch", ("torch",)),
)
"""The packages whose versions a record names: (name in the record, distributions that
provide it, the first installed one counts). torch only where it was imported."""


@cache
def _git() -> tuple[str | None, bool | None]:
    """(commit, dirty) of the trajgen source tree; (None, None) outside a checkout."""
    root = Path(__file__).resolve().parents[3]
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=root,
            capture_output=True,
            text=True,
            check=True,
            timeout=10,
        ).stdout.strip()
        status = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=root,
            capture_output=True,
            text=True,
            check=True,
            timeout=10,
        ).stdout
    except (OSError, subprocess.SubprocessError):
        return None, None
    return commit or None, bool(status.strip())


@cache
def _installed(distributions: tuple[str, ...]) -> str | None:
    for name in distributions:
        try:
            return metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return None


@cache
def _cpu() -> str | None:
    """The CPU's model name (from /proc/cpuinfo on Linux, else what platform says)."""
    try:
        with Path("/proc/cpuinfo").open(encoding="utf-8", errors="replace") as f:
            for line in f:
                key, _, value = line.partition(":")
                if key.strip() in ("model name", "Hardware", "Processor") and value.strip():
                    return value.strip()
    except OSError:
        pass
    return platform.processor() or None


def _packages() -> dict[str, str]:
    found = {}
    for name, distributions in PACKAGES:
        if name == "torch" and "torch" not in sys.modules:
            continue
        version = _installed(distributions)
        if version is not None:
            found[name] = version
    return found


def provenance() -> Provenance:
    """The code, packages and machine of this process (the git state, versions and CPU
    read once per process; the GL renderer once the process has rendered)."""
    commit, dirty = _git()
    return Provenance(
        commit=commit,
        dirty=dirty,
        trajgen=__version__,
        packages=_packages(),
        python=platform.python_version(),
        platform=platform.platform(),
        cpu=_cpu(),
        gl_renderer=gl_renderer(),
    )
