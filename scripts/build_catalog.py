"""Build the simulator's object catalog, ``eif_agent/envs/house/data/catalog.json``.

Why a script: the catalog is data derived from two public sources, and keeping
the derivation in code makes every number auditable and the file reproducible
byte for byte.

* Sizes and affordances come from ProcTHOR's ``asset-database.json``
  (allenai/procthor, Apache-2.0): the per-axis median bounding box of each
  type's assets, and each property held by a majority of them.
* ``receives`` (which receptacle accepts which object) is ALFRED's
  ``VAL_RECEPTACLE_OBJECTS`` (askforalfred/alfred ``gen/constants.py``), as
  compressed in ``thor-alfred-spec.md`` section 2.2, plus a few clearly
  labelled extensions for ProcTHOR-only types.
* Types absent from the DB (Cabinet, Drawer, SinkBasin, StoveBurner, ...) and
  the sliced forms get hand-written sizes and affordances below.

Usage::

    python scripts/build_catalog.py [--asset-db PATH] [--out PATH]
"""

from __future__ import annotations

import argparse
import hashlib
import itertools
import json
import math
import os
import statistics
import sys
from collections import Counter
from collections.abc import Iterable
from pathlib import Path
from typing import Any

REPO_ROOT = Path(__file__).resolve().parents[1]
DEFAULT_ASSET_DB = REPO_ROOT / ".." / "shared" / "data" / "procthor" / "asset-database.json"
DEFAULT_OUT = REPO_ROOT / "eif_agent" / "envs" / "house" / "data" / "catalog.json"
ASSET_DB_ENV = "EIF_PROCTHOR_ASSET_DB"

# ---------------------------------------------------------------------------
# ALFRED names that differ from the ProcTHOR type names (alias -> canonical).
# ---------------------------------------------------------------------------
ALFRED_SPELLING = {"Glassbottle": "Bottle"}

# ---------------------------------------------------------------------------
# ALFRED VAL_RECEPTACLE_OBJECTS (thor-alfred-spec.md §2.2), in ALFRED spelling.
# ---------------------------------------------------------------------------


def _sliced(*names: str) -> set[str]:
    """``Apple(+S)`` in the spec: the type and its Sliced form."""
    return {n for name in names for n in (name, f"{name}Sliced")}


FOOD = _sliced("Apple", "Bread", "Lettuce", "Potato", "Tomato") | {"Egg"}  # no EggSliced
UTEN = {"ButterKnife", "Fork", "Knife", "Ladle", "Spatula", "Spoon"}
_POT_PAN = _sliced("Apple", "Lettuce", "Potato", "Tomato") | {"Egg", "DishSponge"} | UTEN
_TOILET = {
    "Candle", "Cloth", "DishSponge", "HandTowel", "Newspaper", "PaperTowel", "SoapBar",
    "SoapBottle", "SprayBottle", "TissueBox", "ToiletPaper", "ToiletPaperRoll",
}  # fmt: skip
_SEATS = {
    "BasketBall", "Book", "Box", "CellPhone", "Cloth", "CreditCard", "KeyChain", "Laptop",
    "Newspaper", "Pillow", "RemoteControl",
}  # fmt: skip

