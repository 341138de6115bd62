"""Navigation on the agent's own map: the 0.25 m lattice, A*, actions, a re-planning navigator.

The simulator moves the agent between points of a 0.25 m grid whose points
are multiples of 0.25 m in world coordinates, so the planner works on that
same lattice, not on the 5 cm map cells: a path is then a sequence of
``MoveAhead``/``Rotate*`` actions with nothing left to round. Everything
here is computed from what the agent has *seen* (an occupancy and an
explored mask on a :class:`~eif_agent.mapping.grid.MapGrid`); the simulator's
reachable set is never read.

- :class:`NavGrid` turns the map into lattice points that are free, blocked
  or unknown (an obstacle within ``agent_radius + inflation``, from a
  distance transform of the occupancy).
- :func:`astar` is a deterministic 4-connected A* (Manhattan heuristic, a
  small extra cost for unknown points) to one goal or to the nearest of a
  set of goals.
- :func:`path_to_actions` turns a lattice path into actions.
- :class:`Navigator` keeps the current plan, turns it into one action at a
  time, remembers collisions and says when a map update invalidates it.
- :func:`look_around_actions` is the scan used at the start of an episode and
  after opening a receptacle.

See docs/mapping-navigation.md for the measured timings and the choices made.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np
from scipy import ndimage

from eif_agent.envs.base import Pose
from eif_agent.errors import InvalidArgumentError
from eif_agent.mapping import _astar
from eif_agent.mapping.grid import MapGrid

STEP = 0.25  #: metres between lattice points (AI2-THOR's gridSize)
YAWS = (0.0, 90.0, 180.0, 270.0)  #: direction index d <-> yaw 90 * d
UNKNOWN_PENALTY = 0.1  #: extra cost (in steps) of entering a point that is not known floor
TIGHT_PENALTY = 8.0  #: extra cost (in steps) of a point inside the safety margin (Navigator, poses)
HORIZON_STEP = 30.0  #: degrees per LookUp / LookDown
HORIZON_RANGE = (-30.0, 60.0)  #: the simulator's camera pitch limits (positive = down)

Point = tuple[float, float]
Unknown = Literal["optimistic", "pessimistic"]


def _yaw_index(yaw: float) -> int:
    """Direction index of a grid yaw; the planner only ever faces the four axes."""
    q = float(yaw) % 360.0 / 90.0
    if abs(q - round(q)) > 1e-6:
        raise InvalidArgumentError(
            f"yaw {yaw} is not a multiple of 90 degrees", hint="the agent turns in 90° steps"
        )
    return int(round(q)) % 4


def _edges_through_obstacles(
    occ: np.ndarray, grid: MapGrid, xs: np.ndarray, zs: np.ndarray, rr: np.ndarray, cc: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Lattice steps whose straight line runs through an obstacle the map has seen.

    ``across_z[i, j]``: the step from point (i, j) to (i + 1, j); ``across_x[i, j]``:
    from (i, j) to (i, j + 1). A step is cut when some 5 cm cell row (column)
    between the two points is occupied on *both* sides of the line (the line
    runs on cell edges, ``rr``/``cc`` are the cells either side of each point):
    an obstacle lies across it, not just beside it.

    Why: clearance is measured at the lattice points only. Behind a wall whose
    near face the camera saw, the next point lies inside the unseen wall, as far
    from the seen face as the point in front (0.1 m, within the margin the
    planner may cross at a cost), so the planner stepped into the wall, collided,
    and tried the next point along it: in hard_dev 43, 65 of 71 collisions were
    against walls, most of them such slides (7 with this test). The agent's centre cannot pass through a seen
    obstacle whatever the points' clearance.
    """
    res = grid.resolution
    nz, nx = len(zs), len(xs)
    across_z = np.zeros((max(nz - 1, 0), nx), dtype=bool)
    across_x = np.zeros((nz, max(nx - 1, 0)), dtype=bool)
    if not occ.any() or nz < 2 or nx < 2:
        return across_z, across_x
    # cells either side of each lattice column line (x = xs[j]) / row line (z = zs[i]), clipped to the grid
    c_lo, c_hi = np.clip(cc[0], 0, grid.cols - 1), np.clip(cc[1], 0, grid.cols - 1)
    r_lo, r_hi = np.clip(rr[0], 0, grid.rows - 1), np.clip(rr[1], 0, grid.rows - 1)
    c_ok = (cc[0] >= 0) & (cc[1] < grid.cols)
    r_ok = (rr[0] >= 0) & (rr[1] < grid.rows)
    both_cols = occ[:, c_lo] & occ[:, c_hi] & c_ok[None, :]  # (grid rows, nx)
    both_rows = occ[r_lo, :] & occ[r_hi, :] & r_ok[:, None]  # (nz, grid cols)
    # the cell rows strictly between zs[i] and zs[i + 1] (the cells from the one holding zs[i] on)
    lo_r = np.clip(np.floor((zs - grid.z0) / res + 1e-6).astype(np.int64), 0, grid.rows)
    hi_r = np.clip(np.ceil((zs - grid.z0) / res - 1e-6).astype(np.int64), 0, grid.rows)
    lo_c = np.clip(np.floor((xs - grid.x0) / res + 1e-6).astype(np.int64), 0, grid.cols)
    hi_c = np.clip(np.ceil((xs - grid.x0) / res - 1e-6).astype(np.int64), 0, grid.cols)
    cum_r = np.concatenate([np.zeros((1, nx), np.int64), np.cumsum(both_cols, axis=0)])  # (rows + 1, nx)
    cum_c = np.concatenate([np.zeros((nz, 1), np.int64), np.cumsum(both_rows, axis=1)], axis=1)
    across_z = (cum_r[hi_r[1:]] - cum_r[lo_r[:-1]]) > 0
    across_x = (cum_c[:, hi_c[1:]] - cum_c[:, lo_c[:-1]]) > 0
    return across_z, across_x


