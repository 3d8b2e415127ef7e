"""The stdio transport with every message bounded in size.

The SDK reads a message as one line of any length. Here a line is read up to
MAX_MESSAGE_BYTES; a longer one is skipped to its end without being kept, and the server
answers it as an invalid request under the id it began with (so the client's call fails
at once instead of waiting), logging its size.
"""

from __future__ import annotations

import json
import logging
import re
import sys
from typing import IO, Any, BinaryIO, cast

import anyio
from mcp.server.mcpserver import MCPServer
from mcp.server.stdio import stdio_server

__all__ = ["MAX_MESSAGE_BYTES", "BoundedLines", "serve_stdio"]

MAX_MESSAGE_BYTES = 8 * 1024 * 1024
"""bytes of one message (stdio line or HTTP request body); a 5000-pose trajectory is about
0.5 MB as JSON, the most one call may pass (100000 values) about 2.5 MB."""
_ID = re.compile(rb'"id"\s*:\s*(-?\d{1,18}|"(?:[^"\\]|\\.){0,200}")')
_CHUNK = 1 << 20
log = logging.getLogger("trajgen.mcp")


class BoundedLines:
    """Lines of a binary stream as UTF-8 text, each at most limit bytes (see the module)."""

    def __init__(self, raw: BinaryIO, limit: int = MAX_MESSAGE_BYTES) -> None:
        self._raw, self._limit = raw, limit

    def readline(self, size: int | None = -1) -> str:
        line = self._raw.readline(self._limit + 1)
        if len(line) <= self._limit or line.endswith(b"\n"):
            return line.decode("utf-8", "replace")
        head, size_read = line[:4096], len(line)
        while not line.endswith(b"\n"):
            line = self._raw.readline(_CHUNK)
            if not line:
                break
            size_read += len(line)
        log.warning(
            "a message of %d bytes was refused: messages are read up to %d bytes",
            size_read,
            self._limit,
        )
        return _refusal(head) + "\n"


def _refusal(head: bytes) -> str:
    """A request the SDK answers as invalid, under the id the oversized message began with
    (none found: a message it ignores)."""
    found = _ID.search(head)
    request: dict[str, Any] = {"jsonrpc": "2.0", "method": 0}
    if found is not None:
        request["id"] = json.loads(found.group(1))
    return json.dumps(request)


async def serve_stdio(mcp: MCPServer) -> None:
    """The SDK's stdio serving (MCPServer.run_stdio_async) with a bounded stdin."""
    stdin = anyio.wrap_file(cast(IO[str], BoundedLines(sys.stdin.buffer)))
    async with stdio_server(stdin=stdin) as (read, write):
        server = mcp._lowlevel_server
        await server.run(read, write, server.create_initialization_options())
