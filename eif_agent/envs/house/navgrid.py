"""The agent's 0.25 m navigation grid: obstacles, reachable positions, blockers.

A grid point is reachable when a disc of the agent's radius around it is free
of walls and floor-standing objects, and it connects to the spawn through
4-neighbour steps. This is what AI2-THOR's ``GetReachablePositions`` returns;
the episode loader instead takes the benchmark's own list as the truth.
"""

from __future__ import annotations

from collections import deque

import numpy as np
from scipy import ndimage

from eif_agent.envs.house.scene import GRID_SIZE, House, SceneObject

AGENT_RADIUS = 0.2  # metres; AI2-THOR's default agent capsule is about this wide
OBSTACLE_RES = 0.05  # metres per cell of the obstacle raster
BLOCKING_MAX_BOTTOM = 1.7  # objects whose bottom is above this do not block walking
PASSABLE_WHEN_OPEN = frozenset({"Doorway"})  # an open doorway is a frame around a passage


def crosses_agent_discs(box: tuple[float, float, float, float], points: np.ndarray,
                        radius: float = AGENT_RADIUS) -> bool:
    """Whether the (x0, z0, x1, z1) ``box`` overlaps the agent disc around any of ``points`` ((n, 2) x, z).

    A doorway the agent walks through, or a jamb that would stand where it walks.
    """
    x0, z0, x1, z1 = box
    dx = np.maximum(np.maximum(x0 - points[:, 0], 0.0), points[:, 0] - x1)
    dz = np.maximum(np.maximum(z0 - points[:, 1], 0.0), points[:, 1] - z1)
    return bool((dx * dx + dz * dz < radius * radius - 1e-9).any())


def snap(v: float) -> float:
    """Round a coordinate to the 0.25 m grid (and to 2 decimals, as THOR prints)."""
    return round(round(v / GRID_SIZE) * GRID_SIZE, 2)


def blocks_walking(obj: SceneObject) -> bool:
    """Floor-standing objects block the agent; things on or in receptacles do not."""
    if obj.object_type in PASSABLE_WHEN_OPEN and obj.is_open:
        return False
    return obj.parent_id is None and not obj.is_picked_up and not obj.removed and obj.y < BLOCKING_MAX_BOTTOM


class ObstacleRaster:
    """A boolean obstacle grid over the house bounds (plus a margin)."""

    def __init__(self, house: House, res: float = OBSTACLE_RES, margin: float = 0.5) -> None:
        x0, z0, x1, z1 = house.bounds
        self.res = res
        self.x0 = x0 - margin
        self.z0 = z0 - margin
        self.nx = int(np.ceil((x1 - x0 + 2 * margin) / res))
        self.nz = int(np.ceil((z1 - z0 + 2 * margin) / res))
        occ = np.zeros((self.nz, self.nx), dtype=bool)
        # Outside the floor bounds is solid: the agent never leaves the house.
        occ[:] = True
        ix0, iz0 = self._cell(x0, z0)
        ix1, iz1 = self._cell(x1, z1)
        occ[iz0:iz1, ix0:ix1] = False
        for wall in house.walls:
            if wall.y0 < BLOCKING_MAX_BOTTOM:
                self._fill(occ, wall.x0, wall.z0, wall.x1, wall.z1, True)
        for obj in house.objects:
            if blocks_walking(obj):
                self._fill(occ, *obj.footprint(), True)
        self.occupied = occ

    def _cell(self, x: float, z: float) -> tuple[int, int]:
        return int(round((x - self.x0) / self.res)), int(round((z - self.z0) / self.res))

    def _fill(self, occ: np.ndarray, x0: float, z0: float, x1: float, z1: float, value: bool) -> None:
        # conservative: every cell the box touches is an obstacle, so quantisation never
        # lets the agent closer to furniture than the raster says
        eps = 1e-6
        ix0 = int(np.floor((x0 - self.x0) / self.res + eps))
        iz0 = int(np.floor((z0 - self.z0) / self.res + eps))
        ix1 = int(np.ceil((x1 - self.x0) / self.res - eps))
        iz1 = int(np.ceil((z1 - self.z0) / self.res - eps))
        ix1, iz1 = max(ix1, ix0 + 1), max(iz1, iz0 + 1)
        occ[max(iz0, 0) : min(iz1, self.nz), max(ix0, 0) : min(ix1, self.nx)] = value

    def clearance(self) -> np.ndarray:
        """Distance (metres) from each cell centre to the nearest obstacle cell."""
        return ndimage.distance_transform_edt(~self.occupied) * self.res

    def free_disc(self, clearance: np.ndarray, x: float, z: float, radius: float) -> bool:
        ix = int((x - self.x0) / self.res)
        iz = int((z - self.z0) / self.res)
        if not (0 <= ix < self.nx and 0 <= iz < self.nz):
            return False
        return bool(clearance[iz, ix] >= radius)


def compute_reachable(
    house: House, start: tuple[float, float], radius: float = AGENT_RADIUS
) -> list[tuple[float, float]]:
    """Grid points reachable from ``start``, in breadth-first order (as the benchmark lists them)."""
    raster = ObstacleRaster(house)
    clearance = raster.clearance()
    sx, sz = snap(start[0]), snap(start[1])
    if not raster.free_disc(clearance, sx, sz, radius):
        return []
    seen = {(sx, sz)}
    order = [(sx, sz)]
    queue = deque(order)
    while queue:
        x, z = queue.popleft()
        for dx, dz in ((GRID_SIZE, 0.0), (0.0, GRID_SIZE), (-GRID_SIZE, 0.0), (0.0, -GRID_SIZE)):
            nxt = (round(x + dx, 2), round(z + dz, 2))
            if nxt in seen:
                continue
            mid = (x + dx / 2.0, z + dz / 2.0)
            if raster.free_disc(clearance, *nxt, radius) and raster.free_disc(clearance, *mid, radius):
                seen.add(nxt)
                order.append(nxt)
                queue.append(nxt)
    return order


def blocker_name(house_objects: list[SceneObject], x: float, z: float, radius: float = AGENT_RADIUS) -> str:
    """The name AI2-THOR would print for what stops a move to (x, z)."""
    best: tuple[float, str] | None = None
    for obj in house_objects:
        if not blocks_walking(obj):
            continue
        d = obj.distance_xz(x, z)
        if d <= radius and (best is None or d < best[0]):
            best = (d, obj.object_id)
    return best[1] if best else "Wall"
