"""NavGrid, A*, path_to_actions, Navigator and look_around_actions.

A* is checked against brute force (BFS for unit costs, a plain Dijkstra for
the unknown penalty) on many random lattices; actions are checked by
replaying them on a tiny pose simulator that moves exactly like the house
simulator (0.25 m steps, 90° turns, 30° looks).
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from collections import deque
from types import SimpleNamespace

import numpy as np
import pytest

from eif_agent.envs.base import Pose
from eif_agent.errors import InvalidArgumentError
from eif_agent.mapping.grid import MapGrid
from eif_agent.mapping.navigation import (
    STEP,
    TIGHT_PENALTY,
    NavGrid,
    Navigator,
    astar,
    horizon_actions,
    look_around_actions,
    path_cost_field,
    path_to_actions,
    walk_plan,
)

DIRS = ((1, 0), (0, 1), (-1, 0), (0, -1))  # (di, dj) for yaw 0, 90, 180, 270


# ------------------------------------------------------------------ helpers
def lattice(rows: list[str], origin: tuple[float, float] = (0.0, 0.0)) -> NavGrid:
    """'.' free, '#' blocked, '?' unknown-but-passable; first string is the *lowest* z row."""
    passable = np.array([[ch != "#" for ch in r] for r in rows])
    known = np.array([[ch == "." for ch in r] for r in rows])
    return NavGrid.from_lattice(passable, known, origin)


def bfs_len(
    passable: np.ndarray, start: tuple[int, int], goals: set[tuple[int, int]]
) -> int | None:
    """Number of steps of the shortest 4-connected path, or None (brute force)."""
    nz, nx = passable.shape
    seen = {start: 0}
    queue = deque([start])
    while queue:
        u = queue.popleft()
        if u in goals:
            return seen[u]
        for di, dj in DIRS:
            v = (u[0] + di, u[1] + dj)
            if 0 <= v[0] < nz and 0 <= v[1] < nx and passable[v] and v not in seen:
                seen[v] = seen[u] + 1
                queue.append(v)
    return None


def dijkstra_cost(
    cost: np.ndarray, passable: np.ndarray, start: tuple[int, int], goal: tuple[int, int]
) -> float:
    nz, nx = passable.shape
    dist = {start: 0.0}
    pq = [(0.0, start)]
    while pq:
        d, u = heapq.heappop(pq)
        if u == goal:
            return d
        if d > dist[u]:
            continue
        for di, dj in DIRS:
            v = (u[0] + di, u[1] + dj)
            if (
                0 <= v[0] < nz
                and 0 <= v[1] < nx
                and passable[v]
                and d + cost[v] < dist.get(v, math.inf)
            ):
                dist[v] = d + cost[v]
                heapq.heappush(pq, (dist[v], v))
    return math.inf


def check_path(ng: NavGrid, path: list[tuple[float, float]], start: tuple[float, float]) -> None:
    assert path[0] == start
    for k, (a, b) in enumerate(itertools.pairwise(path)):
        assert abs(a[0] - b[0]) + abs(a[1] - b[1]) == pytest.approx(STEP), (
            f"jump at {k}: {a} -> {b}"
        )
        assert ng.is_passable(*b), f"path enters blocked point {b}"


def simulate(
    actions: list[str], pose: Pose, blocked: set[tuple[float, float]] | None = None
) -> Pose:
    """Replay actions like the house simulator; a move into ``blocked`` fails (pose unchanged)."""
    for a in actions:
        pose = sim_step(pose, a, blocked or set())[0]
    return pose


def sim_step(pose: Pose, action: str, blocked: set[tuple[float, float]]) -> tuple[Pose, bool]:
    if action == "RotateRight":
        return Pose(pose.x, pose.z, (pose.yaw + 90) % 360, pose.horizon), True
    if action == "RotateLeft":
        return Pose(pose.x, pose.z, (pose.yaw - 90) % 360, pose.horizon), True
    if action in ("LookUp", "LookDown"):
        h = pose.horizon + (30 if action == "LookDown" else -30)
        assert -30 <= h <= 60, f"{action} beyond the horizon limits"
        return Pose(pose.x, pose.z, pose.yaw, h), True
    assert action == "MoveAhead", action
    fx, fz = round(math.sin(math.radians(pose.yaw))), round(math.cos(math.radians(pose.yaw)))
    nxt = (pose.x + fx * STEP, pose.z + fz * STEP)
    if nxt in blocked:
        return pose, False
    return Pose(nxt[0], nxt[1], pose.yaw, pose.horizon), True


def random_lattice(rng: np.random.Generator, nz: int, nx: int, density: float) -> np.ndarray:
    return rng.random((nz, nx)) > density


# ---------------------------------------------------------------- A* vs brute force
def test_astar_matches_bfs_on_random_lattices() -> None:
    rng = np.random.default_rng(7)
    checked = unreachable = 0
    for trial in range(300):
        nz, nx = rng.integers(3, 16, size=2)
        free = random_lattice(rng, nz, nx, rng.uniform(0.0, 0.45))
        ng = NavGrid.from_lattice(free)
        cells = np.argwhere(free)
        if len(cells) < 2:
            continue
        s, g = (tuple(int(v) for v in cells[k]) for k in rng.choice(len(cells), 2, replace=False))
        path = astar(ng, ng.point(*s), ng.point(*g))
        expected = bfs_len(free, s, {g})
        if expected is None:
            assert path == [], f"trial {trial}: found a path BFS says does not exist"
            unreachable += 1
            continue
        assert len(path) - 1 == expected, f"trial {trial}: A* {len(path) - 1} steps, BFS {expected}"
        check_path(ng, path, ng.point(*s))
        assert path[-1] == ng.point(*g)
        checked += 1
    assert checked > 150 and unreachable > 10  # both branches really exercised


def test_astar_with_unknown_penalty_is_optimal_and_prefers_known_floor() -> None:
    rng = np.random.default_rng(11)
    for _ in range(150):
        nz, nx = rng.integers(4, 14, size=2)
        free = random_lattice(rng, nz, nx, 0.25)
        known = free & (rng.random((nz, nx)) > 0.5)
        ng = NavGrid.from_lattice(free, known)
        cells = np.argwhere(free)
        if len(cells) < 2:
            continue
        s, g = (tuple(int(v) for v in cells[k]) for k in rng.choice(len(cells), 2, replace=False))
        path = astar(ng, ng.point(*s), ng.point(*g), unknown_penalty=0.5)
        best = dijkstra_cost(ng.step_cost(0.5), free, s, g)
        if not math.isfinite(best):
            assert path == []
            continue
        got = sum(ng.step_cost(0.5)[ng.index(*p)] for p in path[1:])
        assert got == pytest.approx(best)
    # two unknown points cost 2 * penalty extra; a detour over known floor costs 2 steps
    ng = lattice(["....", ".??.", "...."])
    detour = astar(ng, (0.0, 0.25), (0.75, 0.25), unknown_penalty=1.5)
    assert all(ng.known_free[ng.index(*p)] for p in detour) and len(detour) - 1 == 5
    straight = astar(ng, (0.0, 0.25), (0.75, 0.25))  # default penalty 0.1: not worth 2 steps
    assert len(straight) - 1 == 3


def test_goal_set_reaches_the_nearest_goal() -> None:
    rng = np.random.default_rng(3)
    for _ in range(100):
        free = random_lattice(rng, 12, 12, 0.3)
        ng = NavGrid.from_lattice(free)
        cells = [tuple(int(v) for v in c) for c in np.argwhere(free)]
        if len(cells) < 6:
            continue
        picks = rng.choice(len(cells), 6, replace=False)
        s, goals = cells[picks[0]], {cells[k] for k in picks[1:]}
        path = astar(ng, ng.point(*s), [ng.point(*g) for g in sorted(goals)])
        expected = bfs_len(free, s, goals)
        if expected is None:
            assert path == []
        else:
            assert len(path) - 1 == expected and ng.index(*path[-1]) in goals


def test_astar_edge_cases() -> None:
    ng = lattice([".#..", ".#..", ".#.."])
    assert astar(ng, (0.0, 0.0), (0.75, 0.5)) == []  # wall in between
    assert astar(ng, (0.0, 0.0), (0.0, 0.0)) == [(0.0, 0.0)]
    assert astar(ng, (0.0, 0.0), (0.25, 0.25)) == []  # blocked goal
    assert astar(ng, (9.0, 9.0), (0.0, 0.0)) == []  # start off the lattice
    assert astar(ng, (0.0, 0.0), []) == []
    # a start the map thinks is blocked is still left
    blocked_start = lattice(["#..", "..."])
    assert astar(blocked_start, (0.0, 0.0), (0.5, 0.0)) == [(0.0, 0.0), (0.25, 0.0), (0.5, 0.0)]
    # goals off the lattice grid snap to the nearest point
    assert astar(ng, (0.0, 0.0), (0.02, 0.48))[-1] == (0.0, 0.5)


def test_astar_is_deterministic() -> None:
    ng = lattice(["......", "......", "......", "......"])
    first = astar(ng, (0.0, 0.0), (1.25, 0.75))
    for _ in range(5):
        assert astar(ng, (0.0, 0.0), (1.25, 0.75)) == first
    assert astar(ng, (0.0, 0.0), [(1.25, 0.75), (0.0, 0.75)]) == astar(
        ng, (0.0, 0.0), [(0.0, 0.75), (1.25, 0.75)]
    )


def test_path_cost_field_agrees_with_astar() -> None:
    rng = np.random.default_rng(5)
    free = random_lattice(rng, 15, 15, 0.3)
    ng = NavGrid.from_lattice(free)
    s = tuple(int(v) for v in np.argwhere(free)[0])
    field = path_cost_field(ng, ng.point(*s))
    for g in map(tuple, np.argwhere(free)[::7]):
        path = astar(ng, ng.point(*s), ng.point(*g))
        assert (len(path) - 1 if path else math.inf) == field[g]


# ------------------------------------------------------------------- NavGrid from a map
def room_map(size: float = 4.0, res: float = 0.05) -> tuple[MapGrid, np.ndarray, np.ndarray]:
    """A ``size`` m square room with 0.1 m walls, fully explored, lower corner at (0, 0)."""
    n = int(round(size / res))
    grid = MapGrid(0.0, 0.0, n, n, res)
    occ = np.zeros(grid.shape, dtype=bool)
    w = 2  # cells
    occ[:w, :] = occ[-w:, :] = occ[:, :w] = occ[:, -w:] = True
    return grid, occ, np.ones(grid.shape, dtype=bool)


def test_inflation_blocks_points_near_walls() -> None:
    grid, occ, exp = room_map()
    ng = NavGrid.from_map(occ, exp, grid, agent_radius=0.2, inflation=0.05)
    # the wall's inner face is at 0.1 m: 0.25 m lattice points are 0.15 from it, 0.5 m points 0.4
    assert not ng.is_passable(0.25, 2.0) and not ng.is_passable(3.75, 2.0)
    assert ng.is_passable(0.5, 2.0) and ng.is_passable(3.5, 2.0)
    assert ng.clearance[ng.index(0.5, 2.0)] == pytest.approx(0.4)
    # no inflation, a bigger agent: the margin follows agent_radius + inflation
    assert not NavGrid.from_map(occ, exp, grid, agent_radius=0.45, inflation=0.0).is_passable(
        0.5, 2.0
    )
    # a pillar: points within radius + inflation of its square are blocked, both sides alike
    occ2 = occ.copy()
    r, c = grid.to_cell(2.0, 2.0)
    occ2[r - 2 : r + 2, c - 2 : c + 2] = True  # 0.2 m square centred at (2, 2)
    ng2 = NavGrid.from_map(occ2, exp, grid)
    for dx, dz in ((0.25, 0.0), (-0.25, 0.0), (0.0, 0.25), (0.0, -0.25), (0.25, 0.25)):
        assert not ng2.is_passable(2.0 + dx, 2.0 + dz)  # 0.15 m (0.21 diagonal) from the square
    for dx, dz in ((0.5, 0.0), (-0.5, 0.0), (0.0, 0.5), (0.0, -0.5)):
        assert ng2.is_passable(2.0 + dx, 2.0 + dz)  # 0.4 m from it
    # tight: inside the margin but within one map cell of fitting (0.15 m >= 0.2 - 0.05)
    assert ng2.tight[ng2.index(2.25, 2.0)] and ng2.tight[ng2.index(2.25, 2.25)]
    occ3 = occ.copy()
    occ3[r - 3 : r + 3, c - 3 : c + 3] = True  # 0.3 m square: (2.25, 2) is 0.1 m away, too close
    ng3 = NavGrid.from_map(occ3, exp, grid)
    assert not ng3.tight[ng3.index(2.25, 2.0)] and not ng3.passable[ng3.index(2.25, 2.0)]


def test_tight_points_are_crossed_only_when_allowed() -> None:
    grid, occ, exp = room_map()
    # a partition at z = 2 with a 0.4 m gap centred on x = 2: the agent fits, the margin does not
    r, _ = grid.to_cell(0.0, 2.0)
    occ[r - 1 : r + 1, :] = True
    _, ca = grid.to_cell(1.8, 0.0)
    _, cb = grid.to_cell(2.2, 0.0)
    occ[r - 1 : r + 1, ca:cb] = False
    ng = NavGrid.from_map(occ, exp, grid)
    assert astar(ng, (2.0, 1.0), (2.0, 3.0)) == []
    path = astar(ng, (2.0, 1.0), (2.0, 3.0), tight_penalty=3.0)
    assert path and path[-1] == (2.0, 3.0) and ng.tight[ng.index(2.0, 2.0)]


def test_a_step_through_a_seen_wall_face_is_cut_even_when_both_points_have_clearance() -> None:
    """Behind a wall's seen face the next point is as far from it as the point in front: only the
    step's line tells them apart (hard_dev 43 slid along such walls, colliding again and again)."""
    grid, occ, exp = room_map()
    r, _ = grid.to_cell(0.0, 1.86)
    occ[r, :] = True  # a one-cell face at z = 1.85-1.90 across the room
    exp[:r, :] = False  # what lies behind it was never seen
    ng = NavGrid.from_map(occ, exp, grid, agent_radius=0.15, inflation=0.05)
    for x in (1.0, 2.0, 3.0):
        ia, ib = ng.index(x, 2.0), ng.index(x, 1.75)
        assert ng.walkable(TIGHT_PENALTY)[ia] and ng.walkable(TIGHT_PENALTY)[ib]  # both points: tight
        assert not ng.edge_ok[ia[0], ia[1], 2] and not ng.edge_ok[ib[0], ib[1], 0]  # the step: cut
        assert ng.edge_ok[ia[0], ia[1], 1] and ng.edge_ok[ia[0], ia[1], 0]  # along it and away: fine
    assert astar(ng, (2.0, 2.5), (2.0, 1.5), tight_penalty=TIGHT_PENALTY) == []
    # a gap in the face: the step through the gap stays open, and the path takes it
    _, ca = grid.to_cell(2.9, 0.0)
    _, cb = grid.to_cell(3.1, 0.0)
    occ[r, ca:cb] = False
    ng = NavGrid.from_map(occ, exp, grid, agent_radius=0.15, inflation=0.05)
    path = astar(ng, (2.0, 2.5), (2.0, 1.5), tight_penalty=TIGHT_PENALTY)
    assert ((3.0, 2.0), (3.0, 1.75)) in set(itertools.pairwise(path))
    # an obstacle beside the line (one side only) does not cut it
    occ2 = np.zeros_like(occ)
    r2, c2 = grid.to_cell(2.01, 2.6)  # the cell just east of the line x = 2.0
    occ2[r2, c2] = True
    ng2 = NavGrid.from_map(occ2, np.ones_like(exp), grid, agent_radius=0.05, inflation=0.0)
    i, j = ng2.index(2.0, 2.5)
    assert ng2.edge_ok[i, j, 0]
    occ2[r2, c2 - 1] = True  # and the cell west of it: now it lies across
    ng2 = NavGrid.from_map(occ2, np.ones_like(exp), grid, agent_radius=0.05, inflation=0.0)
    assert not ng2.edge_ok[i, j, 0] and not ng2.edge_ok[i + 1, j, 2]


