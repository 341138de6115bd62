"""The map picture: geometry (crop, flip, scale), each layer where it belongs, and the PNG."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from eif_agent.envs.house.catalog import default_catalog
from eif_agent.errors import InvalidArgumentError
from eif_agent.mapping.frontiers import extract_frontiers
from eif_agent.mapping.grid import MapGrid
from eif_agent.mapping.render import (
    AGENT,
    CROP_MARGIN,
    FREE,
    FRONTIER,
    OCCUPIED,
    PATH,
    UNKNOWN,
    class_color,
    render_map,
    save_map_png,
)

RES = 0.05
GRID = MapGrid(0.0, 0.0, 200, 200, RES)  # 10 m


@dataclass
class Obj:
    x: float
    z: float
    object_type: str


def room_map() -> tuple[np.ndarray, np.ndarray]:
    """A 4 m room at x, z in [2, 6] with an open +z side: one frontier."""
    ex = np.zeros(GRID.shape, bool)
    occ = np.zeros(GRID.shape, bool)
    ex[40:120, 40:120] = True
    occ[40:120, 40:42] = occ[40:120, 118:120] = occ[40:42, 40:120] = True
    return ex, occ


def pixel(img_h: int, x: float, z: float, r1: int, c0: int, scale: int) -> tuple[int, int]:
    """(row, col) of the image pixel over world (x, z), for a crop with top row r1 and left col c0."""
    col = int(((x - GRID.x0) / RES - c0) * scale)
    row = int((r1 - (z - GRID.z0) / RES) * scale)
    return min(row, img_h - 1), col


def test_shape_dtype_and_layers_without_crop() -> None:
    ex, occ = room_map()
    img = render_map(ex, occ, GRID, crop=False, scale=3)
    assert img.shape == (600, 600, 3) and img.dtype == np.uint8
    assert tuple(img[0, 0]) == UNKNOWN
    # cell (row 80, col 80): free; image row = (200 - 1 - 80) * 3
    assert tuple(img[(199 - 80) * 3 + 1, 80 * 3 + 1]) == FREE
    assert tuple(img[(199 - 41) * 3 + 1, 80 * 3 + 1]) == OCCUPIED


def test_z_is_up_and_x_is_right() -> None:
    ex = np.zeros(GRID.shape, bool)
    occ = np.zeros(GRID.shape, bool)
    ex[190, 10] = True  # high z, low x: top-left
    img = render_map(ex, occ, GRID, crop=False, scale=1)
    assert tuple(img[199 - 190, 10]) == FREE
    assert tuple(img[190, 10]) == UNKNOWN


def test_crop_is_the_explored_bbox_plus_margin() -> None:
    ex, occ = room_map()
    img = render_map(ex, occ, GRID, scale=2)
    side = 80 + 2 * CROP_MARGIN
    assert img.shape == (side * 2, side * 2, 3)
    # the agent outside the explored region widens the crop to include it
    img = render_map(ex, occ, GRID, agent_pose=(8.0, 3.0, 0.0), scale=1)
    assert img.shape[1] == (int(8.0 / RES) + CROP_MARGIN + 1) - (40 - CROP_MARGIN)
    # nothing explored, nothing drawn: the whole grid
    empty = np.zeros(GRID.shape, bool)
    assert render_map(empty, empty, GRID, scale=1).shape == (200, 200, 3)


@pytest.mark.parametrize("yaw", [0.0, 90.0, 225.0])
def test_agent_pixel_is_coloured(yaw: float) -> None:
    ex, occ = room_map()
    x, z = 4.0, 3.0
    img = render_map(ex, occ, GRID, agent_pose=(x, z, yaw), crop=False, scale=3)
    r, c = pixel(img.shape[0], x, z, 200, 0, 3)
    assert tuple(img[r, c]) == AGENT
    # the arrow points along yaw: the tip side has agent colour, the back side less
    fx, fz = np.sin(np.radians(yaw)), np.cos(np.radians(yaw))
    ahead = pixel(img.shape[0], x + 0.15 * fx, z + 0.15 * fz, 200, 0, 3)
    assert tuple(img[ahead]) == AGENT


def test_frontier_cells_and_labels_are_drawn() -> None:
    ex, occ = room_map()
    fs = extract_frontiers(ex, occ, GRID)
    assert [f.label for f in fs] == ["A"]
    img = render_map(ex, occ, GRID, frontiers=fs, crop=False, scale=3)
    f = fs[0]
    r, c = pixel(img.shape[0], *f.centroid_xz, 200, 0, 3)
    patch = img[r - 4 : r + 5, c - 4 : c + 5].reshape(-1, 3)
    background = {FREE, UNKNOWN, OCCUPIED}
    assert all(tuple(p) not in background for p in patch)
    assert (patch.sum(axis=1) < 60).any()  # the letter's dark pixels
    # a frontier cell far from the label is painted in the frontier colour
    fr, fc = f.cells[0]
    assert tuple(img[(199 - fr) * 3 + 1, fc * 3 + 1]) == FRONTIER
    plain = render_map(ex, occ, GRID, crop=False, scale=3)
    assert tuple(plain[r, c]) == FREE or tuple(plain[r, c]) == UNKNOWN


def test_categories_use_catalog_colours_and_stable_fallbacks() -> None:
    ex, occ = room_map()
    cat = np.full(GRID.shape, -1, np.int32)
    cat[60:70, 60:70] = 0
    cat[80:90, 80:90] = 1
    cat[100:105, 100:105] = 2
    names = ["Fridge", "NotAThing", None]
    img = render_map(ex, occ, GRID, category=cat, class_names=names, crop=False, scale=1)
    assert tuple(img[199 - 65, 65]) == default_catalog().get("Fridge").color
    assert tuple(img[199 - 85, 85]) == class_color("NotAThing") != FREE
    assert tuple(img[199 - 102, 102]) == FREE  # a nameless channel is not painted
    assert class_color("NotAThing") == class_color("notathing")
    # the (C, rows, cols) stack form gives the same picture
    stack = np.stack([cat == i for i in range(3)])
    assert np.array_equal(render_map(ex, occ, GRID, category=stack, class_names=names, crop=False, scale=1), img)
    with pytest.raises(InvalidArgumentError):
        render_map(ex, occ, GRID, category=cat, crop=False)


def test_attention_blends_only_where_positive() -> None:
    ex, occ = room_map()
    att = np.zeros(GRID.shape, np.float32)
    att[60:70, 60:70] = 1.0
    att[80:90, 80:90] = 0.1
    base = render_map(ex, occ, GRID, crop=False, scale=1)
    img = render_map(ex, occ, GRID, attention=att, crop=False, scale=1)
    changed = (img != base).any(axis=2)
    assert changed[199 - 65, 65] and changed[199 - 85, 85]
    assert changed.sum() == 200
    hot, faint = img[199 - 65, 65].astype(int), img[199 - 85, 85].astype(int)
    assert np.abs(hot - FREE).sum() > np.abs(faint - FREE).sum()


def test_path_and_known_objects_are_drawn() -> None:
    ex, occ = room_map()
    path = [(3.0, 3.0), (5.0, 3.0), (5.0, 5.0)]
    img = render_map(ex, occ, GRID, path=path, crop=False, scale=2)
    r, c = pixel(img.shape[0], 4.0, 3.0, 200, 0, 2)
    assert tuple(img[r, c]) == PATH
    objs = [Obj(3.0, 5.0, "Apple")]
    img = render_map(ex, occ, GRID, known_objects=objs, crop=False, scale=2)
    r, c = pixel(img.shape[0], 3.0, 5.0, 200, 0, 2)
    assert tuple(img[r, c]) == default_catalog().get("Apple").color
    unlabelled = render_map(ex, occ, GRID, known_objects=objs, crop=False, scale=2, object_labels=False)
    assert (img != unlabelled).any()  # the name was written


def test_bad_arguments() -> None:
    ex, occ = room_map()
    with pytest.raises(InvalidArgumentError, match="shape"):
        render_map(ex[:10], occ, GRID)
    with pytest.raises(InvalidArgumentError, match="scale"):
        render_map(ex, occ, GRID, scale=0)


def test_save_map_png_writes_the_rendered_image(tmp_path: Path) -> None:
    ex, occ = room_map()
    fs = extract_frontiers(ex, occ, GRID)
    out = tmp_path / "sub" / "map.png"
    img = save_map_png(out, ex, occ, GRID, frontiers=fs, agent_pose=(4.0, 3.0, 90.0))
    back = np.asarray(Image.open(out).convert("RGB"))
    assert np.array_equal(back, img)
