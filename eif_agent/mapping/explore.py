"""A scripted frontier explorer: the map, frontiers and navigation working together.

This is not the agent (there is no planner and no instruction): it is the
loop every later controller builds on, and the way to *see* the mapping layer
work. It looks around, folds every frame into the :class:`SemanticMap`,
extracts frontiers, walks to the cheapest one by A* over the map (never over
the simulator's ground truth), looks around again, and repeats until no
frontier is left or the step budget is spent. Collisions are remembered and
the route is re-planned when the map shows the path blocked.

Everything it reads is what an agent may read: rgb, depth, instance ids and
segments, pose, intrinsics and action results.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from eif_agent.envs.base import Env, Observation, Pose
from eif_agent.mapping.config import MapConfig
from eif_agent.mapping.frontiers import (
    Frontier,
    FrontierTracker,
    extract_frontiers,
    frontier_tokens,
    paper_min_area,
)
from eif_agent.mapping.grid import MapGrid
from eif_agent.mapping.navigation import (
    STEP,
    TIGHT_PENALTY,
    NavGrid,
    Navigator,
    look_around_actions,
    path_cost_field,
    walk_plan,
)
from eif_agent.mapping.render import render_map
from eif_agent.mapping.semantic_map import SemanticMap
from eif_agent.perception.attention import RegionAttention
from eif_agent.perception.base import FeatureExtractor, extract_observation


def frontier_goal_points(grid: MapGrid, navgrid: NavGrid, frontier: Frontier,
                         tight_penalty: float | None = TIGHT_PENALTY) -> np.ndarray:
    """Walkable lattice points on or next to the frontier cells: where walking to it may end.

    Walkable is what the :class:`Navigator` may enter: with ``tight_penalty``
    set (its default), points inside the safety margin count too. A frontier
    at the end of a narrow passage (a corridor seen down its length, a gap
    between furniture) has only such points; leaving them out would call the
    rest of the house unreachable while the walk itself would get there.
    """
    x, z = grid.to_world(frontier.cells[:, 0], frontier.cells[:, 1])
    pts = np.unique(np.stack([np.round(x / STEP) * STEP, np.round(z / STEP) * STEP], axis=1), axis=0)
    walkable = navgrid.walkable(tight_penalty)
    keep = [(ij := navgrid.index(px, pz)) is not None and bool(walkable[ij]) for px, pz in pts]
    return pts[np.asarray(keep, bool)] if len(pts) else pts


def cheapest_cost(navgrid: NavGrid, cost: np.ndarray, goals: np.ndarray) -> float | None:
    """The lowest finite path cost (in steps, from ``path_cost_field``) to any goal point; None if none."""
    costs = [cost[ij] for ij in (navgrid.index(px, pz) for px, pz in goals) if ij is not None]
    finite = [float(c) for c in costs if np.isfinite(c)]
    return min(finite) if finite else None


@dataclass
class ExplorationLog:
    """What happened, step by step, for reports and pictures."""

    steps: int = 0
    collisions: int = 0
    look_arounds: int = 0
    frontier_goals: list[int] = field(default_factory=list)
    explored_m2: list[float] = field(default_factory=list)
    path: list[tuple[float, float]] = field(default_factory=list)
    map_ms: list[float] = field(default_factory=list)
    frontier_ms: list[float] = field(default_factory=list)
    plan_ms: list[float] = field(default_factory=list)
    stop_reason: str = ""
    pictures: list[np.ndarray] = field(default_factory=list, repr=False)

    def summary(self) -> dict[str, Any]:
        def med(v: list[float]) -> float | None:
            return round(float(np.median(v)), 3) if v else None

        return {
            "steps": self.steps,
            "collisions": self.collisions,
            "look_arounds": self.look_arounds,
            "frontiers_visited": len(self.frontier_goals),
            "explored_m2": round(self.explored_m2[-1], 2) if self.explored_m2 else 0.0,
            "map_update_ms_median": med(self.map_ms),
            "frontier_ms_median": med(self.frontier_ms),
            "plan_ms_median": med(self.plan_ms),
            "stop_reason": self.stop_reason,
        }


def fold_frame(semantic_map: SemanticMap, obs: Observation, extractor: FeatureExtractor | None,
               attention: RegionAttention | None, targets: Sequence[str], *, step: int | None = None) -> None:
    """Fold one frame into the map, with its features and attention weight where configured.

    The one place a frame meets the map, for the scripted explorer and the
    agent's session alike. Attention's ``mean``/``sum`` modes score the frame
    against the targets, so a frame with no targets yet (a chat session
    before its first plan step) is fused with weight 1; the ``none`` and
    ``random`` ablations need no targets.
    """
    features, weight = None, 1.0
    if extractor is not None and semantic_map.config.features:
        features = extract_observation(extractor, obs)
        if attention is not None and (targets or attention.mode in ("none", "random")):
            _, weight = attention.step(features.image_feature, targets)
    semantic_map.update(obs, features, weight, step=step)


class FrontierExplorer:
    """Nearest-frontier exploration over an online semantic map."""

    def __init__(
        self,
        env: Env,
        config: MapConfig | None = None,
        extractor: FeatureExtractor | None = None,
        attention: RegionAttention | None = None,
        targets: Sequence[str] = (),
        min_frontier_cells: float | None = None,
        fallback_fraction: float | None = 0.4,
        picture_every: int = 0,
        seed: int = 0,
    ) -> None:
        self.env = env
        self.config = config or MapConfig()
        if extractor is None and self.config.features:
            # no encoder, no features: the paper's "No Feature" map (category and occupancy only)
            self.config = replace(self.config, features=False)
        self.extractor = extractor
        self.attention = attention
        self.targets = tuple(targets)
        self.tracker = FrontierTracker(min_cells=min_frontier_cells)
        self.min_frontier_cells = min_frontier_cells
        self.fallback_fraction = fallback_fraction
        self.navigator = Navigator()
        self.picture_every = picture_every
        self.seed = seed
        self.map: SemanticMap | None = None
        self.frontiers: list[Frontier] = []
        self.log = ExplorationLog()
        self._budget = 0
        self._pose: Pose | None = None

    # ------------------------------------------------------------------ steps
    def _fold(self, obs: Observation) -> None:
        assert self.map is not None
        t0 = time.perf_counter()
        fold_frame(self.map, obs, self.extractor, self.attention, self.targets)
        self.log.map_ms.append((time.perf_counter() - t0) * 1000.0)
        self.log.path.append((obs.pose.x, obs.pose.z))
        self._pose = obs.pose
        cell_area = self.map.grid.resolution**2
        self.log.explored_m2.append(float(self.map.explored.sum()) * cell_area)
        if self.picture_every and self.log.steps % self.picture_every == 0:
            self.log.pictures.append(self.picture())

    def _act(self, action: str) -> Observation:
        obs = self.env.step(action)
        self.log.steps += 1
        if not obs.last_action_success and action.startswith("Move"):
            self.log.collisions += 1
            self.navigator.on_collision(obs.pose, action)
        self._fold(obs)
        return obs

    def _look_around(self, obs: Observation) -> Observation:
        self.log.look_arounds += 1
        for action in look_around_actions(start_horizon=obs.pose.horizon):
            if self.log.steps >= self._budget:
                break
            obs = self._act(action)
        return obs

    # --------------------------------------------------------------- frontiers
    def _update_frontiers(self, fallback: bool = False) -> list[Frontier]:
        """This step's frontiers; ``fallback`` lowers the size threshold (see ``run``)."""
        assert self.map is not None
        t0 = time.perf_counter()
        m = self.map
        if fallback and self.fallback_fraction:
            base = self.min_frontier_cells if self.min_frontier_cells is not None else paper_min_area(m.grid.resolution)
            found = extract_frontiers(m.explored, m.occupancy, m.grid, min_cells=base * self.fallback_fraction)
            frontiers = self.tracker.assign(found, m.grid)
        else:
            frontiers = self.tracker.update(m.explored, m.occupancy, m.grid)
        if self.config.features and self.map.feature_dim:
            frontiers, _ = frontier_tokens(frontiers, self.map.explored, self.map.features_at,
                                           self.map.feature_dim, seed=self.seed)
        self.log.frontier_ms.append((time.perf_counter() - t0) * 1000.0)
        self.frontiers = frontiers
        return frontiers

    def _choose(self, obs: Observation, frontiers: Sequence[Frontier]) -> tuple[Frontier, np.ndarray] | None:
        """The frontier with the cheapest path from the agent (ties: the larger one)."""
        assert self.map is not None
        t0 = time.perf_counter()
        navgrid = self.navigator.apply_memory(NavGrid.from_map(self.map.occupancy, self.map.explored, self.map.grid))
        cost = path_cost_field(navgrid, (obs.pose.x, obs.pose.z), tight_penalty=self.navigator.tight_penalty)
        best: tuple[float, int, Frontier, np.ndarray] | None = None
        for f in frontiers:
            goals = frontier_goal_points(self.map.grid, navgrid, f, self.navigator.tight_penalty)
            steps = cheapest_cost(navgrid, cost, goals)
            if steps is None or steps < 1:  # unreachable, or standing on it: looking did not clear it
                continue
            key = (steps, -f.size)
            if best is None or key < (best[0], best[1]):
                best = (key[0], key[1], f, goals)
        self.log.plan_ms.append((time.perf_counter() - t0) * 1000.0)
        return None if best is None else (best[2], best[3])

    # ------------------------------------------------------------------- run
    def run(self, obs: Observation, max_steps: int = 300, log: Callable[[str], None] | None = None) -> ExplorationLog:
        """Explore from the current observation for at most ``max_steps`` actions."""
        self._budget = max_steps
        feature_dim = self.extractor.dim if self.extractor is not None and self.config.features else 0
        self.map = SemanticMap.for_start(obs.pose, self.config, feature_dim)
        if self.attention is not None:
            self.attention.reset()
        self._fold(obs)
        obs = self._look_around(obs)
        attempts: dict[int, int] = {}
        while self.log.steps < max_steps:
            # a frontier still there after two walks to it is out of reach of our eyes: drop it
            frontiers = [f for f in self._update_frontiers() if attempts.get(f.id, 0) < 2]
            if not frontiers:
                # The paper's threshold (150 cells at 5 cm, about 2.4 m of border) drops a
                # doorway seen head-on; before giving up, look for smaller frontiers.
                frontiers = [f for f in self._update_frontiers(fallback=True) if attempts.get(f.id, 0) < 2]
            if not frontiers:
                self.log.stop_reason = "no frontiers left"
                break
            choice = self._choose(obs, frontiers)
            if choice is None:
                self.log.stop_reason = "no reachable frontier"
                break
            frontier, goals = choice
            attempts[frontier.id] = attempts.get(frontier.id, 0) + 1
            self.log.frontier_goals.append(frontier.id)
            if log:
                log(f"  step {self.log.steps:4d}: frontier {frontier.label} (id {frontier.id}, {frontier.size} cells) "
                    f"at ({frontier.centroid_xz[0]:.2f}, {frontier.centroid_xz[1]:.2f}); "
                    f"explored {self.log.explored_m2[-1]:.1f} m²")
            obs = self._walk(obs, goals)
            obs = self._look_around(obs)
        else:
            self.log.stop_reason = "step budget spent"
        return self.log

    def _walk(self, obs: Observation, goals: np.ndarray) -> Observation:
        """Walk to the frontier through the session's loop (:func:`walk_plan`), detour stop included.

        Why the detour stop: the first plan to a frontier crosses unseen
        floor, and when a wall shows up there the walk would otherwise tour
        the house; stopped, the next choice is made on the map as it now is.
        """
        m = self.map
        assert m is not None
        last = [obs]

        def step(action: str) -> Observation:
            last[0] = self._act(action)
            return last[0]

        walk_plan(self.navigator, [(float(x), float(z)) for x, z in goals], step=step, pose=lambda: last[0].pose,
                  navgrid=lambda: NavGrid.from_map(m.occupancy, m.explored, m.grid),
                  limit=max(0, self._budget - self.log.steps), detour=True)
        return last[0]

    # --------------------------------------------------------------- pictures
    def picture(self, scale: int = 2) -> np.ndarray:
        """The agent's map as it stands: explored, obstacles, classes, frontiers, path, objects."""
        assert self.map is not None and self._pose is not None
        p = self._pose
        return render_map(
            self.map.explored, self.map.occupancy, self.map.grid,
            category=self.map.category, class_names=self.map.class_names,
            frontiers=self.frontiers, agent_pose=(p.x, p.z, p.yaw), path=self.log.path,
            known_objects=self.map.known_objects(), scale=scale,
        )
