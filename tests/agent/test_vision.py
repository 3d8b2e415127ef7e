"""Camera images for the model (--vision) and for the judge (--judge), through the real SDKs.

The stand-in endpoint decodes every image it receives, so each test checks what the
model really got: how many images, in which message and order, their format and size,
and that they are the very files kept beside the record.
"""

from __future__ import annotations

import hashlib
import json
import socket
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from fakes import FakeLLMServer
from fakes.llm_server import ReceivedImage, RecordedRequest
from fakes.reference_model import reference_replies
from trajgen.agent import EpisodeConfig, EpisodeRecord
from trajgen.cli.app import app
from trajgen.llm import (
    LLM,
    ImageLimit,
    ImagePart,
    ImageSupport,
    LLMConfigError,
    ResponseCache,
    ScriptedLLM,
    fit_image,
    make_llm,
)
from trajgen.llm.images import encode_png
from trajgen.tasks import get_task
from trajgen.wiring import run_episode
from trajgen.wiring.session import SessionRunner

TASK = get_task("pick_rightmost_can")
SMALL = {"vision_size": 64, "judge_size": 48, "judge_frames": 2, "video": False}
MODEL = "stand-in"


def _llm(server: FakeLLMServer, cache: ResponseCache | None = None) -> LLM:
    return make_llm(
        f"openai:{MODEL}", base_url=server.openai_base_url, cache=cache,
        env={"OPENAI_API_KEY": server.api_key or ""},
    )  # fmt: skip


def _sha(image: ReceivedImage) -> str:
    return hashlib.sha256(image.data).hexdigest()


def _episode_images(record: EpisodeRecord) -> list[list[str]]:
    """Per message of the first attempt, the sha256 of each image the record names."""
    return [[i.sha256 for i in m.images] for m in record.attempts[0].messages]


def _check_files(record: EpisodeRecord, out: Path) -> int:
    """Every image the record names is a PNG file beside it with the named hash; the JSON
    holds no inlined image. Returns how many were named."""
    assert record.images is not None
    names = [i for a in record.attempts for m in a.messages for i in m.images]
    names += [i for a in record.attempts if a.judgement for i in a.judgement.images]
    for ref in names:
        data = (out / record.images / ref.file).read_bytes()
        assert hashlib.sha256(data).hexdigest() == ref.sha256 and len(data) == ref.bytes
    text = next(out.glob("*.json")).read_text()
    assert "base64" not in text and "iVBORw0KGgo" not in text  # the PNG signature in base64
    return len(names)


def test_start_and_frames_judge_send_images_in_the_promised_order(tmp_path: Path) -> None:
    config = EpisodeConfig(
        max_attempts=1, vision="start", vision_front=True, vision_detail="low",
        judge="frames", **SMALL,  # type: ignore[arg-type]
    )  # fmt: skip
    with FakeLLMServer(default=reference_replies, models=(MODEL,)) as srv:
        record = run_episode(TASK, _llm(srv), config=config, out_dir=tmp_path)
        requests = srv.chat_requests
    assert record.success_ground_truth is True and record.turns >= 1
    first = requests[0]
    images = first.images()
    # system prompt (with its IMAGES section), then the instruction with top and front view
    assert [len(i) for i in images] == [0, 2]
    assert "IMAGES" in first.texts()[0] and TASK.instruction in first.texts()[1]
    top, front = images[1]
    assert [(i.api_format, i.media_type, i.is_png, i.detail) for i in images[1]] == [
        ("image_url", "image/png", True, "low")
    ] * 2
    assert (top.width, top.height) == (front.width, front.height) == (64, 48)
    assert [_sha(i) for i in images[1]] == _episode_images(record)[1]
    labels = [i.label for i in record.attempts[0].messages[1].images]
    assert labels[0].startswith("top-down") and labels[1].startswith("front")
    # later planning requests carry only those two (start mode adds none after detections)
    for req in requests[1:-1]:
        assert sum(len(i) for i in req.images()) == 2
    # the judge: one message, no track table, 2 time steps x (top, front) at 48 px
    judge = requests[-1]
    (frames,) = judge.images()
    assert len(frames) == 4 and all((f.width, f.height) == (48, 36) for f in frames)
    text = judge.texts()[0]
    assert "No track table" in text and "Tracked objects" not in text
    judged = record.attempts[0].judgement
    assert judged is not None
    assert [i.label.split(" at ")[0] for i in judged.images] == [
        "top-down camera", "front camera", "top-down camera", "front camera"
    ]  # fmt: skip
    assert [_sha(f) for f in frames] == [i.sha256 for i in judged.images]
    assert _check_files(record, tmp_path) == 6


