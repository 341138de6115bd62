"""What both baselines share: plans of atomic ALFRED-style steps, their grounding, and their execution.

LLM-Planner writes a whole plan in the grammar ``Navigation fridge,
OpenObject fridge, PutObject apple fridge`` (thor-alfred-spec §4.2.2); FILM's
subgoal templates are lists of (category, interaction) pairs (§4.1.2). Both
are lists of :class:`Atomic` steps here, one simulator interaction (or one
walk) each, so one grounding function and one controller adaptation serve
both.

Grounding (:func:`ground_step`) is deliberately minimal: the baselines plan
with class names and have none of our planner's substitution or common
sense. It only does the bookkeeping any executor needs:

- a ``put`` carries whatever the agent holds, into the nearest seen
  receptacle of the class (a handle, so the controller knows it is open);
- a pickup of a class *fetches back* the instance the agent itself put into an
  appliance earlier in the task (the potato it put in the microwave), and
  *skips* the instances it has already delivered to the place the plan puts
  that class last (the first apple of "put two apples on the table"), unless
  the class is a tool the plan slices with (a knife put down between two slicings).
  The skipped handles travel in ``PlanStep.exclude`` so the controller does
  not walk back to them either.

:class:`AtomicController` is our :class:`OfflineController` told that each
step is one interaction: a step whose state already holds (open what is
open, close what is closed, pick up what is held) completes at once, and an
open/close/toggle that keeps failing is passed after
:data:`~eif_agent.models.offline_controller.STATE_RETRIES` tries, as our
controller does inside its own sub-plans. An interaction that fails within
reach is retried once after walking to the object's interaction pose
(which faces it): FILM's steps have no "go to" of their own, and an object
within 1.4 m may still be out of the frame.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from eif_agent.envs.house.catalog import default_catalog
from eif_agent.models.base import (
    Action,
    KnownObjectView,
    MapView,
    PlanStep,
    StepAction,
    handle_class,
    is_handle,
)
from eif_agent.models.grounding import Role, type_of
from eif_agent.models.offline_controller import OfflineController, subplan
from eif_agent.models.offline_planner import Proto

#: The LLM-Planner grammar's action words → our step actions (thor-alfred-spec §4.2.2).
GRAMMAR: dict[str, StepAction] = {
    "Navigation": "navigate", "OpenObject": "open", "CloseObject": "close", "PickupObject": "pickup",
    "PutObject": "put", "ToggleObjectOn": "toggle_on", "ToggleObjectOff": "toggle_off", "SliceObject": "slice",
}
WORD: dict[str, str] = {v: k for k, v in GRAMMAR.items()}
#: Receptacles a put is wrapped in Open/Close for (FILM's list; Box is left out, §4.1.2).
WRAP_OPEN = frozenset({"Fridge", "Cabinet", "Microwave", "Drawer", "Safe"})


@dataclass(frozen=True)
class Atomic:
    """One plan step of a baseline: an action on a class (``put``: the carried class and the receptacle).

    ``alternatives`` are classes that would do as well (FILM merges DeskLamp
    into FloorLamp); ``obj`` may be ``""`` for a put whose carried object the
    model did not name.
    """

    action: StepAction
    obj: str
    recep: str | None = None
    alternatives: tuple[str, ...] = ()

    def text(self) -> str:
        """The step in LLM-Planner's grammar: ``PutObject apple fridge`` (class names lower-cased)."""
        args = [a.lower() for a in (self.obj, self.recep) if a]
        return " ".join([WORD[self.action], *args])


def wrap_put(obj: str, recep: str) -> list[Atomic]:
    """``PutObject`` into ``recep``, inside Open/Close when it is a closed container (:data:`WRAP_OPEN`)."""
    put = Atomic("put", obj, recep)
    return [Atomic("open", recep), put, Atomic("close", recep)] if recep in WRAP_OPEN else [put]


def treatment(kind: str, obj: str, appliance: str) -> list[Atomic]:
    """Heat / cool / clean spelled out in atomic steps (ALFRED's expansions, thor-alfred-spec §1.4)."""
    if kind == "heat":
        return [*wrap_put(obj, appliance), Atomic("toggle_on", appliance), Atomic("toggle_off", appliance),
                Atomic("open", appliance), Atomic("pickup", obj), Atomic("close", appliance)]
    if kind == "cool":
        return [*wrap_put(obj, appliance), Atomic("open", appliance), Atomic("pickup", obj), Atomic("close", appliance)]
    return [Atomic("put", obj, appliance), Atomic("toggle_on", "Faucet"), Atomic("toggle_off", "Faucet"),
            Atomic("pickup", obj)]


def from_protos(protos: Sequence[Proto], roles: dict[str, Role], choose: Callable[[Role], str]) -> list[Atomic]:
    """Our planner's step prototypes (:func:`~eif_agent.models.offline_planner.expand`) as atomic steps.

    ``choose`` names the one class each role is planned with (no
    alternatives: a language model writes one name). Heat/cool/clean and puts
    into closed containers become their atomic sequences.
    """
    name = {r: choose(role) for r, role in roles.items()}
    out: list[Atomic] = []
    for p in protos:
        t = name[p.target] if p.target else ""
        r = name[p.receptacle] if p.receptacle else None
        if p.action == "navigate":
            out.append(Atomic("navigate", t or str(r)))
        elif p.action == "put" and r:
            out += wrap_put(t, r)
        elif p.action in ("heat", "cool", "clean") and r:
            out += treatment(p.action, t, r)
        else:
            out.append(Atomic(p.action, t, r))
    return out


