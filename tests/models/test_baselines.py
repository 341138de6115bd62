"""The Table I baselines' models: LLM-Planner (offline and chat), L3MVN frontier scores, FILM templates and prior."""

from __future__ import annotations

from pathlib import Path

import pytest
from langchain_core.language_models.fake_chat_models import FakeListChatModel

from eif_agent.models.base import KnownObjectView, MapView, ModelOutputError, PlanStep
from eif_agent.models.baselines import (
    Atomic,
    AtomicController,
    FilmArgs,
    FilmController,
    FilmPlanner,
    FilmPrior,
    L3mvnController,
    LLMPlanner,
    film_template,
    ground_step,
    parse_plan,
)
from eif_agent.models.baselines.pool import build_pool

BASELINES_DIR = Path(__file__).resolve().parents[2] / "eif_agent" / "models" / "baselines"


def obj(handle: str, x: float = 0.0, z: float = 0.0, dist: float = 3.0, **kw: object) -> KnownObjectView:
    return KnownObjectView(handle=handle, object_type=handle.rsplit("_", 1)[0], x=x, z=z, distance_m=dist, **kw)


def texts(plan: list[Atomic]) -> list[str]:
    return [a.text() for a in plan]


def walk(planner: object, instruction: str, view: MapView, n: int = 30) -> list[PlanStep]:
    """Hand out steps as if each one succeeded, until the planner says done."""
    done: list[PlanStep] = []
    for _ in range(n):
        step = planner.next_step(instruction, done, view)  # type: ignore[attr-defined]
        if step.done:
            return done
        done.append(step)
    raise AssertionError("the plan never ended")


# ----------------------------------------------------------------------------- LLM-Planner, offline
def test_llm_planner_plans_the_whole_task_up_front_and_hands_out_steps(embedder: object) -> None:
    planner = LLMPlanner(embedder=embedder)
    first = planner.next_step("Put the apple on the dining table.", [], MapView())
    assert first.text == "Navigation apple" and first.target == "Apple"
    assert texts(planner.plan or []) == ["Navigation apple", "PickupObject apple", "Navigation diningtable",
                                         "PutObject apple diningtable"]
    fresh = LLMPlanner(embedder=embedder)
    steps = walk(fresh, "Put the apple on the dining table.", MapView())
    assert [s.action for s in steps] == ["navigate", "pickup", "navigate", "put"]
    assert fresh.replans == 0  # every step handed out once: no re-plan


def test_llm_planner_replans_the_rest_with_newly_seen_objects(embedder: object) -> None:
    planner = LLMPlanner(embedder=embedder)
    instruction = "Put the apple on the table."
    step = planner.next_step(instruction, [], MapView())
    assert texts(planner.plan or [])[-1] == "PutObject apple diningtable"  # nothing seen: the first reading
    done = [step, planner.next_step(instruction, [step], MapView())]
    assert planner.next_step(instruction, done, MapView()).text == "Navigation diningtable"
    seen = MapView(known_objects=[obj("CoffeeTable_1", 2.0, 1.0)], held="Apple_1")
    again = planner.next_step(instruction, done, seen)  # asked for step 3 again: it failed, re-plan the rest
    assert planner.replans == 1 and "CoffeeTable" in planner.seen_objs
    assert texts(planner.plan or [])[:2] == ["Navigation apple", "PickupObject apple"]  # completed steps kept
    assert texts(planner.plan or [])[2:] == ["Navigation coffeetable", "PutObject apple coffeetable"]
    assert again.target == "CoffeeTable_1"


def test_llm_planner_writes_an_optional_unit_only_with_another_visible_class(embedder: object) -> None:
    """ "Tidy up …": one item per visible loose class, as a model reading the visible objects would write."""
    text = "Tidy up: put the small things lying around into a box."
    planner = LLMPlanner(embedder=embedder)
    planner.next_step(text, [], MapView(known_objects=[obj("Pencil_1"), obj("Watch_1"), obj("Box_1")]))
    assert [a.text() for a in planner.plan or [] if a.action == "pickup"] == ["PickupObject pencil",
                                                                              "PickupObject watch"]
    alone = LLMPlanner(embedder=embedder)
    alone.next_step(text, [], MapView())  # nothing seen: the first item only, searched for
    assert [a.text() for a in alone.plan or [] if a.action == "pickup"] == ["PickupObject keychain"]


def test_llm_planner_stops_replanning_after_five(embedder: object) -> None:
    planner = LLMPlanner(embedder=embedder)
    for _ in range(8):
        planner.next_step("Put the apple on the table.", [], MapView())
    assert planner.replans == 5
    planner.next_step("Put a mug in the sink.", [], MapView())  # a new task starts over
    assert planner.replans == 0