ALFRED_LISTS: dict[str, set[str]] = {
    "Drawer": {
        "Book", "ButterKnife", "Candle", "CD", "CellPhone", "Cloth", "CreditCard", "DishSponge",
        "Fork", "HandTowel", "KeyChain", "Knife", "Ladle", "Newspaper", "Pen", "Pencil",
        "PepperShaker", "RemoteControl", "SaltShaker", "SoapBar", "SoapBottle", "Spatula",
        "Spoon", "SprayBottle", "TissueBox", "ToiletPaper", "ToiletPaperRoll", "Watch",
        "WateringCan",
    },
    "Cabinet": {
        "Book", "Bowl", "Box", "Candle", "CD", "Cloth", "Cup", "DishSponge", "Glassbottle",
        "HandTowel", "Kettle", "Ladle", "Mug", "Newspaper", "Pan", "PepperShaker", "Plate",
        "Plunger", "Pot", "SaltShaker", "SoapBar", "SoapBottle", "SprayBottle", "TissueBox",
        "ToiletPaper", "ToiletPaperRoll", "Vase", "WateringCan", "WineBottle",
    },
    "Fridge": FOOD | {"Bowl", "Cup", "Glassbottle", "Mug", "Pan", "Plate", "Pot", "WineBottle"},
    "Microwave": _sliced("Apple", "Bread", "Potato", "Tomato")
    | {"Egg", "Bowl", "Cup", "Glassbottle", "Mug", "Plate"},
    "SinkBasin": _sliced("Apple", "Lettuce", "Potato", "Tomato") | {"Egg"} | UTEN | {
        "Bowl", "Cloth", "Cup", "DishSponge", "Glassbottle", "HandTowel", "Kettle", "Mug",
        "Pan", "Plate", "Pot", "SoapBar",
    },
    "BathtubBasin": {"Cloth", "DishSponge", "HandTowel", "SoapBar"},
    "GarbageCan": FOOD | {
        "CD", "Cloth", "DishSponge", "HandTowel", "Newspaper", "PaperTowel", "Pen", "Pencil",
        "SoapBar", "SoapBottle", "SprayBottle", "TissueBox", "ToiletPaper", "ToiletPaperRoll",
        "WineBottle",
    },
    "Pot": set(_POT_PAN),
    "Pan": set(_POT_PAN),
    "Bowl": _POT_PAN | {
        "Candle", "CD", "CellPhone", "Cloth", "CreditCard", "KeyChain", "Mug", "PaperTowel",
        "Pen", "Pencil", "RemoteControl", "Watch",
    },
    "Plate": _POT_PAN | {
        "AlarmClock", "Book", "Candle", "CD", "CellPhone", "Cloth", "CreditCard", "Glassbottle",
        "KeyChain", "Mug", "PaperTowel", "Pen", "Pencil", "TissueBox", "Watch",
    },
    "Mug": {"ButterKnife", "Fork", "Knife", "Pen", "Pencil", "Spoon", "KeyChain", "Watch"},
    "Cup": {"ButterKnife", "Fork", "Spoon"},
    "Box": {
        "AlarmClock", "Book", "Candle", "CD", "CellPhone", "Cloth", "CreditCard", "DishSponge",
        "Glassbottle", "KeyChain", "Mug", "PaperTowel", "Pen", "Pencil", "RemoteControl",
        "Statue", "TissueBox", "Vase", "Watch",
    },
    "Safe": {"CD", "CellPhone", "CreditCard", "KeyChain", "Statue", "Vase", "Watch"},
    "Sofa": set(_SEATS),
    "ArmChair": set(_SEATS),
    "Ottoman": set(_SEATS),
    "Bed": {
        "BaseballBat", "BasketBall", "Book", "CellPhone", "Laptop", "Newspaper", "Pillow",
        "TennisRacket",
    },
    "Toilet": set(_TOILET),
    "Cart": (_TOILET - {"Newspaper"}) | {"Mug", "Plunger", "Statue", "Vase"},
    "StoveBurner": {"Kettle", "Pan", "Pot"},
    "CoffeeMachine": {"Mug"},
    "Toaster": {"BreadSliced"},
    "ToiletPaperHanger": {"ToiletPaper", "ToiletPaperRoll"},
    "TowelHolder": {"Towel"},
    "HandTowelHolder": {"HandTowel"},
    "LaundryHamper": {"Cloth"},
    "TVStand": {"TissueBox"},
}  # fmt: skip

# T = every name in any list except Pillow, Plunger, Towel; the spec counts 61 and 58.
_ALL_LISTED = set().union(*ALFRED_LISTS.values())
T = _ALL_LISTED - {"Pillow", "Plunger", "Towel"}
assert len(_ALL_LISTED) == 61 and len(T) == 58, (len(_ALL_LISTED), len(T))
for _surface in ("CounterTop", "DiningTable", "CoffeeTable", "SideTable"):
    ALFRED_LISTS[_surface] = set(T)
ALFRED_LISTS["Desk"] = T - (FOOD | UTEN | {
    "BaseballBat", "DishSponge", "HandTowel", "Kettle", "Pan", "PaperTowel", "PepperShaker",
    "Pot", "SaltShaker", "SoapBar",
})  # fmt: skip
ALFRED_LISTS["Dresser"] = ALFRED_LISTS["Desk"] - {"SoapBottle"}
ALFRED_LISTS["Shelf"] = T - (
    FOOD | UTEN | {"BaseballBat", "BasketBall", "Laptop", "Pan", "TennisRacket"}
)
assert len(ALFRED_LISTS) == 36, len(ALFRED_LISTS)

