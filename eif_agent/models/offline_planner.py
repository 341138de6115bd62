"""The offline high-level planner: a goal template expanded into the paper's step sequence.

The paper's planner (an LLM, paper-code-spec §4.2) reads "Instruction …
Object List … Done Actions …" and writes the next "Step k. …". This backend
does the same without a model: it parses the instruction once
(:func:`~eif_agent.models.language.parse_instruction`), expands the goal
into ALFRED's high-level plan (spec §1.4, FILM's templates §4.1) and grounds
each step's target in the map (:mod:`~eif_agent.models.grounding`):

- simple: Go to the Apple, Pick up the Apple, Go to the DiningTable, Put the Apple on the DiningTable;
- heat / cool / clean: after the pickup, Go to the Microwave (Fridge, SinkBasin), Heat (Cool, Clean) the
  Apple — the controller expands these into open/put/close/toggle/… (spec §1.4);
- movable receptacle: put the object in the Bowl, pick up the Bowl, put it on the parent;
- sliced: pick up a Knife, slice the object, put the Knife down, then carry the slice (or, for
  place-then-slice, slice it where it was placed);
- look_at: carry the object to a lamp and turn it on; place-then-toggle / toggle-first likewise;
- taken out of a closed receptacle ("an item from the fridge"): Go to the Fridge, Open the Fridge
  first; the object is then grounded in what was seen inside (``Role.inside``);
- several units (pick two, abstract goals): one after the other, then "Task completed."

Why stateless: the step to write is ``len(done_steps)`` of a plan that
depends only on the instruction, so a graph can checkpoint, replay or
re-plan without the planner holding anything. Groundings made earlier are
read back from the done steps' ``bindings`` (the Mug chosen for "a Cup"
stays that Mug).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

from eif_agent.envs.house.catalog import default_catalog
from eif_agent.models.base import MapView, PlanStep, StepAction, Substitution, is_handle
from eif_agent.models.embeddings import default_embedder
from eif_agent.models.goal import Goal
from eif_agent.models.grounding import Grounding, Role, ground, held_by_others
from eif_agent.models.language import parse_instruction

KNIVES = ("Knife", "ButterKnife")
APPLIANCE = {"heat": ("Microwave",), "cool": ("Fridge",), "clean": ("SinkBasin", "Sink")}


@dataclass(frozen=True)
class Proto:
    """One step before grounding: an action on roles, and which unit of the goal it serves.

    ``optional``: the unit is done only if its object is already on the map when
    it starts (:attr:`~eif_agent.models.goal.Goal.optional`).
    """

    action: StepAction
    target: str | None = None
    receptacle: str | None = None
    unit: int = 0
    optional: bool = False


def _knife_rests() -> tuple[str, ...]:
    """Where a knife may be put down after slicing: surfaces that accept a Knife."""
    order = ("CounterTop", "DiningTable", "SideTable", "Desk", "CoffeeTable", "SinkBasin")
    cat = default_catalog()
    return tuple(r for r in order if r in cat and cat.get(r).accepts("Knife"))


def _slice_types(classes: Sequence[str]) -> tuple[str, ...]:
    """The pieces slicing leaves: Apple → AppleSliced, Egg → EggCracked (catalog ``slice_type``)."""
    cat = default_catalog()
    return tuple(dict.fromkeys(cat.get(c).slice_type or c for c in classes if c in cat)) or tuple(classes)


def expand(goal: Goal) -> tuple[list[Proto], dict[str, Role]]:
    """The ungrounded plan of a goal: the step prototypes and the roles they name.

    Role names carry the unit's number after the first ("object", "object2"),
    so two units never share a grounding by accident; units that name the same
    place share its parent role on purpose (one receptacle holds both).
    """
    protos: list[Proto] = []
    roles: dict[str, Role] = {}
    parents: dict[tuple[str, ...], str] = {}  # parent classes -> the role of the first unit that named them
    for k, unit in enumerate(goal.units()):
        sfx = "" if k == 0 else str(k + 1)
        first = len(protos)

        fits = tuple(APPLIANCE[t][0] for t in unit.treatments)

        def role(name: str, classes: Sequence[str], kind: Any, holds: str | None = None, s: str = sfx,
                 f: tuple[str, ...] = fits, inside: str | None = None) -> str:
            must = f if kind == "object" and name in ("object", "piece") else ()
            roles[name + s] = Role(name + s, tuple(classes), kind, None if holds is None else holds + s, must,
                                   inside)
            return name + s

        def go(action: StepAction, target: str, receptacle: str | None = None) -> None:
            protos.append(Proto("navigate", target if receptacle is None else receptacle))
            protos.append(Proto(action, target, receptacle))

        if unit.toggle_when == "before" and unit.toggle_candidates:
            go("toggle_on", role("toggle", unit.toggle_candidates, "toggle"))
        if not unit.object_candidates:
            if unit.parent_candidates and not unit.toggle_candidates:  # "go to the sofa"
                protos.append(Proto("navigate", role("parent", unit.parent_candidates, "receptacle")))
            continue
        source = None
        if unit.object_from:  # "an item from the fridge": open it and take what is inside
            source = role("source", unit.object_from, "receptacle")
            go("open", source)
        obj = role("object", unit.object_candidates, "object", inside=source)
        carry, carry_base = obj, "object"
        if unit.sliced and not unit.slice_after_place:
            knife = role("knife", KNIVES, "tool")
            go("pickup", knife)
            go("slice", obj)
            go("put", knife, role("knife_rest", _knife_rests(), "receptacle", "knife"))
            carry, carry_base = role("piece", _slice_types(unit.object_candidates), "object"), "piece"
        if unit.parent_candidates or unit.treatments or unit.mrecep_target or unit.toggle_when == "holding" \
                or not unit.sliced:  # "slice the apple" alone carries nothing
            go("pickup", carry)
        for t in unit.treatments:
            go(t, carry, role(t, APPLIANCE[t], "appliance"))  # type: ignore[arg-type]
        if unit.mrecep_target:
            mrecep = role("mrecep", [unit.mrecep_target], "receptacle", carry_base)
            go("put", carry, mrecep)
            protos.append(Proto("pickup", mrecep))
            carry, carry_base = mrecep, "mrecep"
        if unit.parent_candidates:
            # units that name the same place share one parent role, so both cell phones go on the same
            # counter top (the goal counts them in one receptacle), not each on the nearest one at the time
            key = tuple(unit.parent_candidates)
            if key not in parents:
                parents[key] = role("parent", unit.parent_candidates, "receptacle", carry_base)
            go("put", carry, parents[key])
        if unit.sliced and unit.slice_after_place:
            go("pickup", role("knife", KNIVES, "tool"))
            go("slice", obj)
        if unit.toggle_when in ("holding", "after") and unit.toggle_candidates:
            go("toggle_on", role("toggle", unit.toggle_candidates, "toggle"))
        protos[first:] = [replace(p, unit=k, optional=unit.optional) for p in protos[first:]]
    return protos, roles


class OfflinePlanner:
    """Rule-based :class:`~eif_agent.models.base.Planner`; deterministic, no model calls after parsing.

    ``patience``: after this many steps (``MapView.step``) an unseen class
    counts as absent even if frontiers remain (None: only when exploration
    is done). ``embedder``: the sentence encoder (parsing, substitution).
    """

    def __init__(self, *, embedder: Any | None = None, patience: int | None = None,
                 use_embeddings: bool = True) -> None:
        self.embedder = embedder
        self.patience = patience
        self.use_embeddings = use_embeddings
        self._goals: dict[str, Goal] = {}

    def goal(self, instruction: str) -> Goal:
        """The parsed instruction (cached: the same text always gives the same plan)."""
        if instruction not in self._goals:
            self._goals[instruction] = parse_instruction(
                instruction, embedder=self.embedder, use_embeddings=self.use_embeddings)
        return self._goals[instruction]

    def plan(self, instruction: str) -> tuple[list[Proto], dict[str, Role]]:
        return expand(self.goal(instruction))

    def next_step(self, instruction: str, done_steps: Sequence[PlanStep | str], map_view: MapView) -> PlanStep:
        """Step ``len(done_steps) + 1`` of the plan, grounded in ``map_view`` (see module docstring)."""
        protos, roles = self.plan(instruction)
        k = len(done_steps)
        if k >= len(protos):
            return PlanStep(index=k + 1, text=f"Step {k + 1}. Task completed.", action="done", done=True)
        bound, subs = self._bindings(done_steps, map_view)
        absent = map_view.exploration_done() or (self.patience is not None and map_view.step >= self.patience)
        objects = [r for r, spec in roles.items() if spec.kind == "object"]
        emb = (self.embedder or default_embedder()) if self.use_embeddings else None
        proto = protos[k]
        unit = [p for p in protos if p.unit == proto.unit]
        obj = unit_object(unit, roles) if proto.optional else None
        avoid = _already_placed(unit, obj, map_view, bound, roles) if obj else []
        if obj and unit[0] is proto:  # an optional unit starts: only with an object already seen
            seen = ground(roles[obj], map_view, bound, absent=absent, embedder=emb, object_roles=objects, avoid=avoid)
            if not seen.known or seen.substitution is not None:
                classes = roles[obj].classes
                why = f"no other {', '.join(classes[:3])}{', …' if len(classes) > 3 else ''} seen"
                return PlanStep(index=k + 1, text=f"Step {k + 1}. Task completed ({why}).", action="done",
                                done=True)
        got: dict[str, Grounding] = {}
        for name in (proto.target, proto.receptacle):
            if name is not None:
                got[name] = ground(roles[name], map_view, bound, absent=absent, embedder=emb, object_roles=objects,
                                   avoid=avoid if name == obj else ())
                if got[name].known:
                    bound = {**bound, name: got[name].value}
        target = got.get(proto.target) if proto.target else None
        rec = got.get(proto.receptacle) if proto.receptacle else None
        sub = next((g.substitution or subs.get(n) for n, g in ((proto.target, target), (proto.receptacle, rec))
                    if g is not None and (g.substitution or subs.get(n or ""))), None)
        text = f"Step {k + 1}. {_text(proto.action, target, rec)}"
        if sub is not None and sub.why == "infeasible":
            text += f" ({sub.reason.split(';')[0]}; the {sub.used_type} serves instead)"
        elif sub is not None and sub.why == "unusable":
            text += f" (the {sub.wanted} cannot be used; the {sub.used_type} serves the same use)"
        elif sub is not None:
            text += f" (no {sub.wanted} found; the {sub.used_type} serves the same use)"
        # a target known only by its class must not resolve to another unit's object (the candle already
        # on the table is not the second candle): the grounding left those handles out, and so must the controller
        unknown_object = proto.target in objects and target is not None and not target.known
        exclude = held_by_others(proto.target, bound, objects) if unknown_object and proto.target else []
        return PlanStep(
            index=k + 1, text=text, action=proto.action,
            target=None if target is None else target.value, receptacle=None if rec is None else rec.value,
            alternatives=[] if target is None else [a for a in target.alternatives if a != target.object_type],
            substitution=sub, bindings={n: g.value for n, g in got.items() if g.known}, exclude=exclude,
        )

    @staticmethod
    def _bindings(done_steps: Sequence[PlanStep | str], view: MapView) -> tuple[dict[str, str],
                                                                                dict[str, Substitution]]:
        """Role → handle groundings recorded by the done steps (classes and plain strings carry none),
        and the substitutions behind them, so every later step that uses a stand-in still says so."""
        bound: dict[str, str] = {}
        subs: dict[str, Substitution] = {}
        for s in done_steps:
            if isinstance(s, PlanStep):
                for role, value in s.bindings.items():
                    if (is_handle(value) or view.get(value) is not None) and role not in bound:
                        bound[role] = value
                        if s.substitution is not None and s.substitution.used == value:
                            subs[role] = s.substitution
        return bound, subs


def unit_object(steps: Sequence[Proto], roles: dict[str, Role]) -> str | None:
    """The object role a unit's steps carry (its first object target), or None (a switch only)."""
    return next((p.target for p in steps if p.target is not None and roles[p.target].kind == "object"), None)


