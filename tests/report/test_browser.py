"""The HTML report in headless Chromium (Debian's package): it renders, every local link
resolves, the episode video loads, and a hostile reply runs no script."""

from __future__ import annotations

import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import numpy as np
import pytest
from PIL import Image

from conftest import synthetic, write_db
from trajgen.bench import EpisodeRow
from trajgen.report import Report, write_report

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(
    CHROMIUM is None,
    reason="headless Chromium not installed (Debian: apt-get install chromium; "
    "scripts/system-deps.sh installs it when it can)",
)


def chromium(tmp: Path, *args: str) -> str:
    assert CHROMIUM is not None
    profile = f"--user-data-dir={tmp / 'chromium-profile'}"
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           "--no-first-run", "--mute-audio", profile, *args]  # fmt: skip
    # bounded for a loaded machine: Chromium alone takes tens of seconds there
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout


class _Refs(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.refs: list[str] = []
        self.ids: set[str] = set()
        self.scripts = 0
        self.handlers: list[str] = []
        self.video_states: list[str | None] = []
        self.img_states: list[str | None] = []
        self.fits: str | None = None

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        self.refs += [v for k, v in attrs if k in ("href", "src") and v]
        if a.get("id"):
            self.ids.add(str(a["id"]))
        self.scripts += tag == "script"
        self.handlers += [k for k, _ in attrs if k.startswith("on")]
        if tag == "video":
            self.video_states.append(a.get("data-state"))
        if tag == "img":
            self.img_states.append(a.get("data-state"))
        if tag == "html":
            self.fits = a.get("data-fits")


def parse(html: str) -> _Refs:
    p = _Refs()
    p.feed(html)
    return p


@pytest.fixture(scope="module")
def report(recorded: tuple[Path, list[EpisodeRow]], tmp_path_factory: pytest.TempPathFactory
           ) -> Report:  # fmt: skip
    base, rows = recorded
    more = synthetic(3, 5, task_id="place_apple_in_bowl") + synthetic(
        1, 5, task_id="place_apple_in_bowl", variant="numbers", prompt_variant="output_numbers"
    )
    # a worker that runs this module's tests apart builds this fixture again: start afresh
    (base / "browser.db").unlink(missing_ok=True)
    db = write_db(base / "browser.db", [*rows, *more])
    return write_report(db, tmp_path_factory.mktemp("site"))


def test_the_page_renders(report: Report, tmp_path: Path) -> None:
    shot = tmp_path / "index.png"
    chromium(tmp_path, f"--screenshot={shot}", "--window-size=1280,1600", report.index.as_uri())
    pixels = np.asarray(Image.open(shot).convert("RGB"), dtype=np.float32)
    assert pixels.shape[:2] == (1600, 1280)
    assert pixels.std() > 20  # not blank
    assert len(np.unique(pixels.reshape(-1, 3), axis=0)) > 200  # text, tables and plots
    dom = chromium(tmp_path, "--dump-dom", report.index.as_uri())
    assert "Language-model results" in dom and "scripted reference policy" in dom
    # the plots and one thumbnail per episode in the gallery, each linked to its page
    assert dom.count('class="card') == len(report.episode_pages)
    thumbs = dom.count(' at the end" loading=')  # episodes with stills or a video have one
    assert thumbs >= 1 and dom.count("<img") == len(report.plots) + thumbs
    page = parse(chromium(tmp_path, "--virtual-time-budget=5000", "--window-size=1280,900",
                          "--dump-dom", report.index.as_uri()))  # fmt: skip
    assert page.img_states and set(page.img_states) == {"loaded"}
    assert page.fits == "yes"  # nothing wider than the window


def test_every_local_link_resolves(report: Report) -> None:
    pages = [report.index, *report.episode_pages]
    checked = 0
    for page in pages:
        refs = parse(page.read_text())
        for ref in refs.refs:
            url = urlsplit(ref)
            assert url.scheme in ("", "file") and not url.netloc, f"{page.name}: {ref}"
            target = page if not url.path else (page.parent / unquote(url.path)).resolve()
            assert target.is_file(), f"{page.name} links to missing {ref}"
            if url.fragment:
                assert url.fragment in parse(target.read_text()).ids, f"{page.name}: {ref}"
            checked += 1
    assert checked > 50


def test_the_video_loads_and_no_reply_runs_script(report: Report, tmp_path: Path) -> None:
    by_name = {p.name: p for p in report.episode_pages}
    ref_page = by_name["reference-demo-reference-pick_rightmost_can-t0-s0.html"]
    dom = parse(chromium(tmp_path, "--virtual-time-budget=10000", "--dump-dom", ref_page.as_uri()))
    assert dom.video_states == ["loaded"]  # set by the page's script on loadeddata
    # start and end top views, the frame strip, the plan and the tracks: all loaded
    assert len(dom.img_states) >= 4 + 2 and set(dom.img_states) == {"loaded"}
    assert dom.fits == "yes"
    shot = tmp_path / "episode.png"
    chromium(tmp_path, f"--screenshot={shot}", "--window-size=1280,2200", ref_page.as_uri())
    assert np.asarray(Image.open(shot).convert("RGB"), dtype=np.float32).std() > 20
    model_page = by_name["model-demo-main-pick_rightmost_can-t0-s0.html"]
    raw = chromium(tmp_path, "--virtual-time-budget=3000", "--dump-dom", model_page.as_uri())
    dom = parse(raw)
    assert dom.scripts == 1 and dom.handlers == []  # only the page's own script
    assert "pwned" not in raw.split("<title>")[1].split("</title>")[0]
    assert '&lt;script&gt;document.title="pwned"&lt;/script&gt;' in raw
