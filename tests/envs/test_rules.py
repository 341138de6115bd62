"""Each action rule of the embedded simulator, and each of its failure messages."""

from __future__ import annotations

import numpy as np
import pytest

from eif_agent.envs.base import Pose
from eif_agent.envs.house.env import HouseEnv
from eif_agent.envs.house.oracle import go_to_object
from eif_agent.errors import InvalidActionError, InvalidArgumentError, InvalidStateError

from .conftest import ids_by_type


def goto(env: HouseEnv, oid: str) -> None:
    obs = go_to_object(env, oid)
    assert obs is not None and obs.last_action_success, f"no interaction pose for {oid}"
    assert oid in obs.segments.values()


def test_reset_observation_contract(env: HouseEnv) -> None:
    obs = env.reset(env.house)
    assert obs.rgb.shape == (160, 160, 3) and obs.rgb.dtype == np.uint8
    assert obs.depth.shape == (160, 160) and obs.depth.dtype == np.float32
    assert obs.instance.shape == (160, 160) and obs.instance.dtype == np.int32
    assert obs.last_action_success and obs.error_message == ""
    assert obs.intrinsics.fx == pytest.approx(80.0)  # hfov 90 -> f = W/2
    assert 1.5 <= obs.intrinsics.camera_height <= 1.6
    assert set(obs.segments) == set(np.unique(obs.instance)) - {0}
    fields = obs.objects[0]
    for key in ("objectId", "objectType", "visible", "position", "isOpen", "isToggled", "isSliced",
                "isCooked", "isDirty", "isFilledWithLiquid", "parentReceptacles", "receptacleObjectIds"):
        assert key in fields


def test_unknown_action_and_bad_arguments_raise(env: HouseEnv) -> None:
    with pytest.raises(InvalidActionError, match="moveahead"):
        env.step("moveahead")
    with pytest.raises(InvalidActionError, match="Fly"):
        env.step("Fly")
    with pytest.raises(InvalidArgumentError, match="objectId"):
        env.step("PickupObject")
    with pytest.raises(InvalidArgumentError, match="does not take"):
        env.step("MoveAhead", speed=3)
    with pytest.raises(InvalidArgumentError, match="string"):
        env.step("OpenObject", objectId=5)
    with pytest.raises(InvalidArgumentError, match="multiple of 90"):
        env.step("RotateLeft", degrees=45)
    with pytest.raises(InvalidArgumentError, match="multiple"):
        env.step("MoveAhead", moveMagnitude=0.1)


def test_unknown_object_id_is_a_returned_failure(env: HouseEnv) -> None:
    obs = env.step("PickupObject", objectId="Banana|+01.00|+00.00|+01.00")
    assert not obs.last_action_success
    assert "Object ID appears to be invalid" in obs.error_message


def test_moves_rotations_and_collisions(env: HouseEnv) -> None:
    start = env.pose
    obs = env.step("MoveAhead")
    assert obs.last_action_success and obs.pose.z == pytest.approx(start.z + 0.25)
    obs = env.step("RotateRight")
    assert obs.pose.yaw == 90.0
    obs = env.step("MoveAhead")
    assert obs.pose.x == pytest.approx(start.x + 0.25)
    obs = env.step("MoveLeft")  # facing +x, left is +z
    assert obs.pose.z == pytest.approx(start.z + 0.5)
    obs = env.step("MoveBack")
    assert obs.pose.x == pytest.approx(start.x)
    # walk into the east wall until blocked
    for _ in range(40):
        obs = env.step("MoveAhead")
        if not obs.last_action_success:
            break
    assert not obs.last_action_success
    assert obs.error_message.endswith("is blocking Agent 0 from moving 0")
    before = env.pose
    env.step("MoveAhead")
    assert env.pose == before  # a failed move changes nothing


def test_blocked_by_furniture_names_it(env: HouseEnv, kitchen) -> None:
    # the table spans x 2.3-3.7, z 1.05-1.95; walk south from (3.0, 2.5) into it
    env.step("Teleport", position={"x": 3.0, "y": 0.9, "z": 2.5}, rotation=180, horizon=0)
    msgs = [env.step("MoveAhead").error_message for _ in range(3)]
    assert any(m.startswith("DiningTable|") for m in msgs)


