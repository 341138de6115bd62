"""The session primitives: map around the start, counted steps, frontiers, walking, interactions, traces."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from eif_agent.envs.base import Pose
from eif_agent.mapping.objects import KnownObject
from eif_agent.tools.session import (
    POSE_ATTEMPTS,
    AgentSession,
    JsonlTrace,
    SessionError,
    entry_face,
    footprint_distance,
    infer_support,
    json_safe,
    redact,
    side_free_fraction,
    solid_footprint,
)

from .conftest import make_session


def test_start_centres_the_map_and_maps_the_first_frame() -> None:
    s, _ = make_session()
    g = s.map.grid
    cx, cz = g.x0 + g.cols * g.resolution / 2, g.z0 + g.rows * g.resolution / 2
    assert (cx, cz) == pytest.approx((s.pose.x, s.pose.z))
    assert s.map.visits == 1 and s.map.explored.any()
    assert s.map.feature_dim == 64  # HashingTextFeatures
    assert s.counters() == {"steps": 0, "failures": 0, "collisions": 0, "metres": 0.0}
    bare, _ = make_session(features=False)
    assert bare.map.feature_dim == 0 and not bare.map.config.features


def test_step_counts_metres_collisions_and_records() -> None:
    records: list[dict] = []
    s, _ = make_session(trace=records.append)
    s.look_around()
    assert s.steps == len([r for r in records if r["event"] == "step"]) > 0
    scan = s.steps
    # walk straight until something blocks the way
    for _ in range(40):
        obs = s.step("MoveAhead")
        if not obs.last_action_success:
            break
    assert s.collisions == 1 and s.failures == 1
    assert s.metres == pytest.approx(0.25 * (s.steps - scan - 1))
    assert s.navigator.blocked_points  # remembered for later plans
    last = records[-1]
    assert last["action"] == "MoveAhead" and last["success"] is False and last["error"]
    json.dumps(records)


def test_step_budget_is_enforced() -> None:
    s, _ = make_session(max_steps=3)
    with pytest.raises(SessionError) as e:
        s.look_around()
    assert e.value.kind == "budget" and s.steps == 3


def test_frontiers_are_tracked_sorted_and_tokenised() -> None:
    s, _ = make_session(0)
    s.look_around()
    fs = s.frontiers()
    assert fs, "house 0's start room has doors"
    assert [f.label for f in fs] == [chr(65 + i) for i in range(len(fs))]
    assert [f.distance_m for f in fs] == sorted(f.distance_m for f in fs)
    assert all(f.distance_m and f.distance_m > 0 for f in fs)
    assert all(f.tokens.shape[1] == 64 and 0 < f.tokens.shape[0] <= 32 for f in fs)
    assert [f.id for f in s.frontiers()] == [f.id for f in fs]  # stable ids when nothing moved
    bare, _ = make_session(0, features=False)
    bare.look_around()
    assert all(f.tokens.size == 0 for f in bare.frontiers())


def test_navigate_to_frontier_walks_and_looks_around() -> None:
    s, _ = make_session(0)
    s.look_around()
    f = s.frontiers()[-1]
    seen = len(s.map.known_objects())
    res = s.navigate_to_frontier(f.id)
    assert res.ok and res.steps > 10 and res.metres > 0
    assert s.frontier_attempts[f.id] == 1
    assert len(s.map.known_objects()) >= seen
    with pytest.raises(SessionError) as e:
        s.navigate_to_frontier(10_000)
    assert e.value.kind == "bad_argument" and "list_frontiers" in e.value.hint


def test_a_frontier_walk_stops_when_the_way_grows_past_the_detour_allowance(monkeypatch) -> None:
    import eif_agent.mapping.navigation as nav_mod

    s, _ = make_session(0)
    s.look_around()
    f = s.frontiers()[-1]
    planned = f.distance_m
    # No allowance at all: the first check on the way (every REPLAN_EVERY steps) ends the walk.
    monkeypatch.setattr(nav_mod, "DETOUR_FACTOR", 0.0)
    monkeypatch.setattr(nav_mod, "DETOUR_SLACK_M", 0.1)
    with pytest.raises(SessionError) as e:
        s.navigate_to_frontier(f.id)
    assert e.value.kind == "unreachable" and "way round grew" in str(e.value)
    assert 0 < e.value.details["steps"] <= nav_mod.REPLAN_EVERY + 12  # stopped early (plus the look-around)
    assert s.frontier_walks_to(f) == 1  # the stopped walk counts
    # With the default allowance the same walk arrives: a plan that holds is never cut.
    monkeypatch.undo()
    t, _ = make_session(0)
    t.look_around()
    g = next(g for g in t.frontiers() if g.id == f.id)
    assert g.distance_m == planned and t.navigate_to_frontier(g.id).ok


def test_a_walk_to_an_object_stops_when_the_way_grows_past_the_detour_allowance(monkeypatch) -> None:
    """hard_dev 9: the first pose for a pen lay past unseen floor, and the walk there toured the
    house for its 300 steps while a pose the agent had seen the pen from was 13 steps away. An
    object walk is detour-checked too: cut short, the next attempt searches again on the new map."""
    import eif_agent.mapping.navigation as nav_mod

    s, _ = make_session(0)
    s.look_around()
    x, z = s.pose.x, s.pose.z
    far = max((o for o in s.map.known_objects() if o.object_type != "Floor"),
              key=lambda o: abs(o.x - x) + abs(o.z - z))
    monkeypatch.setattr(nav_mod, "DETOUR_FACTOR", 0.0)
    monkeypatch.setattr(nav_mod, "DETOUR_SLACK_M", 0.1)
    with pytest.raises(SessionError) as e:
        s.navigate_to_object(far.handle)
    assert e.value.kind == "unreachable" and "way round grew" in str(e.value)
    assert 0 < e.value.details["steps"] <= POSE_ATTEMPTS * nav_mod.REPLAN_EVERY  # each attempt cut early
    monkeypatch.undo()
    t, _ = make_session(0)
    t.look_around()
    assert t.navigate_to_object(far.handle).ok  # with the default allowance it arrives


def test_a_frontier_walked_to_twice_is_dropped_even_under_a_fresh_id() -> None:
    # A small frontier lives only in the fallback pass and returns under a new id; walks count by place too.
    from dataclasses import replace

    s, _ = make_session(0)
    s.look_around()
    f = s.frontiers()[0]
    far = replace(f, id=f.id + 1000, centroid_xz=(f.centroid_xz[0] + 3.0, f.centroid_xz[1]))
    s.count_frontier_walk(far)  # a walk elsewhere does not count against f
    s.count_frontier_walk(replace(f, id=f.id + 2000, centroid_xz=(f.centroid_xz[0] + 0.3, f.centroid_xz[1])))
    assert s.frontier_walks_to(f) == 1 and f.id in [g.id for g in s.frontiers()]
    s.count_frontier_walk(replace(f, id=f.id + 3000))
    assert s.frontier_walks_to(f) == 2 and f.id not in [g.id for g in s.frontiers()]


def test_a_frontier_that_still_runs_past_where_its_walk_arrived_is_dropped() -> None:
    """val_long_large_s11:3: two frontiers each walked to twice, both walks ending at the same point
    and looking the same way; the second walk to each showed nothing new."""
    from eif_agent.mapping.explore import frontier_goal_points
    from eif_agent.tools.session import FrontierArrival

    s, _ = make_session(0)
    s.look_around()
    f = s.frontiers()[0]
    goals = frontier_goal_points(s.map.grid, s.navgrid(), f, s.navigator.tight_penalty)
    point = (float(goals[0][0]), float(goals[0][1]))
    s.frontier_arrivals.append(FrontierArrival(f.id + 1000, (f.centroid_xz[0] + 5.0, f.centroid_xz[1]), point))
    assert f.id in [g.id for g in s.frontiers()]  # an arrival at another frontier does not count
    s.frontier_arrivals.append(FrontierArrival(f.id, f.centroid_xz, (point[0] + 20.0, point[1])))
    assert f.id in [g.id for g in s.frontiers()]  # it receded past the point that walk ended at
    s.frontier_arrivals.append(FrontierArrival(f.id, f.centroid_xz, point))
    assert f.id not in [g.id for g in s.frontiers()]


def test_an_arrival_at_a_frontier_is_recorded_where_the_walk_ended() -> None:
    s, _ = make_session(0)
    s.look_around()
    f = s.frontiers()[-1]
    assert s.navigate_to_frontier(f.id).ok
    assert s.frontier_arrivals[-1].frontier_id == f.id and s.frontier_arrivals[-1].point_xz == (s.pose.x, s.pose.z)


def test_a_pose_the_object_did_not_show_from_is_tried_last() -> None:
    s, _ = make_session()
    s.look_around()
    sofa = s.map.find("Sofa")[0]
    found = s.interaction_pose(sofa)
    assert found is not None
    first = (found[0].x, found[0].z)
    s.blind_spots[sofa.object_id] = [first]
    again = s.interaction_pose(sofa)
    assert again is not None and (again[0].x, again[0].z) != first


def test_navigate_to_object_ends_facing_it_in_reach() -> None:
    s, _ = make_session()
    s.look_around()
    sofa = s.map.find("Sofa")[0]
    res = s.navigate_to_object(sofa.handle)
    assert res.ok and res.in_view and res.distance_m is not None and res.distance_m <= 1.5
    assert sofa.object_id in s.in_view()
    assert s.pose.yaw % 90 == 0 and s.pose.horizon % 30 == 0
    with pytest.raises(SessionError) as e:
        s.navigate_to_object("Unicorn_1")
    assert e.value.kind == "unknown_object"


def test_navigate_to_an_object_in_view_and_in_reach_stays_put() -> None:
    """short_dev 45: a cloth just seen in an open toilet was in reach, and the walk to its 'better' pose
    lost it from view three times; the agent then gave the cloth up."""
    s, _ = make_session()
    s.look_around()
    sofa = s.map.find("Sofa")[0]
    s.navigate_to_object(sofa.handle)
    s.step("MoveBack")  # off the planned pose, the sofa still in the frame and in reach
    sofa = s.known(sofa.object_id)
    assert sofa.object_id in s.in_view() and footprint_distance(sofa, s.pose.x, s.pose.z) <= s.reach
    pose, steps = s.pose, s.steps
    res = s.navigate_to_object(sofa.handle)
    assert res.ok and res.in_view and (s.pose, s.steps) == (pose, steps)


def test_a_pose_that_showed_the_object_is_walked_to_when_the_map_says_none_shows_it(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """val_long_large_s17:29: a CD on a box floor showed in a grazing look over the rim, while the
    map's box said no pose shows it; three walks to poses that "might" gave the CD up."""
    s, _ = make_session()
    s.look_around()
    sofa = s.map.find("Sofa")[0]
    seen_at = s.sighted_from.get(sofa.object_id)
    assert seen_at is not None and footprint_distance(sofa, seen_at.x, seen_at.z) <= s.reach
    while sofa.object_id in s.in_view():  # turn it out of the frame: the walk must go somewhere
        s.step("RotateLeft")
    found = s.interaction_pose(s.known(sofa.object_id))
    assert found is not None
    hopeless = (replace(found[0], visible_fraction=0.0), found[1])
    monkeypatch.setattr(s, "interaction_pose", lambda obj: hopeless)
    walks = []
    real_walk = s._walk

    def walk(points, **kw):  # type: ignore[no-untyped-def]
        walks.append((points[0], kw["final_yaw"], kw["final_horizon"]))
        return real_walk(points, **kw)

    monkeypatch.setattr(s, "_walk", walk)
    s.sighted_from[sofa.object_id] = seen_at
    res = s.navigate_to_object(sofa.handle)
    assert walks[0] == ((seen_at.x, seen_at.z), seen_at.yaw, seen_at.horizon)
    assert res.ok and sofa.object_id in s.in_view()