# ---------------------------------------------------------------------------
# Extensions beyond ALFRED (documented judgement calls, not ALFRED data).
# ---------------------------------------------------------------------------
# DB receptacles that ALFRED has no list for get the list of their closest
# ALFRED counterpart: ProcTHOR's Sink has no SinkBasin child type, and its
# ShelvingUnit stands in for iTHOR's Shelf objects.
BORROWED_LISTS = {
    "Sink": "SinkBasin",
    "ShelvingUnit": "Shelf",
    "Chair": "ArmChair",
    "Stool": "ArmChair",
    "Footstool": "Ottoman",
}
EXTRA_LISTS: dict[str, set[str]] = {
    "ClothesDryer": {"Cloth", "HandTowel", "Towel"},
    "WashingMachine": {"Cloth", "HandTowel", "Towel"},
    "DogBed": {"Cloth", "Pillow", "TeddyBear"},
    "PaintingHanger": {"Painting"},  # in ALFRED's RECEPTACLES, without a list
}
# ProcTHOR-only pickupables that ALFRED never lists: accept them where ALFRED
# accepts "anything" (the T surfaces) and in a few obvious places, so that no
# pickupable type is left without a receptacle.
PROCTHOR_SMALL_EXTRA: dict[str, set[str]] = {
    "CounterTop": {"AluminumFoil", "Boots", "Dumbbell", "PaperTowelRoll", "ScrubBrush",
                   "TableTopDecor", "TeddyBear"},
    "DiningTable": {"AluminumFoil", "Boots", "Dumbbell", "PaperTowelRoll", "ScrubBrush",
                    "TableTopDecor", "TeddyBear"},
    "CoffeeTable": {"AluminumFoil", "Boots", "Dumbbell", "PaperTowelRoll", "ScrubBrush",
                    "TableTopDecor", "TeddyBear"},
    "SideTable": {"AluminumFoil", "Boots", "Dumbbell", "PaperTowelRoll", "ScrubBrush",
                  "TableTopDecor", "TeddyBear"},
    "Desk": {"TableTopDecor", "TeddyBear"},
    "Dresser": {"TableTopDecor", "TeddyBear"},
    "Shelf": {"TableTopDecor", "TeddyBear"},
    "ShelvingUnit": {"TableTopDecor", "TeddyBear"},
    "TVStand": {"TableTopDecor"},
    "Bed": {"TeddyBear"},
    "Sofa": {"TeddyBear"},
    "ArmChair": {"TeddyBear"},
    "Cabinet": {"AluminumFoil", "PaperTowelRoll", "ScrubBrush"},
    "GarbageCan": {"AluminumFoil", "PaperTowelRoll"},
    "Cart": {"ScrubBrush"},
}  # fmt: skip
# EggCracked (Egg's slice type) goes wherever an Egg is accepted; ALFRED's
# lists predate it but a cracked egg must still be placeable in a pan.
SLICE_FOLLOWS_PARENT = {"EggCracked": "Egg"}

# Non-pickupable fixtures that stand on another object -> the surfaces that
# may carry them. Added to those surfaces' ``receives`` so "what can stand on
# what" is one relation.
SURFACE_FIXTURES: dict[str, tuple[str, ...]] = {
    "CoffeeMachine": ("CounterTop", "DiningTable", "SideTable", "Shelf", "ShelvingUnit"),
    "DeskLamp": ("CoffeeTable", "CounterTop", "Desk", "DiningTable", "Dresser", "Shelf",
                 "ShelvingUnit", "SideTable", "TVStand"),
    "Desktop": ("CounterTop", "Desk", "DiningTable", "SideTable"),
    "Faucet": ("CounterTop",),
    "Microwave": ("CounterTop", "DiningTable", "SideTable", "Shelf", "ShelvingUnit"),
    "Sink": ("CounterTop",),
    "Television": ("Desk", "Dresser", "ShelvingUnit", "SideTable", "TVStand"),
    "Toaster": ("CounterTop", "DiningTable", "SideTable", "Shelf", "ShelvingUnit"),
}  # fmt: skip

