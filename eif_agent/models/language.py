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

from collections.abc import Sequence
from typing import Any

from eif_agent.envs.house.catalog import default_catalog
from eif_agent.models.commonsense import (
    CATEGORY_PLACES,
    CATEGORY_TREATMENTS,
    COMMONSENSE,
    DRINKWARE,
    FOOD,
    PURPOSE_KINDS,
    STORAGE,
)
from eif_agent.models.embeddings import default_embedder, text_vectors
from eif_agent.models.goal import Goal, Treatment, classify
from eif_agent.models.names import DETERMINERS, Mention, find_mentions, tokenize
from eif_agent.models.roles import (
    DEFAULT_LAMPS,
    GO,
    INSTRUMENT,
    assign_roles,
    clauses,
    find_cues,
    governing,
)

#: Cosine an instruction needs to a COMMONSENSE phrase to expand through that entry (docs/models.md).
#: Set on phrasings written for calibration (not the entries' own, not the benchmark's): 23 of 25
#: abstract requests score >= 0.55 to their entry; 12 concrete or unrelated sentences score <= 0.52.
COMMONSENSE_THRESHOLD = 0.55
#: At most this many classes stand for "an object" (see _afforded).
MAX_AFFORDED = 8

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
    if emb is not None:
        prepare([text], emb)
    cues = find_cues(tokens)
    roles = assign_roles(tokens, find_mentions(tokens, emb), cues)
    if roles["object"]:
        goal = _concrete(text, tokens, cues, roles)
    else:
        generic = any(w in GENERIC_OBJECT for w in tokens)
        cued = any(cues[k] is not None for k in ("heat", "cool", "clean", "sliced", "look"))
        afforded = _afforded(cues, roles, tokens) if generic or cued else None
        constrained = cued or bool(roles["source"] or roles["opened"])
        abstract = None if (afforded and generic and constrained) else _abstract(text, tokens, emb)
        if abstract is not None:
            return abstract
        if afforded is None:
            return _toggle_only(text, cues, roles) or _visit(text, tokens, roles) or Goal(instruction=text,
                                                                                       source="none")
        goal = _concrete(text, tokens, cues, {**roles, "object": [(afforded, 1)]})
        goal = goal.model_copy(update={"source": "affordance"})
    # names things but no destination (and is not "look at it under the lamp"): common sense fills in
    open_ended = goal.parent_target is None and not goal.subgoals and goal.toggle_when != "holding"
    if open_ended and emb is not None:
        key, score = match_commonsense(text, emb)
        if key is not None:  # "prepare a cold drink": the entry knows where drinks go
            goal = _borrow(goal, key, score, roles["object"])
    if open_ended:
        goal = _category_place(goal, tokens, roles["object"])
    return goal.model_copy(update={"task_type": classify(goal)})


def _borrow(goal: Goal, key: str, score: float, objects: list[tuple[Mention, int]]) -> Goal:
    """What a matched :data:`COMMONSENSE` entry adds to a goal that names things but no destination.

    - where the thing goes (a drink to the table);
    - what it needs done first (a drink is filled at the tap before it is chilled, salad
      vegetables are washed), and whether it is sliced (a salad is);
    - which of a kind-of-thing word's classes the entry means, when the word is broader than
      the entry's own list: "a salad ingredient" is a salad vegetable, not any food (but "a
      fruit salad" stays fruit: "fruit" is no broader than the salad's vegetables).
    """
    entry = COMMONSENSE[key].subgoals[0]
    treatments = _treatments(entry.get("treatments", []), goal.treatments)
    update: dict[str, Any] = {"parent_candidates": list(entry.get("parent_candidates", [])), "parent_target": None,
                              "commonsense_key": key, "score": score, "treatments": treatments,
                              "sliced": goal.sliced or bool(entry.get("sliced"))}
    meant = entry.get("object_candidates", [])
    if objects and objects[0][0].category and meant and set(meant) <= set(goal.object_candidates):
        update["object_candidates"] = [*meant, *(c for c in goal.object_candidates if c not in meant)]
        update["object_target"] = None
    return Goal.model_validate({**goal.model_dump(), **update})


