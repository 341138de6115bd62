"""``build_agent(spec)``: the planner/controller graph of ARCHITECTURE.md.

```
START → observe → planner ─┬─ done ─────────────────────────► END
                           └─ step → controller → act → check ─┬─ step done → planner
                                        ▲                      ├─ keep going → controller
                                        └──────────────────────┘
                                  failed / object missing → planner (re-plan)
```

Each node is a small function returning a ``Command`` whose ``goto`` names
the next node, so the edges read straight from the code. The spec's fields
switch the paper's ablations; everything heavy comes from the runtime
context (:class:`~eif_agent.graphs.context.AgentContext`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

from langgraph.graph import END, START, StateGraph
from langgraph.runtime import Runtime
from langgraph.types import Command

from eif_agent.graphs.context import AgentContext
from eif_agent.graphs.state import AgentState, InputState
from eif_agent.models.base import Action, MapView, PlanStep
from eif_agent.tools.session import SessionError

REPLAN_ON = frozenset({"unknown_object", "ambiguous", "no_pose", "unreachable"})
MAX_STUCK = 2  # re-plans in a row for a step whose object cannot be found, before giving up


@dataclass(frozen=True)
class AgentSpec:
    """Graph switches. ``explore=False``: never walk to frontiers (the "no exploration" ablation);
    ``look_around``: the 360° scan at the start. Feature/attention ablations are
    switches of the session's map (``MapConfig``) and perception, not of the graph."""

    explore: bool = True
    look_around: bool = True
    name: str = "eif-agent"


def _view(ctx: AgentContext, frontiers: list[Any] | None = None) -> tuple[MapView, list[Any]]:
    s = ctx.session
    frontiers = s.frontiers() if frontiers is None else frontiers
    view = MapView.from_map(
        s.map, frontiers, s.pose, held=s.held_handle, opened=sorted(s.map.objects.opened),
        step=s.counters()["steps"], exhausted=not frontiers,
    )
    return view, frontiers


def build_agent(spec: AgentSpec | None = None, *, checkpointer: Any = None) -> Any:
    """A compiled graph; pass ``context=AgentContext(...)`` when invoking it."""
    spec = spec or AgentSpec()

    def observe(state: AgentState, runtime: Runtime[AgentContext]) -> Command[Literal["planner"]]:
        if state.get("started") or not spec.look_around:
            return Command(goto="planner", update={"started": True})
        runtime.context.session.look_around()
        return Command(goto="planner", update={"started": True, "status": "running"})

    def planner(state: AgentState, runtime: Runtime[AgentContext]) -> Command[Literal["controller", "__end__"]]:
        ctx = runtime.context
        calls = state.get("planner_calls", 0) + 1
        if calls > ctx.limits.max_planner_calls:
            return Command(goto=END, update={"status": "failed: planner round limit"})
        view, _ = _view(ctx)
        done = [PlanStep(**d) for d in state.get("done_steps", [])]
        step = ctx.planner.next_step(state["instruction"], done, view)
        update = {"planner_calls": calls, "current_step": step.model_dump()}
        if step.done or step.action == "done":
            return Command(goto=END, update={**update, "status": "done"})
        return Command(goto="controller", update=update)

    def controller(state: AgentState, runtime: Runtime[AgentContext]) -> Command[Literal["act", "__end__"]]:
        ctx = runtime.context
        calls = state.get("controller_calls", 0) + 1
        if calls > ctx.limits.max_controller_calls:
            return Command(goto=END, update={"status": "failed: controller call limit"})
        view, frontiers = _view(ctx)
        step = PlanStep(**state["current_step"])  # type: ignore[arg-type]
        action = ctx.controller.act(step, frontiers, view)
        if action.kind == "explore" and not spec.explore:
            action = Action(kind="done", reason="exploration is switched off (ablation)", completes_step=False)
        return Command(goto="act", update={"controller_calls": calls, "last_action": action.model_dump()})

    def act(state: AgentState, runtime: Runtime[AgentContext]) -> Command[Literal["check"]]:
        session = runtime.context.session
        action = Action(**state["last_action"])  # type: ignore[arg-type]
        try:
            if action.kind == "done":
                result: dict[str, Any] = {"ok": True, "text": action.reason, "kind": "done"}
            elif action.kind == "explore":
                r = session.navigate_to_frontier(int(action.frontier_id or 0))
                result = {"ok": r.ok, "text": r.reason, "kind": "explore"}
            elif action.kind == "navigate":
                r = session.navigate_to_object(str(action.target))
                result = {"ok": r.ok, "text": r.reason, "kind": "navigate"}
            else:
                ir = session.interact(action.kind, str(action.target))
                result = {"ok": True, "text": f"{ir.action} {ir.handle}", "kind": action.kind}
        except SessionError as exc:
            result = {"ok": False, "text": exc.message, "kind": exc.kind, "hint": exc.hint}
        return Command(goto="check", update={"last_result": result})

    def check(state: AgentState, runtime: Runtime[AgentContext]) -> Command[Literal["planner", "controller", "__end__"]]:
        ctx = runtime.context
        result = state.get("last_result") or {}
        action = state.get("last_action") or {}
        if ctx.session.counters()["steps"] >= ctx.limits.max_actions:
            return Command(goto=END, update={"status": "failed: action limit"})
        if not result.get("ok"):
            failures = state.get("failures", 0) + 1
            if failures >= ctx.limits.max_failures:
                return Command(goto=END, update={"failures": failures, "status": "failed: too many failures"})
            if result.get("kind") in REPLAN_ON:
                return Command(goto="planner", update={"failures": failures, "replans": state.get("replans", 0) + 1})
            return Command(goto="controller", update={"failures": failures})
        if action.get("kind") == "done" and not action.get("completes_step"):
            # the controller cannot find the step's object anywhere: the planner re-plans
            # with the exhausted map (it may substitute an object that serves the same use)
            stuck = state.get("stuck", 0) + 1
            if stuck > MAX_STUCK:
                return Command(goto=END, update={"stuck": stuck, "status": "failed: " + str(action.get("reason", "stopped"))})
            return Command(goto="planner", update={"stuck": stuck, "replans": state.get("replans", 0) + 1})
        if action.get("completes_step"):
            done = [*state.get("done_steps", []), state["current_step"]]
            return Command(goto="planner", update={"done_steps": done, "stuck": 0})
        return Command(goto="controller")

    graph = StateGraph(AgentState, context_schema=AgentContext, input_schema=InputState)
    graph.add_node("observe", observe)
    graph.add_node("planner", planner)
    graph.add_node("controller", controller)
    graph.add_node("act", act)
    graph.add_node("check", check)
    graph.add_edge(START, "observe")
    return graph.compile(checkpointer=checkpointer, name=spec.name)


def make_graph(config: dict[str, Any] | None = None) -> Any:
    """Factory for ``langgraph.json`` / ``langgraph dev`` (a graph per call, never at import)."""
    return build_agent(AgentSpec())
