"""Object interaction rules: pick up, put, open, close, toggle, slice.

Each rule takes the :class:`World` and returns ``None`` on success or the
failure message AI2-THOR (or ALFRED's wrapper) would print; a failed rule
changes nothing. Visibility and reach are checked by the environment before
a rule runs, because they depend on the camera, not on the world.

ALFRED's composite effects are tracked here as its Python wrapper tracks
them, in ``World.cleaned``/``heated``/``cooled``, but *physically*: an object
counts as heated only when a microwave is switched on with it inside, as
cooled when a fridge is closed on it, as cleaned when a faucet runs over the
sink basin it lies in (the paper's code instead counted anything that was
ever inside those receptacles; ``World.ever_in`` keeps that record, updated
here on every put and slice, for the paper's goal rules in ``eval/goals.py``).
"""

from __future__ import annotations

import itertools
import math

from eif_agent.envs.house.catalog import as_basin
from eif_agent.envs.house.scene import SceneObject
from eif_agent.envs.house.world import World

FAUCET_REACH = 1.2  # metres from a faucet to the sink basins it runs into
PLACE_STEP = 0.05  # metres between candidate placement positions


def pickup(world: World, oid: str) -> str | None:
    obj = world.objects[oid]
    spec = world.spec(obj)
    if world.held is not None:
        return "Agent hand has something in it already! Can't pick up anything else"
    if not spec.pickupable:
        return f"{oid} must have the Pickupable property to be picked up"
    obj.parent_id = None
    obj.is_picked_up = True
    world.held = oid
    world.touch()
    return None


def _overlaps(a: tuple[float, float, float, float], b: tuple[float, float, float, float]) -> bool:
    return a[0] < b[2] - 1e-6 and b[0] < a[2] - 1e-6 and a[1] < b[3] - 1e-6 and b[1] < a[3] - 1e-6


def _colliders(world: World, held: SceneObject, receptacle: SceneObject) -> list[tuple[float, float, float, float]]:
    """Footprints of the other objects the held one would intersect at its resting height.

    Why: the receptacle's own children are not the only things in the way.
    A faucet is the sink's child, not its basin's, so a potato put into a
    floor-level basin landed inside the faucet's box, where no camera pose
    could see it (hard_dev 48). AI2-THOR's physics never lets a put overlap
    another collider, so neither does this: every drawn object whose height
    range meets the slab the held object would fill counts, except the
    receptacle, the objects it stands in or on (its ancestors, which enclose
    it), the held object's own subtree and structure (doorways, windows).
    """
    y0 = world.rest_height(receptacle)
    y1 = y0 + held.size_y
    skip = {receptacle.object_id, held.object_id, *world.descendants(held.object_id),
            *world.children(receptacle.object_id), *world.ancestors(receptacle.object_id)}
    out: list[tuple[float, float, float, float]] = []
    for obj in world.objects.values():
        if obj.object_id in skip or world.is_hidden(obj) or world.spec(obj).kind == "structure":
            continue
        if obj.y < y1 - 1e-6 and y0 < obj.top - 1e-6:
            out.append(obj.footprint())
    return out


def find_placement(world: World, held: SceneObject, receptacle: SceneObject, near: tuple[float, float]) -> tuple[float, float] | None:
    """A free (x, z) on/in ``receptacle`` for ``held``, nearest to ``near``; None if full.

    An object larger than the receptacle may overhang it (a pan on a small
    stove top), but never overlaps another object already there, nor any
    other object box at the height it would rest at (:func:`_colliders`).
    """
    rx0, rz0, rx1, rz1 = receptacle.footprint()
    hx, hz = held.size_x / 2.0, held.size_z / 2.0

    def axis(lo: float, hi: float, half: float) -> list[float]:
        a, b = lo + half, hi - half
        if a > b:
            return [round((lo + hi) / 2.0, 4)]
        n = int(math.floor((b - a) / PLACE_STEP)) + 1
        return [round(a + i * PLACE_STEP, 4) for i in range(n)]

    others = [
        world.objects[c].footprint()
        for c in world.children(receptacle.object_id)
        if c != held.object_id
    ]
    others += _colliders(world, held, receptacle)
    best: tuple[float, float, float] | None = None
    for x, z in itertools.product(axis(rx0, rx1, hx), axis(rz0, rz1, hz)):
        box = (x - hx, z - hz, x + hx, z + hz)
        if any(_overlaps(box, o) for o in others):
            continue
        d = (x - near[0]) ** 2 + (z - near[1]) ** 2
        if best is None or d < best[0]:
            best = (d, x, z)
    return None if best is None else (best[1], best[2])


