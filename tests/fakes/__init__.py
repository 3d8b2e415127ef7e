"""Test doubles that speak real wire protocols (stdlib only), reusable by any test."""

from fakes.llm_server import FakeError, FakeLLMServer, FakeReply, RecordedRequest

__all__ = ["FakeError", "FakeLLMServer", "FakeReply", "RecordedRequest"]
