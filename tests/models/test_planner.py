"""The offline planner: step sequences per task type, grounding in the map, substitution when absent."""

from __future__ import annotations

import pytest

from eif_agent.models.base import FrontierView, KnownObjectView, MapView, PlanStep
from eif_agent.models.offline_controller import OfflineController
from eif_agent.models.offline_planner import OfflinePlanner


@pytest.fixture(scope="module")
def planner(embedder) -> OfflinePlanner:
    return OfflinePlanner(embedder=embedder)


def obj(handle: str, d: float = 2.0, x: float = 0.0, z: float = 0.0) -> KnownObjectView:
    return KnownObjectView(handle=handle, object_type=handle.rsplit("_", 1)[0], x=x, z=z, distance_m=d)


def view(*objects: KnownObjectView, exhausted: bool = False, frontier: bool = True) -> MapView:
    fronts = [FrontierView(id=0, label="A", centroid_xz=(3.0, 3.0), size=40, distance_m=4.0)] if frontier else []
    return MapView(known_objects=list(objects), frontiers=fronts, exhausted=exhausted, step=3)


def run(planner: OfflinePlanner, text: str, mv: MapView) -> list[PlanStep]:
    done: list[PlanStep] = []
    for _ in range(40):
        step = planner.next_step(text, done, mv)
        if step.done:
            return [*done, step]
        done.append(step)
    raise AssertionError("plan did not end")


def texts(steps: list[PlanStep]) -> list[str]:
    return [s.text.split(". ", 1)[1] for s in steps]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("Move the tomato to the dining table",
         ["Go to the Tomato", "Pick up the Tomato", "Go to the DiningTable", "Put the Tomato on the DiningTable"]),
        ("Heat a potato and put it on the counter",
         ["Go to the Potato", "Pick up the Potato", "Go to the Microwave", "Heat the Potato",
          "Go to the CounterTop", "Put the Potato on the CounterTop"]),
        ("Chill the apple and leave it on the desk",
         ["Go to the Apple", "Pick up the Apple", "Go to the Fridge", "Cool the Apple", "Go to the Desk",
          "Put the Apple on the Desk"]),
        ("Wash the mug and put it in the cabinet",
         ["Go to the Mug", "Pick up the Mug", "Go to the SinkBasin", "Clean the Mug", "Go to the Cabinet",
          "Put the Mug in the Cabinet"]),
        ("Put the pen in a mug and then move the mug to the desk",
         ["Go to the Pen", "Pick up the Pen", "Go to the Mug", "Put the Pen in the Mug", "Pick up the Mug",
          "Go to the Desk", "Put the Mug on the Desk"]),
        ("Examine the book under the floor lamp",
         ["Go to the Book", "Pick up the Book", "Go to the FloorLamp", "Turn on the FloorLamp"]),
        ("Put two candles on the shelf",
         ["Go to the Candle", "Pick up the Candle", "Go to the Shelf", "Put the Candle on the Shelf"] * 2),
        ("Slice the bread and put it on the plate",
         ["Go to the Knife", "Pick up the Knife", "Go to the Bread", "Slice the Bread", "Go to the CounterTop",
          "Put the Knife on the CounterTop", "Go to the BreadSliced", "Pick up the BreadSliced", "Go to the Plate",
          "Put the BreadSliced on the Plate"]),
    ],
)
def test_step_sequences(planner: OfflinePlanner, text: str, expected: list[str]) -> None:
    steps = run(planner, text, view())
    assert texts(steps) == [*expected, "Task completed."]
    assert [s.index for s in steps] == list(range(1, len(steps) + 1))
    assert steps[0].text.startswith("Step 1. ") and steps[-1].action == "done" and steps[-1].done


def test_abstract_goal_is_planned_through_its_subgoals(planner: OfflinePlanner) -> None:
    steps = run(planner, "I'm thirsty", view())
    assert texts(steps)[:2] == ["Go to the Mug", "Pick up the Mug"] and steps[0].alternatives[:1] == ["Cup"]


def test_the_first_named_place_is_waited_for_but_any_vessel_will_do(planner: OfflinePlanner) -> None:
    """A drink goes to the DiningTable, its first place, while the house is explored; a seen CounterTop
    serves only once the table is known absent. The vessel is the first drinkware class seen."""
    mv = view(obj("Cup_1", 1.0), obj("CounterTop_1", 2.0))
    steps = run(planner, "I'm thirsty", mv)
    put = next(s for s in steps if s.action == "put")
    assert steps[0].target == "Cup_1"  # not the unseen Mug named first
    assert put.receptacle == "DiningTable" and not put.alternatives
    done = run(planner, "I'm thirsty", mv.model_copy(update={"exhausted": True}))
    assert next(s for s in done if s.action == "put").receptacle == "CounterTop_1"
    seen = run(planner, "I'm thirsty", view(obj("Cup_1", 1.0), obj("CounterTop_1", 2.0), obj("DiningTable_1", 9.0)))
    assert next(s for s in seen if s.action == "put").receptacle == "DiningTable_1"