def basin_of(world: World, receptacle_id: str) -> str:
    """The basin part a put into ``receptacle_id`` lands in: its own id unless it is a Sink or Bathtub.

    In ProcTHOR the Sink itself is the receptacle; the SinkBasin part exists for
    ALFRED's plans and goals. The part covers most of the sink's top, so a put
    placed on the sink itself found no room and always failed.
    """
    otype = world.objects[receptacle_id].object_type
    basin = as_basin(otype)
    if basin == otype:
        return receptacle_id
    parts = [c for c in world.children(receptacle_id) if world.objects[c].object_type == basin]
    return parts[0] if parts else receptacle_id


def put(world: World, receptacle_id: str, agent_xz: tuple[float, float], force: bool = False) -> str | None:
    if world.held is None:
        return "Nothing is in the agent's hand to put down"
    held = world.objects[world.held]
    receptacle_id = basin_of(world, receptacle_id)
    rec = world.objects[receptacle_id]
    rspec = world.spec(rec)
    if receptacle_id == held.object_id or receptacle_id in world.descendants(held.object_id):
        return f"{receptacle_id} is the held object (or inside it)"
    if not rspec.receptacle:
        return "This target object is NOT a receptacle!"
    if rspec.openable and rspec.contain == "in" and not rec.is_open:
        return f"{receptacle_id} is closed; open it before putting objects in it"
    if not force and not rspec.accepts(held.object_type):
        return f"{held.object_type} is not a valid Object Type to be placed in {receptacle_id}"
    if rspec.contain == "in" and rspec.openable and held.size_y > rec.size_y - 0.02:
        return "No valid positions to place object found"
    spot = find_placement(world, held, rec, agent_xz)
    if spot is None:
        return "No valid positions to place object found"
    x, z = spot
    world.move_subtree(held.object_id, x - held.x, world.rest_height(rec) - held.y, z - held.z)
    held.is_picked_up = False
    held.parent_id = rec.object_id
    world.held = None
    world.touch()
    world.record_containment([held.object_id, *world.descendants(held.object_id)])
    if rspec.name == "SinkBasin":
        _run_water_if_on(world, rec)
    return None


def open_object(world: World, oid: str) -> str | None:
    obj = world.objects[oid]
    spec = world.spec(obj)
    if not spec.openable:
        return f"{oid} is not an Openable object"
    if obj.is_open:
        return f"{oid} is already open"
    if spec.toggleable and spec.heat_source and obj.is_toggled:
        return "Target must be OFF to open!"
    obj.is_open = True
    if spec.kind == "part" and spec.contain == "in":
        _slide(world, obj, +1.0)
    world.touch()
    return None


def _slide(world: World, drawer: SceneObject, sign: float) -> None:
    """Drawers slide out of their furniture when opened (and back when closed), contents and all.

    Without this an open drawer would stay inside its dresser's box, where
    nothing in it could ever be seen.
    """
    rad = math.radians(drawer.facing)
    depth = drawer.size_z if int(round(drawer.facing)) % 180 == 0 else drawer.size_x
    dist = sign * 0.8 * depth
    world.move_subtree(drawer.object_id, round(math.sin(rad) * dist, 4), 0.0, round(math.cos(rad) * dist, 4))