def test_look_limits(env: HouseEnv) -> None:
    env.step("LookDown")
    env.step("LookDown")
    assert env.pose.horizon == 60.0
    obs = env.step("LookDown")
    assert not obs.last_action_success and "below" in obs.error_message and env.pose.horizon == 60.0
    for _ in range(3):
        env.step("LookUp")
    assert env.pose.horizon == -30.0
    obs = env.step("LookUp")
    assert not obs.last_action_success and env.pose.horizon == -30.0


def test_teleport_and_reachable_positions(env: HouseEnv) -> None:
    obs = env.step("GetReachablePositions")
    points = obs.action_return
    assert len(points) == len(env.house.reachable) and {"x", "y", "z"} <= set(points[0])
    target = env.house.reachable[-1]
    obs = env.step("Teleport", position={"x": target[0], "y": 0.9, "z": target[1]}, rotation=270, horizon=30)
    assert obs.last_action_success and (obs.pose.x, obs.pose.z) == target and obs.pose.yaw == 270
    obs = env.step("Teleport", position={"x": 0.5, "y": 0.9, "z": 2.5})  # inside the fridge
    assert not obs.last_action_success and "not a reachable position" in obs.error_message
    with pytest.raises(InvalidArgumentError):
        env.step("Teleport", position={"x": "a"})


def test_pickup_rules(env: HouseEnv) -> None:
    ids = ids_by_type(env)
    apple = ids["Apple"]
    env.step("Teleport", position={"x": 2.5, "y": 0.9, "z": 1.0}, rotation=180, horizon=0)  # facing away
    obs = env.step("PickupObject", objectId=apple)
    assert not obs.last_action_success and "not interactable" in obs.error_message
    goto(env, apple)
    obs = env.step("PickupObject", objectId=ids["CounterTop"])
    assert not obs.last_action_success and "Pickupable" in obs.error_message
    obs = env.step("PickupObject", objectId=apple)
    assert obs.last_action_success
    assert obs.inventory == [{"objectId": apple, "objectType": "Apple"}]
    assert apple not in obs.segments.values()  # held objects are not drawn
    meta = {o["objectId"]: o for o in obs.objects}
    assert meta[apple]["isPickedUp"] and meta[apple]["parentReceptacles"] is None
    assert apple not in (meta[ids["CounterTop"]]["receptacleObjectIds"] or [])
    goto(env, ids["Knife"])
    obs = env.step("PickupObject", objectId=ids["Knife"])
    assert not obs.last_action_success and "Agent hand has something in it already" in obs.error_message


def test_reach_limit(env: HouseEnv) -> None:
    ids = ids_by_type(env)
    # stand 2.3 m from the fridge, facing it: visible in the frame but out of reach
    env.step("Teleport", position={"x": 3.0, "y": 0.9, "z": 2.5}, rotation=270, horizon=0)
    obs = env.step("OpenObject", objectId=ids["Fridge"])
    assert ids["Fridge"] in obs.segments.values()
    assert not obs.last_action_success and "visibilityDistance" in obs.error_message
    meta = {o["objectId"]: o for o in obs.objects}
    assert not meta[ids["Fridge"]]["visible"]


def test_closed_fridge_hides_contents_and_cools(env: HouseEnv) -> None:
    ids = ids_by_type(env)
    fridge, egg = ids["Fridge"], ids["Egg"]
    goto(env, fridge)
    env.step("Teleport", position={"x": 1.25, "y": 0.9, "z": 2.5}, rotation=270, horizon=30)
    obs = env.step("Pass")
    assert fridge in obs.segments.values() and egg not in obs.segments.values()
    obs = env.step("PickupObject", objectId=egg)
    assert not obs.last_action_success
    obs = env.step("OpenObject", objectId=fridge)
    assert obs.last_action_success and egg in obs.segments.values()
    obs = env.step("OpenObject", objectId=fridge)
    assert not obs.last_action_success and "already open" in obs.error_message
    obs = env.step("PickupObject", objectId=egg)
    assert obs.last_action_success
    obs = env.step("PutObject", objectId=fridge)
    assert obs.last_action_success
    obs = env.step("CloseObject", objectId=fridge)
    assert obs.last_action_success and egg not in obs.segments.values()
    assert egg in env.world.cooled and env.world.objects[egg].temperature == "Cold"


