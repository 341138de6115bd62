"""Interaction poses: geometry on hand-made maps, then success in the simulator.

The simulator tests build a *fully observed* map from ground truth
(rasterised wall boxes and floor-standing objects, plus a top-height layer),
give :func:`interaction_pose` each object's true box as the "estimate",
teleport the agent to the pose and check what the simulator itself checks
for an interaction: the object is drawn in the frame and within 1.5 m. That
map building is test-only code; the pose code never sees ground truth.

A failure is counted against "visible" objects only when the ground-truth
oracle (``oracle.find_interaction_pose``, a render-and-check search over
the reachable set) can see the object from somewhere: some objects (a key
chain flat in a box, a pan behind a slit in a rebuilt wall) are invisible
from every reachable pose, and returning None for them is right.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from eif_agent.envs.base import Pose
from eif_agent.envs.house.env import VISIBILITY_DISTANCE, HouseEnv
from eif_agent.envs.house.navgrid import BLOCKING_MAX_BOTTOM, blocks_walking
from eif_agent.envs.house.oracle import find_interaction_pose
from eif_agent.envs.house.procedural import generate_house
from eif_agent.envs.house.scene import House, SceneObject
from eif_agent.envs.house.world import World
from eif_agent.mapping.grid import MapGrid
from eif_agent.mapping.navigation import NavGrid, Navigator, horizon_actions
from eif_agent.mapping.poses import InteractionPose, Support, interaction_pose, plan_interaction

CATEGORIES = ("furniture", "surface", "inside", "part")


# -------------------------------------------------------------- hand-made maps
def fill(
    a: np.ndarray, grid: MapGrid, box: tuple[float, float, float, float], value: float | bool
) -> None:
    """Set (bool) or raise to (float) every cell the box touches: obstacles round outwards."""
    x0, z0, x1, z1 = box
    res = grid.resolution
    c0 = int(np.floor((x0 - grid.x0) / res + 1e-6))
    r0 = int(np.floor((z0 - grid.z0) / res + 1e-6))
    c1 = max(int(np.ceil((x1 - grid.x0) / res - 1e-6)), c0 + 1)
    r1 = max(int(np.ceil((z1 - grid.z0) / res - 1e-6)), r0 + 1)
    sl = (slice(max(r0, 0), max(r1, 0)), slice(max(c0, 0), max(c1, 0)))
    if isinstance(value, bool):
        a[sl] = value
    else:
        a[sl] = np.fmax(a[sl], value)


@dataclass
class Scene:
    """A hand-made map: occupancy, explored, heights, lattice."""

    grid: MapGrid
    occ: np.ndarray
    height: np.ndarray
    exp: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.exp = np.ones(self.grid.shape, dtype=bool)

    def box(self, fp: tuple[float, float, float, float], top: float) -> None:
        fill(self.occ, self.grid, fp, True)
        fill(self.height, self.grid, fp, top)

    def navgrid(self) -> NavGrid:
        return NavGrid.from_map(self.occ, self.exp, self.grid, unknown="pessimistic")


def room(w: float = 6.0, d: float = 6.0) -> Scene:
    grid = MapGrid(-0.5, -0.5, int(round((d + 1) / 0.05)), int(round((w + 1) / 0.05)), 0.05)
    s = Scene(grid, np.zeros(grid.shape, dtype=bool), np.full(grid.shape, np.nan))
    for fp in (
        (-0.1, -0.1, w + 0.1, 0.0),
        (-0.1, d, w + 0.1, d + 0.1),
        (-0.1, 0.0, 0.0, d),
        (w, 0.0, w + 0.1, d),
    ):
        s.box(fp, 2.5)
    return s


def project_centre(pose: InteractionPose, point: tuple[float, float, float]) -> tuple[float, float]:
    """(u, v) of a point in a 90° camera at the pose, as tangents (|u|, |v| <= 1 is in the frame)."""
    yaw, pitch = math.radians(pose.yaw), math.radians(pose.horizon)
    dx, dy, dz = point[0] - pose.x, point[1] - 1.576, point[2] - pose.z
    xr = dx * math.cos(yaw) - dz * math.sin(yaw)
    zf = dx * math.sin(yaw) + dz * math.cos(yaw)
    zc = zf * math.cos(pitch) - dy * math.sin(pitch)
    yc = dy * math.cos(pitch) + zf * math.sin(pitch)
    return xr / zc, yc / zc


def test_pose_for_an_apple_on_a_table_is_in_reach_in_view_and_not_too_close() -> None:
    s = room()
    table = (2.3, 2.6, 3.7, 3.4)
    s.box(table, 0.76)
    apple = (2.95, 2.95, 3.05, 3.05)
    ng = s.navgrid()
    pose = interaction_pose(
        apple, (0.76, 0.86), ng, s.occ, s.grid, obstacle_height=s.height, start_xz=(1.0, 1.0)
    )
    assert pose is not None
    assert 0.6 <= pose.distance <= 1.0  # the preferred band is reachable here
    u, v = project_centre(pose, (3.0, 0.81, 3.0))
    assert abs(u) < 0.1 and abs(v) < 0.6  # faces it, roughly centred vertically
    assert pose.horizon in (30.0, 60.0)  # a low object: look down
    # without heights the table blocks a 2D sight line; the table is the support
    flat = interaction_pose(
        apple, (0.76, 0.86), ng, s.occ, s.grid, support=Support(table), start_xz=(1.0, 1.0)
    )
    guess = interaction_pose(apple, (0.76, 0.86), ng, s.occ, s.grid, start_xz=(1.0, 1.0))
    assert flat is not None and guess is not None


def test_a_flat_thing_on_a_shelf_at_eye_height_is_seen_over_the_shelf_it_lies_on() -> None:
    """A CD on a 1.53 m shelving unit: the sight line skims the shelf top 4 cm below the camera.

    With the height-noise margin the shelf would hide all it holds; known as the support, it
    blocks only what rises above the ray (generated short · large, seed 3, episode 1).
    """
    s = room()
    shelf = (0.5, 2.8, 1.5, 3.2)
    s.box(shelf, 1.533)
    cd = (0.95, 2.95, 1.05, 3.05)
    ng = s.navgrid()
    kw = dict(obstacle_height=s.height, start_xz=(1.0, 1.0))
    assert interaction_pose(cd, (1.534, 1.536), ng, s.occ, s.grid, **kw) is None  # the shelf hides it
    on_shelf = interaction_pose(cd, (1.534, 1.536), ng, s.occ, s.grid,
                                support=Support(shelf, (0.0, 1.533)), **kw)
    assert on_shelf is not None and on_shelf.distance <= 1.4
    # something taller standing on that shelf still blocks
    s.box((0.95, 2.6, 1.05, 2.8), 1.9)
    blocked = interaction_pose(cd, (1.534, 1.536), s.navgrid(), s.occ, s.grid,
                               support=Support(shelf, (0.0, 1.533)), **kw)
    assert blocked is None or blocked.z > 3.0 or abs(blocked.x - 1.0) > 0.3


def test_points_the_target_did_not_show_from_are_left_out() -> None:
    s = room()
    s.box((2.3, 2.6, 3.7, 3.4), 0.76)
    apple, ys = (2.95, 2.95, 3.05, 3.05), (0.76, 0.86)
    ng = s.navgrid()
    first = interaction_pose(apple, ys, ng, s.occ, s.grid, obstacle_height=s.height, start_xz=(1.0, 1.0))
    assert first is not None
    tried = [(first.x, first.z)]
    second = interaction_pose(apple, ys, ng, s.occ, s.grid, obstacle_height=s.height, start_xz=(1.0, 1.0),
                              avoid=tried)
    assert second is not None and (second.x, second.z) != tried[0]
    assert 0.3 <= second.distance <= 1.4  # still a pose in reach


def test_only_judges_the_one_point_asked_for_and_a_box_floor_shows_better_from_beside_it() -> None:
    """A box 0.28 m deep on a 0.9 m dresser: from a metre off, its near rim hides its floor; from
    beside the box more of it shows (val_long_large_s7:5, s9:36). ``only`` is how the look inside
    tells what the spot it stands on shows."""
    s = room()
    dresser = (2.5, 2.5, 3.5, 3.0)
    s.box(dresser, 0.9)
    box, rim = (2.8, 2.55, 3.2, 2.95), 1.18
    s.box(box, rim)
    floor = (0.9, 0.95)
    ng = s.navgrid()
    kw = dict(obstacle_height=s.height, support=Support(box, (0.9, rim), "top"), min_visible=0.0, min_distance=0.0)
    far = interaction_pose(box, floor, ng, s.occ, s.grid, start_xz=(3.0, 1.5), only=(3.0, 1.5), **kw)
    assert far is not None and (far.x, far.z) == (3.0, 1.5)
    near = interaction_pose(box, floor, ng, s.occ, s.grid, start_xz=(3.0, 1.5),
                            **{**kw, "min_visible": far.visible_fraction + 0.25, "min_distance": 0.15})
    assert near is not None and near.visible_fraction >= far.visible_fraction + 0.25
    assert near.distance < 0.5  # beside the dresser, looking down into the box


def test_a_big_object_is_seen_by_its_near_part() -> None:
    s = room()
    counter = (0.0, 0.0, 6.0, 0.6)  # 6 m along the south wall
    s.box(counter, 0.9)
    pose = interaction_pose(
        counter,
        (0.0, 0.9),
        s.navgrid(),
        s.occ,
        s.grid,
        obstacle_height=s.height,
        start_xz=(5.0, 4.0),
    )
    assert pose is not None and pose.yaw == 180.0 and pose.distance <= 1.4
    assert abs(pose.x - 5.0) <= 0.75  # the near part, not the middle of a 6 m counter


def test_a_shaker_behind_a_toaster_is_framed_only_when_no_sight_line_is_asked_for() -> None:
    """short_dev 85: the map's one top height per cell puts a toaster's 1.15 m over a shaker whose top
    5 cm it saw from afar; no pose passes the sight-line tiers, the blind tier still frames it."""
    s = room()
    counter = (0.0, 1.0, 1.4, 4.0)
    s.box(counter, 0.94)
    s.box((0.0, 0.5, 6.0, 1.0), 2.5)  # a wall south of the counter: the agent comes from the east
    s.box((0.0, 4.0, 6.0, 4.5), 2.5)  # and north of it
    s.box((0.2, 2.0, 1.4, 3.0), 1.15)  # a row of toasters along the counter's edge
    shaker = (0.3, 2.45, 0.35, 2.5)
    kw = dict(obstacle_height=s.height, start_xz=(4.0, 2.5), support=Support(counter, (0.0, 0.94)))
    for visible in (0.2, 0.05):
        assert interaction_pose(shaker, (1.0, 1.05), s.navgrid(), s.occ, s.grid, min_visible=visible, **kw) is None
    blind = interaction_pose(shaker, (1.0, 1.05), s.navgrid(), s.occ, s.grid, min_visible=0.0, **kw)
    assert blind is not None and blind.visible_fraction == 0.0 and blind.distance <= 1.5
    u, v = project_centre(blind, (0.325, 1.025, 2.475))
    assert abs(u) <= 1.0 and abs(v) <= 1.0  # in the frame


def test_line_of_sight_keeps_the_pose_on_the_open_side_of_a_wall() -> None:
    s = room()
    s.box((3.0, 0.0, 3.1, 4.5), 2.5)  # a partition with a passage at the north end
    mug = (3.3, 2.0, 3.4, 2.1)  # just east of the partition, on a shelf at 0.9 m
    s.box((3.1, 1.7, 3.6, 2.4), 0.9)
    pose = interaction_pose(
        mug, (0.9, 1.0), s.navgrid(), s.occ, s.grid, obstacle_height=s.height, start_xz=(1.0, 2.0)
    )
    assert pose is not None and pose.x > 3.1  # walked round, not through the wall
    # 2D mode (no heights): same verdict
    flat = interaction_pose(
        mug,
        (0.9, 1.0),
        s.navgrid(),
        s.occ,
        s.grid,
        support=Support((3.1, 1.7, 3.6, 2.4)),
        start_xz=(1.0, 2.0),
    )
    assert flat is not None and flat.x > 3.1


def test_open_fridge_contents_are_seen_through_the_door() -> None:
    s = room()
    fridge = (0.0, 2.5, 0.75, 3.5)  # against the west wall, door facing +x (yaw 90)
    s.box(fridge, 1.8)
    egg = (0.3, 2.95, 0.36, 3.02)
    support = Support(fridge, (0.0, 1.8), 90.0)
    ng = s.navgrid()
    pose = interaction_pose(
        egg,
        (0.05, 0.12),
        ng,
        s.occ,
        s.grid,
        obstacle_height=s.height,
        support=support,
        start_xz=(3.0, 3.0),
    )
    assert pose is not None and pose.x > 0.75 and pose.yaw == 270.0
    # a door facing north: only a pose north of the fridge sees in
    north = interaction_pose(
        egg,
        (0.05, 0.12),
        ng,
        s.occ,
        s.grid,
        obstacle_height=s.height,
        support=Support(fridge, (0.0, 1.8), 0.0),
        start_xz=(3.0, 3.0),
    )
    assert north is not None and north.z > 3.5


def test_no_pose_when_the_target_cannot_be_reached() -> None:
    s = room()
    s.box((3.0, 0.0, 3.1, 6.0), 2.5)  # a full partition: the east half is cut off
    lamp = (4.5, 3.0, 4.8, 3.3)
    assert (
        interaction_pose(
            lamp,
            (0.0, 1.5),
            s.navgrid(),
            s.occ,
            s.grid,
            obstacle_height=s.height,
            start_xz=(1.0, 3.0),
        )
        is None
    )


def test_plan_interaction_actions_reach_the_pose() -> None:
    s = room()
    s.box((2.3, 2.6, 3.7, 3.4), 0.76)
    start = Pose(1.0, 1.0, 0.0, 0.0)
    plan = plan_interaction(
        (2.95, 2.95, 3.05, 3.05),
        (0.76, 0.86),
        s.navgrid(),
        s.occ,
        s.grid,
        start,
        obstacle_height=s.height,
    )
    assert (
        plan is not None
        and plan.path[0] == (1.0, 1.0)
        and plan.path[-1] == (plan.pose.x, plan.pose.z)
    )
    pose = start
    for a in plan.actions:
        if a == "MoveAhead":
            pose = Pose(
                pose.x + 0.25 * round(math.sin(math.radians(pose.yaw))),
                pose.z + 0.25 * round(math.cos(math.radians(pose.yaw))),
                pose.yaw,
                pose.horizon,
            )
        elif a.startswith("Rotate"):
            pose = Pose(
                pose.x, pose.z, (pose.yaw + (90 if a == "RotateRight" else -90)) % 360, pose.horizon
            )
        else:
            pose = Pose(pose.x, pose.z, pose.yaw, pose.horizon + (30 if a == "LookDown" else -30))
    assert (pose.x, pose.z, pose.yaw, pose.horizon) == (
        plan.pose.x,
        plan.pose.z,
        plan.pose.yaw,
        plan.pose.horizon,
    )
    look = horizon_actions(0.0, plan.pose.horizon)
    assert plan.actions[len(plan.actions) - len(look) :] == look


# ----------------------------------------------------------- simulator: ground-truth map
def gt_map(env: HouseEnv, res: float = 0.05) -> tuple[MapGrid, np.ndarray, np.ndarray, np.ndarray]:
    """A fully observed map of the current world (test-only): occupancy, explored, top heights."""
    house, world = env.house, env.world
    bx0, bz0, bx1, bz1 = house.bounds
    x0, z0 = math.floor(bx0) - 1.0, math.floor(bz0) - 1.0
    grid = MapGrid(
        x0, z0, int(math.ceil((bz1 + 1 - z0) / res)), int(math.ceil((bx1 + 1 - x0) / res)), res
    )
    occ = np.zeros(grid.shape, dtype=bool)
    height = np.full(grid.shape, np.nan)
    for w in house.walls:
        if w.y0 < BLOCKING_MAX_BOTTOM:  # walls above doors are neither obstacles nor occluders here
            fill(occ, grid, (w.x0, w.z0, w.x1, w.z1), True)
            fill(height, grid, (w.x0, w.z0, w.x1, w.z1), w.y1)
    for o in world.objects.values():
        if blocks_walking(o):
            fill(occ, grid, o.footprint(), True)
        if (
            not world.is_hidden(o)
            and o.y < BLOCKING_MAX_BOTTOM
            and not (o.object_type == "Doorway" and o.is_open)
        ):
            fill(height, grid, o.footprint(), o.top)  # what a depth map would see stacked on a cell
    explored = np.zeros(grid.shape, dtype=bool)
    fill(explored, grid, house.bounds, True)
    return grid, occ, explored | occ, height


def category(world: World, obj: SceneObject) -> str | None:
    spec = world.spec(obj)
    if spec.kind == "structure":
        return None
    if spec.kind == "part":
        return "part"
    parent = world.objects.get(obj.parent_id) if obj.parent_id else None
    if parent is not None:
        pspec = world.spec(parent)
        if pspec.openable and pspec.contain == "in":
            return "inside"
    return "furniture" if spec.kind == "furniture" else "surface"


def support_of(world: World, obj: SceneObject) -> Support | None:
    """What the map's object layer would say the target rests on or in."""
    if not obj.parent_id:
        return None
    parent = world.objects[obj.parent_id]
    pspec = world.spec(parent)
    box = (parent.y, parent.top)
    if (
        world.spec(obj).kind == "part"
    ):  # a basin at the top of its sink, a drawer in the front of a dresser
        return Support(
            parent.footprint(), box, "top" if obj.top >= parent.top - 0.05 else parent.facing
        )
    if pspec.contain == "in":
        return Support(parent.footprint(), box, parent.facing if pspec.openable and not pspec.opens_on_top else "top")
    return Support(parent.footprint(), box, None)


