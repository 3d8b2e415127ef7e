"""Make a pack: a results database with everything needed to check and compare it
elsewhere (its episodes' records and specs, the recorded replies they ran on, its report,
the provenance), and a manifest with every member's SHA-256."""

from __future__ import annotations

import json
import shutil
import sqlite3
import tempfile
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from trajgen.agent.record import EpisodeRecord, RecordError, load_record
from trajgen.bench.rows import EpisodeRow
from trajgen.bench.store import read_rows
from trajgen.llm import ResponseCache
from trajgen.packs.archive import PackError, write_pack, zstandard_module
from trajgen.packs.manifest import MANIFEST, Member, PackedEpisode, PackManifest, sha256_of
from trajgen.report import build_report
from trajgen.report.source import load_meta, load_rows
from trajgen.wiring import provenance

__all__ = ["PACK_SUFFIX", "PackSummary", "make_pack"]

PACK_SUFFIX = ".trajgen.tar.zst"


@dataclass(frozen=True)
class PackSummary:
    """A written pack: where, how many episodes (records among them), recorded replies
    and members, its bytes unpacked and compressed, and its manifest's notes."""

    path: Path
    episodes: int
    records: int
    cache_entries: int
    members: int
    unpacked_bytes: int
    packed_bytes: int
    notes: tuple[str, ...]


def _copy_db(db: Path, dest: Path) -> None:
    """A consistent one-file copy of the database (its write-ahead log folded in)."""
    dest.parent.mkdir(parents=True, exist_ok=True)
    src = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    out = sqlite3.connect(dest)
    try:
        src.backup(out)
        out.execute("PRAGMA journal_mode=DELETE")
    finally:
        src.close()
        out.close()


def _cache_folder(record: EpisodeRecord, cache: Path | None) -> tuple[Path, str] | None:
    """Where the record's model wrote its replies (cache, else the folder its spec names)
    and that folder's name under cache/ in the pack; None for a stand-in."""
    if record.backend != "model":
        return None
    root = cache if cache is not None else record.spec.model.cache if record.spec else None
    if root is None:
        return None
    provider, _, model = record.llm.partition(":")
    folder = ResponseCache(root, "replay").path_for(provider, model, "k").parent
    name = PurePosixPath(folder.parent.name, folder.name)
    if any(part in (".", "..") for part in name.parts):
        return None
    return folder, f"cache/{name}"


def _copy_entries(folder: Path, dest: Path) -> int:
    dest.mkdir(parents=True, exist_ok=True)
    n = 0
    for entry in sorted(folder.glob("*.json")):
        if entry.is_file() and not entry.is_symlink() and not (dest / entry.name).exists():
            shutil.copyfile(entry, dest / entry.name)
            n += 1
    return n


def _episode(row: EpisodeRow, record: EpisodeRecord | None, cache: str | None) -> PackedEpisode:
    return PackedEpisode(
        experiment=row.experiment,
        variant=row.variant,
        task_id=row.task_id,
        trial=row.trial,
        seed=row.seed,
        llm=row.llm,
        backend=record.backend if record is not None else "unknown",
        record=None if record is None or row.record_path is None else f"results/{row.record_path}",
        cache=cache,
    )


