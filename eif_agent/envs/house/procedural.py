"""ProcTHOR-like procedural houses: footprint, rooms, walls, doors, spawn.

ProcTHOR-10K cannot be downloaded here and a Unity build cannot run, so the
embedded simulator grows its own houses. The recipe follows ProcTHOR's:
a rectangular footprint split into rooms by recursive binary partition,
doors along a spanning tree of the room adjacency graph, furniture against
walls by room type, small objects on the receptacles that accept them (see
:mod:`eif_agent.envs.house.furnish`), then the same validity rule ProcTHOR
applies: every room must be reachable by the agent (>= 5 grid points) from
one spawn point. The layout is computed in integer quarter-metres so that
rooms, walls and door gaps sit exactly on the agent's 0.25 m grid.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from eif_agent.envs.base import Pose
from eif_agent.envs.house.catalog import Catalog, default_catalog
from eif_agent.envs.house.furnish import IdMaker, RoomPlan, furnish
from eif_agent.envs.house.navgrid import AGENT_RADIUS, ObstacleRaster, compute_reachable
from eif_agent.envs.house.placement import Rect
from eif_agent.envs.house.scene import GRID_SIZE, WALL_HEIGHT, House, Room, SceneObject, WallBox
from eif_agent.errors import InvalidArgumentError

Q = 0.25  # metres per layout unit (the agent's grid step)
WALL_T = 0.1  # wall thickness, metres
MIN_ROOM_Q = 10  # 2.5 m: smallest room side
DOOR_Q = 4  # 1.0 m door gaps
MIN_SHARED_Q = 6  # a wall shared by two rooms must be >= 1.5 m to take a door
DOOR_TOP = 2.1  # lintel bottom
DOOR_CLEAR = 0.7  # keep-out depth on each side of a door line (0.6 m clear + half a wall)
MIN_ROOM_POINTS = 5  # ProcTHOR's validity rule
STRUCTURE_TYPES = frozenset({"Doorway", "Window"})

#: scale -> (side range in quarters, room-count range, m^2 per room range, extra doors)
_SCALES: dict[str, tuple[tuple[int, int], tuple[int, int], tuple[float, float], tuple[int, int]]] = {
    "normal": ((20, 40), (2, 4), (12.0, 22.0), (0, 0)),
    "large": ((40, 64), (5, 9), (15.0, 28.0), (1, 3)),
}
_TYPE_WEIGHT = {"LivingRoom": 1.8, "Kitchen": 1.3, "Bedroom": 1.2, "Bathroom": 0.55}
_TYPE_RANK = {"LivingRoom": 0, "Kitchen": 1, "Bedroom": 1, "Bathroom": 2}

QRect = tuple[int, int, int, int]  # x0, z0, x1, z1 in quarters


@dataclass(frozen=True)
class _Door:
    a: int
    b: int
    vertical: bool  # the wall is the line x = line (else z = line)
    line: int
    lo: int  # gap along the wall, quarters
    hi: int


def generate_house(seed: int, scale: str = "normal", *, catalog: Catalog | None = None) -> House:
    """A valid furnished house, identical for equal ``(seed, scale)``.

    ``scale`` "normal" gives sides of 5-10 m and 2-4 rooms, "large" sides of
    10-16 m and 5-9 rooms (the paper's two house scales).
    """
    _validate(seed, scale)
    cat = catalog or default_catalog()
    rng = np.random.default_rng([int(seed), 0 if scale == "normal" else 1])
    (side_lo, side_hi), (n_lo, n_hi), (area_lo, area_hi), extra = _SCALES[scale]
    if scale == "normal":
        w, d = (int(v) for v in rng.integers(side_lo, side_hi + 1, size=2))
    else:
        w = int(rng.integers(side_lo, side_hi + 1))
        d = int(rng.integers(32, w + 1))
        if rng.random() < 0.5:
            w, d = d, w
    area = w * d * Q * Q
    n = int(np.clip(round(area / rng.uniform(area_lo, area_hi)), n_lo, n_hi))
    n = min(n, (w // MIN_ROOM_Q) * (d // MIN_ROOM_Q))
    types = _room_types(rng, n, scale)
    rects, kinds = _partition(rng, w, d, types)
    doors = _plan_doors(rng, rects, kinds, extra)
    rooms = [Room(f"room|{i}", k, r[0] * Q, r[1] * Q, r[2] * Q, r[3] * Q) for i, (r, k) in enumerate(zip(rects, kinds, strict=True))]
    ids = IdMaker()
    holes: dict[tuple[bool, int], list[Rect]] = {}
    keepout: list[Rect] = []
    hang_block: list[Rect] = []
    for door in doors:
        c, g0, g1 = door.line * Q, door.lo * Q, door.hi * Q
        holes.setdefault((door.vertical, door.line), []).append((g0, g1, 0.0, DOOR_TOP))
        keepout.append(_across(door.vertical, c, g0 - 0.05, g1 + 0.05, DOOR_CLEAR, DOOR_CLEAR))
    structure = _openings(rng, cat, rects, rooms, w, d, ids, holes, keepout, hang_block)
    walls = _walls(rects, w, d, holes)
    passages = keepout[: len(doors)]
    plans = [
        RoomPlan(room, _inner(r, w, d), [k for k in keepout if _touches(k, room)], [k for k in hang_block if _touches(k, room)],
                 [k for k in passages if _touches(k, room)])
        for room, r in zip(rooms, rects, strict=True)
    ]
    objects = structure + furnish(plans, rng, cat, ids)
    house = House(
        house_id=f"procthor-like-{scale}-{int(seed)}",
        bounds=(0.0, 0.0, w * Q, d * Q),
        rooms=rooms,
        walls=walls,
        objects=objects,
        reachable=[],
        start=Pose(0.0, 0.0, 0.0, 30.0),
        source={"kind": "procedural", "seed": int(seed), "scale": scale},
    )
    _make_reachable(house)
    return house


def _validate(seed: object, scale: object) -> None:
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or int(seed) < 0:
        raise InvalidArgumentError(f"seed must be a non-negative integer, got {seed!r}", hint="e.g. generate_house(7)")
    if scale not in _SCALES:
        raise InvalidArgumentError(f"unknown house scale {scale!r}", hint=f"use one of {', '.join(map(repr, _SCALES))}")


def _room_types(rng: np.random.Generator, n: int, scale: str) -> list[str]:
    """Every house has a kitchen and a living room; bigger ones add bedrooms and bathrooms."""
    if scale == "normal":
        return ["Kitchen", "LivingRoom", "Bedroom", "Bathroom"][:n]
    extra = rng.choice(["Bedroom", "Bathroom", "Kitchen", "LivingRoom"], size=n - 4, p=[0.45, 0.3, 0.1, 0.15])
    return ["Kitchen", "LivingRoom", "Bedroom", "Bathroom", *(str(t) for t in extra)]


def _capacity(a: int, b: int) -> int:
    """How many minimum-size rooms a guillotine split of an a x b rectangle can hold."""
    return (a // MIN_ROOM_Q) * (b // MIN_ROOM_Q)


def _partition(rng: np.random.Generator, w: int, d: int, types: list[str]) -> tuple[list[QRect], list[str]]:
    """Recursive binary partition with area shares following room-type weights.

    Types are then re-assigned by area rank so that living rooms are always
    the largest rooms and bathrooms the smallest, whatever the split did.
    """
    weights = [_TYPE_WEIGHT[t] * rng.uniform(0.85, 1.15) for t in types]
    order = rng.permutation(len(types))
    rects = _split(rng, (0, 0, w, d), [weights[i] for i in order])
    typed = sorted(zip(weights, types, strict=True), key=lambda p: (_TYPE_RANK[p[1]], -p[0]))
    by_area = sorted(rects, key=lambda r: (-(r[2] - r[0]) * (r[3] - r[1]), r[1], r[0]))
    pairs = sorted(zip(by_area, (t for _, t in typed), strict=True), key=lambda p: (p[0][1], p[0][0]))
    return [r for r, _ in pairs], [t for _, t in pairs]


def _split(rng: np.random.Generator, rect: QRect, weights: list[float]) -> list[QRect]:
    if len(weights) == 1:
        return [rect]
    x0, z0, x1, z1 = rect
    w, d = x1 - x0, z1 - z0
    n, total = len(weights), sum(weights)
    ks = sorted(range(1, n), key=lambda k: abs(sum(weights[:k]) / total - 0.5))
    axes = (0, 1) if w > d or (w == d and rng.random() < 0.5) else (1, 0)
    for k in ks:
        target = sum(weights[:k]) / total * rng.uniform(0.9, 1.1)
        for axis in axes:
            length, other = (w, d) if axis == 0 else (d, w)
            cuts = [c for c in range(MIN_ROOM_Q, length - MIN_ROOM_Q + 1) if _capacity(c, other) >= k and _capacity(length - c, other) >= n - k]
            if not cuts:
                continue
            c = min(cuts, key=lambda v: (abs(v - target * length), v))
            a, b = ((x0, z0, x0 + c, z1), (x0 + c, z0, x1, z1)) if axis == 0 else ((x0, z0, x1, z0 + c), (x0, z0 + c, x1, z1))
            return _split(rng, a, weights[:k]) + _split(rng, b, weights[k:])
    raise AssertionError(f"rectangle {rect} cannot hold {n} rooms")  # callers check capacity


def _plan_doors(rng: np.random.Generator, rects: list[QRect], kinds: list[str], extra: tuple[int, int]) -> list[_Door]:
    """Doors along a random spanning tree of door-capable walls, bathrooms as leaves where possible.

    The tree always exists: along every guillotine cut, the first rooms on
    either side share >= 2.5 m of wall (each room side is >= 2.5 m), and each
    half of a cut is connected the same way.
    """
    edges: list[tuple[int, int, bool, int, int, int]] = []
    for i, a in enumerate(rects):
        for j in range(i + 1, len(rects)):
            b = rects[j]
            if a[2] == b[0] or b[2] == a[0]:
                lo, hi = max(a[1], b[1]), min(a[3], b[3])
                if hi - lo >= MIN_SHARED_Q:
                    edges.append((i, j, True, a[2] if a[2] == b[0] else a[0], lo, hi))
            elif a[3] == b[1] or b[3] == a[1]:
                lo, hi = max(a[0], b[0]), min(a[2], b[2])
                if hi - lo >= MIN_SHARED_Q:
                    edges.append((i, j, False, a[3] if a[3] == b[1] else a[1], lo, hi))
    keys = rng.random(len(edges))
    order = sorted(range(len(edges)), key=lambda e: ((kinds[edges[e][0]] == "Bathroom") + (kinds[edges[e][1]] == "Bathroom"), keys[e]))
    parent = list(range(len(rects)))

    def find(v: int) -> int:
        while parent[v] != v:
            parent[v] = parent[parent[v]]
            v = parent[v]
        return v

    chosen: list[int] = []
    for e in order:
        ra, rb = find(edges[e][0]), find(edges[e][1])
        if ra != rb:
            parent[ra] = rb
            chosen.append(e)
    if len(chosen) != len(rects) - 1:
        raise AssertionError(f"rooms {rects} have no spanning tree of doors")
    spare = [e for e in order if e not in chosen and "Bathroom" not in (kinds[edges[e][0]], kinds[edges[e][1]])]
    n_extra = min(len(spare), int(rng.integers(extra[0], extra[1] + 1)))
    chosen += [spare[int(k)] for k in sorted(rng.choice(len(spare), size=n_extra, replace=False))] if n_extra else []
    doors = []
    for e in chosen:
        i, j, vertical, line, lo, hi = edges[e]
        start = int(rng.integers(lo + 1, hi - DOOR_Q))  # >= 0.25 m from either corner
        doors.append(_Door(i, j, vertical, line, start, start + DOOR_Q))
    return doors


def _across(vertical: bool, line: float, a: float, b: float, before: float, after: float) -> Rect:
    """A world rectangle spanning [a, b] along a wall line and [line-before, line+after] across it."""
    return (line - before, a, line + after, b) if vertical else (a, line - before, b, line + after)


def _touches(r: Rect, room: Room) -> bool:
    return r[0] < room.x1 and r[2] > room.x0 and r[1] < room.z1 and r[3] > room.z0


def _inner(r: QRect, w: int, d: int) -> Rect:
    """The room's floor inside its walls (interior walls are shared, exterior ones are all inside)."""
    inset = [0.01 + (WALL_T if v in (0, edge) else WALL_T / 2) for v, edge in zip(r, (w, d, w, d), strict=True)]
    return (r[0] * Q + inset[0], r[1] * Q + inset[1], r[2] * Q - inset[2], r[3] * Q - inset[3])


def _openings(rng: np.random.Generator, cat: Catalog, rects: list[QRect], rooms: list[Room], w: int, d: int, ids: IdMaker,
              holes: dict[tuple[bool, int], list[Rect]],
              keepout: list[Rect], hang_block: list[Rect]) -> list[SceneObject]:
    """A front door and windows in exterior walls: scene objects filling holes cut into the wall strip."""
    out: list[SceneObject] = []
    used: dict[tuple[bool, int], list[tuple[float, float]]] = {}

    def exterior_sides(r: QRect) -> list[tuple[bool, int, float, float, float]]:
        """(vertical, line, a, b, inward facing) for each side of r on the footprint edge."""
        sides = []
        if r[0] == 0:
            sides.append((True, 0, r[1] * Q, r[3] * Q, 90.0))
        if r[2] == w:
            sides.append((True, w, r[1] * Q, r[3] * Q, 270.0))
        if r[1] == 0:
            sides.append((False, 0, r[0] * Q, r[2] * Q, 0.0))
        if r[3] == d:
            sides.append((False, d, r[0] * Q, r[2] * Q, 180.0))
        return sides

    def cut(otype: str, side: tuple[bool, int, float, float, float], width: float, y0: float, height: float, room: Room) -> bool:
        vertical, line, a, b, facing = side
        lo, hi = a + 0.3, b - 0.3 - width
        if hi < lo:
            return False
        taken = used.setdefault((vertical, line), [])
        for _ in range(6):
            s = round(float(rng.uniform(lo, hi)), 2)
            if all(s + width + 0.2 <= t0 or s >= t1 + 0.2 for t0, t1 in taken):
                break
        else:
            return False
        taken.append((s, s + width))
        holes.setdefault((vertical, line), []).append((s, s + width, y0, y0 + height))
        c = line * Q + (WALL_T / 2 if line == 0 else -WALL_T / 2)
        x0, z0, x1, z1 = _across(vertical, c, s, s + width, WALL_T / 2 - 0.01, WALL_T / 2 - 0.01)
        depth_in = DOOR_CLEAR + 0.1 if otype == "Doorway" else 0.3
        zone = _across(vertical, line * Q, s, s + width, depth_in if line else 0.0, 0.0 if line else depth_in)
        (keepout if otype == "Doorway" else hang_block).append(zone)
        out.append(ids.make(otype, (x0 + x1) / 2, (z0 + z1) / 2, y0, x1 - x0, height, z1 - z0, facing=facing, room_id=room.room_id))
        return True

    order = sorted(range(len(rooms)), key=lambda i: ({"LivingRoom": 0, "Kitchen": 1}.get(rooms[i].room_type, 2), i))
    if "Doorway" in cat:
        spec = cat.get("Doorway")
        for i in order:
            sides = exterior_sides(rects[i])
            if sides and cut("Doorway", sides[int(rng.integers(len(sides)))], min(spec.size[0], 1.2), 0.0, min(spec.size[1], DOOR_TOP), rooms[i]):
                break
    if "Window" in cat:
        spec = cat.get("Window")
        height = min(spec.size[1], WALL_HEIGHT - 0.2 - spec.mount_height)
        for i in range(len(rooms)):
            sides = exterior_sides(rects[i])
            for _ in range(int(rng.choice(3, p=[0.25, 0.5, 0.25])) if sides else 0):
                width = spec.size[0] * rng.uniform(0.6, 1.1) * (0.6 if rooms[i].room_type == "Bathroom" else 1.0)
                cut("Window", sides[int(rng.integers(len(sides)))], round(float(width), 2), spec.mount_height, height, rooms[i])
    return out


def _walls(rects: list[QRect], w: int, d: int, holes: dict[tuple[bool, int], list[Rect]]) -> list[WallBox]:
    """Wall strips on every room boundary, with door gaps (plus lintels) and window holes cut out."""
    lines: dict[tuple[bool, int], list[tuple[int, int]]] = {}
    for x0, z0, x1, z1 in rects:
        for key, iv in (((True, x0), (z0, z1)), ((True, x1), (z0, z1)), ((False, z0), (x0, x1)), ((False, z1), (x0, x1))):
            lines.setdefault(key, []).append(iv)
    out: list[WallBox] = []
    for (vertical, line), ivs in sorted(lines.items()):
        top = w if vertical else d
        length = (d if vertical else w) * Q
        t0, t1 = (0.0, WALL_T) if line == 0 else (top * Q - WALL_T, top * Q) if line == top else (line * Q - WALL_T / 2, line * Q + WALL_T / 2)
        merged: list[list[int]] = []
        for lo, hi in sorted(ivs):
            if merged and lo <= merged[-1][1]:
                merged[-1][1] = max(merged[-1][1], hi)
            else:
                merged.append([lo, hi])
        for lo, hi in merged:
            a0, a1 = max(0.0, lo * Q - WALL_T / 2), min(length, hi * Q + WALL_T / 2)
            cur = a0
            for ha, hb, y0, y1 in sorted(h for h in holes.get((vertical, line), []) if lo * Q <= h[0] < hi * Q):
                pieces = [(cur, ha, 0.0, WALL_HEIGHT), (ha, hb, 0.0, y0), (ha, hb, y1, WALL_HEIGHT)]
                out.extend(_wall_box(vertical, t0, t1, *p) for p in pieces if p[1] - p[0] > 1e-9 and p[3] - p[2] > 1e-9)
                cur = hb
            if a1 - cur > 1e-9:
                out.append(_wall_box(vertical, t0, t1, cur, a1, 0.0, WALL_HEIGHT))
    return out


def _wall_box(vertical: bool, t0: float, t1: float, a: float, b: float, y0: float, y1: float) -> WallBox:
    r = (t0, a, t1, b) if vertical else (a, t0, b, t1)
    return WallBox(*(round(v, 4) for v in r), y0=round(y0, 4), y1=round(y1, 4))


def _components(house: House) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Grid x, z and component labels, computed exactly as ``compute_reachable`` walks.

    A node and the midpoint of each step are tested against the same
    clearance raster; labelling a lattice of nodes and midpoints (diagonal
    cells solid) gives the BFS components in one numpy pass instead of a
    Python BFS per furniture trial.
    """
    raster = ObstacleRaster(house)
    clear = raster.clearance()
    nx, nz = round(house.bounds[2] / GRID_SIZE) + 1, round(house.bounds[3] / GRID_SIZE) + 1
    X, Z = np.meshgrid(np.arange(nx) * GRID_SIZE, np.arange(nz) * GRID_SIZE)

    def free(px: np.ndarray, pz: np.ndarray) -> np.ndarray:
        ix = ((px - raster.x0) / raster.res).astype(np.int64)
        iz = ((pz - raster.z0) / raster.res).astype(np.int64)
        ok = (ix >= 0) & (ix < raster.nx) & (iz >= 0) & (iz < raster.nz)
        out = np.zeros(px.shape, dtype=bool)
        out[ok] = clear[iz[ok], ix[ok]] >= AGENT_RADIUS
        return out

    lattice = np.zeros((2 * nz - 1, 2 * nx - 1), dtype=bool)
    lattice[::2, ::2] = free(X, Z)
    lattice[::2, 1::2] = free(X[:, :-1] + GRID_SIZE / 2, Z[:, :-1])
    lattice[1::2, ::2] = free(X[:-1, :], Z[:-1, :] + GRID_SIZE / 2)
    labels, _ = ndimage.label(lattice)
    return X, Z, labels[::2, ::2]


def _make_reachable(house: House) -> None:
    """Drop furniture until every room has >= 5 points in the spawn's component, then set spawn + grid."""
    living = max((r for r in house.rooms if r.room_type == "LivingRoom"), key=lambda r: ((r.x1 - r.x0) * (r.z1 - r.z0), r.room_id))
    while True:
        X, Z, labels = _components(house)
        inside = [(r.x0 < X) & (r.x1 > X) & (r.z0 < Z) & (r.z1 > Z) for r in house.rooms]
        counts = np.bincount(labels.ravel())
        counts[0] = 0
        main = int(np.argmax(counts))
        ok = [int(np.count_nonzero((labels == main) & m)) >= MIN_ROOM_POINTS for m in inside]
        li = house.rooms.index(living)
        if all(ok):
            cand = np.argwhere((labels == main) & inside[li])
            cx, cz = (living.x0 + living.x1) / 2, (living.z0 + living.z1) / 2
            dist = (X[cand[:, 0], cand[:, 1]] - cx) ** 2 + (Z[cand[:, 0], cand[:, 1]] - cz) ** 2
            iz, ix = cand[int(np.argmin(dist))]
            start = (round(float(X[iz, ix]), 2), round(float(Z[iz, ix]), 2))
            break
        bad = {house.rooms[i].room_id for i, good in enumerate(ok) if not good}
        droppable = [o for o in house.objects if o.parent_id is None and o.object_type not in STRUCTURE_TYPES]
        victims = [o for o in droppable if o.room_id in bad] or droppable
        if not victims:
            raise AssertionError(f"{house.house_id}: empty house is not connected")  # doors guarantee it
        _drop(house, victims[-1].object_id)
    reachable = compute_reachable(house, start)
    if len(reachable) != int(counts[main]):
        raise AssertionError(f"{house.house_id}: grid labelling disagrees with compute_reachable")
    cells = set(reachable)
    runs = []
    for yaw, (dx, dz) in ((0, (0.0, 1.0)), (90, (1.0, 0.0)), (180, (0.0, -1.0)), (270, (-1.0, 0.0))):
        k = 0
        while (round(start[0] + (k + 1) * dx * GRID_SIZE, 2), round(start[1] + (k + 1) * dz * GRID_SIZE, 2)) in cells:
            k += 1
        runs.append((k, -yaw))
    house.reachable = reachable
    house.start = Pose(start[0], start[1], float(-max(runs)[1]), 30.0)


def _drop(house: House, object_id: str) -> None:
    """Remove an object and everything resting on or in it (children always follow their parent)."""
    gone = {object_id}
    for o in house.objects:
        if o.parent_id in gone:
            gone.add(o.object_id)
    house.objects = [o for o in house.objects if o.object_id not in gone]
