"""Surface frontiers: floor from which a furniture top the agent never saw would come into view.

A frontier (:mod:`eif_agent.mapping.frontiers`) is where seen *floor* meets
the unseen, and once none is left the house counts as explored. That misses
one place small things lie: the top of a counter, table or shelf whose front
the agent saw but whose top it never did. The front face marks the cells
along its edge as obstacles; the cells behind that edge stay unseen, yet no
seen floor borders them, so they ring themselves with no frontier at all. In
short_dev 106 the potato beside the microwave sat on such a top, between two
pillars, and showed only from a strip of floor 1 m wide that the agent walked
along facing east; the episode ended "no Potato on the map, nothing left to
open or explore" with 396 actions to spare.

This finds those places on plain arrays, as :func:`extract_frontiers` does:

1. Work inside the bounding box of the largest explored component (the
   authors' filter: unseen cells past the outer walls are not the house).
2. *Edges*: seen obstacle cells whose top (``height``) is at most
   ``max_top_m`` (a counter at 0.94 m, a table at 0.75 m; not a wall) with
   unseen cells among their 8 neighbours, and at least ``min_unseen_cells``
   unseen cells within ``pocket_m`` of them (a sliver behind a sofa back is
   not a surface worth the walk).
3. *Look spots*: seen free cells within ``look_m`` of an edge: standing
   there, the camera (1.58 m up, looking down 30° in a look-around) sees
   over the edge onto the top.
4. The look spots' 8-connected components (after a 3×3 dilation, so specks
   two cells apart stay one) with at least ``min_cells`` cells become
   :class:`Frontier` values of ``kind="surface"``, largest first, centred on
   the spot cell nearest their mean.

A session offers them only once no floor frontier is left, and the offline
controller looks at them only when nothing else is left to search (see
``OfflineController._search``), so they cost nothing while there is anywhere
else to go. ``MapView.exploration_done`` ignores them: the house *is*
explored; these are places to look more closely.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage
from scipy.signal import fftconvolve

from eif_agent.errors import InvalidArgumentError
from eif_agent.mapping.frontiers import Frontier, _as_mask, _bbox, ranked_frontiers
from eif_agent.mapping.grid import MapGrid

#: Highest top (m) an obstacle may have for the agent to see onto it from its camera (1.58 m).
SURFACE_MAX_TOP_M = 1.3
#: How near an edge (m) a look spot must be: the 30° look-around view starts ~0.3 m ahead of the feet.
SURFACE_LOOK_M = 0.6
#: Radius (m) around an edge over which its unseen cells are counted.
SURFACE_POCKET_M = 0.3
#: Unseen cells an edge needs within ``SURFACE_POCKET_M``: 20 at 5 cm is 0.05 m², a third of the disk,
#: so a top 0.15 m deep or more counts, and a one-row sliver (a gap behind a sofa back: 13 cells at most) not.
SURFACE_MIN_UNSEEN = 20
#: Cells a look spot needs to count (smaller ones are slivers between obstacles).
SURFACE_MIN_CELLS = 4

_EIGHT = np.ones((3, 3), dtype=bool)


def _disk(radius_cells: int) -> np.ndarray:
    r = np.arange(-radius_cells, radius_cells + 1)
    return (r[:, None] ** 2 + r[None, :] ** 2) <= radius_cells ** 2


def extract_surface_frontiers(
    explored: np.ndarray,
    occupancy: np.ndarray,
    height: np.ndarray,
    grid: MapGrid,
    *,
    max_top_m: float = SURFACE_MAX_TOP_M,
    look_m: float = SURFACE_LOOK_M,
    pocket_m: float = SURFACE_POCKET_M,
    min_unseen_cells: int = SURFACE_MIN_UNSEEN,
    min_cells: int = SURFACE_MIN_CELLS,
) -> list[Frontier]:
    """The map's surface frontiers, largest first, numbered by rank (see module docstring).

    ``explored`` and ``occupancy`` are boolean and ``height`` float (the
    highest point seen per cell, metres), all ``grid.shape``. Each
    frontier's ``cells`` are its look spots (free, seen cells).
    """
    explored = _as_mask(explored, "explored", grid.shape)
    occupancy = _as_mask(occupancy, "occupancy", grid.shape)
    height = np.asarray(height, dtype=np.float32)
    if height.shape != grid.shape:
        raise InvalidArgumentError(f"height has shape {height.shape}, expected {grid.shape}")
    if max_top_m <= 0 or look_m <= 0 or pocket_m <= 0 or min_unseen_cells < 1 or min_cells < 1:
        raise InvalidArgumentError("surface frontier limits must be positive")
    seen = _bbox(explored)
    if seen is None:
        return []
    s0, _, t0, _ = seen
    crop = explored[seen[0]:seen[1], seen[2]:seen[3]]  # label where anything was seen: the cost follows the map
    lab, n = ndimage.label(crop, structure=_EIGHT)
    counts = np.bincount(lab.ravel())
    counts[0] = 0
    box = _bbox(lab == int(np.argmax(counts)))
    assert box is not None
    r0, r1, c0, c1 = box[0] + s0, box[1] + s0, box[2] + t0, box[3] + t0
    ex = explored[r0:r1, c0:c1]
    occ = occupancy[r0:r1, c0:c1]
    top = height[r0:r1, c0:c1]
    unseen = ~ex
    low = ex & occ & (top > 0) & (top <= max_top_m)
    pocket = max(1, round(pocket_m / grid.resolution))
    # unseen cells within the disk of each cell: an FFT convolution (5x faster than a direct one here),
    # rounded back to the exact integer counts
    near_unseen = np.rint(fftconvolve(unseen.astype(np.float64), _disk(pocket).astype(np.float64), mode="same"))
    edge = low & ndimage.binary_dilation(unseen, structure=_EIGHT) & (near_unseen >= min_unseen_cells)
    if not edge.any():
        return []
    look = max(1, round(look_m / grid.resolution))
    # within ``look`` cells of an edge, as a dilation by the disk would give, from one distance transform
    spots = ex & ~occ & (ndimage.distance_transform_edt(~edge) <= look)
    if not spots.any():
        return []
    comp, n = ndimage.label(ndimage.binary_dilation(spots, structure=_EIGHT), structure=_EIGHT)
    rows, cols = np.nonzero(spots)
    owner = comp[rows, cols]
    groups = [np.stack([rows[sel] + r0, cols[sel] + c0], axis=1)
              for sel in (owner == k for k in range(1, n + 1)) if int(sel.sum()) >= min_cells]
    return ranked_frontiers(groups, grid, kind="surface")


__all__ = [
    "SURFACE_LOOK_M",
    "SURFACE_MAX_TOP_M",
    "SURFACE_MIN_CELLS",
    "SURFACE_MIN_UNSEEN",
    "SURFACE_POCKET_M",
    "extract_surface_frontiers",
]
