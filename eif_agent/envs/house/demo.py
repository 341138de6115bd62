"""A scripted, agent-free walk through a house: the simulator's end-to-end demo.

It reads ground truth (it is a script, not an agent): it picks a small object
and a receptacle that accepts it, walks the reachable grid to each with real
MoveAhead/Rotate/Look actions, opens what must be opened, picks up, puts
down, and writes pictures of the whole thing. Every frame is a real render
and every action goes through ``HouseEnv.step``, so the demo exercises the
same code paths an agent will.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from eif_agent.envs.base import Observation
from eif_agent.envs.house.env import HouseEnv
from eif_agent.envs.house.oracle import find_interaction_pose, grid_path, path_actions
from eif_agent.envs.house.pictures import frame_strip, save_gif, save_png
from eif_agent.envs.house.scene import House
from eif_agent.envs.house.topdown import save_topdown

PREFERRED = ("Apple", "Tomato", "Mug", "Potato", "Bread", "Book", "RemoteControl", "CellPhone", "Bowl", "Cup")


@dataclass
class DemoResult:
    house_id: str
    task: str
    actions: list[dict[str, object]] = field(default_factory=list)
    success: bool = False
    files: list[str] = field(default_factory=list)


def _choose_task(env: HouseEnv) -> tuple[str, str]:
    """(object to move, receptacle to put it in), both reachable for the script."""
    world = env.world
    smalls = [o for o in world.objects.values() if world.spec(o).pickupable and not world.is_hidden(o)]
    smalls.sort(key=lambda o: (PREFERRED.index(o.object_type) if o.object_type in PREFERRED else 99, o.object_id))
    for obj in smalls:
        if find_interaction_pose(env, obj.object_id) is None:
            continue
        targets = [
            r for r in world.objects.values()
            if world.spec(r).accepts(obj.object_type) and r.object_id != obj.parent_id
            and not world.spec(r).pickupable and not world.is_hidden(r)
        ]
        targets.sort(key=lambda r: (-(r.distance_xz(obj.x, obj.z)), r.object_id))  # farthest first: a longer walk
        for rec in targets:
            if find_interaction_pose(env, rec.object_id) is not None:
                return obj.object_id, rec.object_id
    raise RuntimeError("no pickupable object with a reachable receptacle in this house")


def run_demo(
    house: House,
    out_dir: str | Path,
    width: int = 224,
    height: int = 224,
    log: Callable[[str], None] = print,
) -> DemoResult:
    """Walk, pick, carry and place one object; write top-down, frame strip and GIF to ``out_dir``."""
    out = Path(out_dir)
    env = HouseEnv(width=width, height=height)
    obs = env.reset(house)
    obj_id, rec_id = _choose_task(env)
    task = f"move {env.world.objects[obj_id].object_type} to {env.world.objects[rec_id].object_type}"
    result = DemoResult(house.house_id, task)
    log(f"house {house.house_id}: {len(house.objects)} objects, {len(house.reachable)} reachable positions")
    log(f"task (scripted from ground truth): {task}")
    observations: list[Observation] = [obs]
    trail = [(env.pose.x, env.pose.z)]

    def do(action: str, **args: object) -> Observation:
        o = env.step(action, **args)
        observations.append(o)
        trail.append((o.pose.x, o.pose.z))
        result.actions.append({"action": action, **args, "success": o.last_action_success, "error": o.error_message})
        if action not in ("MoveAhead", "RotateLeft", "RotateRight", "LookUp", "LookDown") or not o.last_action_success:
            log(f"  step {o.step_count:3d} {action:14s} {args.get('objectId', '')}  -> "
                f"{'ok' if o.last_action_success else 'FAILED: ' + o.error_message}")
        return o

    def walk_to(target: str) -> None:
        pose = find_interaction_pose(env, target)
        if pose is None:
            raise RuntimeError(f"{target} has no interaction pose")
        actions = path_actions(grid_path(env, (pose.x, pose.z)), env.pose.yaw, pose.yaw)
        log(f"  walking {sum(a == 'MoveAhead' for a in actions) * 0.25:.2f} m to {target.split('|')[0]}")
        for a in actions:
            do(a)
        while env.pose.horizon < pose.horizon:
            do("LookDown")
        while env.pose.horizon > pose.horizon:
            do("LookUp")

    def open_if_needed(target: str) -> bool:
        spec = env.world.spec(target)
        if spec.openable and spec.contain == "in" and not env.world.objects[target].is_open:
            do("OpenObject", objectId=target)
            return True
        return False

    parent = env.world.objects[obj_id].parent_id
    walk_to(obj_id if parent is None or not env.world.spec(parent).openable else parent)
    if parent is not None:
        open_if_needed(parent)
    do("PickupObject", objectId=obj_id)
    walk_to(rec_id)
    opened = open_if_needed(rec_id)
    final = do("PutObject", objectId=rec_id)
    if opened:
        do("CloseObject", objectId=rec_id)
    result.success = final.last_action_success and env.world.objects[obj_id].parent_id == rec_id
    log(f"done in {env.step_count} steps: {'success' if result.success else 'failed'}")

    out.mkdir(parents=True, exist_ok=True)
    files = [
        save_topdown(env.world, out / "topdown.png", pose=env.pose, path=trail, title=f"{house.house_id}: {task}"),
        save_png(frame_strip(observations, max_frames=8), out / "frames.png"),
        save_gif([o.rgb for o in observations], out / "walk.gif"),
    ]
    (out / "actions.json").write_text(json.dumps({"task": task, "success": result.success, "actions": result.actions}, indent=1))
    files.append(out / "actions.json")
    result.files = [str(f) for f in files]
    for f in files:
        log(f"wrote {f}")
    return result
