"""Real episodes in flight at once (not a test): episodes per minute, CPU and memory per
episode, and whether any outcome changes, at 1, 8, 16, 32, 64 and 100 episodes at once.

The stand-in model is the tests' fake OpenAI-compatible server on 127.0.0.1 answering each
request after --delay s (a model's latency) with the scripted reference's real multi-step
plan for the task the conversation names (detect, trajectories, gripper, task_completed)
and the reference judge's reply to each success check. Its episodes are harness
measurements, never a model's results. Tasks: a pick-and-place (place_apple_in_bowl), a
drawing (draw_star_with_pen), a cloth (hang_towel_on_rack) and an articulated one
(open_bottle_cap), trials 0.. of each, one attempt, through `trajgen bench`'s runner with
--workers and --per-worker set as a user would (in flight = workers x per worker).

Per level, one JSON object: episodes, wall s, episodes/min and the speedup against one at
a time; CPU s per episode (user + system of the worker processes and their sandboxes,
from the kernel's accounting of reaped children); the model requests and tokens (prompt +
completion, as the stand-in server counts them: characters / 4) per episode; PSS
(proportional set size: a page shared by n processes counts 1/n) of the whole process
tree beside this one, peak and steady (the median of samples over the middle half of
the run), in total and per episode in flight; and the outcomes (ground truth, verdict,
end reason, turns, and a digest of the whole record without its wall-clock fields: every
reply, feedback text, track table, detection and measured float) of the seeds the
one-at-a-time level also ran, compared with it. Each level lists its outcomes; --against
FILE compares them with an earlier run's JSON too (e.g. a --busy run with a quiet one). A
level whose projected memory (the last level's peak PSS per episode x episodes in
flight) exceeds --mem-gb is not run, and says so.
--busy K starts K spinning processes beside the sweep (a saturated machine); its outcomes
must equal the quiet run's. The trivial-reply lower bound is benchmarks/concurrency.py.

--executor ray: the same after the local one-at-a-time level (the outcomes' reference and
the speedup's base), for each --nodes count N a Ray cluster of N one-CPU nodes on
127.0.0.1 (a head and N - 1 more, started as the Ray tests start theirs, stopped after
it), running N x --per-node episodes at once (--per-node episodes share a node's CPU while
they wait for the model). The cluster's own processes (GCS, raylets, Ray's workers) are
in the tree whose PSS and CPU are counted (CPU here: of the live tree, with what its
processes reaped, a lower bound: a process that ends under a parent that does not wait
for it is not counted). A Ray level also gives its speedup against the first Ray level.

--rpm R limits the model's requests per minute through the sweep's shared limits file (all
workers, all nodes); each level then reports, from the stand-in server's log of request
arrivals, the most requests in any 60 s window (each arrival's own [t, t + 60 s)), and the
arrival times (s from the level's start).

python benchmarks/episode_concurrency.py [--json] [--delay 10] [--levels 1,8,16,32]
    [--workers 2] [--video none|failures] [--busy 0] [--mem-gb 20] [--rpm R]
    [--executor local|ray] [--nodes 1,2] [--per-node 4] [--against EARLIER.json]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import multiprocessing
import os
import resource
import statistics
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from measure import machine  # first: pins thread pools before numpy loads

# isort: split

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from fakes.llm_server import FakeLLMServer
from fakes.ray_cluster import RAY_ENV, alive_nodes, local_cluster
from fakes.reference_model import reference_replies
from trajgen.bench import Experiment, Variant, run_experiment
from trajgen.bench.runner import RunSettings
from trajgen.bench.store import ResultStore
from trajgen.llm.limits import CallSettings

TASKS = ("place_apple_in_bowl", "draw_star_with_pen", "hang_towel_on_rack", "open_bottle_cap")
MODEL = "test-model"


def _children(pid: int) -> list[int]:
    kids: list[int] = []
    for children in Path(f"/proc/{pid}/task").glob("*/children"):
        try:
            kids.extend(int(c) for c in children.read_text().split())
        except OSError:
            continue
    return kids


def _descendants(root: int) -> list[int]:
    todo, seen = [root], []
    while todo:
        pid = todo.pop()
        for children in Path(f"/proc/{pid}/task").glob("*/children"):
            try:
                kids = [int(c) for c in children.read_text().split()]
            except OSError:
                continue
            seen.extend(kids)
            todo.extend(kids)
    return seen


def tree_pss_mb(root: int, skip: frozenset[int] = frozenset()) -> float:
    """MB of PSS of root's descendants (workers, their sandboxes), less the pids in skip."""
    total_kb = 0
    for pid in _descendants(root):
        if pid in skip:
            continue
        try:
            for line in Path(f"/proc/{pid}/smaps_rollup").read_text().splitlines():
                if line.startswith("Pss:"):
                    total_kb += int(line.split()[1])
                    break
        except OSError:
            continue
    return total_kb / 1024


