"""A top-down picture of the agent's map, cheap enough to draw every step.

What a person debugging an episode needs at a glance: what has been seen
(light) versus not (dark grey), obstacles (near black), object categories
(each in its catalog colour), frontiers (cyan, with the letters the
controller saw), the agent (a red arrow), its path (orange), the attention
heat map (blended with the middle of matplotlib's ``inferno``) and the objects it believes
it knows. x runs to the right and z up: rows are flipped, since the map's
rows run along +z.

The raster layers are numpy (a lookup table, one blend, ``np.repeat`` to
scale); only the vector overlays (arrow, path, letters) go through PIL's
``ImageDraw``, on the already-scaled image, so a 300×300-cell view at
``scale=2`` takes a few milliseconds (docs/mapping-frontiers.md).
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Iterable, Sequence
from functools import lru_cache
from pathlib import Path
from typing import Protocol

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from eif_agent.errors import InvalidArgumentError
from eif_agent.mapping.frontiers import Frontier
from eif_agent.mapping.grid import MapGrid

UNKNOWN = (58, 58, 62)
FREE = (236, 234, 226)
OCCUPIED = (24, 26, 36)
FRONTIER = (0, 229, 255)
AGENT = (230, 30, 40)
PATH = (255, 140, 0)
TEXT = (0, 0, 0)
#: Cells of context kept around what is drawn when cropping.
CROP_MARGIN = 10


class KnownObject(Protocol):
    """Anything with a floor position and a type: the map's object memory, a detection."""

    x: float
    z: float
    object_type: str


@lru_cache(maxsize=512)
def class_color(name: str) -> tuple[int, int, int]:
    """The catalog colour of an object type; a stable hashed colour for names it lacks.

    The catalog colours are the ones the simulator renders, so a category on
    the map looks like the object in the frames. ``zlib.crc32`` (not
    ``hash``, which is salted per process) keeps other names' colours the
    same from run to run.
    """
    from eif_agent.envs.house.catalog import default_catalog

    catalog = default_catalog()
    if name in catalog:
        return tuple(int(v) for v in catalog.get(name).color)  # type: ignore[return-value]
    h = zlib.crc32(name.lower().encode())
    hue = (h % 360) / 360.0
    # HSV with fixed saturation/value: readable on both light floor and dark unknown.
    i, f = int(hue * 6) % 6, hue * 6 - int(hue * 6)
    v, s = 0.85, 0.65
    p, q, t = v * (1 - s), v * (1 - s * f), v * (1 - s * (1 - f))
    rgb = [(v, t, p), (q, v, p), (p, v, t), (p, q, v), (t, p, v), (v, p, q)][i]
    return tuple(int(round(c * 255)) for c in rgb)  # type: ignore[return-value]


@lru_cache(maxsize=4)
def _colormap_lut(name: str, lo: float = 0.2, hi: float = 0.8) -> np.ndarray:
    """256 RGB rows of a matplotlib colormap between ``lo`` and ``hi``.

    inferno's ends are near black (reads as an obstacle) and pale yellow
    (vanishes on the light floor); 0.2-0.8 runs purple to orange, still
    monotone in lightness, and both ends stay visible on free and unknown cells.
    """
    from matplotlib import colormaps

    return (colormaps[name](np.linspace(lo, hi, 256))[:, :3] * 255).astype(np.float32)


@lru_cache(maxsize=8)
def _font(size: int) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    return ImageFont.load_default(size=size)


@lru_cache(maxsize=1024)
def _text_stamp(text: str, size: int, anchor: str) -> tuple[Image.Image, int, int]:
    """A rendered label as an "L" mask and its offset from the anchor point.

    Rasterising glyphs is most of a frame's cost (~0.1 ms a label); the same
    letters and object names come back every step, so each is drawn once.
    """
    font = _font(size)
    x0, y0, x1, y1 = (int(math.floor(v)) for v in font.getbbox(text, anchor=anchor))
    stamp = Image.new("L", (max(x1 - x0, 1) + 1, max(y1 - y0, 1) + 1), 0)
    ImageDraw.Draw(stamp).text((-x0, -y0), text, fill=255, font=font, anchor=anchor)
    return stamp, x0, y0


def _text(draw: ImageDraw.ImageDraw, xy: tuple[float, float], text: str, size: int, anchor: str) -> None:
    stamp, dx, dy = _text_stamp(text, size, anchor)
    draw.bitmap((int(round(xy[0])) + dx, int(round(xy[1])) + dy), stamp, fill=TEXT)


