"""The LLM-Planner baseline (Song et al., ICCV 2023; thor-alfred-spec §4.2, paper-code-spec §5).

**Planner** (:class:`LLMPlanner`). LLM-Planner writes the *whole* plan up
front from the instruction and the objects seen so far, then hands out its
steps one by one. When the graph comes back to it without the step done (a
failed step, an object that cannot be found), it re-plans the rest: the
classes now on the map are merged into ``seen_objs``, the completed steps
are kept, and the model writes the "Next Plans" again — at most
:data:`MAX_REPLANS` times per task (§4.2.5). LLM-P* is the same planner on
a graph without the re-planning edges (``AgentSpec(replan=False)``).

- With a chat model (any LangChain ``BaseChatModel``) it is LLM-Planner as
  published: the k = 9 pool tasks nearest the instruction (cosine of the
  sentence encoder's embeddings; the paper uses paraphrase-MiniLM-L6-v2, we
  use the encoder the map already has, all-MiniLM-L6-v2) in the "Task
  description / Completed plans / Visible objects are … / Next Plans:"
  format, and the reply parsed in the grammar ``Navigation fridge,
  OpenObject fridge, PutObject apple fridge``. Object words are mapped to
  catalog types by spelling, then by embedding with cosine ≥
  :data:`FUZZY_MATCH` (the e2e code's 0.8). An unparseable reply is retried
  with the parse error, then raises
  :class:`~eif_agent.models.base.ModelOutputError`. The pool is
  :func:`~eif_agent.models.baselines.pool.build_pool` (generated training
  tasks, never the benchmark). Not reproduced: the +0.1 logit bias on
  visible-object tokens (chat APIs do not all offer it).
- Offline (no chat model) the plan comes from our language parser and our
  planner's template expansion (:func:`~eif_agent.models.offline_planner.expand`)
  with one class per role — the first the instruction names, or the first
  of its readings that has been seen (what a model reading "Visible objects
  are …" would write) — and none of our grounding-time substitution or
  common sense: an absent class stays absent. The parser's own expansion
  of an abstract request ("make breakfast" → its subgoals) is kept: a
  language model writing the plan brings that much common sense itself.

**Controller** (:class:`L3mvnController`). The paper's LLM-P keeps its
controller and takes the frontier from L3MVN's scorer: the categories
mapped within a 3 m window around each frontier are written as "A room
containing o1, o2, …", every candidate label is scored in that context,
the scores are soft-maxed over labels, and the frontier with the highest
probability of the target is explored. BERT-large's masked-LM loss is
replaced by the sentence encoder's cosine between the room sentence and the
label (temperature :data:`L3MVN_TEMPERATURE`), and the labels already in
the window are left out of the softmax (the question is what *else* the
room holds; in a sentence embedding a label that is in the sentence takes
all the mass). An empty window or an unknown target gets the
no-information probability 1/|labels| (the paper's code uses a flat 0.1
with its handful of labels; with our ~115 labels that would outrank every
frontier with evidence). Ties go to the nearest frontier. How good a
stand-in this is, measured: for 20 targets with a typical room (an Apple
and a kitchen of fridge, counter top, stove), the right one of four room
contexts scores highest for 13 (chance: 5); MiniLM is a weak co-occurrence
model, and this baseline inherits that. We read the window off the map's object records rather than the
category channels, so the class-index offset bug of the paper's code
(+3 instead of +1) is not reproduced. Everything else — walking, reaching,
interacting, opening the places a thing is usually kept — is our
controller's (:class:`~eif_agent.models.baselines.common.AtomicController`).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Any

import numpy as np

from eif_agent.envs.house.catalog import default_catalog
from eif_agent.models.base import MapView, ModelOutputError, PlanStep
from eif_agent.models.baselines.common import (
    GRAMMAR,
    Atomic,
    AtomicController,
    catalog_name,
    from_protos,
    ground_step,
)
from eif_agent.models.baselines.pool import Example, build_pool
from eif_agent.models.embeddings import default_embedder, text_vectors
from eif_agent.models.goal import Goal
from eif_agent.models.grounding import Role
from eif_agent.models.language import parse_instruction
from eif_agent.models.offline_planner import expand, unit_object
from eif_agent.perception.base import softmax
from eif_agent.perception.text_features import class_words

K_EXAMPLES = 9
MAX_REPLANS = 5
RETRIES = 1  # LLM-Planner's max_retries per step
FUZZY_MATCH = 0.8
#: Surface frontiers (furniture tops never seen from close by) this controller looks at per class: none.
#: Chosen on the validation files (generated, large, seed 3): with ours' 3, LLM-Planner lost two of
#: its 100 episodes (val_abstract_large_s3:6 and :12) and gained none. Its plan names classes before
#: they are seen and re-plans only when the search gives up, so every look at an absent apple's
#: counters delays the re-plan that finds another; ours' planner substitutes an absent class as soon
#: as the floor is explored and asks for a look only when nothing can stand in. Checked again at
#: 4dd9e15 with a second validation file (long, large, seed 7): with 3 looks it lost the same two
#: seed-3 episodes and gained one seed-7 episode (val_long_large_s7:5), 127 of 140 against 128.
LLMP_SURFACE_LOOKS = 0
#: Half the side of L3MVN's 60 × 60-cell (3 m) window around a frontier, metres.
L3MVN_HALF_WINDOW_M = 1.5
L3MVN_TEMPERATURE = 0.1
#: Metres of extra walking worth 1e-4 of probability: only breaks ties between equal frontiers.
L3MVN_TIE_BREAK = 1e-4

HEADER = ("Create a high-level plan for completing a household task using the allowed actions and visible objects.\n"
          "\n"
          "Allowed actions: " + ", ".join(GRAMMAR) + "\n")
EXAMPLE_GRAMMAR = "Navigation fridge, OpenObject fridge, PutObject apple fridge"
_NUMBERING = re.compile(r"^\s*(?:\d+[.)]|[-*•])\s*")
_TRANSPORT = frozenset({"openai", "httpx", "httpcore", "anthropic", "ollama", "requests", "urllib3", "aiohttp", "groq"})


class _Unparseable(ValueError):
    """A reply that does not read as a plan; the message goes back to the model on the retry."""


def resolve_object(words: str, embedder: Any | None) -> str | None:
    """An object word of a reply as a catalog type: by spelling, else by embedding (cosine ≥ :data:`FUZZY_MATCH`)."""
    name = catalog_name(words)
    if name is not None or embedder is None or not words.strip():
        return name
    names = default_catalog().names()
    keys = text_vectors(embedder, [class_words(n) for n in names])
    sims = keys @ text_vectors(embedder, [words.strip().lower()])[0]
    best = int(np.argmax(sims))
    return names[best] if float(sims[best]) >= FUZZY_MATCH else None


def parse_plan(text: str, embedder: Any | None = None) -> list[Atomic]:
    """A reply in LLM-Planner's grammar as atomic steps; raises ``_Unparseable`` with what went wrong.

    Accepts the steps comma- or line-separated, a leading "Next Plans:",
    numbering, a trailing full stop, any letter case, and ``PutObject`` with
    one argument (the receptacle: the carried object is whatever is held).
    """
    body = re.sub(r"^\s*next plans?\s*:", "", text.strip(), flags=re.IGNORECASE)
    pieces = [_NUMBERING.sub("", p).strip().rstrip(".").strip() for p in re.split(r"[,\n;]", body)]
    pieces = [p for p in pieces if p]
    if not pieces:
        raise _Unparseable("the reply names no step")
    actions = {a.lower(): a for a in GRAMMAR}
    out: list[Atomic] = []
    for piece in pieces:
        head, *args = piece.split()
        word = actions.get(head.lower())
        if word is None:
            raise _Unparseable(f"{piece!r}: {head!r} is not an allowed action ({', '.join(GRAMMAR)})")
        if not args:
            raise _Unparseable(f"{piece!r}: {word} needs an object")
        if GRAMMAR[word] == "put":
            out.append(_put(piece, args, embedder))
            continue
        obj = resolve_object(" ".join(args), embedder)
        if obj is None:
            raise _Unparseable(f"{piece!r}: {' '.join(args)!r} is not an object type")
        out.append(Atomic(GRAMMAR[word], obj))
    return out


def _put(piece: str, args: list[str], embedder: Any | None) -> Atomic:
    """``PutObject apple fridge`` (any split of multi-word names) or ``PutObject fridge``."""
    for cut in range(1, len(args)):
        obj, rec = catalog_name(" ".join(args[:cut])), catalog_name(" ".join(args[cut:]))
        if obj and rec:
            return Atomic("put", obj, rec)
    if len(args) == 2:
        obj, rec = resolve_object(args[0], embedder), resolve_object(args[1], embedder)
        if obj and rec:
            return Atomic("put", obj, rec)
    rec = resolve_object(" ".join(args), embedder)
    if rec is not None:
        return Atomic("put", "", rec)
    raise _Unparseable(f"{piece!r}: expected 'PutObject <object> <receptacle>'")


def _is_transport(exc: BaseException) -> bool:
    """Whether a failed call is the network's or the provider's (not a bug of ours)."""
    cur: BaseException | None = exc
    for _ in range(8):
        if cur is None:
            return False
        if isinstance(cur, (ConnectionError, TimeoutError)) or type(cur).__module__.split(".")[0] in _TRANSPORT:
            return True
        cur = cur.__cause__ or cur.__context__
    return False


def _reply_text(message: Any) -> str:
    content = getattr(message, "content", message)
    if isinstance(content, list):
        content = " ".join(c.get("text", "") if isinstance(c, dict) else str(c) for c in content)
    return str(content)


class LLMPlanner:
    """LLM-Planner as a :class:`~eif_agent.models.base.Planner` (see module docstring).

    Stateful by design (the plan is made once per task): call :meth:`reset`
    between episodes, or let a new instruction reset it. ``replans`` counts
    the re-plans of the current task; ``exchanges`` keeps every prompt and
    reply of the chat path.
    """

    def __init__(self, chat_model: Any | None = None, *, embedder: Any | None = None,
                 use_embeddings: bool = True, pool: Sequence[Example] | None = None, k: int = K_EXAMPLES,
                 retries: int = RETRIES, max_replans: int = MAX_REPLANS) -> None:
        self.chat_model = chat_model
        self.embedder = embedder
        self.use_embeddings = use_embeddings
        self._pool = tuple(pool) if pool is not None else None
        self._pool_keys: np.ndarray | None = None
        self.k = k
        self.retries = retries
        self.max_replans = max_replans
        self._goals: dict[str, Goal] = {}
        self.exchanges: list[dict[str, str]] = []
        self.reset()

    def reset(self) -> None:
        """Forget the current task's plan, seen objects and re-plan count."""
        self.instruction: str | None = None
        self.plan: list[Atomic] | None = None
        self.seen_objs: list[str] = []
        self.replans = 0
        self._last_k: int | None = None

    # ------------------------------------------------------------------ protocol
    def next_step(self, instruction: str, done_steps: Sequence[PlanStep], map_view: MapView) -> PlanStep:
        """Plan once, then the next step; back here at the same step means it failed: re-plan the rest."""
        if instruction != self.instruction:
            self.reset()
            self.instruction = instruction
        k = len(done_steps)
        self.seen_objs = list(dict.fromkeys([*self.seen_objs, *map_view.classes()]))
        if self.plan is None:
            self.plan = self.make_plan(instruction, [])
        elif k == self._last_k and k < len(self.plan) and self.replans < self.max_replans:
            self.replans += 1
            completed = self.plan[:k]
            self.plan = completed + self.make_plan(instruction, completed)
        self._last_k = k
        return ground_step(self.plan, k, done_steps, map_view)

    # ------------------------------------------------------------------ planning
    def make_plan(self, instruction: str, completed: Sequence[Atomic]) -> list[Atomic]:
        """The steps after ``completed``: from the chat model, or offline from the parser's template."""
        if self.chat_model is None:
            return self.template_plan(instruction)[len(completed):]
        prompt = self.prompt(instruction, completed)
        text, error = prompt, ""
        for _ in range(self.retries + 1):
            try:
                raw = _reply_text(self.chat_model.invoke(text))
            except Exception as exc:
                if _is_transport(exc):  # a dead server ends the run with the fix, never a traceback loop
                    from eif_agent.models.chat import ModelUnavailableError

                    raise ModelUnavailableError(f"the LLM-Planner model could not be called: {type(exc).__name__}: "
                                                f"{exc}", hint="is the model server running and the spec right?") from exc
                raise
            self.exchanges.append({"prompt": text, "reply": raw})
            try:
                return parse_plan(raw, self._embedder())
            except _Unparseable as exc:
                error = str(exc)
                text = (f"{prompt} \n\n(Your previous answer could not be used: {error}. Answer with the next "
                        f"steps only, comma-separated, e.g. {EXAMPLE_GRAMMAR}.)\nNext Plans:")
        raise ModelOutputError(f"LLM-Planner reply is not a plan: {error}", raw=raw,
                               hint=f"the plan grammar is '{EXAMPLE_GRAMMAR}'")

    def goal(self, instruction: str) -> Goal:
        if instruction not in self._goals:
            self._goals[instruction] = parse_instruction(instruction, embedder=self.embedder,
                                                         use_embeddings=self.use_embeddings)
        return self._goals[instruction]

    def template_plan(self, instruction: str) -> list[Atomic]:
        """The offline plan: our template expansion, one class per role (seen readings first)."""
        seen = set(self.seen_objs)
        chosen: dict[str, str] = {}  # role -> the class an optional unit was written with

        def choose(role: Role) -> str:
            return chosen.get(role.name) or next((c for c in role.classes if c in seen), role.classes[0])

        protos, roles = expand(self.goal(instruction))
        # an optional unit (the 2nd loose item to tidy) is written only with a visible class no earlier unit
        # took, as a model reading "Visible objects are …" would; none left: the unit is left out
        used: set[str] = set()
        kept = []
        for unit in dict.fromkeys(p.unit for p in protos):
            steps = [p for p in protos if p.unit == unit]
            obj = unit_object(steps, roles)
            if steps[0].optional and obj is not None:
                cls = next((c for c in roles[obj].classes if c in seen and c not in used), None)
                if cls is None:
                    continue
                chosen[obj] = cls
            if obj is not None:
                used.add(choose(roles[obj]))
            kept += steps
        return from_protos(kept, roles, choose)

    # ------------------------------------------------------------------ prompt
    def _embedder(self) -> Any | None:
        return (self.embedder or default_embedder()) if self.use_embeddings else None

    def pool(self) -> tuple[Example, ...]:
        if self._pool is None:
            self._pool = build_pool()
        return self._pool

    def examples(self, instruction: str) -> list[Example]:
        """The :attr:`k` pool tasks nearest the instruction, least similar first (the nearest sits by the query)."""
        pool = self.pool()
        emb = self._embedder()
        if emb is None:
            return list(pool[: self.k])
        if self._pool_keys is None:
            self._pool_keys = text_vectors(emb, [e.task for e in pool])
        sims = self._pool_keys @ text_vectors(emb, [instruction])[0]
        top = np.argsort(-sims, kind="stable")[: self.k]
        return [pool[i] for i in top[::-1]]

    def prompt(self, instruction: str, completed: Sequence[Atomic]) -> str:
        """The LLM-Planner prompt (thor-alfred-spec §4.2.2) for the steps after ``completed``."""
        shots = "\n\n".join(e.prompt() for e in self.examples(instruction))
        visible = ", ".join(c.lower() for c in self.seen_objs)
        query = (f"Task description: {instruction}\n"
                 f"Completed plans: {', '.join(a.text() for a in completed)}\n"
                 f"Visible objects are {visible}\n"
                 "Next Plans:")
        return f"{HEADER}\n\n{shots}\n\n{query}"