def _treatments(entry: Sequence[str], own: Sequence[str]) -> list[Treatment]:
    """A common-sense entry's treatments, then the sentence's own; where the sentence says cold, the
    entry's heat goes (and the other way round): "something cold to eat" is not a warm meal chilled."""
    opposite = {"heat": "cool", "cool": "heat"}
    kept = [t for t in entry if opposite.get(t) not in own]
    return list(dict.fromkeys([*kept, *own]))  # type: ignore[list-item]


def _category_place(goal: Goal, tokens: list[str], objects: list[tuple[Mention, int]]) -> Goal:
    """ "Prepare the ingredients": a kind of thing with its own work place (:data:`CATEGORY_PLACES`)
    goes there when the sentence names no destination. Not when the word is an instrument: in
    "make breakfast with the ingredients" the breakfast is the point, and it is served."""
    place = next((CATEGORY_PLACES[m.phrase] for m, _ in objects if m.category and m.phrase in CATEGORY_PLACES
                  and governing(tokens, m) not in INSTRUMENT), None)
    if place is None:
        return goal
    return Goal.model_validate({**goal.model_dump(), "parent_candidates": list(place), "parent_target": None})


def prepare(texts: Sequence[str], embedder: Any) -> None:
    """Embed, in one encoder call, every string that parsing ``texts`` may look up.

    The encoder caches per string, and each call costs tens to hundreds of
    milliseconds of fixed overhead on a CPU, so parsing a whole benchmark
    file goes from one call per phrase to one call in all.
    """
    wanted: list[str] = []
    cat = default_catalog()
    for text in texts:
        tokens = tokenize(text)
        nouns = [tokens[i + 1] for i, w in enumerate(tokens[:-1]) if w in DETERMINERS and tokens[i + 1].isalpha()]
        named = any(m.category or cat.get(m.classes[0]).pickupable for m in find_mentions(tokens))
        parts = [] if named else [" ".join(c) for c in clauses(tokens)]  # clauses matter only without objects
        wanted += [text, *parts, *nouns]
    text_vectors(embedder, list(dict.fromkeys(wanted)))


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


# ------------------------------------------------------------- building
def _concrete(text: str, tokens: list[str], cues: dict[str, int | None], roles: dict[str, list[Any]]) -> Goal:
    """A goal from named objects (one unit, or a pick-two sequence)."""
    treatments: list[Treatment] = sorted((t for t in ("heat", "cool", "clean") if cues[t] is not None),
                                         key=lambda t: cues[t])  # type: ignore[arg-type, return-value]
    dests: list[Mention] = roles["dest"]
    mrecep = roles["mrecep"][0].classes[0] if roles["mrecep"] else None
    objects: list[tuple[Mention, int]] = roles["object"]
    if mrecep is None and len(dests) >= 2 and len(objects) == 1:
        first = default_catalog().get(dests[0].classes[0])
        if first.is_movable_receptacle:  # "put the watch in the bowl, then the bowl on the table"
            mrecep, dests = first.name, dests[1:]  # also after a treatment: "wash a fork, put it in a pot, ..."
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
    if len(units) == 1 and units[0][0].category:
        common["treatments"] = _category_treatments(units[0][0], treatments)
        common["object_from"] = _taken_from(roles)
    if len(units) >= 2 and not treatments and not look and mrecep is None:
        pairs = [list(d.classes) for d in dests] if len(dests) == len(units) else [parent] * len(units)
        subgoals = [Goal(instruction=text, task_type="pick_and_place_simple", object_candidates=list(m.classes),
                         parent_candidates=p, sliced=common["sliced"]) for (m, _), p in zip(units, pairs, strict=True)]
        if common.get("toggle_when") in ("before", "after"):
            # "put the ladle, the salt shaker and the soap bottle on the counter, then turn on the lamp": the
            # switch belongs to the whole request; it goes with the first unit or the last, as the words order it
            k = 0 if common["toggle_when"] == "before" else -1
            subgoals[k] = subgoals[k].model_copy(update={"toggle_candidates": common["toggle_candidates"],
                                                         "toggle_when": common["toggle_when"]})
        first = subgoals[0]
        return Goal(instruction=text, object_candidates=first.object_candidates,
                    parent_candidates=first.parent_candidates, sliced=common["sliced"], subgoals=subgoals,
                    source=_source(objects))
    m = objects[0][0]
    return Goal(object_candidates=list(m.classes), parent_candidates=parent, mrecep_target=mrecep,
                source=_source(objects), **common)