def _crop_box(
    explored: np.ndarray,
    grid: MapGrid,
    extra_cells: Iterable[tuple[int, int]],
) -> tuple[int, int, int, int]:
    """(r0, r1, c0, c1), half-open: explored cells and overlays, plus a margin, inside the grid."""
    rows = np.flatnonzero(explored.any(axis=1))
    cols = np.flatnonzero(explored.any(axis=0))
    rs = [int(rows[0]), int(rows[-1])] if rows.size else []
    cs = [int(cols[0]), int(cols[-1])] if cols.size else []
    for r, c in extra_cells:
        if 0 <= r < grid.rows and 0 <= c < grid.cols:
            rs.append(r)
            cs.append(c)
    if not rs:
        return 0, grid.rows, 0, grid.cols
    m = CROP_MARGIN
    return (max(min(rs) - m, 0), min(max(rs) + m + 1, grid.rows), max(min(cs) - m, 0), min(max(cs) + m + 1, grid.cols))


def _paint_categories(
    img: np.ndarray, category: np.ndarray, class_names: Sequence[str | None], box: tuple[int, int, int, int]
) -> None:
    """Colour each categorised cell; ``category`` is (rows, cols) int or (C, rows, cols) bool."""
    r0, r1, c0, c1 = box
    lut = np.array([class_color(n) if n else (0, 0, 0) for n in class_names], np.uint8).reshape(-1, 3)
    paint = np.array([bool(n) for n in class_names], bool)
    if category.ndim == 2:
        cat = category[r0:r1, c0:c1].astype(np.int64, copy=False)
        ok = (cat >= 0) & (cat < len(class_names))
        ok[ok] = paint[cat[ok]]
        img[ok] = lut[cat[ok]]
    elif category.ndim == 3:
        if category.shape[0] != len(class_names):
            raise InvalidArgumentError(f"category has {category.shape[0]} channels but {len(class_names)} class names")
        # Index of the last set channel per cell, as the max of (channel + 1) · mask: one
        # vectorised pass (a per-channel loop or argmax is 2-7× slower at 97 channels).
        n = category.shape[0]
        w = np.arange(1, n + 1, dtype=np.uint8 if n < 255 else np.uint16)[:, None, None]
        top = (category[:, r0:r1, c0:c1].astype(bool, copy=False) * w).max(axis=0).astype(np.int64) - 1
        ok = top >= 0
        ok[ok] = paint[top[ok]]
        img[ok] = lut[top[ok]]  # later channels paint over earlier ones
    else:
        raise InvalidArgumentError(f"category must be (rows, cols) or (C, rows, cols), got shape {category.shape}")


