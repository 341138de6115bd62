"""The benchmark's per-episode function, and the goal/failure bookkeeping `eif run` shares with it.

:func:`run_episode` rebuilds the episode house, runs the agent assembled by
:mod:`eif_agent.graphs.assemble` (the same one `eif run` builds), checks the
goal conditions on the simulator's final state, measures the expert and
names the failure cause.
"""

from __future__ import annotations

from typing import Any

from eif_agent.graphs.ablations import get_ablation
from eif_agent.graphs.assemble import (
    BENCHMARK_AGENT_RADIUS,
    DEFAULT_MAX_ACTIONS,
    METHODS,
    RunConfig,
    RunOutcome,
    prepare_agent,
    shared_extractor,
    stream_agent,
)

__all__ = ["BENCHMARK_AGENT_RADIUS", "METHODS", "RunConfig", "RunOutcome", "failure_cause", "goal_roles",
           "parsed_goal_tasks", "prepare_agent", "run_episode", "seen_classes", "shared_extractor", "stream_agent"]


# ----------------------------------------------------------------------------- failure causes
def failure_cause(outcome: RunOutcome, goal: Any, seen_classes: set[str],
                  goal_roles: list[list[str]]) -> str | None:
    """The taxonomy of the benchmark issue, first matching cause wins (None for a success).

    ``goal_roles`` are the goal's roles, each a list of classes any one of
    which would do (the object targets, the parents, ...): "never found"
    means some role had *no* class of its on the map, ever, and the plan
    looked for it (or stopped short); a plan that ran to its end on other
    things, never asking for the goal's, is a wrong plan.
    """
    if goal is not None and goal.success:
        return None
    status = str(outcome.state.get("status", ""))
    if outcome.model_error or "model output unusable" in status:
        return "model output unusable"
    if status == "done" and not outcome.state.get("done_steps"):
        return "instruction not understood"  # the planner ended before a first step: it saw nothing to do
    unseen = [role for role in goal_roles if role and not any(c.lower() in seen_classes for c in role)]
    if unseen:
        sought = _sought(outcome.state)
        if status != "done" or any(c.lower() in sought for role in unseen for c in role):
            return "object never found"
        return "wrong plan"  # the plan ran to its end on other things, and never looked for the goal's
    kinds = outcome.failure_kinds  # a failed walk to a frontier is "explore:unreachable": not the target's
    if any(k in ("unreachable", "no_pose") for k in kinds[-3:]):
        return "found but not reachable"
    if any(k in ("action_failed", "not_in_view") for k in kinds[-3:]):
        return "interaction failed"
    if "limit" in status or "too many" in status:
        return "step or failure limit"
    return "wrong plan"


def _sought(state: dict[str, Any]) -> set[str]:
    """Lower-case classes the plan's steps asked for: targets, receptacles, alternatives, and what a
    substitution stood in for (the apple looked for and replaced by a tomato was sought)."""
    from eif_agent.models.base import handle_class

    steps = [*state.get("done_steps", []), *([state["current_step"]] if state.get("current_step") else [])]
    out: set[str] = set()
    for st in steps:
        sub = st.get("substitution") or {}
        for value in (st.get("target"), st.get("receptacle"), *st.get("alternatives", []), sub.get("wanted")):
            if value:
                out.add(handle_class(str(value)).lower())
    return out


def seen_classes(session: Any) -> set[str]:
    """Lower-case classes the agent ever saw (handles are assigned on first sight and never retired)."""
    from eif_agent.models.base import handle_class

    handles: dict[str, str] = session.map.objects.to_dict()["handles"]
    return {handle_class(h).lower() for h in handles.values()}


def goal_roles(params: Any) -> list[list[str]]:
    """The goal's roles as class lists (object, movable receptacle, parent, lamp), for "never found".

    (Not :func:`eif_agent.eval.episodes.goal_classes`, which lists the classes an
    instruction must *name*; this keeps each role apart, since any one class of a
    role will do.)
    """
    from eif_agent.envs.house.catalog import as_basin
    from eif_agent.eval.episodes import pddl_classes

    roles = []
    for value in (params.target_names, params.mrecep_target, params.parent_target, params.toggle_target):
        names = [as_basin(v) for v in pddl_classes(str(value))]
        if names:
            roles.append(list(dict.fromkeys(names)))
    return roles


