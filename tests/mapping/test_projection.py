"""Depth -> world points -> cells, against known answers and against the renderer's own inverse."""

from __future__ import annotations

import math

import numpy as np
import pytest

from eif_agent.envs.base import CameraIntrinsics, Pose
from eif_agent.envs.house.env import HouseEnv
from eif_agent.envs.house.procedural import generate_house
from eif_agent.envs.house.render import backproject
from eif_agent.mapping.grid import MapGrid
from eif_agent.mapping.projection import (
    bin_points,
    project_cloud,
    project_depth,
    ray_table,
    table_for,
)

H_CAM = 1.5


def camera(size: int = 64, hfov: float = 90.0) -> CameraIntrinsics:
    return CameraIntrinsics.from_fov(size, size, hfov, H_CAM)


def floor_depth(k: CameraIntrinsics, horizon_deg: float) -> np.ndarray:
    """Planar depth of a flat floor at y = 0, from the plane equation in camera axes.

    World up in camera axes is (0, cos p, sin p) for a camera pitched down by
    p, so the floor is ``y·cos p + z·sin p = −h``; with y = yn·z that gives
    ``z = h / (sin p − yn·cos p)`` (inf where the ray never reaches the floor).
    """
    p = math.radians(horizon_deg)
    v = np.arange(k.height)[:, None] + 0.5
    yn = -(v - k.cy) / k.fy
    denom = math.sin(p) - yn * math.cos(p)
    with np.errstate(divide="ignore"):
        z = np.where(denom > 1e-9, k.camera_height / denom, np.inf)
    return np.broadcast_to(z, (k.height, k.width)).astype(np.float32)


@pytest.mark.parametrize("horizon", [0.0, 30.0, 60.0])
@pytest.mark.parametrize("yaw", [0.0, 90.0, 270.0])
def test_flat_floor_lands_at_y0(horizon: float, yaw: float) -> None:
    k = camera()
    pose = Pose(2.0, -1.0, yaw, horizon)
    pts, inst = project_depth(floor_depth(k, horizon), pose, k, max_depth=50.0)
    assert len(pts) > 0.4 * k.width * k.height
    assert np.abs(pts[:, 1]).max() < 1e-4
    assert (inst == 0).all()
    # the nearest floor seen is where the bottom image edge (45° below the axis) meets it:
    # ahead of the agent at horizon 0 and 30, just behind its feet at 60 (105° down)
    fx, fz = pose.forward()
    ahead = (pts[:, 0] - pose.x) * fx + (pts[:, 2] - pose.z) * fz
    nearest = H_CAM / math.tan(math.radians(horizon + 45.0))
    assert nearest - 1e-4 < ahead.min() < nearest + 0.1


@pytest.mark.parametrize("horizon", [30.0, 60.0])
def test_optical_axis_hits_floor_at_h_cot_pitch(horizon: float) -> None:
    """An odd-sized image has a pixel on the optical axis: it meets the floor h·cot(p) ahead."""
    k = CameraIntrinsics(5, 5, 2.5, 2.5, 2.5, 2.5, H_CAM)
    pose = Pose(1.0, 2.0, 0.0, horizon)
    depth = np.full((5, 5), np.inf, np.float32)
    depth[2, 2] = H_CAM / math.sin(math.radians(horizon))
    pts, _ = project_depth(depth, pose, k)
    assert pts.shape == (1, 3)
    np.testing.assert_allclose(pts[0], [1.0, 0.0, 2.0 + H_CAM / math.tan(math.radians(horizon))], atol=1e-5)


def test_level_floor_rows_known_answer() -> None:
    """At horizon 0 row v sees the floor at depth h·fy/(v+0.5−cy), straight ahead along +z."""
    k = camera(32)
    pose = Pose(0.0, 0.0, 0.0, 0.0)
    depth = floor_depth(k, 0.0)
    pts, _ = project_depth(depth, pose, k)
    v, u = 30, 5
    d = H_CAM * k.fy / (v + 0.5 - k.cy)
    want = [d * (u + 0.5 - k.cx) / k.fx, 0.0, d]
    row = pts[np.argmin(np.abs(pts - want).sum(axis=1))]
    np.testing.assert_allclose(row, want, atol=1e-5)


