"""The picture for docs/mapping-frontiers.md: frontiers after look-arounds in a generated house.

Builds ``explored``/``occupancy``/category arrays itself, by back-projecting
every depth pixel of 4 × 90° views at horizon 30° (the authors' scan) with
``eif_agent.envs.house.render.backproject``: a point marks its cell
explored, and occupied when it is higher than 0.12 m (the authors' obstacle
rule); points at 2.3 m or higher are dropped. The real SemanticMap replaces
this; here it only has to make a realistic map for the frontier code. It then
walks to the chosen frontier, scans again and draws both steps, so the
picture also shows the tracker's ids surviving. With ``--time`` it prints
timings of extraction (on this map placed in a 640×640 grid), tokens and
rendering.

    .venv/bin/python scripts/frontier_picture.py             # docs/img/frontiers_lookaround.png
    .venv/bin/python scripts/frontier_picture.py --seed 1 --scale normal --time
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from eif_agent.envs.house.env import HouseEnv
from eif_agent.envs.house.procedural import generate_house
from eif_agent.envs.house.render import FAR_DEPTH, backproject
from eif_agent.mapping.frontiers import FrontierTracker, extract_frontiers, frontier_tokens
from eif_agent.mapping.grid import MapGrid
from eif_agent.mapping.render import render_map

OUT = Path(__file__).resolve().parents[1] / "docs" / "img" / "frontiers_lookaround.png"
D = 64  # feature width of the stand-in features


@dataclass
class Seen:
    x: float
    z: float
    object_type: str


class ToyMap:
    """Just enough of a map for the picture: explored, occupancy, a class per cell, features."""

    def __init__(self, grid: MapGrid) -> None:
        self.grid = grid
        self.explored = np.zeros(grid.shape, bool)
        self.occupancy = np.zeros(grid.shape, bool)
        self.category = np.full(grid.shape, -1, np.int32)
        self.features = np.zeros((*grid.shape, D), np.float32)
        self.class_names: list[str] = []
        self.objects: dict[str, list[np.ndarray]] = {}

    def add_view(self, env: HouseEnv, obs) -> None:  # type: ignore[no-untyped-def]
        k = obs.intrinsics
        rows, cols = np.nonzero(obs.depth < FAR_DEPTH - 1e-3)
        pts = backproject(obs.depth, rows, cols, k.fx, k.cx, k.cy, obs.pose.x, k.camera_height, obs.pose.z,
                          obs.pose.yaw, obs.pose.horizon)
        keep = pts[:, 1] < 2.3
        pts, inst = pts[keep], obs.instance[rows[keep], cols[keep]]
        r, c = self.grid.to_cell(pts[:, 0], pts[:, 2])
        ok = self.grid.inside(r, c)
        r, c, pts, inst = r[ok], c[ok], pts[ok], inst[ok]
        self.explored[r, c] = True
        high = pts[:, 1] > 0.12
        self.occupancy[r[high], c[high]] = True
        for iid, oid in obs.segments.items():
            m = (inst == iid) & (pts[:, 1] > 0.01)
            if not m.any():
                continue
            name = oid.split("|")[0]
            if name not in self.class_names:
                self.class_names.append(name)
            ci = self.class_names.index(name)
            self.category[r[m], c[m]] = ci
            # stand-in features: a per-class unit vector (a real map stores CLIP features)
            self.features[r[m], c[m]] = np.random.default_rng(ci).standard_normal(D).astype(np.float32) / 8
            self.objects.setdefault(name, []).append(pts[m][:, [0, 2]])

    def robot_square(self, x: float, z: float, r: float) -> None:
        """The authors OR a square around the robot into the observed map after a scan."""
        n = int(r / self.grid.resolution)
        cr, cc = self.grid.to_cell(x, z)
        self.explored[max(int(cr) - n, 0) : int(cr) + n, max(int(cc) - n, 0) : int(cc) + n] = True

    def known(self) -> list[Seen]:
        return [Seen(*np.concatenate(v).mean(axis=0), k) for k, v in self.objects.items()]

    def features_at(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        return self.features[rows, cols]


def scan(env: HouseEnv, toy: ToyMap, r: float) -> None:
    for _ in range(4):
        toy.add_view(env, env.step("RotateRight", degrees=90))
    toy.robot_square(env.pose.x, env.pose.z, r)


def walk_towards(env: HouseEnv, toy: ToyMap, goal: tuple[float, float], max_steps: int = 16) -> list[tuple[float, float]]:
    """Greedy steps over the reachable grid toward ``goal``, mapping each view on the way.

    The picture needs a path, not a planner; the navigation layer owns planning.
    """
    reach = {(round(x, 2), round(z, 2)) for x, z in env.house.reachable}
    path = [(env.pose.x, env.pose.z)]
    for _ in range(max_steps):
        x, z = env.pose.x, env.pose.z
        options = [(round(x + dx, 2), round(z + dz, 2)) for dx, dz in ((0.25, 0), (-0.25, 0), (0, 0.25), (0, -0.25))]
        options = [p for p in options if p in reach]
        best = min(options, key=lambda p: np.hypot(p[0] - goal[0], p[1] - goal[1]), default=None)
        if best is None or np.hypot(best[0] - goal[0], best[1] - goal[1]) >= np.hypot(x - goal[0], z - goal[1]):
            break
        yaw = float(np.degrees(np.arctan2(best[0] - x, best[1] - z))) % 360.0
        toy.add_view(env, env.step("Teleport", position={"x": best[0], "y": 0.9, "z": best[1]}, rotation=yaw))
        path.append((env.pose.x, env.pose.z))
    return path


def timeit(fn, n: int = 30) -> float:  # type: ignore[no-untyped-def]
    """Median wall time of ``n`` calls, ms (the median shrugs off a busy machine's spikes)."""
    fn()
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)) * 1e3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=2)
    ap.add_argument("--scale", default="large", choices=("normal", "large"))
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--time", action="store_true", help="print timings")
    args = ap.parse_args()

    house = generate_house(args.seed, args.scale)
    env = HouseEnv(width=224, height=224)
    env.reset(house)
    grid = MapGrid.around(env.pose.x, env.pose.z, extent_m=32.0)  # 640 x 640 at 5 cm
    toy = ToyMap(grid)
    tracker = FrontierTracker()

    scan(env, toy, 0.55)
    first = tracker.update(toy.explored, toy.occupancy, grid)
    pose1 = (env.pose.x, env.pose.z, env.pose.yaw)
    panels = [render_map(toy.explored, toy.occupancy, grid, toy.category, toy.class_names, first, pose1,
                         known_objects=toy.known(), scale=3)]
    print("step 1:", [f.to_dict() for f in first])

    path: list[tuple[float, float]] = []
    if first:
        path = walk_towards(env, toy, first[0].centroid_xz)
        scan(env, toy, 0.30)
    second = tracker.update(toy.explored, toy.occupancy, grid)
    attention = np.linalg.norm(toy.features, axis=2)
    print("step 2:", [f.to_dict() for f in second])
    panels.append(render_map(toy.explored, toy.occupancy, grid, toy.category, toy.class_names, second,
                             (env.pose.x, env.pose.z, env.pose.yaw), path, attention, toy.known(), scale=3))

    # Side by side on one canvas, top-aligned, with a caption line each.
    h = max(p.shape[0] for p in panels) + 18
    canvas = Image.new("RGB", (sum(p.shape[1] for p in panels) + 10 * (len(panels) - 1), h), (255, 255, 255))
    draw = ImageDraw.Draw(canvas)
    x = 0
    captions = ["after the first 360° scan", "after walking toward A and scanning again (attention on)"]
    for p, cap in zip(panels, captions, strict=False):
        canvas.paste(Image.fromarray(p), (x, 18))
        draw.text((x + 2, 2), cap, fill=(0, 0, 0))
        x += p.shape[1] + 10
    args.out.parent.mkdir(parents=True, exist_ok=True)
    canvas.save(args.out)
    print("wrote", args.out)

    if args.time:
        report_timings(env, toy, tracker, grid, attention)
        synthetic_timings()


