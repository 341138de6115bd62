"""Geometry of a rebuilt benchmark house: floor raster, shrunk furniture, walls.

The episode files give only reachable grid points and one AABB per object
category, so the house is inferred: the 0.25 m square around each reachable
point is floor, and whatever is neither floor nor furniture is wall. The
reachable list is the truth about free floor (a ProcTHOR L-shaped counter's
AABB spans the corner it wraps), so a floor-standing object's *box* is cut
back to the largest sub-rectangle of its listed footprint that keeps clear of
every reachable point's agent disc; the listed footprint is kept in
``House.source["listed"]``. Everything runs on a 0.05 m numpy raster whose cell
edges fall on the free squares' edges (odd multiples of 0.125 m), so a free
square is exactly 5 x 5 cells and no rounding decides what is floor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy import ndimage

from eif_agent.envs.base import Pose
from eif_agent.envs.house.catalog import Catalog, ObjectSpec, default_catalog
from eif_agent.envs.house.navgrid import AGENT_RADIUS
from eif_agent.envs.house.scene import GRID_SIZE, WALL_HEIGHT, House, SceneObject, WallBox, format_object_id

if TYPE_CHECKING:
    from eif_agent.envs.house.episodes import EifEpisode

RES = 0.05  # metres per raster cell, as the paper's semantic map
MARGIN = 0.5  # metres of raster around the data, so the outer walls have thickness
FREE_HALF = GRID_SIZE / 2.0  # a reachable point frees the 0.25 m square around it
GAP = 0.3  # cells this close to furniture *and* to free floor stay floor, not thin walls
IN_OFFSET = 0.05  # metres above a container's bottom for things *in* it
BASIN_SCALE = 0.8  # a SinkBasin's footprint relative to its Sink's
BASIN_DEPTH = 0.03  # metres; the basin's slab sits just below the sink's top
_EPS = 1e-9


@dataclass(frozen=True)
class Raster:
    """A 0.05 m grid; cell (iz, ix) spans ``[ox + ix*res, ox + (ix+1)*res]`` in x (same for z)."""

    ox: float
    oz: float
    nx: int
    nz: int
    res: float = RES

    @classmethod
    def around(cls, xs: np.ndarray, zs: np.ndarray, margin: float = MARGIN, res: float = RES) -> Raster:
        """Cover ``[min, max] + margin`` with edges on odd multiples of ``res / 2``."""
        off = res / 2.0
        ox = math.floor((float(xs.min()) - margin - off) / res) * res + off
        oz = math.floor((float(zs.min()) - margin - off) / res) * res + off
        nx = math.ceil((float(xs.max()) + margin - ox) / res)
        nz = math.ceil((float(zs.max()) + margin - oz) / res)
        return cls(round(ox, 6), round(oz, 6), nx, nz, res)

    def span(self, lo: float, hi: float, origin: float, n: int) -> slice:
        """Cells whose centres lie in ``[lo, hi]`` along one axis."""
        a = math.ceil((lo - origin) / self.res - 0.5 - _EPS)
        b = math.floor((hi - origin) / self.res - 0.5 + _EPS) + 1
        return slice(max(a, 0), min(max(b, a), n))

    def box_mask(self, mask: np.ndarray, box: tuple[float, float, float, float]) -> None:
        """Set the cells whose centres lie in ``(x0, z0, x1, z1)``."""
        x0, z0, x1, z1 = box
        mask[self.span(z0, z1, self.oz, self.nz), self.span(x0, x1, self.ox, self.nx)] = True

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

    def distance(self, mask: np.ndarray) -> np.ndarray:
        """Metres from each cell centre to the nearest set cell (0 on set cells)."""
        if not mask.any():
            return np.full(mask.shape, np.inf)
        return ndimage.distance_transform_edt(~mask) * self.res


def _segments(lo: float, hi: float, res: float) -> tuple[np.ndarray, np.ndarray]:
    """Split ``[lo, hi]`` into ``res`` cells from ``lo`` (the last one partial)."""
    n = max(1, math.ceil((hi - lo) / res - 1e-6))
    starts = lo + res * np.arange(n)
    return starts, np.minimum(starts + res, hi)


def _largest_rectangle(free: np.ndarray) -> tuple[int, int, int, int] | None:
    """Largest all-True sub-rectangle ``(r0, c0, r1, c1)`` (exclusive ends), histogram method.

    Ties keep the first found (rows top-down, columns left-right): deterministic."""
    rows, cols = free.shape
    heights = np.zeros(cols + 1, dtype=int)
    best: tuple[int, tuple[int, int, int, int]] | None = None
    for r in range(rows):
        heights[:cols] = np.where(free[r], heights[:cols] + 1, 0)
        stack: list[int] = []
        for c in range(cols + 1):
            h = int(heights[c])
            while stack and heights[stack[-1]] >= h:
                top = stack.pop()
                ht = int(heights[top])
                left = stack[-1] + 1 if stack else 0
                area = ht * (c - left)
                if ht and (best is None or area > best[0]):
                    best = (area, (r - ht + 1, left, r + 1, c))
            stack.append(c)
    return best[1] if best else None


def shrink_clear_of(
    box: tuple[float, float, float, float], points: np.ndarray, radius: float = AGENT_RADIUS, res: float = RES
) -> tuple[float, float, float, float] | None:
    """The largest sub-rectangle of ``box`` (x0, z0, x1, z1) at least ``radius`` from every point.

    Returns ``box`` itself when nothing is near, ``None`` when no ``res`` cell is clear."""
    x0, z0, x1, z1 = box
    dx = np.maximum(np.maximum(x0 - points[:, 0], 0.0), points[:, 0] - x1)
    dz = np.maximum(np.maximum(z0 - points[:, 1], 0.0), points[:, 1] - z1)
    near = points[dx * dx + dz * dz < radius * radius - _EPS]
    if len(near) == 0:
        return box
    cx0, cx1 = _segments(x0, x1, res)
    cz0, cz1 = _segments(z0, z1, res)
    px, pz = near[:, 0:1], near[:, 1:2]
    ddx = np.maximum(np.maximum(cx0[None, :] - px, 0.0), px - cx1[None, :])  # (P, nx)
    ddz = np.maximum(np.maximum(cz0[None, :] - pz, 0.0), pz - cz1[None, :])  # (P, nz)
    d2 = ddz[:, :, None] ** 2 + ddx[:, None, :] ** 2  # (P, nz, nx)
    free = ~(d2 < radius * radius - _EPS).any(axis=0)
    rect = _largest_rectangle(free)
    if rect is None:
        return None
    r0, c0, r1, c1 = rect
    return (float(cx0[c0]), float(cz0[r0]), float(cx1[c1 - 1]), float(cz1[r1 - 1]))


def merge_walls(wall: np.ndarray, raster: Raster, height: float = WALL_HEIGHT) -> list[WallBox]:
    """Greedy row-run merging: a run of wall cells extends the box above it when both ends match."""
    boxes: list[WallBox] = []
    open_runs: dict[tuple[int, int], int] = {}  # (c0, c1) -> first row
    padded = np.zeros((wall.shape[0] + 1, wall.shape[1] + 2), dtype=np.int8)
    padded[:-1, 1:-1] = wall
    for r in range(padded.shape[0]):
        edges = np.flatnonzero(np.diff(padded[r]))
        runs = {(int(edges[i]), int(edges[i + 1])) for i in range(0, len(edges), 2)}
        for run in sorted(set(open_runs) - runs):
            r0 = open_runs.pop(run)
            boxes.append(_wall_box(raster, r0, run[0], r, run[1], height))
        for run in sorted(runs - set(open_runs)):
            open_runs[run] = r
    return boxes


def _wall_box(raster: Raster, r0: int, c0: int, r1: int, c1: int, height: float) -> WallBox:
    def x(c: int) -> float:
        return round(raster.ox + c * raster.res, 4)

    def z(r: int) -> float:
        return round(raster.oz + r * raster.res, 4)

    return WallBox(x(c0), z(r0), x(c1), z(r1), 0.0, height)


def wall_mask(raster: Raster, free: np.ndarray, furniture: np.ndarray, gap: float = GAP) -> np.ndarray:
    """Wall = neither free floor, nor furniture, nor a thin gap between the two."""
    near_free = raster.distance(free) <= gap + _EPS
    near_furn = raster.distance(furniture) <= gap + _EPS
    return ~(free | furniture | (near_free & near_furn))


def cardinal_yaw(dx: float, dz: float) -> float:
    """The yaw in {0, 90, 180, 270} closest to the direction (dx, dz); 0 for a zero vector."""
    if abs(dx) < _EPS and abs(dz) < _EPS:
        return 0.0
    scores = ((dz, 0.0), (dx, 90.0), (-dz, 180.0), (-dx, 270.0))
    return max(scores, key=lambda s: s[0] + _EPS * (4 - s[1] / 90.0))[1]


def longest_run_yaw(reachable: list[tuple[float, float]]) -> float:
    """Spawn yaw: the cardinal direction with the longest straight run of reachable cells.

    Ties go to the earlier of 0, 90, 180, 270, so the pose is deterministic."""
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
    """One object while the house is assembled (listed footprint + decisions so far)."""

    name: str
    otype: str
    spec: ObjectSpec
    x: float
    z: float
    sx: float
    sz: float
    parent: int | None = None
    placement: str = ""  # receptacle | beneath | floor | wall | part
    y: float | None = None
    h: float = 0.0
    box: tuple[float, float, float, float] | None = None  # collision box, floor-standing only

    @property
    def area(self) -> float:
        return self.sx * self.sz

    def footprint(self) -> tuple[float, float, float, float]:
        return (self.x - self.sx / 2, self.z - self.sz / 2, self.x + self.sx / 2, self.z + self.sz / 2)

    def contains(self, x: float, z: float) -> bool:
        x0, z0, x1, z1 = self.footprint()
        return x0 - _EPS <= x <= x1 + _EPS and z0 - _EPS <= z <= z1 + _EPS


def _choose_parents(items: list[_Item]) -> None:
    """Parent rule: the smallest accepting receptacle whose listed footprint holds the pivot;
    else the smallest furniture beneath (on its top anyway); else the floor. A parent must be
    strictly larger than its child, which makes the parent relation acyclic."""
    for i, it in enumerate(items):
        if it.placement:
            continue
        if it.spec.mount in ("wall", "floor"):
            it.placement = it.spec.mount
            continue
        under = [
            j
            for j, o in enumerate(items)
            if j != i and o.spec.mount != "wall" and o.area > it.area and o.contains(it.x, it.z)
        ]
        accepting = [j for j in under if items[j].spec.contain and items[j].spec.accepts(it.otype)]
        furniture = [j for j in under if items[j].spec.kind == "furniture" or items[j].spec.mount == "floor"]
        for kind, pool in (("receptacle", accepting), ("beneath", furniture)):
            if pool:
                it.parent, it.placement = min(pool, key=lambda j: (items[j].area, j)), kind
                break
        else:
            it.placement = "floor"


def _place_height(items: list[_Item], i: int) -> float:
    """Bottom height of item ``i`` (parents first): floor 0, wall at its mount height,
    ``in`` a receptacle 5 cm above the receptacle's bottom, ``on`` it at its top."""
    it = items[i]
    if it.y is not None:
        return it.y
    if it.placement == "part":
        it.h = BASIN_DEPTH
    else:
        it.h = float(it.spec.size[1])
    if it.parent is None:
        it.y = float(it.spec.mount_height) if it.placement == "wall" else 0.0
        return it.y
    parent = items[it.parent]
    base = _place_height(items, it.parent)
    top = base + parent.h
    if it.placement == "part":
        it.y = top - BASIN_DEPTH
    elif it.placement == "receptacle" and parent.spec.contain == "in":
        it.y = base + IN_OFFSET
    else:
        it.y = top
    return it.y


