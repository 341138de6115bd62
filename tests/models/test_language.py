"""Instruction parsing: every task type in phrasings written for these tests, names, abstract goals."""

from __future__ import annotations

import pytest

from eif_agent.models.goal import Goal, classify
from eif_agent.models.language import COMMONSENSE_THRESHOLD, match_commonsense, parse_instruction
from eif_agent.models.names import find_mentions, singular, tokenize


def parse(text: str, embedder) -> Goal:
    return parse_instruction(text, embedder=embedder)


# ------------------------------------------------------------------ names
def test_tokenize_splits_camel_case_and_reduces_plurals() -> None:
    assert tokenize("Put the SprayBottle on the TVStand.") == ["put", "the", "spray", "bottle", "on", "the", "tv",
                                                              "stand", "."]
    assert [singular(w) for w in ("tomatoes", "knives", "boxes", "dishes", "glasses")] == [
        "tomato", "knife", "box", "dishes", "glass"]  # "dishes" is a category noun in its own right


def test_names_resolve_through_aliases_and_keep_ambiguity() -> None:
    mentions = find_mentions(tokenize("the fridge, the microwave oven, the kitchen counter and a table"))
    assert [m.classes for m in mentions] == [
        ("Fridge",), ("Microwave",), ("CounterTop",), ("DiningTable", "CoffeeTable", "SideTable")]


def test_paraphrase_resolved_by_embedding_only_above_threshold(embedder) -> None:
    mentions = find_mentions(tokenize("carry the novel to the couch"), embedder)
    assert [(m.classes[0], m.source) for m in mentions] == [("Book", "embedding"), ("Sofa", "rules")]
    # generic words never become a type, however near one they are
    assert not find_mentions(tokenize("move the thing to the place"), embedder)


# ------------------------------------------------------------ ALFRED types
@pytest.mark.parametrize(
    ("text", "task", "obj", "parent"),
    [
        ("Could you move a spoon onto the counter?", "pick_and_place_simple", "Spoon", "CounterTop"),
        ("Leave the keys in the drawer", "pick_and_place_simple", "KeyChain", "Drawer"),
        ("Microwave a potato and then leave it on the kitchen table", "pick_heat_then_place_in_recep",
         "Potato", "DiningTable"),
        ("Warm up some bread in the oven, then put it on the desk", "pick_heat_then_place_in_recep",
         "Bread", "Desk"),
        ("Chill the lettuce and set it on the countertop", "pick_cool_then_place_in_recep", "Lettuce",
         "CounterTop"),
        ("Put a cold tomato on the dining table", "pick_cool_then_place_in_recep", "Tomato", "DiningTable"),
        ("Rinse off the fork and drop it in the drawer", "pick_clean_then_place_in_recep", "Fork", "Drawer"),
        ("Scrub the pan and then store it in the cupboard", "pick_clean_then_place_in_recep", "Pan", "Cabinet"),
    ],
)
def test_single_object_types(text: str, task: str, obj: str, parent: str, embedder) -> None:
    g = parse(text, embedder)
    assert (g.task_type, g.object_target, g.parent_target) == (task, obj, parent)


def test_treatment_appliance_is_not_the_destination(embedder) -> None:
    g = parse("Cook the egg in the microwave and then put it in the fridge", embedder)
    assert (g.task_type, g.parent_target, g.treatments) == ("pick_heat_then_place_in_recep", "Fridge", ["heat"])
    g = parse("Cool an apple in the fridge", embedder)
    assert g.parent_target is None and g.treatments == ["cool"]


def test_movable_receptacle(embedder) -> None:
    for text in ("Drop the pencil into a mug, then carry the mug over to the desk",
                 "Bring the pencil to the desk using a mug"):
        g = parse(text, embedder)
        assert (g.task_type, g.object_target, g.mrecep_target, g.parent_target) == (
            "pick_and_place_with_movable_recep", "Pencil", "Mug", "Desk"), text


