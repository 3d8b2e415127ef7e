"""A pack's manifest: what it holds (every member's size and SHA-256), who packed it and
which of its episodes replay from which recorded replies."""

from __future__ import annotations

import hashlib
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field

from trajgen.agent.record import Provenance

__all__ = ["MANIFEST", "PACK_FORMAT", "Member", "PackManifest", "PackedEpisode", "sha256_of"]

PACK_FORMAT = 1
MANIFEST = "manifest.json"
"""The manifest's member name; every other member is listed in it."""


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class Member(_Frozen):
    """One file of the pack: its name in the pack, bytes and hex SHA-256."""

    name: str
    bytes: int
    sha256: str


class PackedEpisode(_Frozen):
    """One episode of the packed database. record: its record's member name (None: the
    episode crashed before it had one). backend: the record's (trajgen.llm.BackendKind);
    llm: "<provider>:<model>"; cache: the folder of its recorded replies in the pack
    (None: a stand-in that needs none, or the model's replies were not found)."""

    experiment: str
    variant: str
    task_id: str
    trial: int
    seed: int
    llm: str
    backend: str
    record: str | None
    cache: str | None


class PackManifest(_Frozen):
    """format: PACK_FORMAT. database: the results database's member name. packed_by: the
    code, packages and machine that made the pack. episodes: the database's episodes, in
    its order. members: every other member of the pack. notes: what a reader must know
    (e.g. which recorded replies were not found)."""

    format: int = PACK_FORMAT
    database: str
    packed_by: Provenance
    episodes: list[PackedEpisode]
    members: list[Member]
    notes: list[str] = Field(default_factory=list)


def sha256_of(path: Path) -> str:
    """Hex SHA-256 of the file at path."""
    digest = hashlib.sha256()
    with path.open("rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()
