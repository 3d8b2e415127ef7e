"""How often each of the loop's budgets (none of which the paper's loop had) ended an
episode or stopped a code block, and how close the others came: the headroom.

The budgets: per episode, turns per attempt (EpisodeConfig.max_turns), tokens
(max_tokens), the model's time (max_model_s: reply latency + its code's own time) and
consecutive corrections (max_corrections);
per reply, max_reply_tokens; per code block, simulated motion
(trajgen.environments.MAX_BLOCK_SIM_S), the code's own time and CPU, and API calls. A
budget sized as it should be ends no episode the paper's loop would have let finish: its
count below is 0 and its headroom (the most any episode used, as a share of the limit)
well under 1.

Reads what episodes left behind, without running any:

    python benchmarks/budgets.py runs/judge_agreement.jsonl    # the reference + near-miss sweep
    python benchmarks/budgets.py out/ runs/sweep/records/      # any episode records

A .jsonl file is read as rows of benchmarks/judge_agreement.py (end reason, turns, block
errors and wall time per episode); anything else as trajgen episode records (*.json, searched
recursively), which also give tokens, wall time and reply lengths. Output: one JSON line,
then a readable table per source kind and loop mode.
"""

from __future__ import annotations

import argparse
import json
import re
from collections import Counter, defaultdict
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from trajgen.agent import EpisodeConfig
from trajgen.agent.record import EpisodeRecord, RecordError, load_record

EPISODE_ENDS = {
    "budget_turns": "max_turns",
    "budget_tokens": "max_tokens",
    "budget_model_time": "max_model_s",
    "non_executable": "max_corrections",
}
"""End reasons that mean a budget ended the episode, and the EpisodeConfig field."""

BLOCK_STOPS: dict[str, re.Pattern[str]] = {
    "block_sim_s": re.compile(r"s of simulated time, the most one block may"),
    "block_own_time_s": re.compile(r"the limit per block for the code itself"),
    "block_cpu_s": re.compile(r"s of CPU time"),
    "block_calls": re.compile(r"API calls, the most one block may"),
}
"""Per-block limits, each known by the words of the error it gives the model."""


@dataclass
class Tally:
    """What one group of episodes used of each budget."""

    episodes: int = 0
    ended: Counter[str] = field(default_factory=Counter)
    stopped_blocks: Counter[str] = field(default_factory=Counter)
    most: dict[str, float] = field(default_factory=dict)
    limits: dict[str, float] = field(default_factory=dict)

    def use(self, name: str, used: float, limit: float) -> None:
        self.most[name] = max(self.most.get(name, 0.0), used)
        self.limits[name] = limit

    def block_errors(self, errors: Iterable[str]) -> None:
        for error in errors:
            for name, pattern in BLOCK_STOPS.items():
                if pattern.search(error):
                    self.stopped_blocks[name] += 1

    def summary(self) -> dict[str, Any]:
        headroom = {
            k: {"most": round(v, 3), "limit": self.limits[k], "share": round(v / self.limits[k], 3)}
            for k, v in sorted(self.most.items())
        }
        return {
            "episodes": self.episodes,
            "ended_by": {EPISODE_ENDS[k]: self.ended[k] for k in EPISODE_ENDS},
            "blocks_stopped_by": {k: self.stopped_blocks[k] for k in BLOCK_STOPS},
            "headroom": headroom,
        }


def _rows(path: Path) -> Iterator[dict[str, Any]]:
    with path.open(encoding="utf-8") as f:
        for line in f:
            if line.strip():
                yield json.loads(line)


def _records(path: Path) -> Iterator[EpisodeRecord]:
    files = [path] if path.is_file() else sorted(path.rglob("*.json"))
    for file in files:
        try:
            yield load_record(file)
        except RecordError:
            continue  # not an episode record (a chat session, a manifest)


def tally_rows(rows: Iterable[dict[str, Any]], into: dict[str, Tally]) -> None:
    """Rows of judge_agreement.py (one attempt each, the default budgets)."""
    default = EpisodeConfig()
    for row in rows:
        if "end_reason" not in row:
            raise ValueError(
                f"row for {row.get('task')!r} has no end_reason: written before the sweep "
                "kept it; run benchmarks/judge_agreement.py again"
            )
        t = into[f"sweep {row['policy']} / loop {row.get('loop', 'trajgen')}"]
        t.episodes += 1
        t.ended[row["end_reason"]] += 1
        t.block_errors(row["block_errors"])
        t.use("turns_per_attempt", row["turns"], default.max_turns)
        t.use("wall_s", row["wall_s"], default.max_model_s)  # wall time: an upper bound


def tally_records(records: Iterable[EpisodeRecord], into: dict[str, Tally]) -> None:
    for rec in records:
        c = rec.config
        kind = "scripted" if rec.scripted_reference or rec.backend != "model" else "model"
        t = into[f"records {kind} / loop {c.loop}"]
        t.episodes += 1
        t.ended[rec.end_reason] += 1
        for a in rec.attempts:
            t.use("turns_per_attempt", len(a.turns), c.max_turns)
            for turn in a.turns:
                t.use("reply_tokens", turn.tokens.completion, c.max_reply_tokens)
                t.block_errors(b.error for b in turn.blocks if b.error)
        t.use("tokens", rec.tokens.prompt + rec.tokens.completion, c.max_tokens)
        t.use("model_s", _model_s(rec), c.max_model_s)


def _model_s(rec: EpisodeRecord) -> float:
    """s of the model's time in an episode, as its budget counts it (judge calls aside,
    whose latency the record does not keep)."""
    total = 0.0
    for attempt in rec.attempts:
        for turn in attempt.turns:
            total += turn.llm_latency_s
            for b in turn.blocks:
                total += max(b.duration_s - sum(c.duration_s or 0.0 for c in b.calls), 0.0)
    return total


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("paths", nargs="+", type=Path, help="judge_agreement .jsonl files, records")
    args = ap.parse_args()
    groups: dict[str, Tally] = defaultdict(Tally)
    for path in args.paths:
        if path.suffix == ".jsonl":
            tally_rows(_rows(path), groups)
        else:
            tally_records(_records(path), groups)
    summary = {name: t.summary() for name, t in sorted(groups.items())}
    print(json.dumps(summary))
    for name, s in summary.items():
        print(f"\n{name}: {s['episodes']} episodes")
        for what, n in {**s["ended_by"], **s["blocks_stopped_by"]}.items():
            print(f"  {'ended' if what in s['ended_by'] else 'blocks stopped'} by {what}: {n}")
        for what, h in s["headroom"].items():
            print(f"  most {what}: {h['most']:g} of {h['limit']:g} ({h['share']:.0%})")


if __name__ == "__main__":
    main()