@dataclass
class NavGrid:
    """The 0.25 m lattice of world points inside a map, with what the map says about each.

    Point ``(i, j)`` is world ``x = (j0 + j) * step``, ``z = (i0 + i) * step``
    (``i`` along +z, like map rows). ``passable`` is what the planner may
    enter, ``known_free`` the subset the map has seen as floor with room for
    the agent, ``clearance`` the distance (m) to the nearest occupied cell
    (inf where none is near), and ``edge_ok[i, j, d]`` whether the step in
    direction ``d`` may be taken (collisions clear it).

    ``tight`` marks points that are blocked only by the safety margin: the
    nearest occupied cell is closer than ``agent_radius + inflation`` but
    not closer than ``agent_radius - resolution`` (the raster rounds every
    obstacle outwards by up to one cell, so the agent probably fits). The
    planner may cross them at a cost (``tight_penalty``) so that an agent
    spawned between a sofa and a coffee table, or a room behind a narrow
    gap, is not cut off; they are never chosen as interaction poses.
    """

    grid: MapGrid
    i0: int
    j0: int
    passable: np.ndarray
    known_free: np.ndarray
    clearance: np.ndarray
    edge_ok: np.ndarray
    tight: np.ndarray
    unknown: Unknown = "optimistic"
    agent_radius: float = 0.2
    inflation: float = 0.05
    step: float = STEP

    # ------------------------------------------------------------- building
    @classmethod
    def from_map(
        cls,
        occupancy: np.ndarray,
        explored: np.ndarray,
        grid: MapGrid,
        agent_radius: float = 0.2,
        inflation: float = 0.05,
        unknown: Unknown = "optimistic",
        step: float = STEP,
    ) -> NavGrid:
        """Lattice from a map: blocked where an occupied cell is within ``agent_radius + inflation``.

        Only the bounding box of what was seen (explored or occupied) plus a
        margin goes through the distance transform: outside it there are no
        obstacles to be near, so the cost follows what was seen rather than
        the size of the map. ``unknown`` decides the lattice points the map
        has not seen: ``"optimistic"`` lets the planner go through them (to
        explore towards frontiers), ``"pessimistic"`` blocks them (to go to a
        pose that must really be reachable). The inflation is a safety margin
        for map noise; the simulator itself only needs ``agent_radius``.
        """
        occ = np.asarray(occupancy, dtype=bool)
        exp = np.asarray(explored, dtype=bool)
        if occ.shape != grid.shape or exp.shape != grid.shape:
            raise InvalidArgumentError(
                f"occupancy {occ.shape} / explored {exp.shape} do not match the grid {grid.shape}"
            )
        if unknown not in ("optimistic", "pessimistic"):
            raise InvalidArgumentError(
                f"unknown must be 'optimistic' or 'pessimistic', got {unknown!r}"
            )
        if agent_radius < 0 or inflation < 0:
            raise InvalidArgumentError("agent_radius and inflation must be >= 0")
        res = grid.resolution
        eps = 1e-9
        j0 = math.ceil(grid.x0 / step - eps)
        i0 = math.ceil(grid.z0 / step - eps)
        j1 = math.ceil((grid.x0 + grid.cols * res) / step - eps)  # exclusive
        i1 = math.ceil((grid.z0 + grid.rows * res) / step - eps)
        nx, nz = max(j1 - j0, 0), max(i1 - i0, 0)
        if nx == 0 or nz == 0:
            raise InvalidArgumentError(f"map {grid} holds no {step} m lattice point")
        xs = (j0 + np.arange(nx)) * step
        zs = (i0 + np.arange(nz)) * step
        # the four cell centres around each point: a point on a cell corner (the usual
        # case, 0.25 being a multiple of 0.05) belongs to no one cell, so take all four
        c0 = np.floor((xs - grid.x0) / res - 0.5 + 1e-6).astype(np.int64)
        r0 = np.floor((zs - grid.z0) / res - 0.5 + 1e-6).astype(np.int64)
        rr = np.stack([r0, r0 + 1])  # (2, nz)
        cc = np.stack([c0, c0 + 1])  # (2, nx)

        need = agent_radius + inflation
        clearance = np.full((nz, nx), np.inf)
        seen = occ | exp
        if occ.any():
            rows, cols = np.nonzero(seen)
            pad = int(math.ceil(need / res)) + 2
            ra, rb = max(rows.min() - pad, 0), min(rows.max() + pad + 1, grid.rows)
            ca, cb = max(cols.min() - pad, 0), min(cols.max() + pad + 1, grid.cols)
            # for every cell, the nearest occupied cell; the nearest occupied cell to a
            # lattice point is (up to ties) the nearest one of one of its four cells
            _, (near_r, near_c) = ndimage.distance_transform_edt(
                ~occ[ra:rb, ca:cb], return_indices=True
            )
            h, w = rb - ra, cb - ca
            for a in range(2):
                for b in range(2):
                    r = rr[a][:, None] - ra
                    c = cc[b][None, :] - ca
                    ok = (r >= 0) & (r < h) & (c >= 0) & (c < w)
                    rcl, ccl = np.clip(r, 0, h - 1), np.clip(c, 0, w - 1)
                    orow = near_r[rcl, ccl] + ra
                    ocol = near_c[rcl, ccl] + ca
                    # distance from the point to that cell's square, not to its centre
                    cx0 = grid.x0 + ocol * res
                    cz0 = grid.z0 + orow * res
                    dx = np.maximum(np.maximum(cx0 - xs[None, :], 0.0), xs[None, :] - (cx0 + res))
                    dz = np.maximum(np.maximum(cz0 - zs[:, None], 0.0), zs[:, None] - (cz0 + res))
                    clearance = np.minimum(clearance, np.where(ok, np.hypot(dx, dz), np.inf))
        known = np.ones((nz, nx), dtype=bool)
        for a in range(2):
            for b in range(2):
                r = rr[a][:, None]
                c = cc[b][None, :]
                ok = (r >= 0) & (r < grid.rows) & (c >= 0) & (c < grid.cols)
                known &= ok & exp[np.clip(r, 0, grid.rows - 1), np.clip(c, 0, grid.cols - 1)]
        free = clearance >= need - 1e-9
        tight = ~free & (clearance >= agent_radius - res - 1e-9)
        known_free = free & known
        if unknown == "pessimistic":
            passable = known_free.copy()
            tight &= known
        else:
            passable = free
        edge_ok = np.ones((nz, nx, 4), dtype=bool)
        edge_ok[-1, :, 0] = False
        edge_ok[:, -1, 1] = False
        edge_ok[0, :, 2] = False
        edge_ok[:, 0, 3] = False
        across_z, across_x = _edges_through_obstacles(occ, grid, xs, zs, rr, cc)
        edge_ok[:-1, :, 0] &= ~across_z
        edge_ok[1:, :, 2] &= ~across_z
        edge_ok[:, :-1, 1] &= ~across_x
        edge_ok[:, 1:, 3] &= ~across_x
        return cls(
            grid,
            i0,
            j0,
            passable,
            known_free,
            clearance,
            edge_ok,
            tight,
            unknown,
            agent_radius,
            inflation,
            step,
        )

    @classmethod
    def from_lattice(
        cls,
        passable: np.ndarray,
        known_free: np.ndarray | None = None,
        origin: Point = (0.0, 0.0),
        step: float = STEP,
    ) -> NavGrid:
        """A lattice given point by point (``passable[i, j]``, i along +z), lower corner at ``origin``.

        For hand-made grids in tests and for callers that already have a
        lattice (the oracle's reachable set); no map, no clearance.
        """
        free = np.asarray(passable, dtype=bool)
        known = free.copy() if known_free is None else np.asarray(known_free, dtype=bool) & free
        nz, nx = free.shape
        j0, i0 = round(origin[0] / step), round(origin[1] / step)
        grid = MapGrid(j0 * step - step / 2, i0 * step - step / 2, nz, nx, step)
        edge_ok = np.ones((nz, nx, 4), dtype=bool)
        edge_ok[-1, :, 0] = False
        edge_ok[:, -1, 1] = False
        edge_ok[0, :, 2] = False
        edge_ok[:, 0, 3] = False
        clearance = np.where(free, np.inf, 0.0)
        return cls(
            grid,
            i0,
            j0,
            free.copy(),
            known,
            clearance,
            edge_ok,
            np.zeros_like(free),
            "optimistic",
            step=step,
        )

    # -------------------------------------------------------------- queries
    @property
    def shape(self) -> tuple[int, int]:
        return self.passable.shape  # type: ignore[return-value]

    def index(self, x: float, z: float) -> tuple[int, int] | None:
        """Lattice index of the point nearest (x, z), or None outside the lattice."""
        j = int(round(x / self.step)) - self.j0
        i = int(round(z / self.step)) - self.i0
        nz, nx = self.shape
        if 0 <= i < nz and 0 <= j < nx:
            return i, j
        return None

    def point(self, i: int, j: int) -> Point:
        """World (x, z) of lattice point (i, j) (exact: multiples of 0.25 are binary fractions)."""
        return (float((self.j0 + j) * self.step), float((self.i0 + i) * self.step))

    def points(self, mask: np.ndarray | None = None) -> np.ndarray:
        """World (x, z) of every lattice point (or those in ``mask``), shape (N, 2)."""
        ii, jj = np.nonzero(np.ones(self.shape, bool) if mask is None else mask)
        return np.stack([(self.j0 + jj) * self.step, (self.i0 + ii) * self.step], axis=1).astype(
            float
        )

    def is_passable(self, x: float, z: float) -> bool:
        ij = self.index(x, z)
        return ij is not None and bool(self.passable[ij])

    def step_cost(
        self, unknown_penalty: float = UNKNOWN_PENALTY, tight_penalty: float | None = None
    ) -> np.ndarray:
        """Cost of entering each point: 1 step, plus ``unknown_penalty`` off known floor
        and ``tight_penalty`` inside the safety margin."""
        cost = np.where(self.known_free, 1.0, 1.0 + unknown_penalty)
        if tight_penalty is not None:
            cost = cost + np.where(self.tight, tight_penalty, 0.0)
        return cost

    def walkable(self, tight_penalty: float | None = None) -> np.ndarray:
        """What a search may enter: ``passable``, plus ``tight`` when it may be crossed at a cost."""
        return self.passable | self.tight if tight_penalty is not None else self.passable

    # ------------------------------------------------------------ mutation
    def copy(self) -> NavGrid:
        return replace(
            self,
            passable=self.passable.copy(),
            known_free=self.known_free.copy(),
            clearance=self.clearance.copy(),
            edge_ok=self.edge_ok.copy(),
            tight=self.tight.copy(),
        )

    def block_point(self, x: float, z: float) -> None:
        ij = self.index(x, z)
        if ij is not None:
            self.passable[ij] = False
            self.known_free[ij] = False
            self.tight[ij] = False

    def free_point(self, x: float, z: float) -> None:
        """Mark a point passable and known free: the agent has stood there, whatever the map says."""
        ij = self.index(x, z)
        if ij is not None:
            self.passable[ij] = True
            self.known_free[ij] = True
            self.tight[ij] = False

    def block_edge(self, a: Point, b: Point) -> None:
        """Forbid the step between two neighbouring points, both ways."""
        ia, ib = self.index(*a), self.index(*b)
        if ia is None or ib is None:
            return
        di, dj = ib[0] - ia[0], ib[1] - ia[1]
        for d, (ddi, ddj) in enumerate(_astar.DIRS.tolist()):
            if (ddi, ddj) == (di, dj):
                self.edge_ok[ia[0], ia[1], d] = False
                self.edge_ok[ib[0], ib[1], (d + 2) % 4] = False
                return
        raise InvalidArgumentError(f"{a} and {b} are not neighbouring lattice points")