def test_interact_checks_what_the_agent_knows_first() -> None:
    s, _ = make_session()
    s.look_around()
    steps = s.steps
    with pytest.raises(SessionError) as e:
        s.interact("put", s.map.find("Sofa")[0].handle)
    assert "not holding anything" in e.value.message
    with pytest.raises(SessionError) as e:
        s.interact("juggle", "Sofa_1")
    assert e.value.kind == "bad_argument"
    far = max(s.map.known_objects(), key=lambda o: (o.x - s.pose.x) ** 2 + (o.z - s.pose.z) ** 2)
    with pytest.raises(SessionError) as e:
        s.interact("pickup", far.handle)
    assert e.value.kind == "not_in_view" and "navigate_to_object" in e.value.hint
    assert s.steps == steps  # doomed actions cost no step


def test_pickup_updates_the_map_and_the_hand() -> None:
    s, env = make_session()
    s.look_around()
    pillow = s.map.find("Pillow")[0]
    s.navigate_to_object(pillow.handle)
    res = s.interact("pickup", pillow.handle)
    assert res.held == pillow.handle == s.held_handle
    assert s.known(pillow.object_id) is None  # forgotten: it left its place
    assert env.world.held == pillow.object_id  # (checked against ground truth in the test only)
    with pytest.raises(SessionError) as e:
        s.interact("pickup", s.map.find("Sofa")[0].handle)
    assert "hand is full" in e.value.message


