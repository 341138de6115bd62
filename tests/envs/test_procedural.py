"""Procedural houses: determinism, ProcTHOR's validity rule, and the placement contracts.

The simulator, the agent and the evaluator all assume these properties of a
generated house (every room reachable, things resting on receptacles that
accept them, sinks with basins, iTHOR ids), so each one is checked here on a
fixed sample and, through ``check_house``, on hypothesis-drawn seeds.
"""

from __future__ import annotations

import re
from functools import cache

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from eif_agent.envs.house.catalog import default_catalog
from eif_agent.envs.house.navgrid import compute_reachable
from eif_agent.envs.house.procedural import generate_house
from eif_agent.envs.house.scene import ROOM_TYPES, WALL_HEIGHT, House, SceneObject
from eif_agent.errors import InvalidArgumentError

CAT = default_catalog()
TOL = 2e-3
ID_RE = re.compile(r"^([A-Za-z]+)\|([+-]\d\d\.\d\d)\|([+-]\d\d\.\d\d)\|([+-]\d\d\.\d\d)(\|[A-Za-z_0-9]+)?$")
SURFACE_FURNITURE = ("Microwave", "Toaster", "CoffeeMachine", "Television", "DeskLamp", "Sink", "Faucet")
SAMPLE = [(s, "normal") for s in range(24)] + [(s, "large") for s in range(10)]


@cache
def house(seed: int, scale: str) -> House:
    return generate_house(seed, scale)


def sample() -> list[House]:
    return [house(s, scale) for s, scale in SAMPLE]


def _overlap(a: tuple[float, ...], b: tuple[float, ...]) -> bool:
    return a[0] < b[2] - TOL and b[0] < a[2] - TOL and a[1] < b[3] - TOL and b[1] < a[3] - TOL


def _inside(inner: tuple[float, ...], outer: tuple[float, ...]) -> bool:
    return inner[0] >= outer[0] - TOL and inner[1] >= outer[1] - TOL and inner[2] <= outer[2] + TOL and inner[3] <= outer[3] + TOL


def _points_in(h: House, room_id: str) -> int:
    r = next(r for r in h.rooms if r.room_id == room_id)
    return sum(1 for x, z in h.reachable if r.x0 < x < r.x1 and r.z0 < z < r.z1)


def _hidden(h: House, obj: SceneObject) -> bool:
    by_id = {o.object_id: o for o in h.objects}
    pid = obj.parent_id
    while pid is not None:
        parent = by_id[pid]
        spec = CAT.get(parent.object_type)
        if spec.openable and spec.contain == "in" and not parent.is_open:
            return True
        pid = parent.parent_id
    return False


def _find(parent: dict[str, str], v: str) -> str:
    while parent[v] != v:
        v = parent[v]
    return v


def check_house(h: House) -> None:
    """The invariants every generated house must satisfy (used by the hypothesis tests)."""
    by_id = {o.object_id: o for o in h.objects}
    assert len(by_id) == len(h.objects)
    assert h.reachable and h.reachable[0] == (h.start.x, h.start.z)
    assert all(_points_in(h, r.room_id) >= 5 for r in h.rooms)
    roots = [o for o in h.objects if o.parent_id is None]
    for i, a in enumerate(roots):
        for b in roots[i + 1 :]:
            assert not (_overlap(a.footprint(), b.footprint()) and a.y < b.top - TOL and b.y < a.top - TOL), (a.object_id, b.object_id)
    for o in h.objects:
        assert ID_RE.match(o.object_id), o.object_id
        assert _inside(o.footprint(), h.bounds) and o.y >= 0.0 and o.top <= WALL_HEIGHT + TOL
        assert o.room_id is not None and (o.parent_id is None or o.parent_id in by_id)
        spec = CAT.get(o.object_type)
        if spec.pickupable:
            parent = by_id[o.parent_id]  # type: ignore[index]
            pspec = CAT.get(parent.object_type)
            assert pspec.accepts(o.object_type), (o.object_type, parent.object_type)
            assert _inside(o.footprint(), parent.footprint())
            if pspec.contain == "on":
                assert abs(o.y - parent.top) < 1e-3
            else:
                assert parent.y < o.y <= parent.y + 0.05 + 1e-6 and o.top <= parent.top + 1e-6
        if o.object_type == "Sink":
            assert f"{o.object_id}|SinkBasin" in by_id


