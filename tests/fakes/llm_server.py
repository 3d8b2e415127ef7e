"""A local OpenAI- and Anthropic-compatible chat server on 127.0.0.1 (stdlib only).

It lets the real openai and anthropic SDKs run end to end in tests:

    with FakeLLMServer(["first reply", FakeError(429), "second reply"]) as srv:
        llm = make_llm("openai:test-model", base_url=srv.openai_base_url,
                       env={"OPENAI_API_KEY": srv.api_key})

Routes: POST /v1/chat/completions (OpenAI), POST /v1/messages (Anthropic),
GET /v1/models (both formats). Each chat request takes the next scripted item:
a reply text, a FakeReply, a FakeError (HTTP status to inject) or a callable
(RecordedRequest -> any of those); when the queue is empty, `default` answers
(or the server replies 500 "script exhausted"). Wrong credentials give 401 and an
unknown model 404 before the queue is touched. Prompt caching is emulated: OpenAI
reports prompt_tokens_details.cached_tokens for a first message seen before;
Anthropic reports cache_creation/cache_read_input_tokens for a system block
carrying cache_control. Token counts are estimated as ceil(chars / 4).

Transport faults: a FakeFault in the script (or drawn by a FaultInjector given as
`faults`, which fails a seeded share of chat requests) sends a 200 whose JSON body is
cut off, closes the connection after some bytes, or stalls before answering.
"""

from __future__ import annotations

import base64
import hashlib
import json
import random
import socket
import threading
import time
from collections import Counter, deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any, Literal

__all__ = [
    "FakeError",
    "FakeFault",
    "FakeLLMServer",
    "FakeReply",
    "FaultInjector",
    "ReceivedImage",
    "RecordedRequest",
    "text_of",
]


def _tokens(text: str) -> int:
    return (len(text) + 3) // 4


@dataclass(frozen=True)
class FakeReply:
    """A scripted reply. finish_reason: OpenAI's value; Anthropic gets "end_turn" for
    "stop" and "max_tokens" for "length"."""

    text: str
    finish_reason: str = "stop"
    completion_tokens: int | None = None


@dataclass(frozen=True)
class FakeError:
    """An HTTP error to inject. code: OpenAI error code (e.g. "insufficient_quota").
    retry_after_s: sent as the retry-after header."""

    status: int
    message: str = "injected error"
    code: str | None = None
    retry_after_s: float | None = None


@dataclass(frozen=True)
class FakeFault:
    """A transport fault to inject.

    kind: "truncated" = HTTP 200 whose JSON body is cut in half (its content-length
    matches the cut body, so only the JSON is broken); "dropped" = the connection is
    closed after after_bytes bytes of the response body (headers announce the whole
    body; 0 = closed before any response); "stall" = wait stall_s, then answer as usual;
    "hollow" = HTTP 200 with valid JSON that holds no reply.
    """

    kind: Literal["truncated", "dropped", "stall", "hollow"]
    after_bytes: int = 0
    stall_s: float = 3.0

    @property
    def label(self) -> str:
        if self.kind == "dropped":
            return "dropped" if self.after_bytes == 0 else "dropped_midway"
        return self.kind


def fault_label(item: FakeError | FakeFault) -> str:
    return item.label if isinstance(item, FakeFault) else f"http_{item.status}"


class FaultInjector:
    """Fails `rate` of chat requests, chosen at random but reproducibly: whether a request
    fails depends on the seed, the request's body and how often that same body was seen
    before, never on the order in which concurrent clients arrive. The faults take the
    kinds in `faults` in turn, so that any len(faults) injected faults cover every kind.
    injected counts the faults sent, by label (http_500, http_429, stall, truncated,
    dropped, dropped_midway)."""

    def __init__(
        self, faults: Sequence[FakeError | FakeFault], *, rate: float = 0.2, seed: int = 0
    ) -> None:
        self.faults = tuple(faults)
        self.rate = rate
        self.seed = seed
        self._seen: Counter[str] = Counter()
        self.injected: Counter[str] = Counter()
        self._lock = threading.Lock()
        self._turn = 0

    def draw(self, body: dict[str, Any]) -> FakeError | FakeFault | None:
        digest = hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()
        with self._lock:
            occurrence = self._seen[digest]
            self._seen[digest] += 1
        rng = random.Random(f"{self.seed}:{digest}:{occurrence}")
        if rng.random() >= self.rate:
            return None
        with self._lock:
            fault = self.faults[self._turn % len(self.faults)]
            self._turn += 1
            self.injected[fault_label(fault)] += 1
        return fault


