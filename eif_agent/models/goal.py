"""The parsed goal: ALFRED's task template, widened just enough for the benchmark's harder tasks.

ALFRED (and the paper's checker, paper-code-spec §2.3) describe a task by a
``task_type`` and ``pddl_params``: ``object_target``, ``parent_target``,
``mrecep_target``, ``toggle_target``, ``object_sliced``. :class:`Goal`
keeps those names so a parse can be scored against the benchmark field by
field, and adds what a planner needs to act on it:

- ``*_candidates``: every class the words may mean, best first ("table" →
  DiningTable, CoffeeTable, SideTable; "a drink" → Mug, Cup, Bottle, …).
  The ``*_target`` field is always the first candidate.
- ``treatments``: the ordered state changes (clean, heat, cool), so "clean
  and then chill a vegetable" is one goal, not a type we lack.
- ``slice_after_place`` / ``toggle_when``: where slicing and switching a
  lamp sit relative to placing (ALFRED slices first and toggles while
  holding; the hard tasks also place-then-slice and place-then-toggle).
- ``object_from``: the closed receptacle a kind-of-thing object is to be
  taken out of ("an item from the fridge"): any food seen on the counter
  is not what was asked for.
- ``subgoals``: a sequence of concrete goals (two objects to place, the
  expansion of "make breakfast"). A goal with subgoals is done when each
  subgoal is; its own target fields mirror the first subgoal.
- ``optional``: a subgoal done only if an object for it is already on the
  map when its turn comes ("put the small things lying around into a box":
  every loose item seen goes in, but the agent does not search the house
  for a third). Optional subgoals come last, so skipping one ends the task.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, Field, model_validator

TaskType = Literal[
    "pick_and_place_simple",
    "pick_two_obj_and_place",
    "pick_and_place_with_movable_recep",
    "pick_clean_then_place_in_recep",
    "pick_heat_then_place_in_recep",
    "pick_cool_then_place_in_recep",
    "look_at_obj_in_light",
    "abstract",
]
ALFRED_TYPES: tuple[str, ...] = TaskType.__args__[:-1]  # type: ignore[attr-defined]
Treatment = Literal["clean", "heat", "cool"]
TREATMENT_TYPES: dict[str, str] = {
    "clean": "pick_clean_then_place_in_recep",
    "heat": "pick_heat_then_place_in_recep",
    "cool": "pick_cool_then_place_in_recep",
}


class Goal(BaseModel):
    """One parsed instruction (or one concrete part of it). See the module docstring."""

    instruction: str = ""
    task_type: TaskType = "abstract"
    object_target: str | None = None
    object_candidates: list[str] = Field(default_factory=list)
    parent_target: str | None = None
    parent_candidates: list[str] = Field(default_factory=list)
    mrecep_target: str | None = None
    object_from: list[str] = Field(default_factory=list)
    toggle_target: str | None = None
    toggle_candidates: list[str] = Field(default_factory=list)
    sliced: bool = False
    slice_after_place: bool = False
    treatments: list[Treatment] = Field(default_factory=list)
    toggle_when: Literal["holding", "after", "before"] | None = None
    subgoals: list[Goal] = Field(default_factory=list)
    optional: bool = False
    source: Literal["rules", "embedding", "affordance", "commonsense", "none"] = "rules"
    commonsense_key: str | None = None
    score: float | None = None  # cosine of the commonsense match, when one was used

    @model_validator(mode="after")
    def _targets_lead_candidates(self) -> Goal:
        """Keep ``x_target`` == ``x_candidates[0]`` whichever of the two the caller filled."""
        for target, cands in (("object_target", "object_candidates"), ("parent_target", "parent_candidates"),
                              ("toggle_target", "toggle_candidates")):
            t, c = getattr(self, target), getattr(self, cands)
            if t and (not c or c[0] != t):
                setattr(self, cands, [t, *(x for x in c if x != t)])
            elif not t and c:
                setattr(self, target, c[0])
        return self

    def units(self) -> list[Goal]:
        """The concrete goals to achieve in order: the subgoals (flattened), or this goal itself."""
        if not self.subgoals:
            return [self]
        return [u for g in self.subgoals for u in g.units()]

    def object_classes(self) -> list[str]:
        """Every object class any unit may use (candidates included), first-mention order."""
        return list(dict.fromkeys(c for u in self.units() for c in u.object_candidates))

    def parent_classes(self) -> list[str]:
        return list(dict.fromkeys(c for u in self.units() for c in u.parent_candidates))

    def is_empty(self) -> bool:
        """Nothing to do: no unit names an object or a thing to switch on."""
        return not any(u.object_candidates or u.toggle_candidates for u in self.units())


def classify(goal: Goal) -> str:
    """The ALFRED type a concrete goal fits, or ``"abstract"`` when it fits none.

    A composite (two treatments, a treatment plus a movable receptacle,
    place-then-slice, place-then-toggle) or a goal with nothing to pick up is
    abstract: the planner still plans it, the label just says no ALFRED
    template covers it.
    """
    if goal.subgoals:
        units = goal.units()
        simple = all(u.task_type == "pick_and_place_simple" for u in units)
        return "pick_two_obj_and_place" if len(units) == 2 and simple else "abstract"
    if not goal.object_candidates:
        return "abstract"
    if goal.toggle_when == "holding" and not goal.treatments and not goal.mrecep_target:
        return "look_at_obj_in_light"
    if goal.toggle_when in ("after", "before") or goal.slice_after_place:
        return "abstract"
    if len(goal.treatments) == 1 and not goal.mrecep_target:
        return TREATMENT_TYPES[goal.treatments[0]]
    if goal.treatments:
        return "abstract"
    if goal.mrecep_target:
        return "pick_and_place_with_movable_recep"
    return "pick_and_place_simple"