@dataclass
class Tally:
    counts: dict[str, Counter] = field(default_factory=lambda: {c: Counter() for c in CATEGORIES})
    failures: list[tuple[str, str, str, str]] = field(default_factory=list)
    seconds: list[float] = field(default_factory=list)
    distances: list[float] = field(default_factory=list)

    def rate(self, cat: str) -> float:
        c = self.counts[cat]
        return c["ok"] / c["visible"] if c["visible"] else math.nan


def evaluate(houses: list[House], mode: str = "3d", agent_radius: float = 0.2) -> Tally:
    """Pose every visible object of every house; teleport there; check what an interaction checks."""
    tally = Tally()
    env = HouseEnv()
    for house in houses:
        env.reset(house)
        world = env.world
        for o in list(world.objects.values()):  # open every receptacle that holds something
            spec = world.spec(o)
            if spec.openable and spec.contain == "in" and world.children(o.object_id):
                world.objects[o.object_id].is_open = True
        world.touch()
        grid, occ, explored, height = gt_map(env)
        ng = NavGrid.from_map(occ, explored, grid, agent_radius=agent_radius, unknown="pessimistic")
        reachable = {(round(x, 2), round(z, 2)) for x, z in house.reachable}
        start = (house.start.x, house.start.z)
        for obj in list(world.objects.values()):
            cat = category(world, obj)
            if cat is None or world.is_hidden(obj):
                continue
            kwargs: dict = {"start_xz": start}
            if mode == "3d":
                kwargs.update(obstacle_height=height, support=support_of(world, obj))
            elif mode == "2d+support":
                kwargs.update(support=support_of(world, obj))
            t = time.perf_counter()
            pose = interaction_pose(obj.footprint(), (obj.y, obj.top), ng, occ, grid, **kwargs)
            tally.seconds.append(time.perf_counter() - t)
            ok, why = False, "no pose"
            if pose is not None:
                tally.distances.append(pose.distance)
                if (pose.x, pose.z) not in reachable:
                    why = "pose not reachable in the simulator"
                else:
                    obs = env.step(
                        "Teleport",
                        position={"x": pose.x, "y": 0.9, "z": pose.z},
                        rotation=pose.yaw,
                        horizon=pose.horizon,
                    )
                    assert obs.last_action_success, obs.error_message
                    in_reach = obj.distance_xz(pose.x, pose.z) <= VISIBILITY_DISTANCE + 1e-6
                    ok = obj.object_id in obs.segments.values() and in_reach
                    why = "not drawn" if in_reach else "out of reach"
            c = tally.counts[cat]
            c["n"] += 1
            if ok:
                c["ok"] += 1
                c["visible"] += 1
            elif find_interaction_pose(env, obj.object_id, max_candidates=400) is not None:
                c["visible"] += 1
                tally.failures.append((house.house_id, obj.object_id, cat, why))
            elif pose is not None:
                c["false_pose"] += 1  # nothing can see it, and we said something could
    return tally


