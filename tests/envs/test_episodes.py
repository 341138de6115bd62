"""Episode parsing and house rebuild, on a tiny hand-made record and on the real benchmark.

The real-data tests read the shared episode files where ``benchmark_dir()`` finds them
(``EIF_BENCHMARK_DIR`` or a ``shared/benchmark`` above the checkout) and skip, saying why,
when they are absent; nothing from those files is copied into the repository.
"""

from __future__ import annotations

import json
import re
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from eif_agent.envs.house.catalog import default_catalog
from eif_agent.envs.house.episodes import (
    EifEpisode,
    benchmark_dir,
    episode_ref,
    load_eif_episode,
    load_episodes,
    parse_episode,
)
from eif_agent.envs.house.navgrid import AGENT_RADIUS, BLOCKING_MAX_BOTTOM
from eif_agent.envs.house.rebuild import FREE_HALF, IN_OFFSET, Raster, front_clearance
from eif_agent.envs.house.scene import WALL_HEIGHT, House, SceneObject
from eif_agent.envs.house.supports import VANITY_HEIGHT
from eif_agent.errors import InvalidArgumentError, MalformedEpisodeError, MissingDataError

FILES = ("short_dev", "hard_dev")
FLOOR_SHARE_BOUND = 0.05  # measured 3.1 % (187 of 6,020) of surface-mounted objects left on the floor
COUNTER_H = default_catalog().get("CounterTop").size[1]


def tiny_record() -> dict[str, Any]:
    """A 2.5 m room: a fridge with an egg in it, a table with an apple, a sink."""
    cells = [(x * 0.25, z * 0.25) for z in range(4, 11) for x in range(4, 11)]
    cells.sort(key=lambda p: (abs(p[0] - 1.75) + abs(p[1] - 1.75), p))
    objects = "[Fridge: (0.3, 1.75, 0.7, 0.8), Egg: (0.3, 1.7, 0.05, 0.05), DiningTable: (1.75, 3.1, 1.2, 0.6), " \
        "Apple: (1.6, 3.1, 0.1, 0.1), Sink: (3.2, 1.0, 0.6, 0.5), door: (1.75, 0.0, 1.0, 0.1)]"
    return {
        "instruction": "Put the Egg on the DiningTable.",
        "task_type": "pick_and_place_simple",
        "pddl_params": {"object_target": "Egg", "parent_target": "DiningTable", "mrecep_target": "",
                        "toggle_target": "", "object_sliced": False},
        "output": [
            {"action": "GotoLocation", "arg": "Egg", "planning": "Step 1.", "nav_position": "(1.0, 1.75)",
             "object_position": "(0.3, 1.7, 0.05, 0.05)"},
            {"action": "End", "arg": " ", "planning": "Step 2.", "nav_position": " ", "object_position": " "},
        ],
        "input": objects,
        "positions_set": str(cells),
        "house_id": 7,
        "thought": "",
        "object_name_list": ["Egg"],
    }


def test_tiny_record_parses_and_rebuilds() -> None:
    ep = parse_episode(tiny_record(), index=3, split="tiny")
    assert ep.plan[0].nav_position == (1.0, 1.75) and ep.plan[1].nav_position is None
    assert [o.name for o in ep.objects][-1] == "door" and ep.objects[0].size_z == 0.8
    house = load_eif_episode(tiny_record())
    by_type = {o.object_type: o for o in house.objects}
    assert {"Fridge", "Egg", "DiningTable", "Apple", "Sink", "SinkBasin", "Doorway"} <= set(by_type)
    assert by_type["Egg"].parent_id == by_type["Fridge"].object_id
    assert by_type["Egg"].y == pytest.approx(by_type["Fridge"].y + IN_OFFSET)
    assert by_type["Apple"].parent_id == by_type["DiningTable"].object_id
    assert by_type["Apple"].y == pytest.approx(by_type["DiningTable"].top)
    basin = by_type["SinkBasin"]
    assert basin.object_id == f"{by_type['Sink'].object_id}|SinkBasin" and basin.parent_id == by_type["Sink"].object_id
    assert basin.y == pytest.approx(by_type["Sink"].top - 0.03)
    # no counter listed and no kitchen company within reach: a bathroom sink on a vanity
    assert by_type["Sink"].y == VANITY_HEIGHT and house.source["placement"][by_type["Sink"].object_id] == "unlisted support h=0.80"
    assert not by_type["Doorway"].is_open  # at z = 0, off the reachable floor (z >= 1)
    assert house.reachable == ep.reachable and (house.start.x, house.start.z) == ep.reachable[0]
    assert house.house_id == "eif--0-house7" and house.source["kind"] == "eif_episode"


