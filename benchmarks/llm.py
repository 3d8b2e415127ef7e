"""Overheads of the llm and prompts packages, per call.

Measures: hashing a request (the cache key) of a 20-turn conversation behind the full
main prompt; answering it from the response cache (replay); recording it (a write);
rendering the main prompt; and one live call through the real openai SDK to the local
fake server (SDK + HTTP on 127.0.0.1, no model). Run: python benchmarks/llm.py [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from fakes import FakeLLMServer
from trajgen.llm import (
    GenerationParams,
    Message,
    ResponseCache,
    RetryPolicy,
    ScriptedLLM,
    make_llm,
    request_key,
)
from trajgen.llm.caching import CachedLLM
from trajgen.prompts import RobotFacts, render_main_prompt
from trajgen.trajectory import WorkspaceLimits

FACTS = RobotFacts(0.0445, 0.08, (0.0, 0.45, 0.35, 0.0), WorkspaceLimits(), 100)


def _median_ms(fn: Callable[[], object], repeat: int) -> float:
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e3


def _conversation(turns: int) -> list[Message]:
    msgs = [
        Message("system", render_main_prompt(FACTS)),
        Message("user", "The task: open the drawer"),
    ]
    for i in range(turns):
        msgs.append(Message("assistant", f"Step {i}.\n```python\n" + "x = 1\n" * 40 + "```"))
        msgs.append(Message("user", "Your code ran. It printed:\n" + "value 0.123\n" * 30))
    return msgs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", action="store_true", help="print one JSON line of results")
    ap.add_argument("--repeat", type=int, default=200)
    args = ap.parse_args()
    params = GenerationParams()
    msgs = _conversation(10)
    chars = sum(len(m.content) for m in msgs)
    results: dict[str, float | int] = {"messages": len(msgs), "request_chars": chars}
    results["key_ms"] = _median_ms(lambda: request_key("openai", "m", msgs, params), args.repeat)
    results["render_prompt_ms"] = _median_ms(lambda: render_main_prompt(FACTS), args.repeat)
    with tempfile.TemporaryDirectory() as tmp:
        recorder = CachedLLM(ScriptedLLM(["reply"] * (args.repeat + 2)), ResponseCache(tmp))
        counter = iter(range(10**9))
        results["record_ms"] = _median_ms(
            lambda: recorder.complete([*msgs, Message("user", str(next(counter)))], params=params),
            args.repeat,
        )
        replay = make_llm("replay:scripted", cache=ResponseCache(tmp, "replay"))
        hit = [*msgs, Message("user", "0")]
        results["replay_hit_ms"] = _median_ms(
            lambda: replay.complete(hit, params=params), args.repeat
        )
    with FakeLLMServer(default="ok") as srv:
        live = make_llm(
            "openai:test-model",
            base_url=srv.openai_base_url,
            env={"OPENAI_API_KEY": srv.api_key or ""},
            retry=RetryPolicy(max_attempts=1),
        )
        results["live_fake_server_ms"] = _median_ms(
            lambda: live.complete(msgs, params=params), max(20, args.repeat // 10)
        )
    results = {k: round(v, 4) if isinstance(v, float) else v for k, v in results.items()}
    if args.json:
        print(json.dumps(results))
    else:
        for k, v in results.items():
            print(f"{k:>22}: {v}")


if __name__ == "__main__":
    main()