@dataclass(frozen=True)
class RecordedRequest:
    """What the server received. api: "openai", "anthropic" or "models". status: the
    HTTP status it answered with. fault: the label of an injected fault, if any."""

    method: str
    path: str
    api: str
    headers: dict[str, str]
    body: dict[str, Any]
    status: int = 0
    fault: str | None = None

    @property
    def messages(self) -> list[dict[str, Any]]:
        return list(self.body.get("messages", []))

    def images(self) -> list[list[ReceivedImage]]:
        """Per message (in order), the images it carried, decoded: OpenAI image_url parts
        (data URLs) or Anthropic base64 image blocks."""
        return [_images_of(m.get("content")) for m in self.messages]

    def texts(self) -> list[str]:
        """Per message, its text (the text parts joined when the content is a list)."""
        return [text_of(m.get("content")) for m in self.messages]

    @property
    def system(self) -> Any:
        return self.body.get("system")


@dataclass(frozen=True)
class ReceivedImage:
    """An image as the server received it. api_format: "image_url" (OpenAI) or "image"
    (Anthropic). media_type: as declared. width, height: px read from the PNG header
    (0 when the bytes are not a PNG). detail: OpenAI's detail (None for Anthropic)."""

    api_format: str
    media_type: str
    data: bytes
    width: int
    height: int
    detail: str | None

    @property
    def is_png(self) -> bool:
        return self.data[:8] == b"\x89PNG\r\n\x1a\n"


def _png_size(data: bytes) -> tuple[int, int]:
    if data[:8] != b"\x89PNG\r\n\x1a\n" or data[12:16] != b"IHDR":
        return 0, 0
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def text_of(content: Any) -> str:
    """A message content's text: the string, or its text parts joined by newlines."""
    if isinstance(content, list):
        return "\n".join(str(p.get("text", "")) for p in content if p.get("type") == "text")
    return str(content or "")


def _images_of(content: Any) -> list[ReceivedImage]:
    out: list[ReceivedImage] = []
    for part in content if isinstance(content, list) else []:
        if part.get("type") == "image_url":
            url = str(part["image_url"]["url"])
            head, _, b64 = url.partition(",")
            media = head.removeprefix("data:").removesuffix(";base64")
            data = base64.b64decode(b64)
            detail = part["image_url"].get("detail")
            out.append(ReceivedImage("image_url", media, data, *_png_size(data), detail))
        elif part.get("type") == "image":
            src = part["source"]
            data = base64.b64decode(src["data"])
            out.append(ReceivedImage("image", src["media_type"], data, *_png_size(data), None))
    return out


Item = (
    str
    | FakeReply
    | FakeError
    | FakeFault
    | Callable[[RecordedRequest], "str | FakeReply | FakeError | FakeFault"]
)

_ANTHROPIC_ERROR_TYPES = {
    400: "invalid_request_error",
    401: "authentication_error",
    403: "permission_error",
    404: "not_found_error",
    429: "rate_limit_error",
    500: "api_error",
    529: "overloaded_error",
}