# ----------------------------------------------------------------------------- one benchmark episode
def run_episode(job: Any) -> dict[str, Any]:
    """Run one benchmark job (``eif_agent.eval.episodes.EvalJob``) and return its result record."""
    from eif_agent.envs.house.env import HouseEnv
    from eif_agent.envs.house.episodes import load_eif_episode
    from eif_agent.eval.episodes import classify
    from eif_agent.eval.expert import run_expert
    from eif_agent.eval.goals import FinalState, check_goals
    from eif_agent.tools.session import JsonlTrace

    episode = job.episode()  # each file is parsed once per worker process, not once per episode
    house = load_eif_episode(episode)
    group, scale = classify(episode, house)  # the house just built: no second rebuild
    radius = BENCHMARK_AGENT_RADIUS if getattr(house, "house_id", "").startswith("eif-") else 0.2
    config = RunConfig(method=job.method, ablation=job.ablation, planner=job.planner, controller=job.controller,
                       seed=job.seed, agent_radius=radius, max_actions=getattr(job, "max_actions", DEFAULT_MAX_ACTIONS))
    expert_env = HouseEnv(width=224, height=224)  # the agent's resolution: small objects vanish at 64 px
    expert_env.reset(house)
    expert = run_expert(expert_env, house, episode)

    env = HouseEnv(width=224, height=224)
    obs = env.reset(house)
    trace_path = getattr(job, "trace", None)
    trace = JsonlTrace(trace_path, mode="w") if trace_path else None
    try:
        plan = [(s.action, s.arg) for s in episode.plan]
        graph, ctx = prepare_agent(env, obs, config, trace=trace, expert_plan=plan)
        if trace is not None:
            ctx.session.record({"event": "episode", "split": episode.split, "index": episode.index,
                                "instruction": episode.instruction, "task_type": episode.task_type,
                                "method": config.method, "ablation": config.ablation})
        outcome = stream_agent(graph, ctx, episode.instruction)
        final = FinalState.from_env(env)
        rules = getattr(job, "goal_rules", "correct")
        goal = check_goals(episode.task_type, episode.pddl_params, final, rules=rules)
        other = check_goals(episode.task_type, episode.pddl_params, final,
                            rules="paper" if rules == "correct" else "correct")
        seen = seen_classes(ctx.session)
        cause = failure_cause(outcome, goal, seen, goal_roles(episode.pddl_params))
        if trace is not None:
            ctx.session.record({"event": "result", "goal": goal.to_dict(), "failure": cause})
    finally:
        if trace is not None:
            trace.close()
    return {
        "key": job.key, "split": episode.split, "index": episode.index, "group": group, "scale": scale,
        "method": config.method, "ablation": get_ablation(config.ablation).name,
        "instruction": episode.instruction, "task_type": episode.task_type,
        "success": bool(goal.success), "gc_met": goal.met, "gc_total": goal.total,
        f"{other.rules}_rules": {"success": bool(other.success), "gc_met": other.met, "gc_total": other.total},
        "steps": outcome.counters["steps"], "decisions": outcome.state.get("controller_calls", 0),
        "planner_calls": outcome.state.get("planner_calls", 0),
        "expert_steps": expert.steps, "expert_path_m": round(expert.path_m, 2), "expert_success": expert.success,
        "path_m": round(float(outcome.counters.get("metres", 0.0)), 2),
        "status": outcome.state.get("status", ""), "failure": cause, "seconds": round(outcome.seconds, 2),
        "trace": trace_path,
    }


# ----------------------------------------------------------------------------- goals of a free instruction
def _unit_task(unit: Any) -> str | None:
    """The checker task type for one concrete parsed goal (None: nothing checkable)."""
    from eif_agent.models.goal import classify

    kind = classify(unit)
    if kind != "abstract":
        return kind
    treat = set(unit.treatments)
    if unit.slice_after_place:
        return "pick_place_obj_in_recep_then_slice"
    if unit.toggle_when == "after":
        return "pick_place_then_toggle_obj"
    if unit.toggle_when == "before":
        return "toggle_obj_then_pick_place_obj"
    if treat == {"clean", "heat"}:
        return "pick_clean_heat_obj_with_movable_recep" if unit.mrecep_target else "pick_clean_heat_then_place_in_recep"
    if treat == {"clean", "cool"}:
        return "pick_clean_and_cool_obj"
    if treat == {"heat"} and unit.sliced:
        return "pick_slice_heat_then_place_in_recep"
    if treat == {"clean"} and unit.sliced:
        return "pick_clean_slice_obj_and_place"
    if treat == {"clean"} and unit.mrecep_target:
        return "pick_wash_obj_then_place_in_recep_with_movable_recep"
    return "pick_and_place_simple" if unit.object_target and unit.parent_target else None


def parsed_goal_tasks(instruction: str, embedder: Any = None) -> list[tuple[str, Any]]:
    """(task_type, PddlParams) per concrete unit of the offline parser's reading of ``instruction``.

    Why: a free instruction in a generated house has no episode goal, so
    `eif run` checks the conditions of what the instruction *says* as our
    parser reads it, and labels the result so (``goal_source``).
    """
    from eif_agent.envs.house.episodes import PddlParams
    from eif_agent.models.language import parse_instruction

    goal = parse_instruction(instruction, embedder=embedder)
    out = []
    for unit in goal.units():
        task = _unit_task(unit)
        if task is None:
            continue
        out.append((task, PddlParams(
            # every candidate the words may mean counts (a comma list matches any of its classes)
            object_target=", ".join(unit.object_candidates), parent_target=", ".join(unit.parent_candidates),
            mrecep_target=unit.mrecep_target or "", toggle_target=", ".join(unit.toggle_candidates),
            object_sliced=bool(unit.sliced))))
    return out