def table(tally: Tally) -> str:
    lines = [
        "| kind | objects | visible (oracle) | success | success / visible | pose for an invisible object |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    tot = Counter()
    for cat in CATEGORIES:
        c = tally.counts[cat]
        tot.update(c)
        if c["n"]:
            lines.append(
                f"| {cat} | {c['n']} | {c['visible']} | {c['ok']} | {tally.rate(cat):.1%} | {c['false_pose']} |"
            )
    lines.append(
        f"| all | {tot['n']} | {tot['visible']} | {tot['ok']} | {tot['ok'] / max(tot['visible'], 1):.1%} | {tot['false_pose']} |"
    )
    return "\n".join(lines)


def report(name: str, tally: Tally) -> None:
    ms = 1000 * np.asarray(tally.seconds)
    print(
        f"\n{name}\n{table(tally)}\npose time: mean {ms.mean():.1f} ms, max {ms.max():.1f} ms; "
        f"distance quantiles (10/50/90%): {np.quantile(tally.distances, [0.1, 0.5, 0.9]).round(2).tolist()}"
    )
    for f in tally.failures:
        print("  fail:", *f)


# ------------------------------------------------------------------ the navigator in the simulator
def test_navigator_reaches_an_interaction_pose_despite_unseen_furniture() -> None:
    """Plan on a map that has only the walls: every piece of furniture is a surprise collision."""
    house = generate_house(4)
    env = HouseEnv(64, 64)
    obs = env.reset(house)
    grid, occ, explored, height = gt_map(env)
    full = NavGrid.from_map(occ, explored, grid, unknown="pessimistic")
    walls = np.zeros(grid.shape, dtype=bool)
    for w in house.walls:
        if w.y0 < BLOCKING_MAX_BOTTOM:
            fill(walls, grid, (w.x0, w.z0, w.x1, w.z1), True)
    blind = NavGrid.from_map(walls, explored, grid, unknown="optimistic")
    start = obs.pose
    far = max(
        (o for o in env.world.objects.values() if category(env.world, o) == "furniture"),
        key=lambda o: o.distance_xz(start.x, start.z),
    )
    goal = interaction_pose(
        far.footprint(),
        (far.y, far.top),
        full,
        occ,
        grid,
        obstacle_height=height,
        start_xz=(start.x, start.z),
    )
    assert goal is not None
    nav = Navigator()
    assert nav.plan(blind, start, (goal.x, goal.z), final_yaw=goal.yaw, final_horizon=goal.horizon)
    collisions = 0
    for _ in range(600):
        action = nav.next_action(obs.pose)
        if action is None:
            break
        obs = env.step(action)
        if not obs.last_action_success:
            collisions += 1
            assert nav.on_collision(obs.pose, action), "no path left after a collision"
    assert (obs.pose.x, obs.pose.z, obs.pose.yaw, obs.pose.horizon) == (
        goal.x,
        goal.z,
        goal.yaw,
        goal.horizon,
    )
    assert collisions > 0  # the test really exercised re-planning
    assert far.object_id in obs.segments.values()


# ------------------------------------------------------------------ procedural houses
FAST_SEEDS = (0, 1, 2)
ALL_SEEDS = tuple(range(12))


def test_interaction_poses_in_procedural_houses() -> None:
    tally = evaluate([generate_house(s) for s in FAST_SEEDS])
    report(f"procedural houses {FAST_SEEDS}, 3D map", tally)
    assert tally.counts["inside"]["visible"] >= 5  # the subset really has opened receptacles
    for cat, floor in (("furniture", 0.95), ("surface", 0.95), ("inside", 0.9)):
        assert tally.rate(cat) >= floor, f"{cat}: {tally.rate(cat):.1%} < {floor:.0%}"


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["3d", "2d+support", "2d"])
def test_interaction_poses_in_procedural_houses_full(mode: str) -> None:
    tally = evaluate([generate_house(s) for s in ALL_SEEDS], mode)
    report(f"procedural houses 0-11, mode {mode}", tally)
    if mode == "3d":
        for cat, floor in (("furniture", 0.97), ("surface", 0.95), ("inside", 0.95), ("part", 0.9)):
            assert tally.rate(cat) >= floor, f"{cat}: {tally.rate(cat):.1%} < {floor:.0%}"


