"""The robot as a Model Context Protocol server (`trajgen mcp`): the model's API functions
as tools driving one recorded episode at a time, its camera image and track table as
resources, the main prompt as a prompt."""

from trajgen.mcpserver.command import check_host, serve
from trajgen.mcpserver.episode import McpClient, McpEpisode, OutOfOrderError
from trajgen.mcpserver.server import build_server
from trajgen.mcpserver.session import McpSession

__all__ = [
    "McpClient",
    "McpEpisode",
    "McpSession",
    "OutOfOrderError",
    "build_server",
    "check_host",
    "serve",
]
