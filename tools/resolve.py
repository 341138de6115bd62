"""Object names as a model writes them, resolved against what the map has seen.

A model writes "the tomato", "Tomato", "tomato_1", "the red apple", "mugs",
"fridge" or a full AI2-THOR objectId. The tools must turn every one of
those into one object the agent has *seen* (never into one it merely could
know from the simulator), or into an error text the model can act on. The
rules, in order:

1. An objectId (``Apple|+01.00|+00.90|-02.00``) or a handle (``Apple_1``,
   also ``apple_1``, ``apple 1``, ``Apple#1``, ``apple1``) names exactly one
   object: found, or an error that says what happened to it (held,
   picked up and not seen since) or which of its class are known.
2. Otherwise the words are matched to a catalog class: articles and other
   words that are no class ("red", "big", "on the left") are ignored, the
   longest run of words that spells a class or alias wins ("butter knife"
   before "knife"), plurals are made singular ("tomatoes", "knives"), and a
   few everyday words that name several classes ("table", "stove", "lamp")
   are expanded.
3. A class with several seen objects resolves to the nearest (straight-line
   from the agent) and says so, listing the others by handle; a handle is
   the way to pick another.
4. A class with none seen, or words that spell no class, give an error
   listing the similar objects that *are* known and suggesting
   ``look_around`` / ``list_frontiers`` to explore.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field

from eif_agent.envs.base import Observation
from eif_agent.envs.house.catalog import Catalog, default_catalog
from eif_agent.errors import UnknownObjectTypeError
from eif_agent.mapping.objects import KnownObject
from eif_agent.mapping.semantic_map import SemanticMap

from .session import SessionError

#: Words that never name an object.
STOP_WORDS = frozenset({
    "the", "a", "an", "some", "any", "that", "this", "these", "those", "my", "your", "its", "one", "of",
    "please", "object", "item", "thing", "to", "on", "in", "at", "from", "into", "onto", "inside", "near",
    "by", "with", "and", "or", "it",
})

#: Everyday words that mean any of several catalog classes (the catalog's own aliases come first).
EXTRA_ALIASES: dict[str, tuple[str, ...]] = {
    "table": ("DiningTable", "CoffeeTable", "SideTable", "Desk"),
    "stove": ("StoveBurner",),
    "burner": ("StoveBurner",),
    "oven": ("StoveBurner",),
    "trash": ("GarbageCan",),
    "bin": ("GarbageCan",),
    "garbage": ("GarbageCan",),
    "cupboard": ("Cabinet",),
    "lamp": ("FloorLamp", "DeskLamp"),
    "light": ("LightSwitch", "FloorLamp", "DeskLamp"),
    "tap": ("Faucet",),
    "coffeemaker": ("CoffeeMachine",),
    "tv": ("Television",),
    "computer": ("Laptop", "Desktop"),
    "shelves": ("Shelf", "ShelvingUnit"),
    "bookshelf": ("ShelvingUnit", "Shelf"),
    "nightstand": ("SideTable",),
    "bathtub": ("BathtubBasin", "Bathtub"),
    "tub": ("BathtubBasin", "Bathtub"),
}

_HANDLE = re.compile(r"^([A-Za-z][A-Za-z ]*?)\s*[_#-]?\s*(\d+)$")
_HANDLE_TOKEN = re.compile(r"\b([A-Za-z]+)_(\d+)\b")
_CAMEL = re.compile(r"(?<=[a-z])(?=[A-Z])")


@dataclass(frozen=True)
class Resolution:
    """One resolved object, how it was found, and a sentence for the model when there was a choice."""

    obj: KnownObject
    how: str  # "object_id" | "handle" | "class" | "nearest"
    note: str = ""
    others: tuple[str, ...] = field(default_factory=tuple)  # other handles of the same class, nearest first

    @property
    def handle(self) -> str:
        return self.obj.handle


def _words(text: str) -> list[str]:
    """Lower-case words, CamelCase split ("CounterTop" -> "counter", "top")."""
    text = _CAMEL.sub(" ", text)
    return [w for w in re.split(r"[^A-Za-z0-9]+", text.lower()) if w]


def singular(word: str) -> str:
    """A plural noun made singular the way object names need it (tomatoes, knives, boxes, glasses)."""
    w = word.lower()
    if len(w) <= 3 or not w.endswith("s") or w.endswith("ss"):
        return w
    if w.endswith("ves"):
        return w[:-3] + "fe" if w[:-3].endswith("i") else w[:-3] + "f"
    if w.endswith("ies"):
        return w[:-3] + "y"
    if w.endswith(("oes", "xes", "ches", "shes", "sses")):
        return w[:-2]
    return w[:-1]


def classes_for(phrase: str, catalog: Catalog | None = None) -> tuple[str, ...]:
    """The catalog classes a run of words spells ("butter knife" -> ButterKnife), or ()."""
    catalog = catalog or default_catalog()
    words = _words(phrase)
    if not words:
        return ()
    forms = ["".join(words), "".join([*words[:-1], singular(words[-1])])]
    for form in dict.fromkeys(forms):
        try:
            return (catalog.canonical(form),)
        except UnknownObjectTypeError:
            pass
        if form in EXTRA_ALIASES:
            return EXTRA_ALIASES[form]
    return ()


def class_in_phrase(text: str, catalog: Catalog | None = None) -> tuple[str, ...]:
    """The classes named in free text: the longest run of words that spells one, leftmost first.

    Adjectives and qualifiers are simply the words left over ("the red
    apple" -> Apple; "apple on the counter" -> Apple, the head noun first).
    """
    words = [w for w in _words(text) if w not in STOP_WORDS and not w.isdigit()]
    for n in range(len(words), 0, -1):
        for i in range(len(words) - n + 1):
            found = classes_for(" ".join(words[i : i + n]), catalog)
            if found:
                return found
    return ()


def _dist(o: KnownObject, near: tuple[float, float] | None) -> float:
    return 0.0 if near is None else math.hypot(o.x - near[0], o.z - near[1])


def _listing(objs: Sequence[KnownObject], near: tuple[float, float] | None, limit: int = 8) -> str:
    items = sorted(objs, key=lambda o: _dist(o, near))[:limit]
    text = ", ".join(f"{o.handle} ({_dist(o, near):.1f} m)" if near else o.handle for o in items)
    return text + (f" and {len(objs) - limit} more" if len(objs) > limit else "")


def similar_known(smap: SemanticMap, text: str, near: tuple[float, float] | None, limit: int = 6) -> list[KnownObject]:
    """Known objects whose class or handle looks like ``text`` (for "did you mean")."""
    known = smap.known_objects()
    if not known:
        return []
    key = "".join(_words(text))
    by_name: dict[str, list[KnownObject]] = {}
    for o in known:
        by_name.setdefault(o.object_type.lower(), []).append(o)
    close = difflib.get_close_matches(key, list(by_name), n=limit, cutoff=0.6)
    close += [n for n in by_name if n not in close and key and (key in n or n in key)]
    out = [o for n in close for o in by_name[n]]
    return sorted(out, key=lambda o: _dist(o, near))[:limit]


def _unknown(smap: SemanticMap, text: str, near: tuple[float, float] | None, what: str) -> SessionError:
    similar = similar_known(smap, text, near)
    known = f" Similar objects on the map: {_listing(similar, near)}." if similar else ""
    return SessionError(
        f"{what}.{known}", kind="unknown_object",
        hint="use a handle from describe_map, or find it first: look_around here, or list_frontiers and "
             "navigate_to_frontier to explore",
    )


def resolve_object(
    smap: SemanticMap,
    name: object,
    near: tuple[float, float] | None = None,
    *,
    held: str | None = None,
    prefer: frozenset[str] | set[str] = frozenset(),
    catalog: Catalog | None = None,
) -> Resolution:
    """The one seen object ``name`` refers to; raises :class:`SessionError` with a hint otherwise.

    ``near`` is the agent's (x, z), for "the nearest"; ``held`` the objectId
    in the agent's hand (it is not on the map while held, and the error
    should say so); ``prefer`` objectIds that win a class match before
    distance does (the interaction tools pass what is in view, so "put it on
    the counter" means the counter in front of the agent).
    """
    catalog = catalog or default_catalog()
    if not isinstance(name, str):
        raise SessionError(f"an object name must be a string, got {type(name).__name__}", kind="bad_argument",
                           hint="pass a handle such as 'Apple_1' or a class such as 'apple'")
    text = name.strip().strip("'\"`").strip()
    if not text:
        raise SessionError("the object name is empty", kind="bad_argument",
                           hint="pass a handle such as 'Apple_1' or a class such as 'apple'")
    mem = smap.objects
    held_handle = mem.handle_of(held) if held else None

    # 1. an objectId or a handle: exactly that object
    if "|" in text:
        if held is not None and text == held:
            raise _held_error(held_handle)
        obj = mem.get(text)
        if obj is not None:
            return Resolution(obj, "object_id")
        raise _unknown(smap, text.split("|")[0], near, "no object with that objectId is on the map")
    spelled = _as_handle(text)
    if spelled is not None:
        word, number = spelled
        classes = classes_for(word, catalog)
        if len(classes) > 1:  # "Lamp_2": handles are per class (FloorLamp_2, DeskLamp_2)
            same = [o for c in classes for o in smap.find(c)]
            listing = f" Known: {_listing(same, near)}." if same else ""
            raise SessionError(f"no {word}_{number} has been seen: handles name one class "
                               f"({' or '.join(classes)}).{listing}", kind="unknown_object",
                               hint="use a handle from describe_map, or a plain name for the nearest")
        if classes:
            handle = f"{classes[0]}_{number}"
            if held_handle is not None and handle == held_handle:
                raise _held_error(held_handle)
            obj = mem.get(handle)
            if obj is not None:
                return Resolution(obj, "handle")
            cls = classes[0]
            same = smap.find(cls)
            if mem.object_id_of(handle) is not None:
                what = f"{handle} was seen before but is not where it was (picked up or moved) and not seen since"
            else:
                what = f"no {handle} has been seen"
            if same:
                raise SessionError(f"{what}. Known {cls} objects: {_listing(same, near)}.", kind="unknown_object",
                                   hint="use one of those handles, or explore (list_frontiers) to find more")
            raise _unknown(smap, cls, near, what)

    # 2. words -> classes
    classes = class_in_phrase(text, catalog)
    if not classes:
        raise _unknown(smap, text, near, f"{text!r} names no object type I know")
    found = [o for c in classes for o in smap.find(c)]
    if not found:
        if held is not None and Observation.class_of(held) in classes:
            raise _held_error(held_handle)
        names = " or ".join(classes)
        raise _unknown(smap, text, near, f"no {names} has been seen yet")
    found.sort(key=lambda o: (o.object_id not in prefer, _dist(o, near), o.first_seen))
    best = found[0]
    if len(found) == 1:
        return Resolution(best, "class")
    others = tuple(o.handle for o in found[1:])
    why = "the one in view" if best.object_id in prefer else "the nearest"
    note = (f"{len(found)} {' or '.join(classes)} objects are known; chose {why}, {best.handle}"
            f"{f' ({_dist(best, near):.1f} m)' if near else ''}; others: {_listing(found[1:], near)}")
    return Resolution(best, "nearest", note, others)


def _held_error(handle: str | None) -> SessionError:
    return SessionError(f"you are holding {handle}", kind="bad_argument",
                        hint="put it somewhere first (put) to act on it where it lies")


def _as_handle(text: str) -> tuple[str, int] | None:
    """(class words, number) for "tomato_1", "Tomato 1", "tomato#1", "the Tomato_1", or None."""
    words = [w for w in text.split() if w.lower() not in STOP_WORDS]
    core = " ".join(words) if words else text
    m = _HANDLE.match(core) or _HANDLE_TOKEN.search(text)
    if m is None:
        return None
    return m.group(1).strip(), int(m.group(2))


__all__ = [
    "EXTRA_ALIASES",
    "Resolution",
    "class_in_phrase",
    "classes_for",
    "resolve_object",
    "similar_known",
    "singular",
]
