"""Retries with exponential backoff for transient provider failures."""

from __future__ import annotations

import logging
import random
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

from trajgen.llm.errors import LLMUnavailableError

__all__ = ["RetryPolicy", "TransientError", "call_with_retries"]

log = logging.getLogger(__name__)

T = TypeVar("T")


class TransientError(Exception):
    """Raised by a backend's single attempt when trying again may succeed.

    reason: short text for logs and the final error (e.g. "HTTP 429 rate limited").
    retry_after_s: the provider's Retry-After hint, if any.
    """

    def __init__(self, reason: str, retry_after_s: float | None = None) -> None:
        super().__init__(reason)
        self.reason = reason
        self.retry_after_s = retry_after_s


@dataclass(frozen=True)
class RetryPolicy:
    """How often and how long to wait between attempts.

    max_attempts: total attempts including the first (1 = no retry). base_delay_s:
    wait before the second attempt, s; each later wait is multiplied by multiplier and
    capped at max_delay_s. jitter: fraction of random extra wait in [0, jitter] to spread
    clients out. A provider's Retry-After hint is honoured up to max_delay_s.
    """

    max_attempts: int = 5
    base_delay_s: float = 1.0
    multiplier: float = 2.0
    max_delay_s: float = 30.0
    jitter: float = 0.1

    def __post_init__(self) -> None:
        if self.max_attempts < 1:
            raise ValueError(f"max_attempts must be >= 1, got {self.max_attempts}")
        if self.base_delay_s < 0 or self.max_delay_s < 0 or self.multiplier < 1:
            raise ValueError("delays must be >= 0 and multiplier >= 1")

    def delay_s(self, attempt: int, retry_after_s: float | None = None) -> float:
        """Wait after failed attempt number `attempt` (1-based), in s."""
        delay = min(self.base_delay_s * self.multiplier ** (attempt - 1), self.max_delay_s)
        if retry_after_s is not None:
            delay = min(max(delay, retry_after_s), self.max_delay_s)
        return delay * (1.0 + random.uniform(0.0, self.jitter))


def call_with_retries(
    attempt: Callable[[], T],
    policy: RetryPolicy,
    *,
    what: str,
    sleep: Callable[[float], None] = time.sleep,
) -> T:
    """Run `attempt` until it returns, retrying on TransientError as `policy` allows.

    what: names the call in the final error ("openai:gpt-4o at https://..."). Any other
    exception passes through at once. Raises LLMUnavailableError after the last attempt.
    """
    reasons: list[str] = []
    for n in range(1, policy.max_attempts + 1):
        try:
            return attempt()
        except TransientError as exc:
            reasons.append(exc.reason)
            if n == policy.max_attempts:
                break
            delay = policy.delay_s(n, exc.retry_after_s)
            log.warning(
                "%s: request %d/%d failed (%s); retry in %.2f s",
                what,
                n,
                policy.max_attempts,
                exc.reason,
                delay,
            )
            sleep(delay)
    raise LLMUnavailableError(
        f"{what}: gave up after {policy.max_attempts} request(s) ({policy.max_attempts - 1} "
        f"retries); errors: {'; '.join(reasons)}"
    )