def test_a_put_the_camera_cannot_see_is_remembered_where_it_went(monkeypatch: pytest.MonkeyPatch) -> None:
    """An object put where no frame shows it (a niche) stays on the map, at the receptacle, by the agent's word."""
    s, env = make_session()
    s.look_around()
    pillow = s.map.find("Pillow")[0]
    s.navigate_to_object(pillow.handle)
    s.interact("pickup", pillow.handle)
    sofa = s.map.find("Sofa")[0]
    s.navigate_to_object(sofa.handle)
    monkeypatch.setattr(s, "_fold", lambda obs: None)  # the frames after the put show nothing new
    s.interact("put", sofa.handle)
    monkeypatch.undo()
    again = s.known(pillow.object_id)
    assert again is not None and again.handle == pillow.handle and s.held is None
    x0, z0, x1, z1 = sofa.footprint
    assert x0 <= again.x <= x1 and z0 <= again.z <= z1 and again.y_range[0] == pytest.approx(sofa.y_range[1])
    placed = env.world.objects[pillow.object_id]  # (ground truth, in the test only)
    assert np.hypot(placed.x - again.x, placed.z - again.z) < 0.6  # the near side, as the simulator puts it


def test_pose_search_falls_back_to_a_sliver_only_after_both_lattices(monkeypatch: pytest.MonkeyPatch) -> None:
    import eif_agent.tools.session as session_module

    s, _ = make_session()
    target = s.map.known_objects()[0]
    calls: list[tuple[float, float, str]] = []
    real = session_module.plan_interaction

    def spy(*args, **kwargs):  # type: ignore[no-untyped-def]
        grid = args[2]
        calls.append((kwargs["min_visible"], kwargs["margin"], "optimistic" if grid is optimistic else "pessimistic"))
        return None if len(calls) < 3 else real(*args, **kwargs)

    optimistic = s.navgrid("optimistic")
    monkeypatch.setattr(s, "navgrid", lambda unknown="pessimistic": optimistic if unknown == "optimistic"
                        else AgentSession.navgrid(s, unknown))
    monkeypatch.setattr(session_module, "plan_interaction", spy)
    s.interaction_pose(target)
    assert calls[:3] == [(0.2, 0.1, "pessimistic"), (0.2, 0.1, "optimistic"), (0.05, 0.0, "pessimistic")]


def test_entry_face_is_the_side_the_sight_line_crosses() -> None:
    """Seen from the south-east, eggs in a fridge that opens to +x were seen through +x, not -z."""
    fridge = _known("Fridge|1", (5.3, 3.0, 6.0, 3.9), (0.0, 1.8))
    egg = (5.8, 0.1, 3.6)
    assert entry_face(fridge, (6.6, 1.5, 2.9), egg) == 90.0  # further south than east, line enters +x
    assert entry_face(fridge, (5.6, 1.5, 1.5), egg) == 180.0
    assert entry_face(fridge, (4.5, 1.5, 3.5), egg) == 270.0
    assert entry_face(fridge, (5.6, 1.5, 5.0), egg) == 0.0
    assert entry_face(fridge, (5.6, 1.0, 3.2), egg) is None  # the eye inside the box
    assert entry_face(fridge, (5.7, 4.0, 3.5), egg) is None  # through the top: says nothing of the door


