"""Goal conditions of all 22 task types under the paper's rules and the correct ones.

Most cases are hand-made AI2-THOR metadata (``Scene``), each scored under both
rule sets, so every row of the table shows where the two agree and where the
paper's shortcuts (substring matching, substitute pools, "was inside" as
"heated") part from the correct reading. The last tests drive the embedded
simulator itself: heat an apple, fill a mug, and check the ``ever_in`` record.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from typing import Any

import pytest

from eif_agent.envs.house.catalog import default_catalog
from eif_agent.envs.house.env import HouseEnv
from eif_agent.envs.house.episodes import PddlParams
from eif_agent.envs.house.oracle import go_to_object
from eif_agent.envs.house.procedural import generate_house
from eif_agent.envs.house.scene import SceneObject
from eif_agent.errors import InvalidArgumentError
from eif_agent.eval.goals import (
    EASY_TASK_TYPES,
    TASK_TYPES,
    Condition,
    FinalState,
    GoalResult,
    check_goals,
    class_names,
)
from tests.envs.conftest import make_kitchen

TRACKED = ("SinkBasin", "Microwave", "Fridge")  # what the paper's wrapper looks inside


class Scene:
    """A hand-made final state: objects with THOR-style ids, containment, flags, effect sets."""

    def __init__(self) -> None:
        self.meta: dict[str, dict[str, Any]] = {}
        self.held: list[str] = []
        self.effects: dict[str, set[str]] = {"cleaned": set(), "heated": set(), "cooled": set()}
        self.ever_in: dict[str, set[str]] = {}
        self._count: Counter[str] = Counter()

    def add(self, otype: str, inside: str | None = None, oid: str | None = None, **flags: Any) -> str:
        spec = default_catalog().get(otype)
        oid = oid or f"{otype}|+0{self._count[otype]}.00|+00.90|+01.00"
        self._count[otype] += 1
        self.meta[oid] = {
            "objectId": oid, "objectType": otype, "pickupable": spec.pickupable, "receptacle": spec.receptacle,
            "toggleable": spec.toggleable, "sliceable": spec.sliceable, "canFillWithLiquid": spec.can_fill,
            "isToggled": False, "isSliced": False, "isBroken": False, "isFilledWithLiquid": False,
            "receptacleObjectIds": None, "parentReceptacles": None, **flags,
        }
        if inside is not None:
            self.put(oid, inside)
        return oid

    def first(self, otype: str) -> str:
        return next(oid for oid, m in self.meta.items() if m["objectType"] == otype)

    def take(self, oid: str) -> None:
        for parent in self.meta[oid]["parentReceptacles"] or ():
            left = [c for c in self.meta[parent]["receptacleObjectIds"] if c != oid]
            self.meta[parent]["receptacleObjectIds"] = left or None
        self.meta[oid]["parentReceptacles"] = None
        self.held = [h for h in self.held if h != oid]

    def put(self, oid: str, recep: str) -> None:
        """Move ``oid`` into ``recep``; record "ever inside" as the paper's wrapper would."""
        self.take(oid)
        self.meta[recep]["receptacleObjectIds"] = [*(self.meta[recep]["receptacleObjectIds"] or ()), oid]
        self.meta[oid]["parentReceptacles"] = [recep]
        here: str | None = recep
        while here is not None:
            if self.meta[here]["objectType"] in TRACKED:
                for inner in self._subtree(oid):
                    self.ever_in.setdefault(inner, set()).add(self.meta[here]["objectType"])
            parents = self.meta[here]["parentReceptacles"]
            here = parents[0] if parents else None

    def _subtree(self, oid: str) -> list[str]:
        return [oid, *(d for c in self.meta[oid]["receptacleObjectIds"] or () for d in self._subtree(c))]

    def hold(self, oid: str) -> None:
        self.take(oid)
        self.held = [oid]

    def slice(self, oid: str, pieces: int = 2) -> list[str]:
        """Slice in place, as the simulator does: the whole is flagged, its pieces take its parent."""
        whole = self.meta[oid]
        parent = (whole["parentReceptacles"] or [None])[0]
        slice_type = default_catalog().get(whole["objectType"]).slice_type
        self.take(oid)
        whole.update(isSliced=True, isBroken=whole["objectType"] == "Egg", removed=True)
        return [self.add(slice_type, inside=parent, oid=f"{oid}|{slice_type}_{k}") for k in range(pieces)]

    def did(self, effect: str, *oids: str) -> None:
        """The physical effect happened (a running faucet, a switched-on microwave, a closed fridge)."""
        self.effects[effect].update(oids)

    def state(self) -> FinalState:
        return FinalState(list(self.meta.values()), self.held, self.effects["cleaned"], self.effects["heated"],
                          self.effects["cooled"], self.ever_in)


