"""Frontier extraction, stable ids and tokens on hand-made maps with known answers.

The maps are drawn in metres and rasterised at the resolution under test, so
the same room can be checked at 5 cm and 10 cm: that is how the threshold's
scaling with resolution is pinned down.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from eif_agent.errors import InvalidArgumentError
from eif_agent.mapping.frontiers import (
    PAPER_MIN_AREA,
    Frontier,
    FrontierTracker,
    closing_size,
    extract_frontiers,
    frontier_tokens,
    label_for,
    paper_min_area,
    relabel,
)
from eif_agent.mapping.grid import MapGrid

WALL_TOP = 6.0  # the room spans x, z in [2, 6] m; the doorway is in the wall at z = 6


class Plan:
    """A map drawn in world coordinates: rectangles of explored floor and of walls."""

    def __init__(self, res: float, size_m: float = 12.0, x0: float = 0.0, z0: float = 0.0) -> None:
        n = int(round(size_m / res))
        self.grid = MapGrid(x0, z0, n, n, res)
        self.explored = np.zeros(self.grid.shape, bool)
        self.occupancy = np.zeros(self.grid.shape, bool)

    def _cells(self, xa: float, za: float, xb: float, zb: float) -> tuple[slice, slice]:
        g = self.grid
        ra, ca = (int(round((za - g.z0) / g.resolution)), int(round((xa - g.x0) / g.resolution)))
        rb, cb = (int(round((zb - g.z0) / g.resolution)), int(round((xb - g.x0) / g.resolution)))
        return slice(ra, rb), slice(ca, cb)

    def floor(self, xa: float, za: float, xb: float, zb: float) -> Plan:
        self.explored[self._cells(xa, za, xb, zb)] = True
        return self

    def wall(self, xa: float, za: float, xb: float, zb: float) -> Plan:
        s = self._cells(xa, za, xb, zb)
        self.explored[s] = True
        self.occupancy[s] = True
        return self

    def clear(self, xa: float, za: float, xb: float, zb: float) -> Plan:
        """A gap in a wall: seen floor, no obstacle."""
        s = self._cells(xa, za, xb, zb)
        self.occupancy[s] = False
        self.explored[s] = True
        return self

    def frontiers(self, **kw: object) -> list[Frontier]:
        return extract_frontiers(self.explored, self.occupancy, self.grid, **kw)  # type: ignore[arg-type]


def room(res: float, gap_m: float = 0.0) -> Plan:
    """A closed 4 m room with 10 cm walls, optionally a gap centred at x = 4 in the z = 6 wall."""
    p = Plan(res)
    p.floor(2.0, 2.0, 6.0, 6.0)
    p.wall(1.9, 1.9, 6.1, 2.0).wall(1.9, 6.0, 6.1, WALL_TOP + 0.1)
    p.wall(1.9, 1.9, 2.0, 6.1).wall(6.0, 1.9, 6.1, 6.1)
    if gap_m:
        p.clear(4.0 - gap_m / 2, 6.0, 4.0 + gap_m / 2, WALL_TOP + 0.1)
    return p


def fan_through_door(p: Plan, door_m: float = 0.9, depth_m: float = 2.0, spread_m: float = 1.5) -> Plan:
    """What a look-around sees through a doorway: a widening fan of the next room's floor."""
    g = p.grid
    for k in range(int(round(depth_m / g.resolution))):
        z = WALL_TOP + 0.1 + k * g.resolution
        half = door_m / 2 + spread_m * k * g.resolution / depth_m
        p.floor(4.0 - half, z, 4.0 + half, z + g.resolution)
    return p


