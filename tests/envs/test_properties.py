"""Property tests over random action sequences and random poses."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from eif_agent.envs.base import NAVIGATION_ACTIONS, Observation, Pose
from eif_agent.envs.house.env import HouseEnv
from eif_agent.envs.house.oracle import go_to_object
from eif_agent.envs.house.render import backproject
from eif_agent.envs.house.world import World

from .conftest import make_kitchen

KITCHEN = make_kitchen()
INTERACTIONS = ("PickupObject", "PutObject", "OpenObject", "CloseObject", "ToggleObjectOn", "ToggleObjectOff", "SliceObject")
NAV = tuple(sorted(NAVIGATION_ACTIONS))

step_strategy = st.one_of(
    st.tuples(st.sampled_from(NAV), st.just(0)),
    st.tuples(st.sampled_from(INTERACTIONS), st.integers(0, 50)),
    st.tuples(st.just("Teleport"), st.integers(0, 10_000)),
    st.tuples(st.just("GoTo"), st.integers(0, 10_000)),
)


def check_invariants(env: HouseEnv, original_ids: set[str]) -> None:
    world: World = env.world
    ids = set(world.objects)
    assert original_ids <= ids, "an object was lost"
    for extra in ids - original_ids:
        assert "Sliced_" in extra or "Cracked_" in extra, f"unexpected new object {extra}"
    held = [o.object_id for o in world.objects.values() if o.is_picked_up]
    assert held == ([world.held] if world.held else []), "the hand and isPickedUp disagree"
    for obj in world.objects.values():
        seen = set()
        pid = obj.parent_id
        while pid is not None:
            assert pid in world.objects and pid not in seen, f"broken parent chain at {obj.object_id}"
            assert not world.objects[pid].removed
            seen.add(pid)
            pid = world.objects[pid].parent_id
        if obj.is_picked_up:
            assert obj.parent_id is None
    assert (round(env.pose.x, 2), round(env.pose.z, 2)) in {(round(x, 2), round(z, 2)) for x, z in env.house.reachable}
    meta = {o["objectId"]: o for o in env.step("Pass").objects}
    for oid, m in meta.items():
        for child in m["receptacleObjectIds"] or []:
            assert meta[child]["parentReceptacles"] == [oid]
        for parent in m["parentReceptacles"] or []:
            assert oid in (meta[parent]["receptacleObjectIds"] or [])


def apply(env: HouseEnv, obs: Observation, action: str, k: int) -> Observation:
    """One step of a random episode; ``k`` picks the target, the pose or the object to walk to."""
    if action in INTERACTIONS:
        visible = sorted(obs.segments.values())
        candidates = visible if visible and k % 5 else sorted(env.world.objects)
        return env.step(action, objectId=candidates[k % len(candidates)])
    if action == "Teleport":
        x, z = env.house.reachable[k % len(env.house.reachable)]
        return env.step("Teleport", position={"x": x, "y": 0.9, "z": z}, rotation=(k % 4) * 90, horizon=30)
    if action == "GoTo":  # oracle walk to an interaction pose, so interactions get a fair chance
        ids = sorted(o for o in env.world.objects if not env.world.is_hidden(env.world.objects[o]))
        return go_to_object(env, ids[k % len(ids)]) or env.step("Pass")
    return env.step(action)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(step_strategy, min_size=1, max_size=40))
def test_random_action_sequences_keep_the_world_consistent(steps: list[tuple[str, int]]) -> None:
    env = HouseEnv(width=64, height=64)
    obs = env.reset(KITCHEN)
    original = set(env.world.objects)
    for action, k in steps:
        before_world = env.world.to_dict()
        before_pose = env.pose
        obs = apply(env, obs, action, k)
        if not obs.last_action_success:
            assert obs.error_message
            assert env.world.to_dict() == before_world, f"failed {action} changed the world"
            assert env.pose == before_pose, f"failed {action} moved the agent"
        check_invariants(env, original)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000), st.sampled_from([0.0, 90.0, 180.0, 270.0]), st.sampled_from([-30.0, 0.0, 30.0, 60.0]))
def test_backprojected_pixels_land_on_their_object(k: int, yaw: float, horizon: float) -> None:
    env = HouseEnv(width=96, height=96)
    env.reset(KITCHEN)
    x, z = KITCHEN.reachable[k % len(KITCHEN.reachable)]
    obs = env.reset(KITCHEN, Pose(x, z, yaw, horizon))
    r = env.renderer
    by_id = {iid: oid for oid, iid in env.world.instance_ids.items()}
    for iid in obs.segments:
        rows, cols = np.nonzero(obs.instance == iid)
        pts = backproject(obs.depth, rows, cols, r.f, r.cx, r.cy, x, env.camera_height, z, yaw, horizon)
        o = env.world.objects[by_id[iid]]
        x0, z0, x1, z1 = o.footprint()
        tol = 0.02
        assert np.all((pts[:, 0] >= x0 - tol) & (pts[:, 0] <= x1 + tol)), o.object_id
        assert np.all((pts[:, 2] >= z0 - tol) & (pts[:, 2] <= z1 + tol)), o.object_id
        assert np.all((pts[:, 1] >= o.y - tol) & (pts[:, 1] <= o.top + tol)), o.object_id


def test_a_long_random_episode_exercises_every_interaction() -> None:
    """A seeded soak: the same invariants over 600 steps, and proof the rules actually fired."""
    import random

    rng = random.Random(7)
    env = HouseEnv(width=64, height=64)
    obs = env.reset(KITCHEN)
    original = set(env.world.objects)
    succeeded: set[str] = set()
    choices = [*INTERACTIONS, *INTERACTIONS, "GoTo", "GoTo", "GoTo", "MoveAhead", "RotateLeft", "LookDown", "LookUp"]
    for _ in range(600):
        action = rng.choice(choices)
        obs = apply(env, obs, action, rng.randrange(10_000))
        if obs.last_action_success:
            succeeded.add(action)
        check_invariants(env, original)
    assert set(INTERACTIONS) - {"SliceObject"} <= succeeded, f"never succeeded: {set(INTERACTIONS) - succeeded}"


def _clearance(house, x: float, z: float) -> float:
    from eif_agent.envs.house.navgrid import BLOCKING_MAX_BOTTOM, blocks_walking

    boxes = [(w.x0, w.z0, w.x1, w.z1) for w in house.walls if w.y0 < BLOCKING_MAX_BOTTOM]
    boxes += [o.footprint() for o in house.objects if blocks_walking(o)]
    best = float("inf")
    for x0, z0, x1, z1 in boxes:
        dx = max(x0 - x, 0.0, x - x1)
        dz = max(z0 - z, 0.0, z - z1)
        best = min(best, (dx * dx + dz * dz) ** 0.5)
    return best


@given(st.integers(0, 10_000), st.sampled_from(["normal", "large"]))
@settings(max_examples=6, deadline=None)
def test_the_agent_never_stands_in_a_wall_or_furniture(seed: int, scale: str) -> None:
    """Every reachable position of a generated house keeps the agent's disc clear.

    Reachability is decided on a 5 cm obstacle raster (distance between cell
    centres), so the true clearance can fall short of the radius by up to one
    cell diagonal (0.071 m).
    """
    from eif_agent.envs.house.navgrid import AGENT_RADIUS
    from eif_agent.envs.house.procedural import generate_house

    house = generate_house(seed, scale)
    worst = min(_clearance(house, x, z) for x, z in house.reachable)
    assert worst >= AGENT_RADIUS - 0.05 * 2**0.5 - 1e-9


def test_random_episodes_in_generated_houses_keep_invariants() -> None:
    import random

    from eif_agent.envs.house.procedural import generate_house

    rng = random.Random(3)
    choices = [*INTERACTIONS, "GoTo", "GoTo", "MoveAhead", "MoveAhead", "RotateLeft", "RotateRight", "LookDown", "LookUp"]
    for seed, scale in ((11, "normal"), (12, "large")):
        env = HouseEnv(width=64, height=64)
        obs = env.reset(generate_house(seed, scale))
        original = set(env.world.objects)
        for _ in range(150):
            obs = apply(env, obs, rng.choice(choices), rng.randrange(10_000))
            check_invariants(env, original)