def report_timings(env: HouseEnv, toy: ToyMap, tracker: FrontierTracker, grid: MapGrid, attention: np.ndarray) -> None:
    """Time each piece on this map, and on a mid-episode map: half the house scanned every ~1.5 m."""
    late = ToyMap(grid)
    picked: list[tuple[float, float]] = []
    x_mid = (env.house.bounds[0] + env.house.bounds[2]) / 2
    for x, z in env.house.reachable:
        if x < x_mid and all(np.hypot(x - a, z - b) >= 1.5 for a, b in picked):
            picked.append((x, z))
            env.step("Teleport", position={"x": x, "y": 0.9, "z": z}, rotation=0.0, horizon=30.0)
            scan(env, late, 0.30)
    late_attention = np.linalg.norm(late.features, axis=2)
    pose = (env.pose.x, env.pose.z, env.pose.yaw)
    for name, m, att in (("this map", toy, attention), (f"half the house, {len(picked)} scans", late, late_attention)):
        rows, cols = np.flatnonzero(m.explored.any(1)), np.flatnonzero(m.explored.any(0))
        fs = tracker.update(m.explored, m.occupancy, grid)
        # realistic token width: 1024-d features, stored only where something was labelled
        idx = np.zeros(grid.shape, np.int64)
        idx[m.category >= 0] = np.arange(1, int((m.category >= 0).sum()) + 1)
        table = np.random.default_rng(0).standard_normal((int(idx.max()) + 1, 1024)).astype(np.float32)
        table[0] = 0.0

        def features_at(r: np.ndarray, c: np.ndarray, idx: np.ndarray = idx, table: np.ndarray = table) -> np.ndarray:
            return table[idx[r, c]]

        print(f"{name}: grid {grid.shape}, explored bbox {np.ptp(rows) + 1}x{np.ptp(cols) + 1} cells, "
              f"{int(m.explored.sum())} explored cells, {len(fs)} frontiers")
        print(f"  extract_frontiers (crop):    {timeit(lambda m=m: extract_frontiers(m.explored, m.occupancy, grid)):6.2f} ms")
        print(f"  extract_frontiers (no crop): "
              f"{timeit(lambda m=m: extract_frontiers(m.explored, m.occupancy, grid, crop=False)):6.2f} ms")
        print(f"  tracker.update:              {timeit(lambda m=m: tracker.update(m.explored, m.occupancy, grid)):6.2f} ms")
        print(f"  frontier_tokens (D=1024):    "
              f"{timeit(lambda m=m, fs=fs, f=features_at: frontier_tokens(fs, m.explored, f, 1024, pad=True)):6.2f} ms")
        img = render_map(m.explored, m.occupancy, grid, m.category, m.class_names, fs, pose, (), att, m.known())
        print(f"  render_map (scale 2, all layers, {img.shape[1]}x{img.shape[0]} px): "
              f"{timeit(lambda m=m, fs=fs, att=att: render_map(m.explored, m.occupancy, grid, m.category, m.class_names, fs, pose, (), att, m.known())):6.2f} ms")
        print(f"  render_map (base layers only): {timeit(lambda m=m: render_map(m.explored, m.occupancy, grid)):6.2f} ms")

