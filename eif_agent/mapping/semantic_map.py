"""The online semantic map: occupancy, explored/floor, category and a sparse feature map S.

One :meth:`SemanticMap.update` folds one RGB-D-segmentation frame into the
map (paper eq. 3–4, paper-code-spec §3):

1. Project the valid pixels to world points (:mod:`~eif_agent.mapping.projection`)
   and bin them into 5 cm cells.
2. Per cell touched this frame: *explored*; *floor seen* when structure points
   below ``obstacle_min_m`` fell in it; a *hit* when at least ``min_hits``
   points fell in the obstacle band ``[obstacle_min_m, obstacle_max_m)``; a
   *miss* when floor was seen there and no obstacle-band or object point was.
3. Occupancy is a clamped hit/miss score per cell: ``score += hit_weight`` on a
   hit frame, ``-= miss_weight`` on a miss frame, clamped to ``±score_limit``;
   a cell is occupied while ``score > 0``. Why not "ever hit": an object that is
   picked up or a door that is opened must stop blocking once the floor there is
   seen; why hits weigh double: a single contradicting glance (a grazing view
   that sees floor in the cell but misses the object's low edge) should not erase
   a well-seen obstacle, while two consistent views of empty floor should.
4. Category: per cell, the class of the object whose points in the cell sit
   highest on average (what a top-down view shows: the apple, not the counter
   under it). A miss that leaves the score at or below 0 clears the cell's
   category: the object left, on the same evidence that frees the cell.
5. Features (when ``config.features``): pixels of instance k carry row k of the
   frame's instance features, so the points of a cell are grouped by (cell,
   instance) with ``bincount`` and the cell's pooled feature F is the max (the
   authors' MAX_POOL) or the count-weighted mean over its distinct instances —
   a few thousand small groups, never pixels × D. Then ``S ← (1−w)·S + w·F`` on
   the cells observed this frame.

Why only observed cells (``update="observed"``, our default): a cell not seen
in this frame carries no new evidence, so it keeps what was last known. The
authors decay the whole map every frame (``update="whole_map"``), which makes
the memory of a room fade merely because the agent looked elsewhere, and costs
O(stored rows × D) per frame. Observed cells whose points carry no feature
(floor, walls) get F = 0, so what was stored there decays by (1−w): seeing the
cell empty is evidence.

Why sparse S: a dense 640 x 640 x 1024 float16 map is 840 MB, but objects cover
a few per cent of a house's cells. Only cells that ever received a non-zero
feature own a row of a growing ``(capacity, D)`` buffer, found through the int32
``feature_index`` map (−1 = no row), so memory grows with the object cells seen.

Pooling choice: the pool runs over the points that carry a feature; points of
no instance (floor, walls) are left out instead of entering the max as zeros.
The authors' MAX_POOL includes those zero vectors, which clips negative feature
components of every cell an object shares with the floor — an artefact of where
the cell boundary falls, not information.

Why the grid grows: it starts ``extent_m`` wide around the start pose, which
a house need not fit (short_dev 86 is 26 m long, and the agent starts 5 m from
one end: the room with the bowl lay past the map's edge, so no frontier ever
led there). A frame with points past the edge grows the grid by whole cells
on that side, :data:`GROW_MARGIN_M` beyond the points; every layer is copied
to the same cells of the new grid (see :meth:`SemanticMap.grow_to`).

The map reads only what an agent may: ``depth``, ``instance``, ``segments``,
``pose`` and ``intrinsics`` of the observation — never ``objects``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Protocol

import numba as nb
import numpy as np

from eif_agent.envs.base import Observation, Pose
from eif_agent.errors import InvalidArgumentError
from eif_agent.mapping.config import MapConfig
from eif_agent.mapping.grid import MapGrid
from eif_agent.mapping.objects import (
    OPENABLE_RECEPTACLES,
    KnownObject,
    ObjectMemory,
    instance_extents,
)
from eif_agent.mapping.projection import PointCloud, bin_xz, project_cloud

#: How far past a frame's outermost point (metres) a growing grid reaches: each growth costs a copy
#: of every layer, so it buys room for the next few metres of walking.
GROW_MARGIN_M = 4.0

_UNIQUE_FALLBACK_BINS = 4_000_000  # above this many (cell, instance) bins, sort instead of bincount

#: float16 bit pattern -> float32 value, for the compiled blend kernel
_HALF_TO_FLOAT = np.arange(65536, dtype=np.uint32).astype(np.uint16).view(np.float16).astype(np.float32)


class FrameFeaturesLike(Protocol):
    """The perception layer's ``FrameFeatures`` as the map uses it (structural, so no import cycle).

    ``instance_ids`` (K,) sorted non-zero instance ids present in the frame;
    ``instance_features`` (K, D): every pixel of mask k carries row k.
    """

    instance_ids: np.ndarray
    instance_features: np.ndarray


@dataclass(frozen=True)
class UpdateStats:
    """What one :meth:`SemanticMap.update` did and what it cost (for traces and ``eif bench map``)."""

    points: int  # points projected inside the grid
    cells_touched: int  # distinct cells those points fell in
    object_cells: int  # cells with at least one object point
    feature_cells: int  # cells whose feature row was written or decayed
    new_feature_rows: int
    objects_seen: int
    ms: float  # total wall time of the update
    ms_project: float
    ms_cells: float  # occupancy, explored, floor, category
    ms_features: float
    ms_objects: float


class SemanticMap:
    """Top-down semantic map on a :class:`MapGrid`, updated one observation at a time.

    Public state (read by frontiers, navigation and rendering; treat as read-only):

    - ``grid`` :class:`MapGrid`: may be replaced by a larger one during :meth:`update`
      (:meth:`grow_to`), so read it afresh rather than keeping it across updates.

    - ``occupancy`` bool (rows, cols): obstacle cells (score > 0, see module doc).
    - ``occupancy_score`` int8 (rows, cols): the clamped hit/miss evidence.
    - ``explored`` bool: any point ever fell in the cell.
    - ``floor_seen`` bool: floor-height structure points fell in the cell.
    - ``free`` (property): ``explored & ~occupancy & floor_seen``.
    - ``category`` int16: index into ``class_names`` of the object seen in the cell, −1 none.
    - ``class_names`` list[str]: grows as classes appear (index = order of first sight).
    - ``feature_index`` int32: row of the cell in the feature buffer, −1 none.
    - ``feature_rows()``: the (n_rows, D) float32 rows of S; ``feature_cells()`` their cells.
    - ``visits`` int: number of updates; ``agent_path`` list of (x, z) positions (one per move).
    - ``objects`` :class:`ObjectMemory`.
    """

    def __init__(self, grid: MapGrid, config: MapConfig | None = None, feature_dim: int = 0) -> None:
        config = config or MapConfig()
        if abs(grid.resolution - config.resolution) > 1e-9:
            raise InvalidArgumentError(
                f"grid resolution {grid.resolution} differs from config.resolution {config.resolution}",
                hint="build the grid with MapGrid.around(x, z, config.extent_m, config.resolution)",
            )
        if feature_dim < 0 or (config.features and feature_dim == 0):
            raise InvalidArgumentError(
                f"feature_dim must be positive when features are kept, got {feature_dim}",
                hint="pass the perception encoder's dimension, or MapConfig(features=False)",
            )
        self.grid = grid
        self.config = config
        self.feature_dim = int(feature_dim)
        shape = grid.shape
        self.occupancy = np.zeros(shape, bool)
        self.occupancy_score = np.zeros(shape, np.int8)
        self.explored = np.zeros(shape, bool)
        self.floor_seen = np.zeros(shape, bool)
        self.category = np.full(shape, -1, np.int16)
        # top of what was seen in each cell (metres; 0 = floor or nothing): the pose search
        # uses it to tell a low table it can look over from a wall it cannot
        self.height = np.zeros(shape, np.float32)
        self.class_names: list[str] = []
        self._class_index: dict[str, int] = {}
        self.feature_index = np.full(shape, -1, np.int32)
        self._dtype = np.dtype(config.feature_dtype)
        cap = config.initial_feature_rows if config.features else 0
        self._features = np.zeros((cap, self.feature_dim), self._dtype)
        self._row_cells = np.zeros(cap, np.int64)
        # per-row scale: the effective row is scale * stored, so a decay is one multiply per row,
        # not D half-float conversions (numpy converts float16 one element at a time)
        self._scale = np.ones(cap, np.float64)
        self.n_feature_rows = 0
        self.visits = 0
        self.agent_path: list[tuple[float, float]] = []
        self.objects = ObjectMemory()
        # map-sized int32 scratch, kept at -1 between updates: it turns a frame's cell
        # indices into dense local ids in O(points) without sorting.
        self._scratch = np.full(grid.rows * grid.cols, -1, np.int32)
        self._class_of_oid: dict[str, int] = {}
        self._held: str | None = None

    @classmethod
    def for_start(cls, pose: Pose, config: MapConfig | None = None, feature_dim: int = 0) -> SemanticMap:
        """A map whose grid of ``config.extent_m`` metres is centred on the start pose."""
        config = config or MapConfig()
        return cls(MapGrid.around(pose.x, pose.z, config.extent_m, config.resolution), config, feature_dim)

    # ------------------------------------------------------------ views
    @property
    def free(self) -> np.ndarray:
        """Cells seen as empty floor: explored, floor seen, not occupied."""
        return self.explored & self.floor_seen & ~self.occupancy

    def feature_rows(self) -> np.ndarray:
        """All stored rows S as float32 (n_rows, D); row i belongs to cell ``feature_cells()[i]``."""
        n = self.n_feature_rows
        return self._features[:n].astype(np.float32) * self._scale[:n, None].astype(np.float32)

    @property
    def feature_bytes(self) -> int:
        """Memory held by the sparse feature store (its capacity, not just the used rows)."""
        return int(self._features.nbytes + self._row_cells.nbytes + self._scale.nbytes)

    def feature_cells(self) -> tuple[np.ndarray, np.ndarray]:
        """(rows, cols) of the cells that own a feature row, in row order."""
        return np.divmod(self._row_cells[: self.n_feature_rows], self.grid.cols)

    def features_at(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Float32 features (N, D) of the given cells; zeros where a cell has no row or lies off the grid."""
        r = np.asarray(rows, np.int64).ravel()
        c = np.asarray(cols, np.int64).ravel()
        out = np.zeros((r.size, self.feature_dim), np.float32)
        if self.n_feature_rows == 0 or r.size == 0:
            return out
        inside = self.grid.inside(r, c)
        idx = np.full(r.size, -1, np.int64)
        idx[inside] = self.feature_index[r[inside], c[inside]]
        has = np.flatnonzero(idx >= 0)
        rows = idx[has]
        out[has] = self._features[rows].astype(np.float32) * self._scale[rows, None].astype(np.float32)
        return out

    def class_index(self, name: str) -> int:
        """The category index of a class name, −1 when never seen."""
        return self._class_index.get(name, -1)

    # ---------------------------------------------------------- objects
    def known_objects(self) -> list[KnownObject]:
        return self.objects.known_objects()

    def find(self, name: str, near: tuple[float, float] | None = None) -> list[KnownObject]:
        return self.objects.find(name, near)

    def summary(self, max_items: int = 40) -> str:
        return self.objects.summary(max_items)

    def note_opened(self, object_id: str) -> None:
        """Tell the map the agent opened ``object_id`` (after a successful OpenObject)."""
        self.objects.note_opened(object_id)

    def note_held(self, object_id: str | None) -> None:
        """Tell the map which object the agent holds (None: nothing), so its points are ignored.

        AI2-THOR draws the held object in front of the camera; mapped, it would
        become an obstacle and an object wherever the agent stands.
        """
        self._held = object_id

    def place(self, object_id: str, receptacle: KnownObject, near: tuple[float, float], step: int,
              size: float = 0.1) -> None:
        """The agent put ``object_id`` into or onto ``receptacle`` from ``near`` and has not seen it there.

        The guess is a ``size`` cube at the receptacle's point nearest the
        agent (where a put lands in the simulator, and within reach in any
        case), on its floor for an openable receptacle (inside it), on its
        top otherwise; see :meth:`ObjectMemory.place`.
        """
        x0, z0, x1, z1 = receptacle.footprint
        y0, y1 = receptacle.y_range
        h = size / 2.0

        def clamp(v: float, lo: float, hi: float) -> float:
            return (lo + hi) / 2.0 if hi - lo < size else min(max(v, lo + h), hi - h)

        cx, cz = clamp(near[0], x0, x1), clamp(near[1], z0, z1)
        base = y0 + 0.02 if receptacle.object_type in OPENABLE_RECEPTACLES else y1
        self.objects.place(step, object_id, (cx - h, base, cz - h), (cx + h, base + size, cz + h))

    def forget(self, object_id: str) -> bool:
        """The object left its place (picked up): drop its track, its class and its top from its cells.

        The height map is a running max that only clears with the obstacle, and
        a counter under a picked-up bread never clears: without lowering those
        cells to the bread's bottom (the counter's top, at most), its ghost
        would hide what lies behind it from the pose search.
        """
        known = self.objects.get(object_id)
        if known is None:
            return False
        cls = self.class_index(known.object_type)
        x0, z0, x1, z1 = known.footprint
        r0, c0 = (int(v) for v in self.grid.to_cell(x0, z0))
        r1, c1 = (int(v) for v in self.grid.to_cell(x1, z1))
        ra, rb = max(r0 - 1, 0), min(r1 + 2, self.grid.rows)
        ca, cb = max(c0 - 1, 0), min(c1 + 2, self.grid.cols)
        if ra < rb and ca < cb:
            block = self.category[ra:rb, ca:cb]
            block[block == cls] = -1
        ra, rb = max(r0, 0), min(r1 + 1, self.grid.rows)
        ca, cb = max(c0, 0), min(c1 + 1, self.grid.cols)
        if ra < rb and ca < cb:
            under = self.height[ra:rb, ca:cb]
            np.minimum(under, np.float32(known.y_range[0] + 0.05), out=under)
        return self.objects.forget(object_id)

    def release(self, cells: np.ndarray) -> None:
        """Flat cell indices that an opened door or drawer filled, now that the agent closed it: free again.

        Why not wait for the evidence: a door seen open over a look inside has
        the clamped score (:attr:`MappingConfig.score_limit`), so clearing it
        takes as many frames of bare floor there, and the agent that closed the
        door walks on without looking back. The agent knows what its own close
        did, as it knows what a pickup did (:meth:`forget`). Cleared like an
        obstacle that left: no score, no class, no top.
        """
        flat = np.asarray(cells, dtype=np.int64).ravel()
        if flat.size == 0:
            return
        self.occupancy_score.flat[flat] = np.minimum(self.occupancy_score.flat[flat], 0)
        self.occupancy.flat[flat] = False
        self.category.flat[flat] = -1
        self.height.flat[flat] = 0.0

    # ----------------------------------------------------------- update
    def _class_id(self, object_id: str) -> int:
        cid = self._class_of_oid.get(object_id)
        if cid is None:
            name = Observation.class_of(object_id)
            cid = self._class_index.get(name)
            if cid is None:
                cid = len(self.class_names)
                self.class_names.append(name)
                self._class_index[name] = cid
            self._class_of_oid[object_id] = cid
        return cid

    def update(
        self,
        obs: Observation,
        frame_features: FrameFeaturesLike | None = None,
        weight: float = 1.0,
        *,
        step: int | None = None,
    ) -> UpdateStats:
        """Fold one observation into the map; ``weight`` is the attention weight w_i in [0, 1].

        Without ``frame_features`` (the authors skip feature extraction on most
        walking frames) only occupancy, category and objects are updated.
        ``step`` is the caller's step counter, recorded as objects' first/last
        seen; it defaults to this map's update count (``visits`` after the update).
        """
        t0 = time.perf_counter()
        cfg = self.config
        if not 0.0 <= weight <= 1.0:
            raise InvalidArgumentError(f"attention weight must be in [0, 1], got {weight}")
        depth, instance, segments = obs.depth, obs.instance, obs.segments
        pose, intrinsics = obs.pose, obs.intrinsics
        self.visits += 1
        step = self.visits if step is None else int(step)
        if not self.agent_path or self.agent_path[-1] != (pose.x, pose.z):
            self.agent_path.append((pose.x, pose.z))

        # one projection out to the object range (object_max_depth_m); the map proper uses the points
        # within max_depth_m, and the farther points (depth >= max_depth_m) only update object records
        far_m = cfg.object_max_depth_m if cfg.object_max_depth_m > cfg.max_depth_m else cfg.max_depth_m
        cloud = project_cloud(
            depth, pose, intrinsics, instance, stride=cfg.stride_for(intrinsics.width),
            min_depth=cfg.min_depth_m, max_depth=far_m, max_height=cfg.max_height_m,
        )
        far: PointCloud | None = None
        if far_m > cfg.max_depth_m:
            d = depth.reshape(-1)[cloud.pixel].astype(np.float32, copy=False)
            far = cloud.take(d >= cfg.max_depth_m) if segments else None
            cloud = cloud.take(d <= cfg.max_depth_m)
        held = next((i for i, oid in segments.items() if oid == self._held), None) if self._held is not None else None
        self._cover(cloud, far)
        cells, inside = bin_xz(self.grid, cloud.x, cloud.z)
        if cells.size < inside.size:
            cloud = cloud.take(inside)
        if held is not None:
            keep = cloud.instance != held
            cloud, cells = cloud.take(keep), cells[keep]
        t1 = time.perf_counter()

        # --- dense local ids of the cells touched (no sort: last writer wins in the scratch)
        n = cells.size
        scratch = self._scratch
        order = np.arange(n, dtype=np.int32)
        scratch[cells] = order
        uniq = cells[scratch[cells] == order]
        u = uniq.size
        scratch[uniq] = np.arange(u, dtype=np.int32)
        local = scratch[cells]
        scratch[uniq] = -1

        y, inst = cloud.y, cloud.instance
        band = (y >= cfg.obstacle_min_m) & (y < cfg.obstacle_max_m)
        floor = (y < cfg.obstacle_min_m) & (inst == 0)
        # object points: instances the frame's segmentation names
        seg_ids = np.fromiter(segments.keys(), np.int64, len(segments))
        n_seg = seg_ids.size
        lut_size = int(max(inst.max(initial=0), seg_ids.max(initial=0))) + 1
        lut = np.full(lut_size, -1, np.int32)
        oids = list(segments.values())
        lut[seg_ids] = np.arange(n_seg, dtype=np.int32)
        m_all = lut[inst]
        obj = m_all >= 0

        # one bincount of (cell, point kind) instead of one per kind
        kind = band.view(np.int8) + (floor.view(np.int8) << 1) + (obj.view(np.int8) << 2)
        key = local * np.int32(8)
        key += kind
        per_kind = np.bincount(key, minlength=8 * u).reshape(u, 8)
        band_n = per_kind[:, 1::2].sum(axis=1)
        floor_n = per_kind[:, [2, 3, 6, 7]].sum(axis=1)
        obj_n = per_kind[:, 4:].sum(axis=1)
        hit = band_n >= cfg.min_hits
        miss = (floor_n > 0) & (band_n == 0) & (obj_n == 0)

        self.explored.flat[uniq] = True
        self.floor_seen.flat[uniq[floor_n > 0]] = True
        score = self.occupancy_score.flat[uniq].astype(np.int16)
        score += np.where(hit, cfg.hit_weight, 0).astype(np.int16)
        score -= np.where(miss, cfg.miss_weight, 0).astype(np.int16)
        np.clip(score, -cfg.score_limit, cfg.score_limit, out=score)
        self.occupancy_score.flat[uniq] = score.astype(np.int8)
        self.occupancy.flat[uniq] = score > 0
        self.category.flat[uniq[miss & (score <= 0)]] = -1  # the object left, by the same evidence
        self._update_height(uniq, local, y, miss & (score <= 0))

        # --- (cell, instance) groups of object points
        obj_idx = np.flatnonzero(obj)
        lo_obj, m_obj = local[obj_idx], m_all[obj_idx]
        g_cell = g_m = g_count = np.zeros(0, np.int64)
        if obj_idx.size:
            if u * n_seg <= _UNIQUE_FALLBACK_BINS:
                key = lo_obj.astype(np.int64) * n_seg + m_obj
                counts = np.bincount(key, minlength=u * n_seg)
                g_key = np.flatnonzero(counts)
                g_count = counts[g_key]
                g_sumy = np.bincount(key, weights=y[obj_idx], minlength=u * n_seg)[g_key]
            else:  # pragma: no cover - hundreds of instances in one frame
                key = lo_obj.astype(np.int64) * n_seg + m_obj
                g_key, inv, g_count = np.unique(key, return_inverse=True, return_counts=True)
                g_sumy = np.bincount(inv, weights=y[obj_idx], minlength=g_key.size)
            g_cell, g_m = np.divmod(g_key, n_seg)
            # category: per cell the group with the highest mean height (groups are sorted by cell)
            cls_of_m = np.array([self._class_id(o) for o in oids], np.int16)
            pick = np.lexsort((-(g_sumy / g_count), g_cell))
            first = np.ones(pick.size, bool)
            first[1:] = g_cell[pick[1:]] != g_cell[pick[:-1]]
            top = pick[first]
            self.category.flat[uniq[g_cell[top]]] = cls_of_m[g_m[top]]
        t2 = time.perf_counter()

        feature_cells = new_rows = 0
        if cfg.features and frame_features is not None:
            feature_cells, new_rows = self._update_features(
                uniq, g_cell, g_m, g_count, seg_ids, frame_features, float(weight)
            )
        t3 = time.perf_counter()

        seen = 0
        # object points: this frame's near ones, plus (object_max_depth_m) the same objects' far pixels,
        # which update only the object records: occupancy, explored and category stay within max_depth_m
        ox, oy, oz, om = cloud.x[obj_idx], y[obj_idx], cloud.z[obj_idx], m_obj
        if far is not None and len(far):
            fi = far.instance
            if fi.max() >= lut.size:
                lut = np.concatenate([lut, np.full(int(fi.max()) + 1 - lut.size, -1, np.int32)])
            fm = lut[fi]
            keep = fm >= 0
            if held is not None:
                keep &= fi != held
            if keep.any():
                ox = np.concatenate([ox, far.x[keep]])
                oy = np.concatenate([oy, far.y[keep]])
                oz = np.concatenate([oz, far.z[keep]])
                om = np.concatenate([om, fm[keep]])
        if om.size:
            seen = self.objects.observe(step, oids, *instance_extents(om, n_seg, ox, oy, oz))
        t4 = time.perf_counter()
        return UpdateStats(
            points=n, cells_touched=u, object_cells=int(np.count_nonzero(obj_n)),
            feature_cells=feature_cells, new_feature_rows=new_rows, objects_seen=seen,
            ms=(t4 - t0) * 1e3, ms_project=(t1 - t0) * 1e3, ms_cells=(t2 - t1) * 1e3,
            ms_features=(t3 - t2) * 1e3, ms_objects=(t4 - t3) * 1e3,
        )

    def _update_features(
        self,
        uniq: np.ndarray,
        g_cell: np.ndarray,
        g_m: np.ndarray,
        g_count: np.ndarray,
        seg_ids: np.ndarray,
        ff: FrameFeaturesLike,
        w: float,
    ) -> tuple[int, int]:
        """Eq. 3 on this frame's cells; returns (rows written or decayed, rows allocated).

        A pure decay only multiplies the rows' scales; only cells with a pooled
        feature this frame pay D-wide work (gather, blend, store).
        """
        ids = np.asarray(ff.instance_ids)
        feats = np.asarray(ff.instance_features, np.float32)
        if feats.ndim != 2 or feats.shape != (ids.size, self.feature_dim):
            raise InvalidArgumentError(
                f"instance_features {feats.shape} do not match {ids.size} ids x feature_dim {self.feature_dim}"
            )
        if w == 0.0:
            return 0, 0
        n_rows = self.n_feature_rows
        if self.config.update == "whole_map" and n_rows:
            self._scale[:n_rows] *= 1.0 - w
        # feature row of each frame instance (segments order), -1 when perception gave none
        k_of_m = np.full(seg_ids.size, -1, np.int64)
        if ids.size and seg_ids.size:
            pos = np.clip(np.searchsorted(ids, seg_ids), 0, ids.size - 1)
            k_of_m = np.where(ids[pos] == seg_ids, pos, -1)
        g_k = k_of_m[g_m] if g_m.size else g_m
        with_feat = g_k >= 0
        f_local, pooled = _pool(g_cell[with_feat], g_k[with_feat], g_count[with_feat], feats, self.config.pooling)
        index = self.feature_index.ravel()
        touched = 0
        if self.config.update == "observed":
            # observed cells without a feature this frame: F = 0, so S <- (1 - w) S
            has_f = np.zeros(uniq.size, bool)
            has_f[f_local] = True
            rows = index[uniq[~has_f]]
            rows = rows[rows >= 0]
            self._scale[rows] *= 1.0 - w
            touched += rows.size
        f_cells = uniq[f_local]
        rows = index[f_cells]
        old = rows >= 0
        n_new = int(rows.size - np.count_nonzero(old))
        if n_new:
            rows[~old] = self._allocate(f_cells[~old])
        if rows.size:
            # S = (1 - w) * scale * stored + w * F; coef is 0 for new rows (and when w = 1).
            # whole_map already multiplied every scale by (1 - w) above.
            keep = (1.0 - w) if self.config.update == "observed" else 1.0
            pooled = np.ascontiguousarray(pooled * np.float32(w), np.float32)
            coef = np.where(old, keep * self._scale[rows], 0.0).astype(np.float32)
            self._store_rows(rows, coef, pooled)
            self._scale[rows] = 1.0
        return touched + rows.size, n_new

    def _store_rows(self, rows: np.ndarray, coef: np.ndarray, pooled: np.ndarray) -> None:
        """``stored[rows] = pooled + coef[:, None] * stored[rows]``, in the storage dtype.

        numpy converts float32 <-> float16 one element at a time (~2 ns each
        way here); the compiled kernel does the same rounding (bit-exact with
        ``astype``) about 3x faster, which is most of a frame's feature cost at D = 1024.
        """
        if self._dtype == np.float16:
            _blend_f16(self._features.view(np.uint16), rows, coef, pooled, pooled.view(np.uint32), _HALF_TO_FLOAT)
            return
        if coef.any():
            pooled += coef[:, None] * self._features[rows].astype(np.float32)
        self._features[rows] = pooled

    def _allocate(self, cells: np.ndarray) -> np.ndarray:
        """Rows for cells that have none, growing the buffer by doubling."""
        need = self.n_feature_rows + cells.size
        cap = self._features.shape[0]
        if need > cap:
            new_cap = max(need, 2 * cap, 1)
            n = self.n_feature_rows
            grown = np.zeros((new_cap, self.feature_dim), self._dtype)
            grown[:n] = self._features[:n]
            self._features = grown
            self._row_cells = np.concatenate([self._row_cells[:n], np.zeros(new_cap - n, np.int64)])
            self._scale = np.concatenate([self._scale[:n], np.ones(new_cap - n, np.float64)])
        rows = np.arange(self.n_feature_rows, need, dtype=np.int64)
        self._row_cells[rows] = cells
        self._scale[rows] = 1.0
        self.feature_index.ravel()[cells] = rows
        self.n_feature_rows = need
        return rows

    # ------------------------------------------------------ growth
    def _cover(self, *clouds: PointCloud | None) -> None:
        """Grow the grid when a point of these clouds falls past its edge (object points too: an
        object recorded off the grid could not be walked to)."""
        held = [c for c in clouds if c is not None and len(c)]
        if not held:
            return
        x_min, x_max = min(float(c.x.min()) for c in held), max(float(c.x.max()) for c in held)
        z_min, z_max = min(float(c.z.min()) for c in held), max(float(c.z.max()) for c in held)
        grid = self.grid.covering(x_min, x_max, z_min, z_max, GROW_MARGIN_M)
        if grid is not self.grid:
            self.grow_to(grid)

    def grow_to(self, grid: MapGrid) -> None:
        """Move every layer onto ``grid``, which must hold this map's grid cell for cell
        (:meth:`MapGrid.offset_of`); the new cells are unseen.

        The feature rows keep their order; only the flat cell index each row
        belongs to changes. Callers holding cells of the old grid (a
        :class:`~eif_agent.mapping.frontiers.FrontierTracker`) shift them with
        the same offset.
        """
        old = self.grid
        dr, dc = _offset(grid, old)
        if dr < 0 or dc < 0 or dr + old.rows > grid.rows or dc + old.cols > grid.cols:
            raise InvalidArgumentError(f"grid {grid} does not hold the map's grid {old}")

        def moved(a: np.ndarray, fill: Any) -> np.ndarray:
            return _placed(a, grid, dr, dc, fill)

        self.occupancy = moved(self.occupancy, False)
        self.occupancy_score = moved(self.occupancy_score, 0)
        self.explored = moved(self.explored, False)
        self.floor_seen = moved(self.floor_seen, False)
        self.category = moved(self.category, -1)
        self.height = moved(self.height, 0.0)
        self.feature_index = moved(self.feature_index, -1)
        n = self.n_feature_rows
        if n:
            r, c = np.divmod(self._row_cells[:n], old.cols)
            self._row_cells[:n] = (r + dr) * grid.cols + (c + dc)
        self._scratch = np.full(grid.rows * grid.cols, -1, np.int32)
        self.grid = grid

    def layer_on_grid(self, layer: np.ndarray, old: MapGrid, fill: Any = False) -> np.ndarray:
        """A layer of shape ``old.shape`` (a copy of occupancy taken before a step) placed on this
        map's grid, which may have grown since; cells new to the grid get ``fill``."""
        if old == self.grid:
            return layer
        return _placed(layer, self.grid, *_offset(self.grid, old), fill)

    def cells_on_grid(self, cells: np.ndarray, old: MapGrid) -> np.ndarray:
        """Flat cell indices of ``old`` as flat indices of this map's grid (see :meth:`layer_on_grid`)."""
        if old == self.grid:
            return cells
        dr, dc = _offset(self.grid, old)
        r, c = np.divmod(np.asarray(cells, np.int64), old.cols)
        return (r + dr) * self.grid.cols + (c + dc)

    # ------------------------------------------------------ checkpoints
    def _update_height(self, uniq: np.ndarray, local: np.ndarray, y: np.ndarray, cleared: np.ndarray) -> None:
        """Per touched cell, the highest point seen (kept as a running max; cleared with the obstacle).

        Heights are binned at 5 cm and the top bin found with one bincount over
        (cell, bin), which is several times cheaper than ``np.maximum.at``.
        """
        step = 0.05
        nbins = int(self.config.max_height_m / step) + 2
        ybin = np.clip((y / step).astype(np.int32), 0, nbins - 1)
        counts = np.bincount(local * nbins + ybin, minlength=uniq.size * nbins).reshape(uniq.size, nbins)
        top_bin = nbins - 1 - np.argmax(counts[:, ::-1] > 0, axis=1)
        top = ((top_bin + 1) * step).astype(np.float32)
        current = self.height.flat[uniq]
        new = np.maximum(current, top)
        new[cleared] = 0.0
        self.height.flat[uniq] = new

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to resume the map: numpy arrays plus JSON-safe fields."""
        return {
            "grid": {"x0": self.grid.x0, "z0": self.grid.z0, "rows": self.grid.rows, "cols": self.grid.cols,
                     "resolution": self.grid.resolution},
            "config": self.config.to_dict(),
            "feature_dim": self.feature_dim,
            "occupancy_score": self.occupancy_score.copy(),
            "explored": self.explored.copy(),
            "floor_seen": self.floor_seen.copy(),
            "category": self.category.copy(),
            "height": self.height.copy(),
            "class_names": list(self.class_names),
            "features": self._features[: self.n_feature_rows].copy(),
            "feature_scale": self._scale[: self.n_feature_rows].copy(),
            "feature_cells": self._row_cells[: self.n_feature_rows].copy(),
            "visits": self.visits,
            "agent_path": [list(p) for p in self.agent_path],
            "objects": self.objects.to_dict(),
        }

    @classmethod
    def from_state_dict(cls, state: dict[str, Any]) -> SemanticMap:
        m = cls(MapGrid(**state["grid"]), MapConfig.from_dict(state["config"]), int(state["feature_dim"]))
        m.occupancy_score[:] = state["occupancy_score"]
        m.occupancy[:] = m.occupancy_score > 0
        m.explored[:] = state["explored"]
        m.floor_seen[:] = state["floor_seen"]
        m.category[:] = state["category"]
        if "height" in state:
            m.height[:] = state["height"]
        m.class_names = list(state["class_names"])
        m._class_index = {name: i for i, name in enumerate(m.class_names)}
        feats = np.asarray(state["features"])
        if m.config.features and feats.shape[0]:
            rows = m._allocate(np.asarray(state["feature_cells"], np.int64))
            m._features[rows] = feats
            m._scale[rows] = np.asarray(state["feature_scale"], np.float64)
        m.visits = int(state["visits"])
        m.agent_path = [(float(x), float(z)) for x, z in state["agent_path"]]
        m.objects = ObjectMemory.from_dict(state["objects"])
        return m


def _offset(new: MapGrid, old: MapGrid) -> tuple[int, int]:
    """:meth:`MapGrid.offset_of`, or a clear error where the two grids' cells do not line up."""
    off = new.offset_of(old)
    if off is None:
        raise InvalidArgumentError(f"the cells of grid {old} do not line up with those of grid {new}")
    return off


