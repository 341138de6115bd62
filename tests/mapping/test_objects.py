"""Object memory: positions and footprints against ground truth, handles, find, forget, opened fridges."""

from __future__ import annotations

import numpy as np
import pytest

from eif_agent.envs.house.env import HouseEnv
from eif_agent.envs.house.oracle import go_to_object
from eif_agent.envs.house.procedural import generate_house
from eif_agent.mapping.config import MapConfig
from eif_agent.mapping.objects import ObjectMemory, instance_extents
from eif_agent.mapping.semantic_map import SemanticMap

TOL = 0.03  # metres: a footprint may not reach further than this outside the true box


@pytest.fixture(scope="module")
def scanned() -> tuple[HouseEnv, SemanticMap]:
    """A look-around (horizons 30, 0, 60) from the start of house 5, category map only."""
    env = HouseEnv(160, 160)
    obs = env.reset(generate_house(5))
    m = SemanticMap.for_start(obs.pose, MapConfig(features=False))
    m.update(obs, step=0)
    step = 0
    for look in (None, "LookUp", "LookDown"):
        if look:
            obs = env.step(look)
            obs = env.step(look) if look == "LookDown" else obs
        for _ in range(4):
            obs = env.step("RotateRight")
            step += 1
            m.update(obs, step=step)
    return env, m


def test_footprints_and_positions_match_ground_truth(scanned: tuple[HouseEnv, SemanticMap]) -> None:
    env, m = scanned
    known = m.known_objects()
    assert len(known) >= 10
    centre_errors = []
    for k in known:
        gt = env.world.objects[k.object_id]
        assert k.object_type == gt.object_type
        gx0, gz0, gx1, gz1 = gt.footprint()
        x0, z0, x1, z1 = k.footprint
        assert gx0 - TOL <= x0 <= x1 <= gx1 + TOL and gz0 - TOL <= z0 <= z1 <= gz1 + TOL, k.handle
        assert gt.y - TOL <= k.y_range[0] <= k.y_range[1] <= gt.top + TOL, k.handle
        assert gx0 - TOL <= k.x <= gx1 + TOL and gz0 - TOL <= k.z <= gz1 + TOL
        covered = (x1 - x0) * (z1 - z0) / max(gt.size_x * gt.size_z, 1e-9)
        if covered > 0.9:  # seen from enough sides: the centre is then known to a few cm
            centre_errors.append(np.hypot(k.x - gt.x, k.z - gt.z))
        assert 0 < k.confidence <= 1 and k.n_points > 0
    assert len(centre_errors) >= 5 and max(centre_errors) < 0.05


def test_handles_are_per_class_in_order_of_first_sight(scanned: tuple[HouseEnv, SemanticMap]) -> None:
    _, m = scanned
    known = m.known_objects()
    handles = [k.handle for k in known]
    assert len(set(handles)) == len(handles)
    by_class: dict[str, list[int]] = {}
    for k in known:
        cls, n = k.handle.rsplit("_", 1)
        assert cls == k.object_type
        by_class.setdefault(cls, []).append(int(n))
        assert m.objects.object_id_of(k.handle) == k.object_id
    for numbers in by_class.values():
        assert numbers == list(range(1, len(numbers) + 1))
    firsts = [k.first_seen for k in known]
    assert firsts == sorted(firsts) and all(k.last_seen >= k.first_seen for k in known)


def test_find_by_class_alias_handle_and_id(scanned: tuple[HouseEnv, SemanticMap]) -> None:
    _, m = scanned
    sofa = m.find("sofa")
    assert sofa and all(k.object_type == "Sofa" for k in sofa)
    assert m.find("COUCH") == sofa  # catalog alias
    assert m.find(sofa[0].handle) == [sofa[0]]
    assert m.find(sofa[0].object_id) == [sofa[0]]
    assert m.find("NoSuchThing") == []
    near = m.find("Cabinet", near=(8.0, 7.5))
    assert [np.hypot(k.x - 8.0, k.z - 7.5) for k in near] == sorted(np.hypot(k.x - 8.0, k.z - 7.5) for k in near)


def test_summary_is_compact_text(scanned: tuple[HouseEnv, SemanticMap]) -> None:
    _, m = scanned
    text = m.summary()
    n = len(m.known_objects())
    assert text.startswith(f"Known objects ({n}): ")
    first = m.known_objects()[0]
    assert f"{first.handle} at ({first.x:.1f}, {first.z:.1f})" in text
    assert "|" not in text  # handles, not objectIds
    assert "more" in m.summary(max_items=3)


