"""MapView from a real map, and the models run on it: nothing but what the agent observed reaches them."""

from __future__ import annotations

import json
from typing import Any

import pytest

from eif_agent.envs.base import Observation
from eif_agent.envs.house.env import HouseEnv
from eif_agent.envs.house.procedural import generate_house
from eif_agent.mapping.config import MapConfig
from eif_agent.mapping.frontiers import FrontierTracker, frontier_tokens
from eif_agent.mapping.semantic_map import SemanticMap
from eif_agent.models.base import Action, Controller, MapView, Planner, PlanStep
from eif_agent.models.offline_controller import OfflineController
from eif_agent.models.offline_planner import OfflinePlanner
from eif_agent.perception.base import extract_observation

AGENT_FIELDS = frozenset({"rgb", "depth", "instance", "segments", "pose", "intrinsics"})


class AgentView:
    """An observation that raises on ground truth (``objects``, metadata): only sensor fields pass."""

    def __init__(self, obs: Observation) -> None:
        self._obs = obs

    def __getattr__(self, name: str) -> Any:
        if name not in AGENT_FIELDS:
            raise AssertionError(f"agent code read obs.{name}")
        return getattr(self._obs, name)


@pytest.fixture(scope="module")
def scanned(embedder) -> tuple[SemanticMap, list, Any]:
    """A look-around (4 turns at two horizons) in generated house 2, folded into a feature map."""
    env = HouseEnv(128, 128)
    obs = AgentView(env.reset(generate_house(2)))
    smap = SemanticMap.for_start(obs.pose, MapConfig(), embedder.dim)
    smap.update(obs, extract_observation(embedder, obs))  # type: ignore[arg-type]
    for look in (None, "LookUp"):
        if look:
            obs = AgentView(env.step(look))
        for _ in range(4):
            obs = AgentView(env.step("RotateRight"))
            smap.update(obs, extract_observation(embedder, obs))  # type: ignore[arg-type]
    fronts = FrontierTracker().update(smap.explored, smap.occupancy, smap.grid)
    fronts, _ = frontier_tokens(fronts, smap.explored, smap.features_at, smap.feature_dim)
    del env  # from here on only the agent's map exists
    return smap, fronts, obs.pose


def test_from_map_reads_the_agents_map(scanned) -> None:
    smap, fronts, pose = scanned
    mv = MapView.from_map(smap, fronts, pose, held=None, opened=[], step=1)
    assert [o.handle for o in mv.known_objects] == [o.handle for o in smap.known_objects()]
    assert all(0.0 <= o.distance_m < 20.0 for o in mv.known_objects)
    assert [f.id for f in mv.frontiers] == [f.id for f in fronts] and fronts
    assert mv.text.startswith("Known objects") and "Frontiers:" in mv.text
    again = MapView.model_validate_json(mv.model_dump_json())
    assert again == mv and json.loads(mv.model_dump_json())["step"] == 1


def test_from_map_turns_ids_into_handles(scanned) -> None:
    smap, fronts, pose = scanned
    known = smap.known_objects()[0]
    mv = MapView.from_map(smap, fronts, pose, held=known.object_id, opened=[known.object_id],
                          in_reach=[known.object_id])
    assert mv.held == known.handle and mv.opened == [known.handle] and mv.reachable(known.handle)


def test_models_plan_and_act_on_the_real_view(scanned, embedder) -> None:
    smap, fronts, pose = scanned
    mv = MapView.from_map(smap, fronts, pose, step=1)
    planner, controller = OfflinePlanner(embedder=embedder), OfflineController(embedder=embedder)
    assert isinstance(planner, Planner) and isinstance(controller, Controller)
    seen = next(o for o in mv.known_objects if o.object_type not in ("Doorway", "Window"))
    step = planner.next_step(f"Go to the {seen.object_type}", [], mv)
    assert isinstance(step, PlanStep) and step.target is not None
    act = controller.act(step, fronts, mv)
    assert isinstance(act, Action) and act.kind in ("navigate", "pickup", "put", "open", "toggle_on", "done")
    unseen = next(c for c in ("TeddyBear", "Dumbbell", "BaseballBat", "Plunger") if not mv.of_type(c))
    act = controller.act(planner.next_step(f"Bring me the {unseen}", [], mv), fronts, mv)
    assert act.kind in ("explore", "open", "navigate")
    if act.kind == "explore":
        assert act.frontier_id in {f.id for f in fronts}
