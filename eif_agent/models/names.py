"""Object names in instructions → catalog types: word rules first, the sentence encoder second.

People write "the fridge", "a SprayBottle", "two apples", "the TV Stand",
"the kitchen counter". :func:`find_mentions` turns a sentence into
:class:`Mention` values, each a span of words and the catalog types it may
mean, in preference order:

1. Words: CamelCase is split ("DiningTable" → "dining table"), text is
   lower-cased and cut at punctuation, plurals are reduced when the singular
   is a known word ("tomatoes", "knives", "boxes").
2. Phrases: the longest phrase (up to 4 words) that names a catalog type
   (its words, its joined name, its aliases, or :data:`EXTRA_ALIASES`) or a
   kind of thing (:data:`~eif_agent.models.commonsense.CATEGORY_NOUNS`).
   An ambiguous word keeps all its readings: "table" → DiningTable,
   CoffeeTable, SideTable (the planner grounds the first one seen; a place waits for its first).
3. Paraphrases: a noun after a determiner ("the novel", "a loaf") that no
   rule matched is embedded and compared with every catalog type; the
   nearest is taken when its cosine is at least :data:`EMBED_THRESHOLD` and
   beats the runner-up by :data:`EMBED_MARGIN` (else both are kept when
   within the margin). The threshold was set on the encoder's own
   similarities (docs/models.md): at 0.72 "couch"/"cupboard"/"blade"/
   "novel" resolve while "item", "thing", "room" (0.36–0.66) do not.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from eif_agent.envs.house.catalog import default_catalog
from eif_agent.models.commonsense import CATEGORY_NOUNS
from eif_agent.models.embeddings import class_vectors, nearest, text_vectors
from eif_agent.perception.text_features import class_words

#: Cosine a paraphrase needs to its nearest catalog type, and the lead it needs over the runner-up.
EMBED_THRESHOLD = 0.72
EMBED_MARGIN = 0.04
MAX_PHRASE = 4

#: Everyday names the catalog lacks (its own aliases are used too). Lists are ambiguities, best first.
EXTRA_ALIASES: dict[str, tuple[str, ...]] = {
    "table": ("DiningTable", "CoffeeTable", "SideTable"),
    "kitchen table": ("DiningTable",), "dinner table": ("DiningTable",), "dining room table": ("DiningTable",),
    "end table": ("SideTable",), "bedside table": ("SideTable",), "night stand": ("SideTable",),
    "counter top": ("CounterTop",), "kitchen counter": ("CounterTop",), "worktop": ("CounterTop",),
    "refrigerator": ("Fridge",), "microwave oven": ("Microwave",), "oven": ("Microwave",),
    "stove": ("StoveBurner",), "stovetop": ("StoveBurner",), "burner": ("StoveBurner",),
    "sink": ("Sink", "SinkBasin"), "basin": ("SinkBasin",), "tap": ("Faucet",),
    "lamp": ("DeskLamp", "FloorLamp"), "light": ("DeskLamp", "FloorLamp"), "light source": ("DeskLamp", "FloorLamp"),
    "trash can": ("GarbageCan",), "trash bin": ("GarbageCan",), "garbage bin": ("GarbageCan",),
    "bin": ("GarbageCan",), "wastebasket": ("GarbageCan",), "trash": ("GarbageCan",),
    "television": ("Television",), "telly": ("Television",), "tv remote": ("RemoteControl",),
    "mobile phone": ("CellPhone",), "smartphone": ("CellPhone",), "cellphone": ("CellPhone",),
    "key": ("KeyChain",), "keys": ("KeyChain",), "key chain": ("KeyChain",),
    "glass": ("Cup",), "drinking glass": ("Cup",), "coffee mug": ("Mug",), "soap": ("SoapBar", "SoapBottle"),
    "tissue": ("TissueBox",), "tissues": ("TissueBox",), "toilet roll": ("ToiletPaper",),
    "paper towel": ("PaperTowelRoll",), "paper towels": ("PaperTowelRoll",),
    "salt": ("SaltShaker",), "pepper": ("PepperShaker",), "wine": ("WineBottle",), "water bottle": ("Bottle",),
    "computer": ("Laptop", "Desktop"), "teddy": ("TeddyBear",), "clock": ("AlarmClock",),
    "bookshelf": ("Shelf", "ShelvingUnit"), "shelves": ("Shelf", "ShelvingUnit"), "cupboard": ("Cabinet",),
    "chest of drawers": ("Dresser",), "frying pan": ("Pan",), "skillet": ("Pan",), "teapot": ("Kettle",),
    "coffee maker": ("CoffeeMachine",), "laundry basket": ("LaundryHamper",),
    "loaf": ("Bread",), "toast": ("Bread",), "television stand": ("TVStand",), "tv table": ("TVStand",),
    "bat": ("BaseballBat",), "racket": ("TennisRacket",), "card": ("CreditCard",), "rag": ("Cloth",),
    "dishcloth": ("Cloth",), "figurine": ("Statue",), "couch": ("Sofa",), "nightstand": ("SideTable",),
}

#: Words that precede a noun phrase; the embedding fallback only looks right after one of them.
DETERMINERS = frozenset({"the", "a", "an", "some", "my", "this", "that", "your", "another", "any", "each"})
#: Words never sent to the embedding fallback (too generic to name a type).
GENERIC = frozenset({"item", "items", "object", "objects", "thing", "things", "something", "stuff", "room",
                     "house", "kitchen", "bathroom", "bedroom", "area", "place", "way", "one", "piece", "pieces",
                     "bit", "meal", "dish", "light", "receptacle", "container", "surface", "spot", "me", "it"})
_SKIP_TYPES = ("Sliced", "Cracked")  # state variants: "sliced apple" is Apple + sliced, not a type name
_CAMEL = re.compile(r"(?<=[a-z0-9])(?=[A-Z])|(?<=[A-Z])(?=[A-Z][a-z])")
_WORD = re.compile(r"[A-Za-z0-9']+|[.,;:!?]")


@dataclass(frozen=True)
class Mention:
    """Words ``[start, end)`` of the token list that name ``classes`` (best first)."""

    start: int
    end: int
    phrase: str
    classes: tuple[str, ...]
    category: bool = False  # a kind of thing ("fruit"), not a type name
    source: str = "rules"  # or "embedding"


def tokenize(text: str) -> list[str]:
    """Lower-case words and punctuation marks, CamelCase split, plurals reduced where known."""
    out: list[str] = []
    for raw in _WORD.findall(text):
        for part in _CAMEL.split(raw) if raw[:1].isalpha() else [raw]:
            out.append(singular(part.lower().strip("'")))
    return [w for w in out if w]


@lru_cache(maxsize=1)
def _vocabulary() -> tuple[dict[str, tuple[str, ...]], frozenset[str]]:
    """Phrase → classes, and every word that occurs in a phrase (for plural reduction)."""
    index: dict[str, list[str]] = {}

    def add(phrase: str, classes: tuple[str, ...]) -> None:
        key = " ".join(phrase.lower().split())
        for c in classes:
            if c not in index.setdefault(key, []):
                index[key].append(c)

    for spec in default_catalog():
        if spec.name.endswith(_SKIP_TYPES):
            continue
        add(class_words(spec.name), (spec.name,))
        add(spec.name, (spec.name,))
        for alias in spec.aliases:
            add(class_words(alias), (spec.name,))
    for phrase, classes in EXTRA_ALIASES.items():
        add(phrase, classes)
    words = frozenset(w for p in index for w in p.split()) | frozenset(CATEGORY_NOUNS)
    return {k: tuple(v) for k, v in index.items()}, words


def singular(word: str) -> str:
    """``tomatoes`` → ``tomato``, ``knives`` → ``knife``, ``boxes`` → ``box``; unknown words unchanged."""
    _, words = _vocabulary()
    if word in words or len(word) < 4 or not word.endswith("s"):
        return word
    for suffix, repl in (("ies", "y"), ("ves", "fe"), ("ves", "f"), ("oes", "o"), ("xes", "x"),
                         ("ches", "ch"), ("shes", "sh"), ("sses", "ss"), ("s", "")):
        if word.endswith(suffix):
            cand = word[: -len(suffix)] + repl
            if cand in words:
                return cand
    return word


def find_mentions(tokens: list[str], embedder: Any | None = None) -> list[Mention]:
    """Every object name in ``tokens``, left to right (see module docstring for the rules)."""
    index, _ = _vocabulary()
    out: list[Mention] = []
    i = 0
    while i < len(tokens):
        for n in range(min(MAX_PHRASE, len(tokens) - i), 0, -1):
            phrase = " ".join(tokens[i : i + n])
            if phrase in CATEGORY_NOUNS:
                out.append(Mention(i, i + n, phrase, CATEGORY_NOUNS[phrase], category=True))
                break
            if phrase in index:
                out.append(Mention(i, i + n, phrase, index[phrase]))
                break
        else:
            i += 1
            continue
        i = out[-1].end
    if embedder is not None:
        out = sorted(out + _embedded_mentions(tokens, out, embedder), key=lambda m: m.start)
    return out


_TYPE_CACHE: dict[int, tuple[Any, list[str], np.ndarray]] = {}


def _types(embedder: Any) -> tuple[list[str], np.ndarray]:
    """Catalog type names (no state variants) and their embeddings, cached per embedder."""
    hit = _TYPE_CACHE.get(id(embedder))
    if hit is None or hit[0] is not embedder:
        names = [s.name for s in default_catalog() if not s.name.endswith(_SKIP_TYPES)]
        hit = (embedder, names, class_vectors(embedder, names))
        _TYPE_CACHE[id(embedder)] = hit
    return hit[1], hit[2]


def resolve_by_embedding(phrase: str, embedder: Any) -> tuple[tuple[str, ...], float]:
    """The catalog types nearest to ``phrase`` that pass the threshold (empty when none), and the cosine."""
    names, keys = _types(embedder)
    ranked = nearest(text_vectors(embedder, [phrase])[0], keys, names, top=3)
    if not ranked or ranked[0][1] < EMBED_THRESHOLD:
        return (), ranked[0][1] if ranked else 0.0
    best = ranked[0][1]
    return tuple(n for n, s in ranked if s >= EMBED_THRESHOLD and best - s < EMBED_MARGIN), best


def _embedded_mentions(tokens: list[str], found: list[Mention], embedder: Any) -> list[Mention]:
    """Nouns right after a determiner that no rule named, resolved by embedding."""
    taken = {j for m in found for j in range(m.start, m.end)}
    out = []
    for i, word in enumerate(tokens[:-1]):
        j = i + 1
        if word not in DETERMINERS or j in taken:
            continue
        head = tokens[j]
        if not head.isalpha() or head in GENERIC or head in DETERMINERS:
            continue
        classes, _ = resolve_by_embedding(head, embedder)
        if classes:
            out.append(Mention(j, j + 1, head, classes, source="embedding"))
            taken.add(j)
    return out
