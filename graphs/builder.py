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

import math
import random
from dataclasses import dataclass
from typing import Any, Literal

from langgraph.graph import END, START, StateGraph
from langgraph.runtime import Runtime
from langgraph.types import Command

from eif_agent.graphs.context import AgentContext, OracleSighting
from eif_agent.graphs.state import AgentState, InputState
from eif_agent.models.base import Action, MapView, PlanStep, handle_class, is_handle
from eif_agent.tools.session import SessionError

REPLAN_ON = frozenset({"unknown_object", "ambiguous", "no_pose", "unreachable"})
#: "GT Exp." walks to the map's floor within this of the pose that sees the true object (the lattice's
#: own point and its four neighbours): the agent's map may not have that very point as free floor.
ORACLE_VIEW_RADIUS_M = 0.26
MAX_STUCK = 2  # re-plans in a row for a step whose object cannot be found, before giving up


@dataclass(frozen=True)
class AgentSpec:
    """Graph switches; each paper ablation that lives in the graph is one field.

    ``explore=False``: never walk to frontiers ("No Exp."). ``frontiers=False``:
    instead of a frontier, walk to a random object already on the map ("No
    Front.", the paper's code goes to a random mapped category).
    ``frontier_choice="random"``: a uniformly random frontier ("Random
    choice"). ``gt_exploration``: walk to where the step's class truly is,
    read from ``AgentContext.oracle`` ("GT Exp.", an oracle ablation).
    ``replan=False``: no re-planning edges — a failed or missing object does
    not return to the planner (LLM-P*). ``look_around``: the 360° scan at the
    start. Feature/attention ablations switch the session's map and
    perception, and the ground-truth plan swaps the planner (see
    :mod:`eif_agent.graphs.ablations`).
    """

    explore: bool = True
    frontiers: bool = True
    frontier_choice: Literal["controller", "random"] = "controller"
    gt_exploration: bool = False
    replan: bool = True
    look_around: bool = True
    name: str = "eif-agent"


def _view(ctx: AgentContext, state: AgentState, frontiers: list[Any] | None = None) -> tuple[MapView, list[Any]]:
    """The map view a model reads: the agent's own map and bookkeeping, never ground truth.

    ``opened``/``toggled_on`` are what the agent itself opened or switched on
    and has not undone; ``unusable`` is the controller's list of handles it
    stopped trying (so the planner grounds around them); ``in_the_way`` the
    open receptacles whose doors cut off seen floor (judged again for all of
    them once no floor frontier is left); the last result's success lets a
    controller count its failures.
    """
    s = ctx.session
    frontiers = s.frontiers() if frontiers is None else frontiers
    last = state.get("last_result")
    unusable = getattr(ctx.controller, "unusable", None)
    in_the_way = getattr(s, "in_the_way", None)  # a session of the caller's own may not judge doors
    exhausted = not any(getattr(f, "kind", "boundary") == "boundary" for f in frontiers)
    view = MapView.from_map(
        s.map, frontiers, s.pose, held=s.held_handle, opened=sorted(s.open_now), toggled_on=sorted(s.toggled_on),
        step=s.counters()["steps"], exhausted=exhausted,
        unusable=unusable() if callable(unusable) else (),
        in_the_way=in_the_way(recheck=exhausted) if callable(in_the_way) else (),
        last_action_success=None if not last else bool(last.get("ok")),
    )
    return view, frontiers


def _trace(ctx: AgentContext, node: str, **fields: Any) -> None:
    """One trace record per node visit: inputs/outputs, pose and counters (the session adds the time)."""
    s = ctx.session
    s.record({"event": "node", "node": node, **fields, "pose": getattr(s, "pose", None), "counters": s.counters()})