def _already_placed(unit: Sequence[Proto], obj: str, view: MapView, bound: dict[str, str],
                    roles: dict[str, Role]) -> list[str]:
    """The seen objects of role ``obj``'s classes already in the place the unit puts it.

    An optional unit tidies what is still lying around: the pencil already in
    the box is not taken out and put back. (A mandatory unit may reuse it: one
    of "two candles" already on the table still counts.)
    """
    place = next((bound[p.receptacle] for p in reversed(unit) if p.action == "put" and p.receptacle in bound), None)
    if place is None:
        return []
    return [o.handle for c in roles[obj].classes for o in view.of_type(c) if o.receptacle == place]


def _text(action: str, target: Grounding | None, rec: Grounding | None) -> str:
    """The step sentence in the paper's style ("Put the Apple on the DiningTable")."""
    t = target.object_type if target else ""
    r = rec.object_type if rec else ""
    if action == "navigate":
        return f"Go to the {t}"
    if action == "pickup":
        return f"Pick up the {t}"
    if action == "put":
        cat = default_catalog()
        prep = "in" if r in cat and cat.get(r).contain == "in" else "on"
        return f"Put the {t} {prep} the {r}"
    if action in ("heat", "cool", "clean"):
        return f"{action.capitalize()} the {t}"
    words = {"open": "Open", "close": "Close", "toggle_on": "Turn on", "toggle_off": "Turn off", "slice": "Slice"}
    return f"{words[action]} the {t}"