def test_seen_objects_are_grounded_by_handle(planner: OfflinePlanner) -> None:
    mv = view(obj("Tomato_1", 3.0), obj("Tomato_2", 1.0), obj("DiningTable_1", 4.0))
    steps = run(planner, "Move the tomato to the dining table", mv)
    assert [(s.action, s.target, s.receptacle) for s in steps[:4]] == [
        ("navigate", "Tomato_2", None), ("pickup", "Tomato_2", None),
        ("navigate", "DiningTable_1", None), ("put", "Tomato_2", "DiningTable_1")]
    assert steps[0].bindings == {"object": "Tomato_2"}


def test_unseen_class_is_kept_while_exploring(planner: OfflinePlanner) -> None:
    step = planner.next_step("Put the mug on the sofa", [], view(obj("Cup_1")))
    assert (step.target, step.substitution) == ("Mug", None)


def test_substitutes_a_seen_object_when_the_named_one_is_absent(planner: OfflinePlanner) -> None:
    mv = view(obj("Mug_1", 2.0), obj("DiningTable_1"), exhausted=True)
    step = planner.next_step("Bring a cup to the dining table", [], mv)
    assert step.target == "Mug_1" and step.substitution is not None
    assert (step.substitution.wanted, step.substitution.used_type) == ("Cup", "Mug")
    assert "no Cup found" in step.text and "Mug" in step.text
    # the choice sticks: later steps read it back from the done steps
    steps = run(planner, "Bring a cup to the dining table", mv)
    assert steps[3].action == "put" and steps[3].target == "Mug_1"


def test_no_substitute_while_a_usual_keeper_is_unopened(planner: OfflinePlanner) -> None:
    """Explored is not searched: a cup may still be in the cabinet nobody opened."""
    cabinet = obj("Cabinet_1", 3.0)
    mv = view(obj("Mug_1", 2.0), obj("DiningTable_1"), cabinet, exhausted=True)
    step = planner.next_step("Bring a cup to the dining table", [], mv)
    assert (step.target, step.substitution) == ("Cup", None)
    # the controller's search opens that cabinet next
    act = OfflineController(use_embeddings=False).act(step, [], mv)
    assert (act.kind, act.target) == ("navigate", "Cabinet_1") and "often keeps" in act.reason
    for looked in ({"searched": ["Cabinet_1"]}, {"unusable": ["Cabinet_1"]}):  # looked into, or given up
        step = planner.next_step("Bring a cup to the dining table", [], mv.model_copy(update=looked))
        assert step.target == "Mug_1" and step.substitution is not None
    # a drawer keeps no cups: it does not hold the substitution back
    drawer = view(obj("Mug_1", 2.0), obj("DiningTable_1"), obj("Drawer_1", 1.0), exhausted=True)
    assert planner.next_step("Bring a cup to the dining table", [], drawer).target == "Mug_1"


def test_receptacle_substitute_must_accept_the_object(planner: OfflinePlanner) -> None:
    # no coffee table: a side table serves; a Toaster (seen, similar words? no) never would
    mv = view(obj("Book_1", 1.0), obj("Toaster_1", 1.0), obj("SideTable_1", 5.0), frontier=False)
    steps = run(planner, "Put the book on the coffee table", mv)
    put = steps[3]
    assert put.receptacle == "SideTable_1" and put.substitution.wanted == "CoffeeTable"
    assert put.text.endswith("Put the Book on the SideTable (no CoffeeTable found; the SideTable serves the same use)")


def test_no_substitute_without_a_fitting_object(planner: OfflinePlanner) -> None:
    mv = view(obj("Sofa_1"), exhausted=True)
    step = planner.next_step("Heat the egg", [], mv)
    assert step.target == "Egg" and step.substitution is None


def test_pick_two_uses_two_different_objects(planner: OfflinePlanner) -> None:
    mv = view(obj("Candle_1", 1.0), obj("Candle_2", 2.0), obj("Shelf_1"))
    steps = run(planner, "Put two candles on the shelf", mv)
    picked = [s.target for s in steps if s.action == "pickup"]
    assert picked == ["Candle_1", "Candle_2"]


