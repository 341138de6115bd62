"""Furniture recipes by room type, then small objects by receptacle affinity.

The recipes follow what ProcTHOR rooms contain (spec §5) and what ALFRED's
tasks need: every kitchen gets a sink with faucet and basin (clean), a
fridge (cool) and a microwave (heat); living rooms and bedrooms get lamps
(look-at-in-light). Small objects go on or in receptacles of their own room
whose ALFRED list accepts them, a good share inside closed openables so that
an agent has to open things to find them. Essential pieces retry smaller
before giving up; optional ones are skipped when the room has no space.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from eif_agent.envs.house.catalog import Catalog
from eif_agent.envs.house.placement import (
    BACK_SIDE,
    OPPOSITE,
    IdMaker,
    Item,
    Placer,
    RoomPlan,
    overlaps,
    side_frame,
)
from eif_agent.envs.house.scene import SceneObject
from eif_agent.envs.house.world import INSIDE_FLOOR

__all__ = ["IdMaker", "RoomPlan", "furnish"]

FOOD = ("Apple", "Tomato", "Potato", "Lettuce", "Bread", "Egg")
DISHES = ("Mug", "Cup", "Bowl", "Plate", "Pot", "Pan")
SMALL_BY_ROOM: dict[str, tuple[str, ...]] = {
    "Kitchen": (*FOOD, *DISHES, "Knife", "ButterKnife", "Fork", "Spoon", "Spatula", "Ladle", "Kettle",
                "SaltShaker", "PepperShaker", "DishSponge", "SoapBottle", "WineBottle", "Bottle"),
    "LivingRoom": ("Box", "RemoteControl", "Book", "Newspaper", "KeyChain", "CellPhone", "Laptop", "Vase",
                   "Statue", "Pillow", "CreditCard", "Watch", "Candle", "TissueBox"),
    "Bedroom": ("Box", "Pillow", "Book", "CellPhone", "Laptop", "AlarmClock", "CD", "Pen", "Pencil", "KeyChain",
                "BaseballBat", "BasketBall", "TennisRacket", "TeddyBear", "Cloth"),
    "Bathroom": ("SoapBar", "SoapBottle", "ToiletPaper", "Cloth", "HandTowel", "SprayBottle", "Plunger",
                 "TissueBox", "Candle"),
}
SMALL_COUNT = {"Kitchen": (9, 15), "LivingRoom": (5, 9), "Bedroom": (4, 8), "Bathroom": (3, 6)}
#: closed openables whose contents an agent must open to see (ALFRED's OPENABLE_CLASS_LIST + hamper)
HIDING = frozenset({"Fridge", "Cabinet", "Drawer", "Microwave", "Box", "Safe", "LaundryHamper"})
#: receptacles never used as a starting place: basins are too shallow for the "in" rule, appliances and
#: toilets hold things only in a task's goal state, drawers sit inside solid furniture (occluded when open)
NO_START = frozenset({"SinkBasin", "Sink", "BathtubBasin", "Toaster", "CoffeeMachine", "Toilet", "Drawer", "StoveBurner"})
DIRTY_PROB = 0.3
_BASE_WEIGHT = {"CounterTop": 3.0, "DiningTable": 2.5, "CoffeeTable": 2.5, "SideTable": 2.0, "Desk": 2.0, "Dresser": 2.0,
                "Bed": 2.0, "Sofa": 1.5, "ArmChair": 1.0, "Chair": 0.4, "ShelvingUnit": 1.5, "TVStand": 1.0,
                "GarbageCan": 0.3, "Fridge": 2.0, "Cabinet": 2.0, "Microwave": 1.0, "Box": 1.5, "Safe": 1.0,
                "LaundryHamper": 2.0, "TowelHolder": 4.0, "HandTowelHolder": 4.0, "ToiletPaperHanger": 4.0}
_AFFINITY: dict[str, dict[str, float]] = {
    **{f: {"Fridge": 2.0, "CounterTop": 1.5} for f in FOOD},
    "Pillow": {"Sofa": 4.0, "Bed": 4.0, "ArmChair": 3.0},
    "RemoteControl": {"Sofa": 2.0, "CoffeeTable": 2.0, "ArmChair": 1.5},
    "Laptop": {"Desk": 3.0, "Bed": 1.5, "CoffeeTable": 1.5},
    "Book": {"ShelvingUnit": 2.0, "Desk": 1.5},
    "Cloth": {"LaundryHamper": 3.0},
}


def furnish(plans: list[RoomPlan], rng: np.random.Generator, cat: Catalog, ids: IdMaker) -> list[SceneObject]:
    """All furniture, parts and small objects of the house, room by room, in placement order."""
    out: list[SceneObject] = []
    for plan in plans:
        p = Placer(plan, rng, cat, ids, out)
        _RECIPES[plan.room.room_type](p)
        _small_objects(p)
    return out


def _chance(p: Placer, prob: float, *types: str) -> bool:
    return p.has(*types) and p.rng.random() < prob


def _kitchen(p: Placer) -> None:
    x0, z0, x1, z1 = p.plan.inner
    depth = round(float(p.rng.uniform(0.6, 0.7)), 2)
    counters: list[SceneObject] = []
    if p.has("CounterTop"):
        main = p.counter(float(p.rng.uniform(1.4, max(1.5, min(2.6, max(x1 - x0, z1 - z0) - 0.3)))), depth)
        if main:
            p.sink_on(main)
            counters.append(main)
    if p.has("Fridge"):
        _ = p.piece("Fridge", 0.7) or p.piece("Fridge", 0.7, 0.85)
    if _chance(p, 0.75, "CounterTop") and (extra := p.counter(float(p.rng.uniform(1.0, 2.2)), depth)):
        counters.append(extra)
    for otype, prob in (("Microwave", 1.0), ("CoffeeMachine", 0.6), ("Toaster", 0.6)):
        if _chance(p, prob, otype):
            w, h, d = p.size(otype, 0.05)
            placed = any(p.on_top(counters[int(i)], otype, w, h, d) for i in p.rng.permutation(len(counters)))
            if not placed and otype == "Microwave" and (stand := p.counter(w + 0.3, depth)):  # heating must be possible
                counters.append(stand)
                p.on_top(stand, otype, w, h, d)
    for _ in range(int(p.rng.integers(1, 4)) if p.has("Cabinet") else 0):
        p.piece("Cabinet", 0.5)
    if _chance(p, 0.9, "GarbageCan"):
        p.piece("GarbageCan", 0.3)
    if _chance(p, 0.7, "DiningTable", "Chair"):
        _dining(p)


def _dining(p: Placer) -> None:
    tw, th, td = p.size("DiningTable")
    cw, ch, cd = p.size("Chair", 0.04)
    n = 2 if tw >= 1.3 else 1
    for rows in (2, 1, 0):
        lz = cd + 0.05 if rows else 0.0
        items = [Item("DiningTable", 0.0, lz, tw, td, th)]
        for k in range(n if rows else 0):
            cx = tw * (k + 0.5) / n - cw / 2
            items.append(Item("Chair", cx, 0.0, cw, cd, ch, 0.0))  # faces the table
            if rows == 2:
                items.append(Item("Chair", cx, lz + td + 0.05, cw, cd, ch, 180.0))
        if p.island(items, 0.6):
            return


def _living_room(p: Placer) -> None:
    sofa_side = None
    if p.has("Sofa"):
        sw, sh, sd = p.size("Sofa")
        for with_table, scale in ((True, 1.0), (True, 0.8), (False, 1.0), (False, 0.7)):
            items = [Item("Sofa", 0.0, 0.0, sw * scale, sd, sh)]
            if with_table and p.has("CoffeeTable"):
                cw, ch, cd = p.size("CoffeeTable")
                cw = min(cw, sw * scale)
                items.append(Item("CoffeeTable", (sw * scale - cw) / 2, sd + 0.4, cw, cd, ch))
            placed = p.against_wall(items, 0.6)
            if placed:
                sofa_side = placed[0]
                break
    if p.has("TVStand"):
        w, h, d = p.size("TVStand")
        item = [Item("TVStand", 0.0, 0.0, w, d, h)]
        placed = (p.against_wall(item, 0.6, (OPPOSITE[sofa_side],)) if sofa_side else None) or p.against_wall(item, 0.6)
        if placed and p.has("Television"):
            p.on_top(placed[1][0], "Television", *p.size("Television", 0.05))
    if _chance(p, 0.7, "ArmChair"):
        p.piece("ArmChair", 0.5)
    lamp = _side_tables(p, int(p.rng.integers(1, 3)), 0.6)
    if _chance(p, 1.0 if not lamp else 0.35, "FloorLamp"):
        p.piece("FloorLamp", 0.3)
    if _chance(p, 0.6, "ShelvingUnit"):
        p.piece("ShelvingUnit", 0.5)
    if _chance(p, 0.7, "HousePlant"):
        p.piece("HousePlant", 0.3)
    if _chance(p, 0.5, "Cabinet"):
        p.piece("Cabinet", 0.5)
    for _ in range(int(p.rng.integers(0, 3)) if p.has("Painting") else 0):
        p.hang("Painting")


def _side_tables(p: Placer, n: int, lamp_prob: float) -> bool:
    """Free-standing side tables, the first maybe with a desk lamp; True if a lamp was placed."""
    lamp = False
    for _ in range(n if p.has("SideTable") else 0):
        table = p.piece("SideTable", 0.4)
        if table and not lamp and _chance(p, lamp_prob, "DeskLamp"):
            lamp = p.on_top(table, "DeskLamp", *p.size("DeskLamp", 0.05)) is not None
    return lamp


def _bedroom(p: Placer) -> None:
    lamp = False
    if p.has("Bed"):
        bw, bh, bd = p.size("Bed", 0.1)
        sw, sh, sd = p.size("SideTable") if p.has("SideTable") else (0.0, 0.0, 0.0)
        for n_side, scale in ((2, 1.0), (1, 1.0), (1, 0.85), (0, 0.85), (0, 0.7)):
            n_side = n_side if sw else 0
            items, x = [], 0.0
            if n_side:
                items.append(Item("SideTable", 0.0, 0.0, sw, sd, sh))
                x = sw + 0.03
            items.append(Item("Bed", x, 0.0, bw * scale, bd * scale, bh))
            if n_side == 2:
                items.append(Item("SideTable", x + bw * scale + 0.03, 0.0, sw, sd, sh))
            placed = p.against_wall(items, 0.5)
            if placed:
                tables = [o for o in placed[1] if o.object_type == "SideTable"]
                if tables and _chance(p, 0.6, "DeskLamp"):
                    lamp = p.on_top(tables[0], "DeskLamp", *p.size("DeskLamp", 0.05)) is not None
                break
    if _chance(p, 0.8, "Dresser") and (dresser := p.piece("Dresser", 0.6)):
        _drawers(p, dresser)
    if _chance(p, 0.6, "Desk", "Chair"):
        dw, dh, dd = p.size("Desk")
        cw, ch, cd = p.size("Chair", 0.04)
        p.against_wall([Item("Desk", 0.0, 0.0, dw, dd, dh), Item("Chair", (dw - cw) / 2, dd + 0.05, cw, cd, ch, 180.0)], 0.5)
    if _chance(p, 1.0 if not lamp else 0.25, "FloorLamp"):
        p.piece("FloorLamp", 0.3)
    if _chance(p, 0.6, "LaundryHamper"):
        p.piece("LaundryHamper", 0.3)
    if _chance(p, 0.4, "Safe"):
        p.piece("Safe", 0.4)
    if _chance(p, 0.3, "ShelvingUnit"):
        p.piece("ShelvingUnit", 0.5)
    for _ in range(int(p.rng.integers(0, 2)) if p.has("Painting") else 0):
        p.hang("Painting")


def _drawers(p: Placer, dresser: SceneObject) -> None:
    """2-3 Drawer parts filling the dresser's front, 1 cm proud of it so their faces show."""
    if not p.has("Drawer"):
        return
    frame = dresser.footprint()
    side = BACK_SIDE[int(round(dresser.facing)) % 360]
    a0, a1, depth = side_frame(frame, side)
    k = int(p.rng.integers(2, 4))
    h = (dresser.size_y - 0.12) / k
    for i in range(k):
        p.emit("Drawer", frame, side, a0 + 0.03, a1 - 0.03, 0.05, depth + 0.01, round(0.06 + i * h, 4), round(h - 0.02, 4),
               parent=dresser, occupy=False)