def kitchen() -> Scene:
    """Furniture only, so no stray pickupable satisfies a paper wildcard or substitute pool."""
    k = Scene()
    for otype in ("DiningTable", "CounterTop", "Fridge", "Microwave", "Faucet", "DeskLamp", "SideTable",
                  "Dresser", "Box", "Toaster", "Desk"):
        k.add(otype)
    sink = k.add("Sink", inside=k.first("CounterTop"))
    k.add("SinkBasin", inside=sink, oid=f"{sink}|SinkBasin")
    return k


def via(k: Scene, oid: str, *places: str) -> None:
    """Put ``oid`` into each receptacle type in turn (ending where the last one is)."""
    for place in places:
        k.put(oid, k.first(place))


Build = Callable[[Scene], None]
RECEP_OF = {"cleaned": "SinkBasin", "heated": "Microwave", "cooled": "Fridge"}


def _place_after(effect: str, physical: bool, final: str, contained: bool = True) -> Build:
    def build(k: Scene) -> None:
        apple = k.add("Apple", inside=k.first("CounterTop"))
        if contained:
            via(k, apple, RECEP_OF[effect])
        if physical:
            k.did(effect, apple)
        via(k, apple, final)

    return build


def _sliced_on(recep: str) -> Build:
    def build(k: Scene) -> None:
        k.slice(k.add("Tomato", inside=k.first(recep)))

    return build


def _holding(otype: str, lamp_on: bool) -> Build:
    def build(k: Scene) -> None:
        k.hold(k.add(otype, inside=k.first("CounterTop")))
        k.meta[k.first("DeskLamp")]["isToggled"] = lamp_on

    return build


def _drink(filled_mug: bool, mug_place: str, cup_on_table: bool = False) -> Build:
    def build(k: Scene) -> None:
        k.add("Mug", inside=k.first(mug_place), isFilledWithLiquid=filled_mug)
        if cup_on_table:
            k.add("Cup", inside=k.first("DiningTable"), isFilledWithLiquid=True)

    return build


def _slice_heat(order: str, physical: bool = True) -> Build:
    """Heat the whole tomato and then slice it, or slice it and heat one slice."""

    def build(k: Scene) -> None:
        tomato = k.add("Tomato", inside=k.first("CounterTop"))
        if order == "heat-then-slice":
            via(k, tomato, "Microwave", "CounterTop")
            if physical:
                k.did("heated", tomato)
            piece = k.slice(tomato)[0]
        else:
            piece = k.slice(tomato)[0]
            via(k, piece, "Microwave")
            if physical:
                k.did("heated", piece)
        via(k, piece, "DiningTable")

    return build


def _clean_slice(order: str) -> Build:
    def build(k: Scene) -> None:
        tomato = k.add("Tomato", inside=k.first("CounterTop"))
        if order == "clean-then-slice":
            via(k, tomato, "SinkBasin", "CounterTop")
            k.did("cleaned", tomato)
            piece = k.slice(tomato)[0]
        else:
            piece = k.slice(tomato)[0]
            via(k, piece, "SinkBasin")
            k.did("cleaned", piece)
        via(k, piece, "DiningTable")

    return build


def _clean_heat_in(otype: str, physical: bool) -> Build:
    def build(k: Scene) -> None:
        obj = k.add(otype, inside=k.first("CounterTop"))
        via(k, obj, "SinkBasin", "Microwave")
        if physical:
            k.did("cleaned", obj)
            k.did("heated", obj)

    return build


def _egg_in_light(left_in_sink: bool) -> Build:
    def build(k: Scene) -> None:
        egg = k.add("Egg", inside=k.first("Fridge"))
        via(k, egg, "SinkBasin")
        k.did("cleaned", egg)
        if not left_in_sink:
            k.hold(egg)
        k.meta[k.first("DeskLamp")]["isToggled"] = True

    return build


def _in_movable(obj: str, movable: str, parent: str, washed: str | None = None) -> Build:
    """``obj`` inside a ``movable`` on ``parent``; ``washed`` says which of them went through the sink
    ("physical": washed under the faucet; "contained": only ever inside the basin)."""

    def build(k: Scene) -> None:
        m = k.add(movable, inside=k.first(parent))
        o = k.add(obj, inside=k.first("CounterTop"))
        target = m if obj in ("Fork",) else o
        if washed is not None:
            via(k, target, "SinkBasin")
            if washed == "physical":
                k.did("cleaned", target)
        k.put(o, m)
        if target == m:
            k.put(m, k.first(parent))

    return build


