"""The FILM baseline (Min et al.; thor-alfred-spec §4.1): template plans and a learned search prior.

**Planner** (:class:`FilmPlanner`). FILM's two BERT classifiers predict the
task type (one of ALFRED's seven) and its arguments (object, parent,
movable receptacle, sliced); the plan is that type's subgoal template
(§4.1.2), with parents renamed as FILM does (Sink → SinkBasin, Bathtub →
BathtubBasin), puts into Fridge/Cabinet/Microwave/Drawer/Safe wrapped in
Open/Close, and look-at always toggling a FloorLamp (DeskLamp merged in as
an alternative). Our parser's :class:`~eif_agent.models.goal.Goal` stands in
for the classifiers; an instruction no template fits (our "abstract") is
forced into the nearest of the seven, as a 7-way classifier must. The plan
is fixed: FILM does not re-plan (its graph has no re-planning edges).

**Controller** (:class:`FilmController`). While the step's category is not
on the map, FILM's semantic search policy picks where to go. FILM's CNN
over the map is replaced by what it learns, counted from generated houses
(:class:`FilmPrior`, ``data/film_prior.json``, written by
``scripts/build_film_prior.py``):

1. a *mapped receptacle* the target is often found on or in
   (P(support type | target) ≥ :data:`MIN_SUPPORT_P`), best probability
   first, less :data:`DISTANCE_WEIGHT` per metre — walk there and look; a
   closed one is opened to look inside (see below);
2. else the *frontier* whose surroundings look most like a room that holds
   the target: a naive-Bayes room posterior from the classes mapped within
   3 m of it, P(room | context) ∝ P(room) Π P(room | c)/P(room), scored as
   Σ P(room | context) · P(room | target)/P(room) (1 = no evidence either
   way), less the same distance weight;
3. else any mapped receptacle that ever held one; else give up.

Deviations, on purpose: FILM re-queries its policy every 25 low-level steps;
we query it at every controller decision (each is a whole walk). FILM never
opens a container to search, but a third of the benchmark's targets start
inside a closed one (15 of 43 short_dev targets checked), so a search goal
that is a closed container is opened (``open_to_search=False`` restores
FILM's behaviour). Local navigation and interaction are the session's
deterministic walks and our controller's reach test (FILM: FMM paths,
interaction when the mask is visible within ~1.5 m).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

from eif_agent.envs.house.catalog import as_basin, default_catalog
from eif_agent.models.base import Action, KnownObjectView, MapView, PlanStep
from eif_agent.models.baselines.common import Atomic, AtomicController, ground_step, wrap_put
from eif_agent.models.goal import ALFRED_TYPES, TREATMENT_TYPES, Goal, classify
from eif_agent.models.language import parse_instruction

#: A mapped receptacle is a search goal when the target rests on its type at least this often.
MIN_SUPPORT_P = 0.1
#: Score traded for one metre of walking when choosing a search goal.
DISTANCE_WEIGHT = 0.02
#: Half the side of the window around a frontier whose mapped classes tell the room, metres.
CONTEXT_HALF_WINDOW_M = 1.5
LAMPS = ("FloorLamp", "DeskLamp")


# ----------------------------------------------------------------------------- prior
class FilmPrior:
    """Where things are found, counted over generated houses (see ``scripts/build_film_prior.py``)."""

    def __init__(self, data: dict[str, Any]) -> None:
        self.room_prior: dict[str, float] = dict(data["room_prior"])
        self.support: dict[str, dict[str, float]] = {k: dict(v) for k, v in data["receptacle"].items()}
        self.room: dict[str, dict[str, float]] = {k: dict(v) for k, v in data["room"].items()}
        self.houses = int(data.get("houses", 0))

    @classmethod
    def load(cls, path: str | Path | None = None) -> FilmPrior:
        """The committed prior (or one at ``path``)."""
        if path is not None:
            return cls(json.loads(Path(path).read_text()))
        return _default_prior()

    def support_p(self, target: str, support_type: str) -> float:
        """P(the target rests on or in a ``support_type``)."""
        return self.support.get(target, {}).get(support_type, 0.0)

    def supports(self, target: str) -> list[tuple[str, float]]:
        """Support types of the target, most likely first."""
        return sorted(self.support.get(target, {}).items(), key=lambda kv: (-kv[1], kv[0]))

    def room_posterior(self, context: Sequence[str]) -> dict[str, float]:
        """P(room type | the classes seen around a place), naive Bayes over the classes the prior knows."""
        logp = {r: math.log(p) for r, p in self.room_prior.items()}
        for c in dict.fromkeys(context):
            given = self.room.get(c)
            if given is None:
                continue
            for r in logp:
                logp[r] += math.log(given[r]) - math.log(self.room_prior[r])
        top = max(logp.values())
        w = {r: math.exp(v - top) for r, v in logp.items()}
        z = sum(w.values())
        return {r: v / z for r, v in w.items()}

    def region_score(self, targets: Sequence[str], context: Sequence[str]) -> float:
        """How much likelier the target is around a place than anywhere: Σ P(room|ctx)·P(room|t)/P(room).

        1 means no evidence (an empty context); the max over ``targets``
        (FILM merges DeskLamp into FloorLamp the same way).
        """
        post = self.room_posterior(context)
        scores = [sum(post[r] * self.room[t][r] / self.room_prior[r] for r in post)
                  for t in targets if t in self.room]
        return max(scores) if scores else 1.0


@lru_cache(maxsize=1)
def _default_prior() -> FilmPrior:
    text = resources.files("eif_agent.models.baselines").joinpath("data/film_prior.json").read_text()
    return FilmPrior(json.loads(text))


# ----------------------------------------------------------------------------- planner
@dataclass(frozen=True)
class FilmArgs:
    """What FILM's classifiers predict: the task type and its arguments."""

    task_type: str
    targets: tuple[str, ...]  # the object(s): one, or two for pick_two
    parent: str | None = None
    mrecep: str | None = None
    sliced: bool = False