# ------------------------------------------------------------------ determinism
def test_same_seed_gives_identical_house() -> None:
    for seed, scale in ((3, "normal"), (3, "large")):
        a, b = generate_house(seed, scale).to_dict(), generate_house(seed, scale).to_dict()
        assert a == b
        assert House.from_dict(a).to_dict() == a  # survives a JSON round trip


def test_different_seeds_give_different_houses() -> None:
    dicts = [house(s, "normal").to_dict() for s in range(10)]
    assert all(dicts[i] != dicts[j] for i in range(10) for j in range(i + 1, 10))
    assert house(0, "normal").to_dict() != house(0, "large").to_dict()


def test_identity_fields() -> None:
    h = house(7, "large")
    assert h.house_id == "procthor-like-large-7"
    assert h.source == {"kind": "procedural", "seed": 7, "scale": "large"}


# ------------------------------------------------------------------ structure
@pytest.mark.parametrize("scale", ["normal", "large"])
def test_footprint_size_per_scale(scale: str) -> None:
    for h in (house(s, sc) for s, sc in SAMPLE if sc == scale):
        x0, z0, x1, z1 = h.bounds
        assert (x0, z0) == (0.0, 0.0)
        assert all(abs(v / 0.25 - round(v / 0.25)) < 1e-9 for v in (x1, z1))
        if scale == "normal":
            assert min(x1, z1) >= 5.0 and max(x1, z1) <= 10.0
        else:
            assert max(x1, z1) >= 10.0 and max(x1, z1) <= 16.0


def test_rooms_tile_the_footprint_and_follow_type_rules() -> None:
    for h in sample():
        scale = h.source["scale"]
        x0, z0, x1, z1 = h.bounds
        areas = {r.room_id: (r.x1 - r.x0) * (r.z1 - r.z0) for r in h.rooms}
        assert abs(sum(areas.values()) - (x1 - x0) * (z1 - z0)) < 1e-6
        assert all(not _overlap((a.x0, a.z0, a.x1, a.z1), (b.x0, b.z0, b.x1, b.z1)) for a in h.rooms for b in h.rooms if a is not b)
        assert all(min(r.x1 - r.x0, r.z1 - r.z0) >= 2.5 - 1e-9 for r in h.rooms)
        types = [r.room_type for r in h.rooms]
        assert set(types) <= set(ROOM_TYPES) and "Kitchen" in types and "LivingRoom" in types
        n = len(h.rooms)
        if scale == "normal":
            assert 2 <= n <= 4 and ("Bedroom" in types) == (n >= 3) and ("Bathroom" in types) == (n >= 4)
        else:
            assert 5 <= n <= 9 and set(types) == set(ROOM_TYPES)
        by_type = {t: [areas[r.room_id] for r in h.rooms if r.room_type == t] for t in set(types)}
        others = [a for t, v in by_type.items() if t != "Bathroom" for a in v]
        assert max(by_type.get("Bathroom", [0.0])) <= min(others) + 1e-9
        assert min(by_type["LivingRoom"]) >= max(a for t, v in by_type.items() if t != "LivingRoom" for a in v) - 1e-9


def test_walls_cover_every_room_boundary() -> None:
    for h in sample():
        for w in h.walls:
            assert min(w.x1 - w.x0, w.z1 - w.z0) <= 0.1 + 1e-6 and 0.0 <= w.y0 < w.y1 <= WALL_HEIGHT
        for r in h.rooms:
            edges = [((r.x0, r.z0), (r.x1, r.z0)), ((r.x0, r.z1), (r.x1, r.z1)), ((r.x0, r.z0), (r.x0, r.z1)), ((r.x1, r.z0), (r.x1, r.z1))]
            for (ax, az), (bx, bz) in edges:
                steps = round(max(bx - ax, bz - az) / 0.25)
                for k in range(steps + 1):
                    px, pz = ax + (bx - ax) * k / steps, az + (bz - az) * k / steps
                    px, pz = min(max(px, 0.05), h.bounds[2] - 0.05), min(max(pz, 0.05), h.bounds[3] - 0.05)
                    assert any(w.x0 - 1e-6 <= px <= w.x1 + 1e-6 and w.z0 - 1e-6 <= pz <= w.z1 + 1e-6 for w in h.walls), (h.house_id, px, pz)