def _clean_heat_movable(obj: str, movable: str, physical: bool) -> Build:
    def build(k: Scene) -> None:
        o = k.add(obj, inside=k.first("CounterTop"))
        via(k, o, "SinkBasin")
        m = k.add(movable, inside=k.first("CounterTop"))
        k.put(o, m)
        k.put(m, k.first("Microwave"))
        if physical:
            k.did("cleaned", o)
            k.did("heated", o, m)

    return build


def _clean_and_cool(physical_clean: bool, physical_cool: bool, washed: bool = True) -> Build:
    def build(k: Scene) -> None:
        apple = k.add("Apple", inside=k.first("CounterTop"))
        via(k, apple, *(("SinkBasin",) if washed else ()), "Fridge")
        if physical_clean:
            k.did("cleaned", apple)
        if physical_cool:
            k.did("cooled", apple)

    return build


def _place(otype: str, recep: str, **flags: Any) -> Build:
    def build(k: Scene) -> None:
        k.add(otype, inside=k.first(recep), **flags)

    return build


def _both(*builds: Build) -> Build:
    def build(k: Scene) -> None:
        for b in builds:
            b(k)

    return build


def _toaster(on: bool) -> Build:
    def build(k: Scene) -> None:
        k.meta[k.first("Toaster")]["isToggled"] = on

    return build


def _pot_and_potato(k: Scene) -> None:
    """The egg sits in a Bowl (not a Pot) on the counter, beside a Potato ("Pot|" is in "Potato|")."""
    bowl = k.add("Bowl", inside=k.first("CounterTop"))
    k.add("Egg", inside=bowl)
    k.add("Potato", inside=k.first("CounterTop"))


def _pot_on(recep: str) -> Build:
    def build(k: Scene) -> None:
        pot = k.add("Pot", inside=k.first(recep))
        k.add("Egg", inside=pot)

    return build


def _sliced_apple_on_table(k: Scene) -> None:
    k.slice(k.add("Apple", inside=k.first("DiningTable")))


def _nothing(k: Scene) -> None:
    return None