def test_frontier_at_the_end_of_a_narrow_passage_is_reachable() -> None:
    """A frontier whose only lattice points sit inside the safety margin is still a place to walk to:
    the Navigator crosses tight points, so the frontier list must not call it unreachable."""
    from eif_agent.mapping.explore import cheapest_cost, frontier_goal_points
    from eif_agent.mapping.frontiers import Frontier

    grid, occ, exp = room_map()
    r, _ = grid.to_cell(0.0, 2.0)
    occ[r - 1 : r + 1, :] = True
    _, ca = grid.to_cell(1.8, 0.0)
    _, cb = grid.to_cell(2.2, 0.0)
    occ[r - 1 : r + 1, ca:cb] = False  # the 0.4 m gap of the test above
    ng = NavGrid.from_map(occ, exp, grid)
    cells = np.array([grid.to_cell(2.0, 2.0)], dtype=np.int64)
    gap = Frontier(id=0, label="A", centroid_xz=(2.0, 2.0), centroid_cell=tuple(cells[0]), cells=cells, size=1)
    assert len(frontier_goal_points(grid, ng, gap, tight_penalty=None)) == 0
    goals = frontier_goal_points(grid, ng, gap)  # the Navigator's default penalty
    assert [tuple(p) for p in goals] == [(2.0, 2.0)]
    assert cheapest_cost(ng, path_cost_field(ng, (2.0, 1.0)), goals) is None
    steps = cheapest_cost(ng, path_cost_field(ng, (2.0, 1.0), tight_penalty=3.0), goals)
    assert steps is not None and steps >= 4  # 4 steps of 0.25 m, plus the penalty