# ------------------------------------------------------------------ benchmark episodes
FAST_EPISODES = (("short_dev", 0), ("hard_dev", 0))
ALL_EPISODES = (
    ("short_dev", 0),
    ("short_dev", 40),
    ("short_dev", 80),
    ("hard_dev", 0),
    ("hard_dev", 40),
    ("hard_dev", 80),
)
#: the rebuilt houses' boxes come as close as 0.10 m to the benchmark's reachable points, so the
#: agent must plan with a smaller body there (docs/mapping-navigation.md, "Rebuilt houses")
EPISODE_RADIUS = 0.15


@pytest.fixture(scope="module")
def bench_root(benchmark_root: Path) -> Path:
    return benchmark_root


def episode_houses(root: Path, which: tuple[tuple[str, int], ...]) -> list[House]:
    from eif_agent.envs.house.episodes import load_eif_episode, load_episodes

    files = {
        name: load_episodes(root / "eif_unknown" / f"{name}.json") for name in {n for n, _ in which}
    }
    return [load_eif_episode(files[name][i]) for name, i in which]


@pytest.mark.benchmark_data
def test_interaction_poses_in_benchmark_episodes(bench_root: Path) -> None:
    tally = evaluate(episode_houses(bench_root, FAST_EPISODES), agent_radius=EPISODE_RADIUS)
    report(f"benchmark episodes {FAST_EPISODES}, 3D map", tally)
    tot = sum((tally.counts[c] for c in CATEGORIES), Counter())
    assert tot["ok"] / tot["visible"] >= 0.9


@pytest.mark.slow
@pytest.mark.benchmark_data
@pytest.mark.parametrize("mode", ["3d", "2d+support"])
def test_interaction_poses_in_benchmark_episodes_full(bench_root: Path, mode: str) -> None:
    tally = evaluate(episode_houses(bench_root, ALL_EPISODES), mode, agent_radius=EPISODE_RADIUS)
    report(f"benchmark episodes {ALL_EPISODES}, mode {mode}", tally)
    if mode == "3d":
        tot = sum((tally.counts[c] for c in CATEGORIES), Counter())
        assert tot["ok"] / tot["visible"] >= 0.9