# ---------------------------------------------------------------------------
# Placement: kind / mount.
# ---------------------------------------------------------------------------
# Sub-objects that only exist as part of a parent (iTHOR ids ``Sink|...|SinkBasin``;
# ProcTHOR drawers are ``___`` children of dressers and desks).
PARTS = ("BathtubBasin", "Drawer", "LaundryHamperLid", "SinkBasin", "StoveBurner", "StoveKnob")
# Wall-attached things: kind "structure", mount "wall", value = bottom height (m).
WALL_MOUNT_HEIGHT: dict[str, float] = {
    "Blinds": 1.9,  # rolled up at the top of a 0.9 m + 1.22 m window
    "Curtains": 0.1,
    "Doorframe": 0.0,
    "Doorway": 0.0,
    "HandTowelHolder": 1.1,
    "LightSwitch": 1.2,
    "Mirror": 1.1,
    "Painting": 1.2,
    "PaintingHanger": 1.8,
    "Poster": 1.2,
    "Shelf": 1.2,  # iTHOR's standalone shelves are wall shelves; ShelvingUnit stands
    "ShowerCurtain": 0.3,  # 1.66 m curtain on a ~2 m rod
    "ShowerDoor": 0.0,
    "ShowerGlass": 0.0,
    "ShowerHead": 0.6,  # the DB box (1.41 m tall) includes the riser pipe
    "ToiletPaperHanger": 0.6,
    "TowelHolder": 1.2,
    "Window": 0.9,
}
# Pickupable types that stand on the floor by default rather than on a surface.
FLOOR_SMALL = ("Boots", "Dumbbell", "Footstool", "Plunger")

# ---------------------------------------------------------------------------
# Types the DB lacks: size (x, y, z) in metres and affordances (iTHOR, spec §2.3).
# ---------------------------------------------------------------------------
HAND_SIZES: dict[str, tuple[float, float, float]] = {
    "Bathtub": (1.7, 0.6, 0.8),
    "BathtubBasin": (1.5, 0.45, 0.65),
    "Cabinet": (0.6, 0.9, 0.6),
    "Curtains": (1.0, 2.2, 0.1),
    "Drawer": (0.5, 0.3, 0.5),
    "LaundryHamperLid": (0.55, 0.05, 0.43),
    "Mirror": (0.8, 1.0, 0.03),
    "PaintingHanger": (0.6, 0.05, 0.03),
    "PaperTowel": (0.12, 0.25, 0.12),
    "Poster": (0.5, 0.7, 0.01),
    "Shelf": (0.8, 0.03, 0.3),
    "ShowerDoor": (0.9, 2.0, 0.05),
    "ShowerGlass": (0.9, 2.0, 0.02),
    "SinkBasin": (0.5, 0.15, 0.4),
    "StoveBurner": (0.3, 0.05, 0.3),
    "StoveKnob": (0.05, 0.05, 0.04),
    "ToiletPaperRoll": (0.06, 0.11, 0.06),
}
HAND_FLAGS: dict[str, dict[str, bool]] = {
    "Bathtub": {},
    "BathtubBasin": {"receptacle": True},
    "Cabinet": {"receptacle": True, "openable": True},
    "Curtains": {},
    "Drawer": {"receptacle": True, "openable": True},
    "LaundryHamperLid": {},
    "Mirror": {"dirtyable": True},
    "PaintingHanger": {"receptacle": True},
    "PaperTowel": {"pickupable": True},
    "Poster": {},
    "Shelf": {"receptacle": True},
    "ShowerDoor": {"openable": True},
    "ShowerGlass": {},
    "SinkBasin": {"receptacle": True},
    "StoveBurner": {"receptacle": True, "heat_source": True},
    "StoveKnob": {"toggleable": True},
    "ToiletPaperRoll": {"pickupable": True},
}
# DB majority overrides: receptacles held by a minority of assets (spec §2.3 "*")
# that the catalog gives lists to.
DB_FLAG_OVERRIDES: dict[str, dict[str, bool]] = {
    "Footstool": {"receptacle": True},
    "ShelvingUnit": {"receptacle": True},
    "Sink": {"receptacle": True},
}

# Sliceable -> (slice type, count), roughly as iTHOR spawns them.
SLICES: dict[str, tuple[str, int]] = {
    "Apple": ("AppleSliced", 8),
    "Bread": ("BreadSliced", 10),
    "Egg": ("EggCracked", 1),
    "Lettuce": ("LettuceSliced", 7),
    "Potato": ("PotatoSliced", 8),
    "Tomato": ("TomatoSliced", 7),
}
# Slices/cracked forms that cook (toast, fried potato, fried egg; spec §2.3).
COOKABLE_SLICES = ("BreadSliced", "EggCracked", "PotatoSliced")

