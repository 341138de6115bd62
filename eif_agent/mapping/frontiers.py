"""Frontiers: where the seen, walkable floor meets the unseen, and the tokens that describe them.

This follows the authors' ``get_frontiers`` (paper-code-spec §3.5) on plain
arrays, so it composes with any map that can say which cells were observed
(``explored``) and which are obstacles (``occupancy``):

1. *Cleanup*: a square binary closing of ``explored`` and of ``occupancy``
   that fills gaps up to ``fill_gaps_m`` (0.30 m: 7×7 at 5 cm). Depth
   projected at range leaves holes: the floor seen at a grazing angle through
   a doorway comes out as stripes 2-5 cells apart (the range between adjacent
   pixel rows grows as d²), and walls seen edge-on come out dotted. Every
   hole would be "unknown" and ring itself with frontier; every stripe would
   be all frontier. Closing fills them and never removes an observed cell
   (it is extensive), unlike an opening, which would erase thin but real
   views (a strip seen past a door jamb). ``occupancy`` is closed with the
   same kernel, or the filled floor would leak through the gaps in walls it
   fills. The authors get the same effect from a 3×3 dilation of every
   channel plus a 7×7 max-pool of free, which also moves their frontier
   ~4 cells into the unseen; a closing leaves it where it was observed.
2. ``free = explored & ~occupancy``, ``unknown = ~explored``; cells outside
   the grid are *not* unknown (nobody can walk there), so the map's edge never
   becomes a frontier.
3. Frontier cells = free cells with a 4-neighbour that is unknown.
4. As the authors: keep only frontier cells inside the bounding box of the
   largest 8-connected component of ``explored`` (drops far specks, e.g. depth
   that leaked through a window), dilate the frontier 3×3 and take 8-connected
   components of the dilated mask. The dilation merges pieces separated by
   ≤ 2 cells (a frontier broken by obstacle specks stays one frontier).
5. Keep components whose dilated *area* exceeds ``min_cells``
   (:func:`paper_min_area`: 150 cells at 5 cm, scaled linearly with
   ``0.05 / resolution``; see that function for why linearly).
6. Each kept component becomes a :class:`Frontier` whose ``cells`` are its
   undilated frontier cells and whose centroid is the frontier cell nearest
   the cells' mean, so the goal lies *on* the frontier even when the frontier
   is curved (the mean of an L-shaped frontier is inside the room, or in a
   wall).

All the work happens on the bounding box of ``explored`` plus a small margin,
so the cost grows with what has been seen, not with the grid. Components are
labelled with ``scipy.ndimage.label``: at 640×640 OpenCV's
``connectedComponents`` is ~0.7 ms faster, not worth a 60 MB dependency when
the crop is usually a fraction of that; the morphology is plain numpy slicing
(~30× faster than ``scipy.ndimage.binary_*`` on the same masks).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from scipy import ndimage

from eif_agent.errors import InvalidArgumentError
from eif_agent.mapping.grid import MapGrid

#: The authors' frontier threshold: dilated area in cells, kept when strictly larger.
PAPER_MIN_AREA = 150
#: The cell size the authors' threshold was set for, metres.
PAPER_RESOLUTION = 0.05
#: Holes and wall gaps up to this wide are filled before the frontier test (see module docstring).
DEFAULT_FILL_GAPS_M = 0.30
_EIGHT = np.ones((3, 3), dtype=bool)

FrontierKind = Literal["boundary", "surface"]
FeaturesAt = Callable[[np.ndarray, np.ndarray], np.ndarray]


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Frontier:
    """One frontier: a connected stretch of the seen floor's border with the unseen.

    ``id`` is stable across steps when a :class:`FrontierTracker` assigned it
    (a bare :func:`extract_frontiers` numbers by rank). ``label`` ("A", "B", …)
    is the letter by current rank, for prompts, and changes between steps.
    ``kind`` is ``"boundary"`` for these, ``"surface"`` for the look spots of
    :mod:`eif_agent.mapping.surfaces` (an unseen furniture top; the floor
    there is already seen).
    ``centroid_cell`` is the (row, col) of ``centroid_xz``: the authors'
    controller prompt lists frontiers as ``A. [r, c]``. ``cells`` are the
    undilated frontier cells, row-major, on the cleaned map (so a cell may be
    one the closing filled, e.g. a step of a staircase edge, within
    ``fill_gaps_m`` of an observed cell); ``size`` is their count. ``tokens``
    is empty until :func:`frontier_tokens` fills it. ``distance_m`` is left to
    callers (path length or straight line: they know which they need).

    Equality is identity (``eq=False``): the fields hold arrays, and a frontier
    is a per-step value, not a key.
    """

    id: int
    label: str
    centroid_xz: tuple[float, float]
    centroid_cell: tuple[int, int]
    cells: np.ndarray = field(repr=False)
    size: int
    tokens: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), np.float32), repr=False)
    distance_m: float | None = None
    kind: FrontierKind = "boundary"

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe summary: the arrays become a bbox and a token count."""
        if len(self.cells):
            lo, hi = self.cells.min(axis=0), self.cells.max(axis=0)
            bbox = [int(lo[0]), int(lo[1]), int(hi[0]), int(hi[1])]
        else:
            bbox = None
        return {
            "id": self.id,
            "label": self.label,
            "centroid_xz": [round(float(self.centroid_xz[0]), 3), round(float(self.centroid_xz[1]), 3)],
            "centroid_cell": [int(self.centroid_cell[0]), int(self.centroid_cell[1])],
            "size": self.size,
            "bbox_cells": bbox,  # [row_min, col_min, row_max, col_max], inclusive
            "n_tokens": int(self.tokens.shape[0]),
            "distance_m": None if self.distance_m is None else round(float(self.distance_m), 3),
            "kind": self.kind,
        }


