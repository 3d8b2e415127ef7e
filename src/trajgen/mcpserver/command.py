"""`trajgen mcp`: serve the robot to an MCP client over stdio or streamable HTTP.

Over HTTP the server binds a loopback address only (it has no authentication: anyone who
reaches the port drives the robot and writes records); a port of 0 takes a free one, and
the address served is printed to stderr. Everything the server prints goes to stderr
with control characters escaped (text from the client is never a terminal's command).
"""

from __future__ import annotations

import asyncio
import ipaddress
import logging
import signal
import socket
import sys
from types import FrameType
from typing import Any, Literal

from mcp.server.transport_security import TransportSecuritySettings

from trajgen.agent.spec import EpisodeSpec
from trajgen.errors import InvalidValueError, one_of
from trajgen.mcpserver.server import build_server
from trajgen.mcpserver.stdio import MAX_MESSAGE_BYTES, serve_stdio
from trajgen.text import shown

__all__ = ["LOOPBACK_HOSTS", "TRANSPORTS", "check_host", "serve"]

TRANSPORTS = ("stdio", "http")
LOOPBACK_HOSTS = ("127.0.0.1", "::1", "localhost")


class _EscapedFormatter(logging.Formatter):
    """Log lines with control characters shown as escapes (text may be the client's)."""

    def format(self, record: logging.LogRecord) -> str:
        return shown(super().format(record))


def check_host(host: str) -> str:
    """host when it is a loopback address; InvalidValueError otherwise, naming the valid."""
    try:
        loopback = host == "localhost" or ipaddress.ip_address(host).is_loopback
    except ValueError:
        loopback = False
    if not loopback:
        raise InvalidValueError(
            f"--host {host!r} is not a loopback address: the MCP server has no authentication, "
            f"so it binds only {', '.join(LOOPBACK_HOSTS)}; to reach it from another machine, "
            "forward the port over SSH (ssh -L 8765:127.0.0.1:8765 HOST)"
        )
    return host


def _log_to_stderr() -> None:
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(_EscapedFormatter("trajgen mcp: %(levelname)s %(name)s: %(message)s"))
    root = logging.getLogger()
    root.handlers[:] = [handler]
    root.setLevel(logging.WARNING)


def serve(
    fields: dict[str, Any],
    *,
    transport: Literal["stdio", "http"] | str = "stdio",
    host: str = "127.0.0.1",
    port: int = 8765,
) -> None:
    """Serve until the client goes (stdio: end of input; http: Ctrl-C / SIGTERM). fields:
    the spec's fields (a goal among them starts its episode at once); the unfinished
    episode is recorded (as stopped) when the server ends."""
    one_of("transport", transport, TRANSPORTS)
    if transport == "http":
        check_host(host)
    goal = {k: v for k, v in fields.items() if k in ("task", "instruction", "scene", "scene_from")}
    base = EpisodeSpec.from_fields(**fields) if goal else None
    _log_to_stderr()
    mcp, state = build_server(base, fields)
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        if transport == "stdio":
            asyncio.run(serve_stdio(mcp))
        else:
            asyncio.run(_serve_http(mcp, host, port))
    except KeyboardInterrupt:
        pass
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_IGN)  # the record is written first
        try:
            state.close()
        finally:
            signal.signal(signal.SIGTERM, previous)


def _interrupt(signum: int, frame: FrameType | None) -> None:
    """SIGTERM ends the server as Ctrl-C does (a stdio client sends it when the server has
    not ended 2 s after its input closed): the unfinished episode is still recorded."""
    raise KeyboardInterrupt


def _same_host(where: str) -> TransportSecuritySettings:
    """Requests only for the loopback names (and where), from pages of those origins: a
    web page elsewhere cannot reach the server by renaming itself to 127.0.0.1 (DNS
    rebinding). The SDK does this itself for three of the loopback names only."""
    hosts = {"127.0.0.1", "localhost", "[::1]", where}
    return TransportSecuritySettings(
        enable_dns_rebinding_protection=True,
        allowed_hosts=sorted(f"{h}:*" for h in hosts),
        allowed_origins=sorted(f"http://{h}:*" for h in hosts),
    )


async def _serve_http(mcp: Any, host: str, port: int) -> None:
    import uvicorn

    where = f"[{host}]" if ":" in host else host
    app = mcp.streamable_http_app(
        max_request_body_size=MAX_MESSAGE_BYTES, host=host, transport_security=_same_host(where)
    )
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.bind((host, port))
    sock.listen(128)  # before saying so: a client that connects at once waits in the backlog
    bound = sock.getsockname()[1]
    print(f"trajgen mcp: serving http://{where}:{bound}/mcp", file=sys.stderr, flush=True)
    config = uvicorn.Config(app, log_config=None, log_level="warning")
    await uvicorn.Server(config).serve(sockets=[sock])
