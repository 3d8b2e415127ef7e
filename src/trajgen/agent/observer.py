"""Watching an episode as it happens: a no-op observer and a readable console one.

Everything the console observer shows from the model or its endpoint is plain text:
never read as rich markup (a reply's "[/bold]" is shown as written), its control
characters and lone surrogates escaped (trajgen.text.shown), and Markdown links shown
as text, not as terminal hyperlinks."""

from __future__ import annotations

import re
import time
from contextlib import AbstractContextManager, nullcontext
from typing import Protocol

from rich.console import Console, ConsoleOptions, RenderResult
from rich.markdown import Markdown
from rich.panel import Panel
from rich.syntax import Syntax
from rich.text import Text

from trajgen.agent.record import BlockRecord, GroundTruth, ModelJudgement
from trajgen.text import capped, shown

__all__ = ["ConsoleObserver", "EpisodeObserver", "SilentObserver"]

_CODE = re.compile(r"```.*?(?:```|\Z)", re.DOTALL)
_SHOWN_CHARS = 6_000
_SHOWN_LINES = 120
"""The most characters and lines of one reply, block, output or message the console
shows (the record keeps all of it): rendering is slow in the size of what it shows."""


def _plain(text: str, style: str = "") -> Text:
    """Untrusted text as the console shows it: no markup, controls escaped, capped."""
    return Text(_capped(text), style=style)


def _capped(text: str) -> str:
    """text cut to _SHOWN_LINES lines and _SHOWN_CHARS characters, controls escaped."""
    end = -1
    for _ in range(_SHOWN_LINES):
        end = text.find("\n", end + 1)
        if end == -1:
            end = len(text)
            break
    why = "the console shows the first part; the record keeps all"
    return shown(capped(text, min(end, _SHOWN_CHARS), why)[0])


def _markdown(text: str) -> Markdown:
    return Markdown(_capped(text), hyperlinks=False)


class EpisodeObserver(Protocol):
    def attempt_started(self, index: int, instruction: str, summary: str | None) -> None: ...
    def reply(self, text: str, turn: int) -> None: ...
    def block(self, block: BlockRecord) -> None: ...
    def judgement(self, judgement: ModelJudgement) -> None: ...
    def ground_truth(self, verdict: GroundTruth) -> None: ...
    def note(self, text: str) -> None: ...
    def warning(self, text: str) -> None: ...
    def waiting(self, purpose: str) -> AbstractContextManager[object]:
        """Held while a model call is under way (purpose: "the model", ...)."""
        ...


class SilentObserver:
    def attempt_started(self, index: int, instruction: str, summary: str | None) -> None:
        pass

    def reply(self, text: str, turn: int) -> None:
        pass

    def block(self, block: BlockRecord) -> None:
        pass

    def judgement(self, judgement: ModelJudgement) -> None:
        pass

    def ground_truth(self, verdict: GroundTruth) -> None:
        pass

    def note(self, text: str) -> None:
        pass

    def warning(self, text: str) -> None:
        pass

    def waiting(self, purpose: str) -> AbstractContextManager[object]:
        return nullcontext()


class _Waiting:
    """'waiting for <purpose> (12 s)', the seconds counted at each refresh."""

    def __init__(self, purpose: str) -> None:
        self.purpose = purpose
        self.started = time.monotonic()

    def __rich_console__(self, console: Console, options: ConsoleOptions) -> RenderResult:
        yield f"waiting for {self.purpose} ({time.monotonic() - self.started:.0f} s)"


class ConsoleObserver:
    """Shows reasoning, code, outputs and errors as they happen."""

    def __init__(self, console: Console | None = None, *, max_output_lines: int = 40) -> None:
        self.console = console or Console(highlight=False)
        self.max_output_lines = max_output_lines
        self._block = 0

    def attempt_started(self, index: int, instruction: str, summary: str | None) -> None:
        body = Text.assemble(_plain(instruction, "bold"))
        if summary:
            body.append("\n\nsummary of the previous attempt:\n", style="dim")
            body.append_text(_plain(summary))
        self.console.rule(f"attempt {index + 1}")
        self.console.print(body)

    def reply(self, text: str, turn: int) -> None:
        count = iter(range(1, 10_000_000))
        prose = _CODE.sub(lambda _m: f"*[code block {next(count)}]*", text).strip()
        self._block = 0
        self.console.print(
            Panel(_markdown(prose), title=f"model, turn {turn + 1}", border_style="blue")
        )

    def block(self, block: BlockRecord) -> None:
        self._block += 1
        kind = {"code": "code block", "trajectory": "trajectory block"}.get(block.kind, "action")
        self.console.print(Text(f"{kind} {self._block}", style="bold blue"))
        lexer = "python" if block.kind == "code" else "text"
        self.console.print(Syntax(_capped(block.code), lexer, line_numbers=True, word_wrap=True))
        out = block.output.rstrip()
        if out:
            lines = _capped(out).splitlines()
            if len(lines) > self.max_output_lines:
                hidden = len(lines) - self.max_output_lines
                lines = [*lines[: self.max_output_lines], f"... ({hidden} more lines)"]
            self.console.print(Panel(Text("\n".join(lines)), title="output", border_style="green"))
        if block.error:
            self.console.print(
                Panel(_plain(block.error.rstrip()), title="error", border_style="red")
            )

    def judgement(self, judgement: ModelJudgement) -> None:
        style = {"completed": "green", "failed": "red", "unclear": "yellow"}[judgement.verdict]
        said = {"completed": "completed", "failed": "failed", "unclear": "no verdict"}
        title = f"model's success detection: {said[judgement.verdict]}"
        self.console.print(Panel(_markdown(judgement.reply), title=title, border_style=style))

    def ground_truth(self, verdict: GroundTruth) -> None:
        mark = Text("success", style="green") if verdict.success else Text("failure", "red")
        line = Text.assemble("ground truth: ", mark, " (", _plain(verdict.reason), ")")
        self.console.print(line)

    def note(self, text: str) -> None:
        self.console.print(_plain(text, "dim"))

    def warning(self, text: str) -> None:
        self.console.print(Panel(_plain(text), title="warning", border_style="yellow"))

    def waiting(self, purpose: str) -> AbstractContextManager[object]:
        """A live line on a terminal, counting the seconds; nothing elsewhere."""
        if not self.console.is_terminal:
            return nullcontext()
        return self.console.status(_Waiting(purpose), spinner="dots")