P = PddlParams
TOMATO_TABLE = P("Tomato", "DiningTable")
# (id, task type, params, final state, paper's met, correct's met, total)
CASES: list[tuple[str, str, PddlParams, Build, int, int, int]] = [
    ("simple-done", "pick_and_place_simple", TOMATO_TABLE, _place("Tomato", "DiningTable"), 1, 1, 1),
    ("simple-elsewhere", "pick_and_place_simple", TOMATO_TABLE, _place("Tomato", "CounterTop"), 0, 0, 1),
    ("simple-sink-means-basin", "pick_and_place_simple", P("SprayBottle", "Sink"),
     _place("SprayBottle", "SinkBasin"), 1, 1, 1),
    ("simple-empty-target-matches-all", "pick_and_place_simple", P("", "DiningTable"),
     _place("Vase", "DiningTable"), 1, 1, 1),
    ("simple-comma-target-matches-all", "pick_and_place_simple", P(",", "DiningTable"),
     _place("Vase", "DiningTable"), 1, 1, 1),
    ("simple-sliced-done", "pick_and_place_simple", P("Tomato", "DiningTable", object_sliced=True),
     _sliced_on("DiningTable"), 2, 2, 2),
    ("simple-sliced-but-whole", "pick_and_place_simple", P("Tomato", "DiningTable", object_sliced=True),
     _place("Tomato", "DiningTable"), 1, 0, 2),
    ("two-both", "pick_two_obj_and_place", P("Vase, Statue", "SideTable"),
     _both(_place("Vase", "SideTable"), _place("Statue", "SideTable")), 2, 2, 2),
    ("two-one", "pick_two_obj_and_place", P("Vase, Statue", "SideTable"), _place("Vase", "SideTable"), 1, 1, 2),
    ("two-nothing", "pick_two_obj_and_place", P("Vase, Statue", "SideTable"), _place("Vase", "Desk"), 0, 0, 2),
    ("two-same-type", "pick_two_obj_and_place", P("Apple", "DiningTable"),
     _both(_place("Apple", "DiningTable"), _place("Apple", "DiningTable")), 2, 2, 2),
    ("two-same-type-apart", "pick_two_obj_and_place", P("Apple", "DiningTable"),
     _both(_place("Apple", "DiningTable"), _place("Apple", "CounterTop")), 1, 1, 2),
    ("two-sliced-counts-slices", "pick_two_obj_and_place", P("Apple", "DiningTable", object_sliced=True),
     _sliced_apple_on_table, 3, 4, 4),
    ("movable-done", "pick_and_place_with_movable_recep", P("Egg", "CounterTop", "Pot"),
     _pot_on("CounterTop"), 3, 3, 3),
    ("movable-wrong-parent", "pick_and_place_with_movable_recep", P("Egg", "CounterTop", "Pot"),
     _pot_on("DiningTable"), 1, 1, 3),
    ("movable-pot-is-not-potato", "pick_and_place_with_movable_recep", P("Egg", "CounterTop", "Pot"),
     _pot_and_potato, 1, 0, 3),
    *[case for effect, task in (("cleaned", "pick_clean_then_place_in_recep"),
                                ("heated", "pick_heat_then_place_in_recep"),
                                ("cooled", "pick_cool_then_place_in_recep"))
      for case in (
          (f"{effect}-done", task, P("Apple", "DiningTable"), _place_after(effect, True, "DiningTable"), 3, 3, 3),
          (f"{effect}-only-contained", task, P("Apple", "DiningTable"),
           _place_after(effect, False, "DiningTable"), 3, 1, 3),
          (f"{effect}-not-placed", task, P("Apple", "DiningTable"),
           _place_after(effect, True, "CounterTop"), 1, 1, 3),
          (f"{effect}-nothing", task, P("Apple", "DiningTable"),
           _place_after(effect, False, "CounterTop", contained=False), 0, 0, 3),
      )],
    ("look-done", "look_at_obj_in_light", P("Book", toggle_target="DeskLamp"), _holding("Book", True), 2, 2, 2),
    ("look-lamp-off", "look_at_obj_in_light", P("Book", toggle_target="DeskLamp"), _holding("Book", False),
     1, 1, 2),
    ("look-knife-is-not-butterknife", "look_at_obj_in_light", P("Knife", toggle_target="DeskLamp"),
     _holding("ButterKnife", True), 2, 1, 2),
    ("look-nothing", "look_at_obj_in_light", P("Book", toggle_target="DeskLamp"), _nothing, 0, 0, 2),
    ("drink-done", "get_a_drink_and_put_in_recep", P("Mug", "DiningTable"), _drink(True, "DiningTable"),
     3, 3, 3),
    ("drink-empty-mug", "get_a_drink_and_put_in_recep", P("Mug", "DiningTable"), _drink(False, "DiningTable"),
     3, 1, 3),
    ("drink-a-cup-serves", "get_a_drink_and_put_in_recep", P("Mug", "DiningTable"),
     _drink(False, "CounterTop", cup_on_table=True), 1, 3, 3),
    ("drink-nothing", "get_a_drink_and_put_in_recep", P("Mug", "DiningTable"), _drink(False, "CounterTop"),
     1, 0, 3),
    ("hard-place-one-of-list", "pick_and_place_hard", P("Egg, Lettuce", "DiningTable"),
     _place("Lettuce", "DiningTable"), 1, 1, 1),
    ("hard-place-nothing", "pick_and_place_hard", P("Egg, Lettuce", "DiningTable"), _nothing, 0, 0, 1),
    ("box-anything", "box_obj_in_recep", P("", "Box"), _place("Pen", "Box"), 1, 1, 1),
    ("box-empty", "box_obj_in_recep", P("", "Box"), _place("Pen", "Desk"), 0, 0, 1),
    # a generated tidy goal: the expert boxes the pen and the pencil, a remote control also counts
    ("box-accepted-class", "box_obj_in_recep", P("Pen, Pencil", "Box", object_accepted="RemoteControl, CD"),
     _place("RemoteControl", "Box"), 1, 1, 1),
    ("box-class-not-accepted", "box_obj_in_recep", P("Pen, Pencil", "Box"), _place("RemoteControl", "Box"),
     0, 0, 1),
    ("box-accepted-elsewhere", "box_obj_in_recep", P("Pen, Pencil", "Box", object_accepted="RemoteControl"),
     _place("RemoteControl", "Desk"), 0, 0, 1),
    ("slice-heat-heat-first", "pick_slice_heat_then_place_in_recep", P("Tomato", "DiningTable", "",
     "Microwave", True), _slice_heat("heat-then-slice"), 4, 4, 4),
    ("slice-heat-slice-first", "pick_slice_heat_then_place_in_recep", P("Tomato", "DiningTable", "",
     "Microwave", True), _slice_heat("slice-then-heat"), 3, 4, 4),
    ("slice-heat-only-contained", "pick_slice_heat_then_place_in_recep", P("Tomato", "DiningTable", "",
     "Microwave", True), _slice_heat("heat-then-slice", physical=False), 4, 2, 4),
    ("slice-heat-whole-on-table", "pick_slice_heat_then_place_in_recep", P("Tomato", "DiningTable", "",
     "Microwave", True), _place("Tomato", "DiningTable"), 1, 0, 4),
    ("place-slice-done", "pick_place_obj_in_recep_then_slice", P("Tomato", "CounterTop", object_sliced=True),
     _sliced_on("CounterTop"), 3, 3, 3),
    ("place-slice-unsliced", "pick_place_obj_in_recep_then_slice", P("Tomato", "CounterTop",
     object_sliced=True), _place("Tomato", "CounterTop"), 1, 1, 3),
    ("place-slice-nothing", "pick_place_obj_in_recep_then_slice", P("Tomato", "CounterTop",
     object_sliced=True), _place("Tomato", "Fridge"), 0, 0, 3),
    *[case for task in ("pick_place_then_toggle_obj", "toggle_obj_then_pick_place_obj") for case in (
        (f"{task}-done", task, P("Egg, Lettuce", "DiningTable", toggle_target="Toaster"),
         _both(_place("Lettuce", "DiningTable"), _toaster(True)), 2, 2, 2),
        (f"{task}-toaster-off", task, P("Egg, Lettuce", "DiningTable", toggle_target="Toaster"),
         _place("Lettuce", "DiningTable"), 1, 1, 2),
        (f"{task}-apple-substitute", task, P("Egg, Lettuce", "DiningTable", toggle_target="Toaster"),
         _both(_place("Apple", "DiningTable"), _toaster(True)), 2, 1, 2),
        (f"{task}-nothing", task, P("Egg, Lettuce", "DiningTable", toggle_target="Toaster"), _nothing, 0, 0, 2),
    )],
    ("clean-heat-done", "pick_clean_heat_then_place_in_recep", P("Potato", "Microwave", "", "Microwave"),
     _clean_heat_in("Potato", True), 4, 4, 4),
    ("clean-heat-only-contained", "pick_clean_heat_then_place_in_recep", P("Potato", "Microwave", "",
     "Microwave"), _clean_heat_in("Potato", False), 4, 1, 4),
    ("clean-heat-spoon-substitute", "pick_clean_heat_then_place_in_recep", P("Potato", "Microwave", "",
     "Microwave"), _clean_heat_in("Spoon", False), 4, 0, 4),
    ("clean-heat-nothing", "pick_clean_heat_then_place_in_recep", P("Potato", "Microwave"),
     _place("Potato", "CounterTop"), 0, 0, 4),
    ("open-pick-done", "open_recep_then_pick_obj", P("KeyChain", "SideTable"), _place("KeyChain", "SideTable"),
     1, 1, 1),
    ("open-pick-tomato-substitute", "open_recep_then_pick_obj", P("KeyChain", "SideTable"),
     _place("Tomato", "SideTable"), 1, 0, 1),
    ("open-pick-sliced-wants-slices", "open_recep_then_pick_obj", P("Tomato", "DiningTable",
     object_sliced=True), _place("Tomato", "DiningTable"), 1, 0, 1),
    ("clean-light-held", "pick_clean_obj_in_light", P("Egg", "Sink", "", "DeskLamp"), _egg_in_light(False),
     2, 3, 3),
    ("clean-light-left-in-sink", "pick_clean_obj_in_light", P("Egg", "Sink", "", "DeskLamp"),
     _egg_in_light(True), 3, 2, 3),
    ("clean-light-nothing", "pick_clean_obj_in_light", P("Egg", "Sink", "", "DeskLamp"),
     _place("Egg", "Fridge"), 0, 0, 3),
    ("wash-movable-done", "pick_wash_obj_then_place_in_recep_with_movable_recep",
     P("SoapBar", "Dresser", "Bowl"), _in_movable("SoapBar", "Bowl", "Dresser", "physical"), 2, 2, 2),
    ("wash-movable-unwashed", "pick_wash_obj_then_place_in_recep_with_movable_recep",
     P("SoapBar", "Dresser", "Bowl"), _in_movable("SoapBar", "Bowl", "Dresser"), 1, 1, 2),
    ("wash-movable-fork-plate-substitutes", "pick_wash_obj_then_place_in_recep_with_movable_recep",
     P("SoapBar", "Dresser", "Bowl"), _in_movable("Fork", "Plate", "DiningTable", "contained"), 2, 0, 2),
    ("clean-slice-clean-first", "pick_clean_slice_obj_and_place", P("Tomato", "DiningTable",
     object_sliced=True), _clean_slice("clean-then-slice"), 4, 4, 4),
    ("clean-slice-slice-first", "pick_clean_slice_obj_and_place", P("Tomato", "DiningTable",
     object_sliced=True), _clean_slice("slice-then-clean"), 3, 4, 4),
    ("clean-slice-nothing", "pick_clean_slice_obj_and_place", P("Tomato", "DiningTable", object_sliced=True),
     _place("Tomato", "CounterTop"), 0, 0, 4),
    ("open-place-done", "pick_obj_then_open_recep_and_place", P("Egg", "CounterTop"),
     _place("Egg", "CounterTop"), 1, 1, 1),
    ("open-place-spoon-substitute", "pick_obj_then_open_recep_and_place", P("Egg", "CounterTop"),
     _place("Spoon", "CounterTop"), 1, 0, 1),
    ("clean-cool-done", "pick_clean_and_cool_obj", P("Apple", "Fridge"), _clean_and_cool(True, True), 3, 3, 3),
    ("clean-cool-only-cooled", "pick_clean_and_cool_obj", P("Apple", "Fridge"),
     _clean_and_cool(False, True, washed=False), 1, 1, 3),
    ("clean-cool-only-contained", "pick_clean_and_cool_obj", P("Apple", "Fridge"),
     _clean_and_cool(False, False), 3, 0, 3),
    ("clean-heat-movable-done", "pick_clean_heat_obj_with_movable_recep", P("Egg", "Microwave", "Bowl"),
     _clean_heat_movable("Egg", "Bowl", True), 3, 3, 3),
    ("clean-heat-movable-unwashed", "pick_clean_heat_obj_with_movable_recep", P("Egg", "Microwave", "Bowl"),
     _in_movable("Egg", "Bowl", "CounterTop"), 1, 1, 3),
    ("clean-heat-movable-substitutes", "pick_clean_heat_obj_with_movable_recep", P("Egg", "Microwave", "Bowl"),
     _clean_heat_movable("Tomato", "Plate", False), 3, 0, 3),
]


