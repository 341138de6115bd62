"""Surface frontiers: look spots for furniture tops whose front the map saw but whose top it never did."""

from __future__ import annotations

import numpy as np
import pytest

from eif_agent.errors import InvalidArgumentError
from eif_agent.mapping.frontiers import extract_frontiers
from eif_agent.mapping.grid import MapGrid
from eif_agent.mapping.surfaces import SURFACE_LOOK_M, extract_surface_frontiers

RES = 0.05


def room(top_m: float = 0.94, top_seen: bool = False, depth_cells: int = 12):
    """A 4 × 4 m room, all floor seen, walls round it; a counter 1.5 m wide against the north wall
    (rows grow with z), its front edge seen (obstacle cells of height ``top_m``) and, unless
    ``top_seen``, its top behind that edge unseen."""
    grid = MapGrid.around(0.0, 0.0, extent_m=6.0, resolution=RES)
    explored = np.zeros(grid.shape, bool)
    occupancy = np.zeros(grid.shape, bool)
    height = np.zeros(grid.shape, np.float32)
    r0, c0 = (int(v) for v in grid.to_cell(-2.0, -2.0))
    r1, c1 = (int(v) for v in grid.to_cell(2.0, 2.0))
    explored[r0:r1 + 1, c0:c1 + 1] = True
    for rows, cols in (((r0, r0 + 2), (c0, c1 + 1)), ((r1 - 1, r1 + 1), (c0, c1 + 1)),
                       ((r0, r1 + 1), (c0, c0 + 2)), ((r0, r1 + 1), (c1 - 1, c1 + 1))):
        occupancy[rows[0]:rows[1], cols[0]:cols[1]] = True
        height[rows[0]:rows[1], cols[0]:cols[1]] = 2.3
    back = r1 - 2  # the row against the north wall
    front = back - depth_cells + 1
    cols = slice(c0 + 20, c0 + 50)
    occupancy[front:back + 1, cols] = True
    height[front:back + 1, cols] = top_m
    if not top_seen:
        explored[front + 1:back + 1, cols] = False  # only its front edge was seen
    return grid, explored, occupancy, height


def test_an_unseen_counter_top_gets_one_surface_frontier_in_front_of_it() -> None:
    grid, explored, occupancy, height = room()
    assert extract_frontiers(explored, occupancy, grid) == []  # no seen floor borders the unseen top
    (f,) = extract_surface_frontiers(explored, occupancy, height, grid)
    assert f.kind == "surface" and f.to_dict()["kind"] == "surface"
    assert explored[f.cells[:, 0], f.cells[:, 1]].all() and not occupancy[f.cells[:, 0], f.cells[:, 1]].any()
    x, z = f.centroid_xz
    assert -1.1 <= x <= 0.6  # along the counter (x from -1.0 to 0.5)
    assert 1.9 - 12 * RES - SURFACE_LOOK_M - 0.05 <= z <= 1.9 - 12 * RES  # on the floor in front of its edge


@pytest.mark.parametrize("case", ["seen top", "too high", "a sliver"])
def test_no_surface_frontier_where_nothing_is_worth_a_look(case: str) -> None:
    kwargs = {"seen top": {"top_seen": True}, "too high": {"top_m": 1.9}, "a sliver": {"depth_cells": 2}}[case]
    grid, explored, occupancy, height = room(**kwargs)
    assert extract_surface_frontiers(explored, occupancy, height, grid) == []


def test_an_empty_map_and_bad_shapes() -> None:
    grid, explored, occupancy, height = room()
    assert extract_surface_frontiers(np.zeros_like(explored), occupancy, height, grid) == []
    with pytest.raises(InvalidArgumentError):
        extract_surface_frontiers(explored, occupancy, height[:-1], grid)
    with pytest.raises(InvalidArgumentError):
        extract_surface_frontiers(explored, occupancy, height, grid, look_m=0.0)


def _reference(explored, occupancy, height, grid):
    """The direct version (disk dilation, direct convolution) the fast one must match, cell for cell."""
    from scipy import ndimage

    from eif_agent.mapping.surfaces import _disk

    ex, occ = explored, occupancy
    lab, _ = ndimage.label(ex, structure=np.ones((3, 3), bool))
    counts = np.bincount(lab.ravel())
    counts[0] = 0
    rows, cols = np.nonzero(lab == int(np.argmax(counts)))
    r0, r1, c0, c1 = rows.min(), rows.max() + 1, cols.min(), cols.max() + 1
    ex, occ, top = ex[r0:r1, c0:c1], occ[r0:r1, c0:c1], height[r0:r1, c0:c1]
    unseen = ~ex
    near = ndimage.convolve(unseen.astype(np.int32), _disk(6).astype(np.int32), mode="constant")
    edge = ex & occ & (top > 0) & (top <= 1.3) & ndimage.binary_dilation(unseen, np.ones((3, 3), bool)) & (near >= 20)
    spots = ex & ~occ & ndimage.binary_dilation(edge, structure=_disk(12))
    out = np.zeros_like(explored)
    out[r0:r1, c0:c1] = spots
    return out


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_fast_extraction_finds_the_cells_the_direct_one_does(seed: int) -> None:
    rng = np.random.default_rng(seed)
    grid, explored, occupancy, height = room()
    holes = rng.random(explored.shape) < 0.05  # unseen specks and low clutter scattered over the room
    explored &= ~holes
    clutter = (rng.random(explored.shape) < 0.03) & explored
    occupancy |= clutter
    height[clutter] = rng.uniform(0.2, 2.0, int(clutter.sum())).astype(np.float32)
    got = np.zeros(grid.shape, bool)
    for f in extract_surface_frontiers(explored, occupancy, height, grid, min_cells=1):
        got[f.cells[:, 0], f.cells[:, 1]] = True
    assert got.any() and np.array_equal(got, _reference(explored, occupancy, height, grid))