def test_optimistic_and_pessimistic_unknown() -> None:
    grid, occ, exp = room_map()
    exp[:, grid.cols // 2 :] = False  # east half never seen
    occ[:, grid.cols // 2 :] &= False
    opt = NavGrid.from_map(occ, exp, grid, unknown="optimistic")
    pes = NavGrid.from_map(occ, exp, grid, unknown="pessimistic")
    assert opt.is_passable(3.0, 2.0) and not pes.is_passable(3.0, 2.0)
    assert not opt.known_free[opt.index(3.0, 2.0)] and opt.known_free[opt.index(1.0, 2.0)]
    assert (pes.passable == pes.known_free).all()
    assert astar(opt, (1.0, 2.0), (3.0, 2.0)) and astar(pes, (1.0, 2.0), (3.0, 2.0)) == []
    # unseen obstacles are never invented, seen ones always count
    assert not opt.is_passable(0.25, 2.0)


def test_navgrid_cost_follows_what_was_seen() -> None:
    """The crop to the explored box changes nothing, and a big mostly-unseen map stays cheap."""
    grid = MapGrid.around(0.0, 0.0, 32.0, 0.05)
    occ = np.zeros(grid.shape, dtype=bool)
    exp = np.zeros(grid.shape, dtype=bool)
    r0, c0 = grid.to_cell(-2.0, -2.0)
    r1, c1 = grid.to_cell(2.0, 2.0)
    exp[r0:r1, c0:c1] = True
    occ[r0 : r0 + 2, c0:c1] = True
    occ[r0:r1, c0 : c0 + 2] = True
    ng = NavGrid.from_map(occ, exp, grid)
    # reference: the distance from each lattice point to the nearest occupied square, over the whole map
    rows, cols = np.nonzero(occ)
    cx = grid.x0 + cols * grid.resolution
    cz = grid.z0 + rows * grid.resolution
    pts = ng.points()
    near = pts[(np.abs(pts[:, 0]) <= 3.0) & (np.abs(pts[:, 1]) <= 3.0)]
    for x, z in near:
        dx = np.maximum(np.maximum(cx - x, 0.0), x - (cx + grid.resolution))
        dz = np.maximum(np.maximum(cz - z, 0.0), z - (cz + grid.resolution))
        truth = float(np.hypot(dx, dz).min())
        got = float(ng.clearance[ng.index(x, z)])
        if truth < 0.4:
            assert got == pytest.approx(truth), (x, z)
        else:
            assert got >= 0.25, (x, z)  # far from everything: same free/blocked verdict
    t = time.perf_counter()
    NavGrid.from_map(occ, exp, grid)
    assert time.perf_counter() - t < 0.1


def test_navgrid_validates_inputs() -> None:
    grid, occ, exp = room_map()
    with pytest.raises(InvalidArgumentError):
        NavGrid.from_map(occ[:-1], exp, grid)
    with pytest.raises(InvalidArgumentError):
        NavGrid.from_map(occ, exp, grid, unknown="maybe")  # type: ignore[arg-type]


def test_lattice_points_are_exact_multiples_of_the_step() -> None:
    grid = MapGrid.around(1.25, -3.5, 8.0, 0.05)
    ng = NavGrid.from_map(np.zeros(grid.shape, bool), np.ones(grid.shape, bool), grid)
    pts = ng.points()
    assert np.allclose(pts / STEP, np.round(pts / STEP))
    assert pts[:, 0].min() >= grid.x0 and pts[:, 1].min() >= grid.z0
    assert ng.point(*ng.index(1.25, -3.5)) == (1.25, -3.5)


# ------------------------------------------------------------------ actions
def test_path_to_actions_round_trip() -> None:
    rng = np.random.default_rng(2)
    for _ in range(100):
        free = random_lattice(rng, 10, 10, 0.25)
        ng = NavGrid.from_lattice(free, origin=(-1.0, 2.0))
        cells = np.argwhere(free)
        s, g = (tuple(int(v) for v in cells[k]) for k in rng.choice(len(cells), 2, replace=False))
        path = astar(ng, ng.point(*s), ng.point(*g))
        if not path:
            continue
        yaw0 = float(rng.choice([0.0, 90.0, 180.0, 270.0]))
        end = float(rng.choice([0.0, 90.0, 180.0, 270.0]))
        actions = path_to_actions(path, yaw0, end)
        pose = simulate(actions, Pose(*path[0], yaw0, 0.0))
        assert (pose.x, pose.z, pose.yaw) == (*path[-1], end)
        assert actions.count("MoveAhead") == len(path) - 1
        # never three turns in a row (the shorter turn is always taken)
        text = " ".join(actions)
        assert (
            "RotateLeft RotateLeft" not in text
            and "RotateRight RotateRight RotateRight" not in text
        )


def test_path_to_actions_takes_the_shorter_turn_and_validates() -> None:
    assert path_to_actions([(0.0, 0.0), (-0.25, 0.0)], 0.0) == ["RotateLeft", "MoveAhead"]
    assert path_to_actions([(0.0, 0.0), (0.25, 0.0)], 0.0) == ["RotateRight", "MoveAhead"]
    assert path_to_actions([(0.0, 0.0), (0.0, -0.25)], 0.0) == [
        "RotateRight",
        "RotateRight",
        "MoveAhead",
    ]
    assert path_to_actions([(0.0, 0.0)], 90.0, 0.0) == ["RotateLeft"]
    assert path_to_actions([(0.0, 0.0)], 90.0) == []
    with pytest.raises(InvalidArgumentError):
        path_to_actions([(0.0, 0.0), (0.5, 0.0)], 0.0)
    with pytest.raises(InvalidArgumentError):
        path_to_actions([(0.0, 0.0)], 45.0)
    assert horizon_actions(0.0, 60.0) == ["LookDown", "LookDown"]
    assert horizon_actions(30.0, -30.0) == ["LookUp", "LookUp"]
    with pytest.raises(InvalidArgumentError):
        horizon_actions(0.0, 90.0)


# ----------------------------------------------------------------- Navigator
def drive(
    nav: Navigator, pose: Pose, truth_blocked: set[tuple[float, float]], limit: int = 200
) -> tuple[Pose, int]:
    """Run the navigator against a world with obstacles the map does not know."""
    collisions = 0
    for _ in range(limit):
        action = nav.next_action(pose)
        if action is None:
            return pose, collisions
        pose, ok = sim_step(pose, action, truth_blocked)
        if not ok:
            collisions += 1
            if not nav.on_collision(pose, action):
                return pose, collisions
    raise AssertionError("navigator did not finish")


def test_navigator_replans_after_a_collision() -> None:
    ng = lattice(["......", "......", "......", "......", "......"])
    nav = Navigator()
    start = Pose(0.0, 0.0, 0.0, 0.0)
    assert nav.plan(ng, start, (0.0, 1.0), final_yaw=90.0, final_horizon=30.0)
    # the straight line up x = 0 is blocked at z = 0.5 by something the map has not seen
    hidden = {(0.0, 0.5)}
    pose, collisions = drive(nav, start, hidden)
    assert collisions == 1
    assert (pose.x, pose.z, pose.yaw, pose.horizon) == (0.0, 1.0, 90.0, 30.0)
    assert (0.0, 0.5) in nav.blocked_points
    # the memory survives a fresh map: the new plan avoids the blocked point too
    assert nav.plan(ng, start, (0.0, 1.0))
    assert (0.0, 0.5) not in nav.path


def test_navigator_reports_when_no_path_is_left() -> None:
    ng = lattice(["...", "###"])
    nav = Navigator()
    start = Pose(0.0, 0.0, 90.0, 0.0)
    assert nav.plan(ng, start, (0.5, 0.0))
    pose, _ = drive(nav, start, {(0.25, 0.0)})
    assert not nav.has_plan and (pose.x, pose.z) == (0.0, 0.0)


def test_replan_needed_only_when_the_path_is_hit() -> None:
    ng = lattice(["......", "......", "......"])
    nav = Navigator()
    nav.plan(ng, Pose(0.0, 0.0, 90.0), (1.25, 0.0))
    assert not nav.replan_needed(ng)
    elsewhere = ng.copy()
    elsewhere.block_point(1.25, 0.5)
    assert not nav.replan_needed(elsewhere)
    on_path = ng.copy()
    on_path.block_point(*nav.path[3])
    assert nav.replan_needed(on_path)
    assert nav.update(on_path, Pose(0.0, 0.0, 90.0)) and nav.path[3] != (0.75, 0.0)
    # the agent's own (possibly misjudged) point is no reason to re-plan
    here = ng.copy()
    here.block_point(0.0, 0.0)
    nav.plan(ng, Pose(0.0, 0.0, 90.0), (1.25, 0.0))
    assert not nav.replan_needed(here)


def test_navigator_follows_the_pose_not_a_counter() -> None:
    ng = lattice(["....", "....", "...."])
    nav = Navigator()
    pose = Pose(0.0, 0.0, 0.0)
    nav.plan(ng, pose, (0.75, 0.5))
    a = nav.next_action(pose)
    assert nav.next_action(pose) == a  # asking twice changes nothing
    actions = nav.actions(pose)
    assert simulate(actions, pose).x == 0.75
    # teleported off the plan: no action, plan dropped
    assert nav.next_action(Pose(0.75, 0.0, 0.0)) is None and not nav.has_plan


def test_navigator_on_collision_validates_the_action() -> None:
    nav = Navigator()
    with pytest.raises(InvalidArgumentError):
        nav.on_collision(Pose(0.0, 0.0), "RotateLeft")


# ------------------------------------------------------------- look around
@pytest.mark.parametrize("horizons", [(30.0, 0.0), (60.0, 30.0, 0.0), (0.0,), (-30.0, 30.0)])
def test_look_around_covers_four_yaws_per_horizon_and_returns(horizons: tuple[float, ...]) -> None:
    start = Pose(1.0, 1.0, 270.0, 0.0)
    actions = look_around_actions(horizons)
    pose, seen = start, set()
    for a in actions:
        pose = sim_step(pose, a, set())[0]
        seen.add((pose.yaw, pose.horizon))
    for h in horizons:
        assert {(y, h) for y in (0.0, 90.0, 180.0, 270.0)} <= seen
    assert (pose.x, pose.z, pose.yaw, pose.horizon) == (1.0, 1.0, 270.0, 0.0)
    assert actions.count("RotateRight") == 4 * len(horizons) and "RotateLeft" not in actions


def test_default_scan_and_receptacle_sweep() -> None:
    assert (
        look_around_actions()
        == ["LookDown"] + ["RotateRight"] * 4 + ["LookUp"] + ["RotateRight"] * 4
    )
    sweep = look_around_actions((60.0, 30.0, 0.0), start_horizon=30.0, turns=0)
    assert sweep == ["LookDown", "LookUp", "LookUp"]
    assert simulate(sweep, Pose(0.0, 0.0, 0.0, 30.0)).horizon == 0.0
    with pytest.raises(InvalidArgumentError):
        look_around_actions((45.0,))


# ----------------------------------------------------------------- timings
def house_sized_map() -> tuple[MapGrid, np.ndarray]:
    """640 x 640 cells (32 m at 5 cm): rooms of 4 m with 0.1 m walls and 1 m doors, plus furniture."""
    grid = MapGrid(-16.0, -16.0, 640, 640, 0.05)
    occ = np.zeros(grid.shape, dtype=bool)
    rng = np.random.default_rng(0)
    for k in range(0, 640, 80):
        occ[k : k + 2, :] = True
        occ[:, k : k + 2] = True
    for k in range(0, 640, 80):
        for m in range(0, 640, 80):
            occ[k + 30 : k + 50, m : m + 2] = False  # doors
            occ[k : k + 2, m + 30 : m + 50] = False
            for _ in range(2):
                r, c = rng.integers(10, 60, size=2)
                occ[k + r : k + r + 12, m + c : m + c + 16] = True
    return grid, occ


def test_astar_and_navgrid_are_fast_on_a_house_sized_map() -> None:
    grid, occ = house_sized_map()
    exp = np.ones(grid.shape, dtype=bool)
    NavGrid.from_map(occ, exp, grid)  # warm
    t = time.perf_counter()
    ng = NavGrid.from_map(occ, exp, grid)
    build = time.perf_counter() - t
    free = ng.points(ng.passable)

    def nearest(x: float, z: float) -> tuple[float, float]:
        k = int(np.argmin(np.abs(free[:, 0] - x) + np.abs(free[:, 1] - z)))
        return float(free[k, 0]), float(free[k, 1])

    astar(ng, nearest(-15.0, -15.0), nearest(15.0, 15.0))  # compile / load the cache
    times = []
    for a, b in [
        ((-15.0, -15.0), (15.0, 15.0)),
        ((-15.0, 15.0), (15.0, -15.0)),
        ((0.0, 0.0), (14.0, -13.0)),
    ]:
        start, goal = nearest(*a), nearest(*b)
        t = time.perf_counter()
        path = astar(ng, start, goal)
        times.append(time.perf_counter() - t)
        assert path and len(path) - 1 >= (abs(goal[0] - start[0]) + abs(goal[1] - start[1])) / STEP
    print(
        f"\nNavGrid.from_map 640x640: {1000 * build:.1f} ms; A* corner to corner: {[round(1000 * x, 2) for x in times]} ms"
    )
    assert build < 0.5
    assert max(times) < 0.05


def python_astar(ng: NavGrid, s: tuple[int, int], g: tuple[int, int], penalty: float = 0.1) -> int:
    """The same A* in pure Python (heapq), for the timing comparison; returns the path's point count."""
    nz, nx = ng.shape
    cost = ng.step_cost(penalty)
    free = ng.passable.copy()
    free[s] = True

    def h(i: int, j: int) -> int:
        return abs(i - g[0]) + abs(j - g[1])

    dist = {s: 0.0}
    parent: dict[tuple[int, int], tuple[int, int] | None] = {s: None}
    pq = [(float(h(*s)), h(*s), 0, s)]
    closed: set[tuple[int, int]] = set()
    seq = 1
    while pq:
        _, _, _, u = heapq.heappop(pq)
        if u in closed:
            continue
        closed.add(u)
        if u == g:
            n = 1
            while parent[u] is not None:
                u = parent[u]  # type: ignore[assignment]
                n += 1
            return n
        for di, dj in DIRS:
            v = (u[0] + di, u[1] + dj)
            if 0 <= v[0] < nz and 0 <= v[1] < nx and free[v] and v not in closed:
                nd = dist[u] + cost[v]
                if nd < dist.get(v, math.inf):
                    dist[v] = nd
                    parent[v] = u
                    heapq.heappush(pq, (nd + h(*v), h(*v), seq, v))
                    seq += 1
    return 0


def csgraph_path(ng: NavGrid, s: tuple[int, int], g: tuple[int, int], penalty: float = 0.1) -> int:
    """scipy.sparse.csgraph Dijkstra, graph rebuilt per call (the lattice changes with every map update)."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    nz, nx = ng.shape
    cost = ng.step_cost(penalty).ravel()
    free = ng.passable.copy()
    free[s] = True
    free = free.ravel()
    idx = np.arange(nz * nx).reshape(nz, nx)
    src, dst = [], []
    for a, b in ((idx[:-1, :], idx[1:, :]), (idx[:, :-1], idx[:, 1:])):
        a, b = a.ravel(), b.ravel()
        m = free[a] & free[b]
        src += [a[m], b[m]]
        dst += [b[m], a[m]]
    r, c = np.concatenate(src), np.concatenate(dst)
    graph = csr_matrix((cost[c], (r, c)), shape=(nz * nx, nz * nx))
    d, pred = dijkstra(graph, indices=s[0] * nx + s[1], return_predecessors=True)
    k = g[0] * nx + g[1]
    if not np.isfinite(d[k]):
        return 0
    n = 1
    while pred[k] >= 0:
        k = pred[k]
        n += 1
    return n


@pytest.mark.slow
def test_astar_backends_timing() -> None:
    """numba A* vs the same A* in pure Python vs scipy csgraph, on the 640 x 640 map (printed)."""
    grid, occ = house_sized_map()
    ng = NavGrid.from_map(occ, np.ones(grid.shape, dtype=bool), grid)
    free = np.argwhere(ng.passable)
    rng = np.random.default_rng(1)
    pairs = [
        (tuple(free[rng.integers(len(free))]), tuple(free[rng.integers(len(free))]))
        for _ in range(100)
    ]
    astar(ng, ng.point(*pairs[0][0]), ng.point(*pairs[0][1]))
    times: dict[str, list[float]] = {"numba": [], "python": [], "csgraph": []}
    for s, g in pairs:
        t = time.perf_counter()
        n = len(astar(ng, ng.point(*s), ng.point(*g)))
        times["numba"].append(time.perf_counter() - t)
        t = time.perf_counter()
        assert python_astar(ng, s, g) == n
        times["python"].append(time.perf_counter() - t)
        t = time.perf_counter()
        assert csgraph_path(ng, s, g) == n
        times["csgraph"].append(time.perf_counter() - t)
    print()
    for name, ts in times.items():
        ms = 1000 * np.asarray(ts)
        print(
            f"{name:8s} median {np.median(ms):.2f} ms, p90 {np.quantile(ms, 0.9):.2f} ms, max {ms.max():.2f} ms"
        )
    assert np.median(times["numba"]) < np.median(times["python"])
    assert np.median(times["numba"]) < np.median(times["csgraph"])


def test_points_the_agent_stood_on_stay_open() -> None:
    """A map that closes the way back behind the agent must not shut it in (short_dev 40)."""
    free = np.ones((3, 5), dtype=bool)
    free[1, 1] = False  # the map now says the doorway point the agent walked through is blocked
    ng = NavGrid.from_lattice(free)
    nav = Navigator()
    assert not nav.apply_memory(ng).passable[1, 1]
    nav.on_moved(Pose(0.25, 0.25, 90.0, 0.0))
    opened = nav.apply_memory(ng)
    assert opened.passable[1, 1] and opened.known_free[1, 1] and not ng.passable[1, 1]  # a copy
    nav.on_collision(Pose(0.0, 0.25, 90.0, 0.0))  # a collision into it later blocks it again...
    assert not nav.apply_memory(ng).passable[1, 1]
    nav.on_moved(Pose(0.25, 0.25, 0.0, 0.0))  # ...until the agent stands there once more
    assert nav.apply_memory(ng).passable[1, 1] and (0.25, 0.25) not in nav.blocked_points


# ------------------------------------------------------------------ the walk loop
class LatticeWalker:
    """An agent on a lattice that moves like the house simulator; its map shows a wall once it has moved."""

    def __init__(self, unknown_rows: list[str], known_rows: list[str], reveal_after: int = 2) -> None:
        self.pose = Pose(0.0, 0.0, 0.0, 0.0)
        self.steps = 0
        self.unknown, self.known = lattice(unknown_rows), lattice(known_rows)
        self.blocked = {(j * STEP, i * STEP) for i, r in enumerate(known_rows) for j, ch in enumerate(r) if ch == "#"}
        self.reveal_after = reveal_after

    def step(self, action: str) -> SimpleNamespace:
        self.pose, ok = sim_step(self.pose, action, self.blocked)
        self.steps += 1
        return SimpleNamespace(pose=self.pose, last_action_success=ok)

    def navgrid(self) -> NavGrid:
        return self.unknown if self.steps < self.reveal_after else self.known


#: A goal 1.5 m straight ahead, behind a wall the first plan cannot see; the way round is 7 m.
_OPEN = ["." * 12] * 3 + ["?" * 11 + "."] + ["." * 12] * 3
_WALLED = ["." * 12] * 3 + ["#" * 11 + "."] + ["." * 12] * 3


def _walk(walker: LatticeWalker, goal: tuple[float, float], **kw) -> tuple[bool, str]:
    return walk_plan(Navigator(), [goal], step=walker.step, pose=lambda: walker.pose, navgrid=walker.navgrid, **kw)


def test_walk_plan_arrives_facing_the_final_yaw() -> None:
    w = LatticeWalker(_WALLED, _WALLED, reveal_after=0)
    ok, why = _walk(w, (2.75, 0.5), limit=100, final_yaw=180.0)
    assert (ok, why) == (True, "arrived")
    assert (w.pose.x, w.pose.z, w.pose.yaw) == (2.75, 0.5, 180.0)


def test_walk_plan_stops_at_its_step_limit_and_without_a_path() -> None:
    w = LatticeWalker(_WALLED, _WALLED, reveal_after=0)
    assert _walk(w, (2.75, 1.5), limit=3) == (False, "gave up after 3 steps") and w.steps == 3
    assert _walk(w, (9.0, 9.0), limit=3) == (False, "no path on the map")
    no_goal = walk_plan(Navigator(), [], step=w.step, pose=lambda: w.pose, navgrid=w.navgrid, limit=3)
    assert no_goal == (False, "no walkable point there")


def test_walk_plan_detour_stop_ends_a_walk_that_a_hidden_wall_sends_round() -> None:
    # Without the stop the walk goes the whole way round and arrives.
    w = LatticeWalker(_OPEN, _WALLED)
    assert _walk(w, (0.0, 1.5), limit=200) == (True, "arrived") and w.steps > 28
    # With it, the first check after the wall shows up ends the walk: 7 m round > 2 × 1.5 m + 3 m.
    w = LatticeWalker(_OPEN, _WALLED)
    ok, why = _walk(w, (0.0, 1.5), limit=200, detour=True)
    assert not ok and why.startswith("the way round grew to") and w.steps <= 8