@pytest.mark.parametrize(
    ("mutate", "where"),
    [
        (lambda r: r.pop("positions_set"), "episode[0].positions_set: missing"),
        (lambda r: r.update(positions_set="[(1.0, 2.0), (oops)]"), "episode[0].positions_set"),
        (lambda r: r.update(positions_set="[(1.0, 2.0, 3.0)]"), "episode[0].positions_set[0]"),
        (lambda r: r["output"][0].update(nav_position="(1.0; 2.0)"), "episode[0].output[0].nav_position"),
        (lambda r: r["output"][0].update(object_position="(1, 2)"), "episode[0].output[0].object_position"),
        (lambda r: r.update(input="[Fridge: (0.3, 1.75, 0.7)]"), "episode[0].input[0] (Fridge)"),
        (lambda r: r.update(input="[Fridge (0.3, 1.75, 0.7, 0.8)]"), "episode[0].input"),
        (lambda r: r.update(house_id="7"), "episode[0].house_id"),
        (lambda r: r["pddl_params"].update(object_sliced="no"), "episode[0].pddl_params.object_sliced"),
        (lambda r: r["pddl_params"].update(object_accepted=["CD"]), "episode[0].pddl_params.object_accepted"),
    ],
)
def test_malformed_record_names_the_field(mutate: Any, where: str) -> None:
    record = tiny_record()
    mutate(record)
    with pytest.raises(MalformedEpisodeError, match=re.escape(where)):
        parse_episode(record)


def test_accepted_classes_are_optional() -> None:
    assert parse_episode(tiny_record()).pddl_params.object_accepted == ""  # the benchmark's files
    record = tiny_record()
    record["pddl_params"]["object_accepted"] = "CD, Pencil"
    assert parse_episode(record).pddl_params.object_accepted == "CD, Pencil"


def test_malformed_files_name_the_file(tmp_path: Path) -> None:
    truncated = tmp_path / "truncated.json"
    truncated.write_text(json.dumps([tiny_record()])[:-40])
    not_list = tmp_path / "not_list.json"
    not_list.write_text(json.dumps({"episodes": []}))
    bad_record = tmp_path / "bad_record.json"
    bad_record.write_text(json.dumps([tiny_record(), {**tiny_record(), "positions_set": "nope"}]))
    for path, what in ((truncated, "not valid JSON"), (not_list, "expected a JSON list"), (bad_record, "episode[1].positions_set")):
        with pytest.raises(MalformedEpisodeError) as info:
            load_episodes(path)
        assert str(path) in str(info.value) and what in str(info.value)
    good = tmp_path / "good.json"
    good.write_text(json.dumps([tiny_record()]))
    assert load_episodes(good)[0].split == "good"
    assert episode_ref(f"{good}:0").load().index == 0
    with pytest.raises(InvalidArgumentError):
        episode_ref(f"{good}:5").load()