def _kind(name: str) -> str:
    if name == "[heap]":
        return "heap"
    if not name or name.startswith("[anon"):
        return "anonymous (worlds, GL buffers, arrays)"
    if name.startswith("["):
        return "stack and kernel"
    if any(k in name for k in ("LLVM", "dri/", "libGL", "libEGL", "libgallium", "mesa")):
        return "GL driver libraries"
    return "other files (Python, numpy, MuJoCo, OpenCV, ...)"


def pss_breakdown(pid: int) -> dict[str, float]:
    """MB of PSS of one worker process by kind of mapping, and of its child processes (the
    sandbox workers)."""
    out: dict[str, float] = {}
    name = ""
    try:
        for line in Path(f"/proc/{pid}/smaps").read_text().splitlines():
            head = line.split(maxsplit=5)
            if "-" in head[0] and len(head) >= 5 and not head[0].endswith(":"):
                name = head[5].strip() if len(head) == 6 else ""
            elif head[0] == "Pss:":
                kind = _kind(name)
                out[kind] = out.get(kind, 0.0) + int(head[1]) / 1024
    except OSError:
        return {}
    kids = _descendants(pid)
    out["child processes (sandbox workers)"] = tree_pss_mb(pid)
    out = {k: round(v, 1) for k, v in out.items()}
    out["child processes, count"] = len(kids)
    return out


def _children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def tree_cpu_s(root: int) -> float:
    """CPU s (user + system) of root's live descendants and of the children they reaped."""
    tick = os.sysconf("SC_CLK_TCK")
    total = 0
    for pid in _descendants(root):
        try:
            fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        total += sum(int(f) for f in fields[11:15])  # utime, stime, cutime, cstime
    return total / tick


def max_in_window(times: list[float], window_s: float = 60.0) -> int:
    """The most of times in any [t, t + window_s) that starts at one of them."""
    ordered = sorted(times)
    most, j = 0, 0
    for i, t in enumerate(ordered):
        while j < len(ordered) and ordered[j] < t + window_s:
            j += 1
        most = max(most, j - i)
    return most


def _spin() -> None:
    while True:
        pass


Outcome = tuple[bool | None, bool | None, str, int, str]
"""Ground truth, verdict, end reason, turns, record digest."""

_MEASURED = frozenset({"llm_latency_s", "duration_s", "wall_s", "timings", "cached"})
"""Wall-clock measurements, which differ between any two runs, and the cached prompt
tokens, which the stand-in server counts from the prompts it saw before (any episode's)."""
_CONTENT = ("attempts", "success_ground_truth", "success_model", "end_reason", "turns", "tokens")
"""A record's content (the rest names where and when it ran: paths, commit, spec)."""


def _strip(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _strip(v) for k, v in value.items() if k not in _MEASURED}
    if isinstance(value, list):
        return [_strip(v) for v in value]
    return value


def record_digest(path: Path | None) -> str:
    """The first 16 hex digits of the SHA-256 of a record's content ("" without one)."""
    if path is None or not path.is_file():
        return ""
    record = json.loads(path.read_text(encoding="utf-8"))
    content = {k: _strip(record.get(k)) for k in _CONTENT}
    return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Where:
    """Where a level runs: executor "local" (workers = processes) or "ray" (workers =
    nodes of the cluster at address); rpm: requests per minute (None = no limit)."""

    executor: str = "local"
    address: str | None = None
    rpm: float | None = None