def _known(oid: str, fp: tuple[float, float, float, float], y: tuple[float, float],
           receptacle: str | None = None) -> KnownObject:
    x0, z0, x1, z1 = fp
    return KnownObject(oid, oid.split("|")[0], (x0 + x1) / 2, (z0 + z1) / 2, fp, y, 1, receptacle is not None, 100,
                       handle=oid.split("|")[0] + "_1", receptacle_id=receptacle)


def test_infer_support_from_map_boxes() -> None:
    counter = _known("CounterTop|1", (0.0, 0.0, 2.0, 0.6), (0.0, 0.9))
    bowl = _known("Bowl|1", (0.9, 0.2, 1.1, 0.4), (0.9, 1.0))
    apple = _known("Apple|1", (0.95, 0.25, 1.05, 0.35), (0.92, 1.0))
    mug = _known("Mug|1", (1.5, 0.2, 1.6, 0.3), (0.9, 1.0))
    sofa = _known("Sofa|1", (3.0, 0.0, 5.0, 1.0), (0.0, 0.8))
    fridge = _known("Fridge|1", (6.0, 0.0, 6.8, 0.8), (0.0, 1.8))
    egg = _known("Egg|1", (6.3, 0.3, 6.4, 0.4), (0.5, 0.56), receptacle="Fridge|1")
    tv = _known("Television|1", (3.5, 0.4, 4.5, 0.5), (0.8, 1.4))
    painting = _known("Painting|1", (3.6, 0.45, 4.4, 0.5), (1.4, 2.0))
    known = [counter, bowl, apple, mug, sofa, fridge, egg, tv, painting]
    sup, s = infer_support(apple, known, {})
    assert sup is bowl and s is not None and s.opening == "top"  # the smallest box under it
    sup, s = infer_support(mug, known, {})
    assert sup is counter and s is not None and s.opening is None
    assert infer_support(sofa, known, {}) == (None, None)  # on the floor
    sup, s = infer_support(egg, known, {"Fridge|1": 180.0})
    assert sup is fridge and s is not None and s.opening == 180.0
    assert infer_support(painting, known, {})[0] is None  # a television is no receptacle


def test_side_free_fraction_points_away_from_walls() -> None:
    s, _ = make_session()
    s.look_around()
    sofa = s.map.find("Sofa")[0]
    fractions = {y: side_free_fraction(s.map, sofa.footprint, y) for y in (0.0, 90.0, 180.0, 270.0)}
    assert max(fractions.values()) > 0.3 and min(fractions.values()) < max(fractions.values())


def test_side_free_fraction_counts_unseen_floor_as_possible() -> None:
    """The front of a fridge reached from its side is not seen yet: it must stay a candidate face."""
    s, _ = make_session()
    fp = (s.pose.x + 3.0, s.pose.z + 3.0, s.pose.x + 3.5, s.pose.z + 3.5)  # beyond anything seen
    s.map.explored[:] = False
    s.map.occupancy[:] = False
    assert side_free_fraction(s.map, fp, 0.0) == pytest.approx(0.5)
    r0, c0 = s.map.grid.to_cell(fp[0] - 1.0, fp[1] - 1.0)
    r1, c1 = s.map.grid.to_cell(fp[2] + 1.0, fp[3] + 1.0)
    s.map.occupancy[min(r0, r1):max(r0, r1), min(c0, c1):max(c0, c1)] = True  # walled in on all sides
    assert side_free_fraction(s.map, fp, 0.0) == 0.0


def test_seeing_inside_an_open_receptacle_confirms_its_open_face() -> None:
    """Contents seen from across the room prove which way the open face looks (pose search uses it)."""
    from .conftest import FRIDGE_SEED

    s, _ = make_session(FRIDGE_SEED)
    s.look_around()
    fridge = s.map.find("Fridge")[0]
    s.navigate_to_object(fridge.object_id)
    s.interact("open", fridge.object_id)
    assert s.inside(fridge.object_id) and fridge.object_id in s.openings_seen
    # forget the confirmation and guess a wrong face: the next frame that shows the contents corrects it
    here = s.openings[fridge.object_id]
    s.openings_seen.clear()
    s.openings[fridge.object_id] = (here + 180.0) % 360.0
    s.step("RotateRight")
    s.step("RotateLeft")
    assert fridge.object_id in s.openings_seen and s.openings[fridge.object_id] == here


def test_a_grazing_sight_line_confirms_no_face(monkeypatch: pytest.MonkeyPatch) -> None:
    """short_dev 118: a cloth at the front edge of an open toilet (open to -z), seen from 5.5 m to the
    west along that face, 'entered' through -x; a few cm of footprint decide that, so it proves nothing."""
    from .conftest import FRIDGE_SEED

    s, _ = make_session(FRIDGE_SEED)
    toilet = _known("Toilet|1", (7.67, 3.78, 8.64, 4.3), (0.0, 0.99))
    cloth = replace(_known("Cloth|1", (8.39, 3.81, 8.546, 3.836), (0.05, 0.07), receptacle="Toilet|1"),
                    centroid=(8.468, 3.823))
    monkeypatch.setattr(s, "seen_inside", lambda rid: [cloth])
    s.openings["Toilet|1"] = 270.0
    s._confirm_opening(toilet, Pose(3.0, 3.5, 90.0, 60.0))
    assert "Toilet|1" not in s.openings_seen and s.openings["Toilet|1"] == 270.0  # the guess stands, unconfirmed
    s._confirm_opening(toilet, Pose(8.4, 2.5, 0.0, 60.0))  # from the south, through the open side
    assert "Toilet|1" in s.openings_seen and s.openings["Toilet|1"] == 180.0


