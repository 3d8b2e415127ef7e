"""Request limits per backend, shared by every process and thread of a run.

A sweep's workers are separate processes (and may wait on the model from several
threads each), so the limits live in one SQLite file that all of them open; each
check-and-take is one `BEGIN IMMEDIATE` transaction, which SQLite serialises across
processes and connections. Per backend (key) the file holds:

- a request bucket: refilled continuously at requests_per_minute / 60 per s, holding
  at most one second's worth (at least 1), so requests are spread evenly rather than
  sent in bursts (providers enforce per-minute limits over shorter windows);
- a token bucket: refilled at tokens_per_minute / 60 per s, holding at most ten
  seconds' worth. A request takes its estimated prompt tokens up front; when it
  returns, the difference to the tokens it really used (prompt + completion) is
  settled, so the bucket may go negative and later requests wait it out;
- the requests in flight (row per request, with its process id): at most
  max_concurrent at once; rows of a process that died are removed;
- a pause: after an HTTP 429 every client of the backend waits until the provider's
  Retry-After (or the backoff delay) has passed;
- a log of the requests started in the last WINDOW_S (61 s): a request starts only if
  the requests and tokens started in the window, with it, stay within
  requests_per_minute and tokens_per_minute. The buckets alone let a minute hold a
  bucket's worth more (its capacity when the minute began), and a provider counts
  arrivals, which reach it up to the transit's jitter after the start: the extra second
  of the window keeps any 60 s of arrivals within the limit. A request's tokens are its
  estimate until it settles, then what it used.

Without a file (path None) the state is an in-memory database shared by the threads of
this process only. Times are wall-clock s (time.time), shared by all processes.
"""

from __future__ import annotations

import itertools
import logging
import os
import sqlite3
import threading
import time
import uuid
from collections.abc import Callable, Iterator
from contextlib import closing, contextmanager, nullcontext
from dataclasses import dataclass, fields, replace
from pathlib import Path

from trajgen.errors import InvalidValueError

__all__ = ["CallSettings", "RateLimits", "SharedLimiter"]

_SCHEMA = """
CREATE TABLE IF NOT EXISTS bucket (
    key TEXT PRIMARY KEY, requests REAL NOT NULL, tokens REAL NOT NULL,
    updated REAL NOT NULL, paused_until REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS inflight (
    id TEXT PRIMARY KEY, key TEXT NOT NULL, pid INTEGER NOT NULL, started REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS started (
    id TEXT PRIMARY KEY, key TEXT NOT NULL, at REAL NOT NULL, tokens REAL NOT NULL
);
CREATE INDEX IF NOT EXISTS started_by_key ON started (key, at);
"""
WINDOW_S = 61.0
"""s a start counts against the per-minute limits: a minute, and a second for the transit."""
_memory_ids = itertools.count()
_NOTICE_S = 2.0
"""A wait for the limits longer than this is logged (once per limiter)."""

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RateLimits:
    """Limits of one backend; None = no limit.

    max_concurrent: requests in flight at once. requests_per_minute: request starts per
    minute. tokens_per_minute: prompt + completion tokens per minute.
    """

    max_concurrent: int | None = None
    requests_per_minute: float | None = None
    tokens_per_minute: float | None = None

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if value is not None and value <= 0:
                raise InvalidValueError(
                    f"{f.name} must be positive or None (no limit), got {value}"
                )

    @property
    def unlimited(self) -> bool:
        return all(getattr(self, f.name) is None for f in fields(self))

    def overridden(self, **values: float | None) -> RateLimits:
        """These limits with the given fields replaced; a value of 0 removes that limit,
        None keeps the current one (so CLI flags override a provider's defaults)."""
        changes = {k: (None if v == 0 else v) for k, v in values.items() if v is not None}
        if "max_concurrent" in changes and changes["max_concurrent"] is not None:
            changes["max_concurrent"] = int(changes["max_concurrent"])
        return replace(self, **changes)  # type: ignore[arg-type]

    def describe(self) -> str:
        parts = []
        if self.max_concurrent is not None:
            parts.append(f"{self.max_concurrent} at once")
        if self.requests_per_minute is not None:
            parts.append(f"{self.requests_per_minute:g} requests/min")
        if self.tokens_per_minute is not None:
            parts.append(f"{self.tokens_per_minute:g} tokens/min")
        return ", ".join(parts) or "no limits"


