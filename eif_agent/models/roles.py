"""Who does what in an instruction: cue words, and the role of each object mention.

:func:`find_cues` finds the first position of each kind of cue word (heat, cool,
clean, slice, look, light, place, "two", "turn on"); :func:`assign_roles`
reads the words before each :class:`~eif_agent.models.names.Mention` to
decide whether it is the object to carry, a destination, a source, a
movable receptacle, a light to switch on, a treatment appliance or a
landmark. Kept apart from :mod:`~eif_agent.models.language` so the word
lists (the part people extend) sit in one short file.
"""

from __future__ import annotations

from typing import Any

from eif_agent.envs.house.catalog import default_catalog
from eif_agent.models.goal import Treatment
from eif_agent.models.names import DETERMINERS, Mention

HEAT = frozenset({"heat", "heated", "heating", "warm", "warmed", "warming", "reheat", "cook", "cooked", "cooking",
                  "hot", "bake", "baked", "microwaved"})
COOL = frozenset({"cool", "cooled", "cooling", "chill", "chilled", "chilling", "refrigerate", "refrigerated",
                  "cold", "freeze", "frozen"})
CLEAN = frozenset({"clean", "cleaned", "cleaning", "wash", "washed", "washing", "rinse", "rinsed", "rinsing",
                   "scrub", "scrubbed"})
SLICE_VERBS = frozenset({"slice", "slicing", "chop", "chopping", "dice", "dicing", "cut", "cutting", "carve"})
SLICE_ADJ = frozenset({"sliced", "chopped", "diced", "slices"})
LOOK = frozenset({"look", "examine", "examining", "inspect", "inspecting", "check", "study", "view", "observe",
                  "read", "see", "inspection", "examination"})
LIGHT = frozenset({"light", "lamp", "lit", "illuminate", "illuminated", "bright", "brightness", "dark", "darkness"})
_PLACE = ("put", "place", "set", "move", "bring", "leave", "drop", "store", "deposit", "position", "transfer",
          "return", "keep", "carry", "lay", "insert", "serve", "hang", "stash")
PLACE = frozenset({*_PLACE, "putting", "placing", "setting", "moving", "bringing", "leaving", "dropping", "storing",
                   "positioning", "returning", "carrying", "laying", "inserting"})
GO = frozenset({"go", "walk", "find", "locate", "navigate", "visit", "approach", "head", "reach", "search"})
TWO = frozenset({"two", "2", "both", "pair", "couple"})
SOURCE = frozenset({"from", "off"})  # "out" only as "out of" (see _prep): "take out the X" names an object
DEST = frozenset({"in", "into", "on", "onto", "inside", "to", "at", "atop", "within"})
LANDMARK = frozenset({"beside", "near", "next", "behind", "around"})  # "next to the watch": a place, not a receptacle
INSTRUMENT = frozenset({"using", "with", "via", "as"})
PARTICLE_VERBS = frozenset({*CLEAN, *PLACE, "take", "pick", "wipe", "turn", "switch", "clear", "dust"})
BOUNDARY = frozenset({".", ",", ";", ":", "!", "?", "then", "and", "after", "before"})
ADJECTIVES = frozenset({*SLICE_ADJ, "clean", "cleaned", "washed", "dirty", "hot", "cold", "chilled", "warm",
                        "heated", "cooled", "cooked", "fresh", "small", "big", "large", "little", "red", "green",
                        "empty", "whole", "other", "nearby", "raw", "same", "first", "second", "top", "of", "open",
                        "opened", "closed", "available", "designated", "provided", "given", "proper",
                        "appropriate", "right", "correct", "nearest"})
#: "a box *for storing* the items": the words after a container that make it where things go.
STORE_FOR = frozenset({"storing", "keeping", "holding", "storage", "collecting"})
APPLIANCES: dict[Treatment, frozenset[str]] = {
    "heat": frozenset({"Microwave", "StoveBurner", "Toaster", "CoffeeMachine"}),
    "cool": frozenset({"Fridge"}),
    "clean": frozenset({"Sink", "SinkBasin", "Faucet", "BathtubBasin"}),
}
DEFAULT_LAMPS = ["DeskLamp", "FloorLamp"]


# ------------------------------------------------------------------ cues
def find_cues(tokens: list[str]) -> dict[str, int | None]:
    """First token index of each cue kind (None when absent)."""

    def first(words: frozenset[str], skip_next: str | None = None) -> int | None:
        for i, w in enumerate(tokens):
            if w in words and not (skip_next and i + 1 < len(tokens) and tokens[i + 1] == skip_next):
                return i
        return None

    micro = next((i for i, w in enumerate(tokens[:-1]) if w == "microwave" and tokens[i + 1] in DETERMINERS), None)
    heat = first(HEAT)
    toggle = next((i for i, w in enumerate(tokens[:-1])
                   if (w in ("turn", "switch") and tokens[i + 1] == "on") or w == "toggle"), None)
    return {
        "heat": min((x for x in (heat, micro) if x is not None), default=None),
        "cool": first(COOL),
        "clean": first(CLEAN, skip_next="up"),
        "slice": first(SLICE_VERBS), "sliced": first(SLICE_ADJ | SLICE_VERBS),
        "look": first(LOOK), "light": first(LIGHT), "place": first(PLACE), "two": first(TWO),
        "toggle": toggle,
    }


def clause_span(tokens: list[str], i: int) -> tuple[int, int]:
    """The [start, end) of the clause holding token i (cut at punctuation, and, then, …)."""
    s = i
    while s > 0 and tokens[s - 1] not in BOUNDARY:
        s -= 1
    e = i
    while e < len(tokens) and tokens[e] not in BOUNDARY:
        e += 1
    return s, e