def _tools(plan: Sequence[Atomic]) -> set[str]:
    """Classes the plan slices with: a knife is put down between two slicings, never delivered."""
    held: str | None = None
    tools: set[str] = set()
    for a in plan:
        if a.action == "pickup":
            held = a.obj
        elif a.action == "put":
            held = None
        elif a.action == "slice" and held:
            tools.add(held)
    return tools


def _placements(plan: Sequence[Atomic], k: int, done_steps: Sequence[PlanStep],
                view: MapView) -> tuple[set[str], dict[str, str]]:
    """(handles delivered to their final place, handles to fetch back → the receptacle they are in).

    A tool is fetched back, never delivered: "slice the apple and the tomato" puts the knife on
    the counter twice, and taking the first put for a delivery hid the only knife from the
    second slicing (LLM-Planner searched the house for another one, short_dev 29).
    """
    want = plan[k].obj
    later = set() if want in _tools(plan) else {a.recep for a in plan[k + 1:] if a.action == "put" and a.obj == want}
    delivered: set[str] = set()
    fetch: dict[str, str] = {}
    for s in done_steps:
        if s.action != "put" or not is_handle(s.target) or not s.receptacle:
            continue
        handle, rec = str(s.target), handle_class(s.receptacle)
        if type_of(handle, view) != want:
            continue
        if rec in later:
            delivered.add(handle)
            fetch.pop(handle, None)
        else:
            fetch[handle] = rec
    return delivered, fetch


def ground_step(plan: Sequence[Atomic], k: int, done_steps: Sequence[PlanStep], view: MapView) -> PlanStep:
    """Step ``k`` (0-based) of ``plan`` as a :class:`PlanStep` (see module docstring); past the end: done."""
    if k >= len(plan):
        return PlanStep(index=k + 1, text="Task completed.", action="done", done=True)
    a = plan[k]
    if a.action == "put":
        recs = view.of_type(a.recep or "", view.unusable)
        return PlanStep(index=k + 1, text=a.text(), action="put", target=view.held or a.obj or None,
                        receptacle=recs[0].handle if recs else a.recep)
    delivered, fetch = _placements(plan, k, done_steps, view)
    classes = (a.obj, *a.alternatives)
    seen: list[KnownObjectView] = [o for c in classes for o in view.of_type(c, view.unusable)
                                   if o.handle not in delivered]
    back = [o for o in seen if o.handle in fetch]
    target, receptacle = a.obj, a.recep
    if back or seen:
        target = (back or seen)[0].handle
    elif fetch and a.action in ("pickup", "navigate"):
        target = next(iter(fetch))  # out of the map's sight inside the appliance: act where it was put
    if target in fetch:
        receptacle = fetch[target]
    return PlanStep(index=k + 1, text=a.text(), action=a.action, target=target, receptacle=receptacle,
                    alternatives=list(a.alternatives), exclude=sorted(delivered))


class AtomicController(OfflineController):
    """:class:`OfflineController` for plans of one-interaction steps (see module docstring)."""

    def _decide(self, step: PlanStep, frontiers: Sequence[Any], map_view: MapView) -> Action:
        if step.done or step.action == "done":
            return super()._decide(step, frontiers, map_view)
        # idempotent: the parent's call changes nothing more; the parent also re-faces an object
        # whose interaction just failed (OfflineController._decide)
        self._advance(step, map_view)
        if self._index >= len(subplan(step, map_view)):
            return Action(kind="done", completes_step=True,
                          reason=f"{step.text} keeps failing; it is probably already so, moving on")
        why = self._already(step, map_view)
        if why:
            return Action(kind="done", completes_step=True, reason=why)
        return super()._decide(step, frontiers, map_view)

    def _already(self, step: PlanStep, view: MapView) -> str | None:
        """Why the step's effect already holds by the agent's own bookkeeping, or None."""
        if step.action == "pickup" and view.held:
            held = type_of(view.held, view)
            if view.held == step.target or held in (handle_class(step.target or ""), *step.alternatives):
                return f"already holding {view.held}"
        if step.action in ("open", "close"):
            obj = self._resolve(step.target, view, step)
            if obj is None:
                return None
            is_open = self._open.get(obj.handle, obj.is_open)
            if step.action == "open" and (is_open or obj.handle in view.opened):
                return f"{obj.handle} is already open"
            if step.action == "close" and is_open is False:
                return f"{obj.handle} is already closed"
        return None


def catalog_name(words: str) -> str | None:
    """A model's object word(s) in the catalog's spelling (``dining table`` → ``DiningTable``), or None."""
    cat = default_catalog()
    key = words.replace(" ", "").replace("_", "").strip()
    return cat.canonical(key) if key and key in cat else None