def _bathroom(p: Placer) -> None:
    if p.has("Toilet"):
        _ = p.piece("Toilet", 0.5) or p.piece("Toilet", 0.5, 0.9)
    if p.has("CounterTop") and (vanity := p.counter(float(p.rng.uniform(0.8, 1.2)), 0.6)):
        p.sink_on(vanity)
    if _chance(p, 0.8, "GarbageCan"):
        p.piece("GarbageCan", 0.3)
    if _chance(p, 0.5, "Cabinet"):
        p.piece("Cabinet", 0.5)
    for otype in ("TowelHolder", "HandTowelHolder", "ToiletPaperHanger"):
        if _chance(p, 0.75, otype):
            p.hang(otype)


_RECIPES: dict[str, Callable[[Placer], None]] = {
    "Kitchen": _kitchen, "LivingRoom": _living_room, "Bedroom": _bedroom, "Bathroom": _bathroom,
}


def _small_objects(p: Placer) -> None:
    room_id = p.plan.room.room_id
    pool = [t for t in SMALL_BY_ROOM[p.plan.room.room_type] if t in p.cat]
    lo, hi = SMALL_COUNT[p.plan.room.room_type]
    k = min(len(pool), int(p.rng.integers(lo, hi + 1)))
    chosen = [pool[int(i)] for i in sorted(p.rng.choice(len(pool), size=k, replace=False))]
    if "Box" in pool and "Box" not in chosen and p.rng.random() < 0.7:  # a box to open in most rooms
        chosen.insert(0, "Box")
    here = [o for o in p.out if o.room_id == room_id]
    if "Towel" in p.cat and any(o.object_type == "TowelHolder" for o in here):
        chosen.append("Towel")
    recs = [o for o in here if o.object_type not in NO_START and _start_receptacle(p.cat, o.object_type)]
    for otype in chosen:  # pool order puts Box first, so later objects can go into it
        obj = _place_small(p, otype, recs)
        if obj is not None and _start_receptacle(p.cat, otype):
            recs.append(obj)