def test_forget_and_see_again_keeps_the_handle() -> None:
    env = HouseEnv(128, 128)
    obs = env.reset(generate_house(5))
    m = SemanticMap.for_start(obs.pose, MapConfig(features=False))
    m.update(obs)
    k = m.known_objects()[0]
    cls = m.class_index(k.object_type)
    assert m.forget(k.object_id)
    assert m.objects.get(k.object_id) is None and not m.find(k.handle)
    r0, c0 = m.grid.to_cell(k.footprint[0], k.footprint[1])
    r1, c1 = m.grid.to_cell(k.footprint[2], k.footprint[3])
    assert not (m.category[int(r0): int(r1) + 1, int(c0): int(c1) + 1] == cls).any()
    assert not m.forget(k.object_id)
    m.update(obs)
    again = m.objects.get(k.object_id)
    assert again is not None and again.handle == k.handle


def test_moved_objects_restart_but_furniture_accumulates() -> None:
    mem = ObjectMemory()
    ids = ["Apple|+01.00|+00.90|+01.00", "Sofa|+03.00|+00.40|+03.00"]

    def see(step: int, apple_x: float, sofa_z: float) -> None:
        m = np.repeat([0, 1], 10)
        x = np.concatenate([np.full(10, apple_x), np.full(10, 3.0)]).astype(np.float32)
        z = np.concatenate([np.full(10, 1.0), np.full(10, sofa_z)]).astype(np.float32)
        mem.observe_points(step, ids, m, x, np.full(20, 0.5, np.float32), z)

    see(1, 1.0, 2.6)  # the sofa's front
    see(2, 1.02, 3.4)  # the sofa's back, 0.8 m further: same sofa, grown footprint
    see(3, 4.0, 3.4)  # the apple was carried 3 m away
    apple, sofa = mem.get("Apple_1"), mem.get("Sofa_1")
    assert apple is not None and sofa is not None
    assert apple.footprint == (4.0, 1.0, 4.0, 1.0) and apple.n_points == 10 and apple.first_seen == 1
    assert sofa.footprint[1] == pytest.approx(2.6) and sofa.footprint[3] == pytest.approx(3.4)
    assert sofa.z == pytest.approx(3.0) and sofa.n_points == 30
    back = ObjectMemory.from_dict(mem.to_dict())
    assert back.known_objects() == mem.known_objects() and back.summary() == mem.summary()


def test_instance_extents_against_a_loop() -> None:
    rng = np.random.default_rng(0)
    m = rng.integers(0, 5, 300)
    m[m == 3] = 4  # one instance absent
    x, y, z = (rng.uniform(-2, 2, 300).astype(np.float32) for _ in range(3))
    counts, sx, sz, lo, hi = instance_extents(m, 5, x, y, z)
    for i in range(5):
        sel = m == i
        assert counts[i] == sel.sum()
        if sel.any():
            np.testing.assert_allclose(sx[i], x[sel].sum(), rtol=1e-5)
            np.testing.assert_allclose(sz[i], z[sel].sum(), rtol=1e-5)
            np.testing.assert_array_equal(lo[i], [x[sel].min(), y[sel].min(), z[sel].min()])
            np.testing.assert_array_equal(hi[i], [x[sel].max(), y[sel].max(), z[sel].max()])
        else:
            assert np.isinf(lo[i]).all()


def test_objects_seen_in_an_opened_fridge() -> None:
    """House 7's fridge holds five items; opening it reveals them, and they are known to be inside."""
    env = HouseEnv(160, 160)
    obs = env.reset(generate_house(7))
    fridge = next(o.object_id for o in env.world.objects.values() if o.object_type == "Fridge")
    contents = {o.object_id for o in env.world.objects.values() if o.parent_id == fridge}
    m = SemanticMap.for_start(obs.pose, MapConfig(features=False))
    obs = go_to_object(env, fridge)
    assert obs is not None
    m.update(obs)
    assert m.objects.get(fridge) is not None and not (contents & {k.object_id for k in m.known_objects()})
    obs = env.step("OpenObject", objectId=fridge)
    assert obs.last_action_success
    m.update(obs)  # before the caller reports the opening: seen, but not yet known to be inside
    assert not any(k.inside_opened_receptacle for k in m.known_objects())
    m.note_opened(fridge)
    inside = [k for k in m.known_objects() if k.inside_opened_receptacle]
    seen = contents & {k.object_id for k in m.known_objects()}
    assert len(seen) >= 3  # of its five items, some hide behind the others
    assert {k.object_id for k in inside} == seen
    assert all(k.receptacle_id == fridge for k in inside)
    fridge_handle = m.objects.get(fridge).handle  # type: ignore[union-attr]
    assert f"in {fridge_handle}" in m.summary()
    others = [k for k in m.known_objects() if k.object_id not in contents]
    assert not any(k.inside_opened_receptacle for k in others)