def close_object(world: World, oid: str) -> str | None:
    obj = world.objects[oid]
    spec = world.spec(obj)
    if not spec.openable:
        return f"{oid} is not an Openable object"
    if not obj.is_open:
        return f"{oid} is already closed"
    obj.is_open = False
    if spec.kind == "part" and spec.contain == "in":
        _slide(world, obj, -1.0)
    if spec.cold_source:
        for cid in world.descendants(oid):
            world.objects[cid].temperature = "Cold"
            world.cooled.add(cid)
    world.touch()
    return None


def toggle(world: World, oid: str, on: bool) -> str | None:
    obj = world.objects[oid]
    spec = world.spec(obj)
    if not spec.toggleable:
        return "object is not toggleable"
    if on and obj.is_toggled:
        return "can't toggle object on if it's already on!"
    if not on and not obj.is_toggled:
        return "can't toggle object off if it's already off!"
    obj.is_toggled = on
    world.touch()
    if on and spec.name == "Faucet":
        for basin in _basins_under(world, obj):
            _run_water_if_on(world, basin)
    if on and spec.name == "Microwave":
        for cid in world.descendants(oid):
            child = world.objects[cid]
            if world.spec(child).cookable:
                child.is_cooked = True
            child.temperature = "Hot"
            world.heated.add(cid)
    return None


def _basins_under(world: World, faucet: SceneObject) -> list[SceneObject]:
    basins = [
        o for o in world.objects.values()
        if o.object_type == "SinkBasin" and not o.removed and o.distance_xz(faucet.x, faucet.z) <= FAUCET_REACH
    ]
    basins.sort(key=lambda b: b.distance_xz(faucet.x, faucet.z))
    return basins[:1]


def _run_water_if_on(world: World, basin: SceneObject) -> None:
    """Water from a running faucet cleans and fills what lies in ``basin``."""
    running = any(
        o.object_type == "Faucet" and o.is_toggled and basin in _basins_under(world, o)
        for o in world.objects.values()
    )
    if not running:
        return
    for cid in world.descendants(basin.object_id):
        child = world.objects[cid]
        cspec = world.spec(child)
        if child.is_dirty:
            child.is_dirty = False
        world.cleaned.add(cid)
        if cspec.can_fill:
            child.is_filled = True
    world.touch()


def slice_object(world: World, oid: str) -> str | None:
    obj = world.objects[oid]
    spec = world.spec(obj)
    if not spec.sliceable:
        return f"{obj.object_type} Does not have the CanBeSliced property!"
    if obj.is_sliced:
        return f"{oid} is already sliced"
    held = world.objects[world.held] if world.held else None
    if held is None or "Knife" not in held.object_type:
        return "Agent should be holding a knife before slicing."
    if oid == world.held:
        return "Cannot slice the object in the agent's hand"
    slice_type = spec.slice_type or f"{obj.object_type}Sliced"
    count = max(1, spec.slice_count)
    obj.is_sliced = True
    obj.removed = True
    if obj.object_type == "Egg":
        obj.is_broken = True
    long_x = obj.size_x >= obj.size_z
    length = obj.size_x if long_x else obj.size_z
    piece = length / count
    for k in range(count):
        offset = -length / 2.0 + piece * (k + 0.5)
        world.add_object(
            SceneObject(
                object_id=f"{oid}|{slice_type}_{k}",
                object_type=slice_type,
                x=round(obj.x + (offset if long_x else 0.0), 4),
                z=round(obj.z + (0.0 if long_x else offset), 4),
                y=obj.y,
                size_x=round(piece if long_x else obj.size_x, 4),
                size_y=obj.size_y,
                size_z=round(obj.size_z if long_x else piece, 4),
                facing=obj.facing,
                parent_id=obj.parent_id,
                room_id=obj.room_id,
                is_cooked=obj.is_cooked,
                is_dirty=obj.is_dirty,
                temperature=obj.temperature,
            )
        )
    world.touch()
    world.record_containment([f"{oid}|{slice_type}_{k}" for k in range(count)])
    return None
