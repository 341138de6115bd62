"""The paper's ablations as named presets: which graph switch, map switch or model each one changes.

Every row of the paper's ablation tables (paper-code-spec §5) is one entry
of :data:`ABLATIONS`. Three kinds of change exist, and each entry says
which it makes, so a user can see where to edit to invent a new one:

- a graph switch (:class:`~eif_agent.graphs.builder.AgentSpec`): no
  exploration, no frontiers, random frontier, ground-truth exploration;
- a perception/map switch: no features (category-only map), no attention,
  random attention (``RegionAttention`` modes);
- a model swap: the ground-truth plan replaces the planner by the
  episode's expert plan (:class:`~eif_agent.models.expert_planner.ExpertPlanPlanner`).

The two ground-truth ablations read the simulator's truth, by design; they
are upper bounds, never the agent.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import partial
from typing import Any, Literal

from eif_agent.errors import InvalidArgumentError
from eif_agent.graphs.builder import AgentSpec
from eif_agent.graphs.context import OracleSighting

AttentionMode = Literal["mean", "sum", "none", "random"]


@dataclass(frozen=True)
class Ablation:
    """One preset. ``spec`` overrides :class:`AgentSpec` fields; the rest switch perception and models."""

    name: str
    doc: str
    spec: dict[str, Any] = field(default_factory=dict)
    features: bool = True
    attention: AttentionMode = "mean"
    gt_plan: bool = False

    @property
    def needs_oracle(self) -> bool:
        return bool(self.spec.get("gt_exploration"))

    def agent_spec(self, base: AgentSpec | None = None) -> AgentSpec:
        return replace(base or AgentSpec(), **self.spec, name=f"eif-agent[{self.name}]")


ABLATIONS: dict[str, Ablation] = {a.name: a for a in (
    Ablation("none", "ours: the full method"),
    Ablation("no-exploration", "never visit frontiers; act only on what the start scan saw (No Exp.)",
             spec={"explore": False}),
    Ablation("no-frontiers", "instead of a frontier, walk to a random mapped object (No Front.)",
             spec={"frontiers": False}),
    Ablation("random-frontier", "a uniformly random frontier instead of the scored one (Random choice)",
             spec={"frontier_choice": "random"}),
    Ablation("no-features", "category-only map: no pixel features, so frontiers carry no semantic tokens",
             features=False, attention="none"),
    Ablation("no-attention", "features pooled without the region attention weights", attention="none"),
    Ablation("random-attention", "random region attention weights", attention="random"),
    Ablation("gt-plan", "the episode's expert plan replaces the planner (GT Plan.; oracle)", gt_plan=True),
    Ablation("gt-exploration", "walk to where the step's class truly is (GT Exp.; oracle)",
             spec={"gt_exploration": True}),
    Ablation("gt-both", "expert plan and ground-truth exploration: the upper bound",
             spec={"gt_exploration": True}, gt_plan=True),
)}


def get_ablation(name: str | None) -> Ablation:
    """The preset called ``name`` (``None``/"none"/"ours": the full method); a clear error otherwise."""
    key = "none" if name in (None, "", "ours") else str(name)
    if key not in ABLATIONS:
        raise InvalidArgumentError(f"unknown ablation {name!r}", hint="one of: " + ", ".join(ABLATIONS))
    return ABLATIONS[key]


def oracle_locator(env: Any) -> Callable[[list[str]], list[OracleSighting]]:
    """The ``AgentContext.oracle`` for ground-truth exploration: true positions from the simulator,
    each with the pose that sees it (:func:`~eif_agent.envs.house.oracle.view_pose`), searched only
    for the sighting the agent walks to (it costs renders)."""
    from eif_agent.envs.house.oracle import class_objects, view_pose

    def view(object_id: str) -> tuple[float, float, float, float] | None:
        pose = view_pose(env, object_id)
        return None if pose is None else (pose.x, pose.z, pose.yaw, pose.horizon)

    def locate(classes: list[str]) -> list[OracleSighting]:
        return [OracleSighting(o.x, o.z, partial(view, o.object_id)) for o in class_objects(env, classes)]

    return locate
