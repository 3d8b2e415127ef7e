"""`trajgen mcp --transport http`: streamable HTTP on 127.0.0.1 (an ephemeral port), one
call with the official client; a host that is not loopback is refused; what the server
logs shows control characters as escapes."""

from __future__ import annotations

import asyncio
import logging
import re
import subprocess
import time
import urllib.error
import urllib.request
from collections.abc import Iterator
from typing import Any

import pytest
from mcp import ClientSession
from mcp.client.streamable_http import streamable_http_client
from mcp_types import CallToolResult
from typer.testing import CliRunner

from fakes.mcp_client import server_params
from trajgen.cli.app import app
from trajgen.errors import InvalidValueError
from trajgen.mcpserver import check_host
from trajgen.mcpserver.command import _EscapedFormatter


@pytest.fixture(scope="module")
def url() -> Iterator[str]:
    params = server_params("--transport", "http", "--port", "0", "--no-keep-files")
    proc = subprocess.Popen(
        [params.command, *params.args],
        env=params.env,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stderr is not None
        deadline, line = time.monotonic() + 60, ""
        while time.monotonic() < deadline and "serving" not in line:
            line = proc.stderr.readline()
            assert line or proc.poll() is None, "the server ended before it served"
        found = re.search(r"serving (http://127\.0\.0\.1:\d+/mcp)", line)
        assert found is not None, line
        yield found.group(1)
    finally:
        proc.terminate()
        proc.wait(timeout=30)


async def _list_tasks(url: str) -> CallToolResult:
    async with (
        streamable_http_client(url) as (read, write),
        ClientSession(read, write, read_timeout_seconds=60) as s,
    ):
        await s.initialize()
        result = await s.call_tool("list_tasks", {"tag": "pick"})
    assert isinstance(result, CallToolResult)
    return result


def test_one_call_over_streamable_http_on_loopback(url: str) -> None:
    result = asyncio.run(_list_tasks(url))
    assert not result.is_error
    rows: list[dict[str, Any]] = (result.structured_content or {})["tasks"]
    assert "place_apple_in_bowl" in {r["id"] for r in rows}
    assert all("pick" in r["tags"] for r in rows)


@pytest.mark.parametrize(
    ("host", "refused"),
    [("127.0.0.1", False), ("evil.example", True), ("localhost.evil.example", True)],
)
def test_a_request_for_another_host_name_is_refused(url: str, host: str, refused: bool) -> None:
    """A page elsewhere whose name resolves to 127.0.0.1 (DNS rebinding) gets nothing."""
    port = url.split(":")[2].split("/", maxsplit=1)[0]
    request = urllib.request.Request(
        url,
        data=b"{}",
        headers={
            "Host": f"{host}:{port}",
            "Content-Type": "application/json",
            "Accept": "application/json, text/event-stream",
        },
    )
    try:
        opener = urllib.request.build_opener(urllib.request.ProxyHandler({}))  # no proxy
        with opener.open(request, timeout=30) as response:
            status = response.status
    except urllib.error.HTTPError as exc:
        status = exc.code
    assert (status in {421, 403}) is refused, status


@pytest.mark.parametrize("host", ["0.0.0.0", "192.168.1.20", "example.org", "::"])
def test_a_host_that_is_not_loopback_is_refused(host: str) -> None:
    with pytest.raises(InvalidValueError, match="not a loopback address"):
        check_host(host)


def test_the_command_refuses_a_public_host_before_serving() -> None:
    result = CliRunner().invoke(app, ["mcp", "--transport", "http", "--host", "0.0.0.0"])
    assert result.exit_code == 2
    assert "loopback" in result.output


@pytest.mark.parametrize("host", ["127.0.0.1", "::1", "localhost", "127.0.0.2"])
def test_loopback_hosts_are_taken(host: str) -> None:
    assert check_host(host) == host


def test_logged_client_text_shows_control_characters_as_escapes() -> None:
    record = logging.LogRecord("x", logging.ERROR, __file__, 1, "bad %s", ("\x1b[2J\x07",), None)
    line = _EscapedFormatter("%(message)s").format(record)
    assert line == "bad \\x1b[2J\\x07"
