"""Instruction understanding: a sentence → a :class:`~eif_agent.models.goal.Goal`.

Word rules first, embeddings second, common sense last:

1. Object names become :class:`~eif_agent.models.names.Mention` values
   (catalog types, aliases, kinds of thing, paraphrases by embedding).
2. Each mention gets a role from the words before it: ``from``/``off``/``out
   of`` mark a source, ``in``/``on``/``into``/``to``… a destination,
   ``using``/``with`` an instrument (a movable receptacle becomes
   ``mrecep``), "the light of/from" a light source. A destination inside a
   treatment clause ("heat it in the microwave") is the appliance, not the
   goal's receptacle, unless the clause also has a placing verb.
3. Verb and adjective cues set the rest: heat/warm/cook/hot, cool/chill/
   refrigerate/cold, wash/clean/rinse, slice/cut/chop (a knife is implied),
   look/examine/inspect … light/lamp (look_at), turn/switch on (toggle),
   "two" or two objects (pick_two). Treatments keep their order of mention.
4. When no object is named at all, the whole sentence is embedded and
   matched to :data:`~eif_agent.models.commonsense.COMMONSENSE` (cosine ≥
   :data:`COMMONSENSE_THRESHOLD`); the entry's subgoals are used, with the
   sentence's own cues (cold, sliced, …) and destinations laid over them.
   A sentence that names things but no destination borrows the matched
   entry's receptacles.
"""

from __future__ import annotations

from typing import Any

from eif_agent.envs.house.catalog import default_catalog
from eif_agent.models.commonsense import COMMONSENSE, DRINKWARE, FOOD, STORAGE
from eif_agent.models.embeddings import default_embedder, text_vectors
from eif_agent.models.goal import Goal, Treatment, classify
from eif_agent.models.names import DETERMINERS, Mention, find_mentions, tokenize

#: Cosine an instruction needs to a COMMONSENSE phrase to expand through that entry (docs/models.md).
#: Set on phrasings written for calibration (not the entries' own, not the benchmark's): 23 of 25
#: abstract requests score >= 0.55 to their entry; 12 concrete or unrelated sentences score <= 0.52.
COMMONSENSE_THRESHOLD = 0.55
#: At most this many classes stand for "an object" (see _afforded).
MAX_AFFORDED = 8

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
LIGHT = frozenset({"light", "lamp", "lit", "illuminate", "illuminated", "bright", "brightness"})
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
                        "opened", "closed"})
APPLIANCES: dict[Treatment, frozenset[str]] = {
    "heat": frozenset({"Microwave", "StoveBurner", "Toaster", "CoffeeMachine"}),
    "cool": frozenset({"Fridge"}),
    "clean": frozenset({"Sink", "SinkBasin", "Faucet", "BathtubBasin"}),
}
DEFAULT_LAMPS = ["DeskLamp", "FloorLamp"]
#: Words that stand for "some object" ("clean an object", "an item from the fridge").
GENERIC_OBJECT = frozenset({"object", "item", "thing", "something", "anything"})
#: The receptacle whose ``receives`` says what each treatment can be applied to.
TREATMENT_RECEPTACLE: dict[str, str] = {"heat": "Microwave", "cool": "Fridge", "clean": "SinkBasin"}


def parse_instruction(text: str, *, embedder: Any | None = None, use_embeddings: bool = True) -> Goal:
    """Parse one instruction (see module docstring); deterministic for a given encoder.

    ``use_embeddings=False`` keeps to the word rules (no paraphrases, no
    common sense): fast, torch-free, and what the rules alone achieve.
    """
    emb = (embedder or default_embedder()) if use_embeddings else None
    tokens = tokenize(text)
    if emb is not None:  # one encoder call for every text this parse may embed (each call has overhead)
        nouns = [tokens[i + 1] for i, w in enumerate(tokens[:-1]) if w in DETERMINERS and tokens[i + 1].isalpha()]
        text_vectors(emb, [text, *(" ".join(c) for c in _clauses(tokens)), *nouns])
    cues = _cues(tokens)
    roles = _roles(tokens, find_mentions(tokens, emb), cues)
    if roles["object"]:
        goal = _concrete(text, tokens, cues, roles)
    else:
        generic = any(w in GENERIC_OBJECT for w in tokens)
        cued = any(cues[k] is not None for k in ("heat", "cool", "clean", "sliced", "look"))
        afforded = _afforded(cues, roles) if generic or cued else None
        constrained = cued or bool(roles["source"] or roles["opened"])
        abstract = None if (afforded and generic and constrained) else _abstract(text, tokens, emb)
        if abstract is not None:
            return abstract
        if afforded is None:
            return _toggle_only(text, cues, roles) or _visit(text, tokens, roles) or Goal(instruction=text,
                                                                                       source="none")
        goal = _concrete(text, tokens, cues, {**roles, "object": [(afforded, 1)]})
        goal = goal.model_copy(update={"source": "affordance"})
    if goal.parent_target is None and not goal.subgoals and goal.toggle_when != "holding" and emb is not None:
        key, score = match_commonsense(text, emb)
        if key is not None:  # "prepare a cold drink": the entry knows where drinks go
            parents = COMMONSENSE[key].subgoals[0].get("parent_candidates", [])
            goal = Goal.model_validate({**goal.model_dump(), "parent_candidates": list(parents),
                                        "parent_target": None, "commonsense_key": key, "score": score})
    return goal.model_copy(update={"task_type": classify(goal)})


