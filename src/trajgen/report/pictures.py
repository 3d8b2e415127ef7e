"""Pictures of one episode for its report page: its stills, and plots of its record.

The stills kept beside the record (trajgen.environments.stills, every episode since
record version 5, whatever the video setting): the top and front views at the start and
the end, and a strip of top views. For an older record, from its video (two panels: the
view behind the robot, the top-down view with the overlays drawn in the scene): the
top-down scene at the start and at the end, a strip of frames, a thumbnail. The
front-page thumbnail is the top view at the end. From the record (every episode, video
or not): the planned poses of
each executed trajectory from above, over the boxes detect_object printed, with their
height over the poses; and each tracked object's position over time from the track table
the model's judge read. PNG files, Agg backend.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Polygon
from numpy.typing import NDArray

from trajgen.agent.record import AttemptRecord, EpisodeRecord
from trajgen.perception import parse_printout
from trajgen.perception.track_table import parse_track_table

__all__ = ["STRIP_FRAMES", "EpisodePictures", "episode_pictures"]

STRIP_FRAMES = 6
"""Frames in an episode's strip, evenly spaced over the video."""
THUMB_WIDTH = 240
"""px, width of a front-page thumbnail."""


@dataclass(frozen=True)
class EpisodePictures:
    """File names (in the media directory) of an episode's pictures; None / () when
    there is nothing to show them from."""

    start: str | None = None
    end: str | None = None
    strip: tuple[str, ...] = ()
    thumb: str | None = None
    plan: str | None = None
    tracks: str | None = None
    start_front: str | None = None
    end_front: str | None = None
    source: Literal["stills", "video", ""] = ""
    """Where start, end, strip and thumb come from: the episode's stills or its video."""


def _save(image: NDArray[np.uint8], path: Path) -> str:
    from PIL import Image

    Image.fromarray(image).save(path, optimize=True)
    return path.name


