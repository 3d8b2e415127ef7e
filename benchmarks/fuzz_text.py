"""The long profile of the host text fuzzing (tests/agent/test_fuzz_text.py): the same
properties over many more examples, each example timed against its size.

Per property it prints the examples run, the largest input (characters), the slowest
example (s) and the worst time per million characters over examples of at least 10,000
characters (a cost that grows faster than the input shows as a large figure there).
A property that fails prints hypothesis's smallest failing example and exits 1.

python benchmarks/fuzz_text.py [--examples N] [--json] [--only parsers|console|record|messages]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

from hypothesis import HealthCheck, given, settings

from measure import machine

TESTS = Path(__file__).resolve().parents[1] / "tests"
sys.path.insert(0, str(TESTS))


def _fuzz_module() -> ModuleType:
    """tests/agent/test_fuzz_text.py (benchmarks/agent.py holds the name "agent")."""
    spec = importlib.util.spec_from_file_location(
        "fuzz_text", TESTS / "agent" / "test_fuzz_text.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


FUZZ = _fuzz_module()
HOSTILE_TEXT = FUZZ.HOSTILE_TEXT

PROPERTIES: dict[str, Callable[[str], None]] = {
    "parsers": FUZZ.check_parsers,
    "console": FUZZ.check_console,
    "record": FUZZ.check_record,
    "messages": FUZZ.check_messages,
}


def profile(name: str, check: Callable[[str], None], examples: int) -> dict[str, Any]:
    seen: list[tuple[int, float]] = []

    @settings(
        max_examples=examples, deadline=None, database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )  # fmt: skip
    @given(HOSTILE_TEXT)
    def run(text: str) -> None:
        t0 = time.perf_counter()
        check(text)
        seen.append((len(text), time.perf_counter() - t0))

    failed = None
    try:
        run()
    except Exception as exc:  # the property's failure is the result
        failed = f"{type(exc).__name__}: {str(exc)[:500]}"
    big = [t / n * 1e6 for n, t in seen if n >= 10_000]
    return {
        "property": name,
        "examples": len(seen),
        "largest_chars": max((n for n, _ in seen), default=0),
        "slowest_s": round(max((t for _, t in seen), default=0.0), 4),
        "worst_s_per_million_chars": round(max(big), 3) if big else None,
        "failed": failed,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--examples", type=int, default=2_000)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--only", nargs="*", default=None, choices=list(PROPERTIES))
    args = parser.parse_args()
    rows = [
        profile(name, check, args.examples)
        for name, check in PROPERTIES.items()
        if not args.only or name in args.only
    ]
    if args.json:
        print(json.dumps({"machine": machine(), "properties": rows}))
    else:
        print(f"machine: {machine()}")
        for r in rows:
            print(
                f"{r['property']:9} {r['examples']:6} examples, largest {r['largest_chars']} "
                f"chars, slowest {r['slowest_s']} s, worst {r['worst_s_per_million_chars']} "
                f"s per 10^6 chars{'' if r['failed'] is None else ', FAILED: ' + r['failed']}"
            )
    sys.exit(1 if any(r["failed"] for r in rows) else 0)


if __name__ == "__main__":
    main()