def test_put_rules(env: HouseEnv) -> None:
    ids = ids_by_type(env)
    obs = env.step("PutObject", objectId=ids["CounterTop"])
    assert not obs.last_action_success and "Nothing" in obs.error_message
    goto(env, ids["Apple"])
    env.step("PickupObject", objectId=ids["Apple"])
    goto(env, ids["FloorLamp"])
    obs = env.step("PutObject", objectId=ids["FloorLamp"])
    assert not obs.last_action_success and "NOT a receptacle" in obs.error_message
    goto(env, ids["Microwave"])
    obs = env.step("PutObject", objectId=ids["Microwave"])
    assert not obs.last_action_success and "closed" in obs.error_message
    goto(env, ids["Mug"])
    obs = env.step("PutObject", objectId=ids["Mug"])  # an apple does not go in a mug
    assert not obs.last_action_success and "not a valid Object Type" in obs.error_message
    obs = env.step("PutObject", objectId=ids["DiningTable"])
    assert obs.last_action_success and not obs.inventory
    apple = env.world.objects[ids["Apple"]]
    table = env.world.objects[ids["DiningTable"]]
    assert apple.parent_id == table.object_id and apple.y == pytest.approx(table.top)
    assert table.contains_xz(apple.x, apple.z)


def test_heat_in_microwave(env: HouseEnv) -> None:
    ids = ids_by_type(env)
    mw, potato = ids["Microwave"], ids["Potato"]
    goto(env, potato)
    env.step("PickupObject", objectId=potato)
    goto(env, mw)
    assert env.step("OpenObject", objectId=mw).last_action_success
    assert env.step("PutObject", objectId=mw).last_action_success
    assert potato not in env.world.heated  # being inside is not being heated
    assert env.step("CloseObject", objectId=mw).last_action_success
    obs = env.step("ToggleObjectOn", objectId=mw)
    assert obs.last_action_success
    assert potato in env.world.heated
    p = env.world.objects[potato]
    assert p.is_cooked and p.temperature == "Hot"
    obs = env.step("OpenObject", objectId=mw)
    assert not obs.last_action_success and obs.error_message == "Target must be OFF to open!"
    obs = env.step("ToggleObjectOn", objectId=mw)
    assert obs.error_message == "can't toggle object on if it's already on!"
    assert env.step("ToggleObjectOff", objectId=mw).last_action_success
    obs = env.step("ToggleObjectOff", objectId=mw)
    assert obs.error_message == "can't toggle object off if it's already off!"


def test_clean_in_sink(env: HouseEnv) -> None:
    ids = ids_by_type(env)
    mug, basin, faucet = ids["Mug"], ids["SinkBasin"], ids["Faucet"]
    goto(env, mug)
    env.step("PickupObject", objectId=mug)
    goto(env, basin)
    assert env.step("PutObject", objectId=basin).last_action_success
    assert mug not in env.world.cleaned and env.world.objects[mug].is_dirty
    goto(env, faucet)
    obs = env.step("ToggleObjectOn", objectId=faucet)
    assert obs.last_action_success
    m = env.world.objects[mug]
    assert mug in env.world.cleaned and not m.is_dirty and m.is_filled


def test_what_is_put_in_a_basin_rests_on_it_and_shows(env: HouseEnv) -> None:
    """A basin is drawn as a solid slab: contents inside it would be hidden from everywhere."""
    ids = ids_by_type(env)
    mug, basin = ids["Mug"], ids["SinkBasin"]
    goto(env, mug)
    env.step("PickupObject", objectId=mug)
    goto(env, basin)
    assert env.step("PutObject", objectId=basin).last_action_success
    w = env.world
    assert w.objects[mug].y == pytest.approx(w.objects[basin].top)
    assert mug in env.step("Pass").segments.values()  # in the frame of the pose that put it
    goto(env, mug)


def test_a_put_in_a_sink_goes_into_its_basin(env: HouseEnv) -> None:
    """ProcTHOR's Sink is the receptacle (the SinkBasin part is ALFRED's); the basin covers most of the
    sink's top, so a put on the sink itself found no room and failed (hard_dev 5)."""
    ids = ids_by_type(env)
    mug, sink, basin, faucet = ids["Mug"], ids["Sink"], ids["SinkBasin"], ids["Faucet"]
    goto(env, faucet)
    assert env.step("ToggleObjectOn", objectId=faucet).last_action_success
    goto(env, mug)
    env.step("PickupObject", objectId=mug)
    goto(env, sink)
    obs = env.step("PutObject", objectId=sink)
    assert obs.last_action_success, obs.error_message
    w = env.world
    assert w.objects[mug].parent_id == basin and "SinkBasin" in w.ever_in[mug]
    assert mug in w.cleaned  # the water was running: the basin rule applies as to a put in the basin