def render_map(
    explored: np.ndarray,
    occupancy: np.ndarray,
    grid: MapGrid,
    category: np.ndarray | None = None,
    class_names: Sequence[str | None] | None = None,
    frontiers: Sequence[Frontier] = (),
    agent_pose: tuple[float, float, float] | None = None,
    path: Sequence[tuple[float, float]] = (),
    attention: np.ndarray | None = None,
    known_objects: Sequence[KnownObject] = (),
    crop: bool = True,
    scale: int = 2,
    *,
    attention_alpha: float = 0.6,
    object_labels: bool = True,
) -> np.ndarray:
    """An RGB uint8 picture of the map, x to the right and z up.

    ``category`` is either a (rows, cols) integer array indexing
    ``class_names`` (negative = no category) or a (C, rows, cols) boolean
    stack, one channel per name (later channels win). Names that are empty or
    None are not painted (a background channel). ``agent_pose`` is
    (x, z, yaw_deg) with yaw 0 facing +z; ``path`` is world (x, z) points;
    ``attention`` a (rows, cols) non-negative heat map, normalised by its
    maximum in view and blended where positive; ``known_objects`` have ``.x``,
    ``.z`` and ``.object_type``. ``crop`` shows only the explored bbox and the
    overlays, plus :data:`CROP_MARGIN` cells; ``scale`` is pixels per cell.
    """
    if scale < 1:
        raise InvalidArgumentError(f"scale must be a positive integer, got {scale}")
    for name, a in (("explored", explored), ("occupancy", occupancy), ("attention", attention)):
        if a is not None and np.shape(a) != grid.shape:
            raise InvalidArgumentError(f"{name} has shape {np.shape(a)}, the grid is {grid.shape}")
    explored = np.asarray(explored, bool)
    occupancy = np.asarray(occupancy, bool)

    def cell_of(x: float, z: float) -> tuple[int, int]:
        r, c = grid.to_cell(x, z)
        return int(r), int(c)

    if crop:
        extra = [f.centroid_cell for f in frontiers]
        extra += [cell_of(p[0], p[1]) for p in path]
        extra += [cell_of(o.x, o.z) for o in known_objects]
        if agent_pose is not None:
            extra.append(cell_of(agent_pose[0], agent_pose[1]))
        box = _crop_box(explored, grid, extra)
    else:
        box = (0, grid.rows, 0, grid.cols)
    r0, r1, c0, c1 = box

    ex = explored[r0:r1, c0:c1]
    img = np.empty((r1 - r0, c1 - c0, 3), np.uint8)
    img[:] = UNKNOWN
    img[ex] = FREE
    img[occupancy[r0:r1, c0:c1]] = OCCUPIED
    if category is not None:
        if class_names is None:
            raise InvalidArgumentError("category needs class_names")
        _paint_categories(img, np.asarray(category), class_names, box)
    if attention is not None:
        att = np.asarray(attention, np.float32)[r0:r1, c0:c1]
        top = float(att.max()) if att.size else 0.0
        if top > 0:
            # Whole-crop arithmetic, no boolean gathers: w is 0 wherever attention is <= 0.
            a = np.clip(att * (1.0 / top), 0.0, 1.0)
            heat = _colormap_lut("inferno")[(a * 255).astype(np.uint8)]
            w = (attention_alpha * np.sqrt(a))[..., None]  # sqrt: faint attention still shows
            img = (img + (heat - img) * w).astype(np.uint8)
    for f in frontiers:
        rr, cc = f.cells[:, 0] - r0, f.cells[:, 1] - c0
        ok = (rr >= 0) & (rr < r1 - r0) & (cc >= 0) & (cc < c1 - c0)
        img[rr[ok], cc[ok]] = FRONTIER

    img = img[::-1]
    if scale > 1:
        img = img.repeat(scale, axis=0).repeat(scale, axis=1)

    def px(x: float, z: float) -> tuple[float, float]:
        """World (x, z) -> image (u, v) in pixels, for the flipped, scaled crop."""
        return ((x - grid.x0) / grid.resolution - c0) * scale, (r1 - (z - grid.z0) / grid.resolution) * scale

    pil = Image.fromarray(np.ascontiguousarray(img))
    draw = ImageDraw.Draw(pil)
    unit = max(4.0, 0.15 / grid.resolution * scale)  # 15 cm in pixels, at least 4 px
    if len(path) >= 2:
        draw.line([px(p[0], p[1]) for p in path], fill=PATH, width=max(2, int(unit / 3)), joint="curve")
    big, small = max(10, int(unit * 1.3)), max(8, int(unit))
    for o in known_objects:
        u, v = px(o.x, o.z)
        s = unit / 2
        draw.rectangle([u - s, v - s, u + s, v + s], fill=class_color(o.object_type), outline=TEXT)
        if object_labels:
            _text(draw, (u + s + 1, v), o.object_type, small, "lm")
    for f in frontiers:
        u, v = px(*f.centroid_xz)
        rad = unit * 1.1
        draw.ellipse([u - rad, v - rad, u + rad, v + rad], fill=FRONTIER, outline=TEXT)
        _text(draw, (u, v), f.label, big, "mm")
    if agent_pose is not None:
        x, z, yaw = agent_pose
        u, v = px(x, z)
        fx, fy = math.sin(math.radians(yaw)), -math.cos(math.radians(yaw))  # image v grows downwards
        length, half = unit * 1.6, unit * 1.1
        tip = (u + fx * length, v + fy * length)
        back = (u - fx * length * 0.8, v - fy * length * 0.8)
        notch = (u - fx * length * 0.35, v - fy * length * 0.35)  # the pose itself is inside
        left = (back[0] - fy * half, back[1] + fx * half)
        right = (back[0] + fy * half, back[1] - fx * half)
        draw.polygon([tip, left, notch, right], fill=AGENT, outline=TEXT)
    return np.asarray(pil)


def save_map_png(path: str | Path, *args: object, **kwargs: object) -> np.ndarray:
    """Render with :func:`render_map` (same arguments) and write a PNG; returns the image."""
    img = render_map(*args, **kwargs)  # type: ignore[arg-type]
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(img).save(path)
    return img