@dataclass(frozen=True)
class CallSettings:
    """How a run calls its backends (what `--timeout`, `--max-concurrent`, `--rpm` and
    `--tpm` set).

    timeout_s: per request, s (None = the provider's). max_concurrent, requests_per_minute,
    tokens_per_minute: override each backend's provider limits (None = keep them,
    0 = no limit). limits_file: the SQLite file where the limits are shared; a sweep
    puts one beside its results database so all its workers share it (None = shared by
    this process's threads only). max_retries: HTTP retries per model call (None = the
    RetryPolicy default).
    """

    timeout_s: float | None = None
    max_concurrent: int | None = None
    requests_per_minute: float | None = None
    tokens_per_minute: float | None = None
    limits_file: Path | None = None
    max_retries: int | None = None

    def __post_init__(self) -> None:
        if self.max_retries is not None and self.max_retries < 0:
            raise InvalidValueError(f"max_retries must be >= 0, got {self.max_retries}")
        if self.timeout_s is not None and self.timeout_s <= 0:
            raise InvalidValueError(f"the timeout must be positive (s), got {self.timeout_s}")
        for name in ("max_concurrent", "requests_per_minute", "tokens_per_minute"):
            value = getattr(self, name)
            if value is not None and value < 0:
                raise InvalidValueError(f"{name} must be >= 0 (0 = no limit), got {value}")

    def limits(self, defaults: RateLimits) -> RateLimits:
        """defaults with this run's overrides applied."""
        return defaults.overridden(
            max_concurrent=self.max_concurrent,
            requests_per_minute=self.requests_per_minute,
            tokens_per_minute=self.tokens_per_minute,
        )


class Permit:
    """One granted request; settle(tokens) records the tokens it really used."""

    def __init__(self, estimate: int) -> None:
        self.estimate = estimate
        self.used: int | None = None

    def settle(self, tokens: int) -> None:
        self.used = tokens


