"""Placement primitives for procedural furnishing: walls, islands, surfaces, ids.

Furniture stands against walls facing into the room, each piece reserving a
clear zone in front of it, so every piece can be approached and walking
paths stay open; doors reserve the same kind of zone. Everything works on
rectangles and 1-D free intervals along a side, never on fine grids, because
thousands of houses must be cheap to generate. A side's frame is ``t`` along
it and ``u`` away from it, the same for a room wall and for the back edge of
a counter top, so one routine places a fridge in a room and a toaster on a
counter.
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from eif_agent.envs.house.catalog import Catalog
from eif_agent.envs.house.navgrid import BLOCKING_MAX_BOTTOM
from eif_agent.envs.house.scene import GRID_SIZE, Room, SceneObject, format_object_id

Rect = tuple[float, float, float, float]  # x0, z0, x1, z1
EPS = 1e-6
WALK_MARGIN = 0.25  # agent radius 0.2 plus slack for the 5 cm obstacle raster
MIN_WALK_POINTS = 8
_SIDES = ("S", "N", "W", "E")  # the wall a piece backs onto
_FACING = {"S": 0.0, "N": 180.0, "W": 90.0, "E": 270.0}  # ...and the yaw its front then looks toward
BACK_SIDE = {0: "S", 180: "N", 90: "W", 270: "E"}  # facing -> the side of its own footprint that is its back
OPPOSITE = {"S": "N", "N": "S", "W": "E", "E": "W"}


@dataclass
class RoomPlan:
    """What the structure leaves to the furnisher: the free floor and zones to keep clear."""

    room: Room
    inner: Rect  # floor inside the walls
    keepout: list[Rect]  # in front of doors: no floor piece may cover these
    hang_block: list[Rect]  # in front of windows: no wall-hung object either
    doors: list[Rect] = field(default_factory=list)  # the passage doors' zones: must stay connected


class IdMaker:
    """iTHOR object ids (``Type|+x|+y|+z``, y at the box centre), unique within one house."""

    def __init__(self) -> None:
        self.used: set[str] = set()

    def make(self, otype: str, x: float, z: float, y: float, sx: float, sy: float, sz: float, **kw: object) -> SceneObject:
        for k in range(50):  # two objects at the same printed position: nudge 1 cm
            oid = format_object_id(otype, x, y + sy / 2, z)
            if oid not in self.used:
                break
            x, z = (x + 0.01, z) if k % 2 == 0 else (x, z + 0.01)
        self.used.add(oid)
        r4 = lambda v: round(float(v), 4)  # noqa: E731
        return SceneObject(oid, otype, r4(x), r4(z), r4(y), r4(sx), r4(sy), r4(sz), **kw)  # type: ignore[arg-type]


@dataclass
class Item:
    """One piece of a group, in the group's frame: lx along the wall, lz away from it."""

    otype: str
    lx: float
    lz: float
    w: float
    d: float
    h: float
    turn: float = 0.0  # yaw relative to the group's facing (180: the piece faces the wall)


def side_frame(inner: Rect, side: str) -> tuple[float, float, float]:
    """(start, end) along a side of ``inner`` and the depth across it."""
    x0, z0, x1, z1 = inner
    return (x0, x1, z1 - z0) if side in "SN" else (z0, z1, x1 - x0)


def _to_world(inner: Rect, side: str, t0: float, t1: float, u0: float, u1: float) -> Rect:
    """Wall coordinates (t along the side, u distance from it) to a world rectangle."""
    x0, z0, x1, z1 = inner
    if side == "S":
        return (t0, z0 + u0, t1, z0 + u1)
    if side == "N":
        return (t0, z1 - u1, t1, z1 - u0)
    if side == "W":
        return (x0 + u0, t0, x0 + u1, t1)
    return (x1 - u1, t0, x1 - u0, t1)


def _to_side(inner: Rect, side: str, r: Rect) -> tuple[float, float, float, float]:
    """A world rectangle to wall coordinates (t0, t1, u0, u1): the inverse of ``_to_world``."""
    x0, z0, x1, z1 = inner
    if side == "S":
        return r[0], r[2], r[1] - z0, r[3] - z0
    if side == "N":
        return r[0], r[2], z1 - r[3], z1 - r[1]
    if side == "W":
        return r[1], r[3], r[0] - x0, r[2] - x0
    return r[1], r[3], x1 - r[2], x1 - r[0]