def assert_on_frontier(p: Plan, f: Frontier) -> None:
    """Every cell is free with an unknown 4-neighbour; the centroid is one of the cells.

    Cells lie on the *cleaned* map, so a cell may be one the closing filled (a step of a
    staircase edge), but never an obstacle and never more than 3 cells from an observed one.
    """
    r, c = f.cells[:, 0], f.cells[:, 1]
    assert not p.occupancy[r, c].any()
    near = np.zeros(len(r), bool)
    for dr in range(-3, 4):
        for dc in range(-3, 4):
            near |= p.explored[r + dr, c + dc]
    assert near.all()
    unknown_nb = ~p.explored[r + 1, c] | ~p.explored[r - 1, c] | ~p.explored[r, c + 1] | ~p.explored[r, c - 1]
    assert unknown_nb.all()
    assert tuple(f.centroid_cell) in {tuple(x) for x in f.cells.tolist()}
    x, z = p.grid.to_world(*f.centroid_cell)
    assert f.centroid_xz == pytest.approx((float(x), float(z)))


# ------------------------------------------------------------------ extraction
def test_closed_room_has_no_frontier() -> None:
    assert room(0.05).frontiers(min_cells=0) == []


def test_doorway_with_the_view_through_it_gives_exactly_one_frontier() -> None:
    p = fan_through_door(room(0.05, gap_m=0.9))
    (f,) = p.frontiers()
    assert_on_frontier(p, f)
    assert f.label == "A" and f.id == 0 and f.size == len(f.cells)
    x, z = f.centroid_xz
    assert z > WALL_TOP + 0.1  # beyond the doorway, in the next room
    assert abs(x - 4.0) < 2.0 and z - WALL_TOP < 2.5
    # the frontier starts at the door jambs and wraps the fan
    assert f.cells[:, 0].min() <= p.grid.to_cell(0.0, WALL_TOP + 0.2)[0]


def test_doorway_alone_is_below_the_paper_threshold() -> None:
    """A 0.9 m gap seen head-on is ~18 frontier cells, ~60 dilated cells: the authors drop it."""
    p = room(0.05, gap_m=0.9)
    assert p.frontiers() == []
    (f,) = p.frontiers(min_cells=0)
    assert_on_frontier(p, f)
    assert f.size == 18 and f.centroid_xz[1] == pytest.approx(WALL_TOP + 0.075)


def test_small_gap_is_dropped() -> None:
    assert room(0.05, gap_m=0.5).frontiers() == []


@pytest.mark.parametrize("res", [0.05, 0.1])
def test_threshold_keeps_the_same_length_at_every_resolution(res: float) -> None:
    """Area after a 3×3-*cell* dilation scales with length in cells: linear in 0.05 / res."""
    assert paper_min_area(res) == pytest.approx(PAPER_MIN_AREA * 0.05 / res)
    assert len(room(res, gap_m=2.6).frontiers()) == 1
    assert room(res, gap_m=2.0).frontiers() == []


def test_quadratic_scaling_would_admit_what_the_paper_drops() -> None:
    """The geometry above discriminates the two scalings: at 10 cm, 150·(0.05/0.1)² lets 2 m through."""
    assert room(0.05, gap_m=2.0).frontiers() == []
    assert len(room(0.1, gap_m=2.0).frontiers(min_cells=PAPER_MIN_AREA * (0.05 / 0.1) ** 2)) == 1


def test_paper_min_area_values() -> None:
    assert paper_min_area(0.05) == pytest.approx(150)
    assert paper_min_area(0.1) == pytest.approx(75)
    assert paper_min_area(0.025) == pytest.approx(300)
    with pytest.raises(InvalidArgumentError):
        paper_min_area(0.0)


def test_centroid_lies_on_a_curved_frontier() -> None:
    """An L-shaped frontier's mean is off the line; the centroid is the nearest frontier cell."""
    p = Plan(0.05).floor(2.0, 2.0, 6.0, 6.0).wall(1.9, 1.9, 6.1, 2.0).wall(1.9, 1.9, 2.0, 6.1)
    (f,) = p.frontiers()  # open on the +x and +z sides: one L
    assert_on_frontier(p, f)
    mean = f.cells.mean(axis=0)
    assert tuple(np.round(mean).astype(int)) not in {tuple(c) for c in f.cells.tolist()}
    d = np.hypot(*(f.cells - mean).T)
    assert np.hypot(*(np.array(f.centroid_cell) - mean)) == pytest.approx(d.min())