def test_a_treatment_keeps_its_movable_receptacle(embedder) -> None:
    g = parse("Wash a fork, put it in a pot and put the pot in the cabinet.", embedder)
    assert (g.object_target, g.treatments, g.mrecep_target, g.parent_target) == ("Fork", ["clean"], "Pot", "Cabinet")
    g = parse("Heat the potato in the microwave then place it in the fridge", embedder)  # no vessel: none invented
    assert (g.mrecep_target, g.parent_target) == (None, "Fridge")


def test_several_objects_keep_the_switch_the_request_ends_or_starts_with(embedder) -> None:
    g = parse("Put the dish sponge, the pot and the salt shaker on the side table, then turn on the floor lamp.",
              embedder)
    units = g.units()
    assert [u.object_target for u in units] == ["DishSponge", "Pot", "SaltShaker"]
    assert [u.toggle_when for u in units] == [None, None, "after"] and units[-1].toggle_candidates == ["FloorLamp"]
    g = parse("Turn on the desk lamp, then put the cup and the pan in the cabinet.", embedder)
    assert [u.toggle_when for u in g.units()] == ["before", None] and g.units()[0].toggle_candidates == ["DeskLamp"]


def test_pick_two(embedder) -> None:
    g = parse("Set two candles on the shelf", embedder)
    assert g.task_type == "pick_two_obj_and_place"
    assert [(u.object_target, u.parent_target) for u in g.units()] == [("Candle", "Shelf"), ("Candle", "Shelf")]
    g = parse("Put the watch on the bed and the phone on the sofa", embedder)
    assert [(u.object_target, u.parent_target) for u in g.units()] == [("Watch", "Bed"), ("CellPhone", "Sofa")]
    g = parse("Pick up the cup and put the cup on the desk", embedder)  # the same cup, named twice
    assert g.task_type == "pick_and_place_simple"
    for text in ("Place both laptops on the sofa", "Put both of the apples in the fridge",
                 "Put a couple of mugs on the desk", "Set a pair of candles on the shelf"):
        g = parse(text, embedder)  # "both" and "couple" ask for two of one class, as "two" does
        assert g.task_type == "pick_two_obj_and_place", text
        assert len(g.units()) == 2 and g.units()[0].object_target == g.units()[1].object_target, text
    g = parse("Pick up both the vase and the statue and put them on the side table", embedder)
    assert [u.object_target for u in g.units()] == ["Vase", "Statue"]  # "both" joins two names: one of each


def test_look_at_in_light(embedder) -> None:
    g = parse("Hold the alarm clock and look at it by the light of the floor lamp", embedder)
    assert (g.task_type, g.object_target, g.toggle_target, g.parent_target) == (
        "look_at_obj_in_light", "AlarmClock", "FloorLamp", None)
    g = parse("Examine a vase under the lamp", embedder)
    assert g.task_type == "look_at_obj_in_light" and g.toggle_candidates == ["DeskLamp", "FloorLamp"]


def test_sliced_and_its_order(embedder) -> None:
    g = parse("Slice an apple and put a piece on the plate", embedder)
    assert g.sliced and not g.slice_after_place and g.task_type == "pick_and_place_simple"
    g = parse("Place the tomato on the counter and then cut it", embedder)
    assert g.sliced and g.slice_after_place and g.task_type == "abstract"
    assert parse("Cut the tomato after putting it on the counter", embedder).slice_after_place


def test_composites_are_abstract_but_concrete(embedder) -> None:
    g = parse("Wash a potato, then heat it and put it on the table", embedder)
    assert g.task_type == "abstract" and g.treatments == ["clean", "heat"] and g.object_target == "Potato"
    g = parse("Clean an object and cool it", embedder)  # "an object": whatever affords both
    assert g.source == "affordance" and {"Apple", "Tomato"} <= set(g.object_candidates)
    assert "Knife" not in g.object_candidates  # the Fridge does not take knives