def test_doors_connect_all_rooms() -> None:
    for h in sample():
        parent = {r.room_id: r.room_id for r in h.rooms}
        lintels = [w for w in h.walls if abs(w.y0 - 2.1) < 1e-9]
        assert len(lintels) >= len(h.rooms) - 1
        for w in lintels:
            cx, cz = (w.x0 + w.x1) / 2, (w.z0 + w.z1) / 2
            vertical = (w.x1 - w.x0) < (w.z1 - w.z0)
            assert abs(max(w.x1 - w.x0, w.z1 - w.z0) - 1.0) < 1e-6  # 1 m door gaps
            a = h.room_at(cx - 0.3, cz) if vertical else h.room_at(cx, cz - 0.3)
            b = h.room_at(cx + 0.3, cz) if vertical else h.room_at(cx, cz + 0.3)
            assert a is not None and b is not None and a is not b
            assert not any(_overlap((v.x0, v.z0, v.x1, v.z1), (w.x0, w.z0, w.x1, w.z1)) and v.y0 < 2.0 for v in h.walls)
            parent[_find(parent, a.room_id)] = _find(parent, b.room_id)
        assert len({_find(parent, r.room_id) for r in h.rooms}) == 1


def test_front_door_and_windows_sit_in_exterior_walls() -> None:
    for h in sample():
        x0, z0, x1, z1 = h.bounds
        assert sum(o.object_type == "Doorway" for o in h.objects) == 1
        for o in (o for o in h.objects if o.object_type in ("Doorway", "Window")):
            fx0, fz0, fx1, fz1 = o.footprint()
            assert min(fx1 - fx0, fz1 - fz0) <= 0.1
            assert min(fx0 - x0, fz0 - z0, x1 - fx1, z1 - fz1) >= 0.0 and min(fx1 - x0, fz1 - z0, x1 - fx0, z1 - fz0) <= 0.1 + 1e-6


# ------------------------------------------------------------------ reachability
def test_every_room_reachable_from_one_spawn() -> None:
    for h in sample():
        assert h.reachable == compute_reachable(h, (h.start.x, h.start.z))  # one BFS component, BFS order
        assert h.start.yaw in (0.0, 90.0, 180.0, 270.0) and h.start.horizon == 30.0
        assert all(_points_in(h, r.room_id) >= 5 for r in h.rooms)
        living = [r for r in h.rooms if r.room_type == "LivingRoom"]
        assert any(r.contains(h.start.x, h.start.z) for r in living)


# ------------------------------------------------------------------ objects
def test_floor_objects_do_not_overlap_and_stay_in_their_room() -> None:
    for h in sample():
        rooms = {r.room_id: r for r in h.rooms}
        roots = [o for o in h.objects if o.parent_id is None]
        for i, a in enumerate(roots):
            for b in roots[i + 1 :]:
                assert not (_overlap(a.footprint(), b.footprint()) and a.y < b.top - TOL and b.y < a.top - TOL), (a.object_id, b.object_id)
        for o in h.objects:
            r = rooms[o.room_id]  # type: ignore[index]
            assert _inside(o.footprint(), (r.x0, r.z0, r.x1, r.z1)) and _inside(o.footprint(), h.bounds)
            if o.parent_id is None and o.object_type not in ("Doorway", "Window"):
                assert o.facing in (0.0, 90.0, 180.0, 270.0)