def test_frontiers_are_ranked_by_size_and_lettered() -> None:
    p = room(0.05, gap_m=3.0).clear(1.9, 3.0, 2.0, 5.6)  # a 3 m gap at the top, 2.6 m on the left
    fs = p.frontiers()
    assert [f.label for f in fs] == ["A", "B"] and [f.id for f in fs] == [0, 1]
    assert fs[0].size > fs[1].size
    assert fs[0].centroid_xz[1] > 6.0 and fs[1].centroid_xz[0] < 2.0


def test_label_for_and_relabel() -> None:
    assert [label_for(i) for i in (0, 1, 25, 26, 27, 701, 702)] == ["A", "B", "Z", "AA", "AB", "ZZ", "AAA"]
    fs = room(0.05, gap_m=3.0).frontiers()
    (g,) = relabel(fs[::-1])
    assert g.label == "A"


def test_holes_in_the_floor_are_not_frontiers() -> None:
    """Sparse projection leaves holes; the closing fills up to ~0.30 m, and only with it on."""
    p = room(0.05)
    rng = np.random.default_rng(0)
    rr = rng.integers(45, 115, 60)
    cc = rng.integers(45, 115, 60)
    p.explored[rr, cc] = False
    p.explored[80:85, 60:65] = False  # a 5-cell hole
    assert p.frontiers(min_cells=0) == []
    assert len(p.frontiers(min_cells=0, fill_gaps_m=0.0)) > 10


def test_striped_view_closes_into_one_envelope() -> None:
    """Floor seen at a grazing angle comes out as stripes; the frontier is their envelope."""
    p = fan_through_door(room(0.05, gap_m=0.9))
    r0 = p.grid.to_cell(0.0, WALL_TOP + 0.6)[0]
    rows = np.arange(r0, p.grid.rows)
    p.explored[rows[rows % 4 != 0]] = False  # 1-cell stripes, 3-cell gaps
    (f,) = p.frontiers()
    assert_on_frontier(p, f)
    # without the closing every stripe is its own island, ringed with frontier
    assert len(p.frontiers(fill_gaps_m=0.0, min_cells=0, largest_component_bbox=False)) > 5


def test_dotted_wall_does_not_leak() -> None:
    p = room(0.05)
    p.occupancy[120:122, 41:120:2] = False  # every other cell of the z = 6 wall unseen
    p.explored[120:122, 41:120:2] = False
    assert p.frontiers(min_cells=0) == []
    (leak,) = p.frontiers(fill_gaps_m=0.0)  # without the closing: a dotted frontier along the wall
    assert set(leak.cells[:, 0].tolist()) == {119}


def test_grid_edge_is_not_a_frontier() -> None:
    p = Plan(0.05, size_m=4.0)
    p.explored[:] = True
    assert p.frontiers(min_cells=0) == []
    p.explored[:, 60:] = False  # a real border with the unseen half
    (f,) = p.frontiers()
    assert set(f.cells[:, 1].tolist()) == {59}


def test_far_speck_outside_the_largest_component_is_ignored() -> None:
    p = room(0.05)
    p.floor(8.0, 8.0, 11.0, 11.0)  # an island seen through a window
    assert p.frontiers() == []
    (f,) = p.frontiers(largest_component_bbox=False)
    assert f.centroid_xz[0] > 8.0