# ---------------------------------------------------------------- search
def _as_goal_list(goal: Point | Iterable[Point] | np.ndarray) -> list[Point]:
    if isinstance(goal, np.ndarray):
        arr = goal.reshape(-1, 2)
        return [(float(x), float(z)) for x, z in arr]
    if (
        isinstance(goal, tuple)
        and len(goal) == 2
        and all(isinstance(v, (int, float, np.number)) for v in goal)
    ):
        return [(float(goal[0]), float(goal[1]))]
    return [(float(g[0]), float(g[1])) for g in goal]  # type: ignore[index]


def _search_arrays(
    navgrid: NavGrid, start: tuple[int, int], tight_penalty: float | None
) -> np.ndarray:
    """What the search may enter, with the start forced free: the agent is where it is,
    whatever the map says."""
    passable = navgrid.walkable(tight_penalty).copy()
    passable[start] = True
    return passable


def astar(
    navgrid: NavGrid,
    start_xz: Point,
    goal_xz: Point | Iterable[Point] | np.ndarray,
    unknown_penalty: float = UNKNOWN_PENALTY,
    tight_penalty: float | None = None,
) -> list[Point]:
    """Shortest 4-connected lattice path from ``start_xz`` to the goal (or the nearest of a goal set).

    Points are snapped to the nearest lattice point. The start is always
    allowed (the map may wrongly think the agent's own spot is blocked);
    blocked or off-lattice goals are dropped. Each step costs 1, plus
    ``unknown_penalty`` when it enters a point that is not known floor, so
    the path prefers seen floor without a detour longer than
    ``1 / unknown_penalty`` steps per unknown point avoided. The heuristic is
    the Manhattan distance to the nearest goal (for a set: one taxicab
    distance transform of the goal mask), which is admissible, so the path is
    optimal. ``tight_penalty`` (None: not allowed) lets the path cross
    :attr:`NavGrid.tight` points at that extra cost. Returns ``[]`` when no
    goal can be reached, ``[start]`` when the start is a goal.
    """
    start = navgrid.index(*start_xz)
    if start is None:
        return []
    goals = [ij for ij in (navgrid.index(*g) for g in _as_goal_list(goal_xz)) if ij is not None]
    passable = _search_arrays(navgrid, start, tight_penalty)
    mask = np.zeros(navgrid.shape, dtype=bool)
    for ij in goals:
        if passable[ij]:
            mask[ij] = True
    if not mask.any():
        return []
    nz, nx = navgrid.shape
    if mask.sum() == 1:
        gi, gj = np.argwhere(mask)[0]
        ii, jj = np.indices((nz, nx))
        heur = (np.abs(ii - gi) + np.abs(jj - gj)).astype(float)
    else:
        heur = ndimage.distance_transform_cdt(~mask, metric="taxicab").astype(float)
    _, parent, goal = _astar.search(
        passable,
        navgrid.step_cost(unknown_penalty, tight_penalty),
        navgrid.edge_ok,
        heur,
        start[0] * nx + start[1],
        mask,
        True,
    )
    if goal < 0:
        return []
    return [navgrid.point(k // nx, k % nx) for k in _astar.trace(parent, goal)]


def path_cost_field(
    navgrid: NavGrid,
    start_xz: Point,
    unknown_penalty: float = UNKNOWN_PENALTY,
    tight_penalty: float | None = None,
) -> np.ndarray:
    """Cost (in steps) of the best path from ``start_xz`` to every lattice point; inf = unreachable.

    One Dijkstra instead of one A* per candidate, for ranking many goals
    (interaction poses) by how far the agent must walk.
    """
    out = np.full(navgrid.shape, np.inf)
    start = navgrid.index(*start_xz)
    if start is None:
        return out
    nz, nx = navgrid.shape
    dist, _, _ = _astar.search(
        _search_arrays(navgrid, start, tight_penalty),
        navgrid.step_cost(unknown_penalty, tight_penalty),
        navgrid.edge_ok,
        np.zeros(navgrid.shape),
        start[0] * nx + start[1],
        np.zeros(navgrid.shape, dtype=bool),
        False,
    )
    return dist.reshape(nz, nx)


# --------------------------------------------------------------- actions
def _turn(cur: int, want: int) -> list[str]:
    """The shorter turn from direction ``cur`` to ``want`` (a U-turn is two RotateRight)."""
    diff = (want - cur) % 4
    return {0: [], 1: ["RotateRight"], 2: ["RotateRight", "RotateRight"], 3: ["RotateLeft"]}[diff]


def _direction(a: Point, b: Point, step: float = STEP) -> int:
    dx, dz = (b[0] - a[0]) / step, (b[1] - a[1]) / step
    for d, (di, dj) in enumerate(_astar.DIRS.tolist()):
        if abs(dx - dj) < 1e-6 and abs(dz - di) < 1e-6:
            return d
    raise InvalidArgumentError(
        f"path points {a} -> {b} are not neighbouring {step} m lattice points"
    )


def path_to_actions(
    path: Sequence[Point], start_yaw: float, end_yaw: float | None = None
) -> list[str]:
    """``MoveAhead`` / ``RotateLeft`` / ``RotateRight`` actions that walk ``path`` from ``start_yaw``.

    Turns take the shorter way (a U-turn is two ``RotateRight``, a fixed
    choice so plans are deterministic); if ``end_yaw`` is given the agent
    turns to it at the end. Only forward moves are used so the camera always
    looks where the agent goes and the map grows along the path.
    """
    cur = _yaw_index(start_yaw)
    actions: list[str] = []
    for a, b in itertools.pairwise(path):
        want = _direction(a, b)
        actions.extend(_turn(cur, want))
        actions.append("MoveAhead")
        cur = want
    if end_yaw is not None:
        actions.extend(_turn(cur, _yaw_index(end_yaw)))
    return actions


def horizon_actions(start_horizon: float, end_horizon: float) -> list[str]:
    """``LookDown`` / ``LookUp`` actions (30° each) from one camera pitch to another."""
    for h in (start_horizon, end_horizon):
        if abs(h / HORIZON_STEP - round(h / HORIZON_STEP)) > 1e-6 or not (
            HORIZON_RANGE[0] - 1e-6 <= h <= HORIZON_RANGE[1] + 1e-6
        ):
            raise InvalidArgumentError(
                f"horizon {h} is not a multiple of {HORIZON_STEP:g} in [{HORIZON_RANGE[0]:g}, {HORIZON_RANGE[1]:g}]"
            )
    n = int(round((end_horizon - start_horizon) / HORIZON_STEP))
    return ["LookDown"] * n if n > 0 else ["LookUp"] * (-n)


def look_around_actions(
    horizons: Sequence[float] = (30.0, 0.0),
    *,
    start_horizon: float = 0.0,
    turns: int = 4,
    end_horizon: float = 0.0,
) -> list[str]:
    """A scan: at each horizon in turn, ``turns`` RotateRight; Look actions move between horizons.

    The two scans the agent uses:

    - **Start of episode** (the default): LookDown to 30°, four RotateRight,
      LookUp to 0°, four RotateRight: 10 actions that see the floor around the
      agent (30°) and the room at eye level (0°) in all four directions, and
      end at the start yaw and horizon 0. With ``turns=4`` the fourth turn
      only brings the agent back to its start yaw (that view repeats the
      first); we pay one action per horizon for ending where we began.
    - **After opening a receptacle**: ``look_around_actions((60, 30, 0),
      start_horizon=h, turns=0)`` is a vertical sweep without turning: the
      agent already faces the open receptacle, and its shelves are at
      different heights, so looking down and up shows the contents to the
      map without walking or turning away.
    """
    if turns < 0:
        raise InvalidArgumentError(f"turns must be >= 0, got {turns}")
    actions: list[str] = []
    cur = float(start_horizon)
    for h in horizons:
        actions.extend(horizon_actions(cur, float(h)))
        cur = float(h)
        actions.extend(["RotateRight"] * turns)
    actions.extend(horizon_actions(cur, float(end_horizon)))
    return actions


# ------------------------------------------------------------- navigator
@dataclass
class Navigator:
    """The current plan, handed out one action at a time, with collision memory.

    ``next_action(pose)`` is computed from the pose the agent is actually at
    (not from a counter), so a failed or repeated action never desynchronises
    the plan. Collisions are remembered for the whole episode and applied to
    every later :class:`NavGrid` (a fresh map update would otherwise forget
    them): in the embedded simulator a move fails exactly when the
    destination point is not reachable, so the destination *point* is
    blocked, not only the edge (in AI2-THOR a collision can also happen
    mid-edge; blocking the point there costs at most a detour).
    """

    unknown_penalty: float = UNKNOWN_PENALTY
    tight_penalty: float | None = TIGHT_PENALTY
    path: list[Point] = field(default_factory=list)
    goals: list[Point] = field(default_factory=list)
    final_yaw: float | None = None
    final_horizon: float | None = None
    blocked_points: set[Point] = field(default_factory=set)
    blocked_edges: set[tuple[Point, Point]] = field(default_factory=set)
    stood_points: set[Point] = field(default_factory=set)
    navgrid: NavGrid | None = None
    progress: int = 0

    def apply_memory(self, navgrid: NavGrid) -> NavGrid:
        """A copy of ``navgrid`` with the points the agent stood on freed and the remembered collisions blocked.

        Why the freed points: the map can close a passage behind the agent
        (a door jamb's depth pixels spill onto the doorway's point, and that
        point falls inside the safety margin), and an agent that walked into a
        nook through it was then shut in: no path out on its own map
        (short_dev 40). Where it stood, it fits; standing there also lifts an
        earlier collision's block on the point (its edge stays blocked).
        """
        if not self.blocked_points and not self.blocked_edges and not self.stood_points:
            return navgrid
        ng = navgrid.copy()
        for p in sorted(self.stood_points):
            ng.free_point(*p)
        for p in sorted(self.blocked_points):
            ng.block_point(*p)
        for a, b in sorted(self.blocked_edges):
            ng.block_edge(a, b)
        return ng

    def plan(
        self,
        navgrid: NavGrid,
        start_pose: Pose,
        goal: Point | Iterable[Point] | np.ndarray,
        final_yaw: float | None = None,
        final_horizon: float | None = None,
    ) -> bool:
        """Plan from ``start_pose`` to the goal (a point or a set); False if no goal can be reached."""
        self.goals = _as_goal_list(goal)
        self.final_yaw = final_yaw
        self.final_horizon = final_horizon
        return self._replan(navgrid, start_pose)

    def _replan(self, navgrid: NavGrid, pose: Pose) -> bool:
        self.navgrid = self.apply_memory(navgrid)
        self.path = astar(
            self.navgrid, (pose.x, pose.z), self.goals, self.unknown_penalty, self.tight_penalty
        )
        self.progress = 0
        return bool(self.path)

    @property
    def has_plan(self) -> bool:
        return bool(self.path)

    def path_length_m(self) -> float:
        """Metres of the planned path still ahead (from the last located point; 0 without a plan)."""
        pts = self.path[self.progress:]
        return float(sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in itertools.pairwise(pts)))

    def actions(self, pose: Pose) -> list[str]:
        """The whole remaining action list from ``pose`` (for display and tests)."""
        k = self._locate(pose)
        if k is None:
            return []
        out = path_to_actions(self.path[k:], pose.yaw, self.final_yaw)
        if self.final_horizon is not None:
            out.extend(horizon_actions(pose.horizon, self.final_horizon))
        return out

    def _locate(self, pose: Pose) -> int | None:
        here = (round(pose.x / STEP) * STEP, round(pose.z / STEP) * STEP)
        for k in range(self.progress, len(self.path)):
            if self.path[k] == here:
                return k
        return None

    def next_action(self, pose: Pose) -> str | None:
        """The action that makes progress from ``pose``; None when arrived (or off the plan).

        Off the plan (the agent was moved elsewhere) returns None with
        ``has_plan`` False: call :meth:`plan` again.
        """
        if not self.path:
            return None
        k = self._locate(pose)
        if k is None:
            self.path = []
            return None
        self.progress = k
        if k + 1 < len(self.path):
            turn = _turn(_yaw_index(pose.yaw), _direction(self.path[k], self.path[k + 1]))
            return turn[0] if turn else "MoveAhead"
        if self.final_yaw is not None:
            turn = _turn(_yaw_index(pose.yaw), _yaw_index(self.final_yaw))
            if turn:
                return turn[0]
        if self.final_horizon is not None:
            look = horizon_actions(pose.horizon, self.final_horizon)
            if look:
                return look[0]
        return None

    def arrived(self, pose: Pose) -> bool:
        return (
            bool(self.path)
            and self._locate(pose) == len(self.path) - 1
            and self.next_action(pose) is None
        )

    def on_moved(self, pose: Pose) -> None:
        """Remember a lattice point the agent stood on after a successful move (see :meth:`apply_memory`)."""
        here = (round(pose.x / STEP) * STEP, round(pose.z / STEP) * STEP)
        self.stood_points.add(here)
        self.blocked_points.discard(here)  # it was not the point that stopped that move

    def on_collision(self, pose: Pose, action: str = "MoveAhead") -> bool:
        """Remember that ``action`` from ``pose`` was blocked and re-plan; False if no path remains."""
        offsets = {"MoveAhead": 0, "MoveRight": 1, "MoveBack": 2, "MoveLeft": 3}
        if action not in offsets:
            raise InvalidArgumentError(f"on_collision: {action!r} is not a move action")
        d = (_yaw_index(pose.yaw) + offsets[action]) % 4
        here = (round(pose.x / STEP) * STEP, round(pose.z / STEP) * STEP)
        di, dj = _astar.DIRS[d].tolist()
        there = (here[0] + dj * STEP, here[1] + di * STEP)
        self.blocked_points.add(there)
        self.blocked_edges.add((here, there))
        if self.navgrid is None or not self.goals:
            return False
        return self._replan(self.navgrid, pose)

    def replan_needed(self, new_navgrid: NavGrid) -> bool:
        """True when a point or step still ahead on the path is blocked in ``new_navgrid``.

        The point the agent stands on is never the reason (the start is
        always allowed). Also True when there is no plan.
        """
        if not self.path:
            return True
        ng = self.apply_memory(new_navgrid)
        ahead = self.path[self.progress :]
        for k, p in enumerate(ahead):
            ij = ng.index(*p)
            if ij is None or (k > 0 and not ng.walkable(self.tight_penalty)[ij]):
                return True
        for a, b in itertools.pairwise(ahead):
            ia = ng.index(*a)
            if ia is not None and not ng.edge_ok[ia[0], ia[1], _direction(a, b)]:
                return True
        return False

    def update(self, new_navgrid: NavGrid, pose: Pose) -> bool:
        """Adopt a new map: re-plan if the path became blocked; False if no path remains."""
        if self.replan_needed(new_navgrid):
            return self._replan(new_navgrid, pose) if self.goals else False
        self.navgrid = self.apply_memory(new_navgrid)
        return True


#: Steps between checks that the planned path is still free on the map.
REPLAN_EVERY = 4
#: A detour-checked walk stops when the way, walked plus left, grows past this many times the
#: first plan (plus :data:`DETOUR_SLACK_M`). Why: the first plan to a frontier runs through unseen
#: floor; when a wall shows up there, each re-plan goes further round, and one such walk in
#: short_dev 86 spent its 300 steps touring the house for a frontier 6 m away. Stopped, the
#: caller lists the frontiers again with distances on the new map, and a nearer one (or the
#: same, now priced right) wins.
DETOUR_FACTOR = 2.0
DETOUR_SLACK_M = 3.0
#: Re-plans after the agent left its plan (moved by a failed or unexpected action) before a walk gives up.
MAX_OFF_PLAN_REPLANS = 20


def walk_plan(
    navigator: Navigator,
    goals: Sequence[Point],
    *,
    step: Callable[[str], Any],
    pose: Callable[[], Pose],
    navgrid: Callable[[], NavGrid],
    limit: int,
    final_yaw: float | None = None,
    final_horizon: float | None = None,
    detour: bool = False,
) -> tuple[bool, str]:
    """Walk ``navigator``'s plan to the nearest of ``goals``; ``(arrived, why)``.

    The one walk loop of the package: the agent session and the scripted
    explorer both walk through it, so a fix to walking reaches both. It
    re-plans when a move fails and, every :data:`REPLAN_EVERY` steps, when
    the fresh map blocks the path; it re-plans from where the agent stands
    when it has left the plan; it stops after ``limit`` steps; with
    ``detour`` it stops once the way grows past :data:`DETOUR_FACTOR` times
    the first plan plus :data:`DETOUR_SLACK_M`. ``step`` performs one action
    and returns the observation (anything with ``last_action_success`` and
    ``pose``); ``pose`` gives the agent's pose now; ``navgrid`` builds the
    lattice from the map as it is now. Exceptions from ``step`` (a spent
    budget) pass through.
    """
    if not goals:
        return False, "no walkable point there"
    if not navigator.plan(navgrid(), pose(), goals, final_yaw, final_horizon):
        return False, "no path on the map"
    taken, since_check, replans, walked_m = 0, 0, 0, 0.0
    allowed_m = DETOUR_FACTOR * navigator.path_length_m() + DETOUR_SLACK_M if detour else math.inf
    while taken < limit:
        here = pose()
        action = navigator.next_action(here)
        if action is None:
            if navigator.has_plan:
                return True, "arrived"
            replans += 1
            if replans > MAX_OFF_PLAN_REPLANS or not navigator.plan(navgrid(), here, goals, final_yaw, final_horizon):
                return False, "no path on the map"
            continue
        obs = step(action)
        taken += 1
        if obs.last_action_success:
            walked_m += math.hypot(obs.pose.x - here.x, obs.pose.z - here.z)
        since_check += 1
        if not obs.last_action_success or since_check >= REPLAN_EVERY:
            since_check = 0
            fresh = navgrid()
            if (not obs.last_action_success or navigator.replan_needed(fresh)) and not navigator.plan(
                fresh, obs.pose, goals, final_yaw, final_horizon
            ):
                return False, "the way is blocked"
            way_m = walked_m + navigator.path_length_m()
            if way_m > allowed_m:
                return False, f"the way round grew to {way_m:.1f} m (more than {allowed_m:.1f} m allowed)"
    return False, f"gave up after {limit} steps"


__all__ = [
    "DETOUR_FACTOR",
    "DETOUR_SLACK_M",
    "MAX_OFF_PLAN_REPLANS",
    "REPLAN_EVERY",
    "STEP",
    "TIGHT_PENALTY",
    "UNKNOWN_PENALTY",
    "NavGrid",
    "Navigator",
    "astar",
    "horizon_actions",
    "look_around_actions",
    "path_cost_field",
    "path_to_actions",
    "walk_plan",
]