def test_small_objects_rest_on_or_in_accepting_receptacles() -> None:
    for h in sample():
        check_house(h)
        by_id = {o.object_id: o for o in h.objects}
        siblings: dict[str, list[SceneObject]] = {}
        for o in h.objects:
            if CAT.get(o.object_type).pickupable:
                assert o.room_id == by_id[o.parent_id].room_id  # type: ignore[index]
                siblings.setdefault(o.parent_id, []).append(o)  # type: ignore[arg-type]
        for group in siblings.values():
            for i, a in enumerate(group):
                assert not any(_overlap(a.footprint(), b.footprint()) for b in group[i + 1 :])


def test_surface_furniture_stands_on_its_parent() -> None:
    for h in sample():
        by_id = {o.object_id: o for o in h.objects}
        for o in (o for o in h.objects if o.object_type in SURFACE_FURNITURE):
            parent = by_id[o.parent_id]  # type: ignore[index]
            assert abs(o.y - parent.top) < 1e-3 and _inside(o.footprint(), parent.footprint())


def test_a_share_of_small_objects_starts_hidden() -> None:
    small = [(h, o) for h in sample() for o in h.objects if CAT.get(o.object_type).pickupable]
    share = sum(_hidden(h, o) for h, o in small) / len(small)
    assert 0.18 <= share <= 0.40
    assert sum(any(_hidden(h, o) for o in h.objects) for h in sample()) >= 0.9 * len(SAMPLE)


def test_sinks_have_basins_and_faucets() -> None:
    for h in sample():
        by_id = {o.object_id: o for o in h.objects}
        for sink in (o for o in h.objects if o.object_type == "Sink"):
            basin = by_id[f"{sink.object_id}|SinkBasin"]
            assert basin.object_type == "SinkBasin" and basin.parent_id == sink.object_id
            assert abs(basin.y - (sink.top - 0.03)) < 1e-6 and abs(basin.size_y - 0.03) < 1e-9
            assert abs(basin.size_x - 0.8 * sink.size_x) < 1e-3 and _inside(basin.footprint(), sink.footprint())
            assert any(f.object_type == "Faucet" and f.parent_id == sink.parent_id for f in h.objects)


def test_kitchens_can_heat_cool_and_clean() -> None:
    for h in sample():
        for r in (r for r in h.rooms if r.room_type == "Kitchen"):
            types = {o.object_type for o in h.objects if o.room_id == r.room_id}
            assert {"Fridge", "Microwave", "Sink", "SinkBasin", "Faucet", "CounterTop"} <= types, h.house_id


def test_initial_states() -> None:
    objs = [o for h in sample() for o in h.objects]
    assert not any(o.is_open or o.is_toggled or o.is_picked_up or o.removed for o in objs)
    dirty = [o for o in objs if o.is_dirty]
    assert dirty and all(CAT.get(o.object_type).dirtyable for o in dirty)


def test_ids_are_ithor_formatted_from_the_box_centre() -> None:
    for h in sample():
        for o in h.objects:
            m = ID_RE.match(o.object_id)
            assert m, o.object_id
            if m.group(5) is not None:  # a part: its parent's id plus its own type
                assert o.object_id == f"{o.parent_id}|{o.object_type}"
            else:
                assert m.group(1) == o.object_type
                x, y, z = (float(m.group(k)) for k in (2, 3, 4))
                assert abs(x - o.x) < 0.06 and abs(y - (o.y + o.size_y / 2)) < 0.006 and abs(z - o.z) < 0.06


# ------------------------------------------------------------------ many seeds
def test_200_normal_seeds_generate() -> None:
    for seed in range(1000, 1200):
        h = generate_house(seed)
        assert all(_points_in(h, r.room_id) >= 5 for r in h.rooms)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(min_value=0, max_value=2**40), scale=st.sampled_from(["normal", "large"]))
def test_random_seeds_satisfy_all_invariants(seed: int, scale: str) -> None:
    check_house(generate_house(seed, scale))


# ------------------------------------------------------------------ arguments
@pytest.mark.parametrize(("seed", "scale"), [(-1, "normal"), (1.5, "normal"), ("3", "normal"), (True, "normal"), (0, "huge"), (0, None)])
def test_bad_arguments_raise(seed: object, scale: object) -> None:
    with pytest.raises(InvalidArgumentError) as info:
        generate_house(seed, scale)  # type: ignore[arg-type]
    assert info.value.hint