def _placed(a: np.ndarray, grid: MapGrid, dr: int, dc: int, fill: Any) -> np.ndarray:
    """``a`` copied into a ``grid``-shaped array at row/col offset (dr, dc), the rest ``fill``."""
    out = np.full(grid.shape, fill, a.dtype)
    out[dr:dr + a.shape[0], dc:dc + a.shape[1]] = a
    return out


def _pool(
    g_cell: np.ndarray, g_k: np.ndarray, g_count: np.ndarray, feats: np.ndarray, pooling: str
) -> tuple[np.ndarray, np.ndarray]:
    """Pooled feature per cell from its (cell, instance) groups, sorted by cell.

    Returns the distinct cells (local ids) and their (C, D) float32 features.
    Most cells hold one instance, whose row is the answer; the few shared
    cells are folded in by rank (the 2nd instance of every shared cell at
    once, then the 3rd, ...), so no Python loop runs per cell and no
    ``reduceat`` along rows (which numpy runs row by row).
    """
    if g_cell.size == 0:
        return np.zeros(0, np.int64), np.zeros((0, feats.shape[1]), np.float32)
    first = np.concatenate([[True], g_cell[1:] != g_cell[:-1]])
    starts = np.flatnonzero(first)
    cells = g_cell[starts]
    if pooling == "mean":
        if starts.size == g_cell.size:
            return cells, feats[g_k]
        slot = np.cumsum(first) - 1
        weights = np.zeros((starts.size, feats.shape[0]), np.float32)
        weights[slot, g_k] = g_count
        weights /= weights.sum(axis=1, keepdims=True)
        return cells, weights @ feats
    pooled = feats[g_k[starts]]
    if starts.size < g_cell.size:
        slot = np.cumsum(first) - 1
        rank = np.arange(g_cell.size) - starts[slot]
        for r in range(1, int(rank.max()) + 1):
            at = np.flatnonzero(rank == r)
            pooled[slot[at]] = np.maximum(pooled[slot[at]], feats[g_k[at]])
    return cells, pooled