def _start_receptacle(cat: Catalog, otype: str) -> bool:
    spec = cat.get(otype)
    return spec.receptacle and spec.contain is not None and (not spec.pickupable or otype == "Box")


def _place_small(p: Placer, otype: str, recs: list[SceneObject]) -> SceneObject | None:
    """Hidden in a closed openable with a type-dependent chance, else on an open surface."""
    cands = [r for r in recs if p.cat.get(r.object_type).accepts(otype)]
    hidden = [r for r in cands if r.object_type in HIDING]
    shown = [r for r in cands if r.object_type not in HIDING]
    prob = 0.45 if otype in FOOD else 0.35 if otype in DISHES else 0.4
    affinity = _AFFINITY.get(otype, {})
    for group in (hidden, shown) if p.rng.random() < prob else (shown, hidden):
        pool = list(group)
        while pool:
            weights = np.array([_BASE_WEIGHT.get(r.object_type, 1.0) * affinity.get(r.object_type, 1.0) for r in pool])
            r = pool.pop(int(p.rng.choice(len(pool), p=weights / weights.sum())))
            obj = _put(p, r, otype)
            if obj is not None:
                return obj
    return None


def _put(p: Placer, r: SceneObject, otype: str) -> SceneObject | None:
    """``otype`` on (bottom at the top) or in (bottom just above the floor, top below the rim) ``r``."""
    spec = p.cat.get(otype)
    w, h, d = spec.size
    if p.cat.get(r.object_type).contain == "in":
        y = r.y + min(INSIDE_FLOOR, 0.2 * r.size_y)
        if y + h > r.top - 0.02:
            return None
    else:
        y = r.top
    x0, z0, x1, z1 = r.footprint()
    occupied = p.surface.setdefault(r.object_id, [])
    for turn in (0.0, 90.0) if p.rng.random() < 0.5 else (90.0, 0.0):
        sx, sz = (w, d) if turn == 0.0 else (d, w)
        lo_x, hi_x, lo_z, hi_z = x0 + 0.015 + sx / 2, x1 - 0.015 - sx / 2, z0 + 0.015 + sz / 2, z1 - 0.015 - sz / 2
        if hi_x < lo_x or hi_z < lo_z:
            continue
        for _ in range(6):
            cx, cz = float(p.rng.uniform(lo_x, hi_x)), float(p.rng.uniform(lo_z, hi_z))
            rect = (cx - sx / 2, cz - sz / 2, cx + sx / 2, cz + sz / 2)
            if any(overlaps(rect, o) for o in occupied):
                continue
            dirty = otype in DISHES and spec.dirtyable and bool(p.rng.random() < DIRTY_PROB)
            obj = p.ids.make(otype, cx, cz, y, sx, h, sz, facing=(turn + 180.0 * int(p.rng.integers(2))) % 360,
                             parent_id=r.object_id, room_id=r.room_id, is_dirty=dirty)
            p.out.append(obj)
            occupied.append(obj.footprint())
            return obj
    return None