# ---------------------------------------------------------------------------
# contain: things rest "in" these receptacles; every other receptacle is "on".
# ---------------------------------------------------------------------------
CONTAIN_IN = (
    "BathtubBasin", "Bowl", "Box", "Cabinet", "ClothesDryer", "Cup", "Drawer", "Fridge",
    "GarbageCan", "LaundryHamper", "Microwave", "Mug", "Pan", "Pot", "Safe", "Sink",
    "SinkBasin", "Toilet", "WashingMachine",
)  # fmt: skip

ALIASES: dict[str, tuple[str, ...]] = {
    "Bottle": ("Glassbottle",),
    "CellPhone": ("Phone",),
    "ClothesDryer": ("Dryer",),
    "CounterTop": ("Counter",),
    "DishSponge": ("Sponge",),
    "Doorway": ("Door", "door"),
    "Fridge": ("Refrigerator",),
    "GarbageCan": ("TrashCan",),
    "HousePlant": ("Plant",),
    "LaundryHamper": ("Hamper",),
    "RemoteControl": ("Remote",),
    "SideTable": ("Nightstand",),
    "Sofa": ("Couch",),
    "Television": ("TV",),
    "WashingMachine": ("Washer",),
    "Window": ("window",),
}

# Map renderings must tell types apart: no two colours closer than this (RGB distance).
MIN_COLOR_DISTANCE = 20.0
# One distinct RGB per type: food reds/greens/yellows, wood browns for
# furniture, white-ish appliances, metallic greys for utensils, fabric colours
# for soft furniture, blue-grey glass, dark screens.
COLORS: dict[str, tuple[int, int, int]] = {
    # food
    "Apple": (200, 30, 40), "AppleSliced": (240, 225, 170),
    "Bread": (200, 145, 75), "BreadSliced": (238, 199, 127),
    "Egg": (255, 222, 207), "EggCracked": (251, 202, 42),
    "Lettuce": (100, 185, 55), "LettuceSliced": (160, 220, 110),
    "Potato": (168, 133, 68), "PotatoSliced": (220, 206, 137),
    "Tomato": (230, 55, 25), "TomatoSliced": (250, 110, 90),
    "PepperShaker": (63, 44, 44), "SaltShaker": (216, 230, 196),
    "WineBottle": (110, 20, 45), "Bottle": (90, 160, 120),
    # utensils and cookware (metallic greys)
    "ButterKnife": (192, 196, 201), "Fork": (184, 174, 180), "Knife": (143, 160, 176),
    "Ladle": (163, 180, 161), "Spoon": (206, 205, 214), "Spatula": (63, 59, 61),
    "Kettle": (180, 180, 209), "Pot": (115, 121, 134), "Pan": (73, 74, 74),
    "AluminumFoil": (195, 220, 201),
    # dishes
    "Bowl": (161, 193, 221), "Plate": (255, 255, 227), "Cup": (206, 228, 246),
    "Mug": (230, 120, 60),
    # appliances (white-ish)
    "Fridge": (229, 228, 242), "Microwave": (214, 188, 226), "Toaster": (228, 212, 207),
    "CoffeeMachine": (202, 184, 186), "WashingMachine": (242, 238, 255),
    "ClothesDryer": (220, 242, 255), "VacuumCleaner": (200, 60, 60),
    "Sink": (220, 217, 225), "SinkBasin": (201, 210, 235), "Faucet": (163, 173, 184),
    "Toilet": (255, 255, 255), "Bathtub": (253, 231, 226), "BathtubBasin": (183, 228, 242),
    "StoveBurner": (45, 51, 35), "StoveKnob": (98, 93, 89), "ShowerHead": (173, 190, 191),
    # furniture (woods, stone)
    "CounterTop": (198, 185, 164), "DiningTable": (145, 86, 46), "CoffeeTable": (130, 72, 39),
    "SideTable": (165, 112, 65), "Desk": (125, 102, 68), "Dresser": (108, 68, 37),
    "TVStand": (88, 67, 45), "ShelvingUnit": (145, 119, 85), "Shelf": (171, 139, 91),
    "Cabinet": (192, 142, 97), "Drawer": (197, 148, 117), "Chair": (140, 106, 52),
    "Stool": (166, 119, 87), "Cart": (154, 141, 161), "Safe": (79, 86, 96),
    "GarbageCan": (103, 116, 106), "GarbageBag": (29, 31, 19), "LaundryHamper": (198, 179, 140),
    "LaundryHamperLid": (213, 190, 149), "FloorLamp": (233, 212, 154),
    "DeskLamp": (240, 220, 120), "HousePlant": (40, 130, 60), "RoomDecor": (176, 154, 130),
    # soft furniture and textiles (fabric colours)
    "Sofa": (71, 101, 151), "ArmChair": (150, 80, 90), "Bed": (102, 128, 174),
    "Ottoman": (130, 110, 150), "Footstool": (170, 120, 140), "DogBed": (156, 128, 104),
    "Pillow": (238, 231, 198), "Cloth": (90, 160, 200), "Towel": (120, 200, 210),
    "HandTowel": (140, 210, 190), "Curtains": (182, 149, 170), "ShowerCurtain": (168, 214, 226),
    "TeddyBear": (154, 93, 65), "Boots": (79, 53, 30),
    # structure (blue-grey glass, doors, wall things)
    "Window": (150, 180, 200), "Blinds": (212, 205, 193), "Doorway": (121, 85, 55),
    "Doorframe": (100, 80, 62), "ShowerDoor": (164, 206, 203), "ShowerGlass": (188, 220, 222),
    "Mirror": (165, 217, 248), "Painting": (180, 60, 120), "Poster": (240, 150, 60),
    "PaintingHanger": (122, 109, 99), "LightSwitch": (230, 251, 196),
    "TowelHolder": (163, 159, 167), "HandTowelHolder": (136, 149, 151),
    "ToiletPaperHanger": (131, 134, 136),
    # electronics (dark)
    "Television": (22, 24, 39), "Laptop": (44, 50, 64), "Desktop": (31, 35, 55),
    "CellPhone": (15, 15, 20), "RemoteControl": (44, 30, 35), "AlarmClock": (210, 50, 90),
    "Watch": (120, 91, 29), "CD": (188, 195, 223),
    # small household things
    "Book": (59, 89, 139), "Newspaper": (204, 204, 173), "Pen": (30, 60, 160),
    "Pencil": (244, 188, 28), "CreditCard": (20, 120, 110), "KeyChain": (200, 170, 60),
    "Candle": (255, 246, 207), "Vase": (88, 142, 181), "Statue": (172, 165, 149),
    "TableTopDecor": (190, 120, 160), "Box": (187, 168, 105), "TissueBox": (173, 197, 240),
    "SoapBar": (250, 210, 224), "SoapBottle": (100, 200, 160), "SprayBottle": (60, 170, 220),
    "DishSponge": (240, 230, 60), "ScrubBrush": (90, 180, 90), "Plunger": (140, 30, 30),
    "ToiletPaper": (238, 246, 236), "ToiletPaperRoll": (175, 148, 110),
    "PaperTowel": (234, 211, 186), "PaperTowelRoll": (229, 237, 218),
    "WateringCan": (60, 150, 80), "BaseballBat": (202, 171, 120),
    "BasketBall": (220, 110, 40), "TennisRacket": (210, 230, 60), "Dumbbell": (68, 67, 95),
}  # fmt: skip