def governing(tokens: list[str], m: Mention) -> str | None:
    """The preposition governing a mention, skipping determiners and adjectives; "light of" → "light"."""
    j = m.start - 1
    while j >= 0 and j >= m.start - 4:
        w = tokens[j]
        if w == "of" and j > 0:
            before = tokens[j - 1]
            if before == "out":
                return "from"
            if before in ("top", "inside"):
                return "on"
            if before in LIGHT:
                return "light"
        if w in ("open", "close", "opened") and (j == 0 or tokens[j - 1] not in DETERMINERS):
            return "open"  # "open the box": the verb; "the open box": an adjective
        if w == "at" and j > 0 and tokens[j - 1] in ("look", "stare", "glance"):
            return None  # "look at the apple": the object, not a destination
        if w in LANDMARK or (w == "to" and j > 0 and tokens[j - 1] in LANDMARK):
            return "near"
        if w == "off" and j > 0 and tokens[j - 1] in PARTICLE_VERBS:
            return None  # "rinse off the fork": a particle; "the book off the shelf": a source
        if w in SOURCE or w in DEST or w in INSTRUMENT:
            return "light" if w in ("from", "by", "under") and j > 0 and tokens[j - 1] in LIGHT else w
        if w in ("under", "by") and j + 1 < len(tokens):
            return "light"
        if w not in DETERMINERS and w not in ADJECTIVES and w not in TWO:
            return None
        j -= 1
    return None


def assign_roles(tokens: list[str], mentions: list[Mention], cues: dict[str, int | None]) -> dict[str, list[Any]]:
    """Sort mentions into objects (with a count), destinations, mreceps, toggles and sources."""
    cat = default_catalog()
    out: dict[str, list[Any]] = {k: [] for k in ("object", "dest", "mrecep", "toggle", "source",
                                                  "appliance", "landmark", "opened", "other")}
    look = cues["look"] is not None and (cues["light"] is not None or any(
        set(m.classes) & set(DEFAULT_LAMPS) for m in mentions))
    treatments = [t for t in ("heat", "cool", "clean") if cues[t] is not None]
    for m in mentions:
        spec = cat.get(m.classes[0])
        prep = governing(tokens, m)
        pickup = m.category or spec.pickupable
        if (look or cues["toggle"] is not None) and spec.toggleable and not m.category and (
                not pickup or prep in ("light", "from", "under", "by")):
            out["toggle"].append(m)
            continue
        if prep in SOURCE:
            out["source"].append(m)
            continue
        if spec.receptacle and tokens[m.end:m.end + 1] == ["for"] and set(tokens[m.end + 1:m.end + 3]) & STORE_FOR \
                and not any(w in PLACE for w in tokens[clause_span(tokens, m.start)[0]:m.start]):
            out["dest"].append(m)  # "prepare the box for storing the items": the box is where they go
            continue
        if prep in ("near", "open"):
            out["opened" if prep == "open" else "landmark"].append(m)
            continue
        if prep in DEST:
            appliance = next((t for t in treatments if m.classes[0] in APPLIANCES[t]), None)
            s, _ = clause_span(tokens, m.start)
            if appliance is not None and not any(w in PLACE for w in tokens[s:m.start]):
                out["appliance"].append(m)
            else:
                out["dest"].append(m)
            continue
        if prep in INSTRUMENT:
            if spec.is_movable_receptacle and not m.category:
                out["mrecep"].append(m)
                continue
            if m.classes[0] in ("Knife", "ButterKnife") or not pickup:
                continue  # "with a knife": the tool slicing implies; "relax with the TV"
            # "set the table with fresh produce": the thing to carry
        if not pickup:
            out["other"].append(m)  # "microwave the potato", "find the sofa": not a carried object
            continue
        if any(m.classes[0] in d.classes for d in out["dest"] + out["mrecep"]):
            continue  # "... then put the bowl on the table": the bowl already named as a receptacle
        if cues["sliced"] is not None and m.classes[0] in ("Knife", "ButterKnife"):
            continue
        before = tokens[max(m.start - 2, 0) : m.start]
        if any(m.classes == o.classes for o, _ in out["object"]) and not {"another", "second", "other"} & set(before):
            continue  # "pick up the apple and put the apple ...": the same apple again
        out["object"].append((m, 2 if _counts_two(tokens, m) else 1))
    return out


def _counts_two(tokens: list[str], m: Mention) -> bool:
    """Whether the words before a mention ask for two of it: "two apples", "a pair of candles",
    "a couple of mugs", "both laptops", "both of the apples".

    "Both" counts only when no "and" follows the mention: "both the vase and the statue" names two
    objects, one of each. (Tokens are singular by now, so the plural cannot say it.)
    """
    if any(w in ("two", "2", "pair", "couple") for w in tokens[max(m.start - 2, 0):m.start]):
        return True
    return "both" in tokens[max(m.start - 3, 0):m.start] and tokens[m.end:m.end + 1] != ["and"]


def clauses(tokens: list[str]) -> list[list[str]]:
    """The instruction cut at punctuation, "then" and "and": "make a snack and then relax" → 2 parts."""
    out: list[list[str]] = [[]]
    for w in tokens:
        if w in (".", ",", ";", ":", "!", "?", "then", "and"):
            if out[-1]:
                out.append([])
        else:
            out[-1].append(w)
    return [c for c in out if c]