@pytest.mark.parametrize("res", [0.05, 0.1])
def test_crop_changes_nothing(res: float) -> None:
    rng = np.random.default_rng(3)
    p = fan_through_door(room(res, gap_m=0.9))
    p.floor(0.0, 3.0, 2.0, 4.5).clear(1.9, 3.0, 2.0, 4.5)  # runs into the grid edge at x = 0
    p.explored &= rng.random(p.grid.shape) > 0.05
    p.occupancy |= (rng.random(p.grid.shape) > 0.995) & p.explored
    for kw in ({}, {"min_cells": 0}, {"fill_gaps_m": 0.0, "min_cells": 0}):
        a, b = p.frontiers(**kw), p.frontiers(crop=False, **kw)
        assert len(a) == len(b) > 0
        for fa, fb in zip(a, b, strict=True):
            assert np.array_equal(fa.cells, fb.cells)
            assert fa.to_dict() == fb.to_dict()


def test_empty_and_bad_inputs() -> None:
    g = MapGrid(0.0, 0.0, 50, 60, 0.05)
    assert extract_frontiers(np.zeros(g.shape, bool), np.zeros(g.shape, bool), g) == []
    with pytest.raises(InvalidArgumentError, match="shape"):
        extract_frontiers(np.zeros((60, 50), bool), np.zeros(g.shape, bool), g)
    # non-bool arrays are accepted as masks
    p = room(0.05, gap_m=3.0)
    assert len(extract_frontiers(p.explored.astype(np.uint8), p.occupancy.astype(float), p.grid)) == 1


def test_closing_size() -> None:
    assert closing_size(0.30, 0.05) == 7
    assert closing_size(0.0, 0.05) == 1
    assert closing_size(0.01, 0.05) == 3


def test_to_dict_is_json_and_small() -> None:
    (f,) = fan_through_door(room(0.05, gap_m=0.9)).frontiers()
    d = f.to_dict()
    json.dumps(d)
    assert set(d) == {"id", "label", "centroid_xz", "centroid_cell", "size", "bbox_cells", "n_tokens", "distance_m", "kind"}
    assert d["kind"] == "boundary"
    assert d["n_tokens"] == 0 and d["distance_m"] is None
    assert not f.cells.flags.writeable


# ------------------------------------------------------------------ tracker
def grow(p: Plan, extra_m: float) -> Plan:
    """The same fan seen a little further."""
    return fan_through_door(p, depth_m=2.0 + extra_m, spread_m=1.5 + extra_m * 0.75)


def test_tracker_keeps_ids_as_the_map_grows() -> None:
    t = FrontierTracker()
    p = fan_through_door(room(0.05, gap_m=0.9))
    (a,) = t.update(p.explored, p.occupancy, p.grid)
    for extra in (0.1, 0.25, 0.5):
        grow(p, extra)
        (b,) = t.update(p.explored, p.occupancy, p.grid)
        assert b.id == a.id
    assert b.centroid_xz != a.centroid_xz


def test_tracker_new_frontier_gets_a_new_id_and_ids_are_never_reused() -> None:
    t = FrontierTracker()
    p = fan_through_door(room(0.05, gap_m=0.9))
    (a,) = t.update(p.explored, p.occupancy, p.grid)
    p.clear(1.9, 3.0, 2.0, 5.6)  # a second opening, on the far side of the room
    fs = t.update(p.explored, p.occupancy, p.grid)
    assert len(fs) == 2
    ids = {f.id for f in fs}
    assert a.id in ids
    (new,) = ids - {a.id}
    seen = {a.id, new}
    # close both openings: everything disappears; reopen elsewhere: fresh ids only
    q = room(0.05)
    assert t.update(q.explored, q.occupancy, q.grid) == []
    q.clear(6.0, 3.0, 6.1, 5.8)
    (c,) = t.update(q.explored, q.occupancy, q.grid)
    assert c.id not in seen and c.id > max(seen)


def test_tracker_split_keeps_the_id_on_the_larger_piece_and_merge_keeps_one() -> None:
    t = FrontierTracker(min_cells=0)
    p = room(0.05, gap_m=3.0)  # x in [2.5, 5.5]
    (a,) = t.update(p.explored, p.occupancy, p.grid)
    p.wall(3.0, 6.0, 3.2, WALL_TOP + 0.1)  # a post: 0.5 m | 2.3 m
    big, small = t.update(p.explored, p.occupancy, p.grid)
    assert big.id == a.id and small.id > a.id
    p.clear(3.0, 6.0, 3.2, WALL_TOP + 0.1)  # the post goes: the pieces merge again
    (m,) = t.update(p.explored, p.occupancy, p.grid)
    assert m.id == a.id