class L3mvnController(AtomicController):
    """Our controller with L3MVN's frontier choice (see module docstring)."""

    def __init__(self, *, embedder: Any | None = None, temperature: float = L3MVN_TEMPERATURE,
                 half_window_m: float = L3MVN_HALF_WINDOW_M, surface_looks: int = LLMP_SURFACE_LOOKS,
                 **kwargs: Any) -> None:
        super().__init__(embedder=embedder, surface_looks=surface_looks, **kwargs)
        self.temperature = temperature
        self.half_window_m = half_window_m
        self._labels: tuple[list[str], np.ndarray] | None = None

    def labels(self) -> tuple[list[str], np.ndarray]:
        """The label set (catalog types one may look for) and their word embeddings, built once."""
        if self._labels is None:
            cat = default_catalog()
            names = [s.name for s in cat if s.pickupable or s.receptacle or s.toggleable]
            emb = self._embedder() or default_embedder()
            self._labels = (names, text_vectors(emb, [class_words(n) for n in names]))
        return self._labels

    def context(self, centre: tuple[float, float], view: MapView) -> list[str]:
        """The classes mapped within the window around a frontier, in order of first sight."""
        h = self.half_window_m
        return list(dict.fromkeys(o.object_type for o in view.known_objects
                                  if abs(o.x - centre[0]) <= h and abs(o.z - centre[1]) <= h))

    def target_probability(self, classes: Sequence[str], contexts: Sequence[Sequence[str]]) -> list[float]:
        """P(target | "A room containing …") per context: the max over ``classes`` of the label softmax."""
        names, keys = self.labels()
        wanted = [names.index(c) for c in classes if c in names]
        flat = 1.0 / len(names)
        sentences = [_room_sentence(c) for c in contexts if c]
        vecs = text_vectors(self._embedder() or default_embedder(), sentences) if sentences else None
        out, i = [], 0
        for c in contexts:
            if not c or not wanted or vecs is None:
                out.append(flat)
                continue
            keep = np.array([j for j, n in enumerate(names) if n not in c])  # what *else* the room holds
            p = np.zeros(len(names))
            p[keep] = softmax((keys[keep] @ vecs[i]) / self.temperature)
            out.append(float(p[wanted].max()))
            i += 1
        return out

    def frontier_scores(self, classes: Sequence[str], frontiers: Sequence[Any], view: MapView) -> dict[int, float]:
        """L3MVN's probability of the target per frontier id, less a tie-breaking sliver per metre."""
        spots: dict[int, tuple[tuple[float, float], float]] = {
            f.id: (f.centroid_xz, f.distance_m) for f in view.frontiers}
        for f in frontiers:
            if int(f.id) not in spots:
                dist = float(f.distance_m) if getattr(f, "distance_m", None) is not None else 0.0
                spots[int(f.id)] = ((float(f.centroid_xz[0]), float(f.centroid_xz[1])), dist)
        ids = list(spots)
        probs = self.target_probability(classes, [self.context(spots[i][0], view) for i in ids])
        return {i: p - L3MVN_TIE_BREAK * spots[i][1] for i, p in zip(ids, probs, strict=True)}


def _room_sentence(classes: Sequence[str]) -> str:
    """ "A room containing a, b, and c." (L3MVN's context sentence without the label slot)."""
    words = [class_words(c) for c in classes]
    listed = words[0] if len(words) == 1 else ", ".join(words[:-1]) + f", and {words[-1]}"
    return f"A room containing {listed}."
