"""Where to stand, which way to face and how far to look down to interact with an object on the map.

An interaction in the simulator (as in AI2-THOR) needs the target *drawn in
the current frame* and within 1.5 m (horizontal distance from the agent to
the nearest point of the target's footprint). The paper's most frequent
failure is standing "too close to targets": in reach, but with the object
out of the frame or hidden behind the furniture it sits on. So a pose is
chosen here by checking, from the map alone, the geometry that decides
whether the object will show:

(a) distance: ``min_distance <= d <= reach - margin`` (the margin absorbs
    footprint error in the map);
(b) frustum: sample points on the target's box project into the image, with
    a margin, at one of the horizons −30/0/30/60 (the one that centres the
    target vertically is kept);
(c) not too close: a small target must fit in the frame entirely and fill
    at most ``max_fill`` of it; a large one (a counter, a bed) must have the
    centre of its near part in the frame;
(d) line of sight: the ray from the camera to each sample point is marched
    over the map; occupied cells block it, except the target's own footprint
    dilated by a cell and whatever it rests on (see :class:`Support`). With
    an obstacle height map the check is 3D: a cell blocks only if its top is
    above the ray there, which is what lets the agent see an apple behind a
    counter's front edge but not behind a wall.

Among the poses that pass, the score prefers 0.6–1.0 m, facing the target's
centre, known floor and a short walk from the current pose. Everything is
computed from the agent's map; the simulator's ground truth is never read.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from eif_agent.envs.base import Pose
from eif_agent.errors import InvalidArgumentError
from eif_agent.mapping.grid import MapGrid
from eif_agent.mapping.navigation import (
    STEP,
    TIGHT_PENALTY,
    NavGrid,
    Point,
    astar,
    horizon_actions,
    path_cost_field,
    path_to_actions,
)

Footprint = tuple[float, float, float, float]
HORIZONS = (30.0, 0.0, 60.0, -30.0)  #: tried in this order; ties go to the earlier one
PREFERRED_DISTANCE = (
    0.6,
    1.0,
)  #: metres: close enough for a margin, far enough to see the object whole


#: Metres from the target's footprint the nearest pose may be: nearer, a thing fills the frame or
#: sits under the camera.
MIN_POSE_DISTANCE_M = 0.3


@dataclass(frozen=True)
class Support:
    """What the target rests on or in, as the map knows it.

    ``opening`` is None when the target rests *on* it (a counter: its cells
    do not hide the target), ``"top"`` for an open-topped container (a bowl,
    a sink, a garbage can), or the yaw its open face looks towards (an
    opened fridge or cabinet: 0 = +z, 90 = +x, ...). With an opening and a
    ``y_range``, a sample point inside the container counts as seen only if
    the sight line enters the container through that face; this is what
    keeps the agent from choosing a pose beside a fridge whose door is open.
    """

    footprint: Footprint
    y_range: tuple[float, float] | None = None
    opening: float | str | None = None


@dataclass(frozen=True)
class InteractionPose:
    """A lattice pose to interact from. ``score`` is higher-is-better, 0 the ideal."""

    x: float
    z: float
    yaw: float
    horizon: float
    distance: float
    score: float
    known_free: bool = True
    visible_fraction: float = 1.0
    path_steps: float | None = None

    def pose(self) -> Pose:
        return Pose(self.x, self.z, self.yaw, self.horizon)


@dataclass(frozen=True)
class InteractionPlan:
    """An interaction pose and the actions that get there from the start pose."""

    pose: InteractionPose
    path: list[Point]
    actions: list[str]


def _footprint_distance(fp: Footprint, x: np.ndarray, z: np.ndarray) -> np.ndarray:
    x0, z0, x1, z1 = fp
    dx = np.maximum(np.maximum(x0 - x, 0.0), x - x1)
    dz = np.maximum(np.maximum(z0 - z, 0.0), z - z1)
    return np.hypot(dx, dz)


def _patches(fp: Footprint, ax: np.ndarray, az: np.ndarray, half: float) -> np.ndarray:
    """The part of the footprint near each agent point: (P, 4) boxes (x0, z0, x1, z1).

    A counter 3 m long cannot fit in a 90° frame from 1 m; what the agent
    needs to see is the part it will interact with, the footprint within
    ``half`` of its nearest point.
    """
    x0, z0, x1, z1 = fp
    nx = np.clip(ax, x0, x1)
    nz = np.clip(az, z0, z1)
    return np.stack(
        [
            np.maximum(x0, nx - half),
            np.maximum(z0, nz - half),
            np.minimum(x1, nx + half),
            np.minimum(z1, nz + half),
        ],
        axis=1,
    )


def _samples(patch: np.ndarray, y0: float, y1: float) -> np.ndarray:
    """3 x 3 x 3 points on each patch box (corners, edge midpoints, centres): (P, 27, 3)."""
    f = np.array([0.0, 0.5, 1.0])
    fx, fy, fz = np.meshgrid(f, f, f, indexing="ij")
    fx, fy, fz = fx.ravel(), fy.ravel(), fz.ravel()
    xs = patch[:, None, 0] + fx[None] * (patch[:, None, 2] - patch[:, None, 0])
    zs = patch[:, None, 1] + fz[None] * (patch[:, None, 3] - patch[:, None, 1])
    ys = np.broadcast_to(y0 + fy * (y1 - y0), xs.shape)
    return np.stack([xs, ys, zs], axis=-1)


def _footprint_mask(grid: MapGrid, fp: Footprint, dilate: int) -> np.ndarray:
    """Cells touched by a footprint, dilated by ``dilate`` cells."""
    mask = np.zeros(grid.shape, dtype=bool)
    r0, c0 = grid.to_cell(fp[0], fp[1])
    r1, c1 = grid.to_cell(fp[2], fp[3])
    ra, rb = max(int(r0) - dilate, 0), min(int(r1) + dilate + 1, grid.rows)
    ca, cb = max(int(c0) - dilate, 0), min(int(c1) + dilate + 1, grid.cols)
    if ra < rb and ca < cb:
        mask[ra:rb, ca:cb] = True
    return mask


def _line_of_sight(
    cam: np.ndarray,
    pts: np.ndarray,
    blocker: np.ndarray,
    target: np.ndarray,
    height: np.ndarray | None,
    grid: MapGrid,
    final_run: float = 0.0,
    tol: float = 0.02,
    surface: np.ndarray | None = None,
) -> np.ndarray:
    """Whether each sight line (camera (P, 3) -> points (P, S, 3)) is clear of blocking cells.

    Marched at half a cell. A sample blocks when its cell is in ``blocker``
    and (with heights) the obstacle top there is above the ray. Without
    heights, ``final_run`` metres of blocking cells are forgiven if they
    come right before the target (``target`` cells) with nothing in between:
    that is the counter in front of a small object standing on it, while a
    wall with free floor behind it still blocks.

    With heights, a cell blocks when its top is above the ray less ``tol``
    (a margin for height noise). ``surface`` cells (what the target rests
    on) block only when their top is above the ray *plus* ``tol``: the ray to
    a thing lying on a shelf at eye height skims that shelf, and with the
    margin the shelf itself would hide everything on it.
    """
    d = pts - cam[:, None, :]
    length = np.hypot(d[..., 0], d[..., 2])
    ds = 0.5 * grid.resolution
    n = int(max(2, math.ceil(float(length.max(initial=0.0)) / ds)))
    t = (np.arange(1, n + 1) / n)[None, None, :]  # (1, 1, n)
    x = cam[:, None, None, 0] + t * d[..., None, 0]
    y = cam[:, None, None, 1] + t * d[..., None, 1]
    z = cam[:, None, None, 2] + t * d[..., None, 2]
    r, c = grid.to_cell(x, z)
    inside = grid.inside(r, c)
    rc = np.clip(r, 0, grid.rows - 1)
    cc = np.clip(c, 0, grid.cols - 1)
    hit = blocker[rc, cc] & inside
    if height is not None:
        top = height[rc, cc]
        top = np.where(np.isnan(top), np.inf, top)
        above = top > y - tol
        if surface is not None:
            above = np.where(surface[rc, cc] & inside, top > y + tol, above)
        hit &= above
        return ~hit.any(axis=-1)
    if final_run <= 0.0:
        return ~hit.any(axis=-1)
    free = ~hit & ~(target[rc, cc] & inside)
    k = np.arange(n)
    last_free = np.where(free, k, -1).max(axis=-1)  # (P, S)
    before = (hit & (k < last_free[..., None])).any(axis=-1)
    run = (hit & (k > last_free[..., None])).sum(axis=-1) * (length / n)
    return ~before & (run <= final_run)


def box_entry(origin: np.ndarray, target: np.ndarray, lo: np.ndarray,
              hi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where the line ``origin`` → ``target`` enters the box ``lo``..``hi`` (x, y, z), per line.

    Returns the axis of the face it enters through (0 x, 1 y, 2 z), whether
    that is the box's high face, and the line parameter of the entry (slab
    method; shapes broadcast, the last axis is x, y, z).
    """
    d = target - origin
    with np.errstate(divide="ignore", invalid="ignore"):
        t_lo = (lo - origin) / d
        t_hi = (hi - origin) / d
    near = np.where(d >= 0, t_lo, t_hi)  # entry parameter per axis
    near = np.where(np.abs(d) < 1e-12, -np.inf, near)
    axis = np.argmax(near, axis=-1)
    t_in = np.take_along_axis(near, axis[..., None], axis=-1)[..., 0]
    high = np.take_along_axis(d < 0, axis[..., None], axis=-1)[..., 0]
    return axis, high, t_in