def test_a_frontier_seen_only_by_a_smaller_threshold_keeps_its_id() -> None:
    # The session extracts twice (the paper's threshold, then a fallback for small frontiers): the
    # small one is missing from every main pass, and must come back under the id it had.
    t = FrontierTracker(min_cells=50)
    p = room(0.05, gap_m=3.0)
    p.clear(1.9, 3.0, 2.0, 3.5)  # a 0.5 m gap in the west wall: 10 cells, the doorway 60

    def fallback() -> dict[tuple[float, float], int]:
        return {f.centroid_xz: f.id for f in t.assign(p.frontiers(min_cells=5), p.grid)}

    (door,) = t.update(p.explored, p.occupancy, p.grid)
    first = fallback()
    small = first[(1.925, 3.225)]
    assert first[door.centroid_xz] == door.id and small != door.id
    for _ in range(3):
        assert [f.id for f in t.update(p.explored, p.occupancy, p.grid)] == [door.id]
        assert fallback() == first
    assert small not in [f.id for f in t.retired]  # revived, not held twice
    forgetful = FrontierTracker(min_cells=50, keep_retired=0)  # the old behaviour: a fresh id each time
    forgetful.update(p.explored, p.occupancy, p.grid)
    ids = {f.id for f in forgetful.assign(p.frontiers(min_cells=5), p.grid)}
    forgetful.update(p.explored, p.occupancy, p.grid)
    assert {f.id for f in forgetful.assign(p.frontiers(min_cells=5), p.grid)} != ids


def test_a_retired_id_goes_only_to_a_frontier_at_its_place() -> None:
    t = FrontierTracker(min_cells=0)
    p = room(0.05)
    p.clear(1.9, 3.0, 2.0, 3.5)  # west gap
    (west,) = t.update(p.explored, p.occupancy, p.grid)
    p.wall(1.9, 3.0, 2.0, 3.5)  # closed: west retires
    assert t.update(p.explored, p.occupancy, p.grid) == [] and [f.id for f in t.retired] == [west.id]
    p.clear(6.0, 3.0, 6.1, 3.5)  # a gap on the east side: a new place, a new id
    (east,) = t.update(p.explored, p.occupancy, p.grid)
    assert east.id not in (west.id,)
    p.clear(1.9, 3.0, 2.0, 3.5)  # the west gap opens again: its id comes back
    ids = {f.centroid_xz: f.id for f in t.update(p.explored, p.occupancy, p.grid)}
    assert ids == {east.centroid_xz: east.id, west.centroid_xz: west.id}


def test_retired_memory_is_bounded_and_reset() -> None:
    t = FrontierTracker(min_cells=0, keep_retired=2)
    p = room(0.05)
    ids = []
    for x in (1.9, 6.0):  # four gaps 2 m or more apart, each opened then closed
        for z in (2.5, 4.8):
            p.clear(x, z, x + 0.1, z + 0.4)
            ids += [f.id for f in t.update(p.explored, p.occupancy, p.grid)]
            p.wall(x, z, x + 0.1, z + 0.4)
            t.update(p.explored, p.occupancy, p.grid)
    assert len(set(ids)) == 4 and [f.id for f in t.retired] == ids[-2:]
    t.reset()
    assert t.retired == [] and t.frontiers == []


def test_tracker_other_grid_starts_afresh() -> None:
    t = FrontierTracker()
    p = room(0.05, gap_m=3.0)
    (a,) = t.update(p.explored, p.occupancy, p.grid)
    q = room(0.1, gap_m=3.0)
    (b,) = t.update(q.explored, q.occupancy, q.grid)
    assert b.id != a.id
    t.reset()
    (c,) = t.update(q.explored, q.occupancy, q.grid)
    assert c.id not in (a.id, b.id)


