"""``eif bench sim``: how fast the embedded simulator steps, renders and builds houses.

Figures are medians over repeats, measured in one process on one core (numba
kernels are single-threaded; numpy's threads are pinned to one by the CLI
before numpy is imported). The first call of each kernel is a compile (or a
cache load) and is excluded.
"""

from __future__ import annotations

import os
import platform
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from eif_agent.envs.house.env import HouseEnv
from eif_agent.envs.house.procedural import generate_house
from eif_agent.envs.house.scene import House

WALK = ("MoveAhead", "MoveAhead", "RotateLeft", "MoveAhead", "RotateRight", "MoveAhead", "LookDown", "LookUp")


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as info:
            for line in info:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _median_ms(fn: Callable[[], Any], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t0) * 1000.0)
    return statistics.median(times)


def steps_per_second(house: House, resolution: int, steps: int, rounds: int = 5) -> float:
    """Median over rounds of steps/s for a fixed walk (moves, turns, looks), rendering every step."""
    env = HouseEnv(width=resolution, height=resolution)
    env.reset(house)
    env.step("Pass")
    rates = []
    for _ in range(rounds):
        env.reset(house)
        t0 = time.perf_counter()
        for i in range(steps):
            env.step(WALK[i % len(WALK)])
        rates.append(steps / (time.perf_counter() - t0))
    return statistics.median(rates)


def render_ms(house: House, resolution: int, frames: int) -> float:
    env = HouseEnv(width=resolution, height=resolution)
    env.reset(house)
    rng = np.random.default_rng(0)
    poses = [house.reachable[int(i)] for i in rng.integers(0, len(house.reachable), frames)]
    yaws = rng.integers(0, 4, frames) * 90
    times = []
    for (x, z), yaw in zip(poses, yaws, strict=True):
        t0 = time.perf_counter()
        env.renderer.render(env._arrays, x, env.camera_height, z, float(yaw), 30.0)
        times.append((time.perf_counter() - t0) * 1000.0)
    return statistics.median(times)


def episode_load_ms(episodes: list[Any]) -> float:
    """Median time to rebuild one benchmark house from its parsed record."""
    from eif_agent.envs.house.episodes import load_eif_episode

    load_eif_episode(episodes[0])
    it = iter(episodes)
    return _median_ms(lambda: load_eif_episode(next(it)), len(episodes))


def run_sim_bench(
    quick: bool = False,
    episode_house: House | None = None,
    episodes: list[Any] | None = None,
    log: Callable[[str], None] = print,
) -> dict[str, Any]:
    """Run every scenario; returns a JSON-safe dict of figures."""
    n_gen = 20 if quick else 100
    steps = 200 if quick else 1000
    frames = 100 if quick else 400
    generate_house(0)
    results: dict[str, Any] = {
        "machine": {"python": platform.python_version(), "cpu": _cpu_model(), "cores": os.cpu_count(),
                    "system": platform.platform()},
        "quick": quick,
    }
    for scale in ("normal", "large"):
        seeds = iter(range(1000, 1000 + n_gen))
        results[f"house_generation_ms_{scale}"] = round(
            _median_ms(lambda s=scale, it=seeds: generate_house(next(it), scale=s), n_gen), 2)  # type: ignore[misc]
        log(f"house generation ({scale}): {results[f'house_generation_ms_{scale}']} ms median over {n_gen}")
    if episodes:
        results["episode_load_ms"] = round(episode_load_ms(episodes), 2)
        log(f"benchmark house rebuild: {results['episode_load_ms']} ms median over {len(episodes)} episodes")
    houses = {"normal": generate_house(1, "normal"), "large": generate_house(1, "large")}
    if episode_house is not None:
        houses["episode"] = episode_house
    for name, house in houses.items():
        for res in (224, 600):
            key = f"{name}_{res}"
            sps = steps_per_second(house, res, steps if res == 224 else steps // 4)
            ms = render_ms(house, res, frames if res == 224 else frames // 4)
            results[f"steps_per_s_{key}"] = round(sps, 1)
            results[f"render_ms_{key}"] = round(ms, 3)
            log(f"{name:8s} {res}x{res}: {sps:8.1f} steps/s (walk, render every step) | {ms:.3f} ms/frame render only")
    return results
