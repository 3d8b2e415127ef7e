"""Hostile replies through the real loop: parent memory and stall per reply shape.

Each case is one episode of pick_rightmost_can (video off, one attempt) whose model,
FakeLLMServer on 127.0.0.1 through the real openai SDK, sends one hostile reply and
then finishes. Per case it prints the parent's RSS before the episode and its peak
(MB), the peak over that of a benign reply ("growth"), the stall: the time from the
hostile reply's request to the next request, less the time its blocks ran (what the
host itself spent outside the blocks; a handler's time, as detect_object parsing a
query, counts as the block's), the record's size (MB) and how the episode ended (or the
exception that ended the process, before the fixes).

Cases (from the issue "Hostile text and code"):
- detect_query_120k: detect_object('a' + ' ' * 120_000 + 'b') in a code block
- fence_200k_spaces: a fence followed by 200,000 spaces
- bare_fence_200k_nots: a bare fence followed by 200,000 repetitions of "not "
- numbers_detect_40k: numbers mode, an unclosed <detect> of 40,000 characters
- numbers_400_nines: numbers mode, a pose whose x is 400 nines
- trajectory_10mb: numbers mode, a 10 MB <trajectory> block
- print_400_blocks: 400 code blocks each printing 20,000 characters

Each case runs in a fresh process (--cap s at most, then it is reported as a timeout).
Targets: growth <= 200 MB and stall <= 2 s for every case. Usage:
python benchmarks/hostile_text.py [--json] [--cap S] [--only NAME ...]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from measure import machine

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

TASK = "pick_rightmost_can"
DONE_CODE = "Done.\n```python\ntask_completed()\n```"
DONE_NUMBERS = "<task_completed/>"
_POSE = "[0.1, 0.4, 0.2, 0.0, 1], "

CASES: dict[str, tuple[str, str]] = {
    "benign": ("main", "```python\nprint('hello')\n```"),
    "detect_query_120k": ("main", "```python\ndetect_object('a' + ' ' * 120_000 + 'b')\n```"),
    "fence_200k_spaces": ("main", "```" + " " * 200_000 + "b"),
    "bare_fence_200k_nots": ("main", "```\n" + "not " * 200_000),
    "numbers_detect_40k": ("output_numbers", "<detect>" + "a " * 20_000),
    "numbers_400_nines": (
        "output_numbers",
        "<trajectory>[[" + "9" * 400 + ", 0.4, 0.2, 0.0, 1]]</trajectory>",
    ),
    "trajectory_10mb": (
        "output_numbers",
        "<trajectory>[" + _POSE * (10_000_000 // len(_POSE)) + "]</trajectory>",
    ),
    "print_400_blocks": ("main", "```python\nprint('p' * 20_000)\n```\n" * 400),
}
"""name -> (prompt variant, the hostile reply)."""


def _status_mb(field: str) -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1]) / 1024
    return float("nan")


def run_case(name: str) -> dict[str, Any]:
    """One case in this process: the figures as a dict."""
    from fakes import FakeLLMServer, FakeReply
    from trajgen.agent import EpisodeConfig, load_record
    from trajgen.llm import make_llm
    from trajgen.wiring import run_episode

    variant, reply = CASES[name]
    done = DONE_NUMBERS if variant == "output_numbers" else DONE_CODE
    out: dict[str, Any] = {"case": name, "reply_chars": len(reply)}
    hostile = FakeReply(reply, completion_tokens=1_000)  # within the episode's token budget
    with (
        tempfile.TemporaryDirectory() as tmp,
        FakeLLMServer([hostile, done], default=DONE_CODE, api_key=None) as srv,
    ):
        llm = make_llm("vllm:test-model", base_url=srv.openai_base_url, env={"OPENAI_API_KEY": "k"})
        config = EpisodeConfig(video=False, max_attempts=1, prompt_variant=variant)
        out["rss_before_mb"] = round(_status_mb("VmRSS"), 1)
        t0 = time.perf_counter()
        try:
            run_episode(TASK, llm, config=config, out_dir=Path(tmp))
            out["ended"] = "ran"
        except BaseException as exc:  # the figure is how it ended
            out["ended"] = f"{type(exc).__name__}: {str(exc)[:120]}"
        out["wall_s"] = round(time.perf_counter() - t0, 2)
        out["peak_rss_mb"] = round(_status_mb("VmHWM"), 1)
        arrivals = srv.arrivals
        paths = list(Path(tmp).glob("*.json"))
        blocks_s = 0.0
        if paths:
            out["record_mb"] = round(paths[0].stat().st_size / 1e6, 3)
            try:
                record = load_record(paths[0])
                out["end_reason"] = record.end_reason
                turns = record.attempts[0].turns
                blocks_s = sum(b.duration_s for b in turns[0].blocks) if turns else 0.0
            except Exception as exc:  # a record the code under test could not read back
                out["end_reason"] = f"unreadable: {type(exc).__name__}"
        else:
            out["record_mb"] = None
        held = arrivals[1] - arrivals[0] if len(arrivals) >= 2 else None
        out["turn_s"] = None if held is None else round(held, 2)
        out["stall_s"] = None if held is None else round(held - blocks_s, 2)
        out["blocks_s"] = round(blocks_s, 2)
    return out


def _child(name: str, cap: float) -> dict[str, Any]:
    argv = [sys.executable, __file__, "--child", name]
    try:
        proc = subprocess.run(argv, capture_output=True, text=True, timeout=cap, check=False)
    except subprocess.TimeoutExpired:
        return {"case": name, "ended": f"timeout after {cap:.0f} s"}
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if not lines:
        return {"case": name, "ended": f"process exit {proc.returncode}: {proc.stderr[-300:]}"}
    return dict(json.loads(lines[-1]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--cap", type=float, default=240.0)
    parser.add_argument("--only", nargs="*", default=None)
    parser.add_argument("--child", default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child is not None:
        print(json.dumps(run_case(args.child)), flush=True)
        return
    names = ["benign", *[n for n in CASES if n != "benign" and (not args.only or n in args.only)]]
    rows = [_child(n, args.cap) for n in names]
    base = next((r.get("peak_rss_mb") for r in rows if r["case"] == "benign"), None)
    for r in rows:
        peak = r.get("peak_rss_mb")
        r["growth_mb"] = None if peak is None or base is None else round(peak - base, 1)
    if args.json:
        print(json.dumps({"machine": machine(), "cases": rows}))
        return
    print(f"machine: {machine()}")
    keys = ("growth_mb", "peak_rss_mb", "turn_s", "blocks_s", "stall_s", "record_mb")
    print(f"{'case':22} " + " ".join(f"{k:>11}" for k in keys) + "  ended")
    for r in rows:
        cells = " ".join(f"{'-' if r.get(k) is None else r[k]!s:>11}" for k in keys)
        print(f"{r['case']:22} {cells}  {r.get('end_reason') or r.get('ended')}")


if __name__ == "__main__":
    main()