def _entry_ok(cam: np.ndarray, pts: np.ndarray, support: Support, inset: float) -> np.ndarray:
    """For points inside an open container: does the sight line enter through the opening?

    The entry point must also lie ``inset`` inside the edges of the open face:
    the container's walls, roof and floor have a thickness the map does not
    know, and a ray grazing the roof of a box is a ray into the roof.
    """
    if support.opening is None or support.y_range is None:
        return np.ones(pts.shape[:2], dtype=bool)
    x0, z0, x1, z1 = support.footprint
    lo = np.array([x0, support.y_range[0], z0])
    hi = np.array([x1, support.y_range[1], z1])
    inside = np.all((pts >= lo - 1e-6) & (pts <= hi + 1e-6), axis=-1)
    o = cam[:, None, :]
    d = pts - o
    axis, positive_side, t_in = box_entry(o, pts, lo, hi)
    if support.opening == "top":
        want_axis, want_pos = 1, True
    else:
        yaw = int(round(float(support.opening) / 90.0)) % 4  # type: ignore[arg-type]
        want_axis, want_pos = ((2, True), (0, True), (2, False), (0, False))[yaw]
    entry = o + t_in[..., None] * d  # (P, S, 3)
    others = [a for a in range(3) if a != want_axis]
    lo_in = np.minimum(lo + inset, (lo + hi) / 2)
    hi_in = np.maximum(hi - inset, (lo + hi) / 2)
    within = np.all(
        [(entry[..., a] >= lo_in[a] - 1e-9) & (entry[..., a] <= hi_in[a] + 1e-9) for a in others],
        axis=0,
    )
    through = (axis == want_axis) & (positive_side == want_pos) & within
    return ~inside | through


