"""Turn a :class:`World` into the boxes the renderer draws.

Most objects are one solid box. Two kinds are drawn as shells so that what is
inside can be seen when it should be: an *open* openable receptacle (fridge,
cabinet, microwave...) loses its front face, and an open-topped container
(bowl, pot, sink basin, garbage can) is a floor plus four thin walls. Closed
openables are solid boxes and their contents are not drawn at all, which is
what "contents hidden while closed" means for a camera.
"""

from __future__ import annotations

import numpy as np

from eif_agent.envs.house.navgrid import AGENT_RADIUS, crosses_agent_discs
from eif_agent.envs.house.render import PATTERN_FLOOR, PATTERN_NONE, SceneArrays
from eif_agent.envs.house.scene import WALL_HEIGHT, SceneObject
from eif_agent.envs.house.world import World

WALL_COLOR = (226, 219, 204)
CEILING_COLOR = (242, 241, 236)
FLOOR_COLORS = {
    "Kitchen": (204, 202, 194),
    "LivingRoom": (176, 138, 98),
    "Bedroom": (192, 171, 150),
    "Bathroom": (172, 192, 204),
}
DEFAULT_FLOOR = (186, 164, 134)
SHELL = 0.04  # wall thickness of drawn shells, metres
JAMB = 0.06  # thickness of an open doorway's jambs along its width, metres

Box = tuple[float, float, float, float, float, float]


def _tint(color: tuple[int, int, int], other: tuple[int, int, int], amount: float) -> tuple[float, float, float]:
    return tuple(c * (1 - amount) + o * amount for c, o in zip(color, other, strict=True))  # type: ignore[return-value]


def object_color(world: World, obj: SceneObject) -> tuple[float, float, float]:
    """The type's colour, with state made visible: lit lamps glow, dirt and cooking darken."""
    spec = world.spec(obj)
    color: tuple[float, float, float] = tuple(float(c) for c in spec.color)  # type: ignore[assignment]
    if obj.is_toggled and spec.toggleable:
        color = tuple(min(255.0, c * 1.25 + 40) for c in color)  # type: ignore[assignment]
    if obj.is_dirty:
        color = _tint(tuple(int(c) for c in color), (96, 78, 52), 0.35)  # type: ignore[arg-type]
    if obj.is_cooked:
        color = _tint(tuple(int(c) for c in color), (110, 62, 28), 0.45)  # type: ignore[arg-type]
    return color


def _shell_boxes(obj: SceneObject, open_front: bool) -> list[Box]:
    """Floor and walls of a hollow box: open on top, or (``open_front``) roofed and open at its front.

    ``open_front`` is an opened fridge or cabinet (its door swings away from
    the ``facing`` side); otherwise the box is an open-topped container: a
    bowl, or an opened Box whose flaps are on top.
    """
    x0, z0, x1, z1 = obj.footprint()
    y0, y1 = obj.y, obj.top
    t = min(SHELL, 0.25 * min(obj.size_x, obj.size_z))
    tb = min(SHELL, 0.25 * obj.size_y)
    boxes: list[Box] = [(x0, y0, z0, x1, y0 + tb, z1)]  # floor
    walls = {
        0: (x0, y0, z1 - t, x1, y1, z1),  # +z side
        90: (x1 - t, y0, z0, x1, y1, z1),  # +x side
        180: (x0, y0, z0, x1, y1, z0 + t),  # -z side
        270: (x0, y0, z0, x0 + t, y1, z1),  # -x side
    }
    if open_front:
        front = int(round(obj.facing)) % 360
        front = front if front in walls else 0
        boxes.append((x0, y1 - tb, z0, x1, y1, z1))  # roof
        boxes.extend(box for side, box in walls.items() if side != front)
    else:
        boxes.extend(walls.values())
    return boxes


