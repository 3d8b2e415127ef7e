"""Verify a pack: unpack it safely, check every member against its manifest, replay each
episode offline on this machine and say, per episode, whether the replay is identical to
the record, different (with the first divergence) or not replayable (and why).

A model's episode replays from the pack's recorded replies only (a replay-only cache: a
request not recorded ends the replay, and no connection is ever opened); a scripted
reference or a control replays without a cache (they are deterministic). Only
simulated robots with the simulator's own segmentation replay: a real robot's episode,
or one whose detector loads weights, is not replayable by design (a pack names no
weights that could be trusted).
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Literal

from pydantic import ValidationError

from trajgen.agent.record import EpisodeRecord, Provenance, RecordError, load_record
from trajgen.llm import ReplayLLM
from trajgen.packs.archive import PackError, read_pack
from trajgen.packs.compare import first_divergence, first_text_change
from trajgen.packs.manifest import MANIFEST, PACK_FORMAT, PackedEpisode, PackManifest, sha256_of
from trajgen.robots.catalog import ROBOTS
from trajgen.text import shown
from trajgen.wiring import assemble, provenance, run_parts

__all__ = ["Outcome", "Replayed", "Verification", "open_pack", "verify_pack"]

Outcome = Literal["identical", "different", "not replayable"]

_STAND_IN = {"reference": "scripted reference", "control": "control", "scripted": "scripted"}


@dataclass(frozen=True)
class Replayed:
    """One episode's verdict. why: the first divergence (different), what is missing
    (not replayable) or how it replayed (identical). recorded_on: the provenance of the
    recorded run (None in records before version 5)."""

    episode: PackedEpisode
    outcome: Outcome
    why: str
    recorded_on: Provenance | None


@dataclass(frozen=True)
class Verification:
    """A whole pack's verdicts; replayed_on: this machine's provenance."""

    pack: Path
    manifest: PackManifest
    episodes: tuple[Replayed, ...]
    replayed_on: Provenance

    @property
    def all_identical(self) -> bool:
        return bool(self.episodes) and all(e.outcome == "identical" for e in self.episodes)


def _manifest(root: Path, names: list[PurePosixPath]) -> PackManifest:
    path = root / MANIFEST
    if not path.is_file():
        raise PackError(f"the pack has no {MANIFEST}: not a pack `trajgen pack` wrote")
    try:
        manifest = PackManifest.model_validate_json(path.read_bytes())
    except ValidationError as exc:
        first = exc.errors()[0]["msg"]
        raise PackError(f"the pack's {MANIFEST} is not a manifest: {first}") from None
    if manifest.format != PACK_FORMAT:
        raise PackError(f"pack format {manifest.format}; this trajgen reads {PACK_FORMAT}")
    listed = {m.name: m for m in manifest.members}
    present = {n.as_posix() for n in names} - {MANIFEST}
    if present - set(listed):
        extra = sorted(present - set(listed))[0]
        raise PackError(f"member {extra!r} is not in the manifest")
    for name, member in listed.items():
        if name not in present:
            raise PackError(f"member {name!r} of the manifest is missing from the pack")
        if sha256_of(root / name) != member.sha256:
            raise PackError(f"member {name!r} does not match the manifest's SHA-256")
    named = [manifest.database, *(e.record for e in manifest.episodes if e.record is not None)]
    for name in named:
        if name not in listed:  # only members were unpacked, each name checked
            raise PackError(f"the manifest names {shown(name)!r}, which is no member of the pack")
    return manifest


def open_pack(pack: Path, dest: Path) -> PackManifest:
    """Unpack pack into dest (an empty folder) and check it against its manifest; the
    manifest. PackError saying what is wrong."""
    names = read_pack(pack, dest)
    return _manifest(dest, names)


def _refusal(record: EpisodeRecord) -> str | None:
    spec = record.spec
    if spec is None:
        return "its record holds no spec (written before record version 4)"
    if ROBOTS.get(spec.config.robot) is None or ROBOTS[spec.config.robot].runs == "real":
        return f"it ran on robot {spec.config.robot!r}, not a simulated one of this trajgen"
    if spec.segmenter.detector != "sim":
        return f"its detector {spec.segmenter.detector!r} loads weights a pack cannot vouch for"
    return None


def _replay(record: EpisodeRecord, cache: Path | None) -> tuple[EpisodeRecord, list[str]]:
    """Run record's spec again here (replies from cache only); the new record and the keys
    of requests the cache did not hold."""
    assert record.spec is not None
    model = record.backend == "model"
    spec = record.spec.with_fields(
        cache=cache if model else None, cache_mode="replay", keep_files=False, video="none"
    )
    parts = assemble(spec)
    replayed = run_parts(parts, out_dir=None)
    missed = parts.llm.cache.missed if isinstance(parts.llm, ReplayLLM) else []
    return replayed, missed


def _one(root: Path, episode: PackedEpisode) -> Replayed:
    if episode.record is None:
        return Replayed(episode, "not replayable", "no record was stored (it crashed)", None)
    try:
        record = load_record(root / episode.record)
    except (OSError, RecordError) as exc:
        return Replayed(episode, "not replayable", f"its record cannot be read: {exc}", None)
    prov = record.provenance
    refused = _refusal(record)
    if refused is not None:
        return Replayed(episode, "not replayable", refused, prov)
    if record.backend == "model" and episode.cache is None:
        return Replayed(episode, "not replayable", "the pack holds no replies of its model", prov)
    cache = None if episode.cache is None else root / "cache"
    try:
        replayed, missed = _replay(record, cache)
    except Exception as exc:  # the replay could not run here: said, never raised
        return Replayed(episode, "not replayable", f"{type(exc).__name__}: {exc}", prov)
    found = first_divergence(record, replayed)
    if found is None:
        how = (
            "replayed from its recorded replies"
            if cache is not None
            else f"{_STAND_IN[record.backend]}: replayed without a cache (it is deterministic)"
        )
        return Replayed(episode, "identical", how, prov)
    if missed:
        earlier = first_divergence(record, replayed, prefix=True)
        if earlier is not None:
            return Replayed(episode, "different", earlier.text(), prov)
        changed = first_text_change(record, replayed)
        if changed is not None:
            why = f"{changed.text()} (so the model's next request is not the recorded one)"
            return Replayed(episode, "different", why, prov)
        entry = f"{episode.cache}/{missed[0]}.json"
        return Replayed(
            episode, "not replayable", f"the recorded reply {entry} is missing from the pack", prov
        )
    return Replayed(episode, "different", found.text(), prov)


def verify_pack(pack: Path, on_episode: Callable[[Replayed], None] | None = None) -> Verification:
    """Unpack and check pack, then replay each of its episodes in order (on_episode is
    told each verdict as it is known). PackError when the pack itself is unsafe or
    damaged."""
    with tempfile.TemporaryDirectory(prefix="trajgen-verify-") as tmp:
        root = Path(tmp)
        manifest = open_pack(pack, root)
        done = []
        for episode in manifest.episodes:
            verdict = _one(root, episode)
            done.append(verdict)
            if on_episode is not None:
                on_episode(verdict)
    return Verification(pack, manifest, tuple(done), provenance())
