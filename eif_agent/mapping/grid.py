"""The top-down grid every map layer shares: cell size, extent, world <-> cell conversion.

Rows run along +z and columns along +x (``row = floor((z - z0) / res)``,
``col = floor((x - x0) / res)``), so ``image[row, col]`` flipped vertically
is the usual top-down view with x to the right and z up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from eif_agent.errors import InvalidArgumentError


@dataclass(frozen=True)
class MapGrid:
    """A square-celled grid of ``rows x cols`` cells of ``resolution`` metres, lower corner (x0, z0)."""

    x0: float
    z0: float
    rows: int
    cols: int
    resolution: float = 0.05

    def __post_init__(self) -> None:
        if self.resolution <= 0 or self.rows <= 0 or self.cols <= 0:
            raise InvalidArgumentError(f"bad map grid {self}")

    @classmethod
    def around(cls, x: float, z: float, extent_m: float = 32.0, resolution: float = 0.05) -> MapGrid:
        """A grid of ``extent_m`` x ``extent_m`` metres centred on (x, z) (the agent's start).

        32 m covers a 16 m house from any start inside it, with margin; a map
        whose frames reach past it grows (:meth:`covering`,
        :meth:`eif_agent.mapping.semantic_map.SemanticMap.update`).
        """
        n = int(np.ceil(extent_m / resolution))
        return cls(x - n * resolution / 2.0, z - n * resolution / 2.0, n, n, resolution)

    def covering(self, x_min: float, x_max: float, z_min: float, z_max: float, margin_m: float) -> MapGrid:
        """This grid, or one grown by whole cells so that it holds the box with ``margin_m`` to spare
        on each side it did not hold (the sides it held stay where they are).

        Why whole cells: every old cell keeps its place, shifted by a whole
        (row, col) offset (:meth:`offset_of`), so the layers copy over without
        resampling and what holds cells (a frontier tracker) shifts them.
        """
        res = self.resolution
        grow_lo_c = int(np.ceil((self.x0 - (x_min - margin_m)) / res)) if x_min < self.x0 else 0
        grow_lo_r = int(np.ceil((self.z0 - (z_min - margin_m)) / res)) if z_min < self.z0 else 0
        x1, z1 = self.x0 + self.cols * res, self.z0 + self.rows * res
        grow_hi_c = int(np.ceil((x_max + margin_m - x1) / res)) if x_max >= x1 else 0
        grow_hi_r = int(np.ceil((z_max + margin_m - z1) / res)) if z_max >= z1 else 0
        if not (grow_lo_c or grow_lo_r or grow_hi_c or grow_hi_r):
            return self
        return MapGrid(self.x0 - grow_lo_c * res, self.z0 - grow_lo_r * res, self.rows + grow_lo_r + grow_hi_r,
                       self.cols + grow_lo_c + grow_hi_c, res)

    def offset_of(self, old: MapGrid) -> tuple[int, int] | None:
        """(rows, cols) to add to a cell of ``old`` for the same cell of this grid; None when the cells
        do not line up (another resolution, or an origin off by a fraction of a cell)."""
        if abs(old.resolution - self.resolution) > 1e-12:
            return None
        dr = (old.z0 - self.z0) / self.resolution
        dc = (old.x0 - self.x0) / self.resolution
        if abs(dr - round(dr)) > 1e-6 or abs(dc - round(dc)) > 1e-6:
            return None
        return int(round(dr)), int(round(dc))

    @property
    def shape(self) -> tuple[int, int]:
        return (self.rows, self.cols)

    def to_cell(self, x: np.ndarray | float, z: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """(row, col) integer indices; may fall outside the grid (check with ``inside``)."""
        row = np.floor((np.asarray(z) - self.z0) / self.resolution).astype(np.int64)
        col = np.floor((np.asarray(x) - self.x0) / self.resolution).astype(np.int64)
        return row, col

    def inside(self, row: np.ndarray, col: np.ndarray) -> np.ndarray:
        return (row >= 0) & (row < self.rows) & (col >= 0) & (col < self.cols)

    def to_world(self, row: np.ndarray | float, col: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """World (x, z) of cell centres."""
        x = self.x0 + (np.asarray(col) + 0.5) * self.resolution
        z = self.z0 + (np.asarray(row) + 0.5) * self.resolution
        return x, z

    def flat(self, row: np.ndarray, col: np.ndarray) -> np.ndarray:
        return row * self.cols + col
