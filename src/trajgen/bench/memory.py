"""Whether a sweep's episodes in flight fit in this machine's memory, before it starts them.

The figures are benchmarks/episode_concurrency.py's, on real episodes of four task kinds
(video off): the PSS (proportional set size) of the worker processes and their sandboxes,
fitted as a base per worker plus a share per episode in flight. A local sweep whose
estimate exceeds the memory the kernel says is available is refused with both numbers and
the most episodes per worker that fit, instead of swapping the machine.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from trajgen.errors import InvalidValueError

__all__ = [
    "EPISODE_MB",
    "WORKER_MB",
    "MemoryEstimate",
    "available_mb",
    "check_memory",
    "estimate_mb",
]

WORKER_MB = 450.0
"""MB of PSS a worker process holds besides its episodes (interpreter, libraries, caches,
what its first episode leaves, its share of the start's burst), fitted with EPISODE_MB
above every peak measured."""
EPISODE_MB = 120.0
"""MB of PSS one episode in flight adds (its world, GL contexts, frames, buffers, sandbox
worker): the peaks measured at 1, 8, 16, 32, 64 and 100 in flight on 2 workers (444, 196,
164, 125, 93 and 80 MB per episode in flight, the workers included; 0.44, 1.6, 2.6, 4.0,
5.9 and 8.0 GB in all) all lie under the estimate, and so do the last round's (172 MB at
16 in flight, 2.75 GB, the closest)."""
HEADROOM = 0.9
"""The share of the available memory a sweep may plan to use."""


@dataclass(frozen=True)
class MemoryEstimate:
    """needed_mb: the estimate for the sweep; available_mb: MemAvailable (MB)."""

    needed_mb: float
    available_mb: float

    @property
    def fits(self) -> bool:
        return self.needed_mb <= HEADROOM * self.available_mb


def estimate_mb(workers: int, per_worker: int) -> float:
    """MB of PSS that workers x per_worker episodes in flight take at their peak."""
    return workers * (WORKER_MB + per_worker * EPISODE_MB)


def available_mb(meminfo: Path = Path("/proc/meminfo")) -> float | None:
    """MB the kernel says can be used without swapping (MemAvailable); None when unknown."""
    try:
        for line in meminfo.read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) / 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def check_memory(workers: int, per_worker: int, available: float | None = None) -> None:
    """Raise InvalidValueError when workers x per_worker episodes would not fit in memory
    (available: MB, default the machine's MemAvailable; unknown = no check)."""
    have = available_mb() if available is None else available
    if have is None:
        return
    estimate = MemoryEstimate(estimate_mb(workers, per_worker), have)
    if estimate.fits:
        return
    most = int((HEADROOM * have / workers - WORKER_MB) // EPISODE_MB)
    advice = (
        f"--per-worker {most} fits"
        if most >= 1
        else "fewer --workers (one worker's episode alone does not fit)"
    )
    raise InvalidValueError(
        f"{workers} workers x {per_worker} episodes in flight need about "
        f"{estimate.needed_mb / 1024:.1f} GB ({WORKER_MB:g} MB per worker + {EPISODE_MB:g} MB "
        f"per episode, measured), more than {HEADROOM:.0%} of the {have / 1024:.1f} GB "
        f"available; {advice}"
    )