def level(
    srv: FakeLLMServer,
    in_flight: int,
    workers: int,
    video: str,
    skip: frozenset[int],
    where: Where = Where(),
) -> tuple[dict[str, Any], dict[tuple[str, int], Outcome]]:
    """Run 2 x in_flight episodes (at least one per task) in_flight at once."""
    workers = min(workers, in_flight)
    per_worker = -(-in_flight // workers)
    on_ray = where.executor == "ray"
    trials = max(1, -(-2 * in_flight // len(TASKS)))
    variant = Variant(llm=f"openai:{MODEL}", attempts=1)
    exp = Experiment(f"inflight{in_flight}", TASKS, trials, (variant,), video=video)
    samples: list[float] = []
    breakdowns: list[dict[str, float]] = []
    done = threading.Event()

    def watch() -> None:
        while not done.wait(1.0):
            samples.append(tree_pss_mb(os.getpid(), skip))
            workers_now = [p for p in _children(os.getpid()) if p not in skip]
            if workers_now and len(samples) % 10 == 0:
                breakdowns.append(pss_breakdown(workers_now[0]))

    watcher = threading.Thread(target=watch, daemon=True)
    cpu_now = (lambda: tree_cpu_s(os.getpid())) if on_ray else _children_cpu_s
    calls = CallSettings(requests_per_minute=where.rpm)
    settings = RunSettings(base_url=srv.openai_base_url, cache_mode="off", calls=calls)
    with tempfile.TemporaryDirectory(prefix="trajgen-inflight-") as tmp:
        db = Path(tmp) / "c.db"
        first_request = len(srv.arrivals)
        cpu0, t0, epoch0 = cpu_now(), time.perf_counter(), time.time()
        watcher.start()
        summary = run_experiment(
            exp, db, workers=workers, per_worker=per_worker, settings=settings,
            executor=where.executor, ray_address=where.address,
        )  # fmt: skip
        wall = time.perf_counter() - t0
        done.set()
        watcher.join()
        cpu = cpu_now() - cpu0
        rows = ResultStore(db).rows(exp.name)
        arrivals = [t - epoch0 for t in srv.arrivals[first_request:]]
        outcomes = {
            (r.task_id, r.trial): (
                r.success_ground_truth, r.success_model, r.end_reason, r.turns,
                record_digest(None if r.record_path is None else db.parent / r.record_path),
            )
            for r in rows
        }  # fmt: skip
    middle = samples[len(samples) // 4 : max(len(samples) * 3 // 4, 1)] or [0.0]
    peak = max(samples, default=0.0)
    steady = statistics.median(middle)
    n = summary.episodes
    limited = {}
    if where.rpm is not None:
        limited = {
            "rpm": where.rpm,
            "requests": len(arrivals),
            "max_requests_in_60s": max_in_window(arrivals),
            "arrivals_s": [round(t, 2) for t in arrivals],
        }
    return {
        "executor": where.executor,
        "in_flight": workers * per_worker,
        "workers": workers,
        "per_worker": per_worker,
        "episodes": n,
        "errors": summary.errors,
        "succeeded": sum(1 for o in outcomes.values() if o[0]),
        "wall_s": round(wall, 1),
        "episodes_per_min": round(n / wall * 60, 2),
        "cpu_s_per_episode": round(cpu / max(n, 1), 2),
        "model_requests_per_episode": round(len(arrivals) / max(n, 1), 2),
        "tokens_per_episode": round(
            (summary.tokens["prompt"] + summary.tokens["completion"]) / max(n, 1)
        ),
        "pss_mb_peak": round(peak, 1),
        "pss_mb_steady": round(steady, 1),
        "pss_mb_per_episode_peak": round(peak / (workers * per_worker), 1),
        "pss_mb_per_episode_steady": round(steady / (workers * per_worker), 1),
        "load_avg_1m_at_end": round(os.getloadavg()[0], 2),
        "worker_pss_mb_mid_run": breakdowns[len(breakdowns) // 2] if breakdowns else {},
        **limited,
    }, outcomes


def compare(
    base: dict[tuple[str, int], Outcome], now: dict[tuple[str, int], Outcome], name: str
) -> dict[str, Any]:
    """The episodes both ran, and those whose outcomes differ, under keys named by name."""
    shared = sorted(set(base) & set(now))
    return {
        f"outcomes_compared_{name}": len(shared),
        f"outcomes_differing_{name}": [
            {"episode": k, name: base[k], "now": now[k]} for k in shared if base[k] != now[k]
        ],
    }


def earlier_outcomes(path: Path) -> dict[tuple[str, int], Outcome]:
    """Every level's outcomes in an earlier run's JSON (the last line of the file)."""
    lines = path.read_text(encoding="utf-8").strip().splitlines()
    out: dict[tuple[str, int], Outcome] = {}
    for level_row in json.loads(lines[-1])["levels"]:
        for key, value in level_row.get("outcomes", {}).items():
            task, trial = key.rsplit("/", 1)
            out[(task, int(trial))] = tuple(value)  # type: ignore[assignment]
    return out


@contextmanager
def ray_cluster(nodes: int) -> Iterator[str]:
    """A local cluster of nodes one-CPU nodes, this process its driver; yields its address."""
    import ray

    os.environ.update(RAY_ENV)  # before ray.init: see fakes.ray_cluster
    with local_cluster(nodes=nodes, cpus=1) as address:
        ray.init(address=address, log_to_driver=False, include_dashboard=False)
        try:
            if alive_nodes(ray, nodes, 180.0) < nodes:
                raise RuntimeError(f"the Ray cluster did not reach {nodes} nodes in 180 s")
            yield address
        finally:
            ray.shutdown()


Step = tuple[int, int, int | None]
"""A level: episodes in flight, workers (processes, or Ray nodes), Ray nodes (None: local)."""


def steps(args: argparse.Namespace) -> list[Step]:
    """The levels to run: --levels on local workers, then on Ray each --nodes count."""
    text = args.levels or ("1" if args.executor == "ray" else "1,8,16,32,64,100")
    local: list[Step] = [(int(x), args.workers, None) for x in text.split(",") if x != "none"]
    if args.executor == "local":
        return local
    nodes = [int(x) for x in args.nodes.split(",")]
    return local + [(n * args.per_node, n, n) for n in nodes]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--delay", type=float, default=10.0, help="s per model reply")
    ap.add_argument("--levels", default=None,
                    help="episodes in flight on local workers (default 1,8,16,32,64,100; "
                         "with --executor ray 1, the reference; none: no local level)")  # fmt: skip
    ap.add_argument("--workers", type=int, default=2, help="worker processes")
    ap.add_argument("--video", default="none", choices=("none", "failures", "all"))
    ap.add_argument("--busy", type=int, default=0, help="spinning processes beside it")
    ap.add_argument("--mem-gb", type=float, default=20.0, help="the most a level may use")
    ap.add_argument("--rpm", type=float, default=None, help="model requests per minute")
    ap.add_argument("--executor", default="local", choices=("local", "ray"))
    ap.add_argument("--nodes", default="1,2", help="Ray cluster sizes, one level each")
    ap.add_argument("--per-node", type=int, default=4, help="episodes in flight per Ray node")
    ap.add_argument("--against", default=None, help="an earlier run's JSON to compare with")
    args = ap.parse_args()
    os.environ.setdefault("OPENAI_API_KEY", "stand-in")
    spinners = [multiprocessing.Process(target=_spin, daemon=True) for _ in range(args.busy)]
    for p in spinners:
        p.start()
    skip = frozenset(p.pid for p in spinners if p.pid is not None)
    rows: list[dict[str, Any]] = []
    base: dict[tuple[str, int], Outcome] | None = None
    earlier = None if args.against is None else earlier_outcomes(Path(args.against))
    per_episode_mb = 0.0
    try:
        with FakeLLMServer(
            default=reference_replies, delay_s=args.delay, api_key=None, models=(MODEL,)
        ) as srv:
            for n, workers, nodes in steps(args):
                projected = per_episode_mb * n / 1024
                if projected > args.mem_gb:
                    rows.append({"in_flight": n, "not_run": f"projected {projected:.1f} GB "
                                 f"of PSS > --mem-gb {args.mem_gb:g}"})  # fmt: skip
                    continue
                cluster = nullcontext(None) if nodes is None else ray_cluster(nodes)
                with cluster as address:
                    executor = "local" if nodes is None else "ray"
                    where = Where(executor, address, args.rpm)
                    row, outcomes = level(srv, n, workers, args.video, skip, where)
                if nodes is not None:
                    row["nodes"] = nodes
                per_episode_mb = row["pss_mb_per_episode_peak"]
                if base is None:
                    base = outcomes
                row.update(compare(base, outcomes, "first"))
                if earlier is not None:
                    row.update(compare(earlier, outcomes, "against"))
                row["outcomes"] = {f"{t}/{i}": list(o) for (t, i), o in sorted(outcomes.items())}
                rows.append(row)
                if not args.json:
                    print(json.dumps(row), flush=True)
    finally:
        for p in spinners:
            p.kill()
    ran = [r for r in rows if "episodes_per_min" in r]
    first_ray = next((r for r in ran if r["executor"] == "ray"), None)
    for r in ran:
        r["speedup"] = round(r["episodes_per_min"] / ran[0]["episodes_per_min"], 2)
        if first_ray is not None and r["executor"] == "ray":
            ratio = r["episodes_per_min"] / first_ray["episodes_per_min"]
            r["speedup_vs_first_ray_level"] = round(ratio, 2)
    out = {
        **machine(),
        "load_avg_at_end": [round(x, 2) for x in os.getloadavg()],
        "model_delay_s": args.delay,
        "video": args.video,
        "busy_processes": args.busy,
        "executor": args.executor,
        "rpm": args.rpm,
        "tasks": TASKS,
        "levels": rows,
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
