"""One agent, assembled the way a method and an ablation say: shared by `eif run`, `eif eval`, `eif chat`, `langgraph dev`.

Why one module: the CLI's single instruction, the benchmark's episodes and
a chat session must build the *same* agent (session, map, perception,
planner, controller, graph) for a given method and ablation, or the table
would measure something the user never runs.

- :func:`prepare_agent` builds the graph and its runtime context;
- :func:`stream_agent` runs it, forwarding node updates to a callback, and
  collects the final state and the kinds of failures seen on the way;
- the benchmark's per-episode function, which adds goal checking and the
  expert, is :func:`eif_agent.eval.methods.run_episode`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from eif_agent.errors import InvalidArgumentError
from eif_agent.graphs.ablations import get_ablation, oracle_locator
from eif_agent.graphs.builder import AgentSpec, build_agent
from eif_agent.graphs.context import DEFAULT_MAX_ACTIONS, AgentContext, Limits

METHODS = ("ours", "llm-planner", "llm-planner-noreplan", "film")
BENCHMARK_AGENT_RADIUS = 0.15  # rebuilt episode houses need it (docs/mapping-navigation.md)


@dataclass(frozen=True)
class RunConfig:
    """What to build: a method row, an ablation, model specs (``None``: the offline default)."""

    method: str = "ours"
    ablation: str | None = None
    planner: str | None = None
    controller: str | None = None
    features: bool = True
    max_actions: int = DEFAULT_MAX_ACTIONS
    seed: int = 0
    agent_radius: float = 0.2

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise InvalidArgumentError(f"unknown method {self.method!r}", hint="one of: " + ", ".join(METHODS))
        get_ablation(self.ablation)  # fails early with the list of names


@dataclass
class RunOutcome:
    """The final graph state plus what the callers report."""

    state: dict[str, Any]
    counters: dict[str, Any]
    seconds: float
    failure_kinds: list[str] = field(default_factory=list)  # each failed act's kind (see failure_kind)
    model_error: str | None = None


def shared_extractor() -> Any:
    """The process-wide sentence-encoder features: the same object the models' default embedder is.

    Why one: loading takes seconds, and a planner, a baseline or a goal parse
    that falls back to :func:`~eif_agent.models.embeddings.default_embedder`
    must not load a second copy beside the map's.
    """
    from eif_agent.models.embeddings import default_embedder

    return default_embedder()


def _models(config: RunConfig, extractor: Any, session: Any) -> tuple[Any, Any, AgentSpec | None]:
    """Planner, controller and (for baselines) the graph spec of the configured method.

    Chat models send every exchange (prompt, raw reply, retries) to the
    session's trace, so a run's trace shows what the model was told and said.
    """
    if config.method != "ours":
        from eif_agent.graphs.baselines import build_baseline

        base = build_baseline(config.method, embedder=extractor, planner_spec=config.planner, seed=config.seed)
        return base.planner, base.controller, base.spec
    from eif_agent.models.factory import make_controller, make_planner

    return (make_planner(config.planner, embedder=extractor, on_exchange=session.record),
            make_controller(config.controller, embedder=extractor, on_exchange=session.record), None)


def prepare_agent(
    env: Any,
    obs: Any,
    config: RunConfig,
    *,
    trace: Any = None,
    expert_plan: list[tuple[str, str]] | None = None,
    checkpointer: Any = None,
    session: Any = None,
) -> tuple[Any, AgentContext]:
    """The compiled graph and its context for one run (``session``: reuse one, as a chat does)."""
    from eif_agent.perception.attention import RegionAttention
    from eif_agent.tools.session import AgentSession

    ablation = get_ablation(config.ablation)
    extractor = shared_extractor() if config.features and ablation.features else None
    if session is None:
        attention = RegionAttention(extractor, mode=ablation.attention) if extractor is not None else None
        session = AgentSession.start(env, obs, extractor=extractor, attention=attention, trace=trace,
                                     agent_radius=config.agent_radius, seed=config.seed,
                                     scene=getattr(env, "house", None))
    planner, controller, base_spec = _models(config, extractor, session)
    if ablation.gt_plan:
        if expert_plan is None:
            raise InvalidArgumentError(f"the {ablation.name} ablation needs an episode's expert plan",
                                       hint="use --episode FILE:INDEX (or eif eval)")
        from eif_agent.models.expert_planner import ExpertPlanPlanner

        planner = ExpertPlanPlanner(expert_plan)
    ctx = AgentContext(session=session, planner=planner, controller=controller,
                       limits=Limits(max_actions=config.max_actions), seed=config.seed,
                       oracle=oracle_locator(env) if ablation.needs_oracle else None)
    graph = build_agent(ablation.agent_spec(base_spec), checkpointer=checkpointer)
    return graph, ctx


def failure_kind(action: dict[str, Any] | None, result: dict[str, Any]) -> str:
    """A failed result's kind, with ``explore:`` before it when the action was a walk to explore.

    Why: a frontier the walk cannot reach and an object the walk cannot reach
    both fail as "unreachable", but only the second means the target was
    found and could not be got at; the failure taxonomy must tell them apart.
    """
    kind = str(result.get("kind"))
    return f"explore:{kind}" if (action or {}).get("kind") == "explore" else kind


def stream_agent(
    graph: Any,
    ctx: AgentContext,
    instruction: str,
    on_update: Callable[[str, dict[str, Any], dict[str, Any]], None] | None = None,
    *,
    config: dict[str, Any] | None = None,
    initial: dict[str, Any] | None = None,
) -> RunOutcome:
    """Run the graph to the end; ``on_update(node, update, state)`` sees every node update as it happens.

    An unusable model reply (:class:`~eif_agent.models.base.ModelOutputError`)
    or a dead model server ends the run as a recorded failure, never a crash:
    nothing guessed is executed.
    """
    from eif_agent.errors import EifError

    state: dict[str, Any] = dict(initial or {})
    kinds: list[str] = []
    t0 = time.perf_counter()
    error = None
    try:
        for chunk in graph.stream({"instruction": instruction}, config=config, context=ctx, stream_mode="updates"):
            for node, update in chunk.items():
                if not update:
                    continue
                state.update(update)
                result = update.get("last_result") if node == "act" else None
                if result and not result.get("ok"):
                    kinds.append(failure_kind(state.get("last_action"), result))
                if on_update is not None:
                    on_update(node, update, state)
    except EifError as exc:  # model output unusable, model server down: the run ends, recorded
        error = f"{type(exc).__name__}: {exc}"
        state["status"] = f"failed: model output unusable ({error})"
        ctx.session.record({"event": "error", "error": error})
    return RunOutcome(state=state, counters=ctx.session.counters(), seconds=time.perf_counter() - t0,
                      failure_kinds=kinds, model_error=error)