def _frame_boxes(obj: SceneObject, floor: np.ndarray | None = None, radius: float = AGENT_RADIUS) -> list[Box]:
    """An open doorway: two jambs and a lintel, so the passage through it stays clear.

    A jamb that would stand on reachable floor (within ``radius`` of a point of
    ``floor``) is left out. Why: a rebuilt benchmark house takes its walls
    from the reachable grid and its door box from the object list, and the two
    disagree (before this rule, 142 of the 191 open doorways of the development
    files had a jamb within 0.15 m of a reachable point). The simulator lets the
    agent walk there, so a jamb drawn there is an obstacle only the camera
    sees: the map blocks the passage that the agent could take.
    """
    x0, z0, x1, z1 = obj.footprint()
    y0, y1 = obj.y, obj.top
    t = JAMB
    lintel = max(y1 - 0.12, y0)
    if obj.size_x >= obj.size_z:
        jambs = [(x0, y0, z0, x0 + t, y1, z1), (x1 - t, y0, z0, x1, y1, z1)]
    else:
        jambs = [(x0, y0, z0, x1, y1, z0 + t), (x0, y0, z1 - t, x1, y1, z1)]
    if floor is not None and len(floor):
        jambs = [b for b in jambs if not crosses_agent_discs((b[0], b[2], b[3], b[5]), floor, radius)]
    return [*jambs, (x0, lintel, z0, x1, y1, z1)]


def object_boxes(world: World, obj: SceneObject, floor: np.ndarray | None = None) -> list[Box]:
    """The boxes drawn for ``obj``; ``floor``: the house's reachable points, for doorway jambs."""
    spec = world.spec(obj)
    if spec.kind == "structure" and spec.openable and obj.is_open:
        return _frame_boxes(obj, floor)
    if spec.contain == "in" and spec.openable and obj.is_open:
        return _shell_boxes(obj, open_front=not spec.opens_on_top)
    if spec.contain == "in" and not spec.openable and spec.kind != "part" and world.children(obj.object_id):
        return _shell_boxes(obj, open_front=False)
    x0, z0, x1, z1 = obj.footprint()
    return [(x0, obj.y, z0, x1, obj.top, z1)]


def build_scene_arrays(world: World) -> SceneArrays:
    """All boxes for the current state: floor, ceiling, walls, then visible objects."""
    house = world.house
    boxes: list[Box] = []
    ids: list[int] = []
    colors: list[tuple[float, float, float]] = []
    patterns: list[int] = []

    def add(box: Box, oid: int, color: tuple[float, float, float], pattern: int = PATTERN_NONE) -> None:
        boxes.append(box)
        ids.append(oid)
        colors.append(color)
        patterns.append(pattern)

    bx0, bz0, bx1, bz1 = house.bounds
    margin = 1.0
    if house.rooms:
        for room in house.rooms:
            color = FLOOR_COLORS.get(room.room_type, DEFAULT_FLOOR)
            add((room.x0, -0.05, room.z0, room.x1, 0.0, room.z1), 0, color, PATTERN_FLOOR)
    else:
        add((bx0 - margin, -0.05, bz0 - margin, bx1 + margin, 0.0, bz1 + margin), 0, DEFAULT_FLOOR, PATTERN_FLOOR)
    add((bx0 - margin, WALL_HEIGHT, bz0 - margin, bx1 + margin, WALL_HEIGHT + 0.05, bz1 + margin), 0, CEILING_COLOR)
    for w in house.walls:
        add((w.x0, w.y0, w.z0, w.x1, w.y1, w.z1), 0, WALL_COLOR)
    floor = np.asarray(house.reachable, dtype=float).reshape(-1, 2)
    for obj in world.objects.values():
        if world.is_hidden(obj):
            continue
        iid = world.instance_ids[obj.object_id]
        color = object_color(world, obj)
        for box in object_boxes(world, obj, floor):
            add(box, iid, color)
    return SceneArrays(
        boxes=np.asarray(boxes, np.float32).reshape(-1, 6),
        ids=np.asarray(ids, np.int32),
        colors=np.asarray(colors, np.float32).reshape(-1, 3),
        patterns=np.asarray(patterns, np.int32),
    )