@pytest.mark.parametrize(("task", "params", "build", "paper", "correct", "total"),
                         [pytest.param(*c[1:], id=c[0]) for c in CASES])
def test_goal_conditions(task: str, params: PddlParams, build: Build, paper: int, correct: int,
                         total: int) -> None:
    k = kitchen()
    build(k)
    state = k.state()
    got_paper = check_goals(task, params, state, rules="paper")
    got_correct = check_goals(task, params, state)
    assert (got_paper.met, got_paper.total) == (paper, total), got_paper.to_dict()
    assert (got_correct.met, got_correct.total) == (correct, total), got_correct.to_dict()
    assert got_paper.success == (paper == total) and got_correct.success == (correct == total)


def test_every_task_type_has_met_partial_and_unmet_cases() -> None:
    by_type: dict[str, set[str]] = {}
    for _, task, _, _, paper, correct, total in CASES:
        for met in (paper, correct):
            by_type.setdefault(task, set()).add("met" if met == total else "none" if met == 0 else "partial")
    assert set(by_type) == set(TASK_TYPES)
    for task, kinds in by_type.items():
        assert {"met", "none"} <= kinds, task
        if task not in ("pick_and_place_simple", "pick_and_place_hard", "box_obj_in_recep",
                        "open_recep_then_pick_obj", "pick_obj_then_open_recep_and_place"):  # ts = 1
            assert "partial" in kinds, task


