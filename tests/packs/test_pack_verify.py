"""A tiny real sweep through the stand-in OpenAI-compatible server with the response cache
on, packed, then verified offline once the server is gone: identical, exit 0. Tampered
copies of the pack (a recorded reply removed, a stored reply or verdict changed) are
not replayable or different, naming the entry or the field; two packs of two models
make one leaderboard whose Wilson and McNemar figures are computed here from their
definitions."""

from __future__ import annotations

import json
import math
import re
import socket
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from fakes import FakeLLMServer
from fakes.llm_server import RecordedRequest
from fakes.reference_model import is_judge_request, reference_replies
from trajgen.agent import load_record
from trajgen.cli.app import app
from trajgen.packs import PackManifest, read_pack, write_pack
from trajgen.packs.manifest import MANIFEST, sha256_of

TASK = "pick_rightmost_can"
Z = 1.959963984540054


def idle(request: RecordedRequest) -> str:
    """A stand-in model that does nothing and then judges, rightly, that it failed."""
    if is_judge_request(request):
        return "Nothing moved.\n```python\ntask_failed()\n```"
    return "```python\ntask_completed()\n```"


@dataclass(frozen=True)
class Packs:
    root: Path
    good: Path  # the stand-in answering as the scripted reference: 2 successes
    idle: Path  # the idle stand-in: 1 failure (trial 0), and the scripted reference's trial 0
    cache: Path


def _sweep(
    root: Path, name: str, model: str, answer: object, cache: Path, trials: int, also: str = ""
) -> Path:
    db = root / f"{name}.db"
    with FakeLLMServer(default=answer, api_key=None, models=(model,)) as srv:  # type: ignore[arg-type]
        args = f"bench --tasks {TASK} --trials {trials} --workers 1 --video none".split()
        args += ["--llm", f"vllm:{model}{also}", "--base-url", srv.openai_base_url]
        args += ["--db", str(db), "--cache", str(cache)]
        result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    out = root / f"{name}.trajgen.tar.zst"
    packed = CliRunner().invoke(app, ["pack", "--db", str(db), "--out", str(out)])
    assert packed.exit_code == 0, packed.output
    return out


@pytest.fixture(scope="module")
def packs(tmp_path_factory: pytest.TempPathFactory) -> Packs:
    root = tmp_path_factory.mktemp("packs")
    cache = root / "cache"
    good = _sweep(root, "good", "stand-in", reference_replies, cache, trials=2)
    lazy = _sweep(root, "idle", "idle", idle, cache, trials=1, also=",reference")
    return Packs(root, good, lazy, cache)


