"""A pack on disk: a zstd-compressed tar of regular files under a few top-level folders,
written from a directory and read back into one as untrusted input.

Reading refuses, before anything is written, every member that is not a regular file or
a folder (symbolic and hard links, devices, FIFOs), every name that is absolute, climbs
with "..", is not plain printable text or lies outside the pack's folders, a second
member of the same name, and packs past the limits below; the decompressor's window is
bounded too. Packs need the optional zstandard package (pip install 'trajgen[export]').
"""

from __future__ import annotations

import importlib
import os
import tarfile
from collections.abc import Iterator
from pathlib import Path, PurePosixPath
from types import ModuleType
from typing import IO

from trajgen.errors import UsageError
from trajgen.text import shown

__all__ = [
    "MAX_MEMBERS",
    "MAX_MEMBER_BYTES",
    "MAX_TOTAL_BYTES",
    "TOP_LEVEL",
    "PackError",
    "read_pack",
    "write_pack",
    "zstandard_module",
]

TOP_LEVEL = ("manifest.json", "provenance.json", "results", "cache", "specs", "report")
"""The names a pack's members may start with."""

MAX_MEMBERS = 200_000
"""The most members a pack may hold."""
MAX_MEMBER_BYTES = 1 << 30
"""The largest member, bytes (1 GiB)."""
MAX_TOTAL_BYTES = 8 << 30
"""The most bytes a pack may unpack to (8 GiB)."""
_MAX_WINDOW = 1 << 27  # 128 MiB: the zstd window a reader allocates at most
_LEVEL = 10
_CHUNK = 1 << 20


class PackError(UsageError, ValueError):
    """A file that is not a pack this version can read safely; the message names the member
    and says what would be valid."""


def zstandard_module() -> ModuleType:
    """The zstandard module, or PackError saying how to install it."""
    try:
        return importlib.import_module("zstandard")
    except ImportError as exc:
        raise PackError(
            "packs need the optional 'zstandard' package: pip install 'trajgen[export]' "
            f"(import failed: {exc})"
        ) from None


def _files(root: Path) -> Iterator[Path]:
    for path in sorted(root.rglob("*")):
        if path.is_symlink() or not (path.is_file() or path.is_dir()):
            raise PackError(f"{path} is neither a regular file nor a folder: not packed")
        if path.is_file():
            yield path


def write_pack(root: Path, out: Path) -> int:
    """Write every file under root (its relative names as member names) to out, a zstd-
    compressed tar; the members' bytes in total. out is written whole or not at all."""
    zstandard = zstandard_module()
    tmp = out.with_name(f".{out.name}.{os.getpid()}.tmp")
    total = 0
    try:
        compressor = zstandard.ZstdCompressor(level=_LEVEL, write_checksum=True)
        with (
            tmp.open("wb") as raw,
            compressor.stream_writer(raw, closefd=False) as zst,
            tarfile.open(fileobj=zst, mode="w|", format=tarfile.PAX_FORMAT) as tar,
        ):
            for path in _files(root):
                info = tarfile.TarInfo(path.relative_to(root).as_posix())
                info.size = path.stat().st_size
                info.mode = 0o644
                info.mtime = 0  # the same files give the same pack
                with path.open("rb") as f:
                    tar.addfile(info, f)
                total += info.size
        tmp.replace(out)
    finally:
        tmp.unlink(missing_ok=True)
    return total


def _checked_name(name: str) -> PurePosixPath:
    """name as a relative path inside the pack; PackError saying why it is not one."""
    said = shown(name)
    if not name or any(ord(c) < 0x20 or c in "\\\x7f" for c in name):
        raise PackError(f"member {said!r}: a name with control characters or backslashes")
    path = PurePosixPath(name)
    if path.is_absolute() or name.startswith("/"):
        raise PackError(f"member {said!r}: an absolute path (members are relative to the pack)")
    if any(part in ("..", "") for part in name.rstrip("/").split("/")):
        raise PackError(f"member {said!r}: a path that climbs out with '..' or is empty")
    if path.parts[0] not in TOP_LEVEL:
        raise PackError(
            f"member {said!r}: outside the pack's folders; valid: {', '.join(TOP_LEVEL)}"
        )
    return path


def _kind(info: tarfile.TarInfo) -> str:
    if info.issym():
        return "a symbolic link"
    if info.islnk():
        return "a hard link"
    if info.ischr() or info.isblk():
        return "a device file"
    if info.isfifo():
        return "a FIFO"
    return f"a tar member of type {info.type!r}"


def _copy(src: IO[bytes], dest: Path, size: int, name: str) -> None:
    left = size
    with dest.open("xb") as out:
        while left > 0:
            chunk = src.read(min(_CHUNK, left))
            if not chunk:
                raise PackError(f"member {name!r}: the pack ends inside it (truncated)")
            out.write(chunk)
            left -= len(chunk)


def _extract(tar: tarfile.TarFile, pack: Path, dest: Path) -> list[PurePosixPath]:
    names: list[PurePosixPath] = []
    seen: set[PurePosixPath] = set()
    total = 0
    for count, info in enumerate(tar, start=1):
        if count > MAX_MEMBERS:
            raise PackError(f"{pack} holds more than {MAX_MEMBERS} members")
        path = _checked_name(info.name)
        said = shown(info.name)
        if path in seen:
            raise PackError(f"member {said!r} appears twice")
        seen.add(path)
        target = dest.joinpath(*path.parts)
        if info.isdir():
            target.mkdir(parents=True, exist_ok=True)
            continue
        if not info.isreg():
            raise PackError(f"member {said!r} is {_kind(info)}: only files are read")
        if info.size > MAX_MEMBER_BYTES:
            raise PackError(f"member {said!r} is {info.size} bytes; at most {MAX_MEMBER_BYTES}")
        total += info.size
        if total > MAX_TOTAL_BYTES:
            raise PackError(f"{pack} unpacks to more than {MAX_TOTAL_BYTES} bytes")
        target.parent.mkdir(parents=True, exist_ok=True)
        src = tar.extractfile(info)
        assert src is not None  # a regular member has a file object
        _copy(src, target, info.size, said)
        names.append(path)
    return names


def read_pack(pack: Path, dest: Path) -> list[PurePosixPath]:
    """Unpack pack into dest (an empty folder) safely; the files' names. PackError naming
    the member that is refused, or saying the file is no zstd tar."""
    if not pack.is_file():
        raise PackError(f"no pack at {pack} (a NAME.trajgen.tar.zst file `trajgen pack` wrote)")
    zstandard = zstandard_module()
    decompressor = zstandard.ZstdDecompressor(max_window_size=_MAX_WINDOW)
    try:
        with (
            pack.open("rb") as raw,
            decompressor.stream_reader(raw) as zst,
            tarfile.open(fileobj=zst, mode="r|") as tar,
        ):
            return _extract(tar, pack, dest)
    except (tarfile.TarError, zstandard.ZstdError, EOFError) as exc:
        raise PackError(f"{pack} is not a zstd-compressed tar pack: {exc}") from None
    except OSError as exc:  # a file where a folder is, or the other way round
        where = shown(str(exc.filename))
        raise PackError(f"{where!r} clashes with another member: {exc.strerror}") from None