# ----------------------------------------------------------------------------- LLM-Planner, chat model
def small_pool(n: int = 12) -> list:
    return list(build_pool(n))


def test_chat_planner_prompt_and_grammar(embedder: object) -> None:
    reply = "Navigation apple, PickupObject apple, Navigation fridge, OpenObject fridge, PutObject apple fridge, " \
            "CloseObject fridge"
    model = FakeListChatModel(responses=[reply])
    planner = LLMPlanner(model, embedder=embedder, pool=small_pool())
    seen = MapView(known_objects=[obj("Fridge_1"), obj("CounterTop_1")])
    step = planner.next_step("Put an apple in the fridge.", [], seen)
    assert step.text == "Navigation apple"
    assert [a.action for a in planner.plan or []] == ["navigate", "pickup", "navigate", "open", "put", "close"]
    prompt = planner.exchanges[0]["prompt"]
    assert prompt.startswith("Create a high-level plan for completing a household task")
    assert "Allowed actions: Navigation, OpenObject, CloseObject, PickupObject, PutObject" in prompt
    assert prompt.count("Task description:") == 10  # k = 9 examples, then the query
    assert prompt.rstrip().endswith("Task description: Put an apple in the fridge.\nCompleted plans: \n"
                                    "Visible objects are fridge, countertop\nNext Plans:")


def test_chat_planner_nearest_examples_come_from_the_pool(embedder: object) -> None:
    planner = LLMPlanner(FakeListChatModel(responses=["x"]), embedder=embedder, pool=small_pool(40), k=3)
    nearest = planner.examples("Chill a tomato and put it on the counter top.")
    assert len(nearest) == 3
    assert any(w in nearest[-1].task.lower() for w in ("cool", "chill", "cold"))  # the nearest sits last


def test_chat_planner_replans_with_completed_plans_in_the_prompt(embedder: object) -> None:
    model = FakeListChatModel(responses=["Navigation apple, PickupObject apple, Navigation diningtable, "
                                         "PutObject apple diningtable",
                                         "Navigation sidetable, PutObject apple sidetable"])
    planner = LLMPlanner(model, embedder=embedder, pool=small_pool())
    done: list[PlanStep] = []
    for _ in range(2):
        done.append(planner.next_step("Put the apple on the table.", done, MapView()))
    planner.next_step("Put the apple on the table.", done, MapView(known_objects=[obj("SideTable_1")]))
    step = planner.next_step("Put the apple on the table.", done, MapView(known_objects=[obj("SideTable_1")]))
    assert planner.replans == 1  # asked twice at the same step: one re-plan, then the new plan's step
    assert "Completed plans: Navigation apple, PickupObject apple\nVisible objects are sidetable" \
        in planner.exchanges[1]["prompt"]
    assert texts(planner.plan or []) == ["Navigation apple", "PickupObject apple", "Navigation sidetable",
                                         "PutObject apple sidetable"]
    assert step.text == "Navigation sidetable"


def test_chat_planner_retries_garbage_then_raises(embedder: object) -> None:
    model = FakeListChatModel(responses=["Sure! First walk to the apple.", "Navigation apple, PickupObject apple"])
    planner = LLMPlanner(model, embedder=embedder, pool=small_pool())
    planner.next_step("Pick up the apple.", [], MapView())
    assert texts(planner.plan or []) == ["Navigation apple", "PickupObject apple"]
    assert len(planner.exchanges) == 2 and "could not be used" in planner.exchanges[1]["prompt"]
    bad = LLMPlanner(FakeListChatModel(responses=["no idea", "still no idea"]), embedder=embedder, pool=small_pool())
    with pytest.raises(ModelOutputError) as err:
        bad.next_step("Pick up the apple.", [], MapView())
    assert err.value.raw == "still no idea"


class DeadServer:
    def invoke(self, text: str) -> None:
        raise ConnectionError("connection refused")


def test_chat_planner_reports_a_dead_server(embedder: object) -> None:
    from eif_agent.models.chat import ModelUnavailableError

    with pytest.raises(ModelUnavailableError):
        LLMPlanner(DeadServer(), embedder=embedder, pool=small_pool()).next_step("Pick up the apple.", [], MapView())