def _toggle_only(text: str, cues: dict[str, int | None], roles: dict[str, list[Any]]) -> Goal | None:
    """ "Turn on the lamp": a goal with nothing to carry, only a device to switch on."""
    if not roles["toggle"] and cues["toggle"] is None:
        return None
    lamps = list(_switch(roles)) if roles["toggle"] else DEFAULT_LAMPS
    return Goal(instruction=text, toggle_candidates=lamps, toggle_when="before")


def _visit(text: str, tokens: list[str], roles: dict[str, list[Any]]) -> Goal | None:
    """ "Go to the sofa", "find the fridge": nothing to carry, a place to reach (a navigate-only goal)."""
    if not GO & set(tokens):
        return None
    places = [m for k in ("dest", "source", "opened", "landmark", "appliance", "other") for m in roles[k]]
    if not places:
        return None
    first = min(places, key=lambda m: m.start)
    return Goal(instruction=text, parent_candidates=list(first.classes))


def _switch(roles: dict[str, list[Any]]) -> tuple[str, ...]:
    """The most specific device named: "the light of the floor lamp" means the FloorLamp."""
    return min(roles["toggle"], key=lambda m: len(m.classes)).classes


# ------------------------------------------------------------------ cues
def _cues(tokens: list[str]) -> dict[str, int | None]:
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


def _clause(tokens: list[str], i: int) -> tuple[int, int]:
    """The [start, end) of the clause holding token i (cut at punctuation, and, then, …)."""
    s = i
    while s > 0 and tokens[s - 1] not in BOUNDARY:
        s -= 1
    e = i
    while e < len(tokens) and tokens[e] not in BOUNDARY:
        e += 1
    return s, e


def _prep(tokens: list[str], m: Mention) -> str | None:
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


def _roles(tokens: list[str], mentions: list[Mention], cues: dict[str, int | None]) -> dict[str, list[Any]]:
    """Sort mentions into objects (with a count), destinations, mreceps, toggles and sources."""
    cat = default_catalog()
    out: dict[str, list[Any]] = {k: [] for k in ("object", "dest", "mrecep", "toggle", "source",
                                                  "appliance", "landmark", "opened", "other")}
    look = cues["look"] is not None and (cues["light"] is not None or any(
        set(m.classes) & set(DEFAULT_LAMPS) for m in mentions))
    treatments = [t for t in ("heat", "cool", "clean") if cues[t] is not None]
    for m in mentions:
        spec = cat.get(m.classes[0])
        prep = _prep(tokens, m)
        pickup = m.category or spec.pickupable
        if (look or cues["toggle"] is not None) and spec.toggleable and not m.category and (
                not pickup or prep in ("light", "from", "under", "by")):
            out["toggle"].append(m)
            continue
        if prep in SOURCE:
            out["source"].append(m)
            continue
        if prep in ("near", "open"):
            out["opened" if prep == "open" else "landmark"].append(m)
            continue
        if prep in DEST:
            appliance = next((t for t in treatments if m.classes[0] in APPLIANCES[t]), None)
            s, _ = _clause(tokens, m.start)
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
        two = any(w in ("two", "2", "pair") for w in before)
        out["object"].append((m, 2 if two else 1))
    return out


