"""``eif bench map``: map update, frontier extraction and A* costs during real exploration.

Each scenario runs the scripted :class:`FrontierExplorer` in generated large
houses, so the timings come from the maps an agent actually builds (not from
synthetic grids), and reports medians per frame / per call. Coverage (the
share of the house's reachable positions whose cell ended up explored) is
read from ground truth here, for reporting only.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from eif_agent.envs.house.env import HouseEnv
from eif_agent.envs.house.procedural import generate_house
from eif_agent.mapping.config import MapConfig
from eif_agent.mapping.explore import FrontierExplorer
from eif_agent.mapping.navigation import NavGrid, astar
from eif_agent.perception.base import FeatureExtractor


def coverage(explorer: FrontierExplorer, reachable: list[tuple[float, float]]) -> float:
    """Share of ground-truth reachable positions whose map cell is explored (reporting only)."""
    m = explorer.map
    assert m is not None
    pts = np.asarray(reachable)
    r, c = m.grid.to_cell(pts[:, 0], pts[:, 1])
    ok = m.grid.inside(r, c)
    return float(m.explored[r[ok], c[ok]].mean()) if ok.any() else 0.0


def _astar_ms(explorer: FrontierExplorer, reachable: list[tuple[float, float]], n: int = 20) -> tuple[float, float]:
    """(NavGrid build ms, A* ms) between far-apart reachable points on the final map."""
    m = explorer.map
    assert m is not None
    t0 = time.perf_counter()
    ng = NavGrid.from_map(m.occupancy, m.explored, m.grid)
    build = (time.perf_counter() - t0) * 1000.0
    rng = np.random.default_rng(0)
    times = []
    for _ in range(n):
        a, b = (reachable[int(i)] for i in rng.integers(0, len(reachable), 2))
        t0 = time.perf_counter()
        astar(ng, a, b)
        times.append((time.perf_counter() - t0) * 1000.0)
    return build, statistics.median(times)


def run_map_bench(
    quick: bool = False,
    extractor: FeatureExtractor | None = None,
    log: Callable[[str], None] = print,
) -> dict[str, Any]:
    seeds = (0, 1) if quick else (0, 1, 2, 3, 4)
    steps = 150 if quick else 400
    results: dict[str, Any] = {"quick": quick, "houses": len(seeds), "features": extractor is not None}
    for res in (224, 600):
        map_ms, frontier_ms, build_ms, astar_ms, cov = [], [], [], [], []
        for seed in seeds:
            house = generate_house(seed, "large")
            env = HouseEnv(width=res, height=res)
            obs = env.reset(house)
            ex = FrontierExplorer(env, MapConfig(features=extractor is not None), extractor=extractor)
            lg = ex.run(obs, max_steps=steps)
            map_ms += lg.map_ms
            frontier_ms += lg.frontier_ms
            b, a = _astar_ms(ex, house.reachable)
            build_ms.append(b)
            astar_ms.append(a)
            cov.append(coverage(ex, house.reachable))
        key = f"{res}"
        results[f"map_update_ms_{key}"] = round(statistics.median(map_ms), 2)
        results[f"map_update_p90_ms_{key}"] = round(float(np.percentile(map_ms, 90)), 2)
        results[f"frontier_ms_{key}"] = round(statistics.median(frontier_ms), 2)
        results[f"navgrid_build_ms_{key}"] = round(statistics.median(build_ms), 2)
        results[f"astar_ms_{key}"] = round(statistics.median(astar_ms), 2)
        results[f"coverage_{key}"] = round(statistics.mean(cov), 3)
        log(f"{res}x{res}: map update {results[f'map_update_ms_{key}']} ms (p90 {results[f'map_update_p90_ms_{key}']}), "
            f"frontiers {results[f'frontier_ms_{key}']} ms, NavGrid {results[f'navgrid_build_ms_{key}']} ms, "
            f"A* {results[f'astar_ms_{key}']} ms, coverage {results[f'coverage_{key}']:.0%} "
            f"({len(seeds)} large houses, ≤{steps} steps)")
    return results