def test_benchmark_dir_and_refs_fail_clearly(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(MissingDataError, match="EIF_BENCHMARK_DIR"):
        benchmark_dir(tmp_path / "nowhere")
    monkeypatch.setenv("EIF_BENCHMARK_DIR", str(tmp_path / "nowhere"))
    with pytest.raises(MissingDataError, match="--benchmark-dir"):
        benchmark_dir()
    monkeypatch.setenv("EIF_BENCHMARK_DIR", str(tmp_path))
    assert benchmark_dir() == tmp_path.resolve()
    for spec in ("short_dev", "short_dev:x", ":3"):
        with pytest.raises(InvalidArgumentError):
            episode_ref(spec)
    with pytest.raises(MissingDataError):
        episode_ref("short_dev:0")  # tmp_path has no eif_unknown/


# ---------------------------------------------------------------- the real benchmark files


@pytest.fixture(scope="module")
def bench(benchmark_root: Path) -> Path:
    return benchmark_root


@pytest.fixture(scope="module")
def rebuilt(bench: Path) -> list[tuple[EifEpisode, House, float]]:
    out = []
    for name in FILES:
        for ep in load_episodes(bench / "eif_unknown" / f"{name}.json"):
            start = time.perf_counter()
            house = load_eif_episode(ep)
            out.append((ep, house, time.perf_counter() - start))
    return out


def test_every_episode_loads(rebuilt: list[tuple[EifEpisode, House, float]]) -> None:
    assert {ep.split for ep, _, _ in rebuilt} == set(FILES)
    for ep, house, _ in rebuilt:
        assert house.reachable == ep.reachable, house.house_id  # all of them, in BFS order
        assert (house.start.x, house.start.z) == ep.reachable[0] and house.start.yaw in (0, 90, 180, 270)
        assert house.start.horizon == 30.0 and house.rooms == []
        assert house.house_id == f"eif-{ep.split}-{ep.index}-house{ep.house_id}"
        ids = [o.object_id for o in house.objects]
        assert len(ids) == len(set(ids))
        assert len(house.walls) < 400, (house.house_id, len(house.walls))
    # generous bound so a busy machine does not flake; the measured median is ~10 ms
    assert statistics.median(t for _, _, t in rebuilt) < 0.25


def _min_dist(boxes: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Distance from every point to its nearest box (boxes: N x 4 as x0, z0, x1, z1)."""
    dx = np.maximum(np.maximum(boxes[None, :, 0] - pts[:, None, 0], 0), pts[:, None, 0] - boxes[None, :, 2])
    dz = np.maximum(np.maximum(boxes[None, :, 1] - pts[:, None, 1], 0), pts[:, None, 1] - boxes[None, :, 3])
    return np.sqrt(dx * dx + dz * dz).min(axis=1)


def test_free_floor_is_free(rebuilt: list[tuple[EifEpisode, House, float]]) -> None:
    catalog = default_catalog()
    for _, house, _ in rebuilt:
        pts = np.asarray(house.reachable)
        standing = [o for o in house.objects if o.parent_id is None and catalog.get(o.object_type).mount != "wall"]
        lifted = {oid: s["height"] for s in house.source["unlisted_supports"] for oid in s["objects"]}
        assert all(o.y == lifted.get(o.object_id, 0.0) for o in standing)
        blocking = np.array([o.footprint() for o in standing if o.y < BLOCKING_MAX_BOTTOM]).reshape(-1, 4)
        if len(blocking):
            assert _min_dist(blocking, pts).min() >= AGENT_RADIUS - 1e-6, house.house_id
        full = np.array([(w.x0, w.z0, w.x1, w.z1) for w in house.walls if w.y1 == WALL_HEIGHT])
        low = np.array([(w.x0, w.z0, w.x1, w.z1) for w in house.walls if w.y1 < WALL_HEIGHT]).reshape(-1, 4)
        assert _min_dist(full, pts).min() >= FREE_HALF - 1e-6, house.house_id
        if len(low):
            assert _min_dist(low, pts).min() >= AGENT_RADIUS - 1e-6, house.house_id


def test_plans_match_the_house(rebuilt: list[tuple[EifEpisode, House, float]]) -> None:
    catalog = default_catalog()
    for ep, house, _ in rebuilt:
        reachable = set(house.reachable)
        listed = {tuple(v[1:]): catalog.canonical(v[0]) for v in house.source["listed"].values()}
        for k, step in enumerate(ep.plan):
            if step.action == "GotoLocation" and step.nav_position is not None:
                assert step.nav_position in reachable, (house.house_id, k)
            if step.object_position is not None:  # steps without one name objects the list lacks
                assert listed.get(step.object_position) == catalog.canonical(step.arg), (house.house_id, k)


def _ancestors(obj: SceneObject, by_id: dict[str, SceneObject]) -> list[SceneObject]:
    chain = []
    while obj.parent_id is not None:
        obj = by_id[obj.parent_id]
        assert obj not in chain, "parent cycle"
        chain.append(obj)
    return chain


def test_parents_are_consistent(rebuilt: list[tuple[EifEpisode, House, float]]) -> None:
    catalog = default_catalog()
    fridge_cases = 0
    for _, house, _ in rebuilt:
        by_id = {o.object_id: o for o in house.objects}
        for o in house.objects:
            assert not o.is_toggled, o.object_id  # off
            assert o.is_open == (house.source["doorways"].get(o.object_id) == "open"), o.object_id  # closed but used doors
            if o.parent_id is None:
                continue
            parent = by_id[o.parent_id]
            _ancestors(o, by_id)
            if o.object_type == "SinkBasin":
                assert o.object_id == f"{parent.object_id}|SinkBasin" and parent.object_type == "Sink"
            elif catalog.get(parent.object_type).contain == "in" and catalog.get(parent.object_type).accepts(o.object_type):
                assert o.y == pytest.approx(parent.y + IN_OFFSET, abs=1e-3)
            else:
                assert o.y == pytest.approx(parent.top, abs=1e-3)
        sinks = [o for o in house.objects if o.object_type == "Sink"]
        assert sum(o.object_type == "SinkBasin" for o in house.objects) == len(sinks)
        fridge = next((o for o in house.objects if o.object_type == "Fridge"), None)
        if fridge is None:
            continue
        _, fx, fz, fsx, fsz = house.source["listed"][fridge.object_id]
        for o in house.objects:
            _, x, z, sx, sz = house.source["listed"][o.object_id]
            inside = abs(x - fx) <= fsx / 2 and abs(z - fz) <= fsz / 2 and sx * sz < fsx * fsz
            if inside and o.object_type in ("Egg", "Apple", "Tomato", "Potato", "Lettuce", "Bread"):
                assert fridge in _ancestors(o, by_id), (house.house_id, o.object_id)
                fridge_cases += 1
    assert fridge_cases > 0, "no food found inside a fridge footprint: the containment rule went untested"


def test_rebuild_is_deterministic(bench: Path, rebuilt: list[tuple[EifEpisode, House, float]]) -> None:
    for ep, house, _ in rebuilt:  # every episode, loaded a second time
        assert load_eif_episode(ep).to_dict() == house.to_dict(), house.house_id
    for name in FILES:
        path = bench / "eif_unknown" / f"{name}.json"
        raw = json.loads(path.read_text())
        for ep in load_episodes(path)[:4]:
            first = load_eif_episode(ep).to_dict()
            again = load_eif_episode(parse_episode(raw[ep.index], ep.index, name)).to_dict()
            assert first == again
            assert House.from_dict(json.loads(json.dumps(first))).to_dict() == first
    assert episode_ref("short_dev:2", bench).load().index == 2


# ---------------------------------------------------------------- unlisted supports and doorways


def _room_record(objects: str) -> dict[str, Any]:
    """The tiny record's 2.5 m room (reachable x, z in [1.0, 2.5]) with another object list."""
    return {**tiny_record(), "input": objects, "output": tiny_record()["output"][1:]}


def _disc_clear(box: tuple[float, float, float, float] | list[float], pts: np.ndarray) -> bool:
    return bool(_min_dist(np.asarray([box], dtype=float), pts).min() >= AGENT_RADIUS - 1e-6)


def _overlapping_full_walls(house: House, box: tuple[float, float, float, float] | list[float]) -> list[Any]:
    """Full-height wall boxes that overlap ``box`` by more than a hair."""
    x0, z0, x1, z1 = box
    return [w for w in house.walls if w.y1 == WALL_HEIGHT
            and min(w.x1, x1) - max(w.x0, x0) > 1e-6 and min(w.z1, z1) - max(w.z0, z0) > 1e-6]


def test_neighbours_share_one_unlisted_counter() -> None:
    # a Toaster and a Spatula 0.3 m apart (footprint to footprint) beyond the room's far edge,
    # no counter listed: one counter-high box under both; a ball in mid-room stays on the floor
    objects = "[Toaster: (1.5, 2.95, 0.36, 0.22), Spatula: (2.02, 2.95, 0.08, 0.3), BasketBall: (1.75, 1.75, 0.24, 0.24)]"
    house = load_eif_episode(_room_record(objects))
    by_type = {o.object_type: o for o in house.objects}
    toaster, spatula, ball = by_type["Toaster"], by_type["Spatula"], by_type["BasketBall"]
    (support,) = house.source["unlisted_supports"]
    assert sorted(support["objects"]) == sorted([toaster.object_id, spatula.object_id])
    assert support["height"] == pytest.approx(COUNTER_H)
    for obj in (toaster, spatula):
        assert obj.parent_id is None and obj.y == pytest.approx(COUNTER_H)
        assert house.source["placement"][obj.object_id] == f"unlisted support h={COUNTER_H:.2f}"
        x0, z0, x1, z1 = obj.footprint()
        bx0, bz0, bx1, bz1 = support["box"]
        assert bx0 <= x0 and bz0 <= z0 and x1 <= bx1 and z1 <= bz1  # the box holds the object
    pts = np.asarray(house.reachable)
    assert _disc_clear(support["box"], pts)
    boxes = [w for w in house.walls if [w.x0, w.z0, w.x1, w.z1] == support["box"]]
    assert len(boxes) == 1 and boxes[0].y0 == 0.0 and boxes[0].y1 == pytest.approx(COUNTER_H)
    # no full-height wall covers the support's margin: it would hide the front of the counter
    assert not _overlapping_full_walls(house, support["box"])
    # the ball's footprint lies in agent discs: no support can stand there
    assert ball.y == 0.0 and house.source["placement"][ball.object_id] == "floor"
    assert house.source["unsupported"] == {ball.object_id: "footprint crosses an agent disc"}


def test_doorway_across_reachable_floor_starts_open() -> None:
    objects = "[door: (1.75, 1.0, 1.0, 0.2), door: (1.75, 0.0, 1.0, 0.1)]"
    house = load_eif_episode(_room_record(objects))
    across, beside = sorted((o for o in house.objects if o.object_type == "Doorway"), key=lambda o: -o.z)
    assert across.is_open and house.source["doorways"][across.object_id] == "open"
    assert not beside.is_open and house.source["doorways"][beside.object_id] == "closed"


def test_no_wall_before_a_fridge_door() -> None:
    # the room's free floor ends at z = 2.625; a fridge whose door faces it from 0.355 m away,
    # and a table as far away beside it: the gap rule alone draws a 5 cm wall row in front of both
    objects = "[Fridge: (1.4, 3.185, 0.6, 0.41), DiningTable: (2.2, 3.185, 0.6, 0.41)]"
    house = load_eif_episode(_room_record(objects))
    fridge = next(o for o in house.objects if o.object_type == "Fridge")
    table = next(o for o in house.objects if o.object_type == "DiningTable")
    assert fridge.facing == 180.0 and fridge.footprint()[1] == pytest.approx(2.98)
    fx0, fz0, fx1, _ = fridge.footprint()
    assert not _overlapping_full_walls(house, (fx0, 2.625, fx1, fz0))  # the door opens onto floor
    tx0, tz0, tx1, _ = table.footprint()
    assert _overlapping_full_walls(house, (tx0 + 0.05, 2.625, tx1 - 0.05, tz0))  # a table opens nothing


def test_front_clearance_stops_at_the_floor_and_spares_blind_lines() -> None:
    raster = Raster(0.0, 0.0, nx=10, nz=10, res=0.1)
    free = np.zeros((10, 10), dtype=bool)
    free[6:, 2:5] = True  # free floor above rows 6.. for columns 2-4 only
    clear = front_clearance(raster, free, [((0.2, 0.0, 0.8, 0.3), 0.0)], depth=0.6)
    # columns 2-4 leave the face (z = 0.3, row 3) and meet the floor at row 6: rows 3-5 cleared
    assert clear[3:6, 2:5].all() and not clear[6:, :].any()
    # columns 5-7 meet no floor within 0.6 m: left alone (a wall the container backs onto)
    assert not clear[:, 5:].any() and not clear[:3, :].any()


def test_synthetic_rebuild_is_deterministic() -> None:
    record = _room_record("[Toaster: (1.5, 2.95, 0.36, 0.22), Spatula: (2.02, 2.95, 0.08, 0.3), Sink: (3.2, 1.0, 0.6, 0.5)]")
    assert load_eif_episode(record).to_dict() == load_eif_episode(json.loads(json.dumps(record))).to_dict()


def test_unlisted_supports_on_the_benchmark(rebuilt: list[tuple[EifEpisode, House, float]]) -> None:
    catalog = default_catalog()
    surface = on_floor = lifted = 0
    for _, house, _ in rebuilt:
        pts = np.asarray(house.reachable)
        by_id = {o.object_id: o for o in house.objects}
        for o in house.objects:  # every chain ends at a parentless object of this house
            assert all(a.object_id in by_id for a in _ancestors(o, by_id)), o.object_id
        walls = {(w.x0, w.z0, w.x1, w.z1, w.y0, w.y1) for w in house.walls}
        for support in house.source["unlisted_supports"]:
            box, h = support["box"], support["height"]
            assert (*box, 0.0, h) in walls, house.house_id
            assert not _overlapping_full_walls(house, box), (house.house_id, box)  # its front is in view
            assert _disc_clear(box, pts), (house.house_id, box)  # no support covers an agent disc
            for oid in support["objects"]:
                o = by_id[oid]
                assert o.parent_id is None and o.y == h and catalog.get(o.object_type).mount == "surface"
                _, x, z, _, _ = house.source["listed"][oid]
                assert box[0] - 1e-6 <= x <= box[2] + 1e-6 and box[1] - 1e-6 <= z <= box[3] + 1e-6  # holds the pivot
                assert _disc_clear(o.footprint(), pts)
        for oid, placement in house.source["placement"].items():
            if catalog.get(by_id[oid].object_type).mount != "surface" or by_id[oid].object_type == "SinkBasin":
                continue
            surface += 1
            lifted += placement.startswith("unlisted support h=")
            on_floor += placement == "floor"
            if placement != "floor":
                continue
            why = house.source["unsupported"][oid]  # every one left on the floor says why
            if why == "footprint crosses an agent disc":
                _, x, z, sx, sz = house.source["listed"][oid]
                dx, dz = house.source["shifted"].get(oid, (0.0, 0.0))
                assert not _disc_clear((x + dx - sx / 2, z + dz - sz / 2, x + dx + sx / 2, z + dz + sz / 2), pts), oid
            else:
                assert why == "pivot inside a doorway or another object's box", (oid, why)
        for o in house.objects:
            if o.object_type == "Doorway":
                assert o.is_open == (not _disc_clear(o.footprint(), pts)), o.object_id
    assert lifted > 0.3 * surface
    assert on_floor < FLOOR_SHARE_BOUND * surface, f"{on_floor} of {surface} surface-mounted objects on the floor"