# ------------------------------------------------------------- building
def _concrete(text: str, tokens: list[str], cues: dict[str, int | None], roles: dict[str, list[Any]]) -> Goal:
    """A goal from named objects (one unit, or a pick-two sequence)."""
    treatments: list[Treatment] = sorted((t for t in ("heat", "cool", "clean") if cues[t] is not None),
                                         key=lambda t: cues[t])  # type: ignore[arg-type, return-value]
    dests: list[Mention] = roles["dest"]
    mrecep = roles["mrecep"][0].classes[0] if roles["mrecep"] else None
    objects: list[tuple[Mention, int]] = roles["object"]
    if mrecep is None and len(dests) >= 2 and len(objects) == 1 and not treatments:
        first = default_catalog().get(dests[0].classes[0])
        if first.is_movable_receptacle:  # "put the watch in the bowl, then the bowl on the table"
            mrecep, dests = first.name, dests[1:]
    look = cues["look"] is not None and (cues["light"] is not None or bool(roles["toggle"]))
    common: dict[str, Any] = {"instruction": text, "treatments": treatments, "sliced": cues["sliced"] is not None}
    if look:
        lamps = list(_switch(roles)) if roles["toggle"] else DEFAULT_LAMPS
        common.update(toggle_candidates=lamps, toggle_when="holding")
    elif roles["toggle"] or cues["toggle"] is not None:
        lamps = list(_switch(roles)) if roles["toggle"] else DEFAULT_LAMPS
        place = cues["place"]
        when = "before" if place is not None and cues["toggle"] is not None and cues["toggle"] < place else "after"
        common.update(toggle_candidates=lamps, toggle_when=when)
    if common["sliced"] and dests and cues["slice"] is not None and cues["place"] is not None:
        lo, hi = sorted((cues["slice"], cues["place"]))
        flipped = "after" in tokens[lo:hi]  # "cut the apple after placing it": placing comes first
        common["slice_after_place"] = (cues["slice"] > cues["place"]) != flipped
    parent = list(dests[-1].classes) if dests and not look else []
    units = [(m, n) for m, n in objects for _ in range(n)]
    if len(units) >= 2 and not treatments and not look and mrecep is None:
        pairs = [list(d.classes) for d in dests] if len(dests) == len(units) else [parent] * len(units)
        subgoals = [Goal(instruction=text, task_type="pick_and_place_simple", object_candidates=list(m.classes),
                         parent_candidates=p, sliced=common["sliced"]) for (m, _), p in zip(units, pairs, strict=True)]
        first = subgoals[0]
        return Goal(instruction=text, object_candidates=first.object_candidates,
                    parent_candidates=first.parent_candidates, sliced=common["sliced"], subgoals=subgoals,
                    source=_source(objects))
    m = objects[0][0]
    return Goal(object_candidates=list(m.classes), parent_candidates=parent, mrecep_target=mrecep,
                source=_source(objects), **common)


def _afforded(cues: dict[str, int | None], roles: dict[str, list[Any]]) -> Mention | None:
    """ "An object" as the catalog types that allow everything asked of it, food and drinkware first.

    An object taken *from* a receptacle is one it holds (:data:`STORAGE`
    where known, else its ``receives``); each treatment keeps the types its
    appliance receives (heat: Microwave, cool: Fridge, clean: SinkBasin);
    slicing keeps the sliceable ones.
    """
    cat = default_catalog()
    pool = {s.name for s in cat if s.pickupable and not s.name.endswith(("Sliced", "Cracked"))}
    for m in roles["source"] + roles["opened"]:
        spec = cat.get(m.classes[0])
        if spec.receptacle:
            pool &= set(STORAGE.get(spec.name, spec.receives)) & set(spec.receives)
    for t, rec in TREATMENT_RECEPTACLE.items():
        if cues[t] is not None:
            pool &= set(cat.get(rec).receives)
    if cues["sliced"] is not None:
        pool &= {s.name for s in cat if s.sliceable}
    if not pool:
        return None
    preferred = [*FOOD, *DRINKWARE]
    ranked = sorted(pool, key=lambda n: (preferred.index(n) if n in preferred else len(preferred), n))
    return Mention(-1, -1, "object", tuple(ranked[:MAX_AFFORDED]), category=True)


def _source(objects: list[tuple[Mention, int]]) -> str:
    return "embedding" if any(m.source == "embedding" for m, _ in objects) else "rules"


