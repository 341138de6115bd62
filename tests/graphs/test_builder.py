"""Graph routing with scripted fakes: which edge is taken when, limits, JSON-safe state."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

from eif_agent.envs.base import Pose
from eif_agent.graphs.builder import AgentSpec, build_agent
from eif_agent.graphs.context import AgentContext, Limits
from eif_agent.models.base import Action, PlanStep
from eif_agent.tools.session import SessionError, json_safe


@dataclass
class FakeObjects:
    opened: frozenset[str] = frozenset()

    def known_objects(self) -> list[Any]:
        return []

    def get(self, key: str) -> None:
        return None

    def handle_of(self, key: str) -> str:
        return key


@dataclass
class FakeMap:
    objects: FakeObjects = field(default_factory=FakeObjects)

    def known_objects(self) -> list[Any]:
        return []

    def summary(self, max_items: int = 40) -> str:
        return "nothing known"


@dataclass
class FakeSession:
    """Records calls; ``fail`` maps an action kind to the SessionError kind to raise once."""

    fail: dict[str, str] = field(default_factory=dict)
    calls: list[str] = field(default_factory=list)
    steps: int = 0
    map: FakeMap = field(default_factory=FakeMap)
    pose: Pose = field(default_factory=lambda: Pose(0.0, 0.0))
    held_handle: str | None = None
    open_now: set[str] = field(default_factory=set)
    toggled_on: set[str] = field(default_factory=set)
    records: list[dict[str, Any]] = field(default_factory=list)

    def record(self, rec: dict[str, Any]) -> None:
        self.records.append(json_safe(rec))  # as AgentSession.record does

    def counters(self) -> dict[str, Any]:
        return {"steps": self.steps, "metres": 0.0}

    def frontiers(self) -> list[Any]:
        return []

    def look_around(self) -> int:
        self.calls.append("look_around")
        self.steps += 10
        return 10

    def _maybe_fail(self, kind: str) -> None:
        self.steps += 1
        if kind in self.fail:
            raise SessionError(f"{kind} failed", kind=self.fail.pop(kind))

    def navigate_to_object(self, key: str) -> Any:
        self.calls.append(f"navigate {key}")
        self._maybe_fail("navigate")
        return type("R", (), {"ok": True, "reason": "arrived"})()

    def navigate_to_frontier(self, fid: int) -> Any:
        self.calls.append(f"explore {fid}")
        self._maybe_fail("explore")
        return type("R", (), {"ok": True, "reason": "arrived"})()

    def interact(self, kind: str, key: str, look_inside: bool = True) -> Any:
        self.calls.append(f"{kind} {key}" + ("" if look_inside else " (no look inside)"))
        self._maybe_fail(kind)
        return type("R", (), {"action": kind, "handle": key})()


class ScriptedPlanner:
    def __init__(self, steps: list[PlanStep]) -> None:
        self.steps = steps
        self.calls = 0

    def next_step(self, instruction: str, done_steps: list[PlanStep], map_view: Any) -> PlanStep:
        self.calls += 1
        k = len(done_steps)
        return self.steps[k] if k < len(self.steps) else PlanStep(index=k + 1, text="done", action="done", done=True)


class ScriptedController:
    def __init__(self, actions: list[Action]) -> None:
        self.actions = list(actions)

    def act(self, step: PlanStep, frontiers: Any, map_view: Any) -> Action:
        return self.actions.pop(0) if self.actions else Action(kind="done", reason="script ended")


STEPS = [PlanStep(index=1, text="Step 1. Pick up the Mug", action="pickup", target="Mug"),
         PlanStep(index=2, text="Step 2. Put the Mug on the Table", action="put", target="Mug", receptacle="Table")]


def run(session: FakeSession, planner: ScriptedPlanner, controller: ScriptedController, **limits: int) -> dict[str, Any]:
    graph = build_agent(AgentSpec())
    ctx = AgentContext(session=session, planner=planner, controller=controller, limits=Limits(**limits))
    return graph.invoke({"instruction": "put the mug on the table"}, context=ctx)


def test_happy_path_walks_the_plan_and_ends_done() -> None:
    session = FakeSession()
    controller = ScriptedController([
        Action(kind="navigate", target="Mug_1"), Action(kind="pickup", target="Mug_1", completes_step=True),
        Action(kind="navigate", target="Table_1"), Action(kind="put", target="Table_1", completes_step=True),
    ])
    planner = ScriptedPlanner(STEPS)
    out = run(session, planner, controller)
    assert out["status"] == "done"
    assert session.calls == ["look_around", "navigate Mug_1", "pickup Mug_1", "navigate Table_1", "put Table_1"]
    assert [s["index"] for s in out["done_steps"]] == [1, 2]
    assert planner.calls == 3  # two steps, then "done"
    json.dumps(out)  # the whole state is JSON-safe


def test_missing_object_takes_the_replan_edge() -> None:
    session = FakeSession(fail={"pickup": "unknown_object"})
    controller = ScriptedController([
        Action(kind="pickup", target="Cup_1", completes_step=True),
        Action(kind="pickup", target="Mug_1", completes_step=True),
        Action(kind="put", target="Table_1", completes_step=True),
    ])
    planner = ScriptedPlanner(STEPS)
    out = run(session, planner, controller)
    assert out["replans"] == 1 and out["failures"] == 1
    assert planner.calls == 4  # the failure sent control back to the planner once
    assert out["status"] == "done"


def test_an_ordinary_failure_goes_back_to_the_controller() -> None:
    session = FakeSession(fail={"navigate": "action_failed"})
    controller = ScriptedController([
        Action(kind="navigate", target="Mug_1"), Action(kind="navigate", target="Mug_1"),
        Action(kind="pickup", target="Mug_1", completes_step=True), Action(kind="put", target="T", completes_step=True),
    ])
    planner = ScriptedPlanner(STEPS)
    out = run(session, planner, controller)
    assert out["failures"] == 1 and out.get("replans", 0) == 0 and planner.calls == 3


def test_the_action_budget_is_hard_inside_a_long_walk() -> None:
    """A walk longer than the budget left stops at the budget (ALFRED's T >= max_steps), not after it."""

    @dataclass
    class Walking(FakeSession):
        max_steps: int | None = None
        seen_budgets: list[int | None] = field(default_factory=list)

        def navigate_to_object(self, key: str) -> Any:
            self.seen_budgets.append(self.max_steps)
            for _ in range(30):  # one walk of 30 actions
                if self.max_steps is not None and self.steps >= self.max_steps:
                    raise SessionError("the step budget is spent", kind="budget")
                self.steps += 1
            return super().navigate_to_object(key)

    session = Walking()
    out = run(session, ScriptedPlanner(STEPS), ScriptedController([Action(kind="navigate", target="Mug_1")] * 10),
              max_actions=50)
    assert out["status"] == "failed: action limit" and session.steps == 50
    assert session.seen_budgets == [50, 50] and session.max_steps is None  # lent for each call, then restored


def test_limits_end_the_run_with_a_reason() -> None:
    session = FakeSession()
    controller = ScriptedController([Action(kind="navigate", target="Mug_1")] * 100)
    out = run(session, ScriptedPlanner(STEPS), controller, max_actions=20)
    assert out["status"] == "failed: action limit"
    class Failing(FakeSession):
        def navigate_to_object(self, key: str) -> Any:
            self.steps += 1
            raise SessionError("blocked", kind="action_failed")

    out = run(Failing(), ScriptedPlanner(STEPS), ScriptedController([Action(kind="navigate", target="M")] * 50),
              max_failures=3)
    assert out["status"] == "failed: too many failures"


def test_unfindable_object_replans_then_gives_up() -> None:
    controller = ScriptedController([Action(kind="done", reason="no Mug anywhere")] * 10)
    planner = ScriptedPlanner(STEPS)
    out = run(FakeSession(), planner, controller)
    assert out["status"] == "failed: no Mug anywhere"
    assert out["replans"] >= 2 and planner.calls >= 3


def test_graph_topology() -> None:
    graph = build_agent(AgentSpec())
    nodes = set(graph.get_graph().nodes)
    assert {"observe", "planner", "controller", "act", "check"} <= nodes


def run_spec(spec: AgentSpec, session: FakeSession, planner: Any, controller: Any, **ctx: Any) -> dict[str, Any]:
    graph = build_agent(spec)
    return graph.invoke({"instruction": "put the mug on the table"},
                        context=AgentContext(session=session, planner=planner, controller=controller, **ctx))


def test_without_replanning_a_missing_object_stays_with_the_controller() -> None:
    controller = ScriptedController([
        Action(kind="pickup", target="Cup_1", completes_step=True),
        Action(kind="pickup", target="Mug_1", completes_step=True),
        Action(kind="put", target="Table_1", completes_step=True),
    ])
    planner = ScriptedPlanner(STEPS)
    out = run_spec(AgentSpec(replan=False), FakeSession(fail={"pickup": "unknown_object"}), planner, controller)
    assert out.get("replans", 0) == 0 and planner.calls == 3 and out["status"] == "done"
    stuck = run_spec(AgentSpec(replan=False), FakeSession(), ScriptedPlanner(STEPS),
                     ScriptedController([Action(kind="done", reason="no Mug anywhere")] * 5))
    assert stuck["status"] == "failed: no Mug anywhere" and stuck.get("replans", 0) == 0


@dataclass
class FrontierStub:
    id: int
    label: str = "frontier"
    size: int = 10
    distance_m: float = 1.0
    centroid_xz: tuple[float, float] = (1.0, 1.0)


class WithFrontiers(FakeSession):
    def frontiers(self) -> list[Any]:
        return [FrontierStub(i) for i in (3, 5, 8)]

    def navigate_to_point(self, x: float, z: float, radius_m: float = 1.0, face: Any = None) -> Any:
        self.calls.append(f"point {x},{z}" + ("" if face is None else f" facing {face[0]:g},{face[1]:g}"))
        self.steps += 1
        return type("R", (), {"ok": True, "reason": "arrived"})()


def test_exploration_ablations_rewrite_the_explore_decision() -> None:
    explore_then_done = [Action(kind="explore", frontier_id=3), Action(kind="done", reason="x", completes_step=True)]
    one_step = [STEPS[0]]
    ours = WithFrontiers()
    run_spec(AgentSpec(), ours, ScriptedPlanner(one_step), ScriptedController(list(explore_then_done)))
    assert "explore 3" in ours.calls
    no_exp = WithFrontiers()
    run_spec(AgentSpec(explore=False), no_exp, ScriptedPlanner(one_step), ScriptedController(list(explore_then_done)))
    assert not any(c.startswith("explore") for c in no_exp.calls)
    rand = [WithFrontiers() for _ in range(2)]
    for s in rand:
        run_spec(AgentSpec(frontier_choice="random"), s, ScriptedPlanner(one_step),
                 ScriptedController([Action(kind="explore", frontier_id=3)] * 6 + explore_then_done[1:]), seed=4)
    picked = [c for c in rand[0].calls if c.startswith("explore")]
    assert picked == [c for c in rand[1].calls if c.startswith("explore")]  # seeded: deterministic
    assert len(set(picked)) > 1  # and not always the controller's frontier 3
    oracle = WithFrontiers()
    out = run_spec(AgentSpec(gt_exploration=True), oracle, ScriptedPlanner(one_step),
                   ScriptedController(list(explore_then_done)), oracle=lambda classes: [(2.0, 3.0)] if "Mug" in classes else [])
    assert "point 2.0,3.0" in oracle.calls and out["status"] == "done"


def test_ground_truth_exploration_stands_where_the_true_object_is_seen() -> None:
    from eif_agent.graphs.context import OracleSighting

    explore_then_done = [Action(kind="explore", frontier_id=3), Action(kind="done", reason="x", completes_step=True)]
    session = WithFrontiers()
    seen_from = OracleSighting(2.0, 3.0, view=lambda: (1.25, 3.0, 90.0, 30.0))
    run_spec(AgentSpec(gt_exploration=True), session, ScriptedPlanner([STEPS[0]]),
             ScriptedController(list(explore_then_done)), oracle=lambda classes: [seen_from])
    assert "point 1.25,3.0 facing 90,30" in session.calls  # not "near (2, 3)", with its back to it


def test_an_open_to_put_in_does_not_look_inside_and_a_search_does() -> None:
    """hard_dev 46: the empty microwave opened to heat a mug showed nothing inside, so the agent walked
    round it to look through another face (61 actions) and then back to where the put could see it."""
    heat = PlanStep(index=1, text="Heat the Mug", action="heat", target="Mug_1", receptacle="Microwave_1")
    session = FakeSession()
    session.held = "Mug|1"
    run_spec(AgentSpec(), session, ScriptedPlanner([heat]),
             ScriptedController([Action(kind="open", target="Microwave_1", completes_step=True)]))
    assert "open Microwave_1 (no look inside)" in session.calls
    session = FakeSession()  # hands empty: the open that takes the heated mug back out looks for it
    run_spec(AgentSpec(), session, ScriptedPlanner([heat]),
             ScriptedController([Action(kind="open", target="Microwave_1", completes_step=True)]))
    assert "open Microwave_1" in session.calls
    find = PlanStep(index=1, text="Go to the Egg", action="navigate", target="Egg")
    session = FakeSession()
    run_spec(AgentSpec(), session, ScriptedPlanner([find]),
             ScriptedController([Action(kind="open", target="Fridge_1", completes_step=True)]))
    assert "open Fridge_1" in session.calls  # looking for the egg: look inside


def test_nodes_write_trace_records() -> None:
    session = FakeSession()
    controller = ScriptedController([Action(kind="navigate", target="Mug_1"),
                                     Action(kind="pickup", target="Mug_1", completes_step=True)])
    run_spec(AgentSpec(), session, ScriptedPlanner([STEPS[0]]), controller)
    nodes = [r["node"] for r in session.records if r.get("event") == "node"]
    assert nodes[:3] == ["planner", "controller", "act"] and "planner" in nodes[3:]
    json.dumps(session.records)


def test_ablation_presets_cover_the_paper_rows() -> None:
    from eif_agent.errors import InvalidArgumentError
    from eif_agent.graphs.ablations import ABLATIONS, get_ablation

    assert {"no-exploration", "no-frontiers", "no-features", "no-attention", "random-attention",
            "gt-plan", "gt-exploration", "gt-both"} <= set(ABLATIONS)
    assert get_ablation("no-exploration").agent_spec().explore is False
    assert get_ablation(None).name == "none" and get_ablation("gt-both").needs_oracle
    try:
        get_ablation("no-such")
    except InvalidArgumentError as exc:
        assert "no-frontiers" in str(exc.hint)
    else:
        raise AssertionError("an unknown ablation must raise")
