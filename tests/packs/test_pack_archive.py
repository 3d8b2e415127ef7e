"""A pack is untrusted input: members that climb out, absolute names, links, devices,
FIFOs, names outside the pack's folders, duplicates and files that are no zstd tar are
refused with a message naming the member, and nothing lands outside the folder."""

from __future__ import annotations

import io
import tarfile
from collections.abc import Callable
from pathlib import Path

import pytest
import zstandard

from trajgen.packs import PackError, read_pack, write_pack


def _pack(path: Path, *members: tuple[tarfile.TarInfo, bytes]) -> Path:
    raw = io.BytesIO()
    with tarfile.open(fileobj=raw, mode="w") as tar:
        for info, data in members:
            info.size = len(data) if info.isreg() else 0
            tar.addfile(info, io.BytesIO(data) if info.isreg() else None)
    path.write_bytes(zstandard.ZstdCompressor().compress(raw.getvalue()))
    return path


def _file(name: str) -> tarfile.TarInfo:
    return tarfile.TarInfo(name)


def _typed(name: str, kind: bytes, link: str = "") -> tarfile.TarInfo:
    info = tarfile.TarInfo(name)
    info.type = kind
    info.linkname = link
    return info


HOSTILE: list[tuple[str, Callable[[], list[tuple[tarfile.TarInfo, bytes]]], str]] = [
    ("climbs", lambda: [(_file("results/../../evil"), b"x")], r"climbs out with '\.\.'"),
    ("dotdot", lambda: [(_file("../evil"), b"x")], r"climbs out"),
    ("absolute", lambda: [(_file("/tmp/evil"), b"x")], r"an absolute path"),
    (
        "symlink",
        lambda: [(_typed("results/l", tarfile.SYMTYPE, "/etc/passwd"), b"")],
        r"'results/l' is a symbolic link",
    ),
    (
        "hardlink",
        lambda: [(_file("cache/a"), b"x"), (_typed("cache/b", tarfile.LNKTYPE, "cache/a"), b"")],
        r"'cache/b' is a hard link",
    ),
    ("device", lambda: [(_typed("results/d", tarfile.CHRTYPE), b"")], r"is a device file"),
    ("fifo", lambda: [(_typed("results/f", tarfile.FIFOTYPE), b"")], r"is a FIFO"),
    ("outside", lambda: [(_file("etc/passwd"), b"x")], r"outside the pack's folders; valid: "),
    ("escape", lambda: [(_file("results/\x1b[2J"), b"x")], r"control characters"),
    ("twice", lambda: [(_file("cache/a"), b"x"), (_file("cache/a"), b"y")], r"appears twice"),
]


@pytest.mark.parametrize(("case", "members", "said"), HOSTILE, ids=[c[0] for c in HOSTILE])
def test_a_hostile_member_is_refused(
    tmp_path: Path, case: str, members: Callable[[], list[tuple[tarfile.TarInfo, bytes]]], said: str
) -> None:
    pack = _pack(tmp_path / f"{case}.trajgen.tar.zst", *members())
    dest = tmp_path / "out"
    dest.mkdir()
    with pytest.raises(PackError, match=said):
        read_pack(pack, dest)
    assert not (tmp_path / "evil").exists() and not Path("/tmp/evil").exists()
    assert not any(p.is_symlink() for p in dest.rglob("*"))


def test_a_file_that_is_no_zstd_tar_says_so(tmp_path: Path) -> None:
    pack = tmp_path / "x.trajgen.tar.zst"
    pack.write_bytes(b"not a pack")
    with pytest.raises(PackError, match="is not a zstd-compressed tar pack"):
        read_pack(pack, tmp_path)
    with pytest.raises(PackError, match="no pack at"):
        read_pack(tmp_path / "missing.trajgen.tar.zst", tmp_path)


def test_written_files_read_back_the_same(tmp_path: Path) -> None:
    src = tmp_path / "src"
    (src / "results" / "a").mkdir(parents=True)
    (src / "results" / "a" / "r.json").write_text("{}")
    (src / "manifest.json").write_bytes(b"\x00\xff" * 1000)
    pack = tmp_path / "p.trajgen.tar.zst"
    assert write_pack(src, pack) == 2 + 2000
    dest = tmp_path / "dest"
    dest.mkdir()
    names = sorted(n.as_posix() for n in read_pack(pack, dest))
    assert names == ["manifest.json", "results/a/r.json"]
    assert (dest / "manifest.json").read_bytes() == b"\x00\xff" * 1000


def test_a_manifest_naming_a_file_that_is_no_member_is_refused(tmp_path: Path) -> None:
    from trajgen.agent.record import Provenance
    from trajgen.packs import PackManifest, open_pack
    from trajgen.packs.manifest import Member, PackedEpisode, sha256_of

    src = tmp_path / "src"
    (src / "results").mkdir(parents=True)
    (src / "results" / "x.db").write_bytes(b"")
    episode = PackedEpisode(
        experiment="e",
        variant="v",
        task_id="t",
        trial=0,
        seed=0,
        llm="m:x",
        backend="model",
        record="../../etc/passwd",
        cache=None,
    )
    member = Member(name="results/x.db", bytes=0, sha256=sha256_of(src / "results" / "x.db"))
    manifest = PackManifest(database="results/x.db", packed_by=Provenance(),
                            episodes=[episode], members=[member])  # fmt: skip
    (src / "manifest.json").write_text(manifest.model_dump_json())
    write_pack(src, tmp_path / "p.trajgen.tar.zst")
    dest = tmp_path / "dest"
    dest.mkdir()
    with pytest.raises(PackError, match=r"names '\.\./\.\./etc/passwd', which is no member"):
        open_pack(tmp_path / "p.trajgen.tar.zst", dest)


def test_a_pack_of_nothing_or_misnamed_says_so(tmp_path: Path) -> None:
    from trajgen.bench import ResultStore
    from trajgen.packs import make_pack

    db = tmp_path / "empty.db"
    ResultStore(db).close()
    with pytest.raises(PackError, match="holds no episode: nothing to pack"):
        make_pack(db, tmp_path / "e.trajgen.tar.zst")
    with pytest.raises(PackError, match=r"a pack's name ends in \.trajgen\.tar\.zst"):
        make_pack(db, tmp_path / "e.tar")
    with pytest.raises(FileNotFoundError, match="no results database"):
        make_pack(tmp_path / "none.db", tmp_path / "n.trajgen.tar.zst")
