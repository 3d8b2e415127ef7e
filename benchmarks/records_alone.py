"""Every seed a level of episode_concurrency.py ran, run again one at a time (not a test):
whether each record is the same as when it ran among the others in flight.

Reads the JSON an episode_concurrency.py run printed (its last line), takes the outcomes
of the level with --in-flight episodes in flight, and runs each of those episodes alone in
this process against the same stand-in model (the scripted reference's replies, answering
after --delay s), comparing ground truth, verdict, end reason, turns and the record's
digest (episode_concurrency.record_digest). Prints one JSON line: how many were compared,
how many are identical, and those that differ.

python benchmarks/records_alone.py RUN.json [--in-flight 100] [--delay 0.05]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from pathlib import Path
from typing import Any

from measure import machine  # first: pins thread pools before numpy loads

# isort: split

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from episode_concurrency import MODEL, record_digest
from fakes.llm_server import FakeLLMServer
from fakes.reference_model import reference_replies
from trajgen.api import run


def alone(base_url: str, task: str, trial: int) -> list[Any]:
    """The outcome of task's trial run alone: as episode_concurrency.py lists it."""
    with tempfile.TemporaryDirectory(prefix="trajgen-alone-") as tmp:
        episode = run(
            task, llm=f"openai:{MODEL}", base_url=base_url, max_attempts=1, video="none",
            out_dir=Path(tmp), cache_mode="off", trial=trial,
        )  # fmt: skip
        assert episode.record_path is not None
        record = json.loads(Path(episode.record_path).read_text(encoding="utf-8"))
        digest = record_digest(Path(episode.record_path))
    return [
        record["success_ground_truth"], record["success_model"], record["end_reason"],
        record["turns"], digest,
    ]  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", help="the JSON an episode_concurrency.py run printed")
    ap.add_argument("--in-flight", type=int, default=100, help="the level to check")
    ap.add_argument("--delay", type=float, default=0.05, help="s per model reply")
    args = ap.parse_args()
    os.environ.setdefault("OPENAI_API_KEY", "stand-in")
    lines = Path(args.run).read_text(encoding="utf-8").strip().splitlines()
    levels = json.loads(lines[-1])["levels"]
    level = next(r for r in levels if r.get("in_flight") == args.in_flight)
    differing = []
    with FakeLLMServer(
        default=reference_replies, delay_s=args.delay, api_key=None, models=(MODEL,)
    ) as srv:
        for key, then in sorted(level["outcomes"].items()):
            task, trial = key.rsplit("/", 1)
            now = alone(srv.openai_base_url, task, int(trial))
            if now != then:
                differing.append({"episode": key, "in_flight": then, "alone": now})
    print(json.dumps({
        **machine(), "in_flight": args.in_flight, "compared": len(level["outcomes"]),
        "identical": len(level["outcomes"]) - len(differing), "differing": differing,
    }))  # fmt: skip


if __name__ == "__main__":
    main()