def predict_args(goal: Goal) -> FilmArgs:
    """The type and arguments FILM's classifiers would give, read off our parse (see module docstring)."""
    units = goal.units()
    unit = units[0] if units else goal
    task = goal.task_type if goal.task_type in ALFRED_TYPES else classify(goal)
    if task not in ALFRED_TYPES:  # a 7-way classifier must choose: the nearest template
        task = classify(unit)
    if task not in ALFRED_TYPES:
        if unit.treatments:
            task = TREATMENT_TYPES[unit.treatments[0]]
        elif unit.toggle_candidates and unit.object_candidates:
            task = "look_at_obj_in_light"
        elif unit.mrecep_target:
            task = "pick_and_place_with_movable_recep"
        else:
            task = "pick_and_place_simple"
    objects = tuple(u.object_target for u in units[:2] if u.object_target) or (
        (unit.object_target,) if unit.object_target else ())
    if task == "pick_two_obj_and_place" and len(objects) == 1:
        objects = objects * 2
    parent = next((u.parent_target for u in units if u.parent_target), None)
    return FilmArgs(task, objects[:2] if task == "pick_two_obj_and_place" else objects[:1],
                    as_basin(parent) if parent else parent, unit.mrecep_target, unit.sliced)


def film_template(args: FilmArgs) -> list[Atomic]:
    """FILM's subgoal template for the type (thor-alfred-spec §4.1.2) as atomic steps."""
    if not args.targets:
        return []
    obj = args.targets[0]
    steps: list[Atomic] = []
    if args.sliced:
        steps += [Atomic("pickup", "Knife", alternatives=("ButterKnife",)), Atomic("slice", obj),
                  Atomic("put", "Knife", "SinkBasin")]
        spec = default_catalog().get(obj) if obj in default_catalog() else None
        obj = (spec.slice_type if spec is not None and spec.slice_type else f"{obj}Sliced")
    t, parent = args.task_type, args.parent
    place = wrap_put(obj, parent) if parent else []
    if t == "look_at_obj_in_light":
        return [*steps, Atomic("pickup", obj), Atomic("toggle_on", LAMPS[0], alternatives=LAMPS[1:])]
    if t == "pick_and_place_with_movable_recep" and args.mrecep:
        rest = wrap_put(args.mrecep, parent) if parent else []
        return [*steps, Atomic("pickup", obj), *wrap_put(obj, args.mrecep), Atomic("pickup", args.mrecep), *rest]
    if t == "pick_two_obj_and_place":
        second = args.targets[-1]
        again = wrap_put(second, parent) if parent else []
        return [*steps, Atomic("pickup", obj), *place, Atomic("pickup", second), *again]
    if t == "pick_heat_then_place_in_recep":
        return [*steps, Atomic("pickup", obj), *wrap_put(obj, "Microwave"), Atomic("toggle_on", "Microwave"),
                Atomic("toggle_off", "Microwave"), Atomic("open", "Microwave"), Atomic("pickup", obj),
                Atomic("close", "Microwave"), *place]
    if t == "pick_cool_then_place_in_recep":
        return [*steps, Atomic("pickup", obj), *wrap_put(obj, "Fridge"), Atomic("open", "Fridge"),
                Atomic("pickup", obj), Atomic("close", "Fridge"), *place]
    if t == "pick_clean_then_place_in_recep":
        return [*steps, Atomic("pickup", obj), Atomic("put", obj, "SinkBasin"), Atomic("toggle_on", "Faucet"),
                Atomic("toggle_off", "Faucet"), Atomic("pickup", obj), *place]
    return [*steps, Atomic("pickup", obj), *place]


