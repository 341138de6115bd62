"""Goal conditions of the 22 EIF task types, under the paper's rules and under correct ones.

An episode is scored from its *final* state: ``check_goals`` counts how many of
the task type's conditions hold (``met``) out of how many there are (``total``,
the paper's ``ts``); success is all of them. Two rule sets share one list of
conditions per task type, so GC numbers stay comparable and every difference
comes from what a condition *means*:

``rules="paper"`` reproduces ``check_task``/``check_complex_task`` of the
paper's code (Gary3410/eif_unknown ``utils/thor_env_code_v2.py``,
../shared/docs/paper-code-spec.md §2.3), quirks included: an object "of X" is
any object whose **objectId contains X** ("Pot" matches Potato, "Knife"
ButterKnife, "Apple" its slices); a comma list is split and an empty name
matches every object; abstract task types widen the object pools with
hard-coded substitutes; and "cleaned/heated/cooled" means *ever inside* a
SinkBasin/Microwave/Fridge (``FinalState.ever_in``), no faucet or switch needed.

``rules="correct"`` (the default) keeps the conditions but matches by
**objectType** (case-insensitive, catalog aliases, "Sink" also meaning its
SinkBasin and "Bathtub" its BathtubBasin), reads the *physical* cleaned/heated/
cooled sets (a slice inherits its whole object's), matches ``<Obj>Sliced``
types when the episode asks for a sliced object, and uses no substitute pools
except the drink containers of ``get_a_drink_and_put_in_recep``.

Both rule sets count the classes of ``object_accepted`` (a field of our generated
episodes, absent from the benchmark's) as target objects too, wherever a condition
takes any one target. Both rule sets: "in R" is direct containment (the objectId is in one of R's
``receptacleObjectIds``), an empty target name matches every object with the
property, order of actions and visibility are not checked (a final state
cannot show them). docs/goals.md has the full table with both readings.

======================================================  ==  ===================================================
task type                                               ts  conditions, in order
======================================================  ==  ===================================================
pick_and_place_simple                                    1  object in parent
pick_two_obj_and_place                                   2  object 1 in parent; object 2 in parent
pick_and_place_with_movable_recep                        3  object in mrecep; mrecep in parent; both stacked
pick_clean_then_place_in_recep                           3  in parent; cleaned; one object both
pick_heat_then_place_in_recep                            3  in parent; heated; one object both
pick_cool_then_place_in_recep                            3  in parent; cooled; one object both
look_at_obj_in_light                                     2  object held; toggle on
(any easy type with object_sliced)                      +1  object sliced (+2 for pick_two)
get_a_drink_and_put_in_recep                             3  in parent; drink; drink in parent
pick_and_place_hard                                      1  object in parent
box_obj_in_recep                                         1  object in parent
pick_slice_heat_then_place_in_recep                      4  in parent; sliced; heated; one slice all three
pick_place_obj_in_recep_then_slice                       3  in parent; sliced; a slice in parent
pick_place_then_toggle_obj                               2  object in parent; toggle on
toggle_obj_then_pick_place_obj                           2  object in parent; toggle on
pick_clean_heat_then_place_in_recep                      4  in parent; cleaned; heated; one object all three
open_recep_then_pick_obj                                 1  object in parent
pick_clean_obj_in_light                                  3  toggle on; in parent (correct: held); cleaned
pick_wash_obj_then_place_in_recep_with_movable_recep     2  object in mrecep; object or mrecep cleaned
pick_clean_slice_obj_and_place                           4  cleaned; sliced; in parent; cleaned one in parent
pick_obj_then_open_recep_and_place                       1  object in parent
pick_clean_and_cool_obj                                  3  cleaned; cooled; one object both
pick_clean_heat_obj_with_movable_recep                   3  object in mrecep; cleaned; heated
======================================================  ==  ===================================================
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from collections.abc import Set as AbstractSet
from dataclasses import dataclass, field
from functools import lru_cache
from typing import TYPE_CHECKING, Any, Literal

from eif_agent.envs.house.catalog import default_catalog
from eif_agent.envs.house.episodes import PddlParams
from eif_agent.errors import InvalidArgumentError

if TYPE_CHECKING:
    from eif_agent.envs.house.env import HouseEnv

Rules = Literal["correct", "paper"]
Meta = Mapping[str, Any]  # one AI2-THOR object metadata dict

EASY_TASK_TYPES = (
    "pick_and_place_simple", "pick_two_obj_and_place", "pick_and_place_with_movable_recep",
    "pick_clean_then_place_in_recep", "pick_heat_then_place_in_recep", "pick_cool_then_place_in_recep",
    "look_at_obj_in_light",
)
HARD_TASK_TYPES = (
    "get_a_drink_and_put_in_recep", "pick_and_place_hard", "box_obj_in_recep",
    "pick_slice_heat_then_place_in_recep", "pick_place_obj_in_recep_then_slice",
    "pick_place_then_toggle_obj", "toggle_obj_then_pick_place_obj", "pick_clean_heat_then_place_in_recep",
    "open_recep_then_pick_obj", "pick_clean_obj_in_light",
    "pick_wash_obj_then_place_in_recep_with_movable_recep", "pick_clean_slice_obj_and_place",
    "pick_obj_then_open_recep_and_place", "pick_clean_and_cool_obj", "pick_clean_heat_obj_with_movable_recep",
)
TASK_TYPES = EASY_TASK_TYPES + HARD_TASK_TYPES

#: The paper's "common beverages": an objectId containing one of these (lower-cased) is a drink.
PAPER_DRINK_WORDS = ("winebottle", "water", "coffee", "cup", "mug", "bottle", "bowl")
#: What one drinks from: these count as the drink in ``get_a_drink_and_put_in_recep`` (correct
#: rules) besides the episode's own target, when it can hold liquid. Bowls, pots and kettles do not.
DRINK_CONTAINERS = ("Cup", "Mug", "Bottle", "WineBottle")
#: A receptacle name that also means the basin part things are actually put in.
BASIN_ALIASES = {"sink": ("Sink", "SinkBasin"), "bathtub": ("Bathtub", "BathtubBasin")}
#: Where the paper's wrapper looks to decide cleaned / heated / cooled.
PAPER_STATE_RECEPTACLES = {"cleaned": "SinkBasin", "heated": "Microwave", "cooled": "Fridge"}

_OBJ, _RECEP, _TOGGLE = "pickupable", "receptacle", "toggleable"


# ---------------------------------------------------------------------------- inputs, outputs
@dataclass(frozen=True)
class FinalState:
    """What the goal checkers read, independent of the backend.

    ``objects`` are AI2-THOR metadata dicts (objectId, objectType, pickupable,
    receptacle, toggleable, receptacleObjectIds, parentReceptacles, isToggled,
    isSliced, isBroken, isFilledWithLiquid, canFillWithLiquid, sliceable);
    ``inventory`` the held objectIds; ``cleaned``/``heated``/``cooled`` the
    simulator's physical composite-effect sets; ``ever_in`` maps an objectId to
    the receptacle types among SinkBasin/Microwave/Fridge it was ever inside
    (the paper's lax state tracking). Lists and sets are accepted and frozen.
    """

    objects: Sequence[Meta]
    inventory: Sequence[str] = ()
    cleaned: AbstractSet[str] = frozenset()
    heated: AbstractSet[str] = frozenset()
    cooled: AbstractSet[str] = frozenset()
    ever_in: Mapping[str, AbstractSet[str]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        # frozen: hand-built states may pass lists and sets; store immutable copies
        object.__setattr__(self, "objects", tuple(self.objects))
        object.__setattr__(self, "inventory", tuple(self.inventory))
        for name in ("cleaned", "heated", "cooled"):
            object.__setattr__(self, name, frozenset(getattr(self, name)))
        object.__setattr__(self, "ever_in", {k: frozenset(v) for k, v in self.ever_in.items()})

    @classmethod
    def from_env(cls, env: HouseEnv) -> FinalState:
        """The embedded simulator's ground truth now (no step is taken, so T is unchanged)."""
        world = env.world
        # The env's own metadata snapshot, the same dicts an observation carries (minus the
        # per-pose visible/distance fields, which no condition reads).
        meta = [dict(m) for m in env._static_metadata()]
        return cls(
            objects=meta,
            inventory=[world.held] if world.held else [],
            cleaned=world.cleaned,
            heated=world.heated,
            cooled=world.cooled,
            ever_in=world.ever_in,
        )


@dataclass(frozen=True)
class Condition:
    """One goal condition and whether the final state satisfies it."""

    name: str
    met: bool


@dataclass(frozen=True)
class GoalResult:
    """The conditions of one episode; ``met``/``total`` are the paper's ``s``/``ts``."""

    task_type: str
    rules: Rules
    conditions: tuple[Condition, ...]

    @property
    def met(self) -> int:
        return sum(c.met for c in self.conditions)

    @property
    def total(self) -> int:
        return len(self.conditions)

    @property
    def success(self) -> bool:
        """All conditions hold; a task with no conditions is never a success."""
        return self.total > 0 and self.met == self.total

    def to_dict(self) -> dict[str, Any]:
        return {
            "task_type": self.task_type,
            "rules": self.rules,
            "success": self.success,
            "met": self.met,
            "total": self.total,
            "conditions": [{"name": c.name, "met": c.met} for c in self.conditions],
        }


# ---------------------------------------------------------------------------- matching helpers
def _oid(obj: Meta) -> str:
    return str(obj["objectId"])


def _contents(recep: Meta) -> Sequence[str]:
    return recep.get("receptacleObjectIds") or ()


def _placed(pool: Iterable[Meta], receptacles: Sequence[Meta]) -> list[Meta]:
    """The pool's objects directly inside one of ``receptacles``."""
    return [o for o in pool if any(_oid(o) in _contents(r) for r in receptacles)]


def _source_id(slice_id: str) -> str:
    """The whole object a slice came from: its id minus the last ``|`` segment."""
    return slice_id.rsplit("|", 1)[0]


@lru_cache(maxsize=1)
def _slice_types() -> frozenset[str]:
    """Lower-case objectTypes that are pieces of a sliced object (AppleSliced, EggCracked, ...)."""
    return frozenset(s.slice_type.lower() for s in default_catalog() if s.slice_type)


def _is_slice(obj: Meta) -> bool:
    otype = str(obj.get("objectType", "")).lower()
    return otype in _slice_types() or otype.endswith("sliced")


def _canonical(name: str) -> str:
    name = "".join(name.split())
    catalog = default_catalog()
    return catalog.canonical(name) if name in catalog else name


def _slice_type_of(otype: str) -> str:
    catalog = default_catalog()
    spec = catalog.get(otype) if otype in catalog else None
    return spec.slice_type if spec is not None and spec.slice_type else f"{otype}Sliced"


def class_names(names: str, *, sliced: bool = False) -> frozenset[str] | None:
    """Lower-case objectTypes a pddl string names under the correct rules; None = every type.

    "Sink" also names SinkBasin (things go into the basin), "Bathtub" BathtubBasin;
    with ``sliced`` each type becomes its slice type (Apple -> AppleSliced, Egg -> EggCracked).
    """
    parts = [_canonical(n) for n in names.split(",") if n.strip()]
    if not parts:
        return _slice_types() if sliced else None
    types = {t for p in parts for t in BASIN_ALIASES.get(p.lower(), (p,))}
    if sliced:
        types = {_slice_type_of(t) for t in types}
    return frozenset(t.lower() for t in types)


# ---------------------------------------------------------------------------- the two rule sets
class _RuleSet:
    """The questions every condition asks; each rule set answers them its own way."""

    name: Rules

    def __init__(self, state: FinalState) -> None:
        self.state = state

    def objects(self, names: str, prop: str, *, sliced: bool = False) -> list[Meta]:
        raise NotImplementedError

    def widen(self, pool: list[Meta], extra: Sequence[str], prop: str) -> list[Meta]:
        """The paper adds hard-coded substitute classes to some pools; correct rules do not."""
        return pool

    def has(self, effect: str, obj: Meta) -> bool:
        """Whether ``obj`` counts as ``effect`` ("cleaned", "heated" or "cooled")."""
        raise NotImplementedError

    def sliced_count(self, pool: Sequence[Meta], placed_ids: Sequence[str]) -> int:
        """How far the easy types' extra "object sliced" condition is met (0, 1, 2, ...)."""
        raise NotImplementedError

    # shared shorthands
    def targets(self, p: PddlParams) -> list[Meta]:
        """Every object that counts as "the target": ``object_target``, plus ``object_accepted``."""
        return self.objects(p.target_names, _OBJ, sliced=p.object_sliced)

    def parents(self, p: PddlParams) -> list[Meta]:
        return self.objects(p.parent_target, _RECEP)

    def toggle_on(self, p: PddlParams) -> bool:
        return any(t.get("isToggled") for t in self.objects(p.toggle_target, _TOGGLE))

    def held(self) -> str | None:
        return self.state.inventory[0] if self.state.inventory else None


class _PaperRules(_RuleSet):
    """The paper's code, read literally (see the module docstring)."""

    name: Rules = "paper"

    def objects(self, names: str, prop: str, *, sliced: bool = False) -> list[Meta]:
        # `sliced` is ignored: the paper never changes the target name (its substring test
        # already matches slices, whose ids start with the whole object's id).
        wanted = [n.strip() for n in names.split(",")] if "," in names else [names]
        return [o for o in self.state.objects for n in wanted if n in _oid(o) and o.get(prop)]

    def widen(self, pool: list[Meta], extra: Sequence[str], prop: str) -> list[Meta]:
        return pool + [o for name in extra for o in self.objects(name, prop)]

    def has(self, effect: str, obj: Meta) -> bool:
        return PAPER_STATE_RECEPTACLES[effect] in self.state.ever_in.get(_oid(obj), ())

    def sliced_count(self, pool: Sequence[Meta], placed_ids: Sequence[str]) -> int:
        # `obj_id.split("|")[0] in str(obj_in_place)`: a sliced target whose type name
        # appears anywhere in the placed ids (so any Apple piece in place will do)
        text = str(list(placed_ids))
        return sum(1 for o in pool if o.get("isSliced") and _oid(o).split("|")[0] in text)

    def broken_or_sliced(self, obj: Meta) -> bool:
        """The hard types' "sliced": isSliced or isBroken (a sliced egg reports isBroken)."""
        return bool(obj.get("isSliced") or obj.get("isBroken"))


class _CorrectRules(_RuleSet):
    """Class matching, physical effects, slices where asked for."""

    name: Rules = "correct"

    def objects(self, names: str, prop: str, *, sliced: bool = False) -> list[Meta]:
        types = class_names(names, sliced=sliced)
        return [o for o in self.state.objects
                if o.get(prop) and (types is None or str(o.get("objectType", "")).lower() in types)]

    def has(self, effect: str, obj: Meta) -> bool:
        done: AbstractSet[str] = getattr(self.state, effect)
        return _oid(obj) in done or (_is_slice(obj) and _source_id(_oid(obj)) in done)

    def sliced_count(self, pool: Sequence[Meta], placed_ids: Sequence[str]) -> int:
        # the pool already holds the slices (the target became <Obj>Sliced): they exist
        return len(pool)

    def whole_and_slices(self, p: PddlParams) -> tuple[list[Meta], list[Meta]]:
        return self.objects(p.object_target, _OBJ), self.objects(p.object_target, _OBJ, sliced=True)

    def any_sliced(self, wholes: Sequence[Meta], slices: Sequence[Meta]) -> bool:
        return bool(slices) or any(w.get("isSliced") or (w.get("isBroken") and w.get("sliceable"))
                                   for w in wholes)


# ---------------------------------------------------------------------------- shared conditions
Check = Callable[[Any, PddlParams], list[Condition]]


def _cond(name: str, met: object) -> Condition:
    return Condition(name, bool(met))


def _sliced_extra(r: _RuleSet, p: PddlParams, pool: Sequence[Meta], placed_ids: Sequence[str],
                  n: int = 1) -> list[Condition]:
    """The easy types' extra condition(s) when ``object_sliced`` (ALFRED's +1, pick_two's +2)."""
    if not p.object_sliced:
        return []
    count = r.sliced_count(pool, placed_ids)
    return [_cond("object sliced" if n == 1 else f"object {i + 1} sliced", count > i) for i in range(n)]


def _pick_and_place_simple(r: _RuleSet, p: PddlParams) -> list[Condition]:
    placed = _placed(r.targets(p), r.parents(p))
    return [_cond("object in parent", placed), *_sliced_extra(r, p, r.targets(p), [_oid(o) for o in placed])]


def _pick_two(r: _RuleSet, p: PddlParams) -> list[Condition]:
    """Two named types: one condition each. One type: how many sit in the fullest parent (max 2)."""
    parents = r.parents(p)
    names = [n.strip() for n in p.object_target.split(",")]
    if r.name == "correct":
        names = list(dict.fromkeys(n for n in names if n))  # "Egg, Egg" is one type
    if "," in p.object_target and len(names) >= 2:
        pools = [r.objects(n, _OBJ, sliced=p.object_sliced) for n in names[:2]]
        placed = [_placed(pool, parents) for pool in pools]
        conds = [_cond(f"object {i + 1} in parent", placed[i]) for i in range(2)]
        if p.object_sliced:
            conds += [_cond(f"object {i + 1} sliced", r.sliced_count(pools[i], [_oid(o) for o in placed[i]]))
                      for i in range(2)]
        return conds
    pool = r.objects(p.object_target.strip() if r.name == "paper" else ",".join(names), _OBJ,
                     sliced=p.object_sliced)
    most = max((sum(_oid(o) in _contents(rec) for o in pool) for rec in parents), default=0)
    conds = [_cond(f"object {i + 1} in parent", most > i) for i in range(2)]
    return conds + _sliced_extra(r, p, pool, [_oid(o) for o in _placed(pool, parents)], n=2)


def _movable_recep(r: _RuleSet, p: PddlParams) -> list[Condition]:
    pool, parents, movables = r.targets(p), r.parents(p), r.objects(p.mrecep_target, _OBJ)
    in_mrecep = _placed(pool, movables)
    stacked = any(
        any(_oid(o) in _contents(m) for o in pool) and any(_oid(rec) in (m.get("parentReceptacles") or ())
                                                          for rec in parents)
        for m in movables if m.get("parentReceptacles") is not None and m.get("receptacleObjectIds") is not None
    )
    return [_cond("object in mrecep", in_mrecep), _cond("mrecep in parent", _placed(movables, parents)),
            _cond("object in mrecep in parent", stacked),
            *_sliced_extra(r, p, pool, [_oid(o) for o in in_mrecep])]


def _place_after(effect: str) -> Check:
    """pick_{clean,heat,cool}_then_place_in_recep: placed, affected, and one object both."""

    def check(r: _RuleSet, p: PddlParams) -> list[Condition]:
        pool = r.targets(p)
        placed = _placed(pool, r.parents(p))
        return [_cond("object in parent", placed), _cond(f"object {effect}", any(r.has(effect, o) for o in pool)),
                _cond(f"{effect} object in parent", any(r.has(effect, o) for o in placed)),
                *_sliced_extra(r, p, pool, [_oid(o) for o in placed])]

    return check


def _look_at_in_light(r: _RuleSet, p: PddlParams) -> list[Condition]:
    """Holding the object with the lamp on; neither rule set checks that the lamp is in view."""
    pool, held = r.targets(p), r.held()
    return [_cond("object held", held is not None and held in {_oid(o) for o in pool}),
            _cond("toggle on", r.toggle_on(p)), *_sliced_extra(r, p, pool, [held] if held else [])]


def _place_widened(extra: Sequence[str], *, toggle: bool = False) -> Check:
    """A target (or, under the paper, a substitute in ``extra``) in a parent; maybe a toggle on."""

    def check(r: _RuleSet, p: PddlParams) -> list[Condition]:
        pool = r.widen(r.targets(p), extra, _OBJ)
        conds = [_cond("object in parent", _placed(pool, r.parents(p)))]
        return [*conds, _cond("toggle on", r.toggle_on(p))] if toggle else conds

    return check


def _clean_heat_place(r: _RuleSet, p: PddlParams) -> list[Condition]:
    pool = r.widen(r.targets(p), ("Spoon", "Fork"), _OBJ)
    placed = _placed(pool, r.parents(p))
    return [_cond("object in parent", placed), _cond("object cleaned", any(r.has("cleaned", o) for o in pool)),
            _cond("object heated", any(r.has("heated", o) for o in pool)),
            _cond("cleaned heated object in parent",
                  any(r.has("cleaned", o) and r.has("heated", o) for o in placed))]


def _wash_with_movable(r: _RuleSet, p: PddlParams) -> list[Condition]:
    """The paper never checks the mrecep's placement in the parent; neither rule set adds it."""
    pool = r.widen(r.targets(p), ("Spoon", "Fork"), _OBJ)
    movables = r.widen(r.objects(p.mrecep_target, _OBJ), ("Bowl", "Plate"), _OBJ)
    return [_cond("object in mrecep", _placed(pool, movables)),
            _cond("object or mrecep cleaned", any(r.has("cleaned", o) for o in [*pool, *movables]))]


def _clean_and_cool(r: _RuleSet, p: PddlParams) -> list[Condition]:
    pool = r.targets(p)
    return [_cond("object cleaned", any(r.has("cleaned", o) for o in pool)),
            _cond("object cooled", any(r.has("cooled", o) for o in pool)),
            _cond("cleaned object cooled", any(r.has("cleaned", o) and r.has("cooled", o) for o in pool))]


def _clean_heat_with_movable(r: _RuleSet, p: PddlParams) -> list[Condition]:
    """No "same object" condition and no placement check: the paper's three, kept."""
    pool = r.widen(r.targets(p), ("Egg", "Tomato", "Potato", "Lettuce"), _OBJ)
    movables = r.widen(r.objects(p.mrecep_target, _RECEP), ("Plate", "Bowl"), _OBJ)
    return [_cond("object in mrecep", _placed(pool, movables)),
            _cond("object cleaned", any(r.has("cleaned", o) for o in pool)),
            _cond("object heated", any(r.has("heated", o) for o in pool))]


# ---------------------------------------------------------------------------- paper-only readings
def _paper_drink(r: _PaperRules, p: PddlParams) -> list[Condition]:
    """Condition 2 only asks that *some* target objectId spells a drink word, wherever it is."""
    pool = r.targets(p)
    placed = {_oid(o) for o in _placed(pool, r.parents(p))}
    drinks = {_oid(o) for o in pool if any(w in _oid(o).lower() for w in PAPER_DRINK_WORDS)}
    return [_cond("object in parent", placed), _cond("drink", drinks), _cond("drink in parent", placed & drinks)]


def _paper_slice_heat(r: _PaperRules, p: PddlParams) -> list[Condition]:
    """Condition 4 wants the *whole* object heated and sliced, with one of its slices in place."""
    pool = r.targets(p)
    placed = [_oid(o) for o in _placed(pool, r.parents(p))]
    sliced = {_oid(o) for o in pool if r.broken_or_sliced(o)}
    heated = {_oid(o) for o in pool if r.has("heated", o)}
    sources = {_source_id(i) for i in placed}
    return [_cond("object in parent", placed), _cond("object sliced", sliced), _cond("object heated", heated),
            _cond("sliced heated object in parent", sliced & heated & sources)]


def _paper_place_then_slice(r: _PaperRules, p: PddlParams) -> list[Condition]:
    pool = r.targets(p)
    placed = [_oid(o) for o in _placed(pool, r.parents(p))]
    sliced = {_oid(o) for o in pool if r.broken_or_sliced(o)}
    return [_cond("object in parent", placed), _cond("object sliced", sliced),
            _cond("slice in parent", any(_source_id(i) in sliced for i in placed))]


def _paper_clean_slice(r: _PaperRules, p: PddlParams) -> list[Condition]:
    """Condition 4 wants the whole object cleaned with a slice of it in place."""
    pool = r.targets(p)
    cleaned = {_oid(o) for o in pool if r.has("cleaned", o)}
    sources = {_source_id(_oid(o)) for o in _placed(pool, r.parents(p))}
    return [_cond("object cleaned", cleaned), _cond("object sliced", any(r.broken_or_sliced(o) for o in pool)),
            _cond("object in parent", sources), _cond("cleaned object in parent", cleaned & sources)]


def _paper_clean_in_light(r: _PaperRules, p: PddlParams) -> list[Condition]:
    pool = r.widen(r.targets(p), ("Spoon", "Fork"), _OBJ)
    return [_cond("toggle on", r.toggle_on(p)), _cond("object in parent", _placed(pool, r.parents(p))),
            _cond("object cleaned", any(r.has("cleaned", o) for o in pool))]


# ---------------------------------------------------------------------------- correct-only readings
def _correct_drink(r: _CorrectRules, p: PddlParams) -> list[Condition]:
    """A drink is a filled container one drinks from: the target if it holds liquid, or any Cup,
    Mug, Bottle, WineBottle (the instruction is abstract, so any of them serves)."""
    named = [o for o in r.targets(p) if o.get("canFillWithLiquid")]
    seen = {_oid(o) for o in named}
    pool = named + [o for o in r.objects(",".join(DRINK_CONTAINERS), _OBJ) if _oid(o) not in seen]
    placed = _placed(pool, r.parents(p))
    return [_cond("object in parent", placed), _cond("drink", any(o.get("isFilledWithLiquid") for o in pool)),
            _cond("drink in parent", any(o.get("isFilledWithLiquid") for o in placed))]


def _correct_slice_heat(r: _CorrectRules, p: PddlParams) -> list[Condition]:
    """Slices are what gets placed; heating before or after slicing both count (slices inherit)."""
    wholes, slices = r.whole_and_slices(p)
    placed = _placed(slices, r.parents(p))
    return [_cond("object in parent", placed), _cond("object sliced", r.any_sliced(wholes, slices)),
            _cond("object heated", any(r.has("heated", o) for o in [*wholes, *slices])),
            _cond("sliced heated object in parent", any(r.has("heated", o) for o in placed))]


def _correct_place_then_slice(r: _CorrectRules, p: PddlParams) -> list[Condition]:
    wholes, slices = r.whole_and_slices(p)
    parents = r.parents(p)
    return [_cond("object in parent", _placed([*wholes, *slices], parents)),
            _cond("object sliced", r.any_sliced(wholes, slices)), _cond("slice in parent", _placed(slices, parents))]


def _correct_clean_slice(r: _CorrectRules, p: PddlParams) -> list[Condition]:
    wholes, slices = r.whole_and_slices(p)
    placed = _placed(slices, r.parents(p))
    return [_cond("object cleaned", any(r.has("cleaned", o) for o in [*wholes, *slices])),
            _cond("object sliced", r.any_sliced(wholes, slices)), _cond("object in parent", placed),
            _cond("cleaned object in parent", any(r.has("cleaned", o) for o in placed))]


def _correct_clean_in_light(r: _CorrectRules, p: PddlParams) -> list[Condition]:
    """Examining under the light means holding it, as in look_at_obj_in_light; the paper's
    "in parent" (the sink it was washed in) fails the expert plans, which end holding it."""
    pool, held = r.targets(p), r.held()
    return [_cond("toggle on", r.toggle_on(p)),
            _cond("object held", held is not None and held in {_oid(o) for o in pool}),
            _cond("object cleaned", any(r.has("cleaned", o) for o in pool))]


# ---------------------------------------------------------------------------- registry, entry point
@dataclass(frozen=True)
class _Task:
    paper: Check
    correct: Check


def _same(check: Check) -> _Task:
    return _Task(check, check)


_TASKS: dict[str, _Task] = {
    "pick_and_place_simple": _same(_pick_and_place_simple),
    "pick_two_obj_and_place": _same(_pick_two),
    "pick_and_place_with_movable_recep": _same(_movable_recep),
    "pick_clean_then_place_in_recep": _same(_place_after("cleaned")),
    "pick_heat_then_place_in_recep": _same(_place_after("heated")),
    "pick_cool_then_place_in_recep": _same(_place_after("cooled")),
    "look_at_obj_in_light": _same(_look_at_in_light),
    "get_a_drink_and_put_in_recep": _Task(_paper_drink, _correct_drink),
    "pick_and_place_hard": _same(_place_widened(())),
    "box_obj_in_recep": _same(_place_widened(())),
    "pick_slice_heat_then_place_in_recep": _Task(_paper_slice_heat, _correct_slice_heat),
    "pick_place_obj_in_recep_then_slice": _Task(_paper_place_then_slice, _correct_place_then_slice),
    "pick_place_then_toggle_obj": _same(_place_widened(("Apple", "Bread", "Laptop", "Book"), toggle=True)),
    "toggle_obj_then_pick_place_obj": _same(_place_widened(("Apple", "Bread", "Laptop", "Book"), toggle=True)),
    "pick_clean_heat_then_place_in_recep": _same(_clean_heat_place),
    "open_recep_then_pick_obj": _same(_place_widened(("Egg", "Tomato", "Potato", "Lettuce"))),
    "pick_clean_obj_in_light": _Task(_paper_clean_in_light, _correct_clean_in_light),
    "pick_wash_obj_then_place_in_recep_with_movable_recep": _same(_wash_with_movable),
    "pick_clean_slice_obj_and_place": _Task(_paper_clean_slice, _correct_clean_slice),
    "pick_obj_then_open_recep_and_place": _same(_place_widened(("Spoon",))),
    "pick_clean_and_cool_obj": _same(_clean_and_cool),
    "pick_clean_heat_obj_with_movable_recep": _same(_clean_heat_with_movable),
}


def check_goals(task_type: str, params: PddlParams | Mapping[str, Any], state: FinalState,
                rules: Rules = "correct") -> GoalResult:
    """Score ``state`` against the goal of a ``task_type`` episode with ``params``.

    Raises :class:`~eif_agent.errors.InvalidArgumentError` for an unknown task
    type or rule set (a typo would otherwise score every episode 0/0).
    """
    task = _TASKS.get(task_type)
    if task is None:
        raise InvalidArgumentError(
            f"unknown task type {task_type!r}",
            hint=f"known task types: {', '.join(TASK_TYPES)}",
        )
    if rules not in ("correct", "paper"):
        raise InvalidArgumentError(f"unknown rules {rules!r}", hint="use rules='correct' or rules='paper'")
    if not isinstance(params, PddlParams):
        params = PddlParams(**dict(params))
    if rules == "paper":
        conditions = task.paper(_PaperRules(state), params)
    else:
        conditions = task.correct(_CorrectRules(state), params)
    return GoalResult(task_type, rules, tuple(conditions))


__all__ = [
    "DRINK_CONTAINERS", "EASY_TASK_TYPES", "HARD_TASK_TYPES", "TASK_TYPES", "Condition", "FinalState",
    "GoalResult", "Rules", "check_goals", "class_names",
]