def test_toggle_rules(env: HouseEnv) -> None:
    ids = ids_by_type(env)
    goto(env, ids["FloorLamp"])
    obs = env.step("ToggleObjectOn", objectId=ids["FloorLamp"])
    assert obs.last_action_success and env.world.objects[ids["FloorLamp"]].is_toggled
    goto(env, ids["DiningTable"])
    obs = env.step("ToggleObjectOn", objectId=ids["DiningTable"])
    assert not obs.last_action_success and obs.error_message == "object is not toggleable"


def test_slice_rules(env: HouseEnv) -> None:
    ids = ids_by_type(env)
    apple = ids["Apple"]
    goto(env, apple)
    obs = env.step("SliceObject", objectId=apple)
    assert not obs.last_action_success and obs.error_message == "Agent should be holding a knife before slicing."
    goto(env, ids["Knife"])
    env.step("PickupObject", objectId=ids["Knife"])
    obs = env.step("SliceObject", objectId=ids["CounterTop"])
    assert not obs.last_action_success and "CanBeSliced" in obs.error_message
    goto(env, apple)
    obs = env.step("SliceObject", objectId=apple)
    assert obs.last_action_success
    slices = [o for o in env.world.objects if o.startswith(apple + "|AppleSliced_")]
    assert len(slices) >= 2
    assert any(s in obs.segments.values() for s in slices)
    meta = {o["objectId"]: o for o in obs.objects}
    assert meta[apple]["isSliced"]
    assert all(meta[s]["pickupable"] for s in slices)
    obs = env.step("PickupObject", objectId=apple)
    assert not obs.last_action_success  # the whole apple is gone


def test_movable_receptacle_carries_contents(env: HouseEnv) -> None:
    ids = ids_by_type(env)
    # put the knife in the mug, carry the mug to the counter
    goto(env, ids["Knife"])
    env.step("PickupObject", objectId=ids["Knife"])
    goto(env, ids["Mug"])
    assert env.step("PutObject", objectId=ids["Mug"]).last_action_success
    assert env.step("PickupObject", objectId=ids["Mug"]).last_action_success
    goto(env, ids["CounterTop"])
    assert env.step("PutObject", objectId=ids["CounterTop"]).last_action_success
    mug = env.world.objects[ids["Mug"]]
    knife = env.world.objects[ids["Knife"]]
    assert knife.parent_id == mug.object_id and mug.contains_xz(knife.x, knife.z)
    assert knife.y == pytest.approx(env.world.rest_height(mug))


def test_state_round_trip_is_exact(env: HouseEnv) -> None:
    ids = ids_by_type(env)
    goto(env, ids["Apple"])
    env.step("PickupObject", objectId=ids["Apple"])
    env.step("RotateLeft")
    state = env.get_state()
    obs_a = env.step("Pass")
    other = HouseEnv(width=160, height=160)
    obs_b = other.set_state(state)
    assert other.get_state() == state
    assert np.array_equal(obs_a.rgb, obs_b.rgb) and np.array_equal(obs_a.depth, obs_b.depth)
    import json

    assert json.loads(json.dumps(state)) == state
    with pytest.raises(InvalidStateError):
        other.set_state({"format": "nope"})
    broken = dict(state)
    broken["world"] = {"objects": "x"}
    with pytest.raises(InvalidStateError):
        other.set_state(broken)


def test_determinism_byte_for_byte(kitchen) -> None:
    actions = ["MoveAhead", "RotateLeft", "LookDown", "MoveAhead", "RotateRight", "RotateRight", "MoveAhead"]

    def run() -> list[bytes]:
        e = HouseEnv(width=96, height=96)
        out = [e.reset(kitchen).rgb.tobytes()]
        for a in actions:
            o = e.step(a)
            out += [o.rgb.tobytes(), o.depth.tobytes(), o.instance.tobytes(), repr(list(o.objects)).encode()]
        return out

    assert run() == run()


def test_start_pose_must_be_reachable(kitchen) -> None:
    with pytest.raises(InvalidArgumentError):
        HouseEnv(width=64, height=64).reset(kitchen, Pose(0.5, 2.5))


def _house_with(object_type: str):
    from eif_agent.envs.house.procedural import generate_house

    for seed in range(50):
        house = generate_house(seed)
        if any(o.object_type == object_type for o in house.objects):
            return house
    raise AssertionError(f"no {object_type} in 50 generated houses")