def test_wall_facing_camera_at_yaw_90() -> None:
    """Planar depth to a fronto-parallel wall is constant; facing +x every point has x = cam.x + d."""
    k = camera(32)
    d = 2.5
    pose = Pose(1.0, 3.0, 90.0, 0.0)
    pts, _ = project_depth(np.full((32, 32), d, np.float32), pose, k)
    assert len(pts) == 32 * 32
    np.testing.assert_allclose(pts[:, 0], pose.x + d, atol=1e-5)
    # camera right is −z when facing +x; up stays up
    xn = (np.arange(32) + 0.5 - k.cx) / k.fx
    np.testing.assert_allclose(pts[:32, 2], pose.z - d * xn, atol=1e-5)
    assert pts[:, 1].max() == pytest.approx(H_CAM + d * (k.cy - 0.5) / k.fy, abs=1e-5)


def test_invalid_and_far_pixels_are_dropped() -> None:
    k = camera(8)
    depth = np.full((8, 8), 2.0, np.float32)
    depth[0, 0] = np.nan
    depth[0, 1] = np.inf
    depth[0, 2] = 0.0
    depth[0, 3] = 9.0
    cloud = project_cloud(depth, Pose(0, 0, 0, 0), k, min_depth=0.02, max_depth=5.0)
    assert len(cloud) == 64 - 4
    assert not np.isin(cloud.pixel, [0, 1, 2, 3]).any()
    high = project_cloud(depth, Pose(0, 0, 0, 0), k, max_height=H_CAM)
    assert high.y.max() < H_CAM and len(high) < len(cloud)


@pytest.fixture(scope="module")
def frames() -> list:
    env = HouseEnv(96, 96)
    obs = env.reset(generate_house(2))
    out = [obs]
    for action in ["RotateRight", "LookDown", "RotateRight", "LookDown", "RotateLeft", "LookUp", "LookUp", "LookUp"]:
        obs = env.step(action)
        out.append(obs)
    return out


def test_agrees_with_renderer_backproject(frames: list) -> None:
    horizons = set()
    for obs in frames:
        k, p = obs.intrinsics, obs.pose
        horizons.add(p.horizon)
        cloud = project_cloud(obs.depth, p, k, obs.instance)
        rows, cols = np.divmod(cloud.pixel, k.width)
        ref = backproject(obs.depth, rows, cols, k.fx, k.cx, k.cy, p.x, k.camera_height, p.z, p.yaw, p.horizon)
        np.testing.assert_allclose(cloud.points, ref, atol=2e-4)
        np.testing.assert_array_equal(cloud.instance, obs.instance.ravel()[cloud.pixel])
        assert len(cloud) == np.isfinite(obs.depth).sum()
    assert {-30.0, 0.0, 30.0, 60.0} <= horizons


def test_stride_takes_a_subset_of_the_same_points(frames: list) -> None:
    obs = frames[3]
    full = project_cloud(obs.depth, obs.pose, obs.intrinsics, obs.instance)
    coarse = project_cloud(obs.depth, obs.pose, obs.intrinsics, obs.instance, stride=3)
    assert 0.09 * len(full) < len(coarse) < 0.13 * len(full)
    at = np.searchsorted(full.pixel, coarse.pixel)
    np.testing.assert_array_equal(full.pixel[at], coarse.pixel)
    np.testing.assert_allclose(full.points[at], coarse.points, atol=1e-6)
    rows, cols = np.divmod(coarse.pixel, obs.intrinsics.width)
    assert rows.min() == 1 and cols.min() == 1  # block centres, not corners


def test_ray_tables_are_cached(frames: list) -> None:
    k = frames[0].intrinsics
    assert table_for(k, 1) is table_for(k, 1)
    assert table_for(k, 2) is ray_table(k.width, k.height, k.fx, k.fy, k.cx, k.cy, 2)
    assert not table_for(k, 1).xn.flags.writeable


def test_bin_points_matches_grid_and_drops_outside() -> None:
    grid = MapGrid(-1.0, -2.0, 40, 60, 0.05)
    rng = np.random.default_rng(0)
    pts = np.stack([rng.uniform(-1.5, 2.5, 500), rng.uniform(0, 1, 500), rng.uniform(-2.5, 0.5, 500)], 1)
    pts = pts.astype(np.float32)
    cells, inside = bin_points(grid, pts)
    row, col = grid.to_cell(pts[:, 0].astype(np.float64), pts[:, 2].astype(np.float64))
    want_inside = grid.inside(row, col)
    # float32 binning may disagree with float64 only on a cell boundary (none here at random)
    np.testing.assert_array_equal(inside, want_inside)
    np.testing.assert_array_equal(cells, grid.flat(row[want_inside], col[want_inside]))
    assert 0 < inside.sum() < len(pts)