# DB property name -> ObjectSpec field, decided by majority over the type's assets.
DB_PROPERTIES = {
    "Receptacle": "receptacle",
    "CanOpen": "openable",
    "CanToggleOnOff": "toggleable",
    "CanBeSliced": "sliceable",
    "CanBeCooked": "cookable",
    "CanBeDirty": "dirtyable",
    "CanBeFilled": "can_fill",
    "CanBreak": "breakable",
    "CanBeUsedUp": "used_up",
    "isHeatSource": "heat_source",
    "isColdSource": "cold_source",
}
FLAG_FIELDS = (
    "pickupable", "moveable", "receptacle", "openable", "toggleable", "sliceable", "cookable",
    "dirtyable", "can_fill", "breakable", "used_up", "heat_source", "cold_source",
)  # fmt: skip
# Output key order = ObjectSpec field order.
FIELD_ORDER = (
    "name", "kind", "size", "mount", "mount_height", *FLAG_FIELDS[:3], "contain", "receives",
    *FLAG_FIELDS[3:], "slice_type", "slice_count", "color", "aliases",
)  # fmt: skip
# Primary-property ties (1 CanPickup vs 1 Static) go to the more capable property.
_PRIMARY_RANK = {"CanPickup": 0, "Moveable": 1, "Static": 2}