def test_tracker_follows_a_grid_that_grew() -> None:
    """The map grows its grid by whole cells (SemanticMap.grow_to): the frontier there is the same
    one, and one retired before the growth comes back with its id."""
    t = FrontierTracker(min_cells=0)
    p = room(0.05, gap_m=0.9)
    (a,) = t.update(p.explored, p.occupancy, p.grid)
    p.wall(1.9, 2.5, 2.0, 2.9)  # unchanged: the walls already stand; a second gap opens and closes
    p.clear(1.9, 2.5, 2.0, 2.9)
    fs = t.update(p.explored, p.occupancy, p.grid)
    (side,) = [f for f in fs if f.id != a.id]
    p.wall(1.9, 2.5, 2.0, 2.9)
    t.update(p.explored, p.occupancy, p.grid)
    assert [f.id for f in t.retired] == [side.id]
    q = Plan(0.05, size_m=16.0, x0=-2.0, z0=-3.0)  # the same room on a grid grown left and down
    dr, dc = q.grid.offset_of(p.grid)
    assert (dr, dc) == (60, 40)
    q.explored[dr:dr + p.grid.rows, dc:dc + p.grid.cols] = p.explored
    q.occupancy[dr:dr + p.grid.rows, dc:dc + p.grid.cols] = p.occupancy
    (b,) = t.update(q.explored, q.occupancy, q.grid)
    assert b.id == a.id and np.allclose(b.centroid_xz, a.centroid_xz)
    assert (t.frontiers[0].cells.min(axis=0) - a.cells.min(axis=0)).tolist() == [dr, dc]
    q.clear(1.9, 2.5, 2.0, 2.9)
    assert {f.id for f in t.update(q.explored, q.occupancy, q.grid)} == {a.id, side.id}


# ------------------------------------------------------------------ tokens
D = 4


