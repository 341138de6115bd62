"""The ground-truth helpers of the oracle ablations: where a true object is seen from."""

from __future__ import annotations

from eif_agent.envs.house.env import HouseEnv
from eif_agent.envs.house.oracle import class_objects, view_pose
from eif_agent.graphs.ablations import oracle_locator

from .conftest import ids_by_type


def _shows(env: HouseEnv, pose, object_id: str) -> bool:
    env.step("Teleport", position={"x": pose.x, "y": 0.9, "z": pose.z}, rotation=pose.yaw, horizon=pose.horizon)
    return object_id in env.step("Pass").segments.values()


def test_view_pose_faces_the_object_and_leaves_the_agent_where_it_was(env: HouseEnv) -> None:
    mug = ids_by_type(env)["Mug"]
    before = env.pose
    pose = view_pose(env, mug)
    assert pose is not None and env.pose == before  # the search renders, then puts the agent back
    assert _shows(env, pose, mug)


def test_a_thing_shut_in_a_fridge_is_seen_through_the_fridge(env: HouseEnv) -> None:
    ids = ids_by_type(env)
    pose = view_pose(env, ids["Egg"])
    assert pose is not None and _shows(env, pose, ids["Fridge"])
    env.step("Teleport", position={"x": pose.x, "y": 0.9, "z": pose.z}, rotation=pose.yaw, horizon=pose.horizon)
    assert env.step("OpenObject", objectId=ids["Fridge"]).last_action_success  # and in reach to open it


def test_the_locator_lists_every_true_object_and_searches_a_view_only_when_asked(env: HouseEnv) -> None:
    locate = oracle_locator(env)
    sightings = locate(["mug", "Egg"])
    assert {(s.x, s.z) for s in sightings} == {(o.x, o.z) for o in class_objects(env, ["Mug", "Egg"])}
    assert all(s.view() is not None for s in sightings)
    assert locate(["Television"]) == []