def test_a_box_seen_in_an_opened_cabinet_is_inside_it_and_its_book_inside_the_box() -> None:
    """val_long_large_s17:7: a book in a box in a cabinet. A drawer built into the cabinet is in nothing."""
    m = SemanticMap.for_start(HouseEnv(64, 64).reset(generate_house(5)).pose, MapConfig(features=False))
    def seen(oid: str, lo: tuple[float, float, float], hi: tuple[float, float, float]) -> None:
        m.objects.observe_points(3, [oid], np.zeros(2, np.int64), np.array([lo[0], hi[0]]),
                                 np.array([lo[1], hi[1]]), np.array([lo[2], hi[2]]))
    cabinet, box, book = "Cabinet|+01.00|+00.40|+01.00", "Box|+01.00|+00.20|+01.00", "Book|+01.00|+00.10|+01.00"
    drawer = "Drawer|+01.00|+00.60|+01.00"
    seen(cabinet, (0.6, 0.0, 0.7), (1.4, 0.9, 1.3))
    seen(drawer, (0.7, 0.5, 0.8), (1.3, 0.7, 1.2))
    seen(box, (0.8, 0.05, 0.85), (1.2, 0.35, 1.15))
    seen(book, (0.9, 0.06, 0.9), (1.1, 0.12, 1.1))
    m.note_opened(cabinet)
    assert m.objects.get(box).receptacle_id == cabinet  # type: ignore[union-attr]
    assert m.objects.get(book).receptacle_id == cabinet  # type: ignore[union-attr]
    assert m.objects.get(drawer).receptacle_id is None  # type: ignore[union-attr]
    m.note_opened(box)
    assert m.objects.get(book).receptacle_id == box  # type: ignore[union-attr]  # the innermost
    assert m.objects.get(box).receptacle_id == cabinet  # type: ignore[union-attr]


def test_forget_lowers_the_height_under_the_object_to_its_bottom() -> None:
    """A picked-up object's top must not stay in the running-max height map as a ghost."""
    env = HouseEnv(128, 128)
    obs = env.reset(generate_house(5))
    m = SemanticMap.for_start(obs.pose, MapConfig(features=False))
    m.update(obs)
    raised = [k for k in m.known_objects() if k.y_range[0] > 0.3]
    assert raised, "house 5's first frame shows something standing on furniture"
    k = raised[0]
    r0, c0 = (int(v) for v in m.grid.to_cell(k.footprint[0], k.footprint[1]))
    r1, c1 = (int(v) for v in m.grid.to_cell(k.footprint[2], k.footprint[3]))
    under = m.height[r0: r1 + 1, c0: c1 + 1]
    assert under.max() > k.y_range[0] + 0.05
    outside = m.height.copy()
    outside[r0: r1 + 1, c0: c1 + 1] = np.nan
    m.forget(k.object_id)
    assert m.height[r0: r1 + 1, c0: c1 + 1].max() <= k.y_range[0] + 0.05 + 1e-6
    rest = m.height.copy()
    rest[r0: r1 + 1, c0: c1 + 1] = np.nan
    np.testing.assert_array_equal(rest, outside)  # nothing else moved


def test_a_put_object_is_placed_at_the_receptacle_point_nearest_the_agent() -> None:
    from eif_agent.mapping.objects import KnownObject

    m = SemanticMap.for_start(HouseEnv(64, 64).reset(generate_house(5)).pose, MapConfig(features=False))
    fridge = "Fridge|+01.00|+00.00|+01.00"
    m.objects.observe_points(0, [fridge], np.zeros(2, np.int64), np.array([0.6, 1.4]),
                             np.array([0.0, 1.8]), np.array([0.7, 1.3]))
    m.note_opened(fridge)
    rec = m.objects.get(fridge)
    assert isinstance(rec, KnownObject)
    apple = "Apple|+05.00|+00.90|+05.00"
    m.place(apple, rec, near=(3.0, 1.0), step=7)
    got = m.objects.get(apple)
    assert got is not None and got.handle == "Apple_1" and got.last_seen == 7
    assert got.x == pytest.approx(1.35) and got.z == pytest.approx(1.0)  # the near side, inset half a box
    assert got.y_range[0] == pytest.approx(0.02)  # on the fridge's floor: inside it
    assert got.receptacle_id == fridge and got.inside_opened_receptacle
    # seen for real later: the sight replaces the guess
    m.objects.observe_points(9, [apple], np.zeros(2, np.int64), np.array([0.8, 0.9]),
                             np.array([1.0, 1.1]), np.array([0.9, 1.0]))
    seen = m.objects.get(apple)
    assert seen is not None and seen.x == pytest.approx(0.85) and seen.n_points == 2
    # an object already seen where it landed is not moved by the guess
    m.place(apple, rec, near=(3.0, 1.0), step=10)
    assert m.objects.get(apple) == seen


def test_openable_receptacles_come_from_the_catalog() -> None:
    from eif_agent.mapping.objects import OPENABLE_RECEPTACLES

    assert {"Fridge", "Microwave", "Cabinet", "Drawer", "Toilet", "WashingMachine"} <= OPENABLE_RECEPTACLES
    assert not {"CounterTop", "SinkBasin", "Sink", "Bowl"} & OPENABLE_RECEPTACLES