def match_commonsense(text: str, embedder: Any) -> tuple[str | None, float]:
    """The COMMONSENSE key whose phrases are nearest the instruction, if the cosine clears the threshold."""
    keys = [k for k, e in COMMONSENSE.items() for _ in e.phrases]
    phrases = [p for e in COMMONSENSE.values() for p in e.phrases]
    sims = text_vectors(embedder, phrases) @ text_vectors(embedder, [text])[0]
    best = int(sims.argmax())
    score = float(sims[best])
    return (keys[best] if score >= COMMONSENSE_THRESHOLD else None), score


def _clauses(tokens: list[str]) -> list[list[str]]:
    """The instruction cut at punctuation, "then" and "and": "make a snack and then relax" → 2 parts."""
    out: list[list[str]] = [[]]
    for w in tokens:
        if w in (".", ",", ";", ":", "!", "?", "then", "and"):
            if out[-1]:
                out.append([])
        else:
            out[-1].append(w)
    return [c for c in out if c]


def _abstract(text: str, tokens: list[str], emb: Any | None) -> Goal | None:
    """An abstract goal through :data:`COMMONSENSE`: the whole sentence, else clause by clause.

    Clause by clause serves requests that join two wishes ("make a snack
    and then turn on the TV"): each clause that matches an entry, or that
    switches a device on, adds its subgoals, in order.
    """
    if emb is None:
        return None
    key, score = match_commonsense(text, emb)
    parts: list[tuple[list[str], str | None, float]] = [(tokens, key, score)] if key is not None else []
    seen: set[str] = {key} if key is not None else set()
    for clause in _clauses(tokens):
        toggles = _cues(clause)["toggle"] is not None
        ck, cs = (None, 0.0) if key is not None else match_commonsense(" ".join(clause), emb)
        if ck is not None and ck not in seen:
            parts.append((clause, ck, cs))
            seen.add(ck)
        elif ck is None and toggles:  # "… and then turn on the TV": a switch to flip, in order
            parts.append((clause, None, cs))
    subgoals: list[Goal] = []
    for clause, ck, cs in parts:
        c_cues = _cues(clause)
        c_roles = _roles(clause, find_mentions(clause, emb), c_cues)
        if ck is None:
            toggle = _toggle_only(text, c_cues, c_roles)
            subgoals += [toggle] if toggle is not None else []
        else:
            subgoals += _expand(text, ck, cs, c_cues, c_roles)
    subgoals = _merge_toggles(subgoals)
    if not subgoals:
        return None
    first = subgoals[0]
    return Goal(instruction=text, task_type="abstract", object_candidates=first.object_candidates,
                parent_candidates=first.parent_candidates, toggle_candidates=first.toggle_candidates,
                sliced=first.sliced, treatments=first.treatments, subgoals=subgoals, source="commonsense",
                commonsense_key=first.commonsense_key or key, score=first.score)


def _merge_toggles(subgoals: list[Goal]) -> list[Goal]:
    """One switch, one subgoal: a clause's own "turn on the desk lamp" replaces the entry's generic lamp."""
    out: list[Goal] = []
    for g in subgoals:
        if not g.object_candidates and g.toggle_candidates:
            same = next((i for i, h in enumerate(out) if not h.object_candidates
                         and set(h.toggle_candidates) & set(g.toggle_candidates)), None)
            if same is not None:
                if g.source != "commonsense":
                    out[same] = g
                continue
        out.append(g)
    return out


def _expand(text: str, key: str, score: float, cues: dict[str, int | None],
            roles: dict[str, list[Any]]) -> list[Goal]:
    """An entry's subgoals with the clause's own cues (cold, sliced, …) and destination laid on."""
    extra: list[Treatment] = [t for t in ("heat", "cool", "clean") if cues[t] is not None]  # type: ignore[misc]
    out = []
    for spec in COMMONSENSE[key].subgoals:
        g = Goal(instruction=text, source="commonsense", commonsense_key=key, score=score, **spec)
        update: dict[str, Any] = {"treatments": list(dict.fromkeys([*g.treatments, *extra]))}
        if cues["sliced"] is not None:
            update["sliced"] = True
        if roles["dest"]:
            update["parent_candidates"], update["parent_target"] = list(roles["dest"][-1].classes), None
        g = Goal.model_validate({**g.model_dump(), **update})
        out.append(g.model_copy(update={"task_type": classify(g)}))
    return out