class SharedLimiter:
    """Holds a backend's requests to its RateLimits, together with every other process
    and thread that opens the same file with the same key.

    path: the SQLite file (created if missing; None = this process only). key: names
    the backend (e.g. "openai:gpt-4o@https://api.openai.com/v1"). stale_s: a request in
    flight for longer than this is taken as lost (its holder hung or died), s.
    """

    def __init__(
        self,
        path: Path | None,
        key: str,
        limits: RateLimits,
        *,
        stale_s: float = 900.0,
        poll_s: float = 0.05,
        clock: Callable[[], float] = time.time,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self.path = path
        self.key = key
        self.limits = limits
        self.stale_s = stale_s
        self.poll_s = poll_s
        self._clock = clock
        self._sleep = sleep
        self._anchor: sqlite3.Connection | None = None
        self._local = threading.local()
        self._told = False
        # shared-cache memory databases fail at once on contention instead of waiting:
        # serialise this process's transactions on them
        self._lock = threading.Lock() if path is None else None
        if path is None:
            name = f"trajgen-limits-{os.getpid()}-{next(_memory_ids)}"
            self._uri = f"file:{name}?mode=memory&cache=shared"
            self._anchor = self._connect()  # keeps the in-memory database alive
        else:
            path.parent.mkdir(parents=True, exist_ok=True)
            self._uri = path.resolve().as_uri()
        with closing(self._connect()) as conn:
            if path is not None:
                self._set_wal(conn)
            conn.executescript(_SCHEMA)

    def __repr__(self) -> str:
        return f"SharedLimiter({self.key!r}, {self.limits.describe()}, path={self.path})"

    def _set_wal(self, conn: sqlite3.Connection, wait_s: float = 60.0) -> None:
        """Put the file in WAL mode (the file keeps it). The switch needs the database to
        itself, and SQLite fails it at once instead of waiting while another connection
        (a sweep's other workers starting) holds the file: try again until the file is in
        WAL mode, for up to wait_s."""
        deadline = self._clock() + wait_s
        while True:
            try:
                conn.execute("PRAGMA journal_mode=WAL")
                return
            except sqlite3.OperationalError as exc:
                if "locked" not in str(exc) and "busy" not in str(exc):
                    raise
                try:
                    if conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal":
                        return
                except sqlite3.OperationalError:
                    pass
                if self._clock() > deadline:
                    raise
                self._sleep(0.02)

    def _connect(self) -> sqlite3.Connection:
        conn = sqlite3.connect(self._uri, uri=True, timeout=60.0, isolation_level=None)
        conn.execute("PRAGMA synchronous=NORMAL")  # the state need not survive a power cut
        return conn

    def _thread_connection(self) -> sqlite3.Connection:
        """This thread's connection, kept open: closing the last connection of a WAL
        database checkpoints it and syncs to disk, ~60 ms per request on a busy disk."""
        local = self._local
        if getattr(local, "pid", None) != os.getpid():
            local.conn = self._connect()
            local.pid = os.getpid()
        conn: sqlite3.Connection = local.conn
        return conn

    @contextmanager
    def _transaction(self) -> Iterator[sqlite3.Connection]:
        """One BEGIN IMMEDIATE ... COMMIT (ROLLBACK on error) on this thread's connection."""
        with self._lock or nullcontext():
            conn = self._thread_connection()
            conn.execute("BEGIN IMMEDIATE")
            try:
                yield conn
            except BaseException:
                conn.execute("ROLLBACK")
                raise
            conn.execute("COMMIT")

    # ---- buckets -----------------------------------------------------------------
    @property
    def _caps(self) -> tuple[float, float]:
        rpm, tpm = self.limits.requests_per_minute, self.limits.tokens_per_minute
        return (max(1.0, (rpm or 0) / 60.0), (tpm or 0) / 6.0)

    def _state(self, conn: sqlite3.Connection, now: float) -> tuple[float, float, float]:
        cap_r, cap_t = self._caps
        row = conn.execute(
            "SELECT requests, tokens, updated, paused_until FROM bucket WHERE key = ?",
            (self.key,),
        ).fetchone()
        if row is None:
            conn.execute("INSERT INTO bucket VALUES (?, ?, ?, ?, 0)", (self.key, cap_r, cap_t, now))
            return cap_r, cap_t, 0.0
        requests, tokens, updated, paused = row
        dt = max(0.0, now - updated)
        rpm, tpm = self.limits.requests_per_minute, self.limits.tokens_per_minute
        requests = min(cap_r, requests + dt * (rpm or 0) / 60.0)
        tokens = min(cap_t, tokens + dt * (tpm or 0) / 60.0)
        return requests, tokens, paused

    def _in_flight(self, conn: sqlite3.Connection, now: float) -> int:
        rows = conn.execute(
            "SELECT id, pid, started FROM inflight WHERE key = ?", (self.key,)
        ).fetchall()
        live = 0
        for ident, pid, started in rows:
            if now - started > self.stale_s or not _alive(pid):
                conn.execute("DELETE FROM inflight WHERE id = ?", (ident,))
            else:
                live += 1
        return live

    def _window_wait_s(self, conn: sqlite3.Connection, now: float, estimate: int) -> float:
        """0.0 if one more start keeps the last WINDOW_S within the per-minute limits,
        else the s until enough of the window's starts have left it."""
        rpm, tpm = self.limits.requests_per_minute, self.limits.tokens_per_minute
        if rpm is None and tpm is None:
            return 0.0
        conn.execute("DELETE FROM started WHERE key = ? AND at <= ?", (self.key, now - WINDOW_S))
        window = conn.execute(
            "SELECT at, tokens FROM started WHERE key = ? ORDER BY at", (self.key,)
        ).fetchall()
        wait = 0.0
        if rpm is not None:
            most = max(1, int(rpm))
            if len(window) >= most:  # the oldest len - most + 1 must leave first
                wait = window[len(window) - most][0] + WINDOW_S - now
        if tpm is not None and window:
            total = sum(t for _, t in window) + estimate
            for at, t in window:  # the oldest leave first; an oversized one waits for all
                if total <= tpm:
                    break
                total -= t
                wait = max(wait, at + WINDOW_S - now)
        return max(wait, 0.0)

    def _wait_s(self, conn: sqlite3.Connection, now: float, estimate: int) -> float:
        """0.0 if the limits allow one more request now, else the s to wait first."""
        limits = self.limits
        requests, tokens, paused = self._state(conn, now)
        if paused > now:
            return paused - now
        busy = limits.max_concurrent is not None
        if busy and self._in_flight(conn, now) >= (limits.max_concurrent or 0):
            return self.poll_s
        if limits.requests_per_minute is not None and requests < 1.0:
            return (1.0 - requests) * 60.0 / limits.requests_per_minute
        if limits.tokens_per_minute is not None:
            need = min(float(estimate), self._caps[1])
            if tokens < need:
                return (need - tokens) * 60.0 / limits.tokens_per_minute
        return self._window_wait_s(conn, now, estimate)

    def _try_take(self, estimate: int, ident: str) -> float:
        """Take a request if the limits allow it now (0.0), else the s to wait first."""
        with self._transaction() as conn:
            now = self._clock()
            wait = self._wait_s(conn, now, estimate)
            requests, tokens, _ = self._state(conn, now)
            if wait == 0.0:
                requests -= 1.0 if self.limits.requests_per_minute is not None else 0.0
                tokens -= estimate if self.limits.tokens_per_minute is not None else 0
                conn.execute(
                    "INSERT INTO inflight VALUES (?, ?, ?, ?)", (ident, self.key, os.getpid(), now)
                )
                if self.limits.requests_per_minute or self.limits.tokens_per_minute:
                    conn.execute(
                        "INSERT INTO started VALUES (?, ?, ?, ?)", (ident, self.key, now, estimate)
                    )
            conn.execute(
                "UPDATE bucket SET requests = ?, tokens = ?, updated = ? WHERE key = ?",
                (requests, tokens, now, self.key),
            )
        return wait

    def _release(self, ident: str, permit: Permit) -> None:
        extra = 0 if permit.used is None else permit.used - permit.estimate
        with self._transaction() as conn:
            conn.execute("DELETE FROM inflight WHERE id = ?", (ident,))
            if extra and self.limits.tokens_per_minute is not None:
                conn.execute(
                    "UPDATE bucket SET tokens = tokens - ? WHERE key = ?", (extra, self.key)
                )
                conn.execute("UPDATE started SET tokens = ? WHERE id = ?", (permit.used, ident))

    # ---- public --------------------------------------------------------------------
    @contextmanager
    def request(
        self, estimate_tokens: int = 0, *, on_wait: Callable[[float], None] | None = None
    ) -> Iterator[Permit]:
        """Block until the limits allow one more request, then hold it while in the block.

        estimate_tokens: tokens taken up front (the prompt's, estimated); call
        permit.settle(total) with what the request really used. on_wait(s): told how
        long each wait is before it starts.
        """
        ident = uuid.uuid4().hex
        while True:
            wait = self._try_take(max(0, estimate_tokens), ident)
            if wait == 0.0:
                break
            if on_wait is not None:
                on_wait(wait)
            if wait > _NOTICE_S and not self._told:
                self._told = True
                log.warning(
                    "%s: holding requests back %.0f s for the rate limits (%s; --max-concurrent, "
                    "--rpm and --tpm change them)",
                    self.key,
                    wait,
                    self.limits.describe(),
                )
            self._sleep(min(wait, 1.0))
        permit = Permit(max(0, estimate_tokens))
        try:
            yield permit
        finally:
            self._release(ident, permit)

    def pause(self, seconds: float) -> None:
        """Hold every client of this backend back for seconds from now (e.g. Retry-After)."""
        with self._transaction() as conn:
            now = self._clock()
            self._state(conn, now)
            conn.execute(
                "UPDATE bucket SET paused_until = MAX(paused_until, ?) WHERE key = ?",
                (now + seconds, self.key),
            )

    def in_flight(self) -> int:
        """Requests of this backend in flight now (all processes)."""
        with self._transaction() as conn:
            return self._in_flight(conn, self._clock())


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