def test_solid_footprint_deepens_a_seen_face_away_from_the_viewer() -> None:
    south = Pose(2.75, 9.25, 0.0, 30.0)
    assert solid_footprint((2.41, 10.05, 3.19, 10.05), south, 0.7) == pytest.approx((2.41, 10.05, 3.19, 10.75))
    north = Pose(2.75, 12.0, 180.0, 30.0)
    assert solid_footprint((2.41, 10.05, 3.19, 10.1), north, 0.7) == pytest.approx((2.41, 9.4, 3.19, 10.1))
    whole = (2.41, 10.05, 3.19, 11.13)
    assert solid_footprint(whole, south, 0.7) == whole  # a body already seen keeps its box


def _record_look_in_pose_searches(monkeypatch: pytest.MonkeyPatch, s) -> list:  # type: ignore[no-untyped-def]
    """Make every pose search of a look inside fail, and record the support each one asked with
    (nothing shows inside, and sweeps do nothing)."""
    import eif_agent.tools.session as session_module

    supports = []

    def no_pose(*args, support, **kwargs):  # type: ignore[no-untyped-def]
        supports.append(support)
        return None

    monkeypatch.setattr(session_module, "plan_interaction", no_pose)
    monkeypatch.setattr(s, "sweep", lambda: None)
    monkeypatch.setattr(s, "seen_inside", lambda rid: [])
    return supports


def test_a_fridge_seen_from_its_side_is_looked_into_through_its_other_faces(monkeypatch: pytest.MonkeyPatch) -> None:
    """val_long_large_s3:9: all the map had of the fridge was its south side, a box of no depth, so no
    pose looked in through its west door and the egg on its floor stayed hidden for 1000 steps."""
    from .conftest import FRIDGE_SEED

    s, _ = make_session(FRIDGE_SEED)
    fridge = _known("Fridge|1", (2.41, 10.05, 3.19, 10.05), (0.0, 1.98))
    supports = _record_look_in_pose_searches(monkeypatch, s)
    monkeypatch.setattr(type(s), "pose", property(lambda self: Pose(2.75, 9.25, 0.0, 30.0)))
    monkeypatch.setattr(s, "known", lambda oid: fridge)
    monkeypatch.setattr(s, "opening_candidates", lambda rec: [180.0, 90.0, 270.0])
    s.look_inside(fridge)
    assert [sup.opening for sup in supports] == [90.0, 270.0]
    for sup in supports:  # the body lies north of the face seen, as deep as the catalog's fridge
        x0, z0, x1, z1 = sup.footprint
        assert (x0, x1, z0) == pytest.approx((2.41, 3.19, 10.05)) and z1 - z0 > 0.5


def test_an_opened_box_is_looked_into_from_above_and_no_face_is_guessed(monkeypatch: pytest.MonkeyPatch) -> None:
    """A Box opens on top: the look inside asks for a pose that sees in over its rim ("top"), and no
    face is kept for it, so every later pose search treats it as open-topped (val_long_large_s7:5)."""

    s, _ = make_session()
    box = _known("Box|1", (1.0, 1.0, 1.4, 1.4), (0.75, 1.03))
    supports = _record_look_in_pose_searches(monkeypatch, s)
    s.look_inside(box)
    # the look over the rim, then a look for each quarter of its floor (_floor_look), at the usual gain
    # and at the small one: all open-topped
    assert [sup.opening for sup in supports] == ["top"] * 9 and "Box|1" not in s.openings
    s._confirm_opening(box, Pose(0.0, 1.2, 90.0, 30.0))  # contents seen from the west: still no face
    assert "Box|1" not in s.openings
    cd = _known("CD|1", (1.15, 1.15, 1.25, 1.25), (0.77, 0.78), receptacle="Box|1")
    assert infer_support(cd, [box, cd], s.openings)[1].opening == "top"


