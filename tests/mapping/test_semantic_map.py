"""The semantic map: occupancy/explored/category in a generated house, eq. 3 arithmetic, sparsity."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest

from eif_agent.envs.base import CameraIntrinsics, Observation, Pose
from eif_agent.envs.house.env import HouseEnv
from eif_agent.envs.house.geometry import build_scene_arrays
from eif_agent.envs.house.procedural import generate_house
from eif_agent.envs.house.render import BoxRenderer, SceneArrays
from eif_agent.errors import InvalidArgumentError
from eif_agent.mapping.config import MapConfig
from eif_agent.mapping.grid import MapGrid
from eif_agent.mapping.projection import bin_xz, project_cloud
from eif_agent.mapping.semantic_map import SemanticMap, _pool

try:  # the perception layer's contract; a stand-in until it lands
    from eif_agent.perception.base import FrameFeatures
except ImportError:  # pragma: no cover

    @dataclass(frozen=True)
    class FrameFeatures:  # type: ignore[no-redef]
        instance_ids: np.ndarray
        instance_features: np.ndarray
        image_feature: np.ndarray


CAM_H = 1.5
AGENT_VIEW = frozenset({"depth", "instance", "segments", "pose", "intrinsics"})


# ------------------------------------------------------------------ helpers
class AgentView:
    """An observation that raises on anything but what an agent may read (never ``objects``)."""

    def __init__(self, obs: Observation) -> None:
        self._obs = obs

    def __getattr__(self, name: str) -> Any:
        if name not in AGENT_VIEW:
            raise AssertionError(f"mapping code read obs.{name}")
        return getattr(self._obs, name)


def features_for(obs: Observation, dim: int, rng: np.random.Generator) -> FrameFeatures:
    ids = np.array(sorted(obs.segments), np.int32)
    feats = rng.standard_normal((ids.size, dim)).astype(np.float32)
    return FrameFeatures(ids, feats, np.ones(dim, np.float32))


FLOOR = ((-10.0, -0.05, -10.0, 10.0, 0.0, 10.0), 0)
BOX_A = ((-0.25, 0.0, 1.8, 0.25, 0.6, 2.2), 1)  # straight ahead of the origin, facing +z
BOX_B = ((1.3, 0.0, 1.8, 1.7, 0.9, 2.2), 2)  # 37° to the right
OBJECT_IDS = {1: "Box|+00.00|+00.30|+02.00", 2: "Safe|+01.50|+00.45|+02.00"}


def synthetic_obs(boxes: list, pose: Pose, size: int = 64) -> Observation:
    """Render boxes (plus a floor) with the simulator's rasteriser into an Observation."""
    allb = [FLOOR, *boxes]
    scene = SceneArrays(
        np.array([b for b, _ in allb], np.float32),
        np.array([i for _, i in allb], np.int32),
        np.full((len(allb), 3), 128, np.float32),
        np.zeros(len(allb), np.int32),
    )
    frame = BoxRenderer(size, size, 90.0).render(scene, pose.x, CAM_H, pose.z, pose.yaw, pose.horizon)
    present = {int(i): OBJECT_IDS[int(i)] for i in np.unique(frame.instance) if i}
    return Observation(
        rgb=frame.rgb, depth=frame.depth, instance=frame.instance, segments=present, pose=pose,
        intrinsics=CameraIntrinsics.from_fov(size, size, 90.0, CAM_H), last_action="Pass",
        last_action_success=True, error_message="",
    )


def small_map(dim: int = 8, **cfg: Any) -> SemanticMap:
    config = MapConfig(extent_m=8.0, **cfg)
    return SemanticMap(MapGrid.around(0.0, 0.0, 8.0, config.resolution), config, dim)