def test_every_detect_attaches_one_boxed_image_per_detection_and_both_keeps_the_table(
    tmp_path: Path,
) -> None:
    config = EpisodeConfig(max_attempts=1, vision="every-detect", judge="both", **SMALL)  # type: ignore[arg-type]
    with FakeLLMServer(default=reference_replies, models=(MODEL,)) as srv:
        record = run_episode(TASK, _llm(srv), config=config, out_dir=tmp_path)
        requests = srv.chat_requests
    attempt = record.attempts[0]
    assert record.success_ground_truth is True
    assert [len(i) for i in requests[0].images()] == [0, 0]  # nothing before a detection
    # each feedback message carries one image per detect_object call of the turn before
    for turn in attempt.turns:
        detects = sum(c.name == "detect_object" for b in turn.blocks for c in b.calls)
        if turn.feedback is None:
            continue
        feedback = next(m for m in attempt.messages if m.content == turn.feedback)
        assert len(feedback.images) == detects
        assert all(
            i.label.startswith("top camera, the frame detect_object(") for i in feedback.images
        )
    assert sum(len(m.images) for m in attempt.messages) >= 1
    last_plan = requests[-2].images()
    assert [_sha(i) for m in last_plan for i in m] == [
        i.sha256 for m in attempt.messages for i in m.images
    ][: sum(len(m) for m in last_plan)]
    assert all((i.width, i.height) == (64, 48) for m in last_plan for i in m)
    judge = requests[-1]
    assert "Tracked objects (camera)" in judge.texts()[0]  # both: the table stays
    assert len(judge.images()[0]) == 4
    _check_files(record, tmp_path)


