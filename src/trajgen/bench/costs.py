"""Cost estimates from token counts, where a price is known."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from trajgen.llm import PROVIDERS

__all__ = ["PRICES", "Price", "estimate_cost"]


@dataclass(frozen=True)
class Price:
    """USD per million tokens: prompt (uncached), cached prompt, completion."""

    prompt: float
    cached: float
    completion: float


PRICES: Mapping[str, Price] = {
    "openai:gpt-4o": Price(2.50, 1.25, 10.00),
    "openai:gpt-4o-mini": Price(0.15, 0.075, 0.60),
    "anthropic:claude-sonnet-4-5": Price(3.00, 0.30, 15.00),
}
"""List prices published by the providers (2025); an unknown model gets no estimate."""


def estimate_cost(llm: str, prompt: int, cached: int, completion: int) -> float | None:
    """USD for these token counts with backend llm ("provider:model"), None if unknown;
    0.0 for a provider whose tokens have no price (a local server, a stand-in:
    trajgen.llm.Provider.priced).

    cached: the part of prompt served from the provider's cache.
    """
    provider = PROVIDERS.get(llm.split(":", 1)[0])
    if provider is not None and not provider.priced:
        return 0.0
    price = PRICES.get(llm)
    if price is None:
        return None
    uncached = max(prompt - cached, 0)
    return (uncached * price.prompt + cached * price.cached + completion * price.completion) / 1e6