def test_plan_grammar_parsing(embedder: object) -> None:
    plan = parse_plan("Next Plans: 1. navigation Dining Table, PutObject apple dining table.\n"
                      "ToggleObjectOn desklamp; PutObject fridge", embedder)
    assert plan == [Atomic("navigate", "DiningTable"), Atomic("put", "Apple", "DiningTable"),
                    Atomic("toggle_on", "DeskLamp"), Atomic("put", "", "Fridge")]
    assert parse_plan("PickupObject refrigerator", embedder) == [Atomic("pickup", "Fridge")]  # catalog alias
    for garbage in ("", "Walk to the fridge", "PickupObject", "PickupObject quantum flux capacitor"):
        with pytest.raises(ValueError):
            parse_plan(garbage, embedder)


# ----------------------------------------------------------------------------- grounding
def test_grounding_fetches_back_from_the_appliance_and_skips_delivered_objects() -> None:
    heat = [Atomic("pickup", "Potato"), Atomic("put", "Potato", "Microwave"), Atomic("pickup", "Potato"),
            Atomic("put", "Potato", "CounterTop")]
    put = PlanStep(index=2, text="PutObject potato microwave", action="put", target="Potato_1",
                   receptacle="Microwave_1")
    view = MapView(known_objects=[obj("Potato_2", dist=1.0), obj("Potato_1", dist=4.0), obj("Microwave_1")])
    again = ground_step(heat, 2, [PlanStep(index=1, text="", action="pickup", target="Potato_1"), put], view)
    assert again.target == "Potato_1" and again.receptacle == "Microwave"  # the one it heated, not the nearest
    two = [Atomic("pickup", "Apple"), Atomic("put", "Apple", "DiningTable"), Atomic("pickup", "Apple"),
           Atomic("put", "Apple", "DiningTable")]
    put = PlanStep(index=2, text="", action="put", target="Apple_1", receptacle="DiningTable_1")
    only_first = MapView(known_objects=[obj("Apple_1", dist=0.5), obj("DiningTable_1")])
    second = ground_step(two, 2, [PlanStep(index=1, text="", action="pickup", target="Apple_1"), put], only_first)
    assert second.target == "Apple" and second.exclude == ["Apple_1"]  # explore for another apple
    assert ground_step(two, 4, [], only_first).done


def test_a_knife_put_down_between_two_slicings_is_fetched_back_not_delivered() -> None:
    """short_dev 29: the plan puts the knife on the counter after each slicing, so the first put looked
    like a delivery, as the first of two apples on a table is, and the second slicing had no knife."""
    plan = [Atomic("pickup", "Knife"), Atomic("slice", "Apple"), Atomic("put", "Knife", "CounterTop"),
            Atomic("pickup", "Knife"), Atomic("slice", "Tomato"), Atomic("put", "Knife", "CounterTop")]
    done = [PlanStep(index=1, text="", action="pickup", target="Knife_1"),
            PlanStep(index=2, text="", action="slice", target="Apple_1"),
            PlanStep(index=3, text="", action="put", target="Knife_1", receptacle="CounterTop_1")]
    view = MapView(known_objects=[obj("Knife_1", dist=2.0), obj("CounterTop_1"), obj("Tomato_1")])
    again = ground_step(plan, 3, done, view)
    assert again.target == "Knife_1" and again.exclude == []


def test_atomic_controller_passes_steps_whose_state_already_holds() -> None:
    c = AtomicController(use_embeddings=False)
    view = MapView(known_objects=[obj("Fridge_1", dist=0.5, is_open=True)], opened=["Fridge_1"], held="Apple_1")
    opened = c.act(PlanStep(index=1, text="OpenObject fridge", action="open", target="Fridge_1"), [], view)
    assert opened.kind == "done" and opened.completes_step
    held = c.act(PlanStep(index=2, text="PickupObject apple", action="pickup", target="Apple"), [], view)
    assert held.kind == "done" and held.completes_step
    close = c.act(PlanStep(index=3, text="CloseObject fridge", action="close", target="Fridge_1"), [], view)
    assert close.kind == "close" and close.target == "Fridge_1"
    excluded = PlanStep(index=4, text="PickupObject apple", action="pickup", target="Apple",
                        exclude=["Apple_2"])
    away = MapView(known_objects=[obj("Apple_2", dist=0.5)])
    assert c.act(excluded, [], away).kind == "done"  # nothing else mapped, nothing to explore: not Apple_2


