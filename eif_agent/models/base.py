"""What planners and controllers exchange: plan steps, actions and the map view they may read.

The paper splits the agent in two (paper-code-spec §4): a high-level planner
that writes the next step ("Step 2. Pick up the Tomato") from the instruction,
the steps already done and the list of objects on the map, and a low-level
controller that turns a step into where to go or what to do. Every backend
(the offline default here, a chat model, the map-token LLaVA) speaks these
pydantic models, so a graph can swap one for another and a trace can store
every value as JSON.

Why a :class:`MapView` and not the :class:`~eif_agent.mapping.semantic_map.SemanticMap`:
a model must only know what the agent has seen. The view is built by
:meth:`MapView.from_map` from the agent's own map and bookkeeping (what it
holds, what it opened), never from the simulator's ground truth, and it is
small enough to print in a prompt or a trace.

Why :class:`Action` kinds equal the toolkit's tool names: a graph maps an
action to a tool call one to one (``explore`` ↔ ``navigate_to_frontier``,
``navigate`` ↔ ``navigate_to_object``, the rest by name), with no
translation table to drift.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from typing import Any, Literal, Protocol, runtime_checkable

from pydantic import BaseModel, ConfigDict, Field

from eif_agent.envs.base import Pose
from eif_agent.errors import EifError, ErrorCode
from eif_agent.mapping.objects import OPENABLE_RECEPTACLES

StepAction = Literal[
    "navigate", "pickup", "put", "open", "close", "toggle_on", "toggle_off",
    "slice", "heat", "cool", "clean", "done",
]
ActionKind = Literal[
    "explore", "navigate", "pickup", "put", "open", "close", "toggle_on", "toggle_off", "slice", "done",
]

#: Metres from the agent to an object's seen footprint within which it counts as in reach when the
#: caller does not say (``MapView.in_reach is None``): the simulator's 1.5 m less the 0.1 m margin
#: the pose search keeps (mapping/poses.py).
DEFAULT_REACH_M = 1.4
_HANDLE = re.compile(r"^[A-Za-z][A-Za-z0-9]*_\d+$")


def is_handle(value: str | None) -> bool:
    """Whether a step value is a known-object handle (``Apple_1``) rather than a class (``Apple``)."""
    return bool(value) and _HANDLE.match(value or "") is not None


def handle_class(value: str) -> str:
    """The class part of a handle (``Apple_1`` → ``Apple``); a class is returned unchanged."""
    return value.rsplit("_", 1)[0] if is_handle(value) else value


class ModelOutputError(EifError, ValueError):
    """A model's output could not be parsed into a :class:`PlanStep` or :class:`Action`.

    The contract (ARCHITECTURE.md) is: retry, then report — never execute a
    guess. The offline backends never raise it; model-backed ones do.
    """

    code = ErrorCode.INVALID_ARGUMENT

    def __init__(self, message: str, *, raw: str = "", hint: str | None = None) -> None:
        self.raw = raw
        super().__init__(message, hint=hint or "see docs/models.md#model-output-errors; the raw output is in .raw")


class Substitution(BaseModel):
    """A stand-in chosen because the instructed object is known to be absent (the paper's main claim)."""

    model_config = ConfigDict(frozen=True)

    wanted: str  # the class the instruction named
    used: str  # the handle (or class) used instead
    used_type: str
    reason: str  # "equivalence table: ..." or "embedding similarity 0.62 to Cup"
    why: Literal["absent", "infeasible", "unusable"] = "absent"
    """not found after exploring / cannot take the object / every instance seen failed (full, unreachable)"""


class PlanStep(BaseModel):
    """One high-level step: the text a planner writes plus its structured parse.

    ``target`` is a known-object handle (``Potato_1``) once the object is on
    the map, else its class (``Potato``): the controller explores for a
    class. ``alternatives`` are other classes that would do (``table`` →
    CoffeeTable, SideTable), so the explorer can score frontiers for any of
    them. ``receptacle`` is where ``put`` puts, and the appliance of
    ``heat``/``cool``/``clean``.
    """

    index: int = Field(ge=1)
    text: str
    action: StepAction
    target: str | None = None
    receptacle: str | None = None
    done: bool = False
    alternatives: list[str] = Field(default_factory=list)
    substitution: Substitution | None = None
    bindings: dict[str, str] = Field(default_factory=dict)
    """Goal role → handle (or class) this step grounded ("object" → "Mug_1", "parent" → "DiningTable_1"),
    so a stateless planner reads its earlier groundings back from the done steps."""
    exclude: list[str] = Field(default_factory=list)
    """Handles the step must not act on, though their class matches its target: the objects other units
    of the goal use. The first of "two candles", already on the coffee table, is not the second one; with
    only a class to go on, the controller would otherwise fetch it back (the nearest candle)."""


class Action(BaseModel):
    """One controller decision; ``kind`` is the toolkit tool to call (see module docstring).

    ``target`` is an object handle (or class, for ``navigate`` when only the
    class is known); ``frontier_id`` is set for ``explore``. ``completes_step``
    says that, if this action succeeds, the current plan step is finished,
    which is what a graph's check node needs.
    """

    kind: ActionKind
    target: str | None = None
    frontier_id: int | None = None
    reason: str = ""
    completes_step: bool = False


class KnownObjectView(BaseModel):
    """One object on the agent's map, as a model may see it."""

    model_config = ConfigDict(frozen=True)

    handle: str
    object_type: str
    x: float
    z: float
    distance_m: float  # agent to the nearest point of the seen footprint
    inside_opened_receptacle: bool = False
    receptacle: str | None = None  # handle of the opened receptacle it was seen inside
    is_open: bool | None = None  # None: not openable


class FrontierView(BaseModel):
    """One frontier without its tokens (those stay in the mapping layer's ``Frontier``)."""

    model_config = ConfigDict(frozen=True)

    id: int
    label: str
    centroid_xz: tuple[float, float]
    size: int
    distance_m: float
    relevance: float | None = None
    kind: Literal["boundary", "surface"] = "boundary"
    """``surface``: a spot to look at a furniture top never seen from close by (the floor is seen)."""


class MapView(BaseModel):
    """What a planner or controller may read about the world: the agent's map and its own bookkeeping.

    ``opened`` are receptacles open now; ``searched`` those the agent has
    ever opened (their insides were seen, so looking again is pointless).
    ``in_reach`` is the caller's word on which handles the agent can
    interact with from where it stands; ``None`` means "not told", and
    :data:`DEFAULT_REACH_M` decides. ``exhausted`` tells the planner the
    house has been explored (no frontier is worth visiting), so an unseen
    class is absent and may be substituted. ``unusable`` are handles that
    failed in ways retrying will not fix (a full receptacle, no pose reaches
    it; see ``OfflineController.unusable()``): the planner grounds around them.
    ``in_the_way`` are open receptacles whose doors cut the agent off from
    floor it has seen (``AgentSession.in_the_way``): closing them frees the way.
    """

    known_objects: list[KnownObjectView] = Field(default_factory=list)
    frontiers: list[FrontierView] = Field(default_factory=list)
    held: str | None = None
    opened: list[str] = Field(default_factory=list)
    searched: list[str] = Field(default_factory=list)
    toggled_on: list[str] = Field(default_factory=list)
    agent_xz: tuple[float, float] | None = None
    step: int = 0
    in_reach: list[str] | None = None
    exhausted: bool = False
    unusable: list[str] = Field(default_factory=list)
    in_the_way: list[str] = Field(default_factory=list)
    last_action_success: bool | None = None
    text: str = ""

    # ----------------------------------------------------------- queries
    def get(self, handle: str | None) -> KnownObjectView | None:
        """The known object with this handle, or None."""
        if handle is None:
            return None
        return next((o for o in self.known_objects if o.handle == handle), None)

    def of_type(self, object_type: str, exclude: Sequence[str] = ()) -> list[KnownObjectView]:
        """Known objects of a class (case-insensitive), nearest first, handles in ``exclude`` left out."""
        want = object_type.lower()
        found = [o for o in self.known_objects if o.object_type.lower() == want and o.handle not in exclude]
        return sorted(found, key=lambda o: (o.distance_m, o.handle))

    def classes(self) -> list[str]:
        """The distinct classes on the map, in order of first appearance (the paper's "Object List")."""
        return list(dict.fromkeys(o.object_type for o in self.known_objects))

    def reachable(self, handle: str, reach_m: float = DEFAULT_REACH_M) -> bool:
        """Whether the agent can interact with ``handle`` from where it stands (see class docstring)."""
        if self.in_reach is not None:
            return handle in self.in_reach
        obj = self.get(handle)
        return obj is not None and obj.distance_m <= reach_m

    def exploration_done(self) -> bool:
        """The caller says so, or no floor frontier is left after the first step.

        Surface frontiers do not count: the house is explored, they are places
        to look more closely, and a planner that waited for them before
        substituting an absent class would spend the budget on them first.
        """
        return self.exhausted or (self.step > 0 and not any(f.kind == "boundary" for f in self.frontiers))

    # ------------------------------------------------------ construction
    @classmethod
    def from_map(
        cls,
        semantic_map: Any,
        frontiers: Sequence[Any],
        pose: Pose | tuple[float, float] | None,
        held: str | None = None,
        opened: Sequence[str] = (),
        *,
        toggled_on: Sequence[str] = (),
        in_reach: Sequence[str] | None = None,
        step: int = 0,
        exhausted: bool = False,
        unusable: Sequence[str] = (),
        in_the_way: Sequence[str] = (),
        last_action_success: bool | None = None,
    ) -> MapView:
        """Build the view from the agent's :class:`SemanticMap` and frontiers only.

        Reads ``semantic_map.known_objects()``, its object memory's opened
        set and ``summary()``; ``frontiers`` are mapping ``Frontier`` values
        (their ``distance_m`` is used when the caller filled it, else the
        straight line from ``pose``). Object ids in ``held``/``opened``/
        ``toggled_on``/``in_reach`` become handles; handles pass through.
        """
        xz = None if pose is None else ((pose.x, pose.z) if isinstance(pose, Pose) else (pose[0], pose[1]))
        memory = semantic_map.objects

        def handle(key: str) -> str:
            known = memory.get(key)
            if known is not None:
                return known.handle
            return memory.handle_of(key) if "|" in key else key  # a held object's track was forgotten

        opened_h = [handle(k) for k in opened]
        objects = []
        for o in semantic_map.known_objects():
            dist = _footprint_distance(o.footprint, xz) if xz is not None else math.inf
            container = memory.get(o.receptacle_id) if o.receptacle_id else None
            rec = container.handle if container is not None else None
            objects.append(KnownObjectView(
                handle=o.handle, object_type=o.object_type, x=round(o.x, 3), z=round(o.z, 3),
                distance_m=round(dist, 3), inside_opened_receptacle=o.inside_opened_receptacle, receptacle=rec,
                is_open=(o.handle in opened_h) if o.object_type in OPENABLE_RECEPTACLES else None,
            ))
        fviews = []
        for f in frontiers:
            if f.distance_m is not None:
                dist = float(f.distance_m)
            elif xz is not None:
                dist = math.hypot(f.centroid_xz[0] - xz[0], f.centroid_xz[1] - xz[1])
            else:
                dist = math.inf
            fviews.append(FrontierView(
                id=int(f.id), label=str(f.label), size=int(f.size), distance_m=round(dist, 3),
                centroid_xz=(round(float(f.centroid_xz[0]), 3), round(float(f.centroid_xz[1]), 3)),
                kind=getattr(f, "kind", "boundary"),
            ))
        held_h = handle(held) if held else None
        view = cls(
            known_objects=objects, frontiers=fviews, held=held_h, opened=opened_h,
            searched=sorted({handle(k) for k in memory.opened}),
            toggled_on=[handle(k) for k in toggled_on],
            agent_xz=None if xz is None else (round(xz[0], 3), round(xz[1], 3)),
            step=step, in_reach=None if in_reach is None else [handle(k) for k in in_reach],
            exhausted=exhausted, unusable=[handle(k) for k in unusable], in_the_way=[handle(k) for k in in_the_way],
            last_action_success=last_action_success,
        )
        return view.model_copy(update={"text": view.describe(semantic_map.summary())})

    def describe(self, objects_text: str | None = None) -> str:
        """The prompt text: known objects, frontiers, what is held and open."""
        if objects_text is None:
            parts = [f"{o.handle} at ({o.x:.1f}, {o.z:.1f})" for o in self.known_objects]
            objects_text = f"Known objects ({len(parts)}): " + ("; ".join(parts) if parts else "none yet") + "."
        lines = [objects_text]
        if self.frontiers:
            lines.append("Frontiers: " + "; ".join(
                f"{f.label}. ({f.centroid_xz[0]:.1f}, {f.centroid_xz[1]:.1f}) {f.distance_m:.1f} m"
                + (" (a surface not yet seen from close by)" if f.kind == "surface" else "")
                for f in self.frontiers))
        else:
            lines.append("Frontiers: none.")
        lines.append(f"Holding: {self.held or 'nothing'}. Open: {', '.join(self.opened) or 'nothing'}.")
        return "\n".join(lines)


def _footprint_distance(fp: tuple[float, float, float, float], xz: tuple[float, float]) -> float:
    """Distance from a point to an axis-aligned footprint (0 inside), as the simulator measures reach."""
    x0, z0, x1, z1 = fp
    dx = max(x0 - xz[0], 0.0, xz[0] - x1)
    dz = max(z0 - xz[1], 0.0, xz[1] - z1)
    return math.hypot(dx, dz)


@runtime_checkable
class Planner(Protocol):
    """Writes the next high-level step; ``done=True`` (action ``"done"``) when the task is complete."""

    def next_step(self, instruction: str, done_steps: Sequence[PlanStep], map_view: MapView) -> PlanStep: ...


@runtime_checkable
class Controller(Protocol):
    """Turns the current step into one action: explore a frontier, walk to an object, or interact.

    ``frontiers`` are the mapping layer's ``Frontier`` values (with their
    tokens); ``map_view`` is everything else the controller may know.
    """

    def act(self, step: PlanStep, frontiers: Sequence[Any], map_view: MapView) -> Action: ...