def label_for(rank: int) -> str:
    """Letters for rank 0, 1, …: A..Z, then AA, AB, … (the authors' chr(65+i) breaks past 26)."""
    if rank < 0:
        raise InvalidArgumentError(f"rank must be >= 0, got {rank}")
    out = ""
    n = rank + 1
    while n:
        n, r = divmod(n - 1, 26)
        out = chr(65 + r) + out
    return out


def relabel(frontiers: Sequence[Frontier]) -> list[Frontier]:
    """The same frontiers lettered A, B, … in the given order (e.g. after sorting by distance)."""
    return [dataclasses.replace(f, label=label_for(i)) for i, f in enumerate(frontiers)]


def paper_min_area(resolution: float) -> float:
    """The authors' 150-cell threshold at 5 cm, carried to another cell size.

    The thresholded quantity is the area, in cells, of a frontier after a 3×3
    dilation. The frontier is a line one cell thick, and the dilation kernel is
    three *cells*, not a fixed number of metres, so the dilated band is three
    cells wide at every resolution and its area in cells is ≈ 3 × (length in
    cells + 2). Keeping the same physical length therefore scales the area
    *linearly*: ``150 · (0.05 / resolution)``. At 5 cm that is a straight
    frontier of at least 49 cells (≈ 2.45 m; ≈ 2.1 m on a diagonal); at 10 cm,
    75 cells of area, 24 cells, ≈ 2.4 m. Scaling by the square (as for a
    blob) would halve the length needed at 10 cm and admit doorway-sized
    slivers the authors' agent never saw as frontiers.
    """
    if resolution <= 0:
        raise InvalidArgumentError(f"resolution must be positive, got {resolution}")
    return PAPER_MIN_AREA * (PAPER_RESOLUTION / resolution)


# ------------------------------------------------------------------ morphology on numpy slices
def _dilate(mask: np.ndarray, k: int) -> np.ndarray:
    """k×k square dilation (k odd); outside the array counts as False."""
    h = k // 2
    if h == 0:
        return mask.copy()
    out = mask.copy()
    for s in range(1, h + 1):  # rows
        out[s:] |= mask[:-s]
        out[:-s] |= mask[s:]
    rows = out.copy()
    for s in range(1, h + 1):  # cols
        out[:, s:] |= rows[:, :-s]
        out[:, :-s] |= rows[:, s:]
    return out


def _erode(mask: np.ndarray, k: int) -> np.ndarray:
    """k×k square erosion; outside the array counts as True, so the array edge erodes nothing."""
    h = k // 2
    out = mask.copy()
    for s in range(1, h + 1):
        out[s:] &= mask[:-s]
        out[:-s] &= mask[s:]
    rows = out.copy()
    for s in range(1, h + 1):
        out[:, s:] &= rows[:, :-s]
        out[:, :-s] &= rows[:, s:]
    return out


