"""The live viewer under a virtual display (Xvfb): a window opens, shows the scene and
the overlays' colours; without a display the message says what to do."""

from __future__ import annotations

import os
import shutil
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from trajgen.agent.config import EpisodeConfig
from trajgen.sim import World
from trajgen.tasks import episode_rng, get_task
from trajgen.viz import BoxMark, OverlayTimeline
from trajgen.viz import viewer as viewer_module
from trajgen.viz.overlays import EXECUTED_RGBA
from trajgen.viz.viewer import LiveViewer, ViewerError
from trajgen.wiring.episode import RunOptions, run_episode
from trajgen.wiring.session import SessionOptions, SessionRunner

XVFB = shutil.which("Xvfb")
XWD = shutil.which("xwd")
needs_x = pytest.mark.skipif(
    XVFB is None or XWD is None,
    reason="Xvfb and xwd not installed (Debian: apt-get install xvfb x11-apps; "
    "scripts/system-deps.sh installs them)",
)


def _xvfb(monkeypatch: pytest.MonkeyPatch, screen: str) -> Iterator[str]:
    """An Xvfb display of the given screen (WxHxD) as DISPLAY, stopped afterwards."""
    assert XVFB is not None
    number = 90 + os.getpid() % 800
    name = f":{number}"
    proc = subprocess.Popen([XVFB, name, "-screen", "0", screen, "-nolisten", "tcp"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    deadline = time.monotonic() + 60  # Xvfb starts in well under a second unless loaded
    while not Path(f"/tmp/.X11-unix/X{number}").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    monkeypatch.setenv("DISPLAY", name)
    try:
        yield name
    finally:
        proc.terminate()
        proc.wait(timeout=10)


@pytest.fixture
def display(monkeypatch: pytest.MonkeyPatch) -> Iterator[str]:
    """A screen large enough to count the overlays' pixels in."""
    yield from _xvfb(monkeypatch, "1024x768x24")


@pytest.fixture
def small_display(monkeypatch: pytest.MonkeyPatch) -> Iterator[str]:
    """A small screen, so a small window: the episode waits on every frame the viewer
    draws (in software, on a CPU-only machine), and these tests read no pixels."""
    yield from _xvfb(monkeypatch, "320x240x24")


def xwd_rgb(display: str) -> np.ndarray:
    """A screenshot of the whole screen (xwd's format: header, colormap, pixels)."""
    assert XWD is not None
    raw = subprocess.run([XWD, "-root", "-silent", "-display", display],
                         capture_output=True, check=True, timeout=30).stdout  # fmt: skip
    head = np.frombuffer(raw[:100], dtype=">u4")
    header_size, width, height = int(head[0]), int(head[4]), int(head[5])
    bytes_per_line, ncolors = int(head[12]), int(head[19])
    step = int(head[11]) // 8  # bytes per pixel: 4 (BGRX) or 3 (BGR), least significant first
    assert step in (3, 4) and int(head[7]) == 0
    start = header_size + 12 * ncolors
    pixels = np.frombuffer(raw[start : start + height * bytes_per_line], dtype=np.uint8)
    rows = pixels.reshape(height, bytes_per_line)[:, : width * step].reshape(height, width, step)
    return rows[..., [2, 1, 0]]


def test_no_display_is_a_clear_message(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    task = get_task("pick_rightmost_can")
    world = World(task.build_scene(episode_rng(task.id, 0, 0)))
    with pytest.raises(ViewerError, match=r"needs a display.*xvfb-run"):
        LiveViewer(world.model, OverlayTimeline("x"))


@needs_x
def test_viewer_window_shows_scene_and_overlays(display: str) -> None:
    task = get_task("pick_rightmost_can")
    world = World(task.build_scene(episode_rng(task.id, 0, 0)))
    tl = OverlayTimeline(task.instruction)
    tl.boxes(0.0, [BoxMark("can 1", (0.0, 0.5, 0.06), 0.2, 0.3, 0.12, 0.0)])
    tl.sample(0.0, (-0.3, 0.3, 0.05), 0.08, False)
    tl.sample(0.0, (0.3, 0.7, 0.05), 0.08, False)
    viewer = LiveViewer(world.model, tl, speed=1.0)
    try:
        for _ in range(5):
            viewer.offer(world.data, force=True)
        mag = np.array(EXECUTED_RGBA[:3]) * 255  # the executed path
        cyan = np.array([0.1, 0.9, 1.0]) * 255  # the first box

        def count(shot: np.ndarray, rgb: np.ndarray) -> int:
            return int((np.abs(shot - rgb).max(axis=2) < 60).sum())

        shot = np.zeros((1, 1, 3), dtype=int)
        for _ in range(120):  # the window appears once GLFW and the first syncs are done
            time.sleep(0.5)
            shot = xwd_rgb(display).astype(int)
            if shot.std() > 20 and count(shot, mag) > 20 and count(shot, cyan) > 20:
                break
            viewer.offer(world.data, force=True)  # sync again: a window may miss a frame
        assert viewer.broken is None
        assert shot.std() > 20  # not blank
        assert count(shot, mag) > 20 and count(shot, cyan) > 20
    finally:
        viewer.close()
        world.close()


def few_frames(monkeypatch: pytest.MonkeyPatch) -> None:
    """3 frames per simulated second instead of VIEWER_FPS: the episode waits on every frame
    the window draws, and these tests prove that the episode runs beside the window and
    the window beside the episode, not how smooth it looks."""
    monkeypatch.setattr(viewer_module, "VIEWER_FPS", 3.0)


@pytest.mark.slow
@needs_x
def test_run_episode_with_viewer(small_display: str, monkeypatch: pytest.MonkeyPatch) -> None:
    few_frames(monkeypatch)
    config = EpisodeConfig(max_attempts=1, video=False)
    record = run_episode("push_can_right", config=config, run=RunOptions(viewer_speed=50.0))
    assert record.success_ground_truth is True


@pytest.mark.slow
@needs_x
def test_a_chat_session_follows_its_commands_in_the_viewer(
    small_display: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    few_frames(monkeypatch)
    task = get_task("push_can_right")
    config = EpisodeConfig(max_attempts=1, video=False)
    with SessionRunner(task, config=config, options=SessionOptions(viewer_speed=50.0)) as session:
        assert session.viewer is not None
        record = session.run(task.instruction)
        assert session.viewer.broken is None and session.viewer.frames > 0
    assert record.success_ground_truth is True