def canon(name: str) -> str:
    """ALFRED spelling -> catalog spelling (Glassbottle -> Bottle)."""
    return ALFRED_SPELLING.get(name, name)


def default_asset_db() -> Path:
    """``$EIF_PROCTHOR_ASSET_DB`` if set, else the shared checkout beside the repo."""
    env = os.environ.get(ASSET_DB_ENV)
    return Path(env) if env else DEFAULT_ASSET_DB


def db_summary(assets: list[dict[str, Any]]) -> tuple[tuple[float, float, float], dict[str, bool]]:
    """Per-axis median bounding box and majority flags of one type's assets.

    Majority is over the assets that carry properties (Doorframe's carry none).
    """
    x, y, z = (round(statistics.median(a["boundingBox"][k] for a in assets), 3) for k in "xyz")
    with_props = [a for a in assets if "primaryProperty" in a]
    flags = dict.fromkeys(FLAG_FIELDS, False)
    if with_props:
        primary = Counter(a["primaryProperty"] for a in with_props)
        top = min(primary, key=lambda p: (-primary[p], _PRIMARY_RANK.get(p, 9), p))
        flags["pickupable"] = top == "CanPickup"
        flags["moveable"] = top == "Moveable"
        secondary = Counter(p for a in with_props for p in set(a.get("secondaryProperties", ())))
        for prop, fld in DB_PROPERTIES.items():
            flags[fld] = 2 * secondary[prop] > len(with_props)
    return (x, y, z), flags


def build_receives(names: Iterable[str]) -> dict[str, set[str]]:
    """The receptacle relation in catalog spelling, ALFRED first, then extensions."""
    rel: dict[str, set[str]] = {}

    def add(receptacle: str, objects: Iterable[str]) -> None:
        """Merge into the relation, mapping ALFRED spellings to catalog names."""
        rel.setdefault(receptacle, set()).update(canon(o) for o in objects)

    for rec, objs in ALFRED_LISTS.items():
        add(rec, objs)
    for rec, src in BORROWED_LISTS.items():
        add(rec, ALFRED_LISTS[src])
    for table in (EXTRA_LISTS, PROCTHOR_SMALL_EXTRA):
        for rec, objs in table.items():
            add(rec, objs)
    for fixture, surfaces in SURFACE_FIXTURES.items():
        for surface in surfaces:
            add(surface, [fixture])
    for child, parent in SLICE_FOLLOWS_PARENT.items():
        for objs in rel.values():
            if parent in objs:
                objs.add(child)
    known = set(names)
    unknown = sorted({o for objs in rel.values() for o in objs} - known | set(rel) - known)
    if unknown:
        raise SystemExit(f"receives names types missing from the catalog: {unknown}")
    return rel