# --------------------------------------------------------------- abstract
@pytest.mark.parametrize(
    ("text", "key"),
    [("I could really use something to drink", "drink"), ("Fix me a quick breakfast", "breakfast"),
     ("I'm starving", "snack"), ("Please make dinner tonight", "meal"), ("Toss together a green salad", "salad"),
     ("This living room is a mess, tidy it", "tidy"), ("Please wash up after dinner", "dishes"),
     ("It is pitch dark here", "light")],
)
def test_abstract_goals_expand_through_commonsense(text: str, key: str, embedder) -> None:
    g = parse(text, embedder)
    assert g.task_type == "abstract" and g.commonsense_key == key and g.subgoals
    assert not g.is_empty()


def test_drink_expands_to_a_vessel_on_a_table_and_keeps_the_cue(embedder) -> None:
    g = parse("I'm so thirsty", embedder)
    (unit,) = g.units()
    assert unit.object_candidates[:2] == ["Mug", "Cup"] and unit.parent_target == "DiningTable"
    assert unit.treatments == ["clean"]  # filled under the running tap (the simulator fills it)
    g = parse("Get me a cold drink", embedder)  # a kind of thing: rules + the entry's table and fill
    assert g.treatments == ["clean", "cool"] and "Mug" in g.object_candidates and g.parent_target == "DiningTable"


def test_a_matched_entry_lends_slicing_washing_and_its_own_classes(embedder) -> None:
    """A sentence naming a kind of thing but no destination borrows the entry's treatments, slicing,
    receptacles and (for a word broader than the entry's list) the classes the entry means."""
    (unit,) = parse("Cut up a salad ingredient for me", embedder).units()
    assert unit.object_candidates[:3] == ["Lettuce", "Tomato", "Potato"]  # a salad vegetable, not any food
    assert unit.sliced and unit.treatments == ["clean"]
    assert unit.parent_candidates[0] == "CounterTop"  # ingredients are worked on at the counter
    (unit,) = parse("Put together a fruit salad", embedder).units()
    assert unit.object_candidates[0] == "Apple"  # "fruit" is no broader than the salad's list: kept
    assert unit.sliced and unit.treatments == ["clean"] and unit.parent_candidates[0] == "DiningTable"


def test_ingredients_used_as_an_instrument_do_not_move_the_dish(embedder) -> None:
    """ "Cook dinner with the ingredients": the dinner is served where meals go, not on the counter."""
    g = parse("Cook a hot dinner with the ingredients you have", embedder)
    assert g.units()[0].parent_candidates[0] == "DiningTable"
    g = parse("Get the ingredients ready", embedder)
    assert g.units()[0].parent_candidates[0] == "CounterTop"


def test_two_wishes_become_two_subgoals(embedder) -> None:
    g = parse("Make me a snack and then switch on the television", embedder)
    units = g.units()
    assert units[0].commonsense_key == "snack" and units[-1].toggle_target == "Television"


def test_tidying_means_every_loose_item_into_one_container(embedder) -> None:
    """The first item must happen; up to two more only if already seen (``optional``), smallest first."""
    units = parse("Tidy up: put the small things lying around into a box.", embedder).units()
    assert [u.optional for u in units] == [False, True, True]
    assert {tuple(u.parent_candidates) for u in units} == {("Box",)}
    assert units[0].object_candidates[0] == "KeyChain" and units[0].object_candidates[-1] == "Book"
    units = parse("Tidy up the room and then turn on the television.", embedder).units()
    assert [bool(u.toggle_candidates) for u in units] == [False, True, False, False]  # optional ones last


@pytest.mark.parametrize("text", ["Preparing and storing items in the designated box",
                                  "Prepare the box for storing the items lying around"])
def test_a_box_for_storing_is_where_things_go(text: str, embedder) -> None:
    units = parse(text, embedder).units()
    assert units[0].parent_candidates == ["Box"] and "Box" not in units[0].object_candidates
    # a place verb keeps the box the thing carried
    assert parse("Put the box for storing on the table.", embedder).object_target == "Box"


def test_a_dish_is_any_washable_tableware(embedder) -> None:
    g = parse("Clean a dish and put it back in the cabinet.", embedder)
    assert g.object_candidates[0] == "Plate" and {"Bowl", "Cup", "Mug"} <= set(g.object_candidates)