@pytest.fixture
def no_network(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("a socket was opened during verify")

    monkeypatch.setattr(socket.socket, "connect", refuse)
    monkeypatch.setattr(socket, "create_connection", refuse)
    yield


def _retouched(pack: Path, out: Path, change: object) -> Path:
    """A copy of pack with change(root) applied to its files and its manifest brought up
    to date (as someone altering a pack would)."""
    root = out.with_suffix(".d")
    root.mkdir()
    read_pack(pack, root)
    change(root)  # type: ignore[operator]
    manifest = PackManifest.model_validate_json((root / MANIFEST).read_text())
    members = [
        m.model_copy(
            update={"sha256": sha256_of(root / m.name), "bytes": (root / m.name).stat().st_size}
        )
        for m in manifest.members
        if (root / m.name).exists()
    ]
    (root / MANIFEST).write_text(manifest.model_copy(update={"members": members}).model_dump_json())
    write_pack(root, out)
    return out


def _records(root: Path) -> dict[int, Path]:
    """The model's records in an unpacked pack, by trial."""
    found = {}
    for path in (root / "results").rglob("*-artifacts/**/*.json"):
        record = load_record(path)
        if record.counts_as_model:
            found[record.trial] = path
    return found


def test_the_pack_holds_its_manifest_records_specs_replies_report_and_provenance(
    packs: Packs, tmp_path: Path
) -> None:
    names = {n.as_posix() for n in read_pack(packs.good, tmp_path)}
    manifest = PackManifest.model_validate_json((tmp_path / MANIFEST).read_text())
    assert {m.name for m in manifest.members} == names - {MANIFEST}
    assert all(sha256_of(tmp_path / m.name) == m.sha256 for m in manifest.members)
    assert manifest.database == "results/good.db" and "results/good.db" in names
    assert len(manifest.episodes) == 2
    assert {e.cache for e in manifest.episodes} == {"cache/vllm/stand-in"}
    replies = {n for n in names if n.startswith("cache/vllm/stand-in/")}
    assert replies and replies == {
        f"cache/vllm/stand-in/{p.name}" for p in (packs.cache / "vllm" / "stand-in").iterdir()
    }
    assert not any(n.startswith("cache/vllm/idle/") for n in names)  # the other model's
    assert "report/index.html" in names and "provenance.json" in names
    assert "Experiment sweep: success" in (tmp_path / "report" / "leaderboard.html").read_text()
    assert sum(n.startswith("specs/") for n in names) == 2
    for path in _records(tmp_path).values():
        prov = load_record(path).provenance
        assert prov is not None and prov.packages["mujoco"] and prov.cpu
        assert prov.gl_renderer  # the camera rendered: its context named its renderer
    said = json.loads((tmp_path / "provenance.json").read_text())
    assert len(said["episodes"]) == 2 and said["packed_by"]["python"]


def test_verify_replays_every_episode_offline_identical(packs: Packs, no_network: None) -> None:
    result = CliRunner().invoke(app, ["verify", str(packs.good)])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert sum(line.startswith("identical ") for line in lines) == 2
    assert "2 episodes: 2 identical, 0 different, 0 not replayable" in result.output
    assert "within 0.005 + 2% of the larger" in result.output
    assert any(line.startswith("recorded on (2 episodes): CPU ") for line in lines)
    assert any(line.startswith("replayed on: CPU ") and "mujoco " in line for line in lines)


def test_a_missing_reply_is_not_replayable_and_a_changed_reply_is_different(
    packs: Packs, tmp_path: Path, no_network: None
) -> None:
    missing: list[str] = []

    def tamper(root: Path) -> None:
        records = _records(root)
        first = load_record(records[0])
        feedback = first.attempts[0].turns[0].feedback
        for entry in (root / "cache").rglob("*.json"):
            if json.loads(entry.read_text())["request"]["last_message"]["content"] == feedback:
                missing.append(entry.name)
                entry.unlink()
        second = json.loads(records[1].read_text())
        second["attempts"][0]["turns"][0]["reply"] += "\n# an edit"
        records[1].write_text(json.dumps(second))

    pack = _retouched(packs.good, tmp_path / "t.trajgen.tar.zst", tamper)
    assert len(missing) == 1  # the second request of trial 0 only
    result = CliRunner().invoke(app, ["verify", str(pack)])
    assert result.exit_code == 1, result.output
    lines = result.output.splitlines()
    (gone,) = [line for line in lines if line.startswith("not replayable ")]
    assert "trial 0 " in gone and f"cache/vllm/stand-in/{missing[0]} is missing" in gone
    (changed,) = [line for line in lines if line.startswith("different ")]
    assert "trial 1 " in changed and "attempt 0, turn 0: reply: recorded" in changed
    assert "an edit" in changed


def test_a_changed_verdict_is_different_naming_the_field(packs: Packs, tmp_path: Path) -> None:
    def tamper(root: Path) -> None:
        path = _records(root)[0]
        data = json.loads(path.read_text())
        assert data["success_ground_truth"] is False
        data["success_ground_truth"] = True
        path.write_text(json.dumps(data))

    pack = _retouched(packs.idle, tmp_path / "v.trajgen.tar.zst", tamper)
    result = CliRunner().invoke(app, ["verify", str(pack)])
    assert result.exit_code == 1, result.output
    (changed,) = [line for line in result.output.splitlines() if line.startswith("different")]
    assert "trial 0 " in changed
    assert changed.endswith("success_ground_truth: recorded True, replayed False")
    assert "2 episodes: 1 identical, 1 different" in result.output
    (same,) = [line for line in result.output.splitlines() if line.startswith("identical")]
    assert "| reference:policy|" in same and same.endswith(
        "scripted reference: replayed without a cache (it is deterministic)"
    )


def test_a_member_changed_behind_the_manifest_is_refused(packs: Packs, tmp_path: Path) -> None:
    root = tmp_path / "d"
    root.mkdir()
    read_pack(packs.good, root)
    path = next((root / "cache").rglob("*.json"))
    path.write_text(path.read_text().replace('"text"', '"text" ', 1))
    write_pack(root, tmp_path / "x.trajgen.tar.zst")
    result = CliRunner().invoke(app, ["verify", str(tmp_path / "x.trajgen.tar.zst")])
    assert result.exit_code == 2
    assert "does not match the manifest's SHA-256" in result.output
    assert path.relative_to(root).as_posix() in result.output


def _wilson(k: int, n: int) -> tuple[float, float]:
    """The Wilson score interval from its definition: the p whose score statistic
    |k - n p| / sqrt(n p (1 - p)) equals z, found as the roots of the quadratic."""
    a = n + Z * Z
    b = -(2 * k + Z * Z)
    c = k * k / n
    root = math.sqrt(b * b - 4 * a * c)
    return (-b - root) / (2 * a), (-b + root) / (2 * a)


def test_the_leaderboard_of_two_packs(packs: Packs, tmp_path: Path) -> None:
    html = tmp_path / "board.html"
    result = CliRunner().invoke(
        app, ["leaderboard", str(packs.good), str(packs.idle), "--html", str(html)]
    )
    assert result.exit_code == 0, result.output
    text = result.output
    low, high = _wilson(2, 2)
    assert f"100% (2/2) [{100 * low:.0f}\u2013{100 * high:.0f}]" in text  # [34-100]
    low, high = _wilson(0, 1)
    assert f"0% (0/1) [{100 * low:.0f}\u2013{100 * high:.0f}]" in text  # [0-79]
    # one shared trial, only the first model succeeded: p = 2 * P(X <= 0), X ~ Bin(1, 1/2)
    pair = next(
        line for line in text.splitlines() if line.startswith("vllm:stand-in") and "idle" in line
    )
    cells = re.split(r"\s{2,}", pair)
    assert cells[2:] == ["1", "0", "1", "0", "1"]
    assert "sources: good, idle" in text
    assert "1 scripted-reference or control episodes are not counted" in text
    assert "scripted reference" not in text.split("paired comparisons")[1]
    page = html.read_text()
    assert "Experiment sweep: paired comparisons" in page and "vllm:idle" in page


@pytest.mark.parametrize(
    ("change", "said"),
    [
        (
            lambda spec: spec | {"segmenter": {"detector": "owlv2", "weights": "/w"}},
            "its detector 'owlv2' loads weights a pack cannot vouch for",
        ),
        (lambda spec: None, "its record holds no spec"),
    ],
    ids=["detector-with-weights", "no-spec"],
)
def test_an_episode_that_must_not_run_here_is_not_replayable(
    packs: Packs, tmp_path: Path, change: Any, said: str
) -> None:
    def tamper(root: Path) -> None:
        path = _records(root)[0]
        data = json.loads(path.read_text())
        data["spec"] = change(data["spec"])
        path.write_text(json.dumps(data))
        manifest = PackManifest.model_validate_json((root / MANIFEST).read_text())
        only = [e for e in manifest.episodes if e.record and path.name in e.record]
        (root / MANIFEST).write_text(
            manifest.model_copy(update={"episodes": only}).model_dump_json()
        )

    pack = _retouched(packs.good, tmp_path / "r.trajgen.tar.zst", tamper)
    result = CliRunner().invoke(app, ["verify", str(pack)])
    assert result.exit_code == 1, result.output
    (line,) = [line for line in result.output.splitlines() if line.startswith("not replayable")]
    assert said in line