def test_the_second_of_two_is_never_the_first_one_again(planner: OfflinePlanner, embedder) -> None:
    """With one candle seen (and delivered), the second candle is a class to search for, not Candle_1."""
    mv = view(obj("Candle_1", 0.5), obj("CoffeeTable_1", 0.5))
    done: list[PlanStep] = []
    for _ in range(4):  # go to / pick up / go to the table / put: the first unit
        done.append(planner.next_step("Put two candles on the coffee table", done, mv))
    second = planner.next_step("Put two candles on the coffee table", done, mv)
    assert (second.action, second.target, second.exclude) == ("navigate", "Candle", ["Candle_1"])
    # and the controller explores for another rather than walking back to the one on the table
    act = OfflineController(embedder=embedder).act(second, [], mv)
    assert act.kind == "explore" and act.target != "Candle_1"
    assert OfflineController(embedder=embedder).act(second.model_copy(update={"exclude": []}), [], mv).target \
        == "Candle_1"  # without the exclusion it would fetch it back (what it did before)


def test_two_objects_for_one_place_go_into_the_same_receptacle(planner: OfflinePlanner) -> None:
    """The second cell phone goes on the counter top the first went on, though another is nearer by then."""
    counter_1, phone_1, phone_2 = obj("CounterTop_1", 1.0), obj("CellPhone_1", 1.5), obj("CellPhone_2", 3.0)
    text = "Put two cell phones on the counter top"
    done: list[PlanStep] = []
    for _ in range(4):  # the first unit, with CounterTop_1 nearest
        done.append(planner.next_step(text, done, view(counter_1, phone_1, phone_2)))
    moved = view(obj("CounterTop_1", 6.0), obj("CounterTop_2", 0.5), phone_2)  # the agent walked on
    rest = [planner.next_step(text, done, moved)]
    while not rest[-1].done:
        rest.append(planner.next_step(text, [*done, *rest], moved))
    puts = [s.receptacle for s in [*done, *rest] if s.action == "put"]
    assert puts == ["CounterTop_1", "CounterTop_1"]


def test_patience_turns_unseen_into_absent(embedder) -> None:
    p = OfflinePlanner(embedder=embedder, patience=10)
    mv = view(obj("Mug_1")).model_copy(update={"step": 12})
    assert p.next_step("Fetch the cup", [], mv).target == "Mug_1"


def test_plain_string_done_steps_are_accepted(planner: OfflinePlanner) -> None:
    step = planner.next_step("Move the tomato to the dining table", ["Step 1. Go to the Tomato"], view())
    assert step.index == 2 and step.action == "pickup"


def test_a_named_receptacle_is_used_and_a_non_receptacle_replaced_at_once(planner: OfflinePlanner) -> None:
    # ALFRED's table lists no Apple for a Sofa, but puts go with forceAction: the named sofa is used
    mv = view(obj("Apple_1", 1.0), obj("Sofa_1", 2.0), obj("CoffeeTable_1", 3.0))
    put = run(planner, "Put the apple on the sofa", mv)[3]
    assert put.receptacle == "Sofa_1" and put.substitution is None
    # a Television holds nothing at all: waiting would not help, so a stand-in is chosen at once
    mv = view(obj("Apple_1", 1.0), obj("Television_1", 2.0), obj("CoffeeTable_1", 3.0))
    put = run(planner, "Put the apple on the television", mv)[3]
    assert put.receptacle == "CoffeeTable_1" and put.substitution.why == "infeasible"
    assert "a Television does not take an Apple; the CoffeeTable serves instead" in put.text


def test_a_stand_in_must_survive_the_treatment(planner: OfflinePlanner) -> None:
    # "bottle" is near "soap bottle" in words, but a SoapBottle cannot go into the Fridge to chill
    mv = view(obj("SoapBottle_1", 1.0), obj("WineBottle_1", 4.0), exhausted=True)
    step = planner.next_step("Chill a bottle", [], mv)
    assert step.target == "WineBottle_1" and step.substitution.used_type == "WineBottle"


def test_unusable_receptacle_is_replaced(planner: OfflinePlanner) -> None:
    mv = view(obj("Cup_1", 1.0), obj("Dresser_1", 2.0), obj("SideTable_1", 3.0), exhausted=True)
    done = run(planner, "Put the cup on the dresser", mv)[:3]  # went to Dresser_1, which proved full
    full = mv.model_copy(update={"unusable": ["Dresser_1"]})
    put = planner.next_step("Put the cup on the dresser", done, full)
    assert put.receptacle == "SideTable_1" and put.substitution.why == "unusable"
    assert "the Dresser cannot be used" in put.text


