"""The offline controller: relevance-guided exploration, looking inside receptacles, acting in reach."""

from __future__ import annotations

import numpy as np
import pytest

from eif_agent.mapping.frontiers import Frontier
from eif_agent.models.base import FrontierView, KnownObjectView, MapView, PlanStep
from eif_agent.models.offline_controller import (
    FAIL_LIMIT,
    REWALK_LIMIT,
    SURFACE_LOOK_LIMIT,
    OfflineController,
)


@pytest.fixture()
def controller(embedder) -> OfflineController:
    return OfflineController(embedder=embedder)


def obj(handle: str, d: float, **kw) -> KnownObjectView:
    return KnownObjectView(handle=handle, object_type=handle.rsplit("_", 1)[0], x=0.0, z=0.0, distance_m=d, **kw)


def frontier(fid: int, tokens: np.ndarray) -> Frontier:
    return Frontier(id=fid, label="AB"[fid], centroid_xz=(float(fid), 0.0), centroid_cell=(0, fid),
                    cells=np.zeros((1, 2), np.int64), size=60, tokens=tokens)


def tokens_of(embedder, classes: list[str], n: int = 32) -> np.ndarray:
    """Map tokens as the map stores them: class features of what lies there, plus empty (zero) cells."""
    feats = embedder.class_embeddings(classes)
    rows = np.concatenate([np.repeat(feats, n // (2 * len(classes)), axis=0), np.zeros((n // 2, feats.shape[1]))])
    return rows.astype(np.float32)


def step(action: str, target: str | None = None, receptacle: str | None = None, index: int = 1) -> PlanStep:
    return PlanStep(index=index, text=f"Step {index}. {action} {target}", action=action, target=target,  # type: ignore[arg-type]
                    receptacle=receptacle)


def test_explores_the_frontier_whose_tokens_match_the_target(controller: OfflineController, embedder) -> None:
    bedroom = frontier(0, tokens_of(embedder, ["Bed", "Pillow", "Dresser"]))
    kitchen = frontier(1, tokens_of(embedder, ["Fridge", "CounterTop", "Microwave"]))
    views = [FrontierView(id=0, label="A", centroid_xz=(0, 0), size=60, distance_m=3.0),
             FrontierView(id=1, label="B", centroid_xz=(1, 0), size=60, distance_m=5.0)]
    mv = MapView(frontiers=views, step=1)
    act = controller.act(step("navigate", "Egg"), [bedroom, kitchen], mv)
    assert (act.kind, act.frontier_id) == ("explore", 1)
    act = controller.act(step("navigate", "Pillow"), [bedroom, kitchen], mv)
    assert (act.kind, act.frontier_id) == ("explore", 0)
    scores = controller.frontier_scores(["Egg"], [bedroom, kitchen], mv)
    assert scores[1] > scores[0]


def test_without_tokens_the_nearer_frontier_wins(controller: OfflineController) -> None:
    views = [FrontierView(id=4, label="A", centroid_xz=(0, 0), size=60, distance_m=7.0),
             FrontierView(id=9, label="B", centroid_xz=(1, 0), size=60, distance_m=2.0)]
    act = controller.act(step("navigate", "Egg"), [], MapView(frontiers=views, step=1))
    assert (act.kind, act.frontier_id) == ("explore", 9)


def test_opens_a_closed_fridge_when_looking_for_an_egg(controller: OfflineController) -> None:
    views = [FrontierView(id=0, label="A", centroid_xz=(0, 0), size=60, distance_m=1.0)]
    far = MapView(known_objects=[obj("Fridge_1", 3.0, is_open=False), obj("Drawer_1", 1.0, is_open=False)],
                  frontiers=views, step=1)
    act = controller.act(step("navigate", "Egg"), [], far)
    assert (act.kind, act.target) == ("navigate", "Fridge_1")  # not the drawer: eggs are not kept there
    near = far.model_copy(update={"known_objects": [obj("Fridge_1", 0.8, is_open=False)]})
    act = controller.act(step("navigate", "Egg"), [], near)
    assert (act.kind, act.target) == ("open", "Fridge_1") and "Egg" in act.reason
    searched = near.model_copy(update={"searched": ["Fridge_1"]})
    assert controller.act(step("navigate", "Egg"), [], searched).kind == "explore"  # its door is in no one's way


def test_acts_when_the_object_is_known_and_in_reach(controller: OfflineController) -> None:
    s = step("pickup", "Apple_1")
    act = controller.act(s, [], MapView(known_objects=[obj("Apple_1", 3.0)]))
    assert (act.kind, act.target, act.completes_step) == ("navigate", "Apple_1", False)
    act = controller.act(s, [], MapView(known_objects=[obj("Apple_1", 0.6)]))
    assert (act.kind, act.target, act.completes_step) == ("pickup", "Apple_1", True)
    told = MapView(known_objects=[obj("Apple_1", 0.6)], in_reach=[])  # the caller's word beats distance
    assert controller.act(step("pickup", "Apple_1", index=2), [], told).kind == "navigate"


def test_after_arriving_it_acts_even_past_its_own_reach(controller: OfflineController) -> None:
    """The pose search may stand at 1.47 m (a sliver at the edge of reach): walking again goes nowhere."""
    s = step("pickup", "Bread_1")
    far = MapView(known_objects=[obj("Bread_1", 1.46)])
    assert controller.act(s, [], far).kind == "navigate"
    arrived = far.model_copy(update={"last_action_success": True})
    act = controller.act(s, [], arrived)
    assert (act.kind, act.target) == ("pickup", "Bread_1")
    failed = OfflineController(embedder=controller.embedder)
    failed.act(s, [], far)
    assert failed.act(s, [], far.model_copy(update={"last_action_success": False})).kind == "navigate"


def test_a_class_target_resolves_to_the_nearest_known_instance(controller: OfflineController) -> None:
    mv = MapView(known_objects=[obj("Apple_1", 4.0), obj("Apple_2", 2.0)])
    act = controller.act(step("navigate", "Apple"), [], mv)
    assert (act.kind, act.target, act.completes_step) == ("navigate", "Apple_2", True)


def test_heat_walks_the_alfred_expansion(controller: OfflineController) -> None:
    s = step("heat", "Potato_1", "Microwave_1")
    mv = MapView(known_objects=[obj("Microwave_1", 0.7, is_open=False)], held="Potato_1")
    kinds = []
    for _ in range(8):  # the caller's bookkeeping after each successful action
        act = controller.act(s, [], mv)
        kinds.append((act.kind, act.target, act.completes_step))
        opened = ["Microwave_1"] if act.kind == "open" else ([] if act.kind == "close" else mv.opened)
        held = {"put": None, "pickup": "Potato_1"}.get(act.kind, mv.held)
        mv = mv.model_copy(update={"last_action_success": True, "opened": opened, "held": held})
    assert kinds == [("open", "Microwave_1", False), ("put", "Microwave_1", False), ("close", "Microwave_1", False),
                     ("toggle_on", "Microwave_1", False), ("toggle_off", "Microwave_1", False),
                     ("open", "Microwave_1", False), ("pickup", "Potato_1", False), ("close", "Microwave_1", True)]


def test_a_failed_action_is_retried(controller: OfflineController) -> None:
    s = step("cool", "Apple_1", "Fridge_1")
    mv = MapView(known_objects=[obj("Fridge_1", 0.7)], opened=["Fridge_1"], held="Apple_1")
    assert controller.act(s, [], mv).kind == "put"  # already open: straight to the put
    failed = mv.model_copy(update={"last_action_success": False})
    face = controller.act(s, [], failed)  # first failure: walk to face the fridge, then retry
    assert (face.kind, face.target) == ("navigate", "Fridge_1")
    ok = failed.model_copy(update={"last_action_success": True})
    assert controller.act(s, [], ok).kind == "put"
    assert controller.act(s, [], failed).kind == "put"  # a second failure is retried in place
    assert controller.act(s, [], ok).kind == "close"


def test_put_into_a_closed_fridge_opens_it_first_and_closes_it_after(controller: OfflineController) -> None:
    s = step("put", "Egg_1", "Fridge_1")
    mv = MapView(known_objects=[obj("Fridge_1", 0.9, is_open=False)], held="Egg_1")
    assert controller.act(s, [], mv).kind == "open"
    mv = mv.model_copy(update={"opened": ["Fridge_1"], "last_action_success": True})
    act = controller.act(s, [], mv)
    assert (act.kind, act.target, act.completes_step) == ("put", "Fridge_1", False)
    act = controller.act(s, [], mv.model_copy(update={"held": None}))
    assert (act.kind, act.target, act.completes_step) == ("close", "Fridge_1", True)  # a fridge chills once closed


def test_clean_toggles_the_faucet_by_the_basin(controller: OfflineController) -> None:
    s = step("clean", "Mug_1", "SinkBasin_1")
    mv = MapView(known_objects=[obj("SinkBasin_1", 0.5), obj("Faucet_1", 0.6)], held="Mug_1",
                 last_action_success=True)
    kinds = []
    for _ in range(4):
        kinds.append(controller.act(s, [], mv).kind)
        mv = mv.model_copy(update={"held": {"put": None, "pickup": "Mug_1"}.get(kinds[-1], mv.held)})
    assert kinds == ["put", "toggle_on", "toggle_off", "pickup"]


def test_clean_in_another_basin_runs_that_basins_faucet(controller: OfflineController) -> None:
    """A full basin given up for another: the water must run over the one the object went into."""
    def at(handle: str, x: float) -> KnownObjectView:
        return KnownObjectView(handle=handle, object_type=handle.rsplit("_", 1)[0], x=x, z=0.0, distance_m=0.5)
    s = step("clean", "Pan_1", "SinkBasin_1")
    mv = MapView(known_objects=[at("SinkBasin_1", 0.0), at("Faucet_1", 0.1), at("SinkBasin_2", 5.0),
                                at("Faucet_2", 5.1), at("Pan_1", 0.0)], held="Pan_1", last_action_success=True)
    assert (controller.act(s, [], mv).kind, controller._last) == ("put", ("put", "SinkBasin_1"))
    full = mv.model_copy(update={"last_action_success": False})
    acts = [controller.act(s, [], full) for _ in range(3)]  # face it, full again, then the other basin
    assert [(a.kind, a.target) for a in acts][-1] == ("put", "SinkBasin_2")
    put = mv.model_copy(update={"held": None})
    act = controller.act(s, [], put)
    assert (act.kind, act.target) == ("toggle_on", "Faucet_2")


def test_own_open_drawers_beside_a_box_are_closed_before_it_is_opened(controller: OfflineController) -> None:
    """Drawers searched first stand where the poses that see into the box on the same dresser are."""
    def at(handle: str, x: float, d: float = 0.8, **kw) -> KnownObjectView:
        return KnownObjectView(handle=handle, object_type=handle.rsplit("_", 1)[0], x=x, z=0.0, distance_m=d, **kw)
    s = step("navigate", "KeyChain")
    drawers = [at("Drawer_1", 0.0, is_open=False), at("Drawer_2", 0.1, is_open=False),
               at("Drawer_3", 4.0, is_open=False), at("Box_1", 0.2, 0.9, is_open=False)]
    mv = MapView(known_objects=drawers, step=1, last_action_success=True)
    opened: list[str] = []
    acts = []
    for _ in range(8):
        act = controller.act(s, [], mv)
        acts.append((act.kind, act.target))
        if act.kind == "open":
            opened.append(str(act.target))
        elif act.kind == "close":
            opened.remove(str(act.target))
        searched = sorted({*mv.searched, *opened})
        mv = mv.model_copy(update={"opened": list(opened), "searched": searched, "in_the_way": []})
        if act.target == "Box_1" and act.kind == "open":
            break
    assert acts[:3] == [("open", "Drawer_1"), ("open", "Drawer_2"), ("open", "Drawer_3")]
    # Drawer_3 stands 4 m away, on other furniture: it stays open; the two beside the box are closed
    assert acts[3:] == [("close", "Drawer_1"), ("close", "Drawer_2"), ("open", "Box_1")]


def test_the_cabinet_a_box_stands_in_is_not_closed_before_the_box_is_opened(controller: OfflineController) -> None:
    """val_long_large_s17:7: the box (and the book in it) was seen inside the cabinet just opened."""
    s = step("navigate", "Book")
    cabinet = KnownObjectView(handle="Cabinet_1", object_type="Cabinet", x=0.0, z=0.0, distance_m=0.6, is_open=False)
    mv = MapView(known_objects=[cabinet], step=1, last_action_success=True)
    assert (controller.act(s, [], mv).kind, controller._last) == ("open", ("open", "Cabinet_1"))
    box = KnownObjectView(handle="Box_1", object_type="Box", x=0.1, z=0.0, distance_m=0.7, is_open=False,
                          inside_opened_receptacle=True, receptacle="Cabinet_1")
    mv = mv.model_copy(update={"known_objects": [cabinet.model_copy(update={"is_open": True}), box],
                               "opened": ["Cabinet_1"], "searched": ["Cabinet_1"], "in_the_way": []})
    act = controller.act(s, [], mv)
    assert (act.kind, act.target) == ("open", "Box_1")


def test_skips_what_is_already_done(controller: OfflineController) -> None:
    s = step("cool", "Apple_1", "Fridge_1")
    mv = MapView(known_objects=[obj("Fridge_1", 0.7), obj("Apple_1", 0.7)], opened=["Fridge_1"], held=None)
    assert controller.act(s, [], mv).kind == "close"  # open and put are done: the apple is already inside


def test_gives_up_on_a_receptacle_it_cannot_reach(controller: OfflineController) -> None:
    views = [FrontierView(id=3, label="A", centroid_xz=(0, 0), size=60, distance_m=6.0)]
    mv = MapView(known_objects=[obj("Fridge_1", 3.0, is_open=False)], frontiers=views, step=1)
    assert controller.act(step("navigate", "Egg"), [], mv).target == "Fridge_1"
    failed = mv.model_copy(update={"last_action_success": False})
    assert controller.act(step("navigate", "Egg"), [], failed).target == "Fridge_1"
    act = controller.act(step("navigate", "Egg"), [], failed)  # two failed walks: look elsewhere
    assert (act.kind, act.frontier_id) == ("explore", 3)


def test_a_closed_door_is_opened_when_nothing_is_left(controller: OfflineController) -> None:
    mv = MapView(known_objects=[obj("Doorway_1", 0.5)], step=3)
    act = controller.act(step("navigate", "Bed"), [], mv)
    assert (act.kind, act.target) == ("open", "Doorway_1")


def test_a_walk_that_arrived_short_of_reach_is_followed_by_the_open(controller: OfflineController) -> None:
    """The walk's "arrived" is the word: walking again would arrive at once, forever (short_dev 30)."""
    mv = MapView(known_objects=[obj("Doorway_1", 2.5)], step=3)
    act = controller.act(step("navigate", "Bed"), [], mv)
    assert (act.kind, act.target) == ("navigate", "Doorway_1")
    arrived = mv.model_copy(update={"last_action_success": True})
    act = controller.act(step("navigate", "Bed"), [], arrived)
    assert (act.kind, act.target) == ("open", "Doorway_1")
    kinds = []
    for _ in range(6):  # every open fails (it is no door): the search gives it up within a few decisions
        ok = act.kind == "navigate"  # walks arrive at once, opens fail
        act = controller.act(step("navigate", "Bed"), [], mv.model_copy(update={"last_action_success": ok}))
        kinds.append(act.kind)
        if act.kind == "done":
            break
    assert kinds[-1] == "done" and "nothing left" in act.reason, kinds


def test_a_given_up_walk_is_tried_again_when_the_search_runs_dry(controller: OfflineController, embedder) -> None:
    """The map grew since the walks were given up, and each failed walk marks the poses that did not
    show it: a pepper shaker behind a toaster got its pose on the tenth walk (short_dev 32)."""
    mv = MapView(known_objects=[obj("PepperShaker_1", 3.0)], step=3)
    act = controller.act(step("navigate", "PepperShaker_1"), [], mv)
    assert (act.kind, act.target) == ("navigate", "PepperShaker_1")

    def failed(frontiers: list[FrontierView]) -> MapView:  # what the graph feeds back after a failed walk
        return mv.model_copy(update={"last_action_success": False, "unusable": controller.unusable(),
                                     "frontiers": frontiers})

    views = [FrontierView(id=0, label="A", centroid_xz=(0, 0), size=60, distance_m=2.0)]
    for _ in range(FAIL_LIMIT + 1):  # given up; while a frontier is left, it is explored instead
        act = controller.act(step("navigate", "PepperShaker"), [frontier(0, tokens_of(embedder, ["Sofa"]))],
                             failed(views))
        if act.kind == "explore":
            break
    assert act.kind == "explore", act
    rewalks, kinds = 0, []
    for _ in range(40):  # nothing left: a few more rounds of walks, then done
        act = controller.act(step("navigate", "PepperShaker"), [], failed([]))
        kinds.append(act.kind)
        if act.kind == "done":
            break
        assert (act.kind, act.target) == ("navigate", "PepperShaker_1"), act
        rewalks += "try again" in act.reason
    assert act.kind == "done" and "nothing left" in act.reason, kinds
    assert rewalks == REWALK_LIMIT, kinds


def test_done_and_nothing_left(controller: OfflineController) -> None:
    assert controller.act(PlanStep(index=5, text="Step 5. Task completed.", action="done", done=True), [],
                          MapView()).kind == "done"
    act = controller.act(step("navigate", "Egg"), [], MapView(step=4))
    assert act.kind == "done" and "nothing left" in act.reason


def test_deterministic(embedder) -> None:
    fs = [frontier(0, tokens_of(embedder, ["Sofa"])), frontier(1, tokens_of(embedder, ["Sink"]))]
    views = [FrontierView(id=i, label="AB"[i], centroid_xz=(0, 0), size=9, distance_m=2.0) for i in (0, 1)]
    mv = MapView(frontiers=views, step=2)
    a = [OfflineController(embedder=embedder).act(step("navigate", "SoapBar"), fs, mv) for _ in range(2)]
    assert a[0] == a[1] and a[0].model_dump_json() == a[1].model_dump_json()


def test_last_resort_looks_in_any_receptacle_that_can_hold_it(controller: OfflineController) -> None:
    # a Cup is not usually kept in a Microwave, but with nothing left to explore it is worth a look
    mv = MapView(known_objects=[obj("Microwave_1", 0.9, is_open=False)], step=5)
    act = controller.act(step("navigate", "Cup"), [], mv)
    assert (act.kind, act.target) == ("open", "Microwave_1") and "can hold" in act.reason


def test_a_garbage_can_is_looked_into_only_once_nothing_else_is_left(controller: OfflineController) -> None:
    """long_large_40:7: the soap bar lay in the bathroom's garbage can; the look in from above is an
    "open" of the can, after the cabinets that can hold it and never as an at-hand look."""
    views = [FrontierView(id=0, label="A", centroid_xz=(0, 0), size=60, distance_m=4.0)]
    can = obj("GarbageCan_1", 0.6)
    act = controller.act(step("navigate", "SoapBar"), [], MapView(known_objects=[can], frontiers=views, step=5))
    assert (act.kind, act.frontier_id) == ("explore", 0)  # at hand, yet exploring comes first
    fresh = OfflineController(embedder=controller.embedder)
    both = MapView(known_objects=[can, obj("Cabinet_1", 2.0, is_open=False)], step=6)
    assert (fresh.act(step("navigate", "SoapBar"), [], both).target) == "Cabinet_1"  # nearer, but a can comes last
    done = both.model_copy(update={"searched": ["Cabinet_1"], "step": 7})
    act = fresh.act(step("navigate", "SoapBar"), [], done)
    assert (act.kind, act.target) == ("open", "GarbageCan_1") and "nothing is left to explore or open" in act.reason
    looked = done.model_copy(update={"searched": ["Cabinet_1", "GarbageCan_1"], "step": 8})
    assert fresh.act(step("navigate", "SoapBar"), [], looked).kind == "done"
    # a pot cannot be in a garbage can: nothing to look into
    assert OfflineController(embedder=controller.embedder).act(
        step("navigate", "Pot"), [], MapView(known_objects=[can], step=9)).kind == "done"


def test_a_receptacle_that_can_hold_it_is_opened_first_when_at_hand(controller: OfflineController) -> None:
    """val_long_large_s3:26: the pot was in the fridge beside the cabinets searched, and it was opened
    only after the whole house was explored, which 1000 steps did not reach."""
    views = [FrontierView(id=0, label="A", centroid_xz=(0, 0), size=60, distance_m=4.0)]
    near = MapView(known_objects=[obj("Microwave_1", 1.2, is_open=False)], frontiers=views, step=5)
    act = controller.act(step("navigate", "Cup"), [], near)
    assert (act.kind, act.target) == ("open", "Microwave_1") and "at hand" in act.reason
    far = MapView(known_objects=[obj("Microwave_1", 3.0, is_open=False)], frontiers=views, step=6)
    act = OfflineController(embedder=controller.embedder).act(step("navigate", "Cup"), [], far)
    assert (act.kind, act.frontier_id) == ("explore", 0)  # across the room, exploring on comes first


def test_a_thing_seen_in_a_receptacle_closed_since_is_reached_by_opening_it(controller: OfflineController) -> None:
    """val_long_large_s5:6: the plate seen in the microwave, which the agent then used and closed to heat the
    tomato; three walks to the plate arrived where the door hid it, and the task substituted a bowl."""
    plate = obj("Plate_1", 0.6, receptacle="Microwave_1", inside_opened_receptacle=True)
    shut = MapView(known_objects=[obj("Microwave_1", 0.5, is_open=False), plate], held="Tomato_1")
    for s in (step("navigate", "Plate_1"), step("put", "Tomato_1", "Plate_1")):
        act = OfflineController(embedder=controller.embedder).act(s, [], shut)
        assert (act.kind, act.target) == ("open", "Microwave_1") and "closed" in act.reason
    far = shut.model_copy(update={"known_objects": [obj("Microwave_1", 3.0, is_open=False), plate]})
    act = OfflineController(embedder=controller.embedder).act(step("navigate", "Plate_1"), [], far)
    assert (act.kind, act.target) == ("navigate", "Microwave_1")  # walk to the door first
    open_now = MapView(known_objects=[obj("Microwave_1", 0.5, is_open=True), plate], held="Tomato_1")
    act = OfflineController(embedder=controller.embedder).act(step("navigate", "Plate_1"), [], open_now)
    assert (act.kind, act.target) == ("navigate", "Plate_1")


def test_reports_what_it_gave_up_on(controller: OfflineController) -> None:
    s = step("put", "Cup_1", "Dresser_1")
    mv = MapView(known_objects=[obj("Dresser_1", 0.5)], held="Cup_1")
    controller.act(s, [], mv)
    failed = mv.model_copy(update={"last_action_success": False})
    ok = mv.model_copy(update={"last_action_success": True})
    assert controller.act(s, [], failed).kind == "navigate"  # the put failed: face the dresser first
    assert controller.act(s, [], ok).kind == "put"
    controller.act(s, [], failed)  # the second put fails too
    assert controller.unusable() == ["Dresser_1"]


def test_a_full_cabinet_is_replaced_by_another_which_is_opened_first(controller: OfflineController) -> None:
    s = step("put", "Newspaper_1", "Cabinet_2")
    cabinets = [obj("Cabinet_2", 0.5, is_open=False), obj("Cabinet_1", 0.6, is_open=False)]
    mv = MapView(known_objects=cabinets, held="Newspaper_1")
    assert (controller.act(s, [], mv).kind, controller._last) == ("open", ("open", "Cabinet_2"))
    ok = mv.model_copy(update={"last_action_success": True, "opened": ["Cabinet_2"]})
    full = ok.model_copy(update={"last_action_success": False})
    assert controller.act(s, [], ok).target == "Cabinet_2"  # put: "no valid positions"
    assert controller.act(s, [], full).kind == "navigate"  # face it and try once more
    assert controller.act(s, [], ok).kind == "put"
    act = controller.act(s, [], full)  # full twice: the other cabinet, opened before the put
    assert (act.kind, act.target) == ("open", "Cabinet_1")
    act = controller.act(s, [], ok)
    assert (act.kind, act.target) == ("put", "Cabinet_1")
    act = controller.act(s, [], ok.model_copy(update={"held": None}))
    assert (act.kind, act.target, act.completes_step) == ("close", "Cabinet_1", True)  # the one it used


def test_a_class_receptacle_is_never_pinned_to_an_instance_that_filled_up(controller: OfflineController) -> None:
    # after a re-plan the step names the class; both side tables on the map fill up in turn
    s = step("put", "Pot_1", "SideTable")
    views = [FrontierView(id=3, label="A", centroid_xz=(0, 0), size=60, distance_m=6.0)]
    mv = MapView(known_objects=[obj("SideTable_3", 0.5), obj("SideTable_4", 0.6)], held="Pot_1",
                 frontiers=views, step=200)
    ok = mv.model_copy(update={"last_action_success": True})
    full = mv.model_copy(update={"last_action_success": False})
    assert controller.act(s, [], mv).target == "SideTable_3"
    assert controller.act(s, [], full).kind == "navigate"  # face it, try again
    assert controller.act(s, [], ok).target == "SideTable_3"
    act = controller.act(s, [], full)  # full: the other table
    assert (act.kind, act.target) == ("put", "SideTable_4")
    assert controller.act(s, [], full).kind == "navigate"
    assert controller.act(s, [], ok).target == "SideTable_4"
    kinds = [controller.act(s, [], full).kind for _ in range(3)]  # full too, and no other table known
    assert kinds[-1] == "done"  # the planner re-plans around both
    act = controller.act(s, [], mv.model_copy(update={"unusable": controller.unusable()}))
    assert (act.kind, act.frontier_id) == ("explore", 3)  # look for another, not SideTable_4 again


def test_an_open_of_a_replacing_receptacle_that_fails_is_faced_and_tried_again(controller: OfflineController) -> None:
    s = step("put", "Bottle_1", "Box")
    mv = MapView(known_objects=[obj("Box_2", 0.9, is_open=False)], held="Bottle_1")
    controller._index = 1  # the open went to a box given up on since: the sub-plan is at its put
    controller._key = (1, "put", "Bottle", "Box")
    assert (controller.act(s, [], mv).kind, controller._last) == ("open", ("open", "Box_2"))
    unseen = mv.model_copy(update={"last_action_success": False})  # "Box_2 is not in view"
    assert controller.act(s, [], unseen).kind == "navigate"
    arrived = mv.model_copy(update={"last_action_success": True})
    assert controller.act(s, [], arrived).kind == "open"
    act = controller.act(s, [], arrived.model_copy(update={"opened": ["Box_2"]}))
    assert (act.kind, act.target) == ("put", "Box_2")
    # an open that keeps failing gives way to the put after STATE_RETRIES tries, as in the sub-plan
    other = OfflineController(embedder=controller.embedder)
    other._index, other._key = 1, (1, "put", "Bottle", "Box")
    assert other.act(s, [], mv).kind == "open"
    assert other.act(s, [], unseen).kind == "navigate"  # the first failure: face it
    assert other.act(s, [], arrived).kind == "open"
    assert other.act(s, [], unseen).kind == "put"  # the second: go ahead


def test_a_receptacle_bound_after_a_replan_is_opened_before_the_put(controller: OfflineController) -> None:
    mv = MapView(known_objects=[obj("Cabinet_2", 0.5, is_open=False)], held="Pan_1")
    first = step("put", "Pan_1", "Cabinet_2")
    assert controller.act(first, [], mv).kind == "open"
    ok = mv.model_copy(update={"last_action_success": True, "opened": ["Cabinet_2"]})
    assert controller.act(first, [], ok).kind == "put"
    # the put fails, the planner gives up on Cabinet_2 and names the class (the step's key is the
    # same), and the agent walks to a cabinet found since: it was never opened, so open it rather
    # than put into a closed door
    controller.act(first, [], ok.model_copy(update={"last_action_success": False}))
    later = ok.model_copy(update={"unusable": ["Cabinet_2"],
                                  "known_objects": [*mv.known_objects, obj("Cabinet_3", 0.4, is_open=False)]})
    act = controller.act(step("put", "Pan_1", "Cabinet"), [], later)
    assert (act.kind, act.target) == ("open", "Cabinet_3")


def test_heat_survives_a_caller_that_reports_little(controller: OfflineController) -> None:
    # the caller passes the map's sticky ever-opened set and no action results: the controller's
    # own record of what it opened and closed keeps the second "open" in the sequence
    s = step("heat", "Potato_1", "Microwave_1")
    mv = MapView(known_objects=[obj("Microwave_1", 0.7)], held="Potato_1")
    kinds = []
    for _ in range(8):
        act = controller.act(s, [], mv)
        kinds.append(act.kind)
        held = {"put": None, "pickup": "Potato_1"}.get(act.kind, mv.held)
        sticky = ["Microwave_1"] if "open" in kinds else []
        mv = mv.model_copy(update={"held": held, "opened": sticky})
    assert kinds == ["open", "put", "close", "toggle_on", "toggle_off", "open", "pickup", "close"]


def test_surface_frontiers_come_last_in_the_search(controller: OfflineController) -> None:
    """A furniture top never seen from close by (short_dev 106's potato beside the microwave) is worth a
    look, but only once the doors and receptacles that can hold the target have been tried."""
    surface = [FrontierView(id=100_000, label="A", centroid_xz=(0, 0), size=40, distance_m=3.0, kind="surface")]
    door = obj("Doorway_1", 4.0, is_open=False)
    mv = MapView(known_objects=[door], frontiers=surface, step=5)
    act = controller.act(step("navigate", "Potato"), [], mv)
    assert (act.kind, act.target) == ("navigate", "Doorway_1"), act
    act = OfflineController(embedder=controller.embedder).act(step("navigate", "Potato"), [],
                                                            mv.model_copy(update={"known_objects": []}))
    assert (act.kind, act.frontier_id) == ("explore", 100_000) and "furniture top" in act.reason, act
    assert mv.exploration_done()  # the planner's view: the floor is explored, an absent class may be substituted


def test_a_floor_frontier_is_explored_before_any_surface_frontier(controller: OfflineController) -> None:
    views = [FrontierView(id=100_000, label="A", centroid_xz=(0, 0), size=40, distance_m=1.0, kind="surface"),
             FrontierView(id=3, label="B", centroid_xz=(1, 0), size=60, distance_m=9.0)]
    act = controller.act(step("navigate", "Potato"), [], MapView(frontiers=views, step=5))
    assert (act.kind, act.frontier_id) == ("explore", 3)
    assert not MapView(frontiers=views, step=5).exploration_done()


def test_only_a_few_surfaces_are_looked_at_for_one_class(controller: OfflineController) -> None:
    """An absent plate sent the agent round every counter (15 walks, 490 actions) before the planner
    could re-plan: each surface is walked to once, and at most SURFACE_LOOK_LIMIT of them per class."""
    surfaces = [FrontierView(id=100_000 + i, label="ABCDEF"[i], centroid_xz=(i, 0), size=40, distance_m=1.0 + i,
                             kind="surface") for i in range(SURFACE_LOOK_LIMIT + 2)]
    mv = MapView(frontiers=surfaces, step=5, last_action_success=True)
    walked = []
    for _ in range(SURFACE_LOOK_LIMIT + 2):
        act = controller.act(step("navigate", "Plate"), [], mv)
        if act.kind == "done":
            break
        walked.append(act.frontier_id)
    assert act.kind == "done" and "nothing left" in act.reason
    assert walked == [100_000 + i for i in range(SURFACE_LOOK_LIMIT)]  # nearest first, each once
    act = controller.act(step("navigate", "Cup"), [], mv)  # another class gets its own looks
    assert (act.kind, act.frontier_id) == ("explore", 100_000)


def test_no_surface_is_looked_at_for_furniture(controller: OfflineController) -> None:
    """An armchair or a microwave shows from across the room: an unseen one is not on a counter top."""
    surface = [FrontierView(id=100_000, label="A", centroid_xz=(0, 0), size=40, distance_m=1.0, kind="surface")]
    for target in ("ArmChair", "Microwave"):
        act = controller.act(step("navigate", target), [], MapView(frontiers=surface, step=5))
        assert act.kind == "done" and "nothing left" in act.reason, (target, act)


def test_what_was_opened_to_search_is_closed_when_it_holds_none_and_is_in_the_way(
        controller: OfflineController) -> None:
    """val_long_large_s9:34: three dresser drawers left open closed the only way past a bed, and the
    search ended "nothing left to explore" after 78 actions."""
    views = [FrontierView(id=0, label="A", centroid_xz=(0, 0), size=60, distance_m=4.0)]
    shut = MapView(known_objects=[obj("Drawer_1", 0.8, is_open=False)], frontiers=views, step=5)
    act = controller.act(step("navigate", "Knife"), [], shut)
    assert (act.kind, act.target) == ("open", "Drawer_1")
    empty = MapView(known_objects=[obj("Drawer_1", 0.8, is_open=True)], frontiers=views, opened=["Drawer_1"],
                    searched=["Drawer_1"], in_the_way=["Drawer_1"], last_action_success=True, step=6)
    act = controller.act(step("navigate", "Knife"), [], empty)
    assert (act.kind, act.target) == ("close", "Drawer_1") and "Knife" in act.reason
    closed = empty.model_copy(update={"known_objects": [obj("Drawer_1", 0.8, is_open=False)], "opened": [],
                                      "in_the_way": [], "step": 7})
    assert controller.act(step("navigate", "Knife"), [], closed).kind == "explore"  # and not opened again
    # open but in no one's way: left open (its inside may show from elsewhere later)
    other = OfflineController(embedder=controller.embedder)
    assert other.act(step("navigate", "Knife"), [], shut).kind == "open"
    aside = empty.model_copy(update={"in_the_way": []})
    assert other.act(step("navigate", "Knife"), [], aside).kind == "explore"


def test_with_nothing_left_to_explore_an_open_door_in_the_way_is_closed(controller: OfflineController) -> None:
    far = MapView(known_objects=[obj("Cabinet_1", 3.0, is_open=True)], opened=["Cabinet_1"], searched=["Cabinet_1"],
                  in_the_way=["Cabinet_1"], exhausted=True, step=9)
    act = controller.act(step("navigate", "Knife"), [], far)
    assert (act.kind, act.target) == ("navigate", "Cabinet_1") and "in the way" in act.reason
    near = far.model_copy(update={"known_objects": [obj("Cabinet_1", 0.7, is_open=True)]})
    assert controller.act(step("navigate", "Knife"), [], near).kind == "close"


def test_the_walk_to_a_door_in_the_way_is_made_once_and_ends_in_the_close(controller: OfflineController) -> None:
    """LLM-Planner on val_long_large_s3:9: the walk to a far drawer in the way mapped a new frontier,
    the search explored it, ran dry, and walked back: 250 actions for one close."""
    far = MapView(known_objects=[obj("Drawer_2", 4.0, is_open=True)], opened=["Drawer_2"], searched=["Drawer_2"],
                  in_the_way=["Drawer_2"], exhausted=True, step=9)
    assert (controller.act(step("navigate", "Knife"), [], far).kind, controller._on_arrival.handle) == ("navigate", "Drawer_2")
    # arrived, though its pose is past reach, and the walk mapped a frontier: the close comes first
    fresh = [FrontierView(id=11, label="A", centroid_xz=(0, 0), size=60, distance_m=3.0)]
    arrived = far.model_copy(update={"known_objects": [obj("Drawer_2", 1.6, is_open=True)], "frontiers": fresh,
                                     "exhausted": False, "last_action_success": True, "step": 10})
    act = controller.act(step("navigate", "Knife"), [], arrived)
    assert (act.kind, act.target) == ("close", "Drawer_2") and "walked to" in act.reason
    # the close failed and the search ran dry again, far from it: no second walk to the same door
    failed = far.model_copy(update={"last_action_success": False, "step": 11})
    assert controller.act(step("navigate", "Knife"), [], failed).kind != "close"
    again = far.model_copy(update={"last_action_success": True, "step": 14})
    act = controller.act(step("navigate", "Knife"), [], again)
    assert (act.kind, act.target) != ("navigate", "Drawer_2"), act


def test_a_walk_to_a_door_for_another_reason_does_not_close_it(controller: OfflineController) -> None:
    """Only the walk made to clear the way ends in a close: a later walk the plan asks for does not."""
    far = MapView(known_objects=[obj("Drawer_2", 4.0, is_open=True)], opened=["Drawer_2"], searched=["Drawer_2"],
                  in_the_way=["Drawer_2"], exhausted=True, step=9)
    assert controller.act(step("navigate", "Knife"), [], far).kind == "navigate"
    controller.act(step("navigate", "Knife"), [], far.model_copy(update={"last_action_success": False, "step": 10}))
    go = step("navigate", "Drawer_2", index=1)  # the plan moved on: put something in it
    assert controller.act(go, [], far.model_copy(update={"step": 11})).kind == "navigate"
    arrived = far.model_copy(update={"last_action_success": True, "step": 12})
    assert controller.act(go, [], arrived).kind != "close"


def test_a_search_open_that_failed_is_retried_on_the_receptacle_walked_to(controller: OfflineController) -> None:
    """val_long_large_s17:5: two cabinets side by side took turns. Each open failed facing away, each
    walk to face one put the other nearer, and the cabinet holding the mug was given up unopened."""
    a = MapView(known_objects=[obj("Cabinet_1", 0.9, is_open=False), obj("Cabinet_2", 0.7, is_open=False)], step=5)
    assert (controller.act(step("navigate", "Mug"), [], a).target) == "Cabinet_2"
    failed = a.model_copy(update={"last_action_success": False, "step": 5})
    act = controller.act(step("navigate", "Mug"), [], failed)
    assert (act.kind, act.target) == ("navigate", "Cabinet_2") and "face it" in act.reason
    # the walk arrived facing Cabinet_2, and Cabinet_1 is now the nearer one
    there = MapView(known_objects=[obj("Cabinet_1", 0.5, is_open=False), obj("Cabinet_2", 0.8, is_open=False)],
                    last_action_success=True, step=8)
    act = controller.act(step("navigate", "Mug"), [], there)
    assert (act.kind, act.target) == ("open", "Cabinet_2"), act
    # and it counts as a search open: empty and in the way, it is closed again
    empty = there.model_copy(update={"known_objects": [obj("Cabinet_1", 0.5, is_open=False),
                                                       obj("Cabinet_2", 0.8, is_open=True)],
                                     "opened": ["Cabinet_2"], "searched": ["Cabinet_2"], "in_the_way": ["Cabinet_2"],
                                     "step": 9})
    assert (controller.act(step("navigate", "Mug"), [], empty).kind) == "close"


def test_what_was_opened_to_search_stays_open_when_the_target_is_inside(controller: OfflineController) -> None:
    shut = MapView(known_objects=[obj("Drawer_1", 0.8, is_open=False)], step=5)
    assert controller.act(step("navigate", "Knife"), [], shut).kind == "open"
    knife = obj("Knife_1", 0.8, receptacle="Drawer_1", inside_opened_receptacle=True)
    found = MapView(known_objects=[obj("Drawer_1", 0.8, is_open=True), knife], opened=["Drawer_1"],
                    searched=["Drawer_1"], in_the_way=["Drawer_1"], last_action_success=True, step=6)
    act = controller.act(step("navigate", "Knife"), [], found)
    assert (act.kind, act.target) == ("navigate", "Knife_1")


@pytest.mark.parametrize("container", ["Box_1", "Doorway_1"])
def test_a_box_or_a_door_opened_to_search_is_left_open(controller: OfflineController, container: str) -> None:
    """A box's flaps stand in no one's way, and a door leads on."""
    shut = MapView(known_objects=[obj(container, 0.8, is_open=False)], step=5)
    assert controller.act(step("navigate", "KeyChain"), [], shut).kind == "open"
    opened = MapView(known_objects=[obj(container, 0.8, is_open=True)], opened=[container], searched=[container],
                     in_the_way=[container], last_action_success=True, step=6)
    assert controller.act(step("navigate", "KeyChain"), [], opened).kind != "close"


def test_a_walk_that_arrives_clears_the_walks_that_failed(controller: OfflineController) -> None:
    """val_long_large_s3:9: two walks to the egg in the bin arrived where it did not show, the third
    saw it, and the egg, given up on all the same, was searched for elsewhere for 800 actions."""
    go = step("navigate", "Egg_1")
    near = MapView(known_objects=[obj("Egg_1", 0.5)], step=1)  # in reach, yet the walks show no egg
    assert controller.act(go, [], near).kind == "navigate"
    failed = near.model_copy(update={"last_action_success": False})
    controller.act(go, [], failed)
    controller.act(go, [], failed)
    assert controller.unusable() == ["Egg_1"]
    arrived = MapView(known_objects=[obj("Egg_1", 0.5)], last_action_success=True, step=4)
    controller.act(step("slice", "Egg_1", index=2), [], arrived)
    assert controller.unusable() == []
