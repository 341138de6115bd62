"""The small tables of household common sense the offline models use, each entry with its reason.

A language model carries this knowledge implicitly; the offline backends
need it written down. Every table is deliberately small and documented in
``docs/models.md``. They were written as common sense, not from the
benchmark. Its instructions measure the parser, with one exception: four rules
were revised after reading hard_dev's failures. They are salad washing, an
entry's slicing and classes lent to a kind-of-thing word, and ingredients at the
counter (docs/models.md, "Parser accuracy").

- :data:`COMMONSENSE`: abstract goals ("I'm thirsty", "make breakfast") →
  concrete subgoals. An instruction is matched to an entry by sentence
  embedding against the entry's example phrases (written for this table).
- :data:`CATEGORY_NOUNS`: words that name a kind of thing, not a catalog
  type ("fruit", "a drink") → the catalog types that are one.
- :data:`CATEGORY_PLACES`: where a kind of thing is worked on when the
  sentence names no destination (ingredients: the CounterTop).
- :data:`PURPOSE_KINDS`: words beside "something" that say what kind of
  thing it is ("something to eat", "read something", "something fresh").
- :data:`CATEGORY_TREATMENTS`: what a kind-of-thing word needs done to be
  that thing (a drink is a vessel filled at the tap).
- :data:`EQUIVALENTS`: which seen object serves the same use when the named
  one is absent (the paper's substitution, e.g. a Mug for a Cup).
- :data:`STORAGE`: which closed receptacles usually hide which objects
  (food in a Fridge, cutlery in a Drawer); used only together with the
  catalog's ``receives`` relation, so it never proposes a container the
  simulator would refuse.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

FOOD = ("Apple", "Bread", "Egg", "Lettuce", "Potato", "Tomato")
DRINKWARE = ("Mug", "Cup", "Bottle", "WineBottle")
EATING_SURFACES = ("DiningTable", "CounterTop", "CoffeeTable")
#: Small things that lie around and belong in a box or drawer, smallest first (catalog sizes).
LOOSE_ITEMS = ("KeyChain", "CreditCard", "Pencil", "Pen", "CellPhone", "Watch", "RemoteControl", "Book")
#: How many loose items one "tidy up" puts away at most (the 2nd and later only if already seen).
TIDY_ITEMS = 3


@dataclass(frozen=True)
class CommonsenseEntry:
    """One abstract goal: example phrases to match, the subgoals it means, and why."""

    phrases: tuple[str, ...]
    subgoals: tuple[dict[str, Any], ...]
    why: str


#: Abstract goal → concrete subgoals (fields of :class:`~eif_agent.models.goal.Goal`).
#: Candidates are in preference order; the planner grounds the first object class seen, and waits
#: for the first place while exploring (models/grounding.py).
COMMONSENSE: dict[str, CommonsenseEntry] = {
    "drink": CommonsenseEntry(
        phrases=("I am thirsty", "I need something to drink", "get me a drink", "pour me a glass of water",
                 "I would like a cup of coffee", "serve a beverage"),
        subgoals=({"task_type": "pick_clean_then_place_in_recep", "object_candidates": list(DRINKWARE),
                   "parent_candidates": list(EATING_SURFACES), "treatments": ["clean"]},),
        why="a drink needs a vessel people drink from (the catalog's fillable, pickupable types minus pots "
            "and kettles), rinsed and filled under the sink's running tap, brought to where people sit and eat",
    ),
    "breakfast": CommonsenseEntry(
        phrases=("make breakfast", "prepare a morning meal", "I want eggs for breakfast",
                 "cook something for breakfast"),
        subgoals=({"task_type": "pick_heat_then_place_in_recep", "object_candidates": ["Egg", "Bread", "Potato"],
                   "parent_candidates": list(EATING_SURFACES), "treatments": ["heat"]},),
        why="a cooked breakfast is a heated egg or bread served on the table; heating is the one cooking "
            "action the simulator has (the Microwave)",
    ),
    "snack": CommonsenseEntry(
        phrases=("I am hungry", "I want something to eat", "get me a snack", "bring me some food"),
        subgoals=({"task_type": "pick_and_place_simple", "object_candidates": ["Apple", "Bread", "Tomato", "Egg"],
                   "parent_candidates": list(EATING_SURFACES)},),
        why="hunger is met by food that can be eaten as it is, brought to the table",
    ),
    "meal": CommonsenseEntry(
        phrases=("cook dinner", "prepare a hot meal", "make lunch", "cook some food", "warm up some food"),
        subgoals=({"task_type": "pick_heat_then_place_in_recep", "object_candidates": ["Potato", "Egg", "Tomato",
                   "Bread"], "parent_candidates": list(EATING_SURFACES), "treatments": ["heat"]},),
        why="a hot meal is heated food on the table",
    ),
    "salad": CommonsenseEntry(
        phrases=("make a salad", "prepare a salad", "chop some greens", "cut vegetables for a salad"),
        subgoals=({"task_type": "pick_clean_then_place_in_recep", "object_candidates": ["Lettuce", "Tomato", "Potato"],
                   "parent_candidates": ["DiningTable", "CounterTop"], "sliced": True, "treatments": ["clean"]},),
        why="a salad is washed, sliced vegetables on a table (produce eaten raw is rinsed first); Lettuce and "
            "Tomato are the catalog's salad vegetables",
    ),
    "tidy": CommonsenseEntry(
        phrases=("tidy up the room", "clean up the mess", "put things away", "organize the items lying around",
                 "clear away the clutter"),
        subgoals=tuple({"task_type": "pick_and_place_simple", "object_candidates": list(LOOSE_ITEMS),
                        "parent_candidates": ["Box", "Drawer", "Shelf", "ShelvingUnit"], "optional": k > 0}
                       for k in range(TIDY_ITEMS)),
        why="tidying moves the small loose items into one container: every such item already seen, up to "
            f"{TIDY_ITEMS} (the first is searched for if none is seen). These are the small items ALFRED's Box and "
            "Drawer accept, smallest first, since the smaller fits any box (a Book may not)",
    ),
    "dishes": CommonsenseEntry(
        phrases=("wash the dishes", "clean the plates", "do the washing up", "rinse the cups"),
        subgoals=({"task_type": "pick_clean_then_place_in_recep", "object_candidates": ["Plate", "Bowl", "Mug",
                   "Cup"], "parent_candidates": ["CounterTop", "DiningTable"], "treatments": ["clean"]},),
        why="dishes are the dirtyable tableware (catalog: Bowl, Cup, Mug, Plate); washed in the sink and set "
            "down on the counter",
    ),
    "light": CommonsenseEntry(
        phrases=("it is too dark in here", "turn on a light", "I cannot see anything", "light up the room"),
        subgoals=({"task_type": "abstract", "toggle_candidates": ["FloorLamp", "DeskLamp"],
                   "toggle_when": "before"},),
        why="darkness is fixed by switching a lamp on",
    ),
}

#: Words naming a kind of thing → catalog types of that kind (preference order).
CATEGORY_NOUNS: dict[str, tuple[str, ...]] = {
    "fruit": ("Apple", "Tomato"),
    "vegetable": ("Lettuce", "Tomato", "Potato"),
    "veggie": ("Lettuce", "Tomato", "Potato"),
    "food": FOOD,
    "ingredient": FOOD,
    "produce": ("Apple", "Tomato", "Lettuce", "Potato"),
    "drink": DRINKWARE,
    "beverage": DRINKWARE,
    "dishes": ("Plate", "Bowl", "Mug", "Cup"),
    "dish": ("Plate", "Bowl", "Mug", "Cup"),  # "clean a dish": any piece of the washable tableware
    "tableware": ("Plate", "Bowl", "Cup", "Fork", "Spoon"),
    "crockery": ("Plate", "Bowl", "Mug", "Cup"),
    "cutlery": ("Fork", "Spoon", "Knife", "ButterKnife"),
    "silverware": ("Fork", "Spoon", "Knife", "ButterKnife"),
    "utensil": ("Fork", "Spoon", "Knife", "Spatula", "Ladle"),
}

#: A word beside a generic object ("something to eat", "read something", "something fresh") → the catalog
#: types of that kind, best first. Why: "something" alone affords anything pickupable; the purpose narrows it.
PURPOSE_KINDS: dict[str, tuple[str, ...]] = {
    "eat": FOOD,
    "edible": FOOD,
    "fresh": ("Apple", "Tomato", "Lettuce", "Potato", "Egg"),  # produce (and eggs); bread is not "fresh"
    "drink": DRINKWARE,
    "read": ("Book", "Newspaper"),
}

#: Kind-of-thing words whose things need a state change to be that thing: "a drink" is a vessel with
#: water in it, and the simulator fills what lies in a sink basin under a running faucet (the clean step).
CATEGORY_TREATMENTS: dict[str, tuple[str, ...]] = {
    "drink": ("clean",),
    "beverage": ("clean",),
}

#: Kind-of-thing words that say where the thing is worked on when the sentence names no destination:
#: ingredients are prepared on the kitchen's work surface ("prepare the ingredients by slicing them").
CATEGORY_PLACES: dict[str, tuple[str, ...]] = {
    "ingredient": ("CounterTop", "DiningTable"),
}

#: Class → classes that serve the same use, best first. Reasons (docs/models.md): same vessel use
#: (drinkware, bowls/plates, pots/pans), same surface use (tables, counters, stands), same
#: tool use (knives, lamps and other light sources, writing tools, paper goods, cloths).
EQUIVALENTS: dict[str, tuple[str, ...]] = {
    "Cup": ("Mug", "Bottle", "Bowl"),
    "Mug": ("Cup", "Bowl"),
    "Bottle": ("WineBottle", "Cup", "Mug"),
    "WineBottle": ("Bottle",),
    "Plate": ("Bowl",),
    "Bowl": ("Plate", "Pot"),
    "Pot": ("Pan", "Bowl"),
    "Pan": ("Pot",),
    "Knife": ("ButterKnife",),
    "ButterKnife": ("Knife",),
    "Fork": ("Spoon",),
    "Spoon": ("Fork", "Ladle"),
    # anything that gives light when switched on can stand in for a lamp
    "DeskLamp": ("FloorLamp", "Candle", "Television", "Laptop"),
    "FloorLamp": ("DeskLamp", "Candle", "Television", "Laptop"),
    "DiningTable": ("CounterTop", "CoffeeTable", "SideTable", "Desk"),
    "CoffeeTable": ("SideTable", "DiningTable"),
    "SideTable": ("CoffeeTable", "Desk", "Dresser", "DiningTable"),
    "CounterTop": ("DiningTable", "SideTable"),
    "Desk": ("DiningTable", "SideTable"),
    "Dresser": ("SideTable", "Desk", "ShelvingUnit"),
    "TVStand": ("SideTable", "Dresser", "CoffeeTable"),
    "Shelf": ("ShelvingUnit",),
    "ShelvingUnit": ("Shelf",),
    "Sofa": ("ArmChair", "Bed"),
    "ArmChair": ("Sofa", "Chair"),
    "Chair": ("Stool", "ArmChair"),
    "Stool": ("Chair",),
    "Drawer": ("Cabinet",),
    "Cabinet": ("Drawer",),
    "Sink": ("SinkBasin",),
    "SinkBasin": ("Sink",),
    "SoapBar": ("SoapBottle",),
    "SoapBottle": ("SoapBar",),
    "TissueBox": ("PaperTowelRoll", "ToiletPaper"),
    "ToiletPaper": ("PaperTowelRoll", "TissueBox"),
    "PaperTowelRoll": ("TissueBox", "ToiletPaper"),
    "Cloth": ("HandTowel", "Towel", "DishSponge"),
    "DishSponge": ("Cloth",),
    "HandTowel": ("Towel", "Cloth"),
    "Towel": ("HandTowel", "Cloth"),
    "Pen": ("Pencil",),
    "Pencil": ("Pen",),
    "Book": ("Newspaper",),
    "Newspaper": ("Book",),
}

#: Openable receptacle → objects it usually hides (intersected with the catalog's ``receives``).
STORAGE: dict[str, frozenset[str]] = {
    "Fridge": frozenset({*FOOD, "WineBottle", "Bottle"}),
    "Cabinet": frozenset({"Bowl", "Cup", "Mug", "Plate", "Pot", "Pan", "Kettle", "WineBottle", "Bottle", "SoapBottle",
                          "SprayBottle", "DishSponge", "TissueBox", "ToiletPaper", "Vase", "Candle"}),
    "Drawer": frozenset({"Knife", "ButterKnife", "Fork", "Spoon", "Spatula", "Ladle", "Pen", "Pencil",
                         "KeyChain", "CreditCard", "CD", "Watch", "CellPhone", "RemoteControl", "Cloth",
                         "SaltShaker", "PepperShaker", "SoapBar", "HandTowel"}),
    "Box": frozenset({"KeyChain", "CreditCard", "CellPhone", "CD", "Watch", "Pen", "Pencil", "Candle", "Book"}),
    "Safe": frozenset({"CreditCard", "KeyChain", "Watch", "CellPhone", "CD"}),
    "LaundryHamper": frozenset({"Cloth", "Towel"}),
}
