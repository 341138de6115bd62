"""Depth frames to world points, and world points to map cells.

The camera model is the one :class:`~eif_agent.envs.base.CameraIntrinsics`
publishes: pixel (u, v) has its centre at (u + 0.5, v + 0.5), a camera point
(x right, y up, z forward) lands on ``u = cx + fx·x/z``, ``v = cy − fy·y/z``,
and depth is the planar z. The camera is pitched by ``horizon`` (positive
looking down) and then turned by ``yaw`` (0 faces +z, 90 faces +x) at
``(pose.x, camera_height, pose.z)``.

Why a ray table: a pixel's normalised ray ``((u+0.5−cx)/fx, −(v+0.5−cy)/fy, 1)``
depends only on the intrinsics (and the subsampling stride), so it is built
once per camera and cached; a frame then costs one rotation of the rays (two
rotations of a unit-depth vector, cached per (yaw, horizon) since the grid
agent only ever takes a handful) and one multiply by depth per valid pixel.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from eif_agent.envs.base import CameraIntrinsics, Pose
from eif_agent.mapping.grid import MapGrid


@dataclass(frozen=True)
class RayTable:
    """Per-pixel unit-depth rays of one camera at one stride, in camera axes.

    ``pixels`` are flat indices into the (H, W) frame of the pixels used;
    ``xn``, ``yn`` their normalised camera x and y at depth 1.
    """

    pixels: np.ndarray  # (P,) int64
    xn: np.ndarray  # (P,) float32
    yn: np.ndarray  # (P,) float32
    full: bool  # True when every pixel is used (stride 1): no gather needed


@lru_cache(maxsize=8)
def ray_table(width: int, height: int, fx: float, fy: float, cx: float, cy: float, stride: int = 1) -> RayTable:
    """The cached :class:`RayTable` for a camera; pixels are taken every ``stride`` rows and columns.

    Subsampled pixels are the centres of ``stride`` x ``stride`` blocks where
    possible (offset ``stride // 2``), so a coarse cloud is not biased to one side.
    """
    off = stride // 2 if stride > 1 else 0
    rows = np.arange(off, height, stride)
    cols = np.arange(off, width, stride)
    xn_c = ((cols + 0.5 - cx) / fx).astype(np.float32)
    yn_r = (-(rows + 0.5 - cy) / fy).astype(np.float32)
    xn = np.broadcast_to(xn_c[None, :], (rows.size, cols.size)).ravel().copy()
    yn = np.broadcast_to(yn_r[:, None], (rows.size, cols.size)).ravel().copy()
    pixels = (rows[:, None] * width + cols[None, :]).ravel()
    for arr in (xn, yn, pixels):
        arr.setflags(write=False)
    return RayTable(pixels=pixels, xn=xn, yn=yn, full=stride == 1)


def _camera_key(intrinsics: CameraIntrinsics, stride: int) -> tuple[int, int, float, float, float, float, int]:
    k = intrinsics
    return (int(k.width), int(k.height), float(k.fx), float(k.fy), float(k.cx), float(k.cy), int(stride))


def table_for(intrinsics: CameraIntrinsics, stride: int = 1) -> RayTable:
    """The cached :class:`RayTable` of a camera."""
    return ray_table(*_camera_key(intrinsics, stride))


_RayKey = tuple[tuple[int, int, float, float, float, float, int], float, float]
_DIR_CACHE: OrderedDict[_RayKey, tuple[np.ndarray, np.ndarray, np.ndarray]] = OrderedDict()
_DIR_CACHE_SIZE = 16  # 4 yaws x 4 horizons of one camera; ~10 MB at 600² float32


def world_rays(
    intrinsics: CameraIntrinsics, stride: int, yaw_deg: float, horizon_deg: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World-axis displacement per metre of depth of every ray: point = camera + depth · ray.

    Pitch first (camera y/z about its x axis), then yaw about world y; cached
    for the last few (camera, yaw, horizon), which covers a grid agent's 4 yaws x 4 horizons.
    """
    key = (_camera_key(intrinsics, stride), round(float(yaw_deg), 6), round(float(horizon_deg), 6))
    hit = _DIR_CACHE.get(key)
    if hit is not None:
        _DIR_CACHE.move_to_end(key)
        return hit
    table = ray_table(*key[0])
    p = math.radians(horizon_deg)
    w = math.radians(yaw_deg)
    cp, sp, cw, sw = (np.float32(v) for v in (math.cos(p), math.sin(p), math.cos(w), math.sin(w)))
    fwd = cp + table.yn * sp  # horizontal forward component
    ry = table.yn * cp - sp
    rx = table.xn * cw + fwd * sw
    rz = fwd * cw - table.xn * sw
    for arr in (rx, ry, rz):
        arr.setflags(write=False)
    _DIR_CACHE[key] = (rx, ry, rz)
    if len(_DIR_CACHE) > _DIR_CACHE_SIZE:
        _DIR_CACHE.popitem(last=False)
    return rx, ry, rz


@dataclass
class PointCloud:
    """Points of one frame as separate contiguous columns (the map's working form).

    ``x``, ``y``, ``z`` are world metres (y above the floor), ``instance`` the
    instance id of each point's pixel (0 = structure), ``pixel`` its flat index
    into the (H, W) frame.
    """

    x: np.ndarray  # (N,) float32
    y: np.ndarray
    z: np.ndarray
    instance: np.ndarray  # (N,) int32
    pixel: np.ndarray  # (N,) int64

    def __len__(self) -> int:
        return int(self.x.size)

    @property
    def points(self) -> np.ndarray:
        """(N, 3) float32 world points (x, y, z)."""
        return np.stack([self.x, self.y, self.z], axis=1)

    def take(self, keep: np.ndarray) -> PointCloud:
        """The sub-cloud selected by a boolean mask or index array."""
        return PointCloud(self.x[keep], self.y[keep], self.z[keep], self.instance[keep], self.pixel[keep])


def project_cloud(
    depth: np.ndarray,
    pose: Pose,
    intrinsics: CameraIntrinsics,
    instance: np.ndarray | None = None,
    *,
    stride: int = 1,
    min_depth: float = 0.02,
    max_depth: float = np.inf,
    max_height: float = np.inf,
) -> PointCloud:
    """World points of the valid pixels of a depth frame, as a :class:`PointCloud`.

    A pixel is valid when its depth is finite and in ``[min_depth, max_depth]``;
    points at or above ``max_height`` are dropped. ``instance`` (H, W) gives
    each point its id (zeros when omitted).
    """
    if depth.shape != (intrinsics.height, intrinsics.width):
        raise ValueError(f"depth is {depth.shape}, intrinsics say {(intrinsics.height, intrinsics.width)}")
    table = table_for(intrinsics, stride)
    flat = depth.reshape(-1)
    d = flat if table.full else flat[table.pixels]
    hi = min(float(max_depth), float(np.finfo(np.float32).max))  # so inf is never valid
    d = d.astype(np.float32, copy=False)
    rx, ry, rz = world_rays(intrinsics, stride, pose.yaw, pose.horizon)
    # validity on the whole frame in place (cheap, contiguous), then one gather per column
    with np.errstate(invalid="ignore", over="ignore"):
        valid = d >= min_depth  # NaN compares False
        valid &= d <= hi
        if np.isfinite(max_height):
            rise = ry * d  # nan/inf only where depth is already invalid
            valid &= rise < np.float32(max_height - intrinsics.camera_height)
    idx = np.flatnonzero(valid)
    d = d[idx]
    y = ry[idx]
    y *= d
    y += np.float32(intrinsics.camera_height)
    x = rx[idx]
    x *= d
    x += np.float32(pose.x)
    z = rz[idx]
    z *= d
    z += np.float32(pose.z)
    pixel = idx if table.full else table.pixels[idx]
    if instance is None:
        inst = np.zeros(idx.size, np.int32)
    else:
        inst = instance.reshape(-1)[pixel].astype(np.int32, copy=False)
    return PointCloud(x, y, z, inst, pixel)


def project_depth(
    depth: np.ndarray,
    pose: Pose,
    intrinsics: CameraIntrinsics,
    instance: np.ndarray | None = None,
    *,
    stride: int = 1,
    min_depth: float = 0.02,
    max_depth: float = np.inf,
    max_height: float = np.inf,
) -> tuple[np.ndarray, np.ndarray]:
    """World points ``(N, 3)`` float32 of the valid pixels, and each point's instance id ``(N,)``.

    The array form of :func:`project_cloud`, for callers that want one matrix.
    """
    cloud = project_cloud(
        depth, pose, intrinsics, instance,
        stride=stride, min_depth=min_depth, max_depth=max_depth, max_height=max_height,
    )
    return cloud.points, cloud.instance


def bin_xz(grid: MapGrid, x: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Flat cell index of each (x, z) inside the grid, and the boolean mask of those inside.

    The cell of a point is ``floor((z − z0)/res)``, ``floor((x − x0)/res)``,
    as :meth:`MapGrid.to_cell`, in float32 arithmetic on float32 input.
    Indices are int32 (a grid has far fewer than 2³¹ cells); the work is a
    handful of in-place passes, since at 600² the temporaries dominate.
    """
    inv = np.float32(1.0 / grid.resolution)
    col = np.subtract(x, np.float32(grid.x0), dtype=np.float32)
    col *= inv
    row = np.subtract(z, np.float32(grid.z0), dtype=np.float32)
    row *= inv
    inside = col >= 0
    inside &= col < grid.cols
    inside &= row >= 0
    inside &= row < grid.rows
    if not inside.all():
        col, row = col[inside], row[inside]
    # truncation is floor here: every kept value is >= 0
    cells = row.astype(np.int32)
    cells *= np.int32(grid.cols)
    cells += col.astype(np.int32)
    return cells, inside


def bin_points(grid: MapGrid, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Flat cell indices (``row * cols + col``) of the points inside the grid, and the inside mask.

    ``points`` is (N, 3) world (x, y, z); points outside the grid are dropped,
    so ``cells[i]`` belongs to ``points[mask][i]``.
    """
    pts = np.asarray(points)
    return bin_xz(grid, pts[:, 0], pts[:, 2])