class FakeLLMServer:
    """Serve scripted chat replies on 127.0.0.1 (a free port) while in a `with` block.

    api_key: the only accepted key (None = accept any). models: the model ids served.
    faults: injects faults into a share of chat requests (see FaultInjector).
    delay_s: s each chat reply waits before it is sent (a model's latency).
    requests: every request received (including rejected ones), in order; arrivals:
    time.time() of each chat request's arrival; max_in_flight: the most chat requests
    handled at once.
    """

    def __init__(
        self,
        replies: Iterable[Item] = (),
        *,
        default: Item | None = None,
        api_key: str | None = "test-key-0123456789",
        models: Iterable[str] = ("test-model",),
        faults: FaultInjector | None = None,
        delay_s: float = 0.0,
    ) -> None:
        self._queue: deque[Item] = deque(replies)
        self.faults = faults
        self.delay_s = delay_s
        self.default = default
        self.api_key = api_key
        self.models = tuple(models)
        self.requests: list[RecordedRequest] = []
        self.arrivals: list[float] = []
        self.max_in_flight = 0
        self._in_flight = 0
        self._seen_prefixes: set[tuple[str, str]] = set()
        self._lock = threading.Lock()
        self._server: ThreadingHTTPServer | None = None
        self._thread: threading.Thread | None = None

    # ---- lifecycle ------------------------------------------------------------
    def start(self) -> FakeLLMServer:
        handler = _make_handler(self)
        self._server = ThreadingHTTPServer(("127.0.0.1", 0), handler)
        self._server.daemon_threads = True
        self._thread = threading.Thread(target=self._server.serve_forever, daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        if self._server is not None:
            self._server.shutdown()
            self._server.server_close()
            self._server = None
        if self._thread is not None:
            self._thread.join(timeout=5)
            self._thread = None

    def __enter__(self) -> FakeLLMServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # ---- addresses and counters -------------------------------------------------
    @property
    def port(self) -> int:
        if self._server is None:
            raise RuntimeError("FakeLLMServer is not running")
        return int(self._server.server_address[1])

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    @property
    def openai_base_url(self) -> str:
        return f"{self.url}/v1"

    @property
    def anthropic_base_url(self) -> str:
        return self.url

    @property
    def chat_requests(self) -> list[RecordedRequest]:
        return [r for r in self.requests if r.api in ("openai", "anthropic")]

    @property
    def request_count(self) -> int:
        return len(self.chat_requests)

    @property
    def remaining(self) -> int:
        return len(self._queue)

    def push(self, *items: Item) -> None:
        with self._lock:
            self._queue.extend(items)

    # ---- request handling (called from the server threads) -----------------------
    def _next_item(self, req: RecordedRequest) -> str | FakeReply | FakeError | FakeFault:
        with self._lock:
            item = self._queue.popleft() if self._queue else self.default
        if item is None:
            return FakeError(500, "fake server: script exhausted")
        if callable(item):
            return item(req)
        return item

    def _cache_hit(self, api: str, model: str, prefix: str) -> bool:
        with self._lock:
            key = (f"{api}:{model}", prefix)
            hit = key in self._seen_prefixes
            self._seen_prefixes.add(key)
            return hit

    def handle(
        self, method: str, path: str, headers: dict[str, str], body: dict[str, Any]
    ) -> tuple[int, dict[str, str], dict[str, Any], FakeFault | None]:
        """(status, extra headers, JSON payload, transport fault to apply or None)."""
        api = (
            "models"
            if path.startswith("/v1/models")
            else ("anthropic" if path == "/v1/messages" else "openai")
        )
        is_anthropic = api == "anthropic" or "anthropic-version" in headers
        req = RecordedRequest(method, path, api, headers, body)
        if api == "models":
            return self._handle_one(req, is_anthropic)
        with self._lock:
            self.arrivals.append(time.time())
            self._in_flight += 1
            self.max_in_flight = max(self.max_in_flight, self._in_flight)
        try:
            return self._handle_one(req, is_anthropic)
        finally:
            with self._lock:
                self._in_flight -= 1

    def _handle_one(
        self, req: RecordedRequest, is_anthropic: bool
    ) -> tuple[int, dict[str, str], dict[str, Any], FakeFault | None]:
        method, path, api, headers, body = req.method, req.path, req.api, req.headers, req.body
        drawn = self.faults.draw(body) if self.faults and api != "models" else None
        fault: FakeFault | None = None
        if isinstance(drawn, FakeError):
            status, extra, payload = self._error(drawn, is_anthropic)
        else:
            status, extra, payload, fault = self._respond(req, is_anthropic)
            fault = drawn or fault
        label = None if drawn is None and fault is None else fault_label(drawn or fault)  # type: ignore[arg-type]
        with self._lock:
            self.requests.append(RecordedRequest(method, path, api, headers, body, status, label))
        return status, extra, payload, fault

    def _respond(
        self, req: RecordedRequest, is_anthropic: bool
    ) -> tuple[int, dict[str, str], dict[str, Any], FakeFault | None]:
        if req.path not in ("/v1/chat/completions", "/v1/messages", "/v1/models"):
            return (*self._error(FakeError(404, f"no route {req.path}"), is_anthropic), None)
        bearer = req.headers.get("authorization", "").removeprefix("Bearer ")
        given = req.headers.get("x-api-key", bearer) if is_anthropic else bearer
        if self.api_key is not None and given != self.api_key:
            error = FakeError(401, "invalid api key", code="invalid_api_key")
            return (*self._error(error, is_anthropic), None)
        if req.api == "models":
            return 200, {}, self._models_payload(is_anthropic), None
        model = str(req.body.get("model", ""))
        if model not in self.models:
            error = FakeError(404, f"The model `{model}` does not exist", code="model_not_found")
            return (*self._error(error, is_anthropic), None)
        if is_anthropic and any(not text_of(m.get("content")).strip() for m in req.messages):
            # the Messages API refuses a turn without text (all but a final assistant one)
            error = FakeError(400, "messages: text content blocks must contain non-whitespace text")
            return (*self._error(error, is_anthropic), None)
        item = self._next_item(req)
        if self.delay_s > 0:
            time.sleep(self.delay_s)
        if isinstance(item, FakeError):
            return (*self._error(item, is_anthropic), None)
        fault = item if isinstance(item, FakeFault) else None
        if fault is not None:  # a scripted fault's body (cut, dropped or late) is this reply
            item = FakeReply(f"reply sent with a {fault.label} fault")
        reply = item if isinstance(item, FakeReply) else FakeReply(str(item))
        if req.api == "anthropic":
            return 200, {}, self._anthropic_payload(req, model, reply), fault
        return 200, {}, self._openai_payload(req, model, reply), fault

    def _models_payload(self, is_anthropic: bool) -> dict[str, Any]:
        if is_anthropic:
            data = [
                {"id": m, "type": "model", "display_name": m, "created_at": "2024-01-01T00:00:00Z"}
                for m in self.models
            ]
            return {"data": data, "has_more": False, "first_id": None, "last_id": None}
        return {
            "object": "list",
            "data": [
                {"id": m, "object": "model", "created": 0, "owned_by": "fake"} for m in self.models
            ],
        }

    def _openai_payload(self, req: RecordedRequest, model: str, reply: FakeReply) -> dict[str, Any]:
        msgs = req.messages
        prompt = sum(_tokens(text_of(m.get("content"))) for m in msgs)
        first = text_of(msgs[0].get("content")) if msgs else ""
        cached = _tokens(first) if msgs and self._cache_hit("openai", model, first) else 0
        completion = reply.completion_tokens or _tokens(reply.text)
        return {
            "id": f"chatcmpl-fake-{len(self.requests)}",
            "object": "chat.completion",
            "created": 0,
            "model": model,
            "choices": [
                {
                    "index": 0,
                    "message": {"role": "assistant", "content": reply.text},
                    "finish_reason": reply.finish_reason,
                }
            ],
            "usage": {
                "prompt_tokens": prompt,
                "completion_tokens": completion,
                "total_tokens": prompt + completion,
                "prompt_tokens_details": {"cached_tokens": cached},
            },
        }

    def _anthropic_payload(
        self, req: RecordedRequest, model: str, reply: FakeReply
    ) -> dict[str, Any]:
        system = req.system
        blocks = (
            [{"type": "text", "text": system}] if isinstance(system, str) else list(system or [])
        )
        sys_text = "".join(str(b.get("text", "")) for b in blocks)
        marked = any(b.get("cache_control") for b in blocks)
        turns = sum(_tokens(text_of(m.get("content"))) for m in req.messages)
        read = write = 0
        uncached = turns
        if marked and sys_text:
            if self._cache_hit("anthropic", model, sys_text):
                read = _tokens(sys_text)
            else:
                write = _tokens(sys_text)
        else:
            uncached += _tokens(sys_text)
        stop = {"stop": "end_turn", "length": "max_tokens"}.get(
            reply.finish_reason, reply.finish_reason
        )
        return {
            "id": f"msg_fake_{len(self.requests)}",
            "type": "message",
            "role": "assistant",
            "model": model,
            "content": [{"type": "text", "text": reply.text}],
            "stop_reason": stop,
            "stop_sequence": None,
            "usage": {
                "input_tokens": uncached,
                "output_tokens": reply.completion_tokens or _tokens(reply.text),
                "cache_creation_input_tokens": write,
                "cache_read_input_tokens": read,
            },
        }

    @staticmethod
    def _error(err: FakeError, is_anthropic: bool) -> tuple[int, dict[str, str], dict[str, Any]]:
        headers = {}
        if err.retry_after_s is not None:
            headers["retry-after"] = str(err.retry_after_s)
        headers["x-should-retry"] = "false"
        if is_anthropic:
            etype = _ANTHROPIC_ERROR_TYPES.get(err.status, "api_error")
            return (
                err.status,
                headers,
                {"type": "error", "error": {"type": etype, "message": err.message}},
            )
        return (
            err.status,
            headers,
            {
                "error": {
                    "message": err.message,
                    "type": "fake_error",
                    "param": None,
                    "code": err.code,
                }
            },
        )


def _make_handler(server: FakeLLMServer) -> type[BaseHTTPRequestHandler]:
    class Handler(BaseHTTPRequestHandler):
        protocol_version = "HTTP/1.1"
        disable_nagle_algorithm = True

        def log_message(self, format: str, *args: Any) -> None:  # quiet
            return

        def _serve(self, method: str) -> None:
            length = int(self.headers.get("content-length") or 0)
            raw = self.rfile.read(length) if length else b""
            try:
                body = json.loads(raw) if raw else {}
            except json.JSONDecodeError:
                body = {"_unparsed": raw.decode("utf-8", "replace")}
            headers = {k.lower(): v for k, v in self.headers.items()}
            path = self.path.split("?", 1)[0]
            status, extra, payload, fault = server.handle(method, path, headers, body)
            data = json.dumps(payload).encode("utf-8")
            if fault is not None and fault.kind == "stall":
                time.sleep(fault.stall_s)
            if fault is not None and fault.kind == "truncated":
                data = data[: len(data) // 2]
            if fault is not None and fault.kind == "hollow":
                data = b'{"id": "hollow"}'
            try:
                if fault is not None and fault.kind == "dropped" and fault.after_bytes == 0:
                    self._drop()
                    return
                self.send_response(status)
                self.send_header("content-type", "application/json")
                self.send_header("content-length", str(len(data)))
                for k, v in extra.items():
                    self.send_header(k, v)
                self.end_headers()
                if fault is not None and fault.kind == "dropped":
                    self.wfile.write(data[: fault.after_bytes])
                    self._drop()
                    return
                self.wfile.write(data)
            except OSError:  # the client gave up (timed out) first
                self.close_connection = True

        def _drop(self) -> None:
            self.wfile.flush()
            self.close_connection = True
            self.connection.shutdown(socket.SHUT_RDWR)

        def do_POST(self) -> None:
            self._serve("POST")

        def do_GET(self) -> None:
            self._serve("GET")

    return Handler
