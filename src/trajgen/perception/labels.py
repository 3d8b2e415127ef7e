"""Open-vocabulary queries matched against the simulator's segment labels.

A query such as "the red apple", "cans", "rim of the bowl", "the bowl's rim"
or "handle of the pan" is parsed into colour words, object words and an
optional part word; a SegmentLabel matches when every object word (singular,
any order) is among the words of its category and synonyms, the colour (if
any) is its colour, and the part (if any) is the part of one of its part labels.
Articles, quantifiers, size and place words, plurals, case and punctuation do
not matter. A part word alone ("cap", "handle") names that part of whichever
object has it. A generic query ("object", "objects", "all objects",
"everything", "items", "things on the table", "red objects") names every object,
as a text-prompted segmenter returns every object for such a prompt.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass

from trajgen.sim.types import SegmentLabel

__all__ = [
    "COLOURS",
    "GENERIC_WORDS",
    "MAX_QUERY_CHARS",
    "Query",
    "check_query",
    "label_matches",
    "parse_query",
    "part_matches",
    "singular",
]

COLOURS = frozenset(
    [
        "red",
        "green",
        "blue",
        "yellow",
        "orange",
        "purple",
        "pink",
        "brown",
        "black",
        "white",
        "grey",
        "gray",
        "silver",
        "gold",
        "beige",
        "cyan",
        "magenta",
        "violet",
    ]
)

GENERIC_WORDS = frozenset(
    ["object", "thing", "item", "everything", "anything", "stuff", "all", "every", "each"]
)
"""Words (singular) that make a query generic when nothing more specific than a
colour is left: "all objects", "everything", "items", "things"."""
_SCENE_PHRASE = re.compile(r"\b(?:on|in|of|at)\s+(?:the\s+)?(?:table|scene|image|view|picture)\b")

MAX_QUERY_CHARS = 300
"""The longest query detect_object reads, in characters (a query names objects in a few
words; a longer one is refused with a message naming this limit)."""

_IGNORED = frozenset(
    [
        "a",
        "an",
        "the",
        "some",
        "any",
        "all",
        "every",
        "each",
        "both",
        "this",
        "that",
        "these",
        "those",
        "my",
        "of",
        "please",
        "object",
        "objects",
        "thing",
        "things",
        "one",
        "ones",
    ]
)
# Size and place words the model resolves itself from the printed boxes: "the
# leftmost can" returns every can, left to right.
_QUALIFIERS = frozenset(
    [
        "big",
        "small",
        "large",
        "little",
        "tall",
        "short",
        "left",
        "right",
        "leftmost",
        "rightmost",
        "middle",
        "center",
        "centre",
        "closest",
        "nearest",
        "farthest",
        "furthest",
        "front",
        "back",
        "top",
        "near",
        "far",
        "other",
        "first",
        "second",
        "third",
    ]
)
_IRREGULAR = {"knives": "knife", "leaves": "leaf", "loaves": "loaf", "shelves": "shelf"}
_KEEP_S = frozenset(
    ["glass", "grass", "gas", "lens", "bus", "canvas", "dress", "cross", "mass", "chess"]
)
_WORD = re.compile(r"[a-z0-9]+")


def singular(word: str) -> str:
    """A lower-case word in singular form ("cans" -> "can", "boxes" -> "box",
    "berries" -> "berry", "glasses" -> "glass")."""
    w = word.lower()
    if w in _IRREGULAR:
        return _IRREGULAR[w]
    if w in _KEEP_S or len(w) <= 3 or w.endswith(("ss", "us", "is")):
        return w
    if w.endswith("ies"):
        return w[:-3] + "y"
    if w.endswith(("ches", "shes", "xes", "sses", "zes", "oes")):
        return w[:-2]
    if w.endswith("s"):
        return w[:-1]
    return w


def _words(text: str) -> list[str]:
    return [singular(w) for w in _WORD.findall(text.lower().replace("'s ", " 's "))]


@dataclass(frozen=True)
class Query:
    """A parsed query. objects: singular object words in query order. colours:
    colour words. part: the part word, or None. plural: the query asked for
    several ("cans"). text: the original query."""

    text: str
    objects: tuple[str, ...]
    colours: tuple[str, ...]
    part: str | None
    plural: bool
    generic: bool = False

    @property
    def display(self) -> str:
        """The name detections are printed under: colours, object words, part
        ("red apple", "bowl rim", "cap"), singular; "object" for a generic query
        ("red object")."""
        words = [*self.colours, *self.objects]
        if self.part:
            words.append(self.part)
        if self.generic:
            words.append("object")
        return " ".join(words)


def check_query(text: str) -> None:
    """ValueError, for the model, when a detect_object query is longer than MAX_QUERY_CHARS."""
    if len(text) > MAX_QUERY_CHARS:
        raise ValueError(
            f"the query is {len(text)} characters long; a detect_object query may have at "
            f"most {MAX_QUERY_CHARS}: name the object in a few words, e.g. 'red apple'"
        )


def parse_query(text: str, part_words: Iterable[str] = ()) -> Query:
    """Parse a query. part_words: the part names that exist in the scene
    ("rim", "handle"); a trailing one of them ("bowl rim"), or one alone ("cap"),
    is read as a part. Raises ValueError on a query with no words or one longer than
    MAX_QUERY_CHARS. Linear in len(text): runs of whitespace are one space first."""
    check_query(text)
    raw = " ".join(text.split())
    lowered = _SCENE_PHRASE.sub(" ", raw.lower())
    generic = _is_generic(lowered)
    parts = {singular(p) for p in part_words}
    part: str | None = None
    before_of, of, after_of = lowered.partition(" of ")
    before_s, s, after_s = lowered.partition("'s ")
    if of and before_of and after_of:
        part_text, object_text = before_of, after_of
    elif s and after_s:
        object_text, part_text = before_s, after_s
    else:
        part_text, object_text = "", lowered
    skip = _IGNORED | _QUALIFIERS | {"'s"}
    part_tokens = [w for w in _words(part_text) if w not in skip]
    tokens = [w for w in _words(object_text) if w not in skip]
    if part_tokens:
        part = part_tokens[-1]
        tokens = part_tokens[:-1] + tokens
    elif tokens and tokens[-1] in parts:
        part = tokens.pop()
    raw_words = [w for w in _WORD.findall(object_text) if w not in _IGNORED - GENERIC_WORDS]
    plural = generic or (bool(raw_words) and singular(raw_words[-1]) != raw_words[-1])
    tokens = [w for w in tokens if w not in GENERIC_WORDS]
    if not tokens and part is None and not generic:
        raise ValueError(
            f"the query {text!r} names nothing; give an object, e.g. 'red apple', or ask for "
            "every object with 'objects'"
        )
    colours = tuple(w for w in tokens if w in COLOURS)
    objects = tuple(w for w in tokens if w not in COLOURS)
    generic = generic and not objects and part is None
    return Query(
        text=raw, objects=objects, colours=colours, part=part, plural=plural, generic=generic
    )


def _is_generic(lowered: str) -> bool:
    """Whether a query asks for every object: only generic words (and colours,
    articles, quantifiers) are left."""
    words = [singular(w) for w in _WORD.findall(lowered)]
    skip = (_IGNORED - GENERIC_WORDS) | _QUALIFIERS | COLOURS
    rest = [w for w in words if w not in skip]
    return bool(rest) and all(w in GENERIC_WORDS for w in rest)


def _vocabulary(label: SegmentLabel) -> set[str]:
    """Words the label answers to: its category's, its synonyms', its colour and
    its object name's without the instance number."""
    base = re.sub(r"[_\s]*\d+$", "", label.object_name).replace("_", " ")
    words: set[str] = set()
    for name in (label.category, *label.synonyms, base, label.colour):
        words.update(_words(name))
    return words


def label_matches(query: Query, label: SegmentLabel) -> bool:
    """Whether the object `label` stands for is what `query` names (colour and
    object words; the part is checked separately against part labels)."""
    vocabulary = _vocabulary(label)
    return set(query.objects) <= vocabulary and set(query.colours) <= vocabulary


def part_matches(query: Query, label: SegmentLabel) -> bool:
    """Whether a part label is the part `query` names."""
    return query.part is not None and label.part is not None and (query.part in _words(label.part))
