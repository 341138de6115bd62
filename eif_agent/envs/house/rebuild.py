"""Rebuild a benchmark episode's house: floor raster, placed objects, cut-back furniture, walls.

The files give only the reachable grid and one AABB per category, and the reachable list is
the truth about free floor (an L-shaped counter's AABB spans the corner it wraps). So: the
0.25 m square around each reachable point is floor, a floor-standing object's box is cut back
clear of every agent disc, and what is neither floor nor furniture nor a thin gap is wall. The
0.05 m raster's cell edges fall on the free squares' edges, so a free square is exactly 5 x 5
cells and no rounding decides what is floor. A surface object with nothing listed beneath it
gets an *unlisted support* box (:mod:`eif_agent.envs.house.supports`), and a doorway across
reachable floor starts open. Conventions: ``docs/episode-rebuild.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from scipy import ndimage

from eif_agent.envs.base import Pose
from eif_agent.envs.house.catalog import Catalog, ObjectSpec, default_catalog
from eif_agent.envs.house.navgrid import AGENT_RADIUS, crosses_agent_discs
from eif_agent.envs.house.scene import (
    GRID_SIZE,
    WALL_HEIGHT,
    House,
    SceneObject,
    WallBox,
    format_object_id,
)
from eif_agent.envs.house.supports import (
    Box,
    Support,
    plan_supports,
    seat,
    support_height,
    support_kind,
)

if TYPE_CHECKING:
    from eif_agent.envs.house.episodes import EifEpisode

RES = 0.05  # metres per raster cell, as the paper's semantic map
MARGIN = 0.5  # metres of raster around the data, so the outer walls have thickness
FREE_HALF = GRID_SIZE / 2.0  # a reachable point frees the 0.25 m square around it
GAP = 0.3  # cells this close to furniture *and* to free floor stay floor, not thin walls
FRONT_CLEAR = 0.6  # metres before an openable container's open side that stay floor (see front_clearance)
FIT_MARGIN = 0.9  # metres: furniture reaches at most this far past the outermost reachable point
IN_OFFSET = 0.05  # metres above a container's bottom for things *in* it
BASIN_SCALE = 0.8  # a SinkBasin's footprint relative to its Sink's
BASIN_DEPTH = 0.03  # metres; the basin's slab sits just below the sink's top
MIN_PIECE, MIN_PIECE_SIDE, MAX_PIECES = 0.1, 0.2, 3  # m², m: cut-off remainders kept as low structure
_EPS = 1e-9


@dataclass(frozen=True)
class Raster:
    """A ``res`` grid; cell (iz, ix) spans ``[ox + ix*res, ox + (ix+1)*res]`` in x (same for z)."""

    ox: float
    oz: float
    nx: int
    nz: int
    res: float = RES

    @classmethod
    def around(cls, xs: np.ndarray, zs: np.ndarray, margin: float = MARGIN, res: float = RES) -> Raster:
        """Cover ``[min, max] + margin`` with cell edges on odd multiples of ``res / 2``."""
        off = res / 2.0
        ox = math.floor((float(xs.min()) - margin - off) / res) * res + off
        oz = math.floor((float(zs.min()) - margin - off) / res) * res + off
        nx = math.ceil((float(xs.max()) + margin - ox) / res)
        nz = math.ceil((float(zs.max()) + margin - oz) / res)
        return cls(round(ox, 6), round(oz, 6), nx, nz, res)

    def _span(self, lo: float, hi: float, origin: float, n: int) -> slice:
        a = math.floor((lo - origin) / self.res + 1e-6)
        b = max(math.ceil((hi - origin) / self.res - 1e-6), a + 1)
        return slice(min(max(a, 0), n), min(max(b, 0), n))

    def cells(self, box: Box) -> tuple[slice, slice]:
        """The (rows, columns) of every cell the box overlaps, clipped to the raster."""
        x0, z0, x1, z1 = box
        return self._span(z0, z1, self.oz, self.nz), self._span(x0, x1, self.ox, self.nx)

    def box_mask(self, mask: np.ndarray, box: Box) -> None:
        """Set every cell the box overlaps (so an object is never inside a wall box)."""
        mask[self.cells(box)] = True

    def free_floor(self, points: np.ndarray, half: float = FREE_HALF) -> np.ndarray:
        """The union of the squares of half-width ``half`` around ``points`` (N x 2, x z)."""
        mask = np.zeros((self.nz, self.nx), dtype=bool)
        k = int(round(half / self.res - 0.5))
        ix = np.floor((points[:, 0] - self.ox) / self.res).astype(int)
        iz = np.floor((points[:, 1] - self.oz) / self.res).astype(int)
        for dz in range(-k, k + 1):
            for dx in range(-k, k + 1):
                mask[np.clip(iz + dz, 0, self.nz - 1), np.clip(ix + dx, 0, self.nx - 1)] = True
        return mask

    def near(self, mask: np.ndarray, reach: float) -> np.ndarray:
        """Cells within ``reach`` of a set cell in the chessboard metric: square, not round,
        so merged wall outlines stay axis-aligned and the box count stays low."""
        k = int(round(reach / self.res))
        return ndimage.maximum_filter(mask, size=2 * k + 1, mode="constant", cval=False)

    def edge(self, c: int, r: int) -> tuple[float, float]:
        """World (x, z) of the corner before cell column ``c`` and row ``r``."""
        return round(self.ox + c * self.res, 4), round(self.oz + r * self.res, 4)


def _largest_rectangle(free: np.ndarray) -> tuple[int, int, int, int] | None:
    """Largest all-True sub-rectangle ``(r0, c0, r1, c1)`` (exclusive ends): the histogram
    method, O(cells). Ties keep the first found, so the result is deterministic."""
    rows, cols = free.shape
    heights = np.zeros(cols + 1, dtype=int)
    best: tuple[int, tuple[int, int, int, int]] | None = None
    for r in range(rows):
        heights[:cols] = np.where(free[r], heights[:cols] + 1, 0)
        hs = heights.tolist()
        stack: list[int] = []
        for c in range(cols + 1):
            while stack and hs[stack[-1]] >= hs[c]:
                ht = hs[stack.pop()]
                left = stack[-1] + 1 if stack else 0
                if ht and (best is None or ht * (c - left) > best[0]):
                    best = (ht * (c - left), (r - ht + 1, left, r + 1, c))
            stack.append(c)
    return best[1] if best else None


def _clear_cells(box: Box, points: np.ndarray, radius: float, res: float) -> tuple[np.ndarray, ...]:
    """Cut ``box`` into ``res`` cells from its corner (the last ones partial) and mark the
    cells that keep ``radius`` from every point: ``(x0s, x1s, z0s, z1s, free[z, x])``."""
    x0, z0, x1, z1 = box
    cx0 = x0 + res * np.arange(max(1, math.ceil((x1 - x0) / res - 1e-6)))
    cz0 = z0 + res * np.arange(max(1, math.ceil((z1 - z0) / res - 1e-6)))
    cx1, cz1 = np.minimum(cx0 + res, x1), np.minimum(cz0 + res, z1)
    dx = np.maximum(np.maximum(x0 - points[:, 0], 0.0), points[:, 0] - x1)
    dz = np.maximum(np.maximum(z0 - points[:, 1], 0.0), points[:, 1] - z1)
    near = points[dx * dx + dz * dz < radius * radius - _EPS]
    if len(near) == 0:
        return cx0, cx1, cz0, cz1, np.ones((len(cz0), len(cx0)), dtype=bool)
    px, pz = near[:, 0:1], near[:, 1:2]
    ddx = np.maximum(np.maximum(cx0[None, :] - px, 0.0), px - cx1[None, :])  # (P, nx)
    ddz = np.maximum(np.maximum(cz0[None, :] - pz, 0.0), pz - cz1[None, :])  # (P, nz)
    blocked = (ddz[:, :, None] ** 2 + ddx[:, None, :] ** 2 < radius * radius - _EPS).any(axis=0)
    return cx0, cx1, cz0, cz1, ~blocked


def shrink_clear_of(
    box: Box, points: np.ndarray, radius: float = AGENT_RADIUS, res: float = RES, avoid: tuple[Box, ...] = ()
) -> tuple[Box | None, list[Box]]:
    """Cut ``box`` back so that it keeps ``radius`` from every point: the largest clear
    sub-rectangle (``box`` itself if nothing is near, ``None`` if no cell is clear), and further
    clear rectangles big enough to matter (an L-shaped counter's other arm), which also keep off
    the ``avoid`` boxes (other furniture stands in the empty corner of an L's bounding box)."""
    cx0, cx1, cz0, cz1, free = _clear_cells(box, points, radius, res)
    if free.all():
        return box, []

    def world(rect: tuple[int, int, int, int]) -> Box:
        r0, c0, r1, c1 = rect
        return (float(cx0[c0]), float(cz0[r0]), float(cx1[c1 - 1]), float(cz1[r1 - 1]))

    rect = _largest_rectangle(free)
    main, pieces = (world(rect) if rect else None), []
    for ax0, az0, ax1, az1 in avoid:
        cols = (cx0 < ax1 - _EPS) & (cx1 > ax0 + _EPS)
        free[((cz0 < az1 - _EPS) & (cz1 > az0 + _EPS))[:, None] & cols[None, :]] = False
    while len(pieces) < MAX_PIECES and rect is not None:
        free[rect[0] : rect[2], rect[1] : rect[3]] = False
        rect = _largest_rectangle(free)
        if rect is not None:
            x0, z0, x1, z1 = world(rect)
            if (x1 - x0) * (z1 - z0) < MIN_PIECE or min(x1 - x0, z1 - z0) < MIN_PIECE_SIDE:
                break
            pieces.append((x0, z0, x1, z1))
    return main, pieces


def nearest_clear_cell(x: float, z: float, points: np.ndarray, reach: float = 0.5) -> Box | None:
    """The raster cell nearest (x, z) within ``reach`` that keeps the agent radius from every
    point: the box of an object whose whole footprint lies in agent discs."""
    cx0, cx1, cz0, cz1, free = _clear_cells((x - reach, z - reach, x + reach, z + reach), points, AGENT_RADIUS, RES)
    rows, cols = np.nonzero(free)
    if len(rows) == 0:
        return None
    k = int(np.argmin(((cx0[cols] + cx1[cols]) / 2 - x) ** 2 + ((cz0[rows] + cz1[rows]) / 2 - z) ** 2))
    return (float(cx0[cols[k]]), float(cz0[rows[k]]), float(cx1[cols[k]]), float(cz1[rows[k]]))


def wall_mask(raster: Raster, free: np.ndarray, furniture: np.ndarray, gap: float = GAP) -> np.ndarray:
    """Wall = neither free floor, nor furniture, nor a thin gap between the two."""
    return ~(free | furniture | (raster.near(free, gap) & raster.near(furniture, gap)))


def front_strip(footprint: Box, facing: float, depth: float = FRONT_CLEAR) -> Box:
    """The ``depth``-deep rectangle before the side of ``footprint`` that ``facing`` (0, 90, 180, 270) names."""
    x0, z0, x1, z1 = footprint
    return {
        0.0: (x0, z1, x1, z1 + depth),
        90.0: (x1, z0, x1 + depth, z1),
        180.0: (x0, z0 - depth, x1, z0),
        270.0: (x0 - depth, z0, x0, z1),
    }[facing % 360.0]


def front_clearance(raster: Raster, free: np.ndarray, fronts: list[tuple[Box, float]],
                    depth: float = FRONT_CLEAR) -> np.ndarray:
    """Cells between the open side of floor-standing openable containers and the free floor.

    Why: the free floor is only where the agent's disc fits, and a fridge's
    front is often 0.3-0.4 m from the nearest reachable square, wider than the
    :data:`GAP` rule spares. The raster then drew a 5 cm wall a step in front
    of the door (short_dev 102: the egg on the fridge's floor showed only
    through a 0.3 m slot at the fridge's side). A container is opened and
    looked into from the floor in front of it, so nothing stands there.

    Each line of cells leaving the face (a column for a face to ±z, a row for
    ±x) is cleared up to its first free cell, if one lies within ``depth``; a
    line that meets no free floor is left alone, so the clearance never
    spills sideways into a real wall (a fridge set into a corner) and never
    opens a wall the container merely backs onto.
    """
    clear = np.zeros_like(free)
    for footprint, facing in fronts:
        rows, cols = raster.cells(front_strip(footprint, facing, depth))
        sub = free[rows, cols]
        if not sub.size:
            continue
        axis = 0 if facing % 180.0 == 0.0 else 1  # the axis that leaves the face
        away = sub if facing in (0.0, 90.0) else np.flip(sub, axis=axis)
        before = (np.cumsum(away, axis=axis) == 0) & away.any(axis=axis, keepdims=True)
        clear[rows, cols] |= before if facing in (0.0, 90.0) else np.flip(before, axis=axis)
    return clear


def merge_walls(wall: np.ndarray, raster: Raster, height: float = WALL_HEIGHT) -> list[WallBox]:
    """Greedy row-run merging: a run of wall cells extends the box above it when both ends match."""
    boxes: list[WallBox] = []
    open_runs: dict[tuple[int, int], int] = {}  # (c0, c1) -> first row
    padded = np.zeros((wall.shape[0] + 1, wall.shape[1] + 2), dtype=np.int8)
    padded[:-1, 1:-1] = wall
    for r in range(padded.shape[0]):
        edges = np.flatnonzero(np.diff(padded[r])).tolist()
        runs = set(zip(edges[0::2], edges[1::2], strict=True))
        for c0, c1 in sorted(set(open_runs) - runs):
            boxes.append(WallBox(*raster.edge(c0, open_runs.pop((c0, c1))), *raster.edge(c1, r), 0.0, height))
        for run in sorted(runs - set(open_runs)):
            open_runs[run] = r
    return boxes


def cardinal_yaw(dx: float, dz: float) -> float:
    """The yaw in {0, 90, 180, 270} nearest the direction (dx, dz); 0 for a zero vector."""
    if abs(dx) < _EPS and abs(dz) < _EPS:
        return 0.0
    return max(((dz, 0.0), (dx, 90.0), (-dz, 180.0), (-dx, 270.0)), key=lambda s: s[0] - _EPS * s[1])[1]


def longest_run_yaw(reachable: list[tuple[float, float]]) -> float:
    """The spawn yaw: the cardinal direction with the longest straight run of reachable cells
    (ties to the first of 0, 90, 180, 270), so the start pose is deterministic and open."""
    cells = {(round(x / GRID_SIZE), round(z / GRID_SIZE)) for x, z in reachable}
    sx, sz = round(reachable[0][0] / GRID_SIZE), round(reachable[0][1] / GRID_SIZE)
    best, best_yaw = -1, 0.0
    for yaw, (ddx, ddz) in ((0.0, (0, 1)), (90.0, (1, 0)), (180.0, (0, -1)), (270.0, (-1, 0))):
        k = 0
        while (sx + (k + 1) * ddx, sz + (k + 1) * ddz) in cells:
            k += 1
        if k > best:
            best, best_yaw = k, yaw
    return best_yaw


@dataclass
class _Item:
    """One object while the house is assembled: listed pivot, footprint, decisions so far."""

    name: str
    spec: ObjectSpec
    x: float  # pivot, as listed: ids, facing and parent lookup use it
    z: float
    sx: float
    sz: float
    parent: int | None = None
    placement: str = ""  # receptacle | beneath | floor | wall | part | unlisted support h=…
    base: float = 0.0  # bottom of a parentless, non-wall object: 0, or an unlisted support's top
    y: float | None = None
    h: float = 0.0
    box: Box | None = None  # collision box of a floor-standing object
    cx: float = field(init=False)  # footprint centre: the pivot unless shifted inside
    cz: float = field(init=False)

    def __post_init__(self) -> None:
        self.cx, self.cz = self.x, self.z

    def footprint(self) -> Box:
        return (self.cx - self.sx / 2, self.cz - self.sz / 2, self.cx + self.sx / 2, self.cz + self.sz / 2)

    def contains(self, x: float, z: float) -> bool:
        x0, z0, x1, z1 = self.footprint()
        return x0 - _EPS <= x <= x1 + _EPS and z0 - _EPS <= z <= z1 + _EPS


def _fit_into(items: list[_Item], pts: np.ndarray) -> dict[int, list[float]]:
    """A pivot is not always the AABB centre (a counter's pivot can sit at one end, so the
    centred box pokes a metre out of the house): slide a furniture footprint that crosses the
    reachable extent + FIT_MARGIN on one side back inside, keeping the pivot within it."""
    lo, hi = pts.min(axis=0) - FIT_MARGIN, pts.max(axis=0) + FIT_MARGIN
    shifted = {}
    for i, it in enumerate(items):
        if it.spec.kind != "furniture" or it.spec.mount == "wall":
            continue
        moves = [0.0, 0.0]
        for axis, (p, s) in enumerate(((it.x, it.sx), (it.z, it.sz))):
            a, b = p - s / 2, p + s / 2
            if a < lo[axis] and b <= hi[axis]:
                moves[axis] = round(min(lo[axis] - a, hi[axis] - b, s / 2), 4)
            elif b > hi[axis] and a >= lo[axis]:
                moves[axis] = -round(min(b - hi[axis], a - lo[axis], s / 2), 4)
        if any(moves):
            it.cx, it.cz = it.x + moves[0], it.z + moves[1]
            shifted[i] = moves
    return shifted


def _choose_parents(items: list[_Item]) -> None:
    """Parent rule: the smallest accepting receptacle whose footprint holds the pivot; else the
    smallest floor-standing or receptacle furniture beneath (on its top anyway: not a TV); a
    parent so far is strictly larger than its child, so the relation is acyclic. Else the
    smallest *floor-mounted* furniture with a top beneath, even a smaller one (a TV wider than
    its listed stand): floor-mounted furniture never has a parent, so no cycle either.
    Else nothing listed holds it (placement ``floor``; it may get an unlisted support later)."""
    for i, it in enumerate(items):
        if not it.placement and it.spec.mount in ("wall", "floor"):
            it.placement = it.spec.mount
        if it.placement:
            continue
        area = it.sx * it.sz
        beneath = [j for j, o in enumerate(items) if j != i and o.spec.mount != "wall" and o.contains(it.x, it.z)]
        under = [j for j in beneath if items[j].sx * items[j].sz > area]
        accepting = [j for j in under if items[j].spec.contain and items[j].spec.accepts(it.spec.name)]
        furniture = [j for j in under if items[j].spec.mount == "floor" or (items[j].spec.kind == "furniture" and items[j].spec.contain)]
        smaller = [j for j in beneath if items[j].spec.mount == "floor" and items[j].spec.contain == "on"]
        for kind, pool in (("receptacle", accepting), ("beneath", furniture), ("beneath", smaller)):
            if pool:
                it.parent, it.placement = min(pool, key=lambda j: (items[j].sx * items[j].sz, j)), kind
                break
        else:
            it.placement = "floor"


def _place_height(items: list[_Item], i: int) -> float:
    """Bottom height (parents first): floor 0, wall at its mount height, *in* a receptacle
    5 cm above its bottom, *on* it (or on unaccepting furniture) at its top."""
    it = items[i]
    if it.y is None:
        it.h = BASIN_DEPTH if it.placement == "part" else float(it.spec.size[1])
        if it.parent is None:
            it.y = float(it.spec.mount_height) if it.placement == "wall" else it.base
        else:
            parent, base = items[it.parent], _place_height(items, it.parent)
            if it.placement == "part":
                it.y = base + parent.h - BASIN_DEPTH
            elif it.placement == "receptacle" and parent.spec.contain == "in":
                it.y = base + IN_OFFSET
            else:
                it.y = base + parent.h
    return it.y


def _object_ids(items: list[_Item]) -> list[str]:
    """iTHOR-style ids from the listed pivot; a clash nudges x by 0.01 until unique; a part
    (SinkBasin) is ``parent_id|Type``."""
    taken: set[str] = set()
    ids: list[str] = []
    for it in items:
        if it.placement == "part" and it.parent is not None:
            ids.append(f"{ids[it.parent]}|{it.spec.name}")
            continue
        y, k = (it.y or 0.0) + it.h / 2, 0
        oid = format_object_id(it.spec.name, it.x, y, it.z)
        while oid in taken:
            k += 1
            oid = format_object_id(it.spec.name, it.x + 0.01 * k, y, it.z)
        taken.add(oid)
        ids.append(oid)
    return ids


def _cut_back(items: list[_Item], i: int, standing: list[int], pts: np.ndarray, shrunk: dict[int, float]) -> list[WallBox]:
    """Give floor-standing ``items[i]`` its collision box, cut clear of the agent discs; returns
    the clear remainders as low structure (kept off the other standing footprints)."""
    it = items[i]
    others = tuple(items[j].footprint() for j in standing if j != i)
    box, pieces = shrink_clear_of(it.footprint(), pts, avoid=others)
    it.box = box or nearest_clear_cell(it.cx, it.cz, pts) or (it.cx, it.cz, it.cx, it.cz)
    if box != it.footprint():
        shrunk[i] = round((it.box[2] - it.box[0]) * (it.box[3] - it.box[1]) / max(it.sx * it.sz, _EPS), 4)
    return [WallBox(*p, 0.0, round(it.h, 4)) for p in pieces]


def _box_of(w: WallBox) -> Box:
    return (w.x0, w.z0, w.x1, w.z1)


def _lift_unsupported(
    items: list[_Item],
    standing: list[int],
    pts: np.ndarray,
    catalog: Catalog,
    shrunk: dict[int, float],
    structure: list[WallBox],
    unsupported: dict[int, str],
) -> list[tuple[tuple[int, ...], Box, float]]:
    """Put every surface object that has nothing listed beneath it on an unlisted support.

    An object whose listed footprint crosses an agent disc stays on the floor and is cut back
    like furniture (no support where the agent stands). The others get a support under their
    *seat*: the footprint cut away from the furniture boxes and low structure (final here) and
    the doorways that it grazes. A refused object's box is then something every support must
    avoid too, so the planning repeats until nothing more is refused. Why each refused object
    stays on the floor goes into ``unsupported``. Returns (members, box, height) per support.
    """
    orphans = [i for i in standing if items[i].spec.mount == "surface"]
    listed = [(it.spec.name, it.x, it.z) for it in items if it.placement != "part"]
    height = {i: support_height(support_kind(items[i].spec.name, items[i].x, items[i].z, listed), catalog) for i in orphans}
    avoid = [b for i in standing if i not in height and (b := items[i].box) is not None] + [_box_of(w) for w in structure]
    avoid += [it.footprint() for it in items if it.spec.name == "Doorway"]  # nothing stands in a doorway
    for i in orphans:
        if crosses_agent_discs(items[i].footprint(), pts):
            unsupported[i] = "footprint crosses an agent disc"
    groups: list[Support] = []
    while True:
        for i in [i for i in orphans if i in unsupported]:
            pieces = _cut_back(items, i, standing, pts, shrunk)
            structure += pieces
            avoid += [items[i].box or items[i].footprint(), *map(_box_of, pieces)]
        orphans = [i for i in orphans if i not in unsupported]
        seats = {i: seat(items[i].footprint(), (items[i].x, items[i].z), avoid) for i in orphans}
        needs = [(i, box, height[i]) for i, box in seats.items() if box is not None]
        for i, box in seats.items():
            if box is None:
                unsupported[i] = "pivot inside a doorway or another object's box"
        if len(needs) < len(orphans):
            continue
        groups, refused = plan_supports(needs, pts, avoid)
        if not refused:  # a seat is clear by construction; kept for safety
            break
        for i in refused:
            unsupported[i] = "no clear support"
    for g in groups:
        for i in g.members:
            it = items[i]
            it.base, it.box, it.placement = g.height, it.footprint(), f"unlisted support h={g.height:.2f}"
    return [(g.members, g.box, g.height) for g in groups]


def rebuild_house(episode: EifEpisode, catalog: Catalog | None = None) -> House:
    """Assemble the :class:`House` of one parsed episode."""
    catalog = catalog or default_catalog()
    pts = np.asarray(episode.reachable, dtype=float)
    items = [_Item(o.name, catalog.get(o.name), o.x, o.z, o.size_x, o.size_z) for o in episode.objects]
    basin, scale = catalog.get("SinkBasin"), BASIN_SCALE
    items += [_Item("SinkBasin", basin, it.x, it.z, it.sx * scale, it.sz * scale, i, "part") for i, it in enumerate(items) if it.spec.name == "Sink"]
    shifted = _fit_into(items, pts)
    _choose_parents(items)
    for i in range(len(items)):
        _place_height(items, i)  # heights of all; bottoms as if every orphan stood on the floor

    shrunk: dict[int, float] = {}
    structure: list[WallBox] = []
    standing = [i for i, it in enumerate(items) if it.parent is None and it.placement != "wall"]
    for i in standing:
        if items[i].spec.mount != "surface":  # listed floor furniture first: supports avoid it
            structure += _cut_back(items, i, standing, pts, shrunk)
    unsupported: dict[int, str] = {}
    supports = _lift_unsupported(items, standing, pts, catalog, shrunk, structure, unsupported)
    for it in items:  # again, now that some orphans (and what sits on them) stand on supports
        it.y = None
    for i in range(len(items)):
        _place_height(items, i)

    feet = np.array([it.footprint() for it in items]).reshape(-1, 4)
    xs = np.concatenate([pts[:, 0] - FREE_HALF, pts[:, 0] + FREE_HALF, feet[:, 0], feet[:, 2]])
    zs = np.concatenate([pts[:, 1] - FREE_HALF, pts[:, 1] + FREE_HALF, feet[:, 1], feet[:, 3]])
    raster = Raster.around(xs, zs)
    free = raster.free_floor(pts)
    furniture = np.zeros_like(free)
    for it in items:
        if it.box is not None:
            raster.box_mask(furniture, it.footprint())  # the listed footprint is never wall
    # nor is any structure drawn: a support's margin and a cut-off piece under a full-height wall
    # would hide what stands on them (short_dev 23: a 0.1 m wall between a bowl and the floor)
    for box in [*map(_box_of, structure), *(box for _, box, _ in supports)]:
        raster.box_mask(furniture, box)
    pivots = np.array([(it.x, it.z) for it in items]).reshape(-1, 2)
    nearest = np.argmin(((pivots[:, None, :] - pts[None, :, :]) ** 2).sum(axis=2), axis=1) if items else []
    facings = [cardinal_yaw(float(pts[n][0]) - it.x, float(pts[n][1]) - it.z) for n, it in zip(nearest, items, strict=True)]
    fronts = [(it.box if it.box is not None else it.footprint(), facings[i]) for i, it in enumerate(items)
              if it.parent is None and it.placement == "floor" and it.spec.openable and it.spec.contain == "in"]
    wall = wall_mask(raster, free, furniture) & ~front_clearance(raster, free, fronts)
    rows, cols = np.nonzero(~wall)
    bounds = (*raster.edge(cols.min(), rows.min()), *raster.edge(cols.max() + 1, rows.max() + 1))

    ids = _object_ids(items)
    objects = []
    doorways: dict[str, str] = {}
    for i, it in enumerate(items):
        x0, z0, x1, z1 = it.box if it.box is not None else it.footprint()
        obj = SceneObject(
            object_id=ids[i], object_type=it.spec.name,
            x=round((x0 + x1) / 2, 4), z=round((z0 + z1) / 2, 4), y=round(float(it.y or 0.0), 4),
            size_x=round(x1 - x0, 4), size_y=round(it.h, 4), size_z=round(z1 - z0, 4),
            facing=facings[i],
            parent_id=None if it.parent is None else ids[it.parent],
        )
        if obj.object_type == "Doorway":
            # a door the agent walks through must be open; one off the reachable floor stays shut
            obj.is_open = crosses_agent_discs(obj.footprint(), pts)
            doorways[obj.object_id] = "open" if obj.is_open else "closed"
        objects.append(obj)
    source = {
        "kind": "eif_episode", "split": episode.split, "index": episode.index, "house_id": episode.house_id,
        "listed": {ids[i]: [it.name, it.x, it.z, it.sx, it.sz] for i, it in enumerate(items)},
        "placement": {ids[i]: it.placement for i, it in enumerate(items)},
        "shifted": {ids[i]: move for i, move in shifted.items()},
        "shrunk": {ids[i]: kept for i, kept in shrunk.items()},
        "low_structure": len(structure),
        "unlisted_supports": [
            {"box": list(box), "height": h, "objects": [ids[i] for i in members]} for members, box, h in supports
        ],
        "unsupported": {ids[i]: why for i, why in sorted(unsupported.items())},
        "doorways": doorways,
    }
    return House(
        house_id=f"eif-{episode.split}-{episode.index}-house{episode.house_id}",
        bounds=bounds,
        rooms=[],
        walls=merge_walls(wall, raster) + structure + [WallBox(*box, 0.0, h) for _, box, h in supports],
        objects=objects,
        reachable=list(episode.reachable),
        start=Pose(*episode.reachable[0], longest_run_yaw(episode.reachable), horizon=30.0),
        source=source,
    )