def build_types(db: dict[str, list[dict[str, Any]]]) -> list[dict[str, Any]]:
    """All catalog entries, sorted by name."""
    slice_types = {st for st, _ in SLICES.values()}
    names = set(db) | set(HAND_SIZES) | slice_types
    receives = build_receives(names)
    missing_colors = sorted(names - set(COLORS))
    extra_colors = sorted(set(COLORS) - names)
    if missing_colors or extra_colors:
        raise SystemExit(f"colour table mismatch: missing {missing_colors}, unused {extra_colors}")
    parents = {st: parent for parent, (st, _) in SLICES.items()}

    entries = []
    for name in sorted(names):
        if name in db:
            size, flags = db_summary(db[name])
            flags.update(DB_FLAG_OVERRIDES.get(name, {}))
        elif name in HAND_SIZES:
            size = HAND_SIZES[name]
            flags = dict.fromkeys(FLAG_FIELDS, False) | HAND_FLAGS[name]
        else:  # a slice: the parent's box cut into slice_count slabs along z
            parent_size, _ = db_summary(db[parents[name]])
            count = SLICES[parents[name]][1]
            x, y, z = parent_size
            size = (x, round(y / 4, 3), z) if name == "EggCracked" else (x, y, round(z / count, 3))
            flags = dict.fromkeys(FLAG_FIELDS, False)
            flags["pickupable"] = True
            flags["cookable"] = name in COOKABLE_SLICES
        recv = receives.get(name, set())
        if flags["receptacle"] != bool(recv):
            raise SystemExit(
                f"{name}: receptacle={flags['receptacle']} but receives={sorted(recv)}"
            )

        if name in PARTS:
            kind, mount, height = "part", "part", 0.0
        elif name in WALL_MOUNT_HEIGHT:
            kind, mount, height = "structure", "wall", WALL_MOUNT_HEIGHT[name]
        elif flags["pickupable"]:
            kind, mount, height = "small", "floor" if name in FLOOR_SMALL else "surface", 0.0
        elif name in SURFACE_FIXTURES:
            kind, mount, height = "furniture", "surface", 0.0
        else:
            kind, mount, height = "furniture", "floor", 0.0

        slice_type, slice_count = SLICES.get(name, (None, 0)) if flags["sliceable"] else (None, 0)
        entry: dict[str, Any] = {
            "name": name,
            "kind": kind,
            "size": [float(v) for v in size],
            "mount": mount,
            "mount_height": float(height),
            **flags,
            "contain": ("in" if name in CONTAIN_IN else "on") if recv else None,
            "receives": sorted(recv),
            "slice_type": slice_type,
            "slice_count": slice_count,
            "color": list(COLORS[name]),
            "aliases": list(ALIASES.get(name, ())),
        }
        entries.append({k: entry[k] for k in FIELD_ORDER})
    _check(entries)
    return entries


def _check(entries: list[dict[str, Any]]) -> None:
    """Fail the build on clashes that would make lookups ambiguous."""
    for a, b in itertools.combinations(entries, 2):
        if math.dist(a["color"], b["color"]) < MIN_COLOR_DISTANCE:
            raise SystemExit(f"colours of {a['name']} and {b['name']} are too close to tell apart")
    seen: dict[str, str] = {e["name"].lower(): e["name"] for e in entries}
    for e in entries:
        for alias in e["aliases"]:
            owner = seen.setdefault(alias.lower(), e["name"])
            if owner != e["name"]:
                raise SystemExit(f"alias {alias!r} of {e['name']} clashes with {owner}")
    unsliced = [e["name"] for e in entries if e["sliceable"] and not e["slice_type"]]
    if unsliced:
        raise SystemExit(f"sliceable types without a slice type: {unsliced}")


def render(source: str, entries: list[dict[str, Any]]) -> str:
    """Stable JSON text: one key per line, values compact, so diffs stay readable."""
    lines = ["{", f'  "source": {json.dumps(source)},', '  "types": [']
    for i, entry in enumerate(entries):
        body = ",\n".join(f"      {json.dumps(k)}: {json.dumps(v)}" for k, v in entry.items())
        lines.append("    {\n" + body + "\n    }" + ("," if i < len(entries) - 1 else ""))
    lines += ["  ]", "}"]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Read the DB, build, write; exit code 2 when the DB is missing (nothing is written)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--asset-db",
        type=Path,
        default=default_asset_db(),
        help=f"ProcTHOR asset-database.json (default: ${ASSET_DB_ENV} or {DEFAULT_ASSET_DB})",
    )
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="catalog JSON to write")
    args = parser.parse_args(argv)
    if not args.asset_db.is_file():
        print(
            f"asset DB not found: {args.asset_db} (set ${ASSET_DB_ENV} or pass --asset-db)",
            file=sys.stderr,
        )
        return 2
    raw = args.asset_db.read_bytes()
    db = json.loads(raw)
    digest = hashlib.sha256(raw).hexdigest()[:16]
    source = (
        "Built by scripts/build_catalog.py. Sizes (per-axis median bounding box) and affordances "
        "(majority over assets) from ProcTHOR asset-database.json (allenai/procthor, "
        f"procthor/databases/asset-database.json, Apache-2.0; sha256 {digest}...); receptacle "
        "lists from ALFRED gen/constants.py VAL_RECEPTACLE_OBJECTS and constant sets "
        "(askforalfred/alfred); hand tables in the script for types absent from the DB, "
        "sliced forms and ProcTHOR-only extensions."
    )
    entries = build_types(db)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(render(source, entries), encoding="utf-8")
    print(f"wrote {len(entries)} types to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