def test_the_floor_look_goes_for_the_least_seen_quarter_that_some_pose_shows(monkeypatch: pytest.MonkeyPatch) -> None:
    """val_long_large_s17:29: from beside a box most of its floor showed, all but the strip behind the
    near rim where the CD lay. Each quarter is judged from every pose looked from; the walk goes to
    show the least-seen one that some pose shows better, and none is made once all are seen."""
    from types import SimpleNamespace

    import eif_agent.tools.session as session_module
    from eif_agent.tools.session import BOX_FLOOR_GAIN, footprint_quarters

    s, _ = make_session()
    box = _known("Box|1", (1.0, 1.0, 1.4, 1.4), (0.75, 1.03))
    quarters = footprint_quarters(box.footprint)
    assert quarters[0] == (1.0, 1.0, 1.2, 1.2) and quarters[3] == (1.2, 1.2, 1.4, 1.4)
    here, beside = Pose(0.5, 1.0, 90.0, 60.0), Pose(1.25, 0.75, 0.0, 60.0)
    seen = {(here.x, here.z): [0.9, 0.0, 0.8, 0.1], (beside.x, beside.z): [0.9, 0.9, 0.9, 0.3]}

    def fraction(fp, band, *args, only, **kwargs):  # type: ignore[no-untyped-def]
        assert band == (0.75, 0.80)  # the floor band
        return SimpleNamespace(visible_fraction=seen[only][quarters.index(fp)])

    asked = []

    def plan(fp, band, *args, min_visible, **kwargs):  # type: ignore[no-untyped-def]
        asked.append((quarters.index(fp), round(min_visible, 2)))
        return SimpleNamespace(pose=Pose(1.25, 1.75, 180.0, 60.0)) if fp == quarters[3] else None

    monkeypatch.setattr(session_module, "interaction_pose", fraction)
    monkeypatch.setattr(session_module, "plan_interaction", plan)
    # from here: quarter 1 is least seen but no pose shows it; quarter 3 next, and one does
    assert s._floor_look(box, [here]) is not None
    assert asked == [(1, BOX_FLOOR_GAIN), (3, round(0.1 + BOX_FLOOR_GAIN, 2))]
    asked.clear()
    # from here and beside: each quarter's best look counts; quarter 3 is still under the bar
    assert s._floor_look(box, [here, beside]) is not None and asked == [(3, round(0.3 + BOX_FLOOR_GAIN, 2))]
    seen[(beside.x, beside.z)] = [0.9, 0.9, 0.9, 0.8]
    asked.clear()
    assert s._floor_look(box, [here, beside]) is None and asked == []  # every quarter seen: no walk


def test_the_floor_look_settles_for_a_small_gain_when_no_pose_shows_much(monkeypatch: pytest.MonkeyPatch) -> None:
    """val_long_large_s9:31: a box on a dresser top whose floor no pose showed; from beside the
    dresser each quarter shows a little (0.07–0.15), never 0.25 more, and the book lay there."""
    from types import SimpleNamespace

    import eif_agent.tools.session as session_module
    from eif_agent.tools.session import BOX_FLOOR_GAIN, BOX_FLOOR_MIN_GAIN, footprint_quarters

    s, _ = make_session()
    box = _known("Box|1", (1.0, 1.0, 1.4, 1.4), (0.96, 1.24))
    quarters = footprint_quarters(box.footprint)
    shows = [0.0, 0.15, 0.07, 0.07]  # the best some pose shows of each quarter
    monkeypatch.setattr(session_module, "interaction_pose",
                        lambda *args, **kwargs: SimpleNamespace(visible_fraction=0.0))
    asked = []

    def plan(fp, band, *args, min_visible, **kwargs):  # type: ignore[no-untyped-def]
        asked.append((quarters.index(fp), round(min_visible, 2)))
        ok = shows[quarters.index(fp)] >= min_visible
        return SimpleNamespace(pose=Pose(0.5, 1.25, 90.0, 60.0)) if ok else None

    monkeypatch.setattr(session_module, "plan_interaction", plan)
    assert s._floor_look(box, [Pose(1.25, 0.25, 0.0, 30.0)]) is not None
    assert asked == [(i, BOX_FLOOR_GAIN) for i in range(4)] + [(0, BOX_FLOOR_MIN_GAIN), (1, BOX_FLOOR_MIN_GAIN)]


def test_open_on_a_garbage_can_looks_in_from_above_with_no_simulator_action() -> None:
    """House 2's garbage can holds a cloth that the walk to the can does not show: the "open" of a
    lidless can is a look over its rim, the can counts as looked into, and the cloth lies in it."""
    records: list[dict] = []
    s, env = make_session(2, guarded=True, trace=records.append)
    s.look_around()
    cloth = next(o for o in env.world.objects.values()
                 if o.parent_id and env.world.objects[o.parent_id].object_type == "GarbageCan")
    can = s.known(cloth.parent_id)
    assert can is not None
    s.navigate_to_object(can.handle)
    assert s.known(cloth.object_id) is None
    result = s.interact("open", can.handle)
    assert result.action == "LookInside" and result.steps > 0
    got = s.known(cloth.object_id)
    assert got is not None and got.receptacle_id == can.object_id and got.handle in result.seen_inside
    assert can.object_id in s.map.objects.opened and can.object_id not in s.open_now  # nothing to close
    assert not [r for r in records if r.get("event") == "step" and r["action"] == "OpenObject"]
    assert [r["object"] for r in records if r.get("event") == "looked_into"] == [can.object_id]


def test_an_object_the_map_says_is_hidden_gets_a_pose_that_only_frames_it(monkeypatch: pytest.MonkeyPatch) -> None:
    """short_dev 85: a pepper shaker behind a toaster had no pose in either sight-line tier, and the
    agent gave up on it with 840 actions left; the last tier asks only that it be in the frame."""
    from types import SimpleNamespace

    import eif_agent.tools.session as session_module

    s, _ = make_session()
    shaker = _known("PepperShaker|1", (0.37, 7.72, 0.37, 7.75), (1.0, 1.05))
    asked = []

    def plan(*args, min_visible, margin, **kwargs):  # type: ignore[no-untyped-def]
        asked.append((min_visible, margin))
        return SimpleNamespace(pose=Pose(1.5, 7.5, 270.0, 30.0)) if min_visible == 0.0 else None

    monkeypatch.setattr(session_module, "plan_interaction", plan)
    found = s.interaction_pose(shaker)
    assert found is not None and found[0] == Pose(1.5, 7.5, 270.0, 30.0)
    assert asked == [(0.2, 0.1), (0.2, 0.1), (0.05, 0.0), (0.05, 0.0), (0.0, 0.0)]  # each tier: known floor, then unseen