def synthetic_timings() -> None:
    """A 15 m house on a 640×640 grid: 300×300 cells, 16 rooms with doors, one quadrant unseen."""
    rng = np.random.default_rng(0)
    g = MapGrid.around(0.0, 0.0)
    ex = np.zeros(g.shape, bool)
    occ = np.zeros(g.shape, bool)
    r0 = c0 = 170
    ex[r0 : r0 + 300, c0 : c0 + 300] = True
    for k in range(0, 301, 75):
        occ[r0 + k : r0 + k + 2, c0 : c0 + 300] = True
        occ[r0 : r0 + 300, c0 + k : c0 + k + 2] = True
    for k in range(37, 300, 75):
        for j in range(0, 300, 75):
            occ[r0 + j : r0 + j + 2, c0 + k - 9 : c0 + k + 9] = False
            occ[r0 + k - 9 : r0 + k + 9, c0 + j : c0 + j + 2] = False
    ex[r0 + 150 : r0 + 300, c0 + 150 : c0 + 300] = False
    ex &= rng.random(g.shape) > 0.03
    occ &= ex
    fs = extract_frontiers(ex, occ, g)
    many = extract_frontiers(ex, occ, g, min_cells=0)
    table = rng.standard_normal((1000, 1024)).astype(np.float32)
    idx = rng.integers(0, 1000, g.shape)

    def feats(r: np.ndarray, c: np.ndarray) -> np.ndarray:
        return table[idx[r, c]]

    names = ["Fridge", "Apple", "Sofa", "Bed", "Chair"] * 8
    cat = np.full(g.shape, -1, np.int32)
    m = rng.random(g.shape) < 0.1
    cat[m] = rng.integers(0, 40, int(m.sum()))
    stack = np.stack([cat == i for i in range(40)])
    att = rng.random(g.shape).astype(np.float32) * ex
    objs = [Seen(float(x), float(z), names[i % 40]) for i, (x, z) in enumerate(rng.uniform(-7, 7, (50, 2)))]
    path = [(float(x), float(z)) for x, z in rng.uniform(-7, 7, (40, 2))]
    full = np.ones(g.shape, bool)
    full[:, 600:] = False
    walls = np.zeros(g.shape, bool)
    walls[::80] = True
    pose = (0.0, 0.0, 45.0)
    print(f"synthetic 15 m house: grid {g.shape}, {len(fs)} frontiers kept, {len(many)} without the threshold")
    print(f"  extract_frontiers (crop):    {timeit(lambda: extract_frontiers(ex, occ, g)):6.2f} ms")
    print(f"  extract_frontiers (no crop): {timeit(lambda: extract_frontiers(ex, occ, g, crop=False)):6.2f} ms")
    print(f"  extract_frontiers, all 640x640 explored: {timeit(lambda: extract_frontiers(full, walls, g)):6.2f} ms")
    print(f"  frontier_tokens ({len(many[:10])} frontiers, D=1024): "
          f"{timeit(lambda: frontier_tokens(many[:10], ex, feats, 1024, pad=True)):6.2f} ms")
    print(f"  frontier_tokens (none, D=1024): {timeit(lambda: frontier_tokens([], ex, feats, 1024, pad=True)):6.2f} ms")
    for sc in (2, 3):
        t = timeit(lambda sc=sc: render_map(ex, occ, g, cat, names, fs, pose, path, att, objs, scale=sc))
        print(f"  render_map (all layers, scale {sc}): {t:6.2f} ms")
    print(f"  render_map (base layers, scale 2): {timeit(lambda: render_map(ex, occ, g)):6.2f} ms")
    print(f"  render_map (40-channel stack, scale 2): {timeit(lambda: render_map(ex, occ, g, stack, names)):6.2f} ms")


if __name__ == "__main__":
    main()