class FilmPlanner:
    """FILM's template planner as a :class:`~eif_agent.models.base.Planner`; stateless per call."""

    def __init__(self, *, embedder: Any | None = None, use_embeddings: bool = True) -> None:
        self.embedder = embedder
        self.use_embeddings = use_embeddings
        self._plans: dict[str, tuple[FilmArgs, list[Atomic]]] = {}

    def arguments(self, instruction: str) -> FilmArgs:
        return self._plan(instruction)[0]

    def plan(self, instruction: str) -> list[Atomic]:
        return self._plan(instruction)[1]

    def _plan(self, instruction: str) -> tuple[FilmArgs, list[Atomic]]:
        if instruction not in self._plans:
            goal = parse_instruction(instruction, embedder=self.embedder, use_embeddings=self.use_embeddings)
            args = predict_args(goal)
            self._plans[instruction] = (args, film_template(args))
        return self._plans[instruction]

    def next_step(self, instruction: str, done_steps: Sequence[PlanStep], map_view: MapView) -> PlanStep:
        """Step ``len(done_steps) + 1`` of the template, grounded in the map (common.ground_step)."""
        return ground_step(self.plan(instruction), len(done_steps), done_steps, map_view)


# ----------------------------------------------------------------------------- controller
class FilmController(AtomicController):
    """Our controller's walking and interaction with FILM's search policy (see module docstring)."""

    def __init__(self, *, prior: FilmPrior | None = None, open_to_search: bool = True,
                 distance_weight: float = DISTANCE_WEIGHT, **kwargs: Any) -> None:
        super().__init__(distance_weight=distance_weight, use_embeddings=False, **kwargs)
        self.prior = prior or FilmPrior.load()
        self.open_to_search = open_to_search
        self._looked: set[str] = set()

    def reset(self) -> None:
        super().reset()
        self._looked = set()

    def _openable_closed(self, o: KnownObjectView, view: MapView) -> bool:
        return o.is_open is False and o.handle not in view.searched

    def _search(self, target: str, alternatives: Sequence[str], frontiers: Sequence[Any], view: MapView,
                exclude: Sequence[str] = ()) -> Action:
        """FILM's search goal for a class not on the map (module docstring, steps 1-3).

        ``exclude`` is unused: FILM's search has no re-walk of given-up handles (ours' last resort)."""
        targets = [c for c in (target, *alternatives) if c]
        strong: list[tuple[float, KnownObjectView]] = []  # P(support) >= MIN_SUPPORT_P
        weak: list[tuple[float, KnownObjectView]] = []
        for o in view.known_objects:
            p = max(self.prior.support_p(t, o.object_type) for t in targets)
            if p <= 0 or o.handle in self._looked or self._given_up(("navigate", o.handle), ("open", o.handle)):
                continue
            if self._openable_closed(o, view) and not self.open_to_search:
                continue
            if o.is_open is not None and not self._openable_closed(o, view):
                continue  # an open (or opened once) container: its inside is already on the map
            (strong if p >= MIN_SUPPORT_P else weak).append((p - self.distance_weight * o.distance_m, o))
        go = self._look_at(strong, target, view)
        if go is not None:
            return go
        scored = self._frontier_goals(targets, view)
        if scored:
            best = max(scored, key=lambda i: (scored[i], -i))
            return Action(kind="explore", frontier_id=best,
                          reason=f"{target} is not on the map; FILM's prior favours frontier {best} ({scored[best]:.2f})")
        go = self._look_at(weak, target, view)
        if go is not None:
            return go
        return Action(kind="done", reason=f"no {target} on the map and FILM's search has nowhere left to look")

    def _look_at(self, scored: list[tuple[float, KnownObjectView]], target: str, view: MapView) -> Action | None:
        """Walk to (or open) the best receptacle not looked at yet; one already in reach was looked at."""
        for _, o in sorted(scored, key=lambda so: (-so[0], so[1].handle)):
            why = f"{target} is not on the map; {self.prior.support_p(target, o.object_type):.0%} of them " \
                  f"are found at a {o.object_type}"
            if self._openable_closed(o, view):
                if view.reachable(o.handle, self.reach_m):
                    self._searching[o.handle] = (target,)  # closed again if it holds none (ours' rule)
                    return Action(kind="open", target=o.handle, reason=why + ": look inside")
                return Action(kind="navigate", target=o.handle, reason=why + ": walk to it")
            self._looked.add(o.handle)  # looked at on arrival (or now: in reach, and still no target mapped)
            if not view.reachable(o.handle, self.reach_m):
                return Action(kind="navigate", target=o.handle, reason=why + ": walk there and look")
        return None

    def _frontier_goals(self, targets: Sequence[str], view: MapView) -> dict[int, float]:
        """Frontier id → region score less distance (module docstring, step 2)."""
        h = CONTEXT_HALF_WINDOW_M
        out = {}
        for f in view.frontiers:
            if self._given_up(("explore", f.id)) or f.kind == "surface":  # FILM's search knows floor frontiers only
                continue
            cx, cz = f.centroid_xz
            ctx = [o.object_type for o in view.known_objects if abs(o.x - cx) <= h and abs(o.z - cz) <= h]
            out[f.id] = self.prior.region_score(targets, ctx) - self.distance_weight * f.distance_m
        return out