def test_drawers_slide_out_and_show_their_contents() -> None:
    from dataclasses import replace

    from eif_agent.envs.house.scene import SceneObject

    house = _house_with("Drawer")
    drawer = next(o for o in house.objects if o.object_type == "Drawer")
    phone = SceneObject("CellPhone|test", "CellPhone", drawer.x, drawer.z, drawer.y + 0.02, 0.07, 0.01, 0.14,
                        parent_id=drawer.object_id)
    house = replace(house, objects=[*house.objects, phone])
    env = HouseEnv(width=128, height=128)
    env.reset(house)
    goto(env, drawer.object_id)
    assert phone.object_id not in env.step("Pass").segments.values()
    before = (env.world.objects[drawer.object_id].x, env.world.objects[drawer.object_id].z)
    obs = env.step("OpenObject", objectId=drawer.object_id)
    assert obs.last_action_success
    moved = env.world.objects[drawer.object_id]
    assert (moved.x, moved.z) != before
    assert env.world.objects[phone.object_id].x - moved.x == pytest.approx(phone.x - before[0])
    assert not env.world.is_hidden(env.world.objects[phone.object_id])
    assert env.step("CloseObject", objectId=drawer.object_id).last_action_success
    closed = env.world.objects[drawer.object_id]
    assert (closed.x, closed.z) == pytest.approx(before)


def test_open_doorways_are_frames_you_can_see_through(kitchen) -> None:
    from dataclasses import replace

    from eif_agent.envs.house.geometry import object_boxes
    from eif_agent.envs.house.navgrid import blocks_walking
    from eif_agent.envs.house.scene import SceneObject
    from eif_agent.envs.house.world import World

    door = SceneObject("Doorway|test", "Doorway", 2.5, 0.0, 0.0, 1.0, 2.1, 0.1, is_open=True)
    world = World(replace(kitchen, objects=[*kitchen.objects, door]))
    boxes = object_boxes(world, world.objects["Doorway|test"])
    assert len(boxes) == 3 and not blocks_walking(door)
    # the middle of the passage, below the lintel, is in no box
    assert not any(b[0] <= 2.5 <= b[3] and b[1] <= 1.0 <= b[4] for b in boxes)
    assert blocks_walking(replace(door, is_open=False))


def test_a_jamb_on_reachable_floor_is_not_drawn(kitchen) -> None:
    """A rebuilt house's door box and reachable grid disagree: a jamb where the agent may walk would
    be an obstacle only the camera sees, so it is left out (the lintel stays)."""
    from dataclasses import replace

    from eif_agent.envs.house.geometry import build_scene_arrays, object_boxes
    from eif_agent.envs.house.scene import SceneObject
    from eif_agent.envs.house.world import World

    door = SceneObject("Doorway|test", "Doorway", 2.5, 0.0, 0.0, 1.0, 2.1, 0.1, is_open=True)
    house = replace(kitchen, objects=[*kitchen.objects, door], reachable=[*kitchen.reachable, (2.0, 0.15)])
    world = World(house)
    floor = np.asarray(house.reachable, dtype=float)
    boxes = object_boxes(world, world.objects["Doorway|test"], floor)
    assert len(boxes) == 2  # the east jamb and the lintel
    assert boxes[0][0] == pytest.approx(2.94) and boxes[-1][1] > 1.9
    assert len(object_boxes(world, world.objects["Doorway|test"])) == 3  # no floor given: the whole frame
    drawn = build_scene_arrays(world).boxes.tolist()
    assert not any(b[0] == pytest.approx(2.0) and b[3] == pytest.approx(2.06) for b in drawn)


def test_old_observations_keep_describing_their_moment(env: HouseEnv) -> None:
    ids = ids_by_type(env)
    goto(env, ids["Apple"])
    before = env.step("Pass")
    env.step("PickupObject", objectId=ids["Apple"])
    env.step("RotateLeft")
    meta = {o["objectId"]: o for o in before.objects}  # read only now, after the world changed
    assert not meta[ids["Apple"]]["isPickedUp"] and meta[ids["Apple"]]["visible"]
    assert meta[ids["Apple"]]["parentReceptacles"] == [ids["CounterTop"]]