def cells_of(grid: MapGrid, box: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
    x0, _, z0, x1, _, z1 = box
    r0, c0 = grid.to_cell(x0, z0)
    r1, c1 = grid.to_cell(x1 - 1e-6, z1 - 1e-6)
    rr, cc = np.mgrid[int(r0): int(r1) + 1, int(c0): int(c1) + 1]
    return rr.ravel(), cc.ravel()


# ------------------------------------------------------- generated houses
def gt_obstacles(env: HouseEnv, grid: MapGrid, dilate: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Cells under the drawn boxes that reach into the obstacle band, and per-class object cells."""
    arrays = build_scene_arrays(env.world)
    by_iid = {iid: oid for oid, iid in env.world.instance_ids.items()}
    occ = np.zeros(grid.shape, bool)
    per_class: dict[str, np.ndarray] = {}
    for box, iid in zip(arrays.boxes, arrays.ids, strict=True):
        x0, y0, z0, x1, y1, z1 = (float(v) for v in box)
        r0, c0 = grid.to_cell(x0, z0)
        r1, c1 = grid.to_cell(x1 - 1e-6, z1 - 1e-6)
        sl = (slice(max(int(r0) - dilate, 0), int(r1) + 1 + dilate), slice(max(int(c0) - dilate, 0), int(c1) + 1 + dilate))
        if y1 > 0.1 and y0 < 1.8:
            occ[sl] = True
        if iid:
            cls = env.world.objects[by_iid[int(iid)]].object_type
            per_class.setdefault(cls, np.zeros(grid.shape, bool))[sl] = True
    return occ, per_class


@dataclass
class LookAround:
    env: HouseEnv
    map: SemanticMap
    stats: list
    start: Pose


def look_around(seed: int, dim: int = 16, size: int = 160) -> LookAround:
    """4 x RotateRight at horizon 30 (the start) and at horizon 0, features on every frame."""
    env = HouseEnv(size, size)
    obs = env.reset(generate_house(seed))
    rng = np.random.default_rng(seed)
    m = SemanticMap.for_start(obs.pose, MapConfig(), dim)
    stats = [m.update(AgentView(obs), features_for(obs, dim, rng), 1.0)]  # type: ignore[arg-type]
    for look in (None, "LookUp"):
        if look:
            obs = env.step(look)
        for _ in range(4):
            obs = env.step("RotateRight")
            stats.append(m.update(AgentView(obs), features_for(obs, dim, rng), 0.5))  # type: ignore[arg-type]
    return LookAround(env, m, stats, env.house.start)


@pytest.fixture(scope="module", params=[0, 5])
def scan(request: pytest.FixtureRequest) -> LookAround:
    return look_around(request.param)


def test_look_around_marks_explored_cells_around_the_agent(scan: LookAround) -> None:
    m, grid = scan.map, scan.map.grid
    occ, _ = gt_obstacles(scan.env, grid, dilate=0)
    rr, cc = np.mgrid[0: grid.rows, 0: grid.cols]
    x, z = grid.to_world(rr, cc)
    dist = np.hypot(x - scan.start.x, z - scan.start.z)
    x0, z0, x1, z1 = scan.env.house.bounds
    inside = (x > x0) & (x < x1) & (z > z0) & (z < z1)
    ring = (dist > 0.7) & (dist < 2.0) & inside & ~occ
    assert m.explored[ring].mean() > 0.75  # the rest is hidden behind furniture or walls
    assert m.free[ring].mean() > 0.7
    assert not m.explored[dist > 5.0 * math.sqrt(3) + 0.1].any()  # planar depth <= 5 m, corners reach 5√3
    for dx, dz in ((1, 0), (-1, 0), (0, 1), (0, -1)):  # all four directions were looked at
        r, c = grid.to_cell(scan.start.x + 1.2 * dx, scan.start.z + 1.2 * dz)
        assert m.explored[max(int(r) - 3, 0): int(r) + 4, max(int(c) - 3, 0): int(c) + 4].any()


def test_occupancy_lies_on_walls_and_furniture(scan: LookAround) -> None:
    m = scan.map
    occ1, _ = gt_obstacles(scan.env, m.grid, dilate=1)
    occ0, _ = gt_obstacles(scan.env, m.grid, dilate=0)
    n = int(m.occupancy.sum())
    assert n > 300
    precision = (m.occupancy & occ1).sum() / n
    assert precision >= 0.9, precision
    assert (m.occupancy & occ0).sum() / n >= 0.85  # even without the one-cell allowance
    assert (m.free & occ0).sum() / max(int(m.free.sum()), 1) < 0.02
    assert not (m.occupancy & ~m.explored).any()


def test_category_cells_carry_the_right_classes(scan: LookAround) -> None:
    m = scan.map
    _, per_class = gt_obstacles(scan.env, m.grid, dilate=1)
    labelled = m.category >= 0
    assert labelled.sum() > 200
    right = sum(int((m.category == i)[per_class.get(name, np.zeros(m.grid.shape, bool))].sum())
                for i, name in enumerate(m.class_names))
    assert right / labelled.sum() >= 0.95
    assert len(set(m.class_names)) == len(m.class_names)


def test_sparse_feature_rows_follow_object_cells(scan: LookAround) -> None:
    m = scan.map
    rows, cols = m.feature_cells()
    assert m.n_feature_rows == rows.size > 0
    # every object cell seen got a row, and only those: the category map marks nearly the same
    # cells (a few edge cells lost their class when later views saw floor there)
    with_rows = set(m.grid.flat(rows, cols).tolist())
    labelled = set(np.flatnonzero(m.category.ravel() >= 0).tolist())
    assert labelled <= with_rows and len(with_rows - labelled) < 0.02 * len(with_rows)
    assert m.n_feature_rows < 0.05 * m.grid.rows * m.grid.cols
    assert m.feature_bytes < 0.2 * m.grid.rows * m.grid.cols * m.feature_dim * 2
    assert sum(s.new_feature_rows for s in scan.stats) == m.n_feature_rows
    assert np.array_equal(m.feature_index[rows, cols], np.arange(rows.size))


def test_update_stats_and_path(scan: LookAround) -> None:
    m = scan.map
    assert m.visits == len(scan.stats) == 9
    assert m.agent_path == [(scan.start.x, scan.start.z)]  # rotations do not extend the path
    for s in scan.stats:
        assert s.points > 0 and 0 < s.cells_touched <= s.points and s.ms > 0
        assert s.ms >= s.ms_project


# --------------------------------------------------------------- eq. 3
def test_eq3_two_sightings_blend_by_weight() -> None:
    """w1 = 1 then w2 = 0.5 from the same view: every object cell holds 0.5·F1 + 0.5·F2."""
    m = small_map(dim=4)
    pose = Pose(0.0, 0.0, 0.0, 30.0)
    obs = synthetic_obs([BOX_A, BOX_B], pose)
    f1 = np.array([[1, 0, 0, 2], [0, 1, 0, -2]], np.float32)
    f2 = np.array([[0, 0, 1, 0], [0, 3, 0, 0]], np.float32)
    m.update(obs, FrameFeatures(np.array([1, 2], np.int32), f1, np.zeros(4, np.float32)), 1.0)
    m.update(obs, FrameFeatures(np.array([1, 2], np.int32), f2, np.zeros(4, np.float32)), 0.5)
    for k, (box, _) in enumerate((BOX_A, BOX_B)):
        r, c = cells_of(m.grid, box)
        got = m.features_at(r, c)
        seen = np.abs(got).sum(axis=1) > 0
        assert seen.mean() > 0.3  # the far part of a box's top hides behind its front
        np.testing.assert_allclose(got[seen], np.broadcast_to(0.5 * f1[k] + 0.5 * f2[k], got[seen].shape), atol=1e-3)
    floor_r, floor_c = m.grid.to_cell(0.0, 1.0)
    assert m.feature_index[floor_r, floor_c] == -1  # floor never gets a row


def test_unobserved_cells_are_untouched_and_whole_map_decays() -> None:
    ids = np.array([1, 2], np.int32)
    f = np.array([[1, 1, 1, 1], [2, 2, 2, 2]], np.float32)
    first = synthetic_obs([BOX_A, BOX_B], Pose(0.0, 0.0, 0.0, 30.0))
    turned = synthetic_obs([BOX_A, BOX_B], Pose(0.0, 0.0, 330.0, 30.0))  # B out of view
    assert 2 not in turned.segments
    maps = {}
    for mode in ("observed", "whole_map"):
        m = small_map(dim=4, update=mode)
        m.update(first, FrameFeatures(ids, f, np.zeros(4, np.float32)), 1.0)
        before = m.features_at(*cells_of(m.grid, BOX_B[0]))
        m.update(turned, FrameFeatures(ids[:1], f[:1], np.zeros(4, np.float32)), 0.25)
        maps[mode] = (before, m.features_at(*cells_of(m.grid, BOX_B[0])))
    before, after = maps["observed"]
    assert np.abs(before).sum() > 0
    np.testing.assert_array_equal(after, before)
    before, after = maps["whole_map"]
    np.testing.assert_allclose(after, 0.75 * before, atol=1e-3)


def test_cells_seen_empty_decay() -> None:
    """An object removed: its cells are then seen as floor, F = 0, so S shrinks by (1 − w)."""
    m = small_map(dim=4)
    pose = Pose(0.0, 0.0, 0.0, 30.0)
    f = np.ones((1, 4), np.float32)
    m.update(synthetic_obs([BOX_A], pose), FrameFeatures(np.array([1], np.int32), f, np.zeros(4, np.float32)), 1.0)
    r, c = cells_of(m.grid, BOX_A[0])
    before = m.features_at(r, c)
    empty = np.zeros((0, 4), np.float32)
    m.update(synthetic_obs([], pose), FrameFeatures(np.zeros(0, np.int32), empty, np.zeros(4, np.float32)), 0.4)
    after = m.features_at(r, c)
    seen_again = m.explored[r, c] & m.floor_seen[r, c]
    assert seen_again.any()
    np.testing.assert_allclose(after[seen_again], 0.6 * before[seen_again], atol=1e-3)


def reference_features(frames: list, grid: MapGrid, dim: int, config: MapConfig) -> np.ndarray:
    """Eq. 3 done the slow, obvious way: per-pixel features, dense (cells, D) arrays."""
    s = np.zeros((grid.rows * grid.cols, dim), np.float64)
    for obs, ff, w in frames:
        cloud = project_cloud(obs.depth, obs.pose, obs.intrinsics, obs.instance,
                              max_depth=config.max_depth_m, max_height=config.max_height_m)
        cells, inside = bin_xz(grid, cloud.x, cloud.z)
        inst = cloud.instance[inside]
        lut = {int(i): k for k, i in enumerate(ff.instance_ids)}
        has = np.array([int(i) in lut for i in inst], bool)
        rows = np.array([lut.get(int(i), 0) for i in inst], np.int64)
        pf = ff.instance_features[rows].astype(np.float64)
        f = np.zeros_like(s)
        if config.pooling == "max":
            mx = np.full_like(s, -np.inf)
            np.maximum.at(mx, cells[has], pf[has])
            f = np.where(np.isfinite(mx), mx, 0.0)
        else:
            np.add.at(f, cells[has], pf[has])
            n = np.bincount(cells[has], minlength=s.shape[0])
            f[n > 0] /= n[n > 0, None]
        if config.update == "whole_map":
            s = (1 - w) * s + w * f
        else:
            seen = np.unique(cells)
            s[seen] = (1 - w) * s[seen] + w * f[seen]
    return s


@pytest.mark.parametrize("pooling", ["max", "mean"])
@pytest.mark.parametrize("update", ["observed", "whole_map"])
def test_matches_dense_reference(pooling: str, update: str) -> None:
    env = HouseEnv(64, 64)
    obs = env.reset(generate_house(4))
    rng = np.random.default_rng(1)
    dim = 6
    config = MapConfig(extent_m=20.0, pooling=pooling, update=update)  # type: ignore[arg-type]
    m = SemanticMap.for_start(obs.pose, config, dim)
    frames = []
    for action in ["Pass", "RotateRight", "LookDown", "RotateRight", "MoveAhead", "RotateRight", "LookUp"]:
        obs = env.step(action)
        ff = features_for(obs, dim, rng)
        w = float(rng.uniform(0.2, 1.0))
        frames.append((obs, ff, w))
        m.update(obs, ff, w)
    want = reference_features(frames, m.grid, dim, config)
    rr, cc = np.divmod(np.arange(m.grid.rows * m.grid.cols), m.grid.cols)
    got = m.features_at(rr, cc)
    np.testing.assert_allclose(got, want, atol=4e-3)
    ever = np.flatnonzero(np.abs(want).sum(axis=1) > 0)
    assert set(ever) <= set(m.grid.flat(*m.feature_cells()))


def test_pool_folds_shared_cells() -> None:
    feats = np.array([[1, -5, 0], [0, 2, -1], [3, 0, -3]], np.float32)
    g_cell = np.array([0, 0, 0, 4, 7, 7])
    g_k = np.array([0, 1, 2, 1, 0, 2])
    g_n = np.array([1, 1, 2, 5, 3, 1])
    cells, mx = _pool(g_cell, g_k, g_n, feats, "max")
    np.testing.assert_array_equal(cells, [0, 4, 7])
    np.testing.assert_array_equal(mx, [[3, 2, 0], [0, 2, -1], [3, 0, 0]])
    _, mean = _pool(g_cell, g_k, g_n, feats, "mean")
    np.testing.assert_allclose(mean[0], (feats[0] + feats[1] + 2 * feats[2]) / 4)
    np.testing.assert_allclose(mean[2], (3 * feats[0] + feats[2]) / 4)


def test_float16_storage_is_bit_exact_with_numpy() -> None:
    m = small_map(dim=5)
    rng = np.random.default_rng(3)
    vals = np.concatenate([rng.standard_normal(20) * 1e-6, rng.standard_normal(20), [7e4, -7e4, 6.1e-5, 3e-8, 0.0]])
    pooled = vals.reshape(-1, 5).astype(np.float32)
    rows = m._allocate(np.arange(pooled.shape[0]))
    m._store_rows(rows, np.zeros(rows.size, np.float32), pooled.copy())
    with np.errstate(over="ignore"):
        want = pooled.astype(np.float16)
    np.testing.assert_array_equal(m._features[rows].view(np.uint16), want.view(np.uint16))


# ---------------------------------------------------------- occupancy rule
def test_obstacle_clears_after_the_floor_is_seen_twice() -> None:
    m = small_map(dim=0, features=False)
    pose = Pose(0.0, 0.0, 0.0, 30.0)
    m.update(synthetic_obs([BOX_A], pose))
    r, c = cells_of(m.grid, BOX_A[0])
    front = m.occupancy[r, c]
    assert front.mean() > 0.3 and (m.category[r, c][front] == m.class_index("Box")).all()
    m.update(synthetic_obs([], pose))  # the box is gone: one glance of floor
    still = m.occupancy[r, c] & front
    assert still.sum() == front.sum()  # one contradicting frame does not erase a seen obstacle
    assert (m.category[r, c][front] >= 0).all()
    m.update(synthetic_obs([], pose))
    seen_floor = front & m.floor_seen[r, c]
    assert seen_floor.any() and not m.occupancy[r, c][seen_floor].any()
    assert m.free[r, c][seen_floor].all()
    assert (m.category[r, c][seen_floor] == -1).all()


def test_low_and_high_points_do_not_block() -> None:
    m = small_map(dim=0, features=False)
    rug = ((-0.5, 0.0, 1.0, 0.5, 0.05, 2.0), 1)
    shelf = ((-0.5, 1.9, 1.0, 0.5, 2.0, 2.0), 2)  # above the band: the agent passes under
    m.update(synthetic_obs([rug, shelf], Pose(0.0, 0.0, 0.0, 0.0)))
    m.update(synthetic_obs([rug, shelf], Pose(0.0, 0.0, 0.0, 30.0)))
    assert m.explored.sum() > 100
    assert not m.occupancy.any()


# ---------------------------------------------------------------- switches
def test_no_feature_ablation_keeps_no_rows() -> None:
    m = small_map(dim=8, features=False)
    obs = synthetic_obs([BOX_A, BOX_B], Pose(0.0, 0.0, 0.0, 30.0))
    m.update(obs, features_for(obs, 8, np.random.default_rng(0)), 1.0)
    assert m.n_feature_rows == 0 and m.feature_bytes == 0
    assert (m.category >= 0).sum() > 0
    assert not m.features_at(*cells_of(m.grid, BOX_A[0])).any()
    assert small_map(dim=0, features=False).feature_dim == 0
    with pytest.raises(InvalidArgumentError):
        small_map(dim=0)


def test_zero_weight_changes_nothing_and_bad_weights_raise() -> None:
    m = small_map(dim=4)
    obs = synthetic_obs([BOX_A], Pose(0.0, 0.0, 0.0, 30.0))
    ff = FrameFeatures(np.array([1], np.int32), np.ones((1, 4), np.float32), np.zeros(4, np.float32))
    m.update(obs, ff, 0.0)
    assert m.n_feature_rows == 0 and m.explored.any()
    with pytest.raises(InvalidArgumentError):
        m.update(obs, ff, 1.5)
    with pytest.raises(InvalidArgumentError):
        m.update(obs, FrameFeatures(np.array([1], np.int32), np.ones((1, 3), np.float32), np.zeros(3, np.float32)))


def test_reads_only_what_an_agent_may() -> None:
    """Observation.objects is ground truth: an AgentView raises if the map touches it."""
    env = HouseEnv(64, 64)
    obs = env.reset(generate_house(1))
    view = AgentView(obs)
    with pytest.raises(AssertionError):
        _ = view.objects
    m = SemanticMap.for_start(obs.pose, MapConfig(), 4)
    m.update(view, features_for(obs, 4, np.random.default_rng(0)), 1.0)  # type: ignore[arg-type]
    m.note_held(next(iter(obs.segments.values())))
    m.update(AgentView(env.step("RotateRight")))  # type: ignore[arg-type]
    assert m.known_objects() and m.summary().startswith("Known objects")


def test_held_object_is_not_mapped() -> None:
    m = small_map(dim=0, features=False)
    obs = synthetic_obs([BOX_A], Pose(0.0, 0.0, 0.0, 30.0))
    m.note_held(OBJECT_IDS[1])
    m.update(obs)
    assert not m.occupancy.any() and not m.known_objects()


def test_state_dict_round_trip() -> None:
    m = small_map(dim=4)
    obs = synthetic_obs([BOX_A, BOX_B], Pose(0.0, 0.0, 0.0, 30.0))
    rng = np.random.default_rng(0)
    m.update(obs, features_for(obs, 4, rng), 1.0)
    m.update(obs, features_for(obs, 4, rng), 0.3)
    back = SemanticMap.from_state_dict(m.state_dict())
    for name in ("occupancy", "occupancy_score", "explored", "floor_seen", "category", "feature_index"):
        np.testing.assert_array_equal(getattr(back, name), getattr(m, name))
    np.testing.assert_array_equal(back.feature_rows(), m.feature_rows())
    assert back.summary() == m.summary() and back.class_names == m.class_names


def test_for_start_centres_the_grid() -> None:
    m = SemanticMap.for_start(Pose(3.0, -2.0), MapConfig(features=False))
    assert m.grid.shape == (640, 640)
    r, c = m.grid.to_cell(3.0, -2.0)
    assert (int(r), int(c)) == (320, 320)
    assert math.isclose(m.grid.resolution, 0.05)


def test_auto_stride_follows_frame_width() -> None:
    assert MapConfig().stride_for(224) == 1
    assert MapConfig().stride_for(600) == 2
    assert MapConfig(stride=3).stride_for(224) == 3
    with pytest.raises(InvalidArgumentError):
        MapConfig(stride=0)


def test_objects_register_beyond_the_occupancy_depth_range() -> None:
    """short_dev 77: a bowl in the frame from 5.2-6.5 m never reached the map, whose depth limit is 5 m.
    Objects now register up to ``object_max_depth_m``; occupancy and explored stay within ``max_depth_m``."""
    far_box = ((-0.3, 0.0, 6.3, 0.3, 0.9, 6.7), 1)
    obs = synthetic_obs([far_box], Pose(0.0, 0.0, 0.0, 0.0), size=128)

    def mapped(**cfg: Any) -> SemanticMap:
        config = MapConfig(extent_m=16.0, features=False, **cfg)
        m = SemanticMap(MapGrid.around(0.0, 0.0, 16.0, config.resolution), config, 0)
        m.update(obs)
        return m

    m = mapped()
    (obj,) = m.known_objects()
    assert obj.object_id == OBJECT_IDS[1] and 6.0 < obj.z < 7.0
    rows, cols = cells_of(m.grid, far_box[0])
    assert not m.occupancy[rows, cols].any() and not m.explored[rows, cols].any()
    assert not mapped(object_max_depth_m=5.0).known_objects()  # the old behaviour: nothing past 5 m


# ------------------------------------------------------------------ growth
def test_grid_covering_grows_only_the_sides_it_must() -> None:
    g = MapGrid.around(0.0, 0.0, 8.0, 0.05)  # x, z in [-4, 4)
    assert g.covering(-3.0, 3.0, -3.0, 3.0, 2.0) is g
    big = g.covering(-3.0, 3.0, -3.0, 5.0, 2.0)  # past the top edge only
    assert (big.x0, big.z0, big.cols) == (g.x0, g.z0, g.cols)
    assert math.isclose(big.z0 + big.rows * big.resolution, 7.0, abs_tol=0.05)
    assert big.offset_of(g) == (0, 0)
    left = g.covering(-6.0, 3.0, -3.0, 3.0, 1.0)
    assert left.offset_of(g) == (0, 60) and left.cols == g.cols + 60 and left.rows == g.rows
    assert MapGrid(0.01, 0.0, 10, 10, 0.05).offset_of(g) is None  # off by a fraction of a cell
    assert MapGrid(0.0, 0.0, 10, 10, 0.1).offset_of(g) is None


def test_a_frame_past_the_edge_grows_the_map_and_keeps_what_it_knew() -> None:
    """short_dev 86: the house ran 5 m past the 32 m grid round the start, and the room there
    (with the bowl) never reached the map. A frame with points past the edge grows the grid."""
    # faces off the cell borders: a point on a border may bin either way in float32 on two origins
    box_a, box_b = ((-0.23, 0.0, 1.83, 0.27, 0.6, 2.23), 1), ((1.32, 0.0, 1.82, 1.72, 0.9, 2.22), 2)
    obs = synthetic_obs([box_a, box_b], Pose(0.0, 0.0, 0.0, 30.0), size=96)
    feats = features_for(obs, 4, np.random.default_rng(0))
    config = MapConfig(extent_m=24.0)
    whole = SemanticMap(MapGrid.around(0.0, 0.0, 24.0, config.resolution), config, 4)  # holds the frame
    whole.update(obs, feats, 1.0)
    # the same frame into a map whose grid stops 1.9 m ahead of the agent: the boxes lie past it
    first = MapGrid(-4.0, -4.0, 118, 160, 0.05)
    m = SemanticMap(first, config, 4)
    assert not first.inside(*first.to_cell(0.0, 2.0))
    m.update(obs, feats, 1.0)
    assert m.grid.inside(*m.grid.to_cell(box_b[0][3], box_b[0][5]))
    assert m.grid.rows > first.rows and m.grid.offset_of(first) is not None
    dr, dc = whole.grid.offset_of(m.grid)  # m's cells sit inside whole's
    window = (slice(dr, dr + m.grid.rows), slice(dc, dc + m.grid.cols))
    for name in ("occupancy", "explored", "floor_seen", "category", "height"):
        np.testing.assert_array_equal(getattr(m, name), getattr(whole, name)[window], err_msg=name)
    assert whole.explored.sum() == m.explored.sum()  # nothing the frame showed was left off
    r, c = m.feature_cells()
    wr, wc = whole.feature_cells()
    np.testing.assert_array_equal(np.stack([r + dr, c + dc]), np.stack([wr, wc]))
    np.testing.assert_array_equal(m.feature_rows(), whole.feature_rows())
    assert [o.object_id for o in m.known_objects()] == [o.object_id for o in whole.known_objects()]


def test_grow_to_moves_layers_feature_rows_and_held_cells() -> None:
    config = MapConfig(extent_m=24.0)
    m = SemanticMap(MapGrid.around(0.0, 0.0, 24.0, config.resolution), config, 4)
    obs = synthetic_obs([BOX_A, BOX_B], Pose(0.0, 0.0, 0.0, 30.0))
    m.update(obs, features_for(obs, 4, np.random.default_rng(1)), 1.0)
    old = m.grid
    before = {n: getattr(m, n).copy() for n in ("occupancy", "explored", "category", "height", "feature_index")}
    rows_before = m.feature_rows()
    cells = np.flatnonzero(m.occupancy)
    occupied = m.occupancy.copy()
    m.grow_to(old.covering(-15.0, 3.0, -14.0, 3.0, 0.0))  # grows left and down: every old cell shifts
    dr, dc = m.grid.offset_of(old)
    assert dr > 0 and dc > 0
    window = (slice(dr, dr + old.rows), slice(dc, dc + old.cols))
    for name, a in before.items():
        if name != "feature_index":
            np.testing.assert_array_equal(getattr(m, name)[window], a, err_msg=name)
    np.testing.assert_array_equal(m.feature_index[window] >= 0, before["feature_index"] >= 0)
    np.testing.assert_array_equal(m.feature_rows(), rows_before)
    fr, fc = m.feature_cells()
    assert (m.feature_index[fr, fc] == np.arange(fr.size)).all()
    np.testing.assert_array_equal(m.cells_on_grid(cells, old), np.flatnonzero(m.occupancy))
    np.testing.assert_array_equal(m.layer_on_grid(occupied, old), m.occupancy)
    back = SemanticMap.from_state_dict(m.state_dict())
    np.testing.assert_array_equal(back.feature_index, m.feature_index)
    with pytest.raises(InvalidArgumentError):
        m.grow_to(MapGrid(0.01, 0.0, 10, 10, 0.05))
    with pytest.raises(InvalidArgumentError):
        m.grow_to(old)  # smaller than the map's grid now