@nb.njit(cache=True)
def _blend_f16(  # type: ignore[no-untyped-def]
    store, rows, coef, pooled, pooled_bits, half_to_float
):
    """``store[rows[i]] = half(pooled[i] + coef[i] * float(store[rows[i]]))`` on float16 bit patterns.

    ``pooled_bits`` is ``pooled.view(np.uint32)`` (numba has no scalar bit
    cast). Rounding is IEEE round-to-nearest-even, overflow goes to inf,
    subnormals are exact: bit-identical to ``numpy.astype(np.float16)``.
    """
    n, d = pooled.shape
    for i in range(n):
        c = coef[i]
        if c != 0.0:
            r = rows[i]
            for j in range(d):
                pooled[i, j] += c * half_to_float[store[r, j]]
    for i in range(n):
        r = rows[i]
        for j in range(d):
            u = pooled_bits[i, j]
            sign = (u >> np.uint32(16)) & np.uint32(0x8000)
            a = u & np.uint32(0x7FFFFFFF)
            if a >= np.uint32(0x47800000):  # beyond the largest half: inf, or nan
                h = np.uint32(0x7E00) if a > np.uint32(0x7F800000) else np.uint32(0x7C00)
            elif a < np.uint32(0x38800000):  # half subnormal or zero: |v| * 2^24 rounded to even
                h = np.uint32(np.rint(abs(pooled[i, j]) * np.float32(16777216.0)))
            else:  # rebias the exponent, round the 13 dropped mantissa bits to even
                h = (a + np.uint32(0xC8000FFF) + ((a >> np.uint32(13)) & np.uint32(1))) >> np.uint32(13)
            store[r, j] = np.uint16(h | sign)