def test_closing_gives_back_the_cells_the_open_door_filled() -> None:
    """val_long_large_s9:34: three drawers opened to search, mapped as obstacles, stayed on the map
    after they were closed (the score needs as many frames of bare floor), and blocked the only way
    past a bed. The agent knows what its own close did: those cells are free again."""
    from .conftest import FRIDGE_SEED

    s, _ = make_session(FRIDGE_SEED)
    s.look_around()
    fridge = s.map.find("Fridge")[0]
    s.navigate_to_object(fridge.object_id)
    before = s.map.occupancy.copy()
    s.interact("open", fridge.object_id)
    swung = s.swing_cells[fridge.object_id]
    assert swung.size > 0 and not before.flat[swung].any() and s.map.occupancy.flat[swung].all()
    s.interact("close", fridge.object_id)
    assert fridge.object_id not in s.swing_cells
    assert not s.map.occupancy.flat[swung].any() and (s.map.occupancy_score.flat[swung] <= 0).all()


def test_the_cells_an_open_door_filled_follow_a_map_that_grows(monkeypatch: pytest.MonkeyPatch) -> None:
    """A frame between the open and the close grows the map's grid left and down (every cell index
    shifts): the close still gives back the door's cells, at the same places in the house."""
    import eif_agent.tools.session as session_module

    from .conftest import FRIDGE_SEED

    s, _ = make_session(FRIDGE_SEED)
    s.look_around()
    fridge = s.map.find("Fridge")[0]
    s.navigate_to_object(fridge.object_id)
    s.interact("open", fridge.object_id)
    g = s.map.grid
    swung_xz = np.stack(g.to_world(*np.divmod(s.swing_cells[fridge.object_id], g.cols)), axis=1)
    real = session_module.fold_frame

    def growing(m, obs, *args, **kwargs):  # type: ignore[no-untyped-def]
        if m.grid is g:
            m.grow_to(g.covering(g.x0 - 1.0, g.x0 + 1.0, g.z0 - 2.0, g.z0 + 1.0, 0.0))
        return real(m, obs, *args, **kwargs)

    monkeypatch.setattr(session_module, "fold_frame", growing)
    s.interact("close", fridge.object_id)
    assert s.map.grid != g and s.map.grid.offset_of(g) == (40, 20)
    rows, cols = s.map.grid.to_cell(swung_xz[:, 0], swung_xz[:, 1])
    assert not s.map.occupancy[rows, cols].any() and (s.map.occupancy_score[rows, cols] <= 0).all()


def test_a_session_whose_first_grid_is_small_grows_it_and_walks_past_the_first_edge() -> None:
    """A 4 m first grid (2 m round the start): what the look round shows past it is mapped, and
    the walk to an object seen 3 m off arrives (on a fixed grid it lay off the map)."""
    from eif_agent.mapping.config import MapConfig

    s, _ = make_session(config=MapConfig(extent_m=4.0))
    s.look_around()
    assert s.map.grid.rows * s.map.grid.resolution > 8.0 and s.map.grid.cols * s.map.grid.resolution > 8.0
    x, z = s.pose.x, s.pose.z
    far = [o for o in s.map.known_objects() if o.object_type != "Floor" and max(abs(o.x - x), abs(o.z - z)) > 2.5]
    assert far
    res = s.navigate_to_object(far[0].handle)
    assert res.ok, res.reason


def test_an_open_door_across_the_only_way_is_in_the_way_and_one_beside_it_is_not() -> None:
    """The check behind closing a searched receptacle: does freeing its swing reach seen floor beyond it?"""
    s, _ = make_session()
    g = s.map.grid
    s.map.explored[:] = False
    s.map.occupancy[:] = False
    x, z = s.pose.x, s.pose.z

    def cells(x0: float, z0: float, x1: float, z1: float) -> tuple[slice, slice]:
        r0, c0 = (int(v) for v in g.to_cell(x0, z0))
        r1, c1 = (int(v) for v in g.to_cell(x1, z1))
        return slice(min(r0, r1), max(r0, r1) + 1), slice(min(c0, c1), max(c0, c1) + 1)

    s.map.explored[cells(x - 0.5, z - 0.5, x + 0.5, z + 4.0)] = True  # a corridor 1 m wide, 4.5 m long
    across = np.zeros(g.shape, bool)
    across[cells(x - 0.5, z + 2.0, x + 0.5, z + 2.3)] = True  # a door swung across it, 2 m ahead
    s.map.occupancy |= across
    s.swing_cells["Cabinet|1"] = np.flatnonzero(across)
    s.open_now.add("Cabinet|1")
    assert s.in_the_way(recheck=True) == ["Cabinet|1"]
    s.map.occupancy &= ~across
    aside = np.zeros(g.shape, bool)
    aside[cells(x - 0.5, z + 2.0, x - 0.35, z + 2.3)] = True  # the same door, folded against the wall
    s.map.occupancy |= aside
    s.swing_cells["Cabinet|1"] = np.flatnonzero(aside)
    assert s.in_the_way(recheck=True) == []