# ----------------------------------------------------------------------------- L3MVN
def test_l3mvn_prefers_the_frontier_whose_room_suits_the_target(embedder: object) -> None:
    c = L3mvnController(embedder=embedder)
    bathroom = [obj("Toilet_1", 5.0, 0.0), obj("Sink_1", 5.5, 0.5), obj("Bathtub_1", 5.0, 1.0)]
    living = [obj("Sofa_1", -5.0, 0.0), obj("Television_1", -5.5, 0.5), obj("ArmChair_1", -5.0, 1.0)]
    frontiers = [{"id": 1, "label": "A", "centroid_xz": (5.0, 0.5), "size": 30, "distance_m": 5.0},
                 {"id": 2, "label": "B", "centroid_xz": (-5.0, 0.5), "size": 30, "distance_m": 5.0}]
    view = MapView(known_objects=bathroom + living, frontiers=frontiers)  # type: ignore[arg-type]
    scores = c.frontier_scores(["ToiletPaper"], [], view)
    assert scores[1] > scores[2]
    assert c.frontier_scores(["RemoteControl"], [], view)[2] > c.frontier_scores(["RemoteControl"], [], view)[1]
    empty = c.target_probability(["ToiletPaper"], [[]])[0]
    assert empty == pytest.approx(1 / len(c.labels()[0]))


# ----------------------------------------------------------------------------- FILM
FILM_CASES = {
    "pick_and_place_simple": (FilmArgs("pick_and_place_simple", ("Apple",), "Fridge"),
                              ["PickupObject apple", "OpenObject fridge", "PutObject apple fridge",
                               "CloseObject fridge"]),
    "pick_two_obj_and_place": (FilmArgs("pick_two_obj_and_place", ("CD", "CD"), "Desk"),
                               ["PickupObject cd", "PutObject cd desk", "PickupObject cd", "PutObject cd desk"]),
    "pick_and_place_with_movable_recep": (FilmArgs("pick_and_place_with_movable_recep", ("Pen",), "Desk", "Mug"),
                                          ["PickupObject pen", "PutObject pen mug", "PickupObject mug",
                                           "PutObject mug desk"]),
    "pick_clean_then_place_in_recep": (FilmArgs("pick_clean_then_place_in_recep", ("Mug",), "CounterTop"),
                                       ["PickupObject mug", "PutObject mug sinkbasin", "ToggleObjectOn faucet",
                                        "ToggleObjectOff faucet", "PickupObject mug", "PutObject mug countertop"]),
    "pick_heat_then_place_in_recep": (FilmArgs("pick_heat_then_place_in_recep", ("Egg",), "DiningTable"),
                                      ["PickupObject egg", "OpenObject microwave", "PutObject egg microwave",
                                       "CloseObject microwave", "ToggleObjectOn microwave", "ToggleObjectOff microwave",
                                       "OpenObject microwave", "PickupObject egg", "CloseObject microwave",
                                       "PutObject egg diningtable"]),
    "pick_cool_then_place_in_recep": (FilmArgs("pick_cool_then_place_in_recep", ("Potato",), "CounterTop"),
                                      ["PickupObject potato", "OpenObject fridge", "PutObject potato fridge",
                                       "CloseObject fridge", "OpenObject fridge", "PickupObject potato",
                                       "CloseObject fridge", "PutObject potato countertop"]),
    "look_at_obj_in_light": (FilmArgs("look_at_obj_in_light", ("Book",)),
                             ["PickupObject book", "ToggleObjectOn floorlamp"]),
}


@pytest.mark.parametrize("task_type", sorted(FILM_CASES))
def test_film_templates(task_type: str) -> None:
    args, expected = FILM_CASES[task_type]
    plan = film_template(args)
    assert texts(plan) == expected
    if task_type == "look_at_obj_in_light":
        assert plan[-1].alternatives == ("DeskLamp",)  # FILM merges DeskLamp into FloorLamp


def test_film_sliced_prefix_and_parent_renames(embedder: object) -> None:
    sliced = film_template(FilmArgs("pick_and_place_simple", ("Apple",), "DiningTable", sliced=True))
    assert texts(sliced) == ["PickupObject knife", "SliceObject apple", "PutObject knife sinkbasin",
                             "PickupObject applesliced", "PutObject applesliced diningtable"]
    planner = FilmPlanner(embedder=embedder)
    args = planner.arguments("Put the soap bar in the sink.")
    assert (args.task_type, args.targets, args.parent) == ("pick_and_place_simple", ("SoapBar",), "SinkBasin")
    assert planner.arguments("Heat a potato and put it on the counter.").task_type == "pick_heat_then_place_in_recep"
    steps = walk(planner, "Put a cold egg on the dining table.", MapView())
    assert [s.text for s in steps][:3] == ["PickupObject egg", "OpenObject fridge", "PutObject egg fridge"]