def _category_treatments(m: Mention, treatments: list[Treatment]) -> list[Treatment]:
    """A kind-of-thing word's own state change goes first: "a cold drink" is filled, then chilled."""
    own: list[Treatment] = list(CATEGORY_TREATMENTS.get(m.phrase, ()))  # type: ignore[arg-type]
    return list(dict.fromkeys([*own, *treatments]))


def _taken_from(roles: dict[str, list[Any]]) -> list[str]:
    """ "An item from the fridge": the closed receptacle a kind-of-thing object comes out of.

    Only an openable receptacle counts: there the agent can look inside and
    know what it holds, and "from the fridge" singles out its contents ("the
    fruit off the table" is a place the map cannot tell apart from beside it).
    """
    cat = default_catalog()
    for m in roles["source"]:
        spec = cat.get(m.classes[0]) if m.classes[0] in cat else None
        if spec is not None and spec.openable and spec.receptacle:
            return list(m.classes)
    return []


def _purpose(tokens: list[str]) -> tuple[str, ...] | None:
    """The kind a purpose word beside "something" names (:data:`PURPOSE_KINDS`): "something to eat",
    "something edible", "read something", and with up to three words between, "something cold to eat"
    (without that, the cold thing to eat could be a mug)."""
    for i, w in enumerate(tokens):
        if w not in GENERIC_OBJECT:
            continue
        near = [tokens[i - 1] if i > 0 else "", tokens[i + 1] if i + 1 < len(tokens) else ""]
        to = next((k for k in range(i + 1, min(i + 5, len(tokens) - 1)) if tokens[k] == "to"), None)
        if to is not None:
            near.append(tokens[to + 1])
        for word in near:
            if word in PURPOSE_KINDS:
                return PURPOSE_KINDS[word]
    return None


def _afforded(cues: dict[str, int | None], roles: dict[str, list[Any]], tokens: list[str]) -> Mention | None:
    """ "An object" as the catalog types that allow everything asked of it, food and drinkware first.

    An object taken *from* a receptacle is one it holds (:data:`STORAGE`
    where known, else its ``receives``); each treatment keeps the types its
    appliance receives (heat: Microwave, cool: Fridge, clean: SinkBasin);
    slicing keeps the sliceable ones; a purpose word keeps its kind
    ("something to eat": food, in :data:`PURPOSE_KINDS` order).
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
    kind = _purpose(tokens)
    if kind is not None and pool & set(kind):
        pool &= set(kind)
    if not pool:
        return None
    preferred = [*(kind or ()), *FOOD, *DRINKWARE]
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
    for clause in clauses(tokens):
        toggles = find_cues(clause)["toggle"] is not None
        ck, cs = (None, 0.0) if key is not None else match_commonsense(" ".join(clause), emb)
        if ck is not None and ck not in seen:
            parts.append((clause, ck, cs))
            seen.add(ck)
        elif ck is None and toggles:  # "… and then turn on the TV": a switch to flip, in order
            parts.append((clause, None, cs))
    subgoals: list[Goal] = []
    for clause, ck, cs in parts:
        c_cues = find_cues(clause)
        c_roles = assign_roles(clause, find_mentions(clause, emb), c_cues)
        if ck is None:
            toggle = _toggle_only(text, c_cues, c_roles)
            subgoals += [toggle] if toggle is not None else []
        else:
            subgoals += _expand(text, ck, cs, c_cues, c_roles)
    subgoals = _merge_toggles(subgoals)
    # an optional unit is skipped by ending the task, so the ones that must happen go first
    subgoals = [g for g in subgoals if not g.optional] + [g for g in subgoals if g.optional]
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
    source = _taken_from(roles)
    out = []
    for spec in COMMONSENSE[key].subgoals:
        g = Goal(instruction=text, source="commonsense", commonsense_key=key, score=score, **spec)
        update: dict[str, Any] = {"treatments": _treatments(g.treatments, extra)}
        if cues["sliced"] is not None:
            update["sliced"] = True
        if roles["dest"]:
            update["parent_candidates"], update["parent_target"] = list(roles["dest"][-1].classes), None
        if g.object_candidates and source:  # "a snack from the fridge": what it holds
            update["object_from"] = source
        g = Goal.model_validate({**g.model_dump(), **update})
        out.append(g.model_copy(update={"task_type": classify(g)}))
    return out