def _close(mask: np.ndarray, k: int) -> np.ndarray:
    return _erode(_dilate(mask, k), k)


def closing_size(fill_gaps_m: float, resolution: float) -> int:
    """Side of the square closing kernel that fills gaps up to ≈ ``fill_gaps_m`` wide (1 = none).

    A k×k closing fills gaps of up to k − 1 cells; k is odd and at least 3
    when any filling is asked for.
    """
    if fill_gaps_m <= 0:
        return 1
    return 2 * max(1, round(fill_gaps_m / (2 * resolution))) + 1


def _four_neighbour(mask: np.ndarray) -> np.ndarray:
    """Cells with a 4-neighbour in ``mask`` (outside the array counts as False)."""
    out = np.zeros_like(mask)
    out[1:] |= mask[:-1]
    out[:-1] |= mask[1:]
    out[:, 1:] |= mask[:, :-1]
    out[:, :-1] |= mask[:, 1:]
    return out


def _as_mask(a: np.ndarray, name: str, shape: tuple[int, int]) -> np.ndarray:
    a = np.asarray(a)
    if a.shape != shape:
        raise InvalidArgumentError(f"{name} has shape {a.shape}, the grid is {shape}")
    return a if a.dtype == bool else a.astype(bool)


def _bbox(mask: np.ndarray) -> tuple[int, int, int, int] | None:
    """(r0, r1, c0, c1), half-open, of the True cells; None when there are none."""
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return None
    cols = np.flatnonzero(mask.any(axis=0))
    return int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1


# ------------------------------------------------------------------ extraction
def extract_frontiers(
    explored: np.ndarray,
    occupancy: np.ndarray,
    grid: MapGrid,
    min_cells: float | None = None,
    *,
    fill_gaps_m: float = DEFAULT_FILL_GAPS_M,
    largest_component_bbox: bool = True,
    crop: bool = True,
) -> list[Frontier]:
    """The frontiers of a map, largest first, lettered A, B, … and numbered 0, 1, … by rank.

    ``explored`` and ``occupancy`` are ``grid.shape`` boolean arrays.
    ``min_cells`` is the threshold on the 3×3-dilated area in cells (kept
    when strictly larger, as the authors); None means
    :func:`paper_min_area` for ``grid.resolution``. ``fill_gaps_m`` is the
    width of holes and wall gaps the cleanup closing fills (0 turns it off),
    ``largest_component_bbox`` the authors' filter to the bbox of the largest
    explored component (module docstring). ``crop=False`` runs on the whole
    grid; it exists to show that cropping changes nothing.

    Ranking is by ``size`` (frontier cells), ties by centroid (row, col), so
    the order, and with it the token truncation past 8 frontiers, is
    deterministic and favours the longest frontiers.
    """
    explored = _as_mask(explored, "explored", grid.shape)
    occupancy = _as_mask(occupancy, "occupancy", grid.shape)
    threshold = paper_min_area(grid.resolution) if min_cells is None else float(min_cells)
    k = closing_size(fill_gaps_m, grid.resolution)

    box = _bbox(explored)
    if box is None:
        return []
    r0, r1, c0, c1 = 0, grid.rows, 0, grid.cols
    if crop:
        # Unexplored margin for the closing (k - 1 cells on each side, and its erosion must not
        # see the window edge), the 4-neighbour test and the 3×3 frontier dilation. The window
        # is clipped to the grid, never padded, so the grid edge behaves exactly as uncropped.
        m = k + 3
        r0, c0 = max(box[0] - m, 0), max(box[2] - m, 0)
        r1, c1 = min(box[1] + m, grid.rows), min(box[3] + m, grid.cols)
    ex = explored[r0:r1, c0:c1]
    occ = occupancy[r0:r1, c0:c1]
    if k > 1:
        ex = _close(ex, k)
        occ = _close(occ, k)
    free = ex & ~occ
    # Off the grid is not unknown: _four_neighbour counts outside the array as False.
    thin = free & _four_neighbour(~ex)

    if largest_component_bbox:
        lab, n = ndimage.label(ex, structure=_EIGHT)
        if n > 1:
            counts = np.bincount(lab[lab > 0])
            big = _bbox(lab == int(np.argmax(counts)))
            assert big is not None
            keep = np.zeros_like(thin)
            keep[big[0] : big[1], big[2] : big[3]] = True
            thin &= keep
    if not thin.any():
        return []

    band = _dilate(thin, 3)
    lab, n = ndimage.label(band, structure=_EIGHT)
    area = np.bincount(lab.ravel(), minlength=n + 1)
    rows, cols = np.nonzero(thin)  # row-major
    comp = lab[rows, cols]
    kept = np.flatnonzero(area > threshold)
    kept = kept[kept > 0]
    if kept.size == 0:
        return []
    sel = np.isin(comp, kept)
    rows, cols, comp = rows[sel], cols[sel], comp[sel]
    order = np.argsort(comp, kind="stable")  # keeps row-major order inside each component
    rows, cols, comp = rows[order], cols[order], comp[order]
    starts = np.flatnonzero(np.r_[True, comp[1:] != comp[:-1]])
    ends = np.r_[starts[1:], comp.size]

    groups = [np.stack([rows[s:e] + r0, cols[s:e] + c0], axis=1) for s, e in zip(starts, ends, strict=True)]
    return ranked_frontiers(groups, grid)