def test_film_prior_ranks_the_fridge_high_for_apples_and_eggs() -> None:
    prior = FilmPrior.load()
    assert prior.houses >= 100
    for food in ("Apple", "Egg", "Tomato"):
        top = [r for r, _ in prior.supports(food)[:2]]
        assert "Fridge" in top, (food, prior.supports(food))
    assert prior.supports("Pillow")[0][0] in ("Bed", "Sofa")
    kitchen, bedroom = ["Fridge", "CounterTop", "StoveBurner"], ["Bed", "Dresser"]
    assert prior.region_score(["Apple"], kitchen) > 1.0 > prior.region_score(["Apple"], bedroom)
    assert prior.region_score(["Apple"], []) == pytest.approx(1.0, abs=1e-3)  # the JSON is rounded
    assert max(prior.room_posterior(bedroom), key=prior.room_posterior(bedroom).get) == "Bedroom"


def test_film_search_goes_to_the_likeliest_receptacle_then_the_likeliest_frontier() -> None:
    c = FilmController()
    view = MapView(known_objects=[obj("Bed_1", dist=1.0), obj("Fridge_1", dist=4.0, is_open=False)])
    egg = PlanStep(index=1, text="PickupObject egg", action="pickup", target="Egg")
    first = c.act(egg, [], view)
    assert (first.kind, first.target) == ("navigate", "Fridge_1")
    near = view.model_copy(update={"known_objects": [obj("Bed_1", dist=1.0),
                                                     obj("Fridge_1", dist=0.5, is_open=False)]})
    assert c.act(egg, [], near).kind == "open"  # a closed container is opened to look inside
    frontiers = [{"id": 1, "label": "A", "centroid_xz": (5.0, 0.0), "size": 30, "distance_m": 3.0},
                 {"id": 2, "label": "B", "centroid_xz": (-5.0, 0.0), "size": 30, "distance_m": 3.0}]
    rooms = [obj("Bed_1", 5.0, 0.0), obj("Dresser_1", 5.5, 0.0), obj("Toaster_1", -5.0, 0.5),
             obj("CoffeeMachine_1", -5.5, 0.0)]  # no receptacle an egg is found on: the rooms decide
    c.reset()
    explore = c.act(egg, [], MapView(known_objects=rooms, frontiers=frontiers))  # type: ignore[arg-type]
    assert (explore.kind, explore.frontier_id) == ("explore", 2)


# ----------------------------------------------------------------------------- no ground truth
#: ``MapView.reachable`` is the agent's own reach test on its map, not the simulator's reachable positions.
VIEW_NAMES = frozenset({"view", "map_view"})


def _agent_time_violations(path: Path) -> list[str]:
    """tests/tools' scan of one file, less ``.reachable`` called on a MapView (see VIEW_NAMES)."""
    import ast

    from tests.tools.test_no_ground_truth import _violations

    allowed = {f"{path.name}:{n.lineno} .reachable" for n in ast.walk(ast.parse(path.read_text()))
               if isinstance(n, ast.Attribute) and n.attr == "reachable"
               and isinstance(n.value, ast.Name) and n.value.id in VIEW_NAMES}
    return [v for v in _violations(path) if v not in allowed]


def test_baselines_source_never_names_ground_truth() -> None:
    files = sorted(BASELINES_DIR.rglob("*.py"))
    assert {p.name for p in files} >= {"llm_planner.py", "film.py", "common.py", "pool.py"}
    # pool.py writes LLM-Planner's *training* pool from generated training houses (their ground truth is the
    # gold plans); it is never handed the episode's house. Every module that runs during an episode is checked.
    agent_time = [p for p in files if p.name != "pool.py"]
    violations = [v for p in agent_time for v in _agent_time_violations(p)]
    assert not violations, "\n".join(violations)
    assert _agent_time_violations(BASELINES_DIR / "pool.py"), "pool.py's exception is only needed while it reads houses"


def test_the_scan_still_catches_a_leak(tmp_path: Path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text("def f(env, view, obs):\n    a = env.reachable\n    b = view.reachable('A_1')\n"
                   "    return a, b, obs.objects\n")
    assert len(_agent_time_violations(bad)) == 2


@pytest.mark.parametrize("make", ["llm-planner", "film"])
def test_the_baselines_search_no_surface_frontier(make: str, embedder) -> None:
    """Ours looks at unseen furniture tops last; the baselines keep their own searches (LLM-Planner's
    setting was chosen on the validation files, see LLMP_SURFACE_LOOKS)."""
    from eif_agent.models.base import FrontierView

    c = L3mvnController(embedder=embedder) if make == "llm-planner" else FilmController()
    surface = [FrontierView(id=100_000, label="A", centroid_xz=(0, 0), size=40, distance_m=1.0, kind="surface")]
    act = c.act(PlanStep(index=1, text="Step 1. Go to the Apple", action="navigate", target="Apple"), [],
                MapView(frontiers=surface, step=5))
    assert act.kind == "done", act