def _listed_items(episode: EifEpisode, catalog: Catalog) -> list[_Item]:
    """Listed objects as catalog types, plus a SinkBasin part for every Sink."""
    items = []
    for o in episode.objects:
        spec = catalog.get(o.name)
        items.append(_Item(o.name, spec.name, spec, o.x, o.z, o.size_x, o.size_z))
    basin = catalog.get("SinkBasin")
    for i, it in enumerate(list(items)):
        if it.otype == "Sink":
            sx, sz = it.sx * BASIN_SCALE, it.sz * BASIN_SCALE
            items.append(_Item("SinkBasin", basin.name, basin, it.x, it.z, sx, sz, i, "part"))
    return items


def _unique_id(otype: str, x: float, y: float, z: float, taken: set[str]) -> str:
    """iTHOR-style id; a clash (two boxes printing alike) nudges x by 0.01 until unique."""
    oid, k = format_object_id(otype, x, y, z), 0
    while oid in taken:
        k += 1
        oid = format_object_id(otype, x + 0.01 * k, y, z)
    taken.add(oid)
    return oid


def rebuild_house(episode: EifEpisode, catalog: Catalog | None = None) -> House:
    """Assemble the :class:`House` of one episode (conventions: docs/episode-rebuild.md)."""
    catalog = catalog or default_catalog()
    pts = np.asarray(episode.reachable, dtype=float)
    items = _listed_items(episode, catalog)
    _choose_parents(items)
    for i in range(len(items)):
        _place_height(items, i)
    shrunk: dict[int, float] = {}
    for i, it in enumerate(items):
        if it.parent is None and it.placement != "wall":
            it.box = shrink_clear_of(it.footprint(), pts)
            if it.box != it.footprint():
                kept = 0.0 if it.box is None else (it.box[2] - it.box[0]) * (it.box[3] - it.box[1])
                shrunk[i] = round(kept / max(it.area, _EPS), 4)

    ext = [pts[:, 0] - FREE_HALF, pts[:, 0] + FREE_HALF, [o.footprint()[0] for o in items], [o.footprint()[2] for o in items]]
    ezt = [pts[:, 1] - FREE_HALF, pts[:, 1] + FREE_HALF, [o.footprint()[1] for o in items], [o.footprint()[3] for o in items]]
    raster = Raster.around(np.concatenate(ext), np.concatenate(ezt))
    free = raster.free_floor(pts)
    furniture = np.zeros_like(free)
    for it in items:
        if it.box is not None:
            raster.box_mask(furniture, it.box)
    wall = wall_mask(raster, free, furniture)
    walls = merge_walls(wall, raster)

    rows, cols = np.nonzero(~wall)
    bounds = (
        round(raster.ox + cols.min() * raster.res, 4),
        round(raster.oz + rows.min() * raster.res, 4),
        round(raster.ox + (cols.max() + 1) * raster.res, 4),
        round(raster.oz + (rows.max() + 1) * raster.res, 4),
    )

    taken: set[str] = set()
    ids: list[str] = []
    for it in items:
        assert it.y is not None
        if it.placement == "part" and it.parent is not None:
            ids.append(f"{ids[it.parent]}|{it.otype}")
        else:
            ids.append(_unique_id(it.otype, it.x, it.y + it.h / 2, it.z, taken))

    pivots = np.array([(it.x, it.z) for it in items])
    nearest = np.argmin(((pivots[:, None, :] - pts[None, :, :]) ** 2).sum(axis=2), axis=1)
    objects = []
    for i, it in enumerate(items):
        x0, z0, x1, z1 = it.box if it.box is not None else it.footprint()
        if it.parent is None and it.placement != "wall" and it.box is None:
            x0, z0, x1, z1 = it.x, it.z, it.x, it.z
        near = pts[nearest[i]]
        objects.append(
            SceneObject(
                object_id=ids[i],
                object_type=it.otype,
                x=round((x0 + x1) / 2, 4),
                z=round((z0 + z1) / 2, 4),
                y=round(float(it.y or 0.0), 4),
                size_x=round(x1 - x0, 4),
                size_y=round(it.h, 4),
                size_z=round(z1 - z0, 4),
                facing=cardinal_yaw(float(near[0]) - it.x, float(near[1]) - it.z),
                parent_id=None if it.parent is None else ids[it.parent],
            )
        )
    x, z = episode.reachable[0]
    source = {
        "kind": "eif_episode",
        "split": episode.split,
        "index": episode.index,
        "house_id": episode.house_id,
        "listed": {ids[i]: [it.name, it.x, it.z, it.sx, it.sz] for i, it in enumerate(items)},
        "placement": {ids[i]: it.placement for i, it in enumerate(items)},
        "shrunk": {ids[i]: kept for i, kept in shrunk.items()},
    }
    return House(
        house_id=f"eif-{episode.split}-{episode.index}-house{episode.house_id}",
        bounds=bounds,
        rooms=[],
        walls=walls,
        objects=objects,
        reachable=list(episode.reachable),
        start=Pose(x, z, longest_run_yaw(episode.reachable), horizon=30.0),
        source=source,
    )
