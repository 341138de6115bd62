"""The runtime context: the heavy objects of one run, handed to every node.

LangGraph passes it as ``graph.invoke(state, context=AgentContext(...))``;
nodes read it from ``runtime.context``. It is not checkpointed.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

#: Low-level actions per run: ALFRED's episode budget (T >= 1000 ends an episode, thor-alfred-spec §3.1).
#: The paper's code has no action budget (30 planner iterations instead); large houses need the room.
DEFAULT_MAX_ACTIONS = 1000


@dataclass
class Limits:
    """When a run gives up. Defaults follow the paper's code (§2.1 of the spec) where it has one."""

    max_actions: int = DEFAULT_MAX_ACTIONS  # low-level simulator actions, a hard budget
    max_failures: int = 15  # failed tool calls (the paper stops after 15 API failures)
    max_planner_calls: int = 40  # planner rounds (the paper stops after 30 iterations of planner+controller)
    max_controller_calls: int = 300


@dataclass(frozen=True)
class OracleSighting:
    """One true object for the "GT Exp." ablation: where it is, and a pose that sees it.

    ``view`` gives (x, z, yaw, horizon), or None where no pose shows it; it is
    called only for the sighting the agent walks to, since the search renders.
    """

    x: float
    z: float
    view: Callable[[], tuple[float, float, float, float] | None] = field(default=lambda: None, compare=False)


@dataclass
class AgentContext:
    """``session``: an :class:`eif_agent.tools.session.AgentSession`; ``planner`` / ``controller``:
    objects with the :mod:`eif_agent.models.base` protocols."""

    session: Any
    planner: Any
    controller: Any
    limits: Limits = field(default_factory=Limits)
    seed: int = 0  # for the random ablations (random frontier, random mapped object)
    oracle: Callable[[list[str]], Sequence[OracleSighting | tuple[float, float]]] | None = None
    """Every true object of the given classes, as a sighting or a bare (x, z): only for "GT Exp."."""