def _stills(video: Path, media: Path, stem: str) -> dict[str, object]:
    import imageio.v2 as imageio
    from PIL import Image

    reader = imageio.get_reader(str(video))
    try:
        frames: list[NDArray[np.uint8]] = [np.asarray(f) for f in reader]  # type: ignore[attr-defined]
    finally:
        reader.close()
    if not frames:
        return {}
    h, w = frames[0].shape[:2]
    half = w // 2 if w >= 2 * h else 0  # two panels side by side: the top view is the right one
    first = frames[min(1, len(frames) - 1)][:, half:]
    last = frames[-1][:, half:]
    picks = np.linspace(0, len(frames) - 1, min(STRIP_FRAMES, len(frames))).round().astype(int)
    strip = []
    for k, i in enumerate(picks):
        small = Image.fromarray(frames[i]).resize((w // 2, h // 2))
        strip.append(_save(np.asarray(small), media / f"{stem}-frame{k}.png"))
    thumb = Image.fromarray(np.ascontiguousarray(last))
    thumb = thumb.resize((THUMB_WIDTH, round(THUMB_WIDTH * thumb.height / thumb.width)))
    return {
        "source": "video",
        "start": _save(np.ascontiguousarray(first), media / f"{stem}-start.png"),
        "end": _save(np.ascontiguousarray(last), media / f"{stem}-end.png"),
        "strip": tuple(strip),
        "thumb": _save(np.asarray(thumb), media / f"{stem}-thumb.png"),
    }


def _outputs(attempt: AttemptRecord) -> str:
    return "\n".join(b.output for t in attempt.turns for b in t.blocks)


def _plan_plot(record: EpisodeRecord, path: Path) -> str | None:
    attempt = record.attempts[-1]
    trajs = attempt.executed_paths()
    if not trajs:
        return None
    fig, (top, side) = plt.subplots(
        1, 2, figsize=(9.5, 3.8), gridspec_kw={"width_ratios": [1, 1.3]}
    )
    cmap = plt.get_cmap("viridis")
    for section in parse_printout(_outputs(attempt)):
        for d in section.measured:
            c, s = np.cos(d.yaw_length), np.sin(d.yaw_length)
            ax_l = np.array([c, s]) * d.length / 2
            ax_w = np.array([-s, c]) * d.width / 2
            centre = np.array([d.x, d.y])
            corners = [
                centre + i * ax_l + j * ax_w for i, j in ((1, 1), (1, -1), (-1, -1), (-1, 1))
            ]
            top.add_patch(Polygon(corners, fill=False, edgecolor="#c44e52", linewidth=1.2))
            top.annotate(d.name, (d.x, d.y + d.length / 2 + 0.01), ha="center", fontsize=7)
    start = 0
    for k, poses in enumerate(trajs):
        colour = cmap(k / max(1, len(trajs) - 1))
        label = f"trajectory {k + 1}"
        top.plot(poses[:, 0], poses[:, 1], color=colour, linewidth=1.6, label=label)
        top.plot(poses[-1, 0], poses[-1, 1], "o", color=colour, markersize=3)
        xs = np.arange(start, start + len(poses))
        side.plot(xs, poses[:, 2], color=colour, linewidth=1.6, label=label)
        start += len(poses)
    top.set_aspect("equal", adjustable="datalim")
    top.set_xlabel("x (m), right")
    top.set_ylabel("y (m), away from the robot")
    top.set_title("planned poses from above, detected boxes", fontsize=9)
    side.set_xlabel("pose (all executed trajectories in order)")
    side.set_ylabel("z (m)")
    side.set_title("planned height over the poses", fontsize=9)
    side.legend(fontsize=7, loc="best")
    for ax in (top, side):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path.name


def _tracks_plot(record: EpisodeRecord, path: Path) -> str | None:
    text = record.attempts[-1].tracks
    if not text:
        return None
    try:
        tracks = parse_track_table(text)
    except ValueError:
        return None
    tracks = {k: v for k, v in tracks.items() if len(v.positions)}
    if not tracks:
        return None
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.2), sharex=True)
    for i, (name, tr) in enumerate(tracks.items()):
        p = tr.positions
        for ax, col in zip(axes, (1, 2, 3), strict=True):
            ax.plot(p[:, 0], p[:, col], marker=".", markersize=3, color=f"C{i % 10}", label=name)
    for ax, what in zip(axes, ("x (m)", "y (m)", "z (m)"), strict=True):
        ax.set_ylabel(what)
        ax.set_xlabel("t (s) since the attempt began")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="best")
    fig.suptitle("tracked objects over time (the track table the judge read)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path.name


_FROM_STILLS = {
    "start": "start-top", "end": "end-top", "start_front": "start-front",
    "end_front": "end-front", "thumb": "end-top",
}  # fmt: skip


def _kept_stills(stills: Mapping[str, str]) -> dict[str, object]:
    """The pictures from the episode's stills (kind -> file name in media)."""
    found: dict[str, object] = {k: stills.get(kind) for k, kind in _FROM_STILLS.items()}
    found["strip"] = (stills["strip"],) if "strip" in stills else ()
    found["source"] = "stills"
    return found


def episode_pictures(
    record: EpisodeRecord | None,
    video: Path | None,
    media: Path,
    stem: str,
    stills: Mapping[str, str] | None = None,
) -> EpisodePictures:
    """Write the pictures of one episode to media (names start with stem). stills: the
    episode's stills already placed in media (kind -> file name); without them the
    start, end, strip and thumbnail come from the video."""
    media.mkdir(parents=True, exist_ok=True)
    found: dict[str, object] = {}
    if stills:
        found.update(_kept_stills(stills))
    elif video is not None and video.is_file():
        found.update(_stills(video, media, stem))
    if record is not None and record.attempts:
        found["plan"] = _plan_plot(record, media / f"{stem}-plan.png")
        found["tracks"] = _tracks_plot(record, media / f"{stem}-tracks.png")
    return EpisodePictures(**found)  # type: ignore[arg-type]
