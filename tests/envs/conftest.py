"""A small hand-built kitchen used by the rule tests: every rule has a known place to fire."""

from __future__ import annotations

import pytest

from eif_agent.envs.base import Pose
from eif_agent.envs.house.env import HouseEnv
from eif_agent.envs.house.navgrid import compute_reachable
from eif_agent.envs.house.scene import House, Room, SceneObject, WallBox, format_object_id


def _obj(otype: str, x: float, z: float, y: float, sx: float, sy: float, sz: float, **kw) -> SceneObject:
    return SceneObject(format_object_id(otype, x, y + sy / 2, z), otype, x, z, y, sx, sy, sz, room_id="room|0", **kw)


def make_kitchen() -> House:
    walls = [
        WallBox(-0.1, -0.1, 5.1, 0.0),
        WallBox(-0.1, 5.0, 5.1, 5.1),
        WallBox(-0.1, 0.0, 0.0, 5.0),
        WallBox(5.0, 0.0, 5.1, 5.0),
    ]
    counter = _obj("CounterTop", 2.5, 4.6, 0.0, 3.0, 0.94, 0.7, facing=180.0)
    sink = _obj("Sink", 3.3, 4.6, 0.94, 0.6, 0.15, 0.45, parent_id=counter.object_id, facing=180.0)
    basin = SceneObject(f"{sink.object_id}|SinkBasin", "SinkBasin", 3.3, 4.6, sink.top - 0.03, 0.48, 0.03, 0.36,
                        parent_id=sink.object_id, room_id="room|0", facing=180.0)
    faucet = _obj("Faucet", 3.3, 4.88, 0.94, 0.25, 0.22, 0.1, parent_id=counter.object_id, facing=180.0)
    microwave = _obj("Microwave", 1.5, 4.65, 0.94, 0.6, 0.35, 0.4, parent_id=counter.object_id, facing=180.0)
    apple = _obj("Apple", 2.3, 4.45, 0.94, 0.1, 0.12, 0.1, parent_id=counter.object_id)
    knife = _obj("Knife", 2.75, 4.45, 0.94, 0.05, 0.05, 0.3, parent_id=counter.object_id)
    fridge = _obj("Fridge", 0.5, 2.5, 0.0, 0.72, 1.84, 1.0, facing=90.0)
    egg = _obj("Egg", 0.5, 2.5, 0.05, 0.05, 0.08, 0.05, parent_id=fridge.object_id)
    table = _obj("DiningTable", 3.0, 1.5, 0.0, 1.4, 0.76, 0.9, facing=0.0)
    mug = _obj("Mug", 2.7, 1.5, 0.76, 0.13, 0.1, 0.09, parent_id=table.object_id, is_dirty=True)
    potato = _obj("Potato", 3.3, 1.5, 0.76, 0.08, 0.08, 0.12, parent_id=table.object_id)
    lamp = _obj("FloorLamp", 4.7, 0.3, 0.0, 0.4, 1.8, 0.4)
    house = House(
        house_id="test-kitchen",
        bounds=(0.0, 0.0, 5.0, 5.0),
        rooms=[Room("room|0", "Kitchen", 0.0, 0.0, 5.0, 5.0)],
        walls=walls,
        objects=[counter, sink, basin, faucet, microwave, apple, knife, fridge, egg, table, mug, potato, lamp],
        reachable=[],
        start=Pose(2.5, 2.5, 0.0, 0.0),
        source={"kind": "test"},
    )
    house.reachable = compute_reachable(house, (2.5, 2.5))
    return house


@pytest.fixture
def kitchen() -> House:
    return make_kitchen()


@pytest.fixture
def env(kitchen: House) -> HouseEnv:
    e = HouseEnv(width=160, height=160)
    e.reset(kitchen)
    return e


def ids_by_type(env: HouseEnv) -> dict[str, str]:
    return {o.object_type: o.object_id for o in env.world.objects.values()}