TS = {"pick_and_place_simple": 1, "pick_two_obj_and_place": 2, "pick_and_place_with_movable_recep": 3,
      "pick_clean_then_place_in_recep": 3, "pick_heat_then_place_in_recep": 3, "pick_cool_then_place_in_recep": 3,
      "look_at_obj_in_light": 2, "get_a_drink_and_put_in_recep": 3, "pick_and_place_hard": 1,
      "box_obj_in_recep": 1, "pick_slice_heat_then_place_in_recep": 4, "pick_place_obj_in_recep_then_slice": 3,
      "pick_place_then_toggle_obj": 2, "toggle_obj_then_pick_place_obj": 2,
      "pick_clean_heat_then_place_in_recep": 4, "open_recep_then_pick_obj": 1, "pick_clean_obj_in_light": 3,
      "pick_wash_obj_then_place_in_recep_with_movable_recep": 2, "pick_clean_slice_obj_and_place": 4,
      "pick_obj_then_open_recep_and_place": 1, "pick_clean_and_cool_obj": 3,
      "pick_clean_heat_obj_with_movable_recep": 3}


@pytest.mark.parametrize("rules", ["paper", "correct"])
@pytest.mark.parametrize("sliced", [False, True])
def test_condition_counts_match_the_documented_ts(rules: str, sliced: bool) -> None:
    assert tuple(TS) == TASK_TYPES
    state = kitchen().state()
    for task, ts in TS.items():
        # object_sliced adds ALFRED's extra condition to the easy types only (the paper's hard
        # checker never reads it); pick_two gets two
        extra = (2 if task == "pick_two_obj_and_place" else 1) if sliced and task in EASY_TASK_TYPES else 0
        params = P("Apple", "DiningTable", "Bowl", "DeskLamp", sliced)
        result = check_goals(task, params, state, rules=rules)  # type: ignore[arg-type]
        assert result.total == ts + extra, task
        assert len({c.name for c in result.conditions}) == result.total, task  # names tell them apart


