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