def _attend(ctx: AgentContext, step: PlanStep) -> None:
    """Point the region attention at the step's classes (the paper's dynamic region attention).

    The session weighs every new frame's features by their similarity to
    these targets; the record lets a replay (``eif show``) do the same.
    """
    wanted = [step.target, *step.alternatives, step.receptacle]
    targets = tuple(dict.fromkeys(handle_class(c) for c in wanted if c))
    if targets and targets != tuple(getattr(ctx.session, "targets", ())):
        ctx.session.targets = targets
        ctx.session.record({"event": "targets", "targets": list(targets)})


def _step_classes(step: PlanStep) -> list[str]:
    """The classes a step still has to find (handles are already on the map)."""
    wanted = [step.target, *step.alternatives, step.receptacle]
    return list(dict.fromkeys(c for c in wanted if c and not is_handle(c)))


def _explore_ablation(spec: AgentSpec, step: PlanStep, action: Action, frontiers: list[Any],
                      view: MapView, rng: random.Random) -> Action:
    """Rewrite an ``explore`` decision the way the spec's ablation says (unchanged for "ours")."""
    if not spec.explore:
        return Action(kind="done", reason="exploration is switched off (ablation)", completes_step=False)
    if spec.gt_exploration:
        classes = _step_classes(step) or [handle_class(step.target or "")]
        return Action(kind="explore", target=",".join(classes), reason="ground-truth exploration (oracle)")
    if not spec.frontiers:
        if not view.known_objects:
            return Action(kind="done", reason="no frontiers (ablation) and nothing mapped to walk to")
        pick = rng.choice(view.known_objects)
        return Action(kind="navigate", target=pick.handle, reason="no frontiers (ablation): a random mapped object")
    if spec.frontier_choice == "random" and frontiers:
        return action.model_copy(update={"frontier_id": int(rng.choice(frontiers).id),
                                         "reason": "random frontier (ablation)"})
    return action


def _opens_to_put(action: Action, step: dict[str, Any] | None, session: Any) -> bool:
    """Whether this ``open`` is the step's own receptacle being opened to put in, heat or cool, with
    the thing in hand (the first open of heating, not the one that takes the food back out). Then
    nothing inside is wanted, and looking in (a walk round an empty microwave) only costs steps."""
    if action.kind != "open" or not step or getattr(session, "held", None) is None:
        return False
    return step.get("action") in ("put", "heat", "cool") and step.get("receptacle") == action.target


def _oracle_target(ctx: AgentContext, classes: str, visited: list[list[float]]) -> OracleSighting:
    """The nearest true object of the classes not yet walked to ("GT Exp."); ``visited`` is graph state."""
    if ctx.oracle is None:
        raise SessionError("ground-truth exploration needs AgentContext.oracle", kind="bad_argument",
                           hint="build the context with eif_agent.graphs.ablations.oracle_locator(env)")
    done = {(round(x, 2), round(z, 2)) for x, z in visited}
    found = [s if isinstance(s, OracleSighting) else OracleSighting(float(s[0]), float(s[1]))
             for s in ctx.oracle(classes.split(","))]
    left = [s for s in found if (round(s.x, 2), round(s.z, 2)) not in done]
    if not left:
        raise SessionError(f"no {classes} left to visit", kind="unknown_object", hint="substitute or stop")
    pose = ctx.session.pose
    return min(left, key=lambda s: math.hypot(s.x - pose.x, s.z - pose.z))