def _project(
    cam: np.ndarray, pts: np.ndarray, yaw: float, horizon: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Normalised image coordinates (tan of the angles) and depth, as the renderer computes them.

    ``u`` is right and ``v`` *up*, both ``coordinate / depth``; a point is in a
    90° frame when ``|u|, |v| <= 1``.
    """
    cy, sy = math.cos(math.radians(yaw)), math.sin(math.radians(yaw))
    cp, sp = math.cos(math.radians(horizon)), math.sin(math.radians(horizon))
    d = pts - cam[:, None, :]
    xr = d[..., 0] * cy - d[..., 2] * sy
    zf = d[..., 0] * sy + d[..., 2] * cy
    zc = zf * cp - d[..., 1] * sp
    yc = d[..., 1] * cp + zf * sp
    with np.errstate(divide="ignore", invalid="ignore"):
        return xr / zc, yc / zc, zc


def interaction_pose(
    target_footprint: Footprint,
    target_y_range: tuple[float, float],
    navgrid: NavGrid,
    occupancy: np.ndarray,
    grid: MapGrid,
    reach: float = 1.5,
    camera_height: float = 1.576,
    hfov: float = 90.0,
    *,
    margin: float = 0.1,
    min_distance: float = MIN_POSE_DISTANCE_M,
    obstacle_height: np.ndarray | None = None,
    support: Support | None = None,
    start_xz: Point | None = None,
    horizons: Sequence[float] = HORIZONS,
    frame_margin: float = 0.05,
    max_fill: float = 0.7,
    small_size: float = 0.6,
    patch_half: float = 0.5,
    min_visible: float = 0.2,
    support_window: float = 0.75,
    tight_penalty: float | None = TIGHT_PENALTY,
    opening_inset: float = 0.05,
    floor_height: float = 0.02,
    avoid: Sequence[Point] = (),
    only: Point | None = None,
) -> InteractionPose | None:
    """The best lattice pose from which the target will be in the frame and in reach, or None.

    ``target_footprint`` is (x0, z0, x1, z1) and ``target_y_range`` (y0, y1),
    the map's estimate of the target's box. Candidates are the passable
    lattice points of ``navgrid`` (reachable from ``start_xz`` when given)
    with a cardinal yaw and a horizon from ``horizons``. ``obstacle_height``
    (metres, per map cell, the top of what is there; NaN = unknown) turns
    the line of sight 3D; ``support`` names what the target rests on or in.
    The image is square (vfov = hfov), as in the simulator. With
    ``tight_penalty`` set, the walk may cross :attr:`NavGrid.tight` points
    and a tight point may be the pose, at a cost of 1 in the score: a side
    table wedged beside a bed is often reachable only from inside the
    safety margin. ``avoid`` lists lattice points already tried from which
    the target did not show (something the map cannot see hid it: a bat just
    put in a floor-level sink hides its faucet from the front); they are left
    out of the candidates. ``only`` keeps one lattice point (how well the
    target shows from where the agent stands, whatever the walk rules say).
    """
    x0, z0, x1, z1 = (float(v) for v in target_footprint)
    y0, y1 = (float(v) for v in target_y_range)
    if x1 < x0 or z1 < z0 or y1 < y0:
        raise InvalidArgumentError(f"empty target box {target_footprint} / {target_y_range}")
    occ = np.asarray(occupancy, dtype=bool)
    if occ.shape != grid.shape or (
        obstacle_height is not None and obstacle_height.shape != grid.shape
    ):
        raise InvalidArgumentError(
            f"occupancy / obstacle_height do not match the grid {grid.shape}"
        )
    fp: Footprint = (x0, z0, x1, z1)

    # (a) candidate points in reach, walkable (and reachable from the start)
    far = reach - margin
    cand = navgrid.walkable(tight_penalty).copy()
    steps = None
    start = navgrid.index(*start_xz) if start_xz is not None else None
    if start is not None and only is not None and navgrid.index(*only) == start:
        cand[start] = True  # the one point judged is where the agent stands: no walk to cost
    elif start_xz is not None:
        steps = path_cost_field(navgrid, start_xz, tight_penalty=tight_penalty)
        if start is not None:
            cand[start] = True
        cand &= np.isfinite(steps)
    pts = navgrid.points(cand)
    if len(pts) == 0:
        return None
    dist = _footprint_distance(fp, pts[:, 0], pts[:, 1])
    keep = (dist >= min_distance) & (dist <= far)
    for ax, az in avoid:
        keep &= (np.abs(pts[:, 0] - ax) > 1e-3) | (np.abs(pts[:, 1] - az) > 1e-3)
    if only is not None:
        keep &= (np.abs(pts[:, 0] - only[0]) <= 1e-3) & (np.abs(pts[:, 1] - only[1]) <= 1e-3)
    pts, dist = pts[keep], dist[keep]
    if len(pts) == 0:
        return None
    ij = np.stack(
        [
            np.round(pts[:, 1] / navgrid.step) - navgrid.i0,
            np.round(pts[:, 0] / navgrid.step) - navgrid.j0,
        ],
        1,
    )
    ij = ij.astype(np.int64)
    known = navgrid.known_free[ij[:, 0], ij[:, 1]]
    tight = navgrid.tight[ij[:, 0], ij[:, 1]] & ~navgrid.passable[ij[:, 0], ij[:, 1]]
    walk = steps[ij[:, 0], ij[:, 1]] if steps is not None else np.zeros(len(pts))

    patch = _patches(fp, pts[:, 0], pts[:, 1], patch_half)
    samples = _samples(patch, y0, y1)  # (P, 27, 3)
    centre = np.stack(
        [
            (patch[:, 0] + patch[:, 2]) / 2,
            np.full(len(pts), (y0 + y1) / 2),
            (patch[:, 1] + patch[:, 3]) / 2,
        ],
        1,
    )
    cam = np.stack([pts[:, 0], np.full(len(pts), camera_height), pts[:, 1]], axis=1)
    small = max(x1 - x0, z1 - z0, y1 - y0) <= small_size

    # (d) line of sight, independent of yaw and horizon
    own = _footprint_mask(grid, fp, 1)
    ignore = own.copy()
    support_cells = None if support is None else _footprint_mask(grid, support.footprint, 1)
    held_by = np.zeros(grid.shape, dtype=bool)
    if support_cells is not None and (obstacle_height is None or support.opening is not None):
        held_by = support_cells
        ignore |= held_by
    # without heights or a known support, an object above the floor is taken to rest on
    # the furniture its footprint is on (see _line_of_sight); with a known support that
    # guess only adds false positives (measured: docs/mapping-navigation.md)
    run = (
        support_window if support is None and obstacle_height is None and y0 > floor_height else 0.0
    )
    blocker = occ & ~ignore
    if obstacle_height is not None and y0 > floor_height:
        # inside a raised target's own cells, something taller than it is not part of it: a
        # wall its estimated footprint overlaps (not for floor furniture: a television on
        # the stand we look at is above the stand's front, which a top-height map can't say)
        inner = _footprint_mask(grid, fp, 0) & ~held_by
        blocker |= occ & inner & (np.nan_to_num(obstacle_height, nan=np.inf) > y1 + 0.05)
    # what it lies on, with heights: those cells block only what rises above the ray (see _line_of_sight)
    lies_on = support_cells if obstacle_height is not None and support is not None and support.opening is None \
        else None
    clear = _line_of_sight(cam, samples, blocker, own, obstacle_height, grid, run, surface=lies_on)
    if support is not None:
        clear &= _entry_ok(cam, samples, support, opening_inset)

    t = math.tan(math.radians(hfov) / 2.0)
    lim = t * (1.0 - frame_margin)
    best: tuple[float, float, float, float, float, float] | None = None
    best_info: tuple[int, float, float, float] | None = None
    for yaw in (0.0, 90.0, 180.0, 270.0):
        for h in horizons:
            u, v, zc = _project(cam, samples, yaw, float(h))
            inf = (zc > 0.05) & (np.abs(u) <= lim) & (np.abs(v) <= lim)
            uc, vc, zcc = _project(cam, centre[:, None, :], yaw, float(h))
            uc, vc, zcc = uc[:, 0], vc[:, 0], zcc[:, 0]
            centre_in = (zcc > 0.05) & (np.abs(uc) <= lim) & (np.abs(vc) <= lim)
            frac_in = inf.mean(axis=1)
            vis = (inf & clear).mean(axis=1)
            if small:
                # (c) the whole small object in the frame, and not filling it
                with np.errstate(invalid="ignore"):
                    span = np.maximum(np.ptp(u, axis=1), np.ptp(v, axis=1)) / (2 * t)
                ok = inf.all(axis=1) & (span <= max_fill)
            else:
                ok = centre_in & (frac_in >= 0.5)
            ok &= vis >= min_visible
            if not ok.any():
                continue
            d_cost = np.where(
                dist < PREFERRED_DISTANCE[0],
                (PREFERRED_DISTANCE[0] - dist) / 0.3,
                np.maximum(dist - PREFERRED_DISTANCE[1], 0.0) / 0.3,
            )
            h_ang = np.abs(np.arctan(np.nan_to_num(uc, nan=10.0))) / math.radians(45.0)
            v_ang = np.abs(np.arctan(np.nan_to_num(vc, nan=10.0))) / math.radians(45.0)
            cost = (
                d_cost
                + 1.0 * h_ang
                + 0.5 * v_ang
                + 1.0 * (1.0 - frac_in)
                + 1.0 * (1.0 - vis)
                + 0.5 * (~known)
                + 1.0 * tight
                + 0.1 * walk * STEP
            )
            for k in np.flatnonzero(ok):
                # deterministic order: cost, then walk, then position, then yaw (loop order), then horizon
                key = (
                    float(cost[k]),
                    float(walk[k]),
                    float(pts[k, 0]),
                    float(pts[k, 1]),
                    yaw,
                    float(v_ang[k]),
                )
                if best is None or key < best:
                    best = key
                    best_info = (int(k), float(h), float(vis[k]), float(v_ang[k]))
    if best is None or best_info is None:
        return None
    k, h, vis_k, _ = best_info
    return InteractionPose(
        x=float(pts[k, 0]),
        z=float(pts[k, 1]),
        yaw=best[4],
        horizon=h,
        distance=float(dist[k]),
        score=-best[0],
        known_free=bool(known[k]),
        visible_fraction=vis_k,
        path_steps=float(walk[k]) if steps is not None else None,
    )


def plan_interaction(
    target_footprint: Footprint,
    target_y_range: tuple[float, float],
    navgrid: NavGrid,
    occupancy: np.ndarray,
    grid: MapGrid,
    start_pose: Pose,
    **kwargs: object,
) -> InteractionPlan | None:
    """:func:`interaction_pose` from ``start_pose``, plus the path and actions that reach it.

    The actions walk the A* path, turn to the pose's yaw and look to its
    horizon; the caller executes them (or hands the pose to a
    :class:`~eif_agent.mapping.navigation.Navigator` to re-plan on the way).
    """
    pose = interaction_pose(
        target_footprint,
        target_y_range,
        navgrid,
        occupancy,
        grid,
        start_xz=(start_pose.x, start_pose.z),
        **kwargs,  # type: ignore[arg-type]
    )
    if pose is None:
        return None
    tight = kwargs.get("tight_penalty", TIGHT_PENALTY)
    path = astar(navgrid, (start_pose.x, start_pose.z), (pose.x, pose.z), tight_penalty=tight)  # type: ignore[arg-type]
    if not path:
        return None
    actions = path_to_actions(path, start_pose.yaw, pose.yaw) + horizon_actions(
        start_pose.horizon, pose.horizon
    )
    return InteractionPlan(pose, path, actions)


__all__ = [
    "HORIZONS",
    "MIN_POSE_DISTANCE_M",
    "InteractionPlan",
    "InteractionPose",
    "Support",
    "box_entry",
    "interaction_pose",
    "plan_interaction",
]
