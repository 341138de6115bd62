"""The offline low-level controller: a plan step → one action, from the map view alone.

The paper's controller (paper-code-spec §4.3) answers "<step> and where to
go?" with a frontier letter, or with "I will <Action> the <Target> so I need
stay there". This backend decides the same thing by rule:

- **Target on the map**: walk to it (``navigate``) until it is in reach
  (``MapView.reachable``: the caller's ``in_reach``, else
  :data:`~eif_agent.models.base.DEFAULT_REACH_M`), then interact. A step
  that is several simulator actions is a small sub-plan walked one action
  per call (ALFRED's expansions, thor-alfred-spec §1.4): heat = open the
  Microwave, put, close, toggle on, toggle off, open, pick up, close; cool =
  open the Fridge, put, close, open, pick up, close; clean = put in the
  SinkBasin, faucet on, faucet off, pick up; a put into an openable
  receptacle opens it first and closes it after (as ALFRED's expert does:
  a fridge chills what it holds only once closed). A target seen inside a
  receptacle that is closed now (the plate in the microwave just used to
  heat) is reached by opening that receptacle first.
- **Target not on the map**: first look inside a seen, never-opened
  receptacle that *can* hold it and is at hand (within
  :data:`NEARBY_OPEN_M`: a pot left in the fridge beside the cabinets being
  searched), then in the nearest one that usually keeps that kind of thing
  (catalog ``receives`` ∩ :data:`~eif_agent.models.commonsense.STORAGE`: an
  Egg in the Fridge, a Fork in a Drawer), else explore the frontier with the best
  ``relevance − DISTANCE_WEIGHT · distance_m``, where relevance is the
  cosine between the frontier's mean map token and the target's text
  embedding in context (:meth:`OfflineController.query_vectors`; the map's
  features come from the same encoder, so the space is shared). With no
  frontier left, any seen unopened receptacle that *can* hold it is opened
  (a cup left in the microwave), then a seen closed door (rooms behind a
  closed door show no frontier), then a bounded re-walk to instances given
  up on, then the *surface frontiers* (spots to look at a counter or table
  top the map never saw, mapping/surfaces.py), then a lidless deep
  container that can hold it is looked into from above (a soap bar in a
  garbage can: "open" on one is that look, tools/session.py). With nothing
  left to open or explore it says ``done`` with the reason.

Progress through a sub-plan is the only state: the controller advances when
the caller reports (``MapView.last_action_success``) that the action it
asked for succeeded, retries it when it failed, and moves past a failed
open/close/toggle after :data:`STATE_RETRIES` tries (the receptacle was
probably already in that state). Call :meth:`OfflineController.act` once per
executed action. It never sees simulator ground truth: only the step, the
frontiers and the :class:`~eif_agent.models.base.MapView`.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from eif_agent.envs.house.catalog import default_catalog
from eif_agent.models.base import (
    DEFAULT_REACH_M,
    Action,
    KnownObjectView,
    MapView,
    PlanStep,
    handle_class,
    is_handle,
)
from eif_agent.models.embeddings import class_vectors, default_embedder, mean_token
from eif_agent.models.grounding import may_keep, type_of

#: Relevance (cosine) traded for one metre of extra walking when choosing a frontier.
DISTANCE_WEIGHT = 0.03
#: Failed open/close/toggle attempts after which the sub-plan moves on.
STATE_RETRIES = 2
#: Failed walks to (or openings of) a search candidate, or walks to a frontier, after which the
#: search stops proposing it: the map offers no pose to reach it, so asking again only loops.
FAIL_LIMIT = 2
#: A seen, unopened receptacle that *can* hold the target (not only one that usually does) is opened
#: first when it is this near (m, to its footprint): looking costs a few actions from here, and a pot
#: left in the fridge was otherwise checked only once the whole house was explored.
NEARBY_OPEN_M = 1.5
#: Rounds of walks to a given-up instance once the search has nothing else left (see ``_rewalk``):
#: each failed walk steers the next pose away from where it did not show, so a few rounds can reach it.
REWALK_LIMIT = 3
#: Surface frontiers (furniture tops never seen from close by) looked at per searched class, best first.
#: Few, because they come after everything else: a thing that is not in the house at all would
#: otherwise send the agent round every counter (15 walks, 490 actions, for an absent plate in
#: val_abstract_large_s3:13), and a planner that re-plans only when the search gives up would get
#: its turn too late.
SURFACE_LOOK_LIMIT = 3
#: Open drawers or doors of the agent's own whose centre lies this near (m) an open-topped box about to be
#: looked into are closed first: on the same dresser they stand where the poses that see in over its rim are.
BESIDE_BOX_M = 1.0
_STATE_ACTIONS = frozenset({"open", "close", "toggle_on", "toggle_off"})

SubAction = tuple[str, str | None]


@dataclass(frozen=True)
class OnArrival:
    """What a walk was made for: ``kind`` (close a door in the way, open a search candidate) on ``handle``
    right after the walk arrives, whatever the search would choose next. ``wanted`` and ``step_key`` are
    the classes a search open looks for and the step it belongs to."""

    kind: str
    handle: str
    wanted: tuple[str, ...] = ()
    step_key: Any = None


def subplan(step: PlanStep, view: MapView, used: Mapping[str, str] | None = None) -> list[SubAction]:
    """The simulator-level actions of one step, as (kind, target handle or class).

    ``used`` maps a planned handle to the instance used instead this step (a
    full sink basin given up for another): a clean's faucet is the one by the
    basin the object went into, whichever the plan named.
    """
    t, r = step.target, step.receptacle
    if step.action == "heat":
        return [("open", r), ("put", r), ("close", r), ("toggle_on", r), ("toggle_off", r), ("open", r),
                ("pickup", t), ("close", r)]
    if step.action == "cool":
        return [("open", r), ("put", r), ("close", r), ("open", r), ("pickup", t), ("close", r)]
    if step.action == "clean":
        faucet = _faucet_near((used or {}).get(r or "", r), view)
        taps = [("toggle_on", faucet), ("toggle_off", faucet)] if faucet else []
        return [("put", r), *taps, ("pickup", t)]
    if step.action == "put":
        # ALFRED's expert closes what it put something into; a fridge chills only once it is closed
        return [("open", r), ("put", r), ("close", r)] if r and _openable(type_of(r, view)) else [("put", r)]
    return [(step.action, t)]


def _openable(object_type: str) -> bool:
    """Whether the catalog says this class opens (a put into it is wrapped in open and close)."""
    cat = default_catalog()
    return object_type in cat and cat.get(object_type).openable


def _closable(obj: KnownObjectView | None) -> bool:
    """Whether closing ``obj`` can free the way: an openable that is not a door (it leads on) and does
    not open on top (a box's flaps block nothing)."""
    cat = default_catalog()
    if obj is None or obj.object_type not in cat or obj.object_type == "Doorway":
        return False
    spec = cat.get(obj.object_type)
    return spec.openable and not spec.opens_on_top


def _faucet_near(basin: str | None, view: MapView) -> str | None:
    """The known Faucet nearest the basin: the water that cleans it (none seen: the put alone counts, §2.3)."""
    taps = view.of_type("Faucet")
    b = view.get(basin)
    if not taps:
        return None
    if b is None:
        return taps[0].handle
    return min(taps, key=lambda f: ((f.x - b.x) ** 2 + (f.z - b.z) ** 2, f.handle)).handle


class OfflineController:
    """Rule-based :class:`~eif_agent.models.base.Controller` (see module docstring). Deterministic."""

    def __init__(self, *, embedder: Any | None = None, reach_m: float = DEFAULT_REACH_M,
                 distance_weight: float = DISTANCE_WEIGHT, use_embeddings: bool = True,
                 surface_looks: int = SURFACE_LOOK_LIMIT) -> None:
        self.embedder = embedder
        self.surface_looks = surface_looks  # surface frontiers looked at per searched class (0: none)
        self.reach_m = reach_m
        self.distance_weight = distance_weight
        self.use_embeddings = use_embeddings
        self._key: tuple[Any, ...] | None = None
        self._index = 0
        self._pending: int | None = None
        self._failures = 0
        self._queries: dict[str, np.ndarray] = {}
        self._last: tuple[str, Any] | None = None
        self._failed: dict[tuple[str, Any], int] = {}
        self._swapped: dict[str, str] = {}  # sub-plan handle -> the instance used instead, this step
        self._open: dict[str, bool] = {}  # handle -> open, from this controller's own opens and closes
        self._refaced: set[tuple[str, Any]] = set()  # failed interactions already retried after re-facing
        self._rewalked: Counter[str] = Counter()  # handle -> rounds of walks tried again after the search ran dry
        self._surface_looks: dict[str, set[int]] = {}  # searched class -> surface frontier ids walked to
        self._searching: dict[str, tuple[str, ...]] = {}  # handle opened to search -> the classes looked for
        self._clear_walks: set[str] = set()  # open doors in the way walked to, to close them (one walk each)
        self._on_arrival: OnArrival | None = None  # what the last walk was made for, done once it arrives

    def reset(self) -> None:
        """Forget sub-plan progress and failed search moves (a new episode)."""
        self._key, self._index, self._pending, self._failures = None, 0, None, 0
        self._last, self._failed, self._open, self._refaced = None, {}, {}, set()
        self._rewalked = Counter()
        self._surface_looks = {}
        self._swapped = {}
        self._searching = {}
        self._clear_walks, self._on_arrival = set(), None

    # --------------------------------------------------------------- main
    def act(self, step: PlanStep, frontiers: Sequence[Any], map_view: MapView) -> Action:
        """One action for ``step`` (see module docstring)."""
        if map_view.last_action_success is False and self._last is not None:
            self._failed[self._last] = self._failed.get(self._last, 0) + 1
        elif self._last is not None and self._last[0] in ("open", "close"):
            self._open[str(self._last[1])] = self._last[0] == "open"  # what this controller itself did
        elif map_view.last_action_success is True and self._last is not None and self._last[0] == "navigate":
            # a walk that arrived proves the handle reachable: earlier failed walks no longer count against
            # it (val_long_large_s3:9: two walks to the egg in the bin failed, the third arrived, and the
            # given-up egg was then searched for elsewhere for 800 actions)
            self._failed.pop(self._last, None)
        action = self._decide(step, frontiers, map_view)
        self._last = (action.kind, action.frontier_id if action.kind == "explore" else action.target)
        return action

    def unusable(self) -> list[str]:
        """Handles this controller stopped trying (failed :data:`FAIL_LIMIT` times to reach, open or put on).

        Feed them back as ``MapView.unusable`` so the planner grounds the role
        in another instance, or substitutes (a full Dresser → a SideTable).
        """
        out = {t for (k, t), n in self._failed.items() if n >= FAIL_LIMIT and k in ("navigate", "put", "open")}
        return sorted(t for t in out if isinstance(t, str))

    def _given_up(self, *keys: tuple[str, Any]) -> bool:
        """Whether these (kind, target) actions failed :data:`FAIL_LIMIT` times: a search stops trying them."""
        return sum(self._failed.get(k, 0) for k in keys) >= FAIL_LIMIT

    def _decide(self, step: PlanStep, frontiers: Sequence[Any], map_view: MapView) -> Action:
        if step.done or step.action == "done":
            return Action(kind="done", reason="the plan is complete", completes_step=True)
        if step.action in ("navigate", "pickup") and step.target and step.target == map_view.held:
            # e.g. a chat's second instruction about the object already in hand
            return Action(kind="done", reason=f"already holding {step.target}", completes_step=True)
        last = self._last
        failed_search = self._searching.get(str(last[1])) if last is not None and last[0] == "open" \
            and map_view.last_action_success is False else None
        self._advance(step, map_view)
        close = self._close_after_search(last, map_view) or self._close_on_arrival(last, map_view)
        if close is not None:
            return close
        retry = self._open_on_arrival(last, map_view)
        if retry is not None:
            return retry
        if map_view.last_action_success is False and last is not None and last not in self._refaced \
                and last[0] not in ("navigate", "explore", "done") and map_view.get(last[1]) is not None:
            # an interaction failed within reach: the object may be out of the frame, so walk to its
            # interaction pose (which faces it) and try once more, rather than retrying blind
            self._refaced.add(last)
            if failed_search is not None:
                self._on_arrival = OnArrival("open", str(last[1]), failed_search, self._key)
            return Action(kind="navigate", target=str(last[1]), reason=f"{last[0]} {last[1]} failed: face it first")
        plan = subplan(step, map_view, self._swapped)
        while self._index < len(plan) - 1 and self._satisfied(plan[self._index], map_view):
            self._index += 1
        if self._index >= len(plan):
            self._index = len(plan) - 1  # the caller keeps asking: repeat the last action
        kind, planned = plan[self._index]
        # a receptacle given up on earlier in this step (a full cabinet) stays replaced by the one used,
        # unless that one is given up on too (then the usual choice of another instance applies)
        swap = self._swapped.get(planned) if planned is not None else None
        target = swap if swap is not None and not self._given_up(("put", swap), ("navigate", swap)) else planned
        final = self._index == len(plan) - 1
        obj = self._resolve(target, map_view, step)
        if obj is None:
            holder = self._resolve(step.receptacle, map_view, step)
            if is_handle(target) and holder is not None and kind != "navigate":
                # the object sits in the appliance, out of the map's sight: act where it was put
                if not map_view.reachable(holder.handle, self.reach_m):
                    return Action(kind="navigate", target=holder.handle, reason=f"walk back to {holder.handle}")
                return self._interact(kind, str(target), final, step, map_view)
            return self._search(handle_class(target or ""), step.alternatives, frontiers, map_view, exclude=step.exclude)
        shut = self._shut_in(obj, map_view)
        if shut is not None and kind in ("navigate", "pickup", "put", "slice", "toggle_on", "toggle_off"):
            # seen inside a receptacle that is closed now (the plate in the microwave just used to heat):
            # no pose shows it through the door, so open that first
            return self._look_in(shut, f"{obj.handle} is inside {shut.handle}, which is closed", map_view)
        if kind == "put" and self._given_up(("put", obj.handle)):  # "no valid positions": it is full
            others = [o for o in self._matches(target, map_view, step)
                      if o.handle != obj.handle and not self._given_up(("put", o.handle))]
            obj = self._swap(planned, others[0]) if others else obj
        if self._given_up(("navigate", obj.handle)) and not map_view.reachable(obj.handle, self.reach_m):
            others = [o for o in self._matches(target, map_view, step)
                      if o.handle != obj.handle and not self._given_up(("navigate", o.handle))]
            if others:
                obj = self._swap(planned, others[0])  # another instance of the class may be reachable
            else:
                explore = self._explore(handle_class(obj.handle), step.alternatives, frontiers, map_view,
                                        why=f"no pose reaches {obj.handle} yet")
                if explore is not None:
                    self._failed.pop(("navigate", obj.handle), None)  # look from elsewhere, then try again
                    return explore
                # nowhere left to look from: what is left to open, then a bounded re-walk, then done
                return self._search(handle_class(obj.handle), step.alternatives, frontiers, map_view,
                                    exclude=step.exclude)
        if kind != "navigate" and self._failed.get((kind, obj.handle), 0) > FAIL_LIMIT:
            # the same interaction keeps failing and no other instance is known: hand back to the planner,
            # which grounds around the unusable object or gives up, instead of burning the failure budget
            return Action(kind="done", completes_step=False,
                          reason=f"{kind} {obj.handle} failed {self._failed[(kind, obj.handle)]} times")
        if kind == "navigate":
            done = map_view.reachable(obj.handle, self.reach_m)
            return Action(kind="navigate", target=obj.handle, completes_step=True,
                          reason=f"{obj.handle} is on the map" + (" and already within reach" if done else ""))
        # just walked there and arrived: the pose search's reach is the word (a sliver of a niched
        # microwave is seen from 1.47 m, past our margin); asking again would walk nowhere forever
        arrived = last == ("navigate", obj.handle) and map_view.last_action_success is True
        if not arrived and not map_view.reachable(obj.handle, self.reach_m):
            return Action(kind="navigate", target=obj.handle, reason=f"walk within reach of {obj.handle} to {kind}")
        if self._unopened(kind, obj, plan, map_view):
            # the sub-plan's open went to another instance (a full cabinet, given up on) or to the
            # binding before a re-plan: this one was never opened, and a put into it would fail
            return Action(kind="open", target=obj.handle, reason=f"open {obj.handle} first, to {kind} there")
        return self._interact(kind, obj.handle, final, step, map_view)

    def _swap(self, planned: str | None, obj: KnownObjectView) -> KnownObjectView:
        """Use ``obj`` for the sub-plan handle ``planned`` for the rest of this step (open, put, close).

        Only a handle is pinned: a class ("SideTable", after a re-plan) already resolves to the
        nearest usable instance each time, and pinning it kept a side table that had filled up too
        (short_large_40:20 at 4dd9e15).
        """
        if planned is not None and is_handle(planned):
            self._swapped[planned] = obj.handle
        return obj

    def _unopened(self, kind: str, obj: KnownObjectView, plan: list[SubAction], view: MapView) -> bool:
        """Whether ``obj`` must be opened before this ``put``: the sub-plan opens its receptacle first,
        yet this instance is not open by the agent's bookkeeping. Tried at most :data:`STATE_RETRIES`
        times, like the sub-plan's own open (a failed open is re-faced and tried again; after that the
        put goes ahead: the receptacle was probably open already)."""
        if kind != "put" or not any(k == "open" for k, _ in plan[:self._index]):
            return False
        return _openable(obj.object_type) and self._failed.get(("open", obj.handle), 0) < STATE_RETRIES \
            and not self._satisfied(("open", obj.handle), view)

    def _shut_in(self, obj: KnownObjectView, view: MapView) -> KnownObjectView | None:
        """The receptacle ``obj`` was seen inside, if it is closed now and can still be opened."""
        rec = view.get(obj.receptacle) if obj.receptacle else None
        if rec is None or self._given_up(("open", rec.handle), ("navigate", rec.handle)):
            return None
        is_open = self._open.get(rec.handle, rec.is_open)
        return rec if is_open is False else None

    def _interact(self, kind: str, target: str, final: bool, step: PlanStep, view: MapView) -> Action:
        self._pending = self._index
        what = f" ({step.action} {step.target}, {self._index + 1}/{len(subplan(step, view, self._swapped))})" \
            if step.action in ("heat", "cool", "clean", "put") else ""
        return Action(kind=kind, target=target, completes_step=final,  # type: ignore[arg-type]
                      reason=f"{target} is within reach{what}")

    def _advance(self, step: PlanStep, view: MapView) -> None:
        """Move along the sub-plan according to the last action's reported result."""
        # the class, not the handle: a step's target turns from "Egg" into "Egg_1" once the egg is seen
        key = (step.index, step.action, handle_class(step.target or ""), handle_class(step.receptacle or ""))
        if key != self._key:
            self._key, self._index, self._pending, self._failures = key, 0, None, 0
            self._swapped = {}
            return
        if self._pending is None:
            return
        plan = subplan(step, view, self._swapped)
        kind = plan[min(self._pending, len(plan) - 1)][0]
        if view.last_action_success is False:
            self._failures += 1
            if kind in _STATE_ACTIONS and self._failures >= STATE_RETRIES:
                self._index, self._failures = self._pending + 1, 0
        else:
            self._index, self._failures = self._pending + 1, 0
        self._pending = None

    # ---------------------------------------------------------- grounding
    def _satisfied(self, sub: SubAction, view: MapView) -> bool:
        """A sub-action the agent's own bookkeeping says is already done: skip it.

        Open and already open, close and already closed (what this controller
        opened or closed itself first: a caller's ``opened`` may be the map's
        sticky ever-opened set); put with empty hands (it was put); pick up
        what is already held. Not toggles: a toggle leaves no trace the agent
        can check (the microwave is off both before toggle_on and after
        toggle_off).
        """
        kind, target = sub
        if kind in ("open", "close") and target in self._open:
            return self._open[target] == (kind == "open")
        if kind == "open":
            obj = view.get(target)
            return target in view.opened or (obj is not None and obj.is_open is True)
        if kind == "put":
            return view.held is None
        if kind == "pickup":
            return view.held is not None and target is not None and (
                view.held == target or handle_class(view.held) == handle_class(target))
        return False

    def _resolve(self, target: str | None, view: MapView, step: PlanStep) -> KnownObjectView | None:
        """The known object a step value names: the handle itself, else the nearest of the class."""
        found = self._matches(target, view, step)
        return found[0] if found else None

    @staticmethod
    def _matches(target: str | None, view: MapView, step: PlanStep) -> list[KnownObjectView]:
        """Known objects a step value may mean, best first: the handle, then its class (and the step's
        alternatives, for the step's own target), nearest first; never a handle the step excludes."""
        if target is None:
            return []
        exact = [o for o in (view.get(target),) if o is not None and o.handle not in step.exclude]
        classes = (handle_class(target), *step.alternatives) if target == step.target else (handle_class(target),)
        skip = [*view.unusable, *step.exclude]
        rest = [o for c in classes for o in view.of_type(c, skip) if o.handle != target]
        return exact + rest

    def _embedder(self) -> Any | None:
        return (self.embedder or default_embedder()) if self.use_embeddings else None

    # ------------------------------------------------------------- search
    def hidden_in(self, target: str, alternatives: Sequence[str], view: MapView,
                  usual: bool = True, lidless: bool = False) -> KnownObjectView | None:
        """The nearest seen, never-opened receptacle that usually keeps ``target`` (see module docstring).

        ``usual=False`` drops the :data:`~eif_agent.models.commonsense.STORAGE` prior and keeps only the
        catalog's ``receives``: the last places to look before giving up (a
        cup left in the microwave). ``lidless`` lets in the deep containers
        with no lid (a garbage can: ``ObjectSpec.deep_open_top``), looked into
        from above. Only the very last look wants them: the look walks to a
        pose over the rim (30 to 100 actions), and nothing is *kept* there.
        As an at-hand look they came before the box the CD was in, and the
        walk left the drawers beside that box out of reach (long_large_40:7);
        before the furniture tops, the walk moved the agent away from the top
        the potato lay on, and the three top looks went elsewhere
        (short_dev 106, lost, then won back with the cans after the tops).
        """
        wanted = [c for c in (target, *alternatives) if c]
        cat = default_catalog()
        best = []
        for o in view.known_objects:
            if o.handle in view.searched or o.handle in view.opened or not may_keep(o.object_type, wanted, usual):
                continue
            if not lidless and cat.get(o.object_type).deep_open_top:
                continue
            if self._given_up(("navigate", o.handle), ("open", o.handle)):
                continue  # no pose reaches it, or it will not open: look elsewhere
            best.append(o)
        return min(best, key=lambda o: (o.distance_m, o.handle)) if best else None

    def query_vectors(self, classes: Sequence[str]) -> np.ndarray:
        """(n, D) search queries: each class *in context* — its embedding plus the mean embedding of the
        receptacles the catalog lets it rest in (ALFRED's table), normalised.

        Why context: a frontier's tokens describe what lies near it (a fridge, a
        counter), rarely the target itself (that would already be on the map).
        With MiniLM, "egg" alone is nearer a bed-pillow-dresser frontier (0.46)
        than a fridge-counter-microwave one (0.39); egg-in-context reverses it
        (0.61 vs 0.70), and likewise puts soap by the sink and a pillow by the bed.
        """
        emb = self._embedder()
        out = []
        for c in classes:
            if c not in self._queries:
                places = default_catalog().receptacles_for(c) if c in default_catalog() else []
                vecs = class_vectors(emb, [c, *places])  # one encoder call
                own, ctx = vecs[0], vecs[1:].mean(axis=0) if places else np.zeros_like(vecs[0])
                q = own + (ctx / max(float(np.linalg.norm(ctx)), 1e-8) if places else ctx)
                self._queries[c] = (q / max(float(np.linalg.norm(q)), 1e-8)).astype(np.float32)
            out.append(self._queries[c])
        return np.stack(out)

    def frontier_scores(self, classes: Sequence[str], frontiers: Sequence[Any], view: MapView) -> dict[int, float]:
        """``relevance − w · distance`` per frontier id (see module docstring).

        A frontier without tokens gets the mean relevance of those with
        tokens (or the caller's ``FrontierView.relevance``): no evidence
        either way, so only its distance should count.
        """
        views = {f.id: f for f in view.frontiers}
        emb = self._embedder()
        rel: dict[int, float] = {}
        if emb is not None and classes:
            target = self.query_vectors(classes)
            for f in frontiers:
                m = mean_token(getattr(f, "tokens", np.zeros((0, 0))))
                if m is not None and m.shape[0] == target.shape[1]:
                    rel[int(f.id)] = float((target @ m).max())
        ids = list(dict.fromkeys([*(int(f.id) for f in frontiers), *views]))
        for i in ids:
            if i not in rel and i in views and views[i].relevance is not None:
                rel[i] = float(views[i].relevance)  # type: ignore[arg-type]
        neutral = float(np.mean(list(rel.values()))) if rel else 0.0
        out = {}
        for i in ids:
            if i in views:
                dist = views[i].distance_m
            else:
                f = next(f for f in frontiers if int(f.id) == i)
                dist = float(f.distance_m) if getattr(f, "distance_m", None) is not None else 0.0
            out[i] = rel.get(i, neutral) - self.distance_weight * dist
        return out

    def _explore(self, target: str, alternatives: Sequence[str], frontiers: Sequence[Any], view: MapView,
                 why: str, kind: str = "boundary") -> Action | None:
        """Explore the best-scoring frontier of ``kind`` for the target, or None when none is left.

        ``kind="surface"``: the look spots of furniture tops never seen (mapping/surfaces.py), which
        :meth:`_search` visits only once nothing else is left.
        """
        kinds = {int(f.id): getattr(f, "kind", "boundary") for f in frontiers}
        kinds.update({f.id: f.kind for f in view.frontiers})
        scores = self.frontier_scores([c for c in (target, *alternatives) if c], frontiers, view)
        scores = {i: v for i, v in scores.items()
                  if kinds.get(i, "boundary") == kind and not self._given_up(("explore", i))}
        if not scores:
            return None
        best = max(scores, key=lambda i: (scores[i], -i))
        return Action(kind="explore", frontier_id=best, reason=f"{why}; frontier {best} scores {scores[best]:.3f}")

    def _search(self, target: str, alternatives: Sequence[str], frontiers: Sequence[Any], view: MapView,
                exclude: Sequence[str] = ()) -> Action:
        """Find an unseen target: open what can hold it at hand, else where it is usually kept, else explore;
        with nothing left, walk again to an instance whose walks were given up (see :meth:`_rewalk`), then
        look at the furniture tops never seen from close by (surface frontiers), then into the lidless
        containers that can hold it (:meth:`hidden_in` with ``lidless``)."""
        usual = self.hidden_in(target, alternatives, view)
        box = self.hidden_in(target, alternatives, view, usual=False)
        wanted = [c for c in (target, *alternatives) if c]
        if box is not None and box.distance_m <= NEARBY_OPEN_M and (usual is None or box.handle != usual.handle):
            why = f"{target} is not on the map; a {box.object_type} can hold one and it is at hand"
            return self._look_in(box, why, view, searching=wanted)
        if usual is not None:
            return self._look_in(usual, f"{target} is not on the map; a {usual.object_type} often keeps one", view,
                                 searching=wanted)
        explore = self._explore(target, alternatives, frontiers, view, why=f"{target} is not on the map")
        if explore is not None:
            return explore
        clear = self._clear_the_way(target, view)
        if clear is not None:
            return clear
        if box is not None:
            why = f"{target} is not on the map and nothing is left to explore; a {box.object_type} can hold one"
            return self._look_in(box, why, view, searching=wanted)
        doors = [o for o in view.of_type("Doorway") if o.handle not in view.opened and o.handle not in view.searched
                 and not self._given_up(("navigate", o.handle), ("open", o.handle))]
        if doors:  # a closed door hides the rest of the house: no frontier shows behind it
            why = f"{target} is not on the map and nothing is left to explore; {doors[0].handle} may lead on"
            return self._look_in(doors[0], why, view)
        rewalk = self._rewalk((target, *alternatives), view, exclude)
        if rewalk is not None:
            return rewalk
        surface = self._look_at_surface(target, alternatives, frontiers, view)
        if surface is not None:
            return surface
        can = self.hidden_in(target, alternatives, view, usual=False, lidless=True)  # only lidless ones are left
        if can is not None:
            why = f"{target} is not on the map, nothing is left to explore or open; a {can.object_type} can hold one"
            return self._look_in(can, why, view, searching=wanted)
        return Action(kind="done", reason=f"no {target} on the map, nothing left to open or explore")

    def _look_at_surface(self, target: str, alternatives: Sequence[str], frontiers: Sequence[Any],
                         view: MapView) -> Action | None:
        """Walk to the best surface frontier not walked to for this class yet, up to ``surface_looks``
        (:data:`SURFACE_LOOK_LIMIT` by default).

        Only for things that can be picked up: those lie on tops. Furniture and appliances (an armchair,
        a microwave) show from across the room, so an unseen one is not on a counter.
        """
        cat = default_catalog()
        if not any(c in cat and cat.get(c).pickupable for c in (target, *alternatives)):
            return None
        looked = self._surface_looks.setdefault(target, set())
        if len(looked) >= self.surface_looks:
            return None
        fresh = [f for f in frontiers if int(f.id) not in looked]
        views = view.model_copy(update={"frontiers": [f for f in view.frontiers if f.id not in looked]})
        act = self._explore(target, alternatives, fresh, views, kind="surface",
                            why=f"{target} is not on the map and nothing is left to explore or open; "
                                "look at a furniture top not yet seen from close by")
        if act is not None and act.frontier_id is not None:
            looked.add(act.frontier_id)
        return act

    def _rewalk(self, classes: Sequence[str], view: MapView, exclude: Sequence[str]) -> Action | None:
        """Walk again to a seen instance of ``classes`` whose walks were given up, up to
        :data:`REWALK_LIMIT` rounds per handle.

        Why: a walk that "arrived but it is not in view" is given up after
        :data:`FAIL_LIMIT` tries, and the planner then grounds around that
        handle, so the search looks for another instance, explores and opens
        what is left. By then the map has grown, and each failed walk marked
        the spots that did not show the thing (the session's blind spots), so
        the pose search picks others. A pepper shaker behind a toaster, seen
        across the kitchen, was given up with 736 actions left (short_dev 32);
        LLM-Planner*'s blind retries got there on the tenth walk. Only as the
        last resort, so it costs nothing while the search has anywhere else to
        go, and bounded, so a thing no pose shows does not eat the budget.
        """
        for c in classes:
            for o in view.of_type(c, exclude):
                key = ("navigate", o.handle)
                if self._rewalked[o.handle] >= REWALK_LIMIT or not self._given_up(key) \
                        or self._given_up(("put", o.handle), ("open", o.handle)):
                    continue
                self._rewalked[o.handle] += 1
                self._failed.pop(key, None)
                return Action(kind="navigate", target=o.handle,
                              reason=f"nothing left to search; the map has grown since the walks to {o.handle} "
                                     "were given up: try again")
        return None

    def _open_beside(self, box: KnownObjectView, view: MapView, wanted: Sequence[str]) -> KnownObjectView | None:
        """An open drawer or door beside the open-topped ``box`` that this controller opened, that holds none
        of ``wanted`` and is within reach: close it before looking into the box.

        Why: a box's inside shows only over its near rim, from close by, and on
        a dresser those poses are where its drawers stand out once opened. The
        drawers were searched first (they usually keep the small thing looked
        for), then every pose for the box lay among them: the key chain on the
        box floor never showed (val_long_large_s7:5), nor the cloth in a box on
        a dresser whose three drawers were open (long_large_40:30). A failed
        close is not re-faced, and each one is tried once. The receptacle the
        box was seen inside is never one of them: closing the cabinet a box
        stands in hides the box (val_long_large_s17:7 closed it and could not
        face the box again).
        """
        cat = default_catalog()
        if box.object_type not in cat or not cat.get(box.object_type).opens_on_top:
            return None
        near = [o for o in view.known_objects
                if self._open.get(o.handle) is True and o.handle in view.opened and _closable(o)
                and o.handle != box.receptacle and (o.x - box.x) ** 2 + (o.z - box.z) ** 2 <= BESIDE_BOX_M ** 2
                and ("close", o.handle) not in self._failed and view.reachable(o.handle, self.reach_m)
                and not any(w.receptacle == o.handle for c in wanted for w in view.of_type(c))]
        return min(near, key=lambda o: (o.distance_m, o.handle)) if near else None

    def _close_after_search(self, last: tuple[str, Any] | None, view: MapView) -> Action | None:
        """Close what was just opened to search, when it holds none of what was looked for and its
        open door stands in the way (``MapView.in_the_way``).

        Why: an open door or drawer stands out into the room, and the map marks
        it as an obstacle like any other. A dresser's three drawers left open
        closed the only way past a bed to the rest of a house
        (val_long_large_s9:34 gave up "nothing left to explore" after 78
        actions). Why only then: an open door also lets the contents show
        from across the room later (val_long_large_s7:37 found its dish sponge
        so, in a cabinet looked into from the side). A door (it leads on) and a
        box that opens on top (its flaps block nothing) stay open. A failed
        close is not re-faced: the search goes on.
        """
        if last is None or last[0] != "open" or last[1] not in self._searching:
            return None
        handle = str(last[1])
        wanted = self._searching.pop(handle)
        if view.last_action_success is False or handle not in view.in_the_way or not _closable(view.get(handle)):
            return None
        if any(o.receptacle == handle for c in wanted for o in view.of_type(c)):
            return None  # found inside: the next action takes it out
        self._refaced.add(("close", handle))
        return Action(kind="close", target=handle,
                      reason=f"no {wanted[0]} inside {handle}, and its open door is in the way: close it")

    def _clear_the_way(self, target: str, view: MapView) -> Action | None:
        """With nothing left to explore, close the nearest open receptacle whose door cuts off seen
        floor: the frontiers behind it count again.

        One walk per door (:attr:`_clear_walks`), and the close follows the
        walk at once (:meth:`_close_on_arrival`). Why: the walk itself maps
        new floor, so a frontier showed up on arrival, the search explored
        it, ran dry again and walked back to the same far drawer: 250 actions
        for one close (LLM-Planner on val_long_large_s3:9).
        """
        blocking = [o for o in (view.get(h) for h in view.in_the_way)
                    if o is not None and _closable(o) and not self._given_up(("close", o.handle), ("navigate", o.handle))]
        at_hand = [o for o in blocking if view.reachable(o.handle, self.reach_m)]
        walkable = [o for o in blocking if o.handle not in self._clear_walks]
        if not at_hand and not walkable:
            return None
        o = min(at_hand or walkable, key=lambda b: (b.distance_m, b.handle))
        why = f"{target} is not on the map and nothing is left to explore; the open {o.handle} is in the way"
        if at_hand:
            return Action(kind="close", target=o.handle, reason=why + ": close it")
        self._clear_walks.add(o.handle)
        self._on_arrival = OnArrival("close", o.handle)
        return Action(kind="navigate", target=o.handle, reason=why + "; walk to it first")

    def _arrived_for(self, kind: str, last: tuple[str, Any] | None, view: MapView) -> OnArrival | None:
        """The :class:`OnArrival` of ``kind`` if the last action was its walk and it arrived; it is used
        up either way (it is for the action right after that walk only)."""
        due = self._on_arrival
        if due is None or due.kind != kind:
            return None
        self._on_arrival = None
        arrived = last == ("navigate", due.handle) and view.last_action_success is True
        return due if arrived else None

    def _close_on_arrival(self, last: tuple[str, Any] | None, view: MapView) -> Action | None:
        """Close the open door the last walk went to for :meth:`_clear_the_way`, whatever the search
        would do next: the walk was made for that close."""
        due = self._arrived_for("close", last, view)
        if due is None or due.handle not in view.in_the_way:
            return None
        o = view.get(due.handle)
        if o is None or not _closable(o) or self._given_up(("close", o.handle)):
            return None
        return Action(kind="close", target=o.handle, reason=f"walked to {o.handle}: its open door is in the way, close it")

    def _open_on_arrival(self, last: tuple[str, Any] | None, view: MapView) -> Action | None:
        """Open the receptacle a search's failed open walked to face (see :meth:`_decide`), once there.

        Why: the search picks what to open by distance, and the walk to face
        one moves the agent nearer another. Two cabinets side by side then
        took turns: each open failed facing away, each walk to face one chose
        the other, and after two failures each the cabinet that held the mug
        was given up unopened (val_long_large_s17:5, which then spent its
        budget searching the house).
        """
        due = self._arrived_for("open", last, view)
        if due is None or due.step_key != self._key:
            return None
        handle, wanted = due.handle, due.wanted
        if handle in view.opened or handle in view.searched or view.get(handle) is None:
            return None
        self._searching[handle] = wanted
        return Action(kind="open", target=handle, reason=f"facing {handle} now: open it to look for {wanted[0]}")

    def _look_in(self, box: KnownObjectView, why: str, view: MapView,
                 searching: Sequence[str] = ()) -> Action:
        """Open ``box`` if it is in reach or the walk to it just arrived, else walk to it first.

        ``searching`` names the classes looked for when the open is a search: the
        box is closed again if it holds none of them (:meth:`_close_after_search`).

        Why "just arrived": the pose search's reach is the word, as for any
        interaction. A doorway's footprint can stay past our reach margin from
        its best pose, and asking to walk again "arrived" at once, forever
        (300 zero-step decisions on short_dev 30 until the call limit).
        """
        arrived = self._last == ("navigate", box.handle) and view.last_action_success is True
        if arrived or view.reachable(box.handle, self.reach_m):
            beside = self._open_beside(box, view, searching)
            if beside is not None:
                self._refaced.add(("close", beside.handle))
                return Action(kind="close", target=beside.handle,
                              reason=f"{beside.handle} stands open beside {box.handle}, which opens on top: close it first")
            if searching:
                self._searching[box.handle] = tuple(searching)
            return Action(kind="open", target=box.handle, reason=why)
        return Action(kind="navigate", target=box.handle, reason=why + "; walk to it first")