def _oracle_walk(session: Any, sighting: OracleSighting) -> Any:
    """Walk to where the true object is seen and face it; without such a pose, near it and look around."""
    view = sighting.view()
    if view is None:
        return session.navigate_to_point(round(sighting.x, 2), round(sighting.z, 2), radius_m=1.25)
    x, z, yaw, horizon = view
    return session.navigate_to_point(round(x, 2), round(z, 2), radius_m=ORACLE_VIEW_RADIUS_M, face=(yaw, horizon))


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
        view, _ = _view(ctx, state)
        done = [PlanStep(**d) for d in state.get("done_steps", [])]
        step = ctx.planner.next_step(state["instruction"], done, view)
        update = {"planner_calls": calls, "current_step": step.model_dump()}
        _trace(ctx, "planner", plan_step=step.model_dump(exclude_defaults=True))
        _attend(ctx, step)
        if step.done or step.action == "done":
            return Command(goto=END, update={**update, "status": "done"})
        return Command(goto="controller", update=update)

    def controller(state: AgentState, runtime: Runtime[AgentContext]) -> Command[Literal["act", "__end__"]]:
        ctx = runtime.context
        calls = state.get("controller_calls", 0) + 1
        if calls > ctx.limits.max_controller_calls:
            return Command(goto=END, update={"status": "failed: controller call limit"})
        view, frontiers = _view(ctx, state)
        step = PlanStep(**state["current_step"])  # type: ignore[arg-type]
        action = ctx.controller.act(step, frontiers, view)
        if action.kind == "explore":
            action = _explore_ablation(spec, step, action, frontiers, view, random.Random(ctx.seed * 7919 + calls))
        _trace(ctx, "controller", plan_step=step.text, action=action.model_dump(exclude_defaults=True))
        return Command(goto="act", update={"controller_calls": calls, "last_action": action.model_dump()})

    def act(state: AgentState, runtime: Runtime[AgentContext]) -> Command[Literal["check"]]:
        session = runtime.context.session
        action = Action(**state["last_action"])  # type: ignore[arg-type]
        update: dict[str, Any] = {}
        # The budget is hard, as ALFRED's T >= max_steps: a walk that would run past it stops at the
        # last allowed action (the session raises "budget"), instead of finishing a 300-step walk first.
        # (A stand-in session without a ``max_steps`` budget is left as it is.)
        budgeted = hasattr(session, "max_steps")
        own_budget = session.max_steps if budgeted else None
        if budgeted:
            limit = runtime.context.limits.max_actions
            session.max_steps = limit if own_budget is None else min(own_budget, limit)
        try:
            if action.kind == "done":
                result: dict[str, Any] = {"ok": True, "text": action.reason, "kind": "done"}
            elif action.kind == "explore" and action.frontier_id is None:
                visited = state.get("oracle_visited", [])
                sighting = _oracle_target(runtime.context, str(action.target or ""), visited)
                # visited even if the walk fails
                update["oracle_visited"] = [*visited, [round(sighting.x, 2), round(sighting.z, 2)]]
                r = _oracle_walk(session, sighting)
                result = {"ok": r.ok, "text": r.reason, "kind": "explore"}
            elif action.kind == "explore":
                r = session.navigate_to_frontier(int(action.frontier_id))
                result = {"ok": r.ok, "text": r.reason, "kind": "explore"}
            elif action.kind == "navigate":
                r = session.navigate_to_object(str(action.target))
                result = {"ok": r.ok, "text": r.reason, "kind": "navigate"}
            else:
                if _opens_to_put(action, state.get("current_step"), session):
                    ir = session.interact(action.kind, str(action.target), look_inside=False)
                else:  # (a stand-in session may take no look_inside at all)
                    ir = session.interact(action.kind, str(action.target))
                result = {"ok": True, "text": f"{ir.action} {ir.handle}", "kind": action.kind}
        except SessionError as exc:
            result = {"ok": False, "text": exc.message, "kind": exc.kind, "hint": exc.hint}
        finally:
            if budgeted:
                session.max_steps = own_budget
        _trace(runtime.context, "act", action=action.kind, target=action.target,
               frontier_id=action.frontier_id, result=result)
        return Command(goto="check", update={**update, "last_result": result})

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
            if result.get("kind") in REPLAN_ON and spec.replan:
                return Command(goto="planner", update={"failures": failures, "replans": state.get("replans", 0) + 1})
            return Command(goto="controller", update={"failures": failures})
        if action.get("kind") == "done" and not action.get("completes_step"):
            # the controller cannot find the step's object anywhere: the planner re-plans
            # with the exhausted map (it may substitute an object that serves the same use)
            stuck = state.get("stuck", 0) + 1
            if stuck > MAX_STUCK or not spec.replan:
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