def test_result_object() -> None:
    result = check_goals("look_at_obj_in_light", P("Book", toggle_target="DeskLamp"),
                         _state(_holding("Book", True)))
    assert result.success and result.met == result.total == 2
    assert result.to_dict() == {
        "task_type": "look_at_obj_in_light", "rules": "correct", "success": True, "met": 2, "total": 2,
        "conditions": [{"name": "object held", "met": True}, {"name": "toggle on", "met": True}],
    }
    assert not GoalResult("x", "paper", ()).success  # no conditions: never a success
    assert GoalResult("x", "paper", (Condition("a", True), Condition("b", False))).met == 1


def test_params_may_be_a_dict() -> None:
    state = _state(_place("Tomato", "DiningTable"))
    as_dict = {"object_target": "Tomato", "parent_target": "DiningTable", "mrecep_target": "",
               "toggle_target": "", "object_sliced": False}
    assert check_goals("pick_and_place_simple", as_dict, state).success


def test_unknown_task_type_or_rules_raise() -> None:
    state = kitchen().state()
    with pytest.raises(InvalidArgumentError, match="unknown task type") as err:
        check_goals("pick_and_juggle", TOMATO_TABLE, state)
    assert "pick_clean_heat_obj_with_movable_recep" in str(err.value)  # the known ones are listed
    with pytest.raises(InvalidArgumentError, match="rules"):
        check_goals("pick_and_place_simple", TOMATO_TABLE, state, rules="lenient")  # type: ignore[arg-type]


def test_class_names() -> None:
    assert class_names("Pot") == {"pot"}
    assert class_names("Sink") == {"sink", "sinkbasin"}
    assert class_names("bathtub") == {"bathtub", "bathtubbasin"}
    assert class_names("Egg, Tomato", sliced=True) == {"eggcracked", "tomatosliced"}
    assert class_names("Refrigerator, Spray Bottle") == {"fridge", "spraybottle"}  # catalog aliases
    assert class_names("") is None and class_names(",") is None


def _state(build: Build) -> FinalState:
    k = kitchen()
    build(k)
    return k.state()


# ---------------------------------------------------------------------------- the simulator itself
@pytest.fixture
def env() -> HouseEnv:
    e = HouseEnv(width=160, height=160)
    e.reset(make_kitchen())
    return e


def ids(env: HouseEnv) -> dict[str, str]:
    return {o.object_type: o.object_id for o in env.world.objects.values()}


def act(env: HouseEnv, action: str, oid: str) -> None:
    """Walk (oracle teleport) to ``oid`` and do ``action`` on it, which must succeed."""
    if not env.world.in_hand_or_carried(oid):
        assert go_to_object(env, oid) is not None, f"no interaction pose for {oid}"
    obs = env.step(action, objectId=oid)
    assert obs.last_action_success, f"{action} {oid}: {obs.error_message}"


def test_heated_apple_placed_in_the_simulator(env: HouseEnv) -> None:
    i = ids(env)
    apple, mw, table = i["Apple"], i["Microwave"], i["DiningTable"]
    act(env, "PickupObject", apple)
    act(env, "OpenObject", mw)
    act(env, "PutObject", mw)
    act(env, "CloseObject", mw)
    act(env, "ToggleObjectOn", mw)
    act(env, "ToggleObjectOff", mw)
    act(env, "OpenObject", mw)
    act(env, "PickupObject", apple)
    act(env, "PutObject", table)
    state = FinalState.from_env(env)
    assert apple in state.heated and "Microwave" in state.ever_in[apple]
    params = P("Apple", "DiningTable", toggle_target="Microwave")
    for rules in ("paper", "correct"):
        assert check_goals("pick_heat_then_place_in_recep", params, state, rules=rules).success  # type: ignore[arg-type]


def test_an_apple_only_parked_in_the_microwave_is_heated_only_for_the_paper(env: HouseEnv) -> None:
    i = ids(env)
    apple, mw, table = i["Apple"], i["Microwave"], i["DiningTable"]
    for action, oid in (("PickupObject", apple), ("OpenObject", mw), ("PutObject", mw),
                        ("PickupObject", apple), ("PutObject", table)):
        act(env, action, oid)
    state = FinalState.from_env(env)
    params = P("Apple", "DiningTable")
    assert check_goals("pick_heat_then_place_in_recep", params, state, rules="paper").met == 3
    assert check_goals("pick_heat_then_place_in_recep", params, state).met == 1  # placed, never heated