def inside(handle: str, receptacle: str, d: float = 1.0) -> KnownObjectView:
    return obj(handle, d).model_copy(update={"inside_opened_receptacle": True, "receptacle": receptacle})


def test_an_item_from_the_fridge_is_one_seen_inside_it(planner: OfflinePlanner) -> None:
    text = "Retrieve an item from the fridge and place it on the dining table"
    loose = obj("Apple_1", 0.5)  # nearer, but on the counter: not what was asked for
    done: list[PlanStep] = []
    mv = view(obj("Fridge_1"), loose, obj("DiningTable_1"))
    for want in ("Go to the Fridge", "Open the Fridge"):
        step = planner.next_step(text, done, mv)
        assert step.text.endswith(want) and step.target == "Fridge_1"
        done.append(step)
    # opened but not looked into yet: wait for the look inside instead of taking the loose apple
    assert planner.next_step(text, done, mv).target == "Apple"
    mv = view(obj("Fridge_1"), loose, inside("Egg_1", "Fridge_1"), obj("DiningTable_1")).model_copy(
        update={"opened": ["Fridge_1"], "searched": ["Fridge_1"]})
    step = planner.next_step(text, done, mv)
    assert step.text.endswith("Go to the Egg") and step.target == "Egg_1"
    assert texts(run(planner, text, mv))[2:] == ["Go to the Egg", "Pick up the Egg", "Go to the DiningTable",
                                                "Put the Egg on the DiningTable", "Task completed."]


def test_an_empty_source_lets_any_instance_serve(planner: OfflinePlanner) -> None:
    text = "Retrieve an item from the fridge and place it on the dining table"
    mv = view(obj("Fridge_1"), obj("Apple_1"), obj("DiningTable_1")).model_copy(
        update={"opened": ["Fridge_1"], "searched": ["Fridge_1"]})
    steps = run(planner, text, mv)
    assert texts(steps)[2:4] == ["Go to the Apple", "Pick up the Apple"] and steps[2].target == "Apple_1"


TIDY = "Tidy up: put the small things lying around into a box."


def test_tidying_puts_every_loose_item_seen_into_the_one_box(planner: OfflinePlanner) -> None:
    """Three items seen, three put away, all in the box the first went into; then the task ends."""
    mv = view(obj("Pencil_1", 1.0), obj("CellPhone_1", 2.0), obj("Book_1", 3.0), obj("Box_1", 1.5),
              obj("Box_2", 5.0))
    steps = run(planner, TIDY, mv)
    assert [s.target for s in steps if s.action == "pickup"] == ["Pencil_1", "CellPhone_1", "Book_1"]
    assert {s.receptacle for s in steps if s.action == "put"} == {"Box_1"}
    assert steps[-1].text.endswith("Task completed.")


def test_tidying_does_not_search_the_house_for_a_second_item(planner: OfflinePlanner) -> None:
    """The first item is searched for; the optional ones end the task when nothing else is seen."""
    assert planner.next_step(TIDY, [], view(obj("Box_1"))).target == "KeyChain"  # nothing seen: explore
    steps = run(planner, TIDY, view(obj("Watch_1", 1.0), obj("Box_1", 2.0)))
    assert [s.target for s in steps if s.action == "pickup"] == ["Watch_1"]
    assert steps[-1].done and "no other KeyChain, CreditCard, Pencil, … seen" in steps[-1].text


def test_tidying_leaves_what_is_already_in_the_box(planner: OfflinePlanner) -> None:
    in_box = KnownObjectView(handle="Pen_1", object_type="Pen", x=0.0, z=0.0, distance_m=1.5,
                             inside_opened_receptacle=True, receptacle="Box_1")
    steps = run(planner, TIDY, view(obj("Pencil_1", 1.0), in_box, obj("Box_1", 1.5)))
    assert [s.target for s in steps if s.action == "pickup"] == ["Pencil_1"]


def test_optional_units_come_after_the_ones_that_must_happen(planner: OfflinePlanner) -> None:
    """ "Tidy up … and then turn on the TV": skipping the 2nd item (by ending the task) keeps the TV."""
    steps = run(planner, "Tidy up the room and then turn on the television.",
                view(obj("Pencil_1", 1.0), obj("Box_1", 1.5), obj("Television_1", 3.0)))
    assert [s.action for s in steps if s.action in ("pickup", "put", "toggle_on")] == ["pickup", "put",
                                                                                      "toggle_on"]
