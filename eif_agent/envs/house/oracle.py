"""Ground-truth helpers for oracle ablations, scripted demos and tests.

Everything here reads the simulator's ground truth, so the agent must never
call it; the evaluator, the "ground-truth exploration" ablation and the
scripted demo may.
"""

from __future__ import annotations

import itertools
import math

from eif_agent.envs.base import Observation, Pose
from eif_agent.envs.house.catalog import as_basin
from eif_agent.envs.house.env import HouseEnv
from eif_agent.envs.house.scene import SceneObject

HORIZONS = (30.0, 0.0, 60.0, -30.0)


def yaw_towards(x: float, z: float, tx: float, tz: float) -> float:
    """The grid yaw (0/90/180/270) closest to the direction from (x, z) to (tx, tz)."""
    angle = math.degrees(math.atan2(tx - x, tz - z)) % 360.0
    return float(int(round(angle / 90.0)) % 4 * 90)


def find_interaction_pose(env: HouseEnv, object_id: str, max_candidates: int = 40) -> Pose | None:
    """A reachable pose from which ``object_id`` is visible and within reach, or None.

    Tries reachable positions nearest the object first, facing it, at the
    usual horizons; restores the agent's pose afterwards. Costs one render
    per candidate, which is cheap in this simulator.
    """
    obj = env.world.objects[object_id]
    saved = env.pose
    candidates = sorted(env.house.reachable, key=lambda p: obj.distance_xz(*p))
    candidates = [p for p in candidates if obj.distance_xz(*p) <= env.visibility_distance][:max_candidates]
    try:
        for x, z in candidates:
            yaw = yaw_towards(x, z, obj.x, obj.z)
            for horizon in HORIZONS:
                env.pose = Pose(x, z, yaw, horizon)
                env._render()
                if object_id in env._present.values():
                    return env.pose
        return None
    finally:
        env.pose = saved
        env._render()


def view_pose(env: HouseEnv, object_id: str) -> Pose | None:
    """A reachable pose that shows ``object_id``, or else the closed receptacle it is inside.

    For the "GT Exp." ablation: the oracle knows where a thing is, so it
    stands where it is seen, facing it. A position within a metre of it is
    not enough: across a wall, or with the agent's back to it, the walk
    shows nothing, and the oracle then did worse than the agent's own
    search. A thing shut in a fridge shows from nowhere; the fridge does,
    and the agent opens what is in front of it that can hold the thing.
    """
    pose = find_interaction_pose(env, object_id)
    obj = env.world.objects[object_id]
    while pose is None and obj.parent_id is not None:
        obj = env.world.objects[obj.parent_id]
        spec = env.world.catalog.get(obj.object_type)
        if spec.openable and spec.contain == "in" and not obj.is_open:
            pose = find_interaction_pose(env, obj.object_id)
    return pose


def go_to_object(env: HouseEnv, object_id: str) -> Observation | None:
    """Teleport to an interaction pose for ``object_id`` (oracle navigation)."""
    pose = find_interaction_pose(env, object_id)
    if pose is None:
        return None
    return env.step("Teleport", position={"x": pose.x, "y": 0.9, "z": pose.z}, rotation=pose.yaw, horizon=pose.horizon)


_STEPS = {0.0: (0.0, 0.25), 90.0: (0.25, 0.0), 180.0: (0.0, -0.25), 270.0: (-0.25, 0.0)}


def grid_path(env: HouseEnv, goal: tuple[float, float]) -> list[tuple[float, float]]:
    """Shortest 4-connected path over the reachable grid from the agent to ``goal`` (BFS)."""
    from collections import deque

    reachable = {(round(x, 2), round(z, 2)) for x, z in env.house.reachable}
    start = (round(env.pose.x, 2), round(env.pose.z, 2))
    goal = (round(goal[0], 2), round(goal[1], 2))
    prev: dict[tuple[float, float], tuple[float, float] | None] = {start: None}
    queue = deque([start])
    while queue:
        cur = queue.popleft()
        if cur == goal:
            break
        for dx, dz in _STEPS.values():
            nxt = (round(cur[0] + dx, 2), round(cur[1] + dz, 2))
            if nxt in reachable and nxt not in prev:
                prev[nxt] = cur
                queue.append(nxt)
    if goal not in prev:
        return []
    path = [goal]
    while prev[path[-1]] is not None:
        path.append(prev[path[-1]])  # type: ignore[arg-type]
    return path[::-1]


def path_actions(path: list[tuple[float, float]], yaw: float, final_yaw: float | None = None) -> list[str]:
    """MoveAhead/RotateLeft/RotateRight actions that walk ``path`` starting at ``yaw``."""
    actions: list[str] = []

    def turn(cur: float, want: float) -> float:
        diff = (want - cur) % 360.0
        if diff == 90.0:
            actions.append("RotateRight")
        elif diff == 270.0:
            actions.append("RotateLeft")
        elif diff == 180.0:
            actions.extend(["RotateRight", "RotateRight"])
        return want

    for (x0, z0), (x1, z1) in itertools.pairwise(path):
        want = yaw_towards(x0, z0, x1, z1)
        yaw = turn(yaw, want)
        actions.append("MoveAhead")
    if final_yaw is not None:
        turn(yaw, final_yaw)
    return actions


def class_objects(env: HouseEnv, classes: list[str]) -> list[SceneObject]:
    """Every object of these classes (case-insensitive) still in the house, seen or not.

    For the "GT Exp." ablation only: the paper's script collects all same-type
    objects in the house from metadata, whether seen or not (paper-code-spec §5).
    """
    want = {as_basin(c).lower() for c in classes if c.strip()}
    return [o for o in env.world.objects.values()
            if o.object_type.lower() in want and not o.removed and not o.is_picked_up]
