"""Test doubles that speak real wire protocols (stdlib only), reusable by any test."""

from fakes.llm_server import (
    FakeError,
    FakeFault,
    FakeLLMServer,
    FakeReply,
    FaultInjector,
    RecordedRequest,
)

__all__ = [
    "FakeError",
    "FakeFault",
    "FakeLLMServer",
    "FakeReply",
    "FaultInjector",
    "RecordedRequest",
]
