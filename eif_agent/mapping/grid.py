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

        32 m covers a 16 m house from any start inside it, with margin.
        """
        n = int(np.ceil(extent_m / resolution))
        return cls(x - n * resolution / 2.0, z - n * resolution / 2.0, n, n, resolution)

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