def test_commonsense_threshold_rejects_concrete_requests(embedder) -> None:
    for text in ("Put the apple on the table", "Open the drawer", "Find the laptop"):
        key, score = match_commonsense(text, embedder)
        assert key is None and score < COMMONSENSE_THRESHOLD, (text, score)


def test_rules_only_mode_needs_no_encoder() -> None:
    g = parse_instruction("Heat the egg and put it on the counter", use_embeddings=False)
    assert g.task_type == "pick_heat_then_place_in_recep"
    assert parse_instruction("I am thirsty", use_embeddings=False).is_empty()


def test_goal_is_json_safe_and_classify_is_stable(embedder) -> None:
    g = parse("Put two apples on the table", embedder)
    again = Goal.model_validate_json(g.model_dump_json())
    assert again == g and classify(again) == g.task_type


@pytest.mark.parametrize(
    ("text", "first", "kinds"),
    [
        ("Could you warm up something to eat and serve it on the desk?", "Apple", {"Apple", "Bread", "Egg"}),
        ("Bring me something to read and give me some light.", "Book", {"Book", "Newspaper"}),
        ("Wash something fresh and keep it cold for later.", "Apple", {"Apple", "Tomato", "Lettuce"}),
        ("I want something cold to eat at the side table.", "Apple", {"Apple", "Tomato", "Lettuce"}),
        ("I'd like something nice and warm to eat.", "Apple", {"Apple", "Bread", "Egg"}),
    ],
)
def test_a_purpose_word_says_what_kind_of_something(text: str, first: str, kinds: set[str], embedder) -> None:
    g = parse(text, embedder)
    assert g.object_target == first and kinds <= set(g.object_candidates)
    assert not {"Mug", "Cup", "Bottle"} & set(g.object_candidates)  # "something" alone would allow them


@pytest.mark.parametrize(("text", "wanted", "dropped"), [("Get me something cold to eat.", "cool", "heat"),
                                                       ("Get me a hot snack.", "heat", "cool")])
def test_the_sentence_temperature_wins_over_the_common_sense_entry(text: str, wanted: str, dropped: str,
                                                                   embedder) -> None:
    g = parse(text, embedder)  # the snack entry heats; "cold" means it is chilled instead, not both
    assert wanted in g.treatments and dropped not in g.treatments


def test_reading_in_the_dark_is_reading_under_a_lamp(embedder) -> None:
    g = parse("I want to read something, but it is too dark.", embedder)
    assert g.task_type == "look_at_obj_in_light" and g.object_candidates == ["Book", "Newspaper"]
    assert g.toggle_candidates and g.toggle_when == "holding"


def test_a_drink_is_filled_before_it_is_chilled_or_served(embedder) -> None:
    g = parse("I need a drink on the coffee table.", embedder)
    assert g.treatments == ["clean"] and g.parent_target == "CoffeeTable" and g.object_target == "Mug"
    assert parse("Put a cold drink on the desk.", embedder).treatments == ["clean", "cool"]
    assert parse("Put the mug on the desk.", embedder).treatments == []  # a named vessel is just carried


def test_a_kind_of_thing_from_a_closed_receptacle_is_taken_out_of_it(embedder) -> None:
    g = parse("Retrieve an item from the fridge and place it on the dining table", embedder)
    assert g.object_from == ["Fridge"] and g.parent_target == "DiningTable"
    assert parse("Take something out of the drawer and put it on the bed.", embedder).object_from == ["Drawer"]
    # a named class is the object itself, and an open surface is no container to look into
    assert parse("Retrieve the tomato from the fridge and set it on the table.", embedder).object_from == []
    assert parse("Take a fruit off the counter and put it in the bowl.", embedder).object_from == []
    # a common-sense expansion ("a snack") keeps the source on each subgoal
    snack = parse("Get me a snack from the fridge and put it on the table.", embedder)
    assert snack.subgoals and all(sg.object_from == ["Fridge"] for sg in snack.subgoals)
    assert all(sg.object_from == [] for sg in parse("Get me a snack.", embedder).subgoals)