def test_a_drink_of_water_in_the_simulator(env: HouseEnv) -> None:
    i = ids(env)
    mug, basin, faucet, table = i["Mug"], i["SinkBasin"], i["Faucet"], i["DiningTable"]
    act(env, "PickupObject", mug)
    act(env, "PutObject", basin)
    params = P("Mug", "DiningTable", toggle_target="Faucet")
    act(env, "PickupObject", mug)
    act(env, "PutObject", table)
    assert check_goals("get_a_drink_and_put_in_recep", params, FinalState.from_env(env)).met == 1  # empty mug
    act(env, "PickupObject", mug)
    act(env, "PutObject", basin)
    act(env, "ToggleObjectOn", faucet)
    act(env, "PickupObject", mug)
    act(env, "PutObject", table)
    state = FinalState.from_env(env)
    assert check_goals("get_a_drink_and_put_in_recep", params, state).success
    assert check_goals("get_a_drink_and_put_in_recep", params, state, rules="paper").success
    assert check_goals("pick_clean_then_place_in_recep", params, state).success  # it was washed too


def test_sliced_then_heated_slice_in_the_simulator(env: HouseEnv) -> None:
    i = ids(env)
    apple, knife, mw, table = i["Apple"], i["Knife"], i["Microwave"], i["DiningTable"]
    act(env, "PickupObject", knife)
    act(env, "SliceObject", apple)
    act(env, "PutObject", i["CounterTop"])
    piece = f"{apple}|AppleSliced_0"
    act(env, "PickupObject", piece)
    act(env, "OpenObject", mw)
    act(env, "PutObject", mw)
    act(env, "ToggleObjectOn", mw)
    act(env, "ToggleObjectOff", mw)
    act(env, "PickupObject", piece)
    act(env, "PutObject", table)
    state = FinalState.from_env(env)
    params = P("Apple", "DiningTable", "", "Microwave", True)
    assert check_goals("pick_slice_heat_then_place_in_recep", params, state).success
    # the paper wants the *whole* apple heated: a slice heated after slicing misses condition 4
    assert check_goals("pick_slice_heat_then_place_in_recep", params, state, rules="paper").met == 3


def test_ever_in_records_start_puts_and_survives_state_round_trips(env: HouseEnv) -> None:
    i = ids(env)
    egg, apple, mw = i["Egg"], i["Apple"], i["Microwave"]
    assert env.world.ever_in == {egg: {"Fridge"}}  # starts in the fridge: counts, as in the paper
    act(env, "PickupObject", apple)
    act(env, "OpenObject", mw)
    act(env, "PutObject", mw)
    act(env, "PickupObject", apple)  # taking it out does not erase the record
    assert env.world.ever_in[apple] == {"Microwave"}
    saved = env.get_state()
    assert saved["world"]["ever_in"] == {apple: ["Microwave"], egg: ["Fridge"]}
    fresh = HouseEnv(width=64, height=64)
    fresh.set_state(saved)
    assert fresh.world.ever_in == env.world.ever_in
    del saved["world"]["ever_in"]  # a state saved before the record existed still loads
    fresh.set_state(saved)
    assert fresh.world.ever_in == {egg: {"Fridge"}}


def test_slices_made_inside_a_receptacle_are_recorded_at_once(env: HouseEnv) -> None:
    i = ids(env)
    apple, knife, fridge = i["Apple"], i["Knife"], i["Fridge"]
    act(env, "PickupObject", apple)
    act(env, "OpenObject", fridge)
    act(env, "PutObject", fridge)
    act(env, "PickupObject", knife)
    act(env, "SliceObject", apple)
    pieces = [o for o in env.world.objects if o.startswith(f"{apple}|AppleSliced_")]
    assert pieces and all(env.world.ever_in[p] == {"Fridge"} for p in pieces)


def test_what_a_carried_container_holds_goes_in_with_it() -> None:
    house = make_kitchen()
    counter = next(o for o in house.objects if o.object_type == "CounterTop")
    house.objects.append(SceneObject("Bowl|+02.00|+01.00|+04.45", "Bowl", 2.0, 4.45, counter.top,
                                     0.18, 0.08, 0.18, parent_id=counter.object_id, room_id="room|0"))
    env = HouseEnv(width=160, height=160)
    env.reset(house)
    i = ids(env)
    apple, bowl, mw = i["Apple"], i["Bowl"], i["Microwave"]
    act(env, "PickupObject", apple)
    act(env, "PutObject", bowl)
    act(env, "PickupObject", bowl)
    act(env, "OpenObject", mw)
    act(env, "PutObject", mw)
    assert env.world.ever_in[apple] == env.world.ever_in[bowl] == {"Microwave"}


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_generated_houses_score_every_task_type(seed: int) -> None:
    env = HouseEnv(width=64, height=64)
    env.reset(generate_house(seed))
    state = FinalState.from_env(env)
    assert len(state.objects) == len(env.world.objects) and state.inventory == ()
    for task in TASK_TYPES:
        for rules in ("paper", "correct"):
            result = check_goals(task, P("Apple", "CounterTop", "Bowl", "DeskLamp"), state,
                                 rules=rules)  # type: ignore[arg-type]
            assert result.total == TS[task]
