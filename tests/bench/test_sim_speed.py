"""pytest-benchmark scenarios for the simulator (timed with `pytest tests/bench --benchmark-enable`).

In the default run benchmarks are disabled, so these execute once as smoke
tests; speed goals live in `eif bench sim` and these benchmarks, never in
timed assertions.
"""

from __future__ import annotations

import pytest

from eif_agent.envs.house.env import HouseEnv
from eif_agent.envs.house.procedural import generate_house


@pytest.fixture(scope="module")
def house():
    return generate_house(1)


@pytest.mark.parametrize("resolution", [224, 600])
def test_step_speed(benchmark, house, resolution: int) -> None:
    env = HouseEnv(width=resolution, height=resolution)
    env.reset(house)
    actions = iter(["RotateLeft", "RotateRight"] * 100_000)
    obs = benchmark(lambda: env.step(next(actions)))
    assert obs.last_action_success


def test_generation_speed(benchmark) -> None:
    seeds = iter(range(10_000))
    house = benchmark(lambda: generate_house(next(seeds), "large"))
    assert house.reachable