def test_replay_with_images_is_exact_and_another_image_misses(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    config = EpisodeConfig(max_attempts=1, vision="start", judge="frames", **SMALL)  # type: ignore[arg-type]
    cache = tmp_path / "cache"
    with FakeLLMServer(default=reference_replies, models=(MODEL,)) as srv:
        recorded = run_episode(TASK, _llm(srv, ResponseCache(cache, "record")), config=config)

    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("a socket was opened during replay")

    monkeypatch.setattr(socket.socket, "connect", refuse)
    monkeypatch.setattr(socket, "create_connection", refuse)
    offline = make_llm(f"openai:{MODEL}", cache=ResponseCache(cache, "replay"))
    replayed = run_episode(TASK, offline, config=config)
    assert replayed.without_timings() == recorded.without_timings()
    bigger = config.model_copy(update={"vision_size": 72})  # same text, other image bytes
    missed = run_episode(TASK, offline, config=bigger)
    assert missed.end_reason == "llm_error" and missed.turns == 0


def test_numbers_output_mode_with_vision_attaches_images_to_detect_tags(tmp_path: Path) -> None:
    config = EpisodeConfig(
        max_attempts=1, prompt_variant="output_numbers", vision="every-detect", **SMALL,  # type: ignore[arg-type]
    )  # fmt: skip
    script = ["<detect>can</detect>", "<task_completed/>", "```python\ntask_failed()\n```"]
    with FakeLLMServer(script, models=(MODEL,)) as srv:
        record = run_episode(TASK, _llm(srv), config=config, out_dir=tmp_path)
        requests = srv.chat_requests
    assert len(requests) == 3
    assert "IMAGES" in requests[0].texts()[0] and "<trajectory>" in requests[0].texts()[0]
    second = requests[1].images()
    assert [len(i) for i in second] == [0, 0, 0, 1]  # the detection's result carries its image
    assert "can 1: position" in requests[1].texts()[3]
    assert record.success_model is False
    _check_files(record, tmp_path)


def test_a_backend_that_takes_no_images_is_refused_before_the_episode() -> None:
    scripted = ScriptedLLM(["never sent"])
    with pytest.raises(LLMConfigError, match="takes none: scripted replies") as exc:
        run_episode(TASK, scripted, config=EpisodeConfig(vision="start", video=False))
    assert "--vision none" in str(exc.value)
    assert scripted.calls == []
    env = {"OPENAI_API_KEY": "k"}
    for spec, config in (
        ("openai:gpt-3.5-turbo", EpisodeConfig(vision="every-detect", video=False)),
        ("ollama:llama3.1", EpisodeConfig(judge="frames", video=False)),
    ):
        llm = make_llm(spec, base_url="http://127.0.0.1:9/v1", env=env)
        with pytest.raises(LLMConfigError, match=r"--(vision|judge) .* takes none"):
            run_episode(TASK, llm, config=config)
    assert make_llm("ollama:llava", base_url="http://127.0.0.1:9/v1").image_support.accepts == "yes"  # type: ignore[attr-defined]


def test_the_scripted_reference_ignores_images_and_still_records_them(tmp_path: Path) -> None:
    config = EpisodeConfig(max_attempts=1, vision="every-detect", judge="frames", **SMALL)  # type: ignore[arg-type]
    record = run_episode(TASK, config=config, out_dir=tmp_path)
    assert record.scripted_reference and record.success_ground_truth is True
    judged = record.attempts[0].judgement
    assert judged is not None and "No scripted judge reads camera frames" in judged.reply
    assert _check_files(record, tmp_path) >= 5
    data = json.loads(next(tmp_path.glob("*.json")).read_text())
    assert data["config"]["vision"] == "every-detect" and data["images"].endswith(".images")


class _SmallLimitLLM(ScriptedLLM):
    """A scripted stand-in declaring a provider limit of 32 px per side."""

    image_support = ImageSupport("yes", ImageLimit(max_side_px=32, max_bytes=10**6))


def test_an_image_above_the_provider_limit_is_downscaled_with_a_note(tmp_path: Path) -> None:
    llm = _SmallLimitLLM([TASK.reference] * 12)
    config = EpisodeConfig(max_attempts=1, vision="start", **SMALL)  # type: ignore[arg-type]
    record = run_episode(TASK, llm, config=config, out_dir=tmp_path)
    (image,) = record.attempts[0].messages[1].images
    assert (image.width, image.height) == (32, 24)
    assert image.note is not None and "downscaled from 64x48 px" in image.note
    assert "32 px per side" in image.note
    sent = llm.calls[0][1].images  # type: ignore[attr-defined]
    assert [(i.width, i.height) for i in sent] == [(32, 24)]
    _check_files(record, tmp_path)


def test_fit_image_meets_a_byte_limit_by_shrinking() -> None:
    noise = np.random.default_rng(0).integers(0, 255, (120, 160, 3), dtype=np.uint8)
    image = encode_png(noise, "noise")
    fitted = fit_image(image, ImageLimit(max_side_px=4096, max_bytes=len(image.png) // 4))
    assert len(fitted.png) <= len(image.png) // 4 and fitted.width < 160
    assert fitted.note is not None and "bytes per image" in fitted.note
    assert fit_image(image, ImageLimit(160, 10**7)) is image


def test_vision_settings_name_the_valid_values_and_switch_on_the_vision_part() -> None:
    with pytest.raises(ValueError, match="valid: none, start, every-detect"):
        EpisodeConfig(vision="always")
    with pytest.raises(ValueError, match="valid: tracks, frames, both"):
        EpisodeConfig(judge="video")
    with pytest.raises(ValueError, match="valid: low, high, auto"):
        EpisodeConfig(vision_detail="max")
    assert "vision" not in EpisodeConfig().variant().additions
    assert EpisodeConfig(vision="start").variant().additions == ("vision",)
    assert EpisodeConfig(judge="frames").variant().additions == ()
    numbers = EpisodeConfig(vision="start", prompt_variant="output_numbers").variant()
    assert numbers.output == "numbers" and "vision" in numbers.additions
    assert "vision" not in EpisodeConfig(prompt_variant="main+hints").variant().additions


def test_anthropic_image_blocks_arrive_after_the_text(tmp_path: Path) -> None:
    pytest.importorskip("anthropic")
    config = EpisodeConfig(max_attempts=1, vision="start", **SMALL)  # type: ignore[arg-type]
    with FakeLLMServer(default=reference_replies, models=(MODEL,)) as srv:
        llm = make_llm(
            f"anthropic:{MODEL}", base_url=srv.anthropic_base_url,
            env={"ANTHROPIC_API_KEY": srv.api_key or ""},
        )  # fmt: skip
        record = run_episode(TASK, llm, config=config, out_dir=tmp_path)
        first: RecordedRequest = srv.chat_requests[0]
    (images,) = first.images()  # the system prompt travels apart
    assert [(i.api_format, i.media_type, i.width, i.height) for i in images] == [
        ("image", "image/png", 64, 48)
    ]
    assert first.messages[0]["content"][0]["type"] == "text"
    assert [_sha(i) for i in images] == _episode_images(record)[1]


def test_image_part_hash_is_of_the_png_bytes() -> None:
    part = ImagePart(b"\x89PNG-not-really", 1, 1, "x")
    assert part.sha256 == hashlib.sha256(b"\x89PNG-not-really").hexdigest()


def test_trajgen_run_passes_the_image_options_to_the_episode(tmp_path: Path) -> None:
    with FakeLLMServer(default=reference_replies, api_key=None, models=("stand-vl",)) as srv:
        args = ["run", "--task", TASK.id, "--llm", "vllm:stand-vl", "--base-url",
                srv.openai_base_url, "--record", str(tmp_path), "--no-video", "--json",
                "--attempts", "1", "--vision", "every-detect", "--vision-size", "64",
                "--vision-detail", "high", "--judge", "frames", "--judge-frames", "1"]  # fmt: skip
        result = CliRunner().invoke(app, args)
        judge = srv.chat_requests[-1].images()[0]
    assert result.exit_code == 0, result.output
    assert [(i.width, i.height, i.detail) for i in judge] == [(320, 240, "high")] * 2
    (path,) = tmp_path.glob("*.json")
    record = EpisodeRecord.model_validate_json(path.read_text())
    assert record.config.vision == "every-detect" and record.config.judge_frames == 1
    sizes = {(i.width, i.height) for m in record.attempts[0].messages for i in m.images}
    assert sizes == {(64, 48)}
    _check_files(record, tmp_path)


def test_a_chat_session_keeps_earlier_images_in_its_context(tmp_path: Path) -> None:
    config = EpisodeConfig(max_attempts=1, vision="start", **SMALL)  # type: ignore[arg-type]
    with FakeLLMServer(default=reference_replies, models=(MODEL,)) as srv:
        with SessionRunner(TASK, _llm(srv), config=config, out_dir=tmp_path) as session:
            first = session.run(TASK.instruction)
            n_first = len(srv.chat_requests)
            second = session.run(TASK.instruction)
        opening = srv.chat_requests[n_first]  # the second command's first request
    earlier = [i.sha256 for i in first.attempts[0].messages[1].images]
    own = second.attempts[0].messages
    sent = [[_sha(i) for i in m] for m in opening.images()]
    assert sent[1] == earlier  # the first command's image, from the context
    assert sent[-1] == [i.sha256 for i in own[len(sent) - 1].images] and len(sent[-1]) == 1
    assert sent[-1] != earlier  # a fresh render of the scene as the first command left it
    for record in (first, second):
        assert record.images is not None and (tmp_path / record.images).is_dir()