def ranked_frontiers(groups: Sequence[np.ndarray], grid: MapGrid, kind: FrontierKind = "boundary") -> list[Frontier]:
    """One :class:`Frontier` per group of (row, col) cells, largest first (ties by centre cell), numbered
    and lettered by rank. The centre is the group's cell nearest the cells' mean, so it lies *on* the
    group even when the group is curved (the mean of an L-shaped frontier is inside the room, or in a wall).
    """
    found = []
    for group in groups:
        cells = np.asarray(group).astype(np.int64)
        mean = cells.mean(axis=0)
        nearest = cells[int(np.argmin(((cells - mean) ** 2).sum(axis=1)))]
        found.append((cells, (int(nearest[0]), int(nearest[1]))))
    found.sort(key=lambda t: (-len(t[0]), t[1]))

    out = []
    for rank, (cells, (cr, cc)) in enumerate(found):
        x, z = grid.to_world(cr, cc)
        out.append(
            Frontier(
                id=rank,
                label=label_for(rank),
                centroid_xz=(float(x), float(z)),
                centroid_cell=(cr, cc),
                cells=_frozen(cells),
                size=len(cells),
                kind=kind,
            )
        )
    return out


# ------------------------------------------------------------------ stable ids
class FrontierTracker:
    """Gives frontiers ids that survive from one step to the next.

    Frontiers move as the map grows (the border recedes as the agent looks
    further), so exact cell overlap is often zero between steps. A new
    frontier inherits a previous one's id when they *touch* (some new cell
    within ``touch_cells`` of an old cell) or when their centroids are within
    ``match_radius_m``; pairs are taken greedily by most touching cells, then
    by centroid distance, one-to-one. So on a split the larger piece keeps the
    id, on a merge the merged frontier keeps the id it shares most cells with.
    A frontier that disappears is retired with its cells; a later frontier
    that matches no current one but touches (or sits near) a retired one gets
    that id back. Why: a caller that extracts with two size thresholds (the
    session's fallback pass for small frontiers) hands the tracker the small
    ones only now and then; without the memory each return was a new id, so a
    controller holding "frontier 12" found it gone, and walk counts by id
    restarted. The last ``keep_retired`` are remembered. Only frontiers that
    match nothing get fresh ids from a counter (starting at ``first_id``); an
    id is never handed to a frontier elsewhere.
    """

    def __init__(self, match_radius_m: float = 1.0, touch_cells: int = 2, keep_retired: int = 64,
                 first_id: int = 0, **extract_kwargs: Any) -> None:
        self.match_radius_m = match_radius_m
        self.touch_cells = touch_cells
        self.keep_retired = keep_retired
        self.extract_kwargs = extract_kwargs
        self.frontiers: list[Frontier] = []
        self.retired: list[Frontier] = []
        self._grid: MapGrid | None = None
        self._next_id = first_id  # a second tracker (surface frontiers) counts from elsewhere: ids never clash

    def reset(self) -> None:
        """Forget the previous frontiers (a new episode); ids keep counting up."""
        self.frontiers = []
        self.retired = []
        self._grid = None

    def update(self, explored: np.ndarray, occupancy: np.ndarray, grid: MapGrid) -> list[Frontier]:
        """Extract this step's frontiers and give each a stable id."""
        return self.assign(extract_frontiers(explored, occupancy, grid, **self.extract_kwargs), grid)

    def assign(self, frontiers: Sequence[Frontier], grid: MapGrid) -> list[Frontier]:
        """Give already-extracted frontiers stable ids (order and labels are kept)."""
        if self._grid != grid:
            self._follow(grid)
        same_grid = self._grid == grid
        prev = self.frontiers if same_grid else []
        retired = self.retired if same_grid else []
        ids = self._match(frontiers, prev, grid, {})
        matched_ids = set(ids.values())
        revived = self._match(frontiers, retired, grid, ids)
        ids.update(revived)
        revived_ids = set(revived.values())
        kept = [f for f in retired if f.id not in revived_ids]
        kept.extend(p for p in prev if p.id not in matched_ids)
        self.retired = kept[-self.keep_retired:] if self.keep_retired > 0 else []
        out = []
        for j, f in enumerate(frontiers):
            if j not in ids:
                ids[j] = self._next_id
                self._next_id += 1
            out.append(dataclasses.replace(f, id=ids[j]))
        # A matched old id may be >= the counter only if frontiers came from elsewhere.
        self._next_id = max([self._next_id, *(i + 1 for i in ids.values())])
        self.frontiers = out
        self._grid = grid
        return out

    def _follow(self, grid: MapGrid) -> None:
        """Shift the remembered frontiers' cells onto ``grid`` when it is the old one grown
        (:meth:`MapGrid.offset_of`); another grid leaves them behind (ids start afresh there)."""
        off = grid.offset_of(self._grid) if self._grid is not None else None
        if off is None:
            return
        dr, dc = off
        shift = np.array([dr, dc], dtype=np.int64)

        def moved(f: Frontier) -> Frontier:
            r, c = f.centroid_cell
            return dataclasses.replace(f, cells=_frozen(np.asarray(f.cells, np.int64).reshape(-1, 2) + shift),
                                       centroid_cell=(int(r) + dr, int(c) + dc))

        self.frontiers = [moved(f) for f in self.frontiers]
        self.retired = [moved(f) for f in self.retired]
        self._grid = grid

    def _match(self, frontiers: Sequence[Frontier], olds: Sequence[Frontier], grid: MapGrid,
               taken: dict[int, int]) -> dict[int, int]:
        """New index -> old id for the new frontiers not in ``taken``: greedy, one-to-one, by most
        touching cells (within ``touch_cells``), then by centroid distance (within ``match_radius_m``)."""
        free = [j for j in range(len(frontiers)) if j not in taken]
        if not olds or not free:
            return {}
        t = self.touch_cells
        offs = np.arange(-t, t + 1)
        dr, dc = (a.ravel() for a in np.meshgrid(offs, offs, indexing="ij"))
        width = grid.cols + 2 * t  # flat index of (row, col + t): unique for cols in [-t, cols + t)
        cand = [frontiers[j] for j in free]
        new_flat = np.concatenate([f.cells[:, 0] * width + f.cells[:, 1] + t for f in cand])
        owner = np.repeat(np.arange(len(cand)), [len(f.cells) for f in cand])
        new_xz = np.array([f.centroid_xz for f in cand], np.float64).reshape(-1, 2)
        pairs = []
        for i, p in enumerate(olds):
            r = (p.cells[:, 0:1] + dr).ravel()
            c = (p.cells[:, 1:2] + dc).ravel()
            touch = np.bincount(owner[np.isin(new_flat, r * width + c + t)], minlength=len(cand))
            dist = np.hypot(new_xz[:, 0] - p.centroid_xz[0], new_xz[:, 1] - p.centroid_xz[1])
            for j in np.flatnonzero((touch > 0) | (dist <= self.match_radius_m)):
                pairs.append((-int(touch[j]), float(dist[j]), i, int(j)))
        pairs.sort()
        ids: dict[int, int] = {}
        used: set[int] = set()
        for _, _, i, j in pairs:
            if free[j] in ids or i in used:
                continue
            ids[free[j]] = olds[i].id
            used.add(i)
        return ids