def coord_features(grid: MapGrid, unset: np.ndarray | None = None):  # type: ignore[no-untyped-def]
    """features_at that encodes the cell in the feature, zeros where ``unset``."""

    def features_at(rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        f = np.stack([rows, cols, rows * 0 + 1, rows + cols], axis=1).astype(np.float32)
        if unset is not None:
            f[unset[rows, cols]] = 0.0
        return f

    return features_at


def token_cells(tokens: np.ndarray) -> set[tuple[int, int]]:
    return {(int(r), int(c)) for r, c in tokens[:, :2]}


def region_of(f: Frontier, explored: np.ndarray, k: int) -> set[tuple[int, int]]:
    """The token region, computed the slow way."""
    h = k // 2
    out = set()
    for r, c in f.cells.tolist():
        for dr in range(-h, h + 1):
            for dc in range(-h, h + 1):
                rr, cc = r + dr, c + dc
                if 0 <= rr < explored.shape[0] and 0 <= cc < explored.shape[1] and explored[rr, cc]:
                    out.add((rr, cc))
    return out


def test_tokens_come_from_the_region_min_32_each() -> None:
    p = fan_through_door(room(0.05, gap_m=0.9))
    (f,) = p.frontiers()
    (g,), tokens = frontier_tokens([f], p.explored, coord_features(p.grid), D)
    assert g.tokens.shape == (32, D) and g.tokens.dtype == np.float32
    assert np.array_equal(tokens, g.tokens)
    region = region_of(f, p.explored, 9)  # the authors' 7×7 over their 3×3 band
    assert token_cells(g.tokens) <= region and len(token_cells(g.tokens)) == 32
    # a tiny frontier whose region has fewer than 32 cells gives all of them
    tiny = Frontier(7, "B", (0.0, 0.0), (100, 100), np.array([[100, 100]]), 1)
    ex = np.zeros_like(p.explored)
    ex[99:102, 100:104] = True  # 12 cells, all within the 9×9 window
    (h,), tokens = frontier_tokens([tiny], ex, coord_features(p.grid), D)
    assert h.tokens.shape == (12, D) and token_cells(h.tokens) == region_of(tiny, ex, 9)


def test_tokens_are_capped_at_256_with_more_than_8_frontiers() -> None:
    g = MapGrid(0.0, 0.0, 400, 400, 0.05)
    ex = np.ones(g.shape, bool)
    fs = [Frontier(i, label_for(i), (0.0, 0.0), (20 + 30 * i, 50), np.array([[20 + 30 * i, 50]]), 1) for i in range(10)]
    out, tokens = frontier_tokens(fs, ex, coord_features(g), D)
    assert [f.tokens.shape[0] for f in out] == [32] * 10  # each frontier keeps its own 32
    assert tokens.shape == (256, D)
    assert np.array_equal(tokens, np.concatenate([f.tokens for f in out[:8]]))
    _, few = frontier_tokens(fs[:3], ex, coord_features(g), D)
    assert few.shape == (96, D)
    _, padded = frontier_tokens(fs[:3], ex, coord_features(g), D, pad=True)
    assert padded.shape == (256, D) and np.array_equal(padded[:96], few) and not padded[96:].any()


def test_tokens_are_deterministic_and_independent_of_other_frontiers() -> None:
    p = fan_through_door(room(0.05, gap_m=0.9)).clear(1.9, 3.0, 2.0, 5.6)
    fs = p.frontiers()
    assert len(fs) == 2
    feats = coord_features(p.grid)
    a, ta = frontier_tokens(fs, p.explored, feats, D, seed=5)
    b, tb = frontier_tokens(fs, p.explored, feats, D, seed=5)
    assert np.array_equal(ta, tb)
    _, tc = frontier_tokens(fs, p.explored, feats, D, seed=6)
    assert not np.array_equal(ta, tc)
    (alone,), _ = frontier_tokens(fs[1:], p.explored, feats, D, seed=5)
    assert np.array_equal(alone.tokens, a[1].tokens)
    # the caller's frontiers are not modified; the results own their memory
    assert fs[0].tokens.shape[0] == 0
    tb[:] = -1
    assert (b[0].tokens != -1).all()


def test_unset_cells_give_zero_tokens() -> None:
    p = fan_through_door(room(0.05, gap_m=0.9))
    (f,) = p.frontiers()
    unset = np.ones(p.grid.shape, bool)
    (g,), tokens = frontier_tokens([f], p.explored, coord_features(p.grid, unset), D)
    assert g.tokens.shape == (32, D) and not tokens.any()


def test_no_frontiers_gives_random_explored_cells() -> None:
    p = room(0.05)
    out, tokens = frontier_tokens([], p.explored, coord_features(p.grid), D, seed=1)
    assert out == [] and tokens.shape == (256, D)
    cells = token_cells(tokens)
    assert len(cells) == 256 and all(p.explored[r, c] for r, c in cells)
    _, again = frontier_tokens([], p.explored, coord_features(p.grid), D, seed=1)
    assert np.array_equal(tokens, again)
    few = np.zeros_like(p.explored)
    few[10, 10:20] = True
    _, t = frontier_tokens([], few, coord_features(p.grid), D)
    assert t.shape == (10, D)
    _, t = frontier_tokens([], few, coord_features(p.grid), D, pad=True)
    assert t.shape == (256, D)
    _, t = frontier_tokens([], np.zeros_like(few), coord_features(p.grid), D)
    assert t.shape == (0, D)


def test_tokens_bad_arguments() -> None:
    p = room(0.05)
    with pytest.raises(InvalidArgumentError, match="features_at"):
        frontier_tokens([], p.explored, lambda r, c: np.zeros((len(r), D + 1), np.float32), D)
    with pytest.raises(InvalidArgumentError):
        frontier_tokens([], p.explored, coord_features(p.grid), D, dilation=6)
