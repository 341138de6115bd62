"""Planners and controllers: the ``Planner``/``Controller`` contracts and their offline backends.

- :mod:`~eif_agent.models.base`: ``PlanStep``, ``Action``, ``MapView`` (what a model may see, built
  from the agent's own map) and the two protocols.
- :mod:`~eif_agent.models.language`: instruction → :class:`Goal` (word rules, embeddings, common sense).
- :mod:`~eif_agent.models.offline_planner` / :mod:`~eif_agent.models.offline_controller`: the
  deterministic default backends, with grounding and substitution in :mod:`~eif_agent.models.grounding`.

This layer imports only :mod:`eif_agent.envs`, :mod:`eif_agent.perception`,
:mod:`eif_agent.mapping` and :mod:`eif_agent.errors`.
"""

from eif_agent.models.base import (
    DEFAULT_REACH_M,
    Action,
    ActionKind,
    Controller,
    FrontierView,
    KnownObjectView,
    MapView,
    ModelOutputError,
    Planner,
    PlanStep,
    StepAction,
    Substitution,
)
from eif_agent.models.commonsense import CATEGORY_NOUNS, COMMONSENSE, EQUIVALENTS, STORAGE
from eif_agent.models.goal import ALFRED_TYPES, Goal, TaskType
from eif_agent.models.grounding import Role, ground, substitute
from eif_agent.models.language import match_commonsense, parse_instruction
from eif_agent.models.offline_controller import OfflineController, subplan
from eif_agent.models.offline_planner import OfflinePlanner, expand

__all__ = (
    "ALFRED_TYPES",
    "CATEGORY_NOUNS",
    "COMMONSENSE",
    "DEFAULT_REACH_M",
    "EQUIVALENTS",
    "STORAGE",
    "Action",
    "ActionKind",
    "Controller",
    "FrontierView",
    "Goal",
    "KnownObjectView",
    "MapView",
    "ModelOutputError",
    "OfflineController",
    "OfflinePlanner",
    "PlanStep",
    "Planner",
    "Role",
    "StepAction",
    "Substitution",
    "TaskType",
    "expand",
    "ground",
    "match_commonsense",
    "parse_instruction",
    "subplan",
    "substitute",
)