# ------------------------------------------------------------------ tokens
def _sample(rng: np.random.Generator, n: int, k: int) -> np.ndarray:
    """``randperm(n)[:k]``: k distinct indices in random order."""
    return rng.choice(n, size=min(k, n), replace=False, shuffle=True)


def frontier_tokens(
    frontiers: Sequence[Frontier],
    explored: np.ndarray,
    features_at: FeaturesAt,
    feature_dim: int,
    per_frontier: int = 32,
    max_total: int = 256,
    seed: int = 0,
    dilation: int = 7,
    *,
    pad: bool = False,
) -> tuple[list[Frontier], np.ndarray]:
    """The authors' controller tokens: up to 32 map features per frontier, 256 in all.

    Per frontier, the token region is the authors' ``dilation``×``dilation``
    dilation of their 3×3-dilated frontier, i.e. a ``(dilation + 2)``-square
    dilation of :attr:`Frontier.cells`, intersected with ``explored``;
    ``min(per_frontier, region cells)`` of its cells are drawn without
    replacement (``randperm[:32]``) and their features read with
    ``features_at(rows, cols) -> (N, feature_dim)``. Cells with no stored
    feature give zeros, as in the authors' map.

    Determinism: region cells are listed row-major (``np.nonzero``), and each
    frontier draws from its own generator seeded by ``(seed, frontier.id)``,
    so a frontier's tokens depend only on its own region, its id and the seed,
    not on how many other frontiers there are or their order. With tracker ids
    an unchanged frontier keeps its tokens from step to step.

    Returns the frontiers with ``tokens`` filled, in the same order, and their
    concatenation in that order, cut to ``max_total`` rows (the authors'
    negative padding when there are more than 8 frontiers) and zero-padded to
    exactly ``max_total`` rows when ``pad``. With no frontiers the tokens are
    ``max_total`` random explored cells' features (seed ``(seed, 0)``), as the
    authors.
    """
    if per_frontier < 0 or max_total < 0 or dilation < 1 or dilation % 2 == 0:
        raise InvalidArgumentError(
            f"need per_frontier, max_total >= 0 and an odd dilation, got {per_frontier}, {max_total}, {dilation}"
        )
    explored = np.asarray(explored, dtype=bool)
    h = (dilation + 2) // 2
    picks: list[tuple[np.ndarray, np.ndarray]] = []
    if frontiers:
        for f in frontiers:
            if len(f.cells) == 0:
                picks.append((np.zeros(0, np.int64), np.zeros(0, np.int64)))
                continue
            lo = np.maximum(f.cells.min(axis=0) - h, 0)
            hi = np.minimum(f.cells.max(axis=0) + h + 1, explored.shape)
            win = np.zeros((hi[0] - lo[0], hi[1] - lo[1]), bool)
            win[f.cells[:, 0] - lo[0], f.cells[:, 1] - lo[1]] = True
            region = _dilate(win, 2 * h + 1) & explored[lo[0] : hi[0], lo[1] : hi[1]]
            rr, cc = np.nonzero(region)
            idx = _sample(np.random.default_rng([seed, 1, f.id]), rr.size, per_frontier)
            picks.append((rr[idx] + lo[0], cc[idx] + lo[1]))
    else:
        flat = np.flatnonzero(explored)
        idx = flat[_sample(np.random.default_rng([seed, 0]), flat.size, max_total)]
        picks.append(np.unravel_index(idx, explored.shape))  # type: ignore[arg-type]

    rows = np.concatenate([p[0] for p in picks]).astype(np.int64)
    cols = np.concatenate([p[1] for p in picks]).astype(np.int64)
    feats = np.asarray(features_at(rows, cols), dtype=np.float32) if rows.size else np.zeros((0, feature_dim), np.float32)
    if feats.shape != (rows.size, feature_dim):
        raise InvalidArgumentError(
            f"features_at returned shape {feats.shape}, expected ({rows.size}, {feature_dim})"
        )
    splits = np.cumsum([p[0].size for p in picks])[:-1]
    per = [t.copy() for t in np.split(feats, splits)]  # own memory: callers may write ``tokens``
    with_tokens = [dataclasses.replace(f, tokens=_frozen(t)) for f, t in zip(frontiers, per, strict=False)]
    tokens = feats[:max_total]
    if pad and tokens.shape[0] < max_total:
        tokens = np.concatenate([tokens, np.zeros((max_total - tokens.shape[0], feature_dim), np.float32)])
    return with_tokens, tokens