def test_opening_what_is_already_open_counts_as_found_open() -> None:
    """ "Already open" is the environment's answer to the question the agent asked: it is open, look in."""
    from .conftest import FRIDGE_SEED

    s, env = make_session(FRIDGE_SEED)
    s.look_around()
    fridge = s.map.find("Fridge")[0]
    s.navigate_to_object(fridge.object_id)
    env.step("OpenObject", objectId=fridge.object_id)  # opened behind the agent's back
    res = s.interact("open", fridge.object_id)
    assert res.already and fridge.object_id in s.open_now and res.seen_inside
    with pytest.raises(SessionError, match=r"already closed|not open"):
        s.interact("close", fridge.object_id)
        s.interact("close", fridge.object_id)  # closing twice is still an error


def test_jsonl_trace_flushes_every_record_and_redacts_keys(tmp_path: Path) -> None:
    path = tmp_path / "t" / "trace.jsonl"
    trace = JsonlTrace(path)
    s, _ = make_session(trace=trace)
    s.record({"event": "note", "api_key": "sk-abcdefghijklmnop1234", "openai_api_key": "x",
              "nested": {"Authorization": "Bearer y", "token_count": 3}, "value": "sk-abcdefghijklmnopqrst"})
    s.step("RotateRight")
    lines = [json.loads(line) for line in path.read_text().splitlines()]  # readable before close
    assert [r["event"] for r in lines] == ["start", "note", "step"]
    note = lines[1]
    assert note["api_key"] == note["openai_api_key"] == note["nested"]["Authorization"] == "[redacted]"
    assert note["value"] == "[redacted]" and note["nested"]["token_count"] == 3
    assert "sk-" not in path.read_text()
    trace.close()
    trace({"event": "after close"})  # a closed trace drops records instead of crashing


def test_json_safe_and_redact() -> None:
    value = {"a": np.float32(1.5), "b": np.arange(3), "c": (1, 2), "d": {3, 1}, "e": float("nan"),
             "p": Pose(1.0, 2.0, 90.0, 30.0), "n": None, "k": np.int64(7)}
    out = json_safe(value)
    assert out == {"a": 1.5, "b": [0, 1, 2], "c": [1, 2], "d": [1, 3], "e": None,
                   "p": {"x": 1.0, "z": 2.0, "yaw": 90.0, "horizon": 30.0}, "n": None, "k": 7}
    json.dumps(out)
    assert redact({"password": "p", "list": [{"secret": 1}]}) == {"password": "[redacted]",
                                                                  "list": [{"secret": "[redacted]"}]}


def test_session_is_a_plain_object_graphs_can_hold() -> None:
    s, _ = make_session()
    assert isinstance(s, AgentSession)
    assert s.targets == () and s.held is None
    s.targets = ("Mug", "CoffeeMachine")  # set by whoever plans; used by the attention when present
    s.step("RotateLeft")


def test_attention_weights_follow_the_planners_targets() -> None:
    from eif_agent.envs.house.env import HouseEnv
    from eif_agent.envs.house.procedural import generate_house
    from eif_agent.perception import HashingTextFeatures, RegionAttention

    env = HouseEnv(96, 96)
    feats = HashingTextFeatures()
    attention = RegionAttention(feats)
    s = AgentSession.start(env, env.reset(generate_house(3)), extractor=feats, attention=attention)
    s.step("RotateRight")
    assert attention.weights == []  # no plan step yet: plain fusion, no prompt to score against
    s.targets = ("Sofa",)
    s.look_around()
    assert len(attention.weights) == s.steps - 1  # one weight per frame since the targets were set
    assert all(0.0 <= w <= 1.0 for w in attention.weights)
    assert s.map.n_feature_rows > 0


def test_navigate_to_point_walks_near_a_world_point() -> None:
    session, _ = make_session()
    start = session.pose
    goal = next(p for p in session.navgrid().points(session.navgrid().walkable())
                if 1.0 <= ((p[0] - start.x) ** 2 + (p[1] - start.z) ** 2) ** 0.5 <= 2.0)
    res = session.navigate_to_point(float(goal[0]), float(goal[1]), radius_m=0.5, look_around=False)
    assert res.ok and ((session.pose.x - goal[0]) ** 2 + (session.pose.z - goal[1]) ** 2) ** 0.5 <= 0.5 + 1e-6
    with pytest.raises(SessionError, match="could not reach"):
        session.navigate_to_point(1000.0, 1000.0, look_around=False)


def test_surface_frontiers_are_the_list_only_once_no_floor_frontier_is_left(monkeypatch: pytest.MonkeyPatch) -> None:
    import eif_agent.tools.session as session_module
    from eif_agent.tools.session import SURFACE_FIRST_ID

    s, _ = make_session(0)
    s.look_around()
    floor = s.frontiers()
    assert floor and all(f.kind == "boundary" for f in floor)
    spot = replace(floor[0], kind="surface", distance_m=None)  # stands in for a look spot on seen floor
    monkeypatch.setattr(session_module, "extract_surface_frontiers", lambda *a, **k: [spot])
    assert [f.kind for f in s.frontiers()] == ["boundary"] * len(floor)  # floor frontiers first
    monkeypatch.setattr(s.tracker, "update", lambda *a, **k: [])
    monkeypatch.setattr(session_module, "extract_frontiers", lambda *a, **k: [])
    s.step("RotateRight")  # a map update: the cached list is stale
    (got,) = s.frontiers()
    assert got.kind == "surface" and got.id >= SURFACE_FIRST_ID and got.distance_m is not None