def _overlap_xz(a: tuple[float, float, float, float], b: tuple[float, float, float, float]) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def test_a_put_never_lands_inside_an_object_standing_over_the_receptacle(env: HouseEnv) -> None:
    """hard_dev 48: a faucet is the sink's child, not its basin's, so only the basin's own children were
    avoided, and a potato put into a floor-level basin came to rest inside the faucet's box, where no
    pose could see it. AI2-THOR's physics lets no put overlap another collider."""
    from eif_agent.envs.house.interactions import find_placement, put

    ids = ids_by_type(env)
    w = env.world
    basin, faucet, mug = w.objects[ids["SinkBasin"]], w.objects[ids["Faucet"]], w.objects[ids["Mug"]]
    faucet.z = 4.72  # its box now reaches over the back of the basin, below and above the rest height
    assert faucet.object_id not in w.children(basin.object_id) and faucet.y < w.rest_height(basin) < faucet.top
    spot = find_placement(w, mug, basin, near=(faucet.x, faucet.z))
    assert spot is not None
    box = (spot[0] - mug.size_x / 2, spot[1] - mug.size_z / 2, spot[0] + mug.size_x / 2, spot[1] + mug.size_z / 2)
    assert not _overlap_xz(box, faucet.footprint())
    assert basin.contains_xz(*spot)

    goto(env, mug.object_id)
    env.step("PickupObject", objectId=mug.object_id)
    faucet.size_x, faucet.size_z, faucet.z = 0.6, 0.5, basin.z  # over the whole basin: no room at all
    assert put(w, basin.object_id, (basin.x, basin.z - 1.0)) == "No valid positions to place object found"
    assert w.held == mug.object_id and mug.is_picked_up  # a failed rule changes nothing


def test_an_object_high_above_the_receptacle_is_no_obstacle(env: HouseEnv) -> None:
    """Only the slab the put object would fill counts: a lamp shade far above a table does not block it."""
    from eif_agent.envs.house.interactions import find_placement

    w = env.world
    ids = ids_by_type(env)
    table, apple = w.objects[ids["DiningTable"]], w.objects[ids["Apple"]]
    lamp = w.objects[ids["FloorLamp"]]
    lamp.x, lamp.z, lamp.y, lamp.size_y = table.x, table.z, table.top + 0.5, 0.3  # hanging over the whole table
    assert find_placement(w, apple, table, near=(table.x, table.z)) == pytest.approx((table.x, table.z))
    lamp.y = table.top + 0.05  # low enough to meet the apple's height: the apple goes beside it
    x, z = find_placement(w, apple, table, near=(table.x, table.z))
    box = (x - apple.size_x / 2, z - apple.size_z / 2, x + apple.size_x / 2, z + apple.size_z / 2)
    assert table.contains_xz(x, z) and not _overlap_xz(box, lamp.footprint())


def test_an_opened_box_shows_its_contents_from_any_side(kitchen) -> None:
    """A cardboard Box opens its flaps on top (AI2-THOR), not at the side it faces like a fridge: seen
    from its back, the vase inside showed only after this rule (val_long_large_s7:5, a key chain in a
    box on a dresser facing away from the agent)."""
    from dataclasses import replace

    from eif_agent.envs.house.geometry import object_boxes

    from .conftest import _obj

    table = next(o for o in kitchen.objects if o.object_type == "DiningTable")
    box = _obj("Box", 3.0, 1.6, table.top, 0.4, 0.28, 0.4, parent_id=table.object_id, facing=0.0)
    vase = _obj("Vase", 3.0, 1.6, table.top + 0.02, 0.12, 0.2, 0.12, parent_id=box.object_id)
    env = HouseEnv(width=160, height=160)
    env.reset(replace(kitchen, objects=[*kitchen.objects, box, vase]))
    behind = env.step("TeleportFull", position={"x": 3.0, "z": 0.5}, rotation=0.0, horizon=30)  # at its -z back
    assert behind.last_action_success and vase.object_id not in behind.segments.values()
    opened = env.step("OpenObject", objectId=box.object_id)
    assert opened.last_action_success and vase.object_id in opened.segments.values()
    w = env.world
    tops = [b for b in object_boxes(w, w.objects[box.object_id]) if b[1] > box.y + 0.1 and b[4] >= box.top - 1e-6
            and b[3] - b[0] > 0.3 and b[5] - b[2] > 0.3]
    assert tops == []  # no roof
    fridge = next(o for o in w.objects.values() if o.object_type == "Fridge")
    fridge.is_open = True
    assert any(b[1] > fridge.y + 0.5 and b[3] - b[0] > 0.5 and b[5] - b[2] > 0.5 for b in object_boxes(w, fridge))