def overlaps(a: Rect, b: Rect) -> bool:
    return a[0] < b[2] - EPS and b[0] < a[2] - EPS and a[1] < b[3] - EPS and b[1] < a[3] - EPS


def _free_spans(a0: float, a1: float, width: float, blocked: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """Start positions s (as closed intervals) with [s, s+width] inside [a0, a1] and off every blocked interval."""
    last = a1 - width
    spans, cur = [], a0
    for lo, hi in sorted(blocked):
        if lo - width > cur + EPS:
            spans.append((cur, min(lo - width, last)))
        cur = max(cur, hi)
    spans.append((cur, last))
    return [(lo, max(lo, hi)) for lo, hi in spans if hi >= lo - EPS]


@dataclass
class Placer:
    """One room being furnished: occupied floor, reserved zones, per-receptacle surface use."""

    plan: RoomPlan
    rng: np.random.Generator
    cat: Catalog
    ids: IdMaker
    out: list[SceneObject]
    solids: list[tuple[Rect, float, float]] = field(default_factory=list)  # footprint, bottom, top
    keepout: list[Rect] = field(default_factory=list)
    surface: dict[str, list[Rect]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.keepout = list(self.plan.keepout)
        x0, z0, x1, z1 = self.plan.inner
        self._gx = [k * GRID_SIZE for k in range(int(np.ceil(x0 / GRID_SIZE)), int(np.floor(x1 / GRID_SIZE)) + 1)]
        self._gz = [k * GRID_SIZE for k in range(int(np.ceil(z0 / GRID_SIZE)), int(np.floor(z1 / GRID_SIZE)) + 1)]
        X, Z = np.meshgrid(self._gx, self._gz)
        self._free0 = (x0 + WALK_MARGIN <= X) & (x1 - WALK_MARGIN >= X) & (z0 + WALK_MARGIN <= Z) & (z1 - WALK_MARGIN >= Z)
        anchors = [self._free0 & (r[0] < X) & (r[2] > X) & (r[1] < Z) & (r[3] > Z) for r in self.plan.doors]
        self._anchors = [a for a in anchors if a.any()]

    def walkable(self, rect: Rect) -> bool:
        """Would the room stay walkable with ``rect`` occupied? A conservative grid test.

        Grid points within ``WALK_MARGIN`` of a footprint (box distance, which is
        never less than the true distance) count as blocked; all door zones must
        stay in one component holding most of the room's free points. This is the
        cheap local version of the house-wide reachability check, so that check
        almost never has to drop furniture afterwards.
        """
        free = self._free0.copy()
        for r in [*(s for s, y0, _ in self.solids if y0 < BLOCKING_MAX_BOTTOM), rect]:
            ix0, ix1 = bisect_right(self._gx, r[0] - WALK_MARGIN), bisect_left(self._gx, r[2] + WALK_MARGIN)
            iz0, iz1 = bisect_right(self._gz, r[1] - WALK_MARGIN), bisect_left(self._gz, r[3] + WALK_MARGIN)
            free[iz0:iz1, ix0:ix1] = False
        labels, n = ndimage.label(free)
        if n == 0:
            return False
        counts = np.bincount(labels.ravel())
        counts[0] = 0
        common = set(range(1, n + 1))
        for anchor in self._anchors:
            common &= set(np.unique(labels[anchor]).tolist())
        if not common:
            return False
        main = max(common, key=lambda lab: counts[lab])
        return bool(counts[main] >= max(MIN_WALK_POINTS, 0.85 * counts.sum()))

    def has(self, *types: str) -> bool:
        return all(t in self.cat for t in types)

    def size(self, otype: str, jitter: float = 0.08) -> tuple[float, float, float]:
        """Catalog median (w, h, d) scaled by one random factor, so houses differ a little."""
        s = float(self.rng.uniform(1 - jitter, 1 + jitter))
        w, h, d = self.cat.get(otype).size
        return round(w * s, 3), round(h * s, 3), round(d * s, 3)

    def emit(self, otype: str, frame: Rect, side: str, t0: float, t1: float, u0: float, u1: float, y: float, h: float,
             turn: float = 0.0, parent: SceneObject | None = None, occupy: bool = True, **kw: object) -> SceneObject:
        x0, z0, x1, z1 = _to_world(frame, side, t0, t1, u0, u1)
        obj = self.ids.make(otype, (x0 + x1) / 2, (z0 + z1) / 2, y, x1 - x0, h, z1 - z0, facing=(_FACING[side] + turn) % 360,
                            parent_id=parent.object_id if parent else None, room_id=self.plan.room.room_id, **kw)
        self.out.append(obj)
        if parent is not None and occupy:
            self.surface.setdefault(parent.object_id, []).append(obj.footprint())
        return obj

    def pick(self, options: list[tuple[str, float, float]]) -> tuple[str, float]:
        """A random option weighted by span length; half the time snug at one end of its span."""
        weights = np.array([hi - lo + 0.25 for _, lo, hi in options])
        side, lo, hi = options[int(self.rng.choice(len(options), p=weights / weights.sum()))]
        r = self.rng.random()
        t = lo if r < 0.25 else hi if r < 0.5 else float(self.rng.uniform(lo, hi))
        return side, min(max(round(t, 3), lo), hi)

    # ---------------------------------------------------------------- furniture
    def against_wall(self, items: list[Item], zone: float, sides: tuple[str, ...] = _SIDES) -> tuple[str, list[SceneObject]] | None:
        """Place a group with its back to a wall, its front zone clear of every other piece."""
        width, depth = max(i.lx + i.w for i in items), max(i.lz + i.d for i in items)
        top = max(i.h for i in items)
        options = []
        for side in sides:
            a0, a1, room_depth = side_frame(self.plan.inner, side)
            if depth + zone > room_depth + EPS:
                continue
            blocked = []
            for rect, y0, _ in self.solids:
                t0, t1, u0, u1 = _to_side(self.plan.inner, side, rect)
                if (u0 < depth - EPS and u1 > EPS and y0 < top) or (u0 < depth + zone - EPS and u1 > depth + EPS):
                    blocked.append((t0, t1))
            for rect in self.keepout:
                t0, t1, u0, u1 = _to_side(self.plan.inner, side, rect)
                if u0 < depth - EPS and u1 > EPS:
                    blocked.append((t0, t1))
            options += [(side, lo, hi) for lo, hi in _free_spans(a0, a1, width, blocked)]
        inner = self.plan.inner
        for _ in range(4 if options else 0):
            side, t0 = self.pick(options)
            if self.walkable(_to_world(inner, side, t0, t0 + width, 0.0, depth)):
                break
        else:
            return None
        objs = [self.emit(i.otype, inner, side, t0 + i.lx, t0 + i.lx + i.w, i.lz, i.lz + i.d, 0.0, i.h, i.turn) for i in items]
        self.solids.append((_to_world(inner, side, t0, t0 + width, 0.0, depth), 0.0, top))
        if zone > 0:
            self.keepout.append(_to_world(inner, side, t0, t0 + width, depth, depth + zone))
        return side, objs

    def piece(self, otype: str, zone: float, scale: float = 1.0, sides: tuple[str, ...] = _SIDES) -> SceneObject | None:
        w, h, d = self.size(otype)
        placed = self.against_wall([Item(otype, 0.0, 0.0, w * scale, d * scale, h)], zone, sides)
        return placed[1][0] if placed else None

    def island(self, items: list[Item], clearance: float) -> list[SceneObject] | None:
        """Place a group free-standing, with a walkway of ``clearance`` all around it."""
        width, depth = max(i.lx + i.w for i in items), max(i.lz + i.d for i in items)
        side = "S" if self.rng.random() < 0.5 else "W"
        wx, wz = (width, depth) if side == "S" else (depth, width)
        x0, z0, x1, z1 = self.plan.inner
        lo_x, hi_x, lo_z, hi_z = x0 + clearance, x1 - clearance - wx, z0 + clearance, z1 - clearance - wz
        if hi_x < lo_x or hi_z < lo_z:
            return None
        for k in range(20):
            px = (lo_x + hi_x) / 2 if k == 0 else float(self.rng.uniform(lo_x, hi_x))
            pz = (lo_z + hi_z) / 2 if k == 0 else float(self.rng.uniform(lo_z, hi_z))
            rect = (round(px, 3), round(pz, 3), round(px + wx, 3), round(pz + wz, 3))
            ring = (rect[0] - clearance, rect[1] - clearance, rect[2] + clearance, rect[3] + clearance)
            if any(overlaps(rect, k) for k in self.keepout) or any(overlaps(ring, s) for s, _, _ in self.solids):
                continue
            if not self.walkable(rect):
                continue
            a0 = rect[0] if side == "S" else rect[1]
            objs = [self.emit(i.otype, rect, side, a0 + i.lx, a0 + i.lx + i.w, i.lz, i.lz + i.d, 0.0, i.h, i.turn) for i in items]
            self.solids.append((rect, 0.0, max(i.h for i in items)))
            self.keepout.append(ring)
            return objs
        return None

    def hang(self, otype: str) -> SceneObject | None:
        """A wall-hung object at the type's mount height, clear of doors, windows and tall furniture."""
        spec = self.cat.get(otype)
        w, h, d = spec.size
        d, y = min(d, 0.12), spec.mount_height
        options = []
        for side in _SIDES:
            a0, a1, _ = side_frame(self.plan.inner, side)
            blocked = [(t0, t1) for rect, y0, y1 in self.solids if y0 < y + h and y1 > y
                       for t0, t1, u0, u1 in [_to_side(self.plan.inner, side, rect)] if u0 < d and u1 > EPS]
            for rect in self.keepout + self.plan.hang_block:
                t0, t1, u0, u1 = _to_side(self.plan.inner, side, rect)
                if u0 < d and u1 > EPS:
                    blocked.append((t0, t1))
            options += [(side, lo, hi) for lo, hi in _free_spans(a0 + 0.1, a1 - 0.1, w, blocked)]
        if not options:
            return None
        side, t0 = self.pick(options)
        obj = self.emit(otype, self.plan.inner, side, t0, t0 + w, 0.0, d, y, h)
        self.solids.append((obj.footprint(), y, y + h))
        return obj

    def on_top(self, parent: SceneObject, otype: str, w: float, h: float, d: float, **kw: object) -> SceneObject | None:
        """Stand ``otype`` on ``parent``'s top, back edge near the parent's back, facing the same way."""
        frame = parent.footprint()
        side = BACK_SIDE[int(round(parent.facing)) % 360]
        a0, a1, depth = side_frame(frame, side)
        w, d = min(w, a1 - a0 - 0.02), min(d, depth - 0.02)
        blocked = [(t0, t1) for r in self.surface.get(parent.object_id, [])
                   for t0, t1, u0, u1 in [_to_side(frame, side, r)] if u0 < d + 0.01 and u1 > 0.01]
        spans = _free_spans(a0 + 0.01, a1 - 0.01, w, blocked)
        if w <= 0 or d <= 0 or not spans:
            return None
        _, t0 = self.pick([(side, lo, hi) for lo, hi in spans])
        return self.emit(otype, frame, side, t0, t0 + w, 0.01, 0.01 + d, parent.top, h, parent=parent, **kw)

    def sink_on(self, counter: SceneObject) -> None:
        """Sink with its faucet behind it on one counter, plus the SinkBasin part things go into."""
        if not self.has("Sink", "Faucet"):
            return
        sw, sh, sd = self.size("Sink")
        fw, fh, fd = self.size("Faucet", 0.0)
        frame = counter.footprint()
        side = BACK_SIDE[int(round(counter.facing)) % 360]
        a0, a1, depth = side_frame(frame, side)
        sd = min(sd, depth - fd - 0.04)
        blocked = [(t0, t1) for r in self.surface.get(counter.object_id, []) for t0, t1, _, _ in [_to_side(frame, side, r)]]
        spans = _free_spans(a0 + 0.02, a1 - 0.02, sw, blocked)
        if not spans or sd < 0.25:
            return
        _, t0 = self.pick([(side, lo, hi) for lo, hi in spans])
        mid = t0 + sw / 2
        self.emit("Faucet", frame, side, mid - fw / 2, mid + fw / 2, 0.01, 0.01 + fd, counter.top, fh, parent=counter)
        sink = self.emit("Sink", frame, side, t0, t0 + sw, fd + 0.02, fd + 0.02 + sd, counter.top, sh, parent=counter)
        if "SinkBasin" in self.cat:
            basin = SceneObject(f"{sink.object_id}|SinkBasin", "SinkBasin", sink.x, sink.z, round(sink.top - 0.03, 4),
                                round(sink.size_x * 0.8, 4), 0.03, round(sink.size_z * 0.8, 4), facing=sink.facing,
                                parent_id=sink.object_id, room_id=sink.room_id)
            self.ids.used.add(basin.object_id)
            self.out.append(basin)

    def counter(self, length: float, depth: float) -> SceneObject | None:
        _, h, _ = self.size("CounterTop", 0.0)
        for scale in (1.0, 0.75, 0.55):
            placed = self.against_wall([Item("CounterTop", 0.0, 0.0, round(length * scale, 2), depth, h)], 0.6)
            if placed:
                return placed[1][0]
        return None