class _Stage:
    """The pack's files, gathered in a folder before they are archived."""

    def __init__(self, root: Path, db: Path, cache: Path | None) -> None:
        self.root, self.db, self.cache = root, db, cache
        self.results = root / "results"
        self.episodes: list[PackedEpisode] = []
        self.provenance: dict[str, object] = {}
        self.notes: list[str] = ["videos are not packed: verify replays without them"]
        self.folders: set[str] = set()
        self.missing: set[str] = set()
        self.records = self.entries = 0
        _copy_db(db, self.results / db.name)

    def add(self, row: EpisodeRow) -> None:
        """The row's record, spec and recorded replies."""
        record = None
        if row.record_path is not None:
            try:
                record = load_record(self.db.parent / row.record_path)
            except (OSError, RecordError) as exc:
                self.notes.append(f"record {row.record_path} not packed: {exc}")
        cache = None
        if record is not None and row.record_path is not None:
            self._record(row.record_path, record)
            cache = self._replies(record)
        self.episodes.append(_episode(row, record, cache))

    def _record(self, path: str, record: EpisodeRecord) -> None:
        self.records += 1
        dest = self.results / path
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(self.db.parent / path, dest)
        prov = record.provenance
        self.provenance[f"results/{path}"] = None if prov is None else prov.model_dump()
        if record.spec is not None:
            spec = self.root.joinpath("specs", *Path(path).parts[1:])  # below the artifacts
            spec.parent.mkdir(parents=True, exist_ok=True)
            spec.write_text(record.spec.to_json(), encoding="utf-8")

    def _replies(self, record: EpisodeRecord) -> str | None:
        """The folder (under cache/) of the record's model's replies, copied once."""
        found = _cache_folder(record, self.cache)
        if found is None or not found[0].is_dir():
            if record.backend == "model":
                self.missing.add(record.llm)
            return None
        folder, name = found
        if name not in self.folders:
            self.folders.add(name)
            self.entries += _copy_entries(folder, self.root / name)
        return name

    def report(self, title: str) -> None:
        """The report of the packed database (with its leaderboard page), titled title."""
        db = self.results / self.db.name
        rows = load_rows(db)
        build_report(rows, self.results, self.root / "report", title, load_meta(db))

    def manifest(self) -> PackManifest:
        """The provenance file and the manifest, written; the manifest."""
        if self.missing:
            self.notes.append(
                f"no recorded replies found for {', '.join(sorted(self.missing))}: their "
                "episodes are not replayable (give --cache DIR)"
            )
        said = {"packed_by": provenance().model_dump(), "episodes": self.provenance}
        (self.root / "provenance.json").write_text(json.dumps(said, indent=1))
        members = [
            Member(
                name=p.relative_to(self.root).as_posix(),
                bytes=p.stat().st_size,
                sha256=sha256_of(p),
            )
            for p in sorted(self.root.rglob("*"))
            if p.is_file()
        ]
        manifest = PackManifest(
            database=f"results/{self.db.name}",
            packed_by=provenance(),
            episodes=self.episodes,
            members=members,
            notes=self.notes,
        )
        (self.root / MANIFEST).write_text(manifest.model_dump_json(indent=1), encoding="utf-8")
        return manifest


def make_pack(db: Path, out: Path, cache: Path | None = None) -> PackSummary:
    """Pack the results database db into out (NAME.trajgen.tar.zst). cache: the response
    cache the episodes ran with (default: the one each record's spec names). Every
    recorded reply of the packed models is included (the cache keeps no list of which
    requests an episode made). PackError when db has no episode or out exists."""
    if not out.name.endswith(PACK_SUFFIX):
        raise PackError(f"a pack's name ends in {PACK_SUFFIX}, not {out.name!r}")
    if out.exists():
        raise PackError(f"{out} exists: a pack is never overwritten")
    zstandard_module()  # before any work: say now if packs cannot be written here
    if not read_rows(db):
        raise PackError(f"{db} holds no episode: nothing to pack")
    with tempfile.TemporaryDirectory(prefix="trajgen-pack-") as tmp:
        stage = _Stage(Path(tmp), db, cache)
        for row in load_rows(db):
            stage.add(row)
        stage.report(out.name.removesuffix(PACK_SUFFIX))
        manifest = stage.manifest()
        out.parent.mkdir(parents=True, exist_ok=True)
        unpacked = write_pack(stage.root, out)
    return PackSummary(
        path=out,
        episodes=len(manifest.episodes),
        records=stage.records,
        cache_entries=stage.entries,
        members=len(manifest.members) + 1,
        unpacked_bytes=unpacked,
        packed_bytes=out.stat().st_size,
        notes=tuple(manifest.notes),
    )
