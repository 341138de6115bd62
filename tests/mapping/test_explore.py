"""The mapping layer end to end: look around, map, frontiers, walk, in the embedded simulator."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from eif_agent.benchmarks.map import coverage
from eif_agent.envs.base import Observation
from eif_agent.envs.house.env import HouseEnv
from eif_agent.envs.house.procedural import generate_house
from eif_agent.mapping.config import MapConfig
from eif_agent.mapping.explore import FrontierExplorer
from eif_agent.mapping.frontiers import extract_frontiers
from eif_agent.mapping.navigation import look_around_actions
from eif_agent.mapping.semantic_map import SemanticMap


class _NoGroundTruth:
    """An env wrapper whose observations refuse ground-truth metadata: proves the explorer never reads it."""

    def __init__(self, env: HouseEnv) -> None:
        self.env = env

    def step(self, action: str, **args: Any) -> Observation:
        obs = self.env.step(action, **args)

        class Refuse(list):  # type: ignore[type-arg]
            def __iter__(self):  # type: ignore[no-untyped-def]
                raise AssertionError("the explorer read ground-truth object metadata")

            __getitem__ = __len__ = __iter__  # type: ignore[assignment]

        obs.objects = Refuse()  # type: ignore[assignment]
        return obs

    def reset(self, *a: Any, **k: Any) -> Observation:
        return self.env.reset(*a, **k)

    def get_state(self) -> dict[str, Any]:
        return self.env.get_state()

    def set_state(self, state: dict[str, Any]) -> Observation:
        return self.env.set_state(state)


def _start_room(house):
    return house.room_at(house.start.x, house.start.z)


def test_look_around_explores_the_start_room_and_finds_its_doors() -> None:
    house = generate_house(2, "large")
    env = HouseEnv(width=160, height=160)
    obs = env.reset(house)
    m = SemanticMap.for_start(obs.pose, MapConfig(features=False))
    m.update(obs)
    for action in look_around_actions():
        m.update(env.step(action))
    room = _start_room(house)
    pts = np.array([p for p in house.reachable if room.contains(*p)])
    r, c = m.grid.to_cell(pts[:, 0], pts[:, 1])
    assert m.explored[r, c].mean() > 0.8, "the start room should be mostly explored after one scan"
    frontiers = extract_frontiers(m.explored, m.occupancy, m.grid, min_cells=40)
    assert frontiers, "a room with doors has frontiers"
    # each frontier lies near the room's boundary (a door), not in its middle
    for f in frontiers:
        x, z = f.centroid_xz
        margin = min(abs(x - room.x0), abs(x - room.x1), abs(z - room.z0), abs(z - room.z1))
        assert margin < 1.5 or not room.contains(x, z)


@pytest.mark.parametrize(("seed", "scale"), [(1, "normal"), (3, "large")])
def test_exploration_covers_the_house_without_ground_truth(seed: int, scale: str) -> None:
    house = generate_house(seed, scale)
    env = HouseEnv(width=128, height=128)
    obs = env.reset(house)
    explorer = FrontierExplorer(_NoGroundTruth(env))  # type: ignore[arg-type]
    log = explorer.run(obs, max_steps=400)
    assert coverage(explorer, house.reachable) > 0.85
    assert log.collisions <= 3
    assert explorer.map is not None and len(explorer.map.known_objects()) > 20
    picture = explorer.picture()
    assert picture.ndim == 3 and picture.dtype == np.uint8


def test_exploration_is_deterministic() -> None:
    def run() -> list[tuple[float, float]]:
        env = HouseEnv(width=96, height=96)
        obs = env.reset(generate_house(4))
        return FrontierExplorer(env).run(obs, max_steps=120).path

    assert run() == run()


def test_height_layer_tracks_furniture_tops() -> None:
    house = generate_house(2, "large")
    env = HouseEnv(width=160, height=160)
    obs = env.reset(house)
    m = SemanticMap.for_start(obs.pose, MapConfig(features=False))
    m.update(obs)
    for action in look_around_actions():
        m.update(env.step(action))
    checked = 0
    for o in house.objects:
        if o.parent_id is None and o.object_type in ("Sofa", "CoffeeTable", "DiningTable", "Bed", "TVStand", "Dresser"):
            r, c = m.grid.to_cell(o.x, o.z)
            if m.explored[r, c] and m.height[r, c] > 0:
                checked += 1
                x, z = m.grid.to_world(r, c)
                tallest = max(p.top for p in house.objects if p.contains_xz(float(x), float(z), margin=0.05))
                assert 0.1 <= m.height[r, c] <= tallest + 0.06  # 5 cm bins
    assert checked >= 1
