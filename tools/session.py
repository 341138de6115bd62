"""One agent in one house: the heavy objects every tool (and the future graph) works through.

An :class:`AgentSession` owns what must not travel in graph state: the
environment, the :class:`~eif_agent.mapping.semantic_map.SemanticMap`, the
feature extractor and region attention, the frontier tracker and the
re-planning :class:`~eif_agent.mapping.navigation.Navigator`. Its primitive
methods (:meth:`~AgentSession.step`, :meth:`~AgentSession.look_around`,
:meth:`~AgentSession.frontiers`, :meth:`~AgentSession.navigate_to_frontier`,
:meth:`~AgentSession.navigate_to_object`, :meth:`~AgentSession.interact`) are
the only way the tools touch the world, so every action is counted, folded
into the map and traced in one place.

What the session reads is what an agent may read: ``rgb``, ``depth``,
``instance``, ``segments`` (the detector stand-in), ``pose``, ``intrinsics``,
``inventory`` and the action's success and error message. It never reads the
environment's ground truth (the world, the house, an observation's
``objects`` metadata, reachable positions); ``tests/tools`` checks that on
the source and at run time.

Failures a model can act on (an unknown object, no interaction pose, a
closed fridge) raise :class:`SessionError`, whose text names the fix; the
toolkit turns it into an error ``ToolMessage``.
"""

from __future__ import annotations

import json
import math
import re
import time
from collections import Counter
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import IO, Any, Literal

import numpy as np

from eif_agent.envs.base import Env, Observation, Pose
from eif_agent.envs.house.catalog import Catalog, default_catalog
from eif_agent.errors import UnknownObjectTypeError
from eif_agent.mapping.config import MapConfig
from eif_agent.mapping.explore import cheapest_cost, fold_frame, frontier_goal_points
from eif_agent.mapping.frontiers import (
    Frontier,
    FrontierTracker,
    extract_frontiers,
    frontier_tokens,
    paper_min_area,
    relabel,
)
from eif_agent.mapping.navigation import (
    STEP,
    NavGrid,
    Navigator,
    Point,
    look_around_actions,
    path_cost_field,
    walk_plan,
)
from eif_agent.mapping.objects import DEEP_OPEN_TOPS, OPENABLE_RECEPTACLES, KnownObject
from eif_agent.mapping.poses import (
    MIN_POSE_DISTANCE_M,
    Footprint,
    InteractionPlan,
    InteractionPose,
    Support,
    box_entry,
    interaction_pose,
    plan_interaction,
)
from eif_agent.mapping.semantic_map import SemanticMap
from eif_agent.mapping.surfaces import extract_surface_frontiers
from eif_agent.perception.attention import RegionAttention
from eif_agent.perception.base import FeatureExtractor

#: The "format" of a trace's start record; bump it when replay-relevant fields change.
TRACE_FORMAT = "eif-trace/1"
#: A frontier walked to this many times and still there is out of reach of our eyes.
MAX_FRONTIER_ATTEMPTS = 2
#: Walks to frontiers centred within this many metres count as walks to the same frontier. Why: a
#: frontier below the paper's size threshold exists only in the fallback pass; the tracker now gives
#: it its id back (its retired memory), but a border that splits or merges between passes can still
#: return under another id, and counted by id alone one border no look-around clears (short_dev 101)
#: drew four walks of 20 to 100 steps.
SAME_FRONTIER_M = 0.5
#: Shares of the paper's frontier threshold tried in turn when no frontier passes it. The first is
#: the explorer's; the second admits a doorway seen from across a room (about 0.3 m of border and
#: more), which in a large house is often the only way on: without it the agent calls a house
#: explored while whole rooms lie behind the doors it saw.
FALLBACK_FRACTIONS = (0.4, 0.15)
#: Ids of surface frontiers (mapping/surfaces.py) count from here, so they never clash with the floor
#: frontiers' ids (a controller names a frontier by id alone).
SURFACE_FIRST_ID = 100_000
#: (share of the target's box a pose must see, margin kept inside the reach), tried in turn. The
#: first is the pose search's own; the second admits a sliver seen from the very edge of reach:
#: an object in a niche (a microwave between two walls of a rebuilt house) shows one side from a few
#: standpoints only, a cloth at the back of an open toilet only from 1.50 m, where the sight line
#: clears its lid, and the simulator needs only a pixel. The third frames the target although the
#: map says it is hidden: the map keeps one top height per 5 cm cell, so a pepper shaker behind a
#: toaster seen from afar (its top 5 cm, nine points) had no pose at all, while from the counter's
#: edge it shows over the toaster; a pose that then fails to show it becomes a blind spot, as any
#: other does. A pose of an earlier tier always wins.
POSE_TIERS = ((0.2, 0.1), (0.05, 0.0), (0.0, 0.0))
#: Pose searches per navigate_to_object: the first from the map as it is, then re-aimed on arrival.
POSE_ATTEMPTS = 3
#: Below this visible fraction (of the pose search's best pose), a pose from which the agent saw the
#: object within reach (:attr:`AgentSession.sighted_from`) is walked to instead: the map's geometry
#: is then less evidence than the sighting.
SIGHTING_TRUST = 0.05
#: Steps a walk round to another face of an opened receptacle may take: the faces of one piece of
#: furniture are a few metres apart; a longer walk means the way round is not known, and the steps
#: are better spent exploring.
LOOK_INSIDE_STEP_LIMIT = 40
#: Metres above an opened box's floor that count as its floor, where a flat thing (a key chain, a
#: CD) lies below the rim: see :meth:`AgentSession._floor_look`.
BOX_FLOOR_BAND_M = 0.05
#: A walk to see more of an opened box's floor must show at least this much more of the quarter
#: least seen (fraction of its sample points) than every pose the look was made from.
BOX_FLOOR_GAIN = 0.25
#: ... or, when no quarter can be shown that much better, at least this much more: a box on a
#: dresser top whose floor no look has shown at all is seen from beside the dresser at a slant
#: that shows little of any quarter (val_long_large_s9:31, the book in the box).
BOX_FLOOR_MIN_GAIN = 0.05
#: A quarter of an opened box's floor counts as seen once one of the look's poses shows this much of it.
BOX_FLOOR_SEEN = 0.75
#: Walks at most made to see the rest of an opened box's floor, after the usual look.
BOX_FLOOR_LOOKS = 2
#: Metres from a box's footprint a pose may be to look down into it: closer than the usual 0.3 m,
#: since a box on a dresser shows its floor only from beside it.
BOX_FLOOR_MIN_DISTANCE_M = 0.15
#: Metres round an openable's closed footprint within which the look after its opening may show
#: the door or drawer swung out (a fridge door is ~0.8 m wide): those newly blocked cells are given
#: back when the agent closes it (:meth:`AgentSession._swing_cells`).
SWING_REACH_M = 1.0
#: Metres round the cells an open door fills within which floor it frees counts as the door's own
#: place: what :meth:`AgentSession.in_the_way` needs is floor *beyond* it.
IN_THE_WAY_MARGIN_M = 0.3
#: Steps one navigate call may take before it gives up.
WALK_STEP_LIMIT = 300

#: Interaction kind -> the environment's action name.
INTERACTIONS: dict[str, str] = {
    "pickup": "PickupObject",
    "put": "PutObject",
    "open": "OpenObject",
    "close": "CloseObject",
    "toggle_on": "ToggleObjectOn",
    "toggle_off": "ToggleObjectOff",
    "slice": "SliceObject",
}

_MOVES = frozenset({"MoveAhead", "MoveBack", "MoveLeft", "MoveRight"})
_OBJECT_ID = re.compile(r"[A-Za-z]+\|[-+0-9.|A-Za-z_]+")
_SECRET_KEY = re.compile(r"api[_-]?key|secret|password|passwd|authorization|access[_-]?token|auth[_-]?token",
                         re.IGNORECASE)
_SECRET_VALUE = re.compile(r"^(sk|pk|hf|lsv2)[-_][A-Za-z0-9_-]{12,}$")


# ----------------------------------------------------------------------------- errors
class SessionError(Exception):
    """A failure the model can act on: what went wrong and what to do instead.

    ``kind`` is a short machine tag (``unknown_object``, ``ambiguous``,
    ``no_pose``, ``unreachable``, ``not_in_view``, ``action_failed``,
    ``bad_argument``, ``budget``); ``details`` is JSON-safe data for the trace.
    """

    def __init__(self, message: str, *, hint: str = "", kind: str = "failed",
                 details: Mapping[str, Any] | None = None) -> None:
        self.message = message
        self.hint = hint
        self.kind = kind
        self.details = dict(details or {})
        super().__init__(message + (f"\nHint: {hint}" if hint else ""))


# ----------------------------------------------------------------------------- traces
TraceSink = Callable[[dict[str, Any]], None]


def json_safe(value: Any) -> Any:
    """``value`` with numpy scalars/arrays, tuples, sets and dataclass-free objects made JSON-native.

    Why here: artifacts and trace records must survive ``json.dumps`` and a
    LangGraph checkpointer (msgpack), and numpy floats are neither.
    """
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist())
    if isinstance(value, Mapping):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, set, frozenset)):
        items = sorted(value, key=str) if isinstance(value, (set, frozenset)) else value
        return [json_safe(v) for v in items]
    if isinstance(value, Pose):
        return value.to_dict()
    return str(value)


def redact(record: Any) -> Any:
    """Drop anything that looks like a credential, so a trace can be shared as it is."""
    if isinstance(record, Mapping):
        return {k: ("[redacted]" if _SECRET_KEY.search(str(k)) else redact(v)) for k, v in record.items()}
    if isinstance(record, list):
        return [redact(v) for v in record]
    if isinstance(record, str) and _SECRET_VALUE.match(record):
        return "[redacted]"
    return record


class JsonlTrace:
    """A trace sink that appends one JSON line per record and flushes it at once.

    Flushing every record means a crashed or killed episode still leaves a
    readable trace up to its last action. Credentials are redacted (see
    :func:`redact`). Use as a callable: ``session.trace = JsonlTrace(path)``.
    """

    def __init__(self, path: str | Path, mode: str = "a") -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fh: IO[str] | None = self.path.open(mode, encoding="utf-8")

    def __call__(self, record: dict[str, Any]) -> None:
        if self._fh is None:
            return
        self._fh.write(json.dumps(redact(json_safe(record)), ensure_ascii=False) + "\n")
        self._fh.flush()

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None

    def __enter__(self) -> JsonlTrace:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# ----------------------------------------------------------------------------- results
@dataclass
class NavResult:
    """What one navigate call did, JSON-safe through :meth:`to_dict`."""

    ok: bool
    reason: str
    steps: int = 0
    metres: float = 0.0
    collisions: int = 0
    pose: Pose | None = None
    target: str | None = None  # a handle or "frontier <id>"
    in_view: bool | None = None
    distance_m: float | None = None  # to the target's footprint, on the map
    new_objects: list[str] = field(default_factory=list)  # handles first seen on the way

    def to_dict(self) -> dict[str, Any]:
        return json_safe({
            "ok": self.ok, "reason": self.reason, "steps": self.steps, "metres": round(self.metres, 2),
            "collisions": self.collisions, "pose": self.pose, "target": self.target,
            "in_view": self.in_view,
            "distance_m": None if self.distance_m is None else round(self.distance_m, 2),
            "new_objects": self.new_objects,
        })


@dataclass
class InteractResult:
    """What one interaction did: the action, the handle, and what the map learnt from it."""

    kind: str
    action: str
    handle: str
    held: str | None
    steps: int = 0
    seen_inside: list[str] = field(default_factory=list)  # after open: handles seen inside
    new_objects: list[str] = field(default_factory=list)
    already: bool = False  # open: it was open already (the environment said so); nothing changed

    def to_dict(self) -> dict[str, Any]:
        return json_safe({
            "ok": True, "kind": self.kind, "action": self.action, "object": self.handle, "held": self.held,
            "steps": self.steps, "seen_inside": self.seen_inside, "new_objects": self.new_objects,
            "already": self.already,
        })


# ----------------------------------------------------------------------------- geometry from the map
def cardinal(yaw: float) -> str:
    """The compass word for a grid yaw (0 = +z = "north" in our convention)."""
    return ("north", "east", "south", "west")[int(round(yaw / 90.0)) % 4]


def footprint_distance(obj: KnownObject, x: float, z: float) -> float:
    """Horizontal distance from (x, z) to the nearest point of the object's seen footprint."""
    return box_distance(obj.footprint, x, z)


def box_distance(footprint: Footprint, x: float, z: float) -> float:
    """Horizontal distance from (x, z) to the nearest point of an (x0, z0, x1, z1) box."""
    x0, z0, x1, z1 = footprint
    dx = max(x0 - x, 0.0, x - x1)
    dz = max(z0 - z, 0.0, z - z1)
    return math.hypot(dx, dz)


@dataclass(frozen=True)
class FrontierArrival:
    """A walk to a frontier that arrived and looked round: which frontier, where it was, where the walk ended."""

    frontier_id: int
    centroid_xz: tuple[float, float]
    point_xz: tuple[float, float]


def footprint_quarters(footprint: Footprint) -> list[Footprint]:
    """The four quarters of an (x0, z0, x1, z1) box, split at its centre."""
    x0, z0, x1, z1 = footprint
    xm, zm = (x0 + x1) / 2.0, (z0 + z1) / 2.0
    return [(x0, z0, xm, zm), (xm, z0, x1, zm), (x0, zm, xm, z1), (xm, zm, x1, z1)]


def opening_towards(rec: KnownObject, pose: Pose) -> float:
    """The cardinal yaw from a receptacle's centre towards where the agent stands."""
    yaw = math.degrees(math.atan2(pose.x - rec.x, pose.z - rec.z)) % 360.0
    return float(int(round(yaw / 90.0)) % 4 * 90)


#: A seen footprint thinner than this (m) along an axis shows one face of the object, not its body.
THIN_FOOTPRINT_M = 0.15


def solid_footprint(fp: tuple[float, float, float, float], pose: Pose,
                    depth: float) -> tuple[float, float, float, float]:
    """``fp`` with each axis thinner than :data:`THIN_FOOTPRINT_M` deepened to ``depth``, away from the viewer.

    Why: seen from its side, a fridge is one face on the map, a box of no
    depth, and no pose looks in through its other faces (they have no
    width), so the look inside never walks round to the real door. The body
    lies behind the face the agent saw, so the box grows away from the agent.
    """
    x0, z0, x1, z1 = fp
    if x1 - x0 < THIN_FOOTPRINT_M:
        x0, x1 = (x0, x0 + depth) if pose.x <= (x0 + x1) / 2 else (x1 - depth, x1)
    if z1 - z0 < THIN_FOOTPRINT_M:
        z0, z1 = (z0, z0 + depth) if pose.z <= (z0 + z1) / 2 else (z1 - depth, z1)
    return (x0, z0, x1, z1)


def entry_face(rec: KnownObject, eye: tuple[float, float, float], seen: tuple[float, float, float]) -> float | None:
    """The side (cardinal yaw) through which the sight line ``eye`` → ``seen`` enters the receptacle's box.

    Why: contents seen inside an open receptacle were seen *through its open
    face*, and that is the face the line crosses, not the side nearer the
    agent: a fridge opening to +x seen from the south-east shows its eggs
    through the +x face although the agent is more south than east. None
    when the eye is inside the box or the line enters through top or bottom
    (the open face is not known from it then).
    """
    x0, z0, x1, z1 = rec.footprint
    lo = np.array([x0, rec.y_range[0], z0])
    hi = np.array([x1, rec.y_range[1], z1])
    o = np.asarray(eye, float)
    if np.all((o >= lo) & (o <= hi)):
        return None
    axis_a, high_a, _ = box_entry(o, np.asarray(seen, float), lo, hi)
    axis, high = int(axis_a), bool(high_a)
    if axis == 1:
        return None
    return (0.0 if high else 180.0) if axis == 2 else (90.0 if high else 270.0)


#: A sight line proves the open face only if growing or shrinking the box by this much keeps it.
FACE_MARGIN_M = 0.1


def _grown(rec: KnownObject, d: float) -> KnownObject:
    """``rec`` with its footprint grown by ``d`` metres on every side (shrunk for ``d`` < 0)."""
    x0, z0, x1, z1 = rec.footprint
    return replace(rec, footprint=(x0 - d, z0 - d, x1 + d, z1 + d))


def side_free_fraction(m: SemanticMap, fp: tuple[float, float, float, float], yaw: float,
                       near: float = 0.2, far: float = 0.8) -> float:
    """How open one side of a footprint looks: the share of seen free floor in a band
    ``near``..``far`` m outside it, plus half the share not seen at all.

    Why: a fridge or cabinet stands with its back to a wall and opens into
    the room, so the side with free floor in front of it is where its open
    face most likely looks (the map has no facing; this is the evidence).
    Floor not seen yet is no evidence either way: the agent usually reaches
    a closed fridge from its side, with its front still unseen, and counting
    that unseen front as blocked would rule out the one face worth trying.
    """
    x0, z0, x1, z1 = fp
    k = int(round(yaw / 90.0)) % 4
    box = ((x0, z1 + near, x1, z1 + far), (x1 + near, z0, x1 + far, z1),
           (x0, z0 - far, x1, z0 - near), (x0 - far, z0, x0 - near, z1))[k]
    g = m.grid
    r0, c0 = g.to_cell(box[0], box[1])
    r1, c1 = g.to_cell(box[2], box[3])
    ra, rb = max(int(min(r0, r1)), 0), min(int(max(r0, r1)) + 1, g.rows)
    ca, cb = max(int(min(c0, c1)), 0), min(int(max(c0, c1)) + 1, g.cols)
    if ra >= rb or ca >= cb:
        return 0.0
    unseen = ~(m.explored[ra:rb, ca:cb] | m.occupancy[ra:rb, ca:cb])
    return float(m.free[ra:rb, ca:cb].mean() + 0.5 * unseen.mean())


def infer_support(
    target: KnownObject,
    known: Iterable[KnownObject],
    openings: Mapping[str, float],
    catalog: Catalog | None = None,
) -> tuple[KnownObject | None, Support | None]:
    """What the target rests on or in, judged from the map's object boxes alone.

    An object inside an opened receptacle rests in it (the map knows which);
    otherwise the support is the smallest seen object whose footprint
    contains the target's centre and whose height range reaches the target's
    bottom (a bowl before the counter under it). Floor objects have none.
    Its opening follows the catalog's affordances: open-topped containers
    ("top"), opened receptacles (``openings``: the yaw of the open face the
    session judged when it opened them), or surfaces (None).
    """
    catalog = catalog or default_catalog()
    objs = {o.object_id: o for o in known}
    if target.receptacle_id is not None and target.receptacle_id in objs:
        rec = objs[target.receptacle_id]
        opening: float | str | None = openings.get(rec.object_id, "top")
        return rec, Support(rec.footprint, rec.y_range, opening)
    y0 = target.y_range[0]
    if y0 < 0.05:
        return None, None
    best: tuple[float, KnownObject] | None = None
    m = 0.05
    for o in objs.values():
        if o.object_id == target.object_id or not _is_receptacle(catalog, o.object_type):
            continue
        x0, z0, x1, z1 = o.footprint
        if not (x0 - m <= target.x <= x1 + m and z0 - m <= target.z <= z1 + m):
            continue
        if not (o.y_range[0] - m <= y0 <= o.y_range[1] + 0.1):
            continue
        area = max(x1 - x0, 0.01) * max(z1 - z0, 0.01)
        if best is None or area < best[0]:
            best = (area, o)
    if best is None:
        return None, None
    sup = best[1]
    opening = None
    try:
        spec = catalog.get(sup.object_type)
        if spec.contain == "in" or spec.kind == "part":
            opening = openings.get(sup.object_id, "top") if spec.openable else "top"
    except UnknownObjectTypeError:
        pass
    return sup, Support(sup.footprint, sup.y_range, opening)


def _is_receptacle(catalog: Catalog, object_type: str) -> bool:
    """Whether things can rest on or in this class (unknown classes: assume so)."""
    try:
        return catalog.get(object_type).receptacle
    except UnknownObjectTypeError:
        return True


# ----------------------------------------------------------------------------- the session
@dataclass(eq=False)
class AgentSession:
    """The heavy state of one agent in one house, and the primitives that change it.

    Build it with :meth:`start`. ``targets`` is the current plan step's
    classes (set by whoever plans) for the region attention; ``trace``
    receives one record per action and per tool call. ``max_steps`` bounds
    the episode: past it every action raises a ``budget`` :class:`SessionError`.
    """

    env: Env
    map: SemanticMap
    obs: Observation
    extractor: FeatureExtractor | None = None
    attention: RegionAttention | None = None
    tracker: FrontierTracker = field(default_factory=FrontierTracker)
    surface_tracker: FrontierTracker = field(default_factory=lambda: FrontierTracker(first_id=SURFACE_FIRST_ID))
    navigator: Navigator = field(default_factory=Navigator)
    held: str | None = None  # objectId of what the agent holds, from its own inventory
    targets: tuple[str, ...] = ()
    steps: int = 0
    failures: int = 0  # failed environment actions (collisions included)
    collisions: int = 0
    metres: float = 0.0
    trace: TraceSink | None = None
    max_steps: int | None = None
    reach: float = 1.5  # the agent's own interaction distance (AI2-THOR's visibilityDistance)
    agent_radius: float = 0.2  # planning radius; 0.15 for rebuilt benchmark houses (docs/mapping-navigation.md)
    seed: int = 0
    catalog: Catalog = field(default_factory=default_catalog)
    openings: dict[str, float] = field(default_factory=dict)  # opened objectId -> yaw of its open face
    openings_seen: set[str] = field(default_factory=set)  # openings confirmed by seeing the contents
    faces_tried: dict[str, set[float]] = field(default_factory=dict)  # guessed faces that hid the contents
    frontier_attempts: dict[int, int] = field(default_factory=dict)
    frontier_walks: list[tuple[float, float]] = field(default_factory=list)  # centroids walked to, in order
    frontier_arrivals: list[FrontierArrival] = field(default_factory=list)  # walks that arrived and looked round
    blind_spots: dict[str, list[Point]] = field(default_factory=dict)  # objectId -> poses it did not show from
    sighted_from: dict[str, Pose] = field(default_factory=dict)  # objectId -> last pose in reach that showed it
    open_now: set[str] = field(default_factory=set)  # objectIds this agent opened and has not closed
    swing_cells: dict[str, np.ndarray] = field(default_factory=dict)  # opened objectId -> cells its opening filled
    in_the_way_ids: set[str] = field(default_factory=set)  # open objects whose doors cut off known floor
    toggled_on: set[str] = field(default_factory=set)  # objectIds this agent switched on and not off
    last_frontiers: list[Frontier] = field(default_factory=list)
    _reported: set[str] = field(default_factory=set, repr=False)

    # ------------------------------------------------------------------ building
    @classmethod
    def start(
        cls,
        env: Env,
        obs: Observation,
        extractor: FeatureExtractor | None = None,
        attention: RegionAttention | None = None,
        config: MapConfig | None = None,
        *,
        trace: TraceSink | None = None,
        max_steps: int | None = None,
        agent_radius: float = 0.2,
        seed: int = 0,
        scene: Any = None,
    ) -> AgentSession:
        """A session around the first observation of an episode: the map is centred on the start.

        Without an extractor the map keeps no features (the paper's "No
        Feature" ablation), as :class:`~eif_agent.mapping.explore.FrontierExplorer` does.

        ``scene`` is the caller's description of the house for the trace
        (a ``House`` or its ``to_dict()``), so ``eif show`` can replay the
        run (docs/traces.md). The session only writes it to the "start"
        record and never reads it: the caller, who built the house, passes
        it, because the session itself must not touch the env's ground truth.
        """
        config = config or MapConfig()
        if extractor is None and config.features:
            config = replace(config, features=False)
        feature_dim = extractor.dim if extractor is not None and config.features else 0
        if attention is not None:
            attention.reset()
        session = cls(env=env, map=SemanticMap.for_start(obs.pose, config, feature_dim), obs=obs,
                      extractor=extractor, attention=attention, trace=trace, max_steps=max_steps,
                      agent_radius=agent_radius, seed=seed)
        session._sync_held(obs)
        session._fold(obs)
        session._reported = {o.handle for o in session.map.known_objects()}
        if trace is not None:
            session.record(session._start_record(scene))
        return session

    def _start_record(self, scene: Any) -> dict[str, Any]:
        """The trace's header: the start and everything a replay needs to redo the run.

        Why all of it: the simulator is deterministic, so the house, the frame
        size and camera, the map settings, the extractor and the attention
        settings plus the recorded actions rebuild the run's map exactly
        (``eif show``, docs/traces.md). Only what the agent may read (its
        intrinsics, its own settings) comes from here; the house is the caller's.
        """
        intr = self.obs.intrinsics
        ext, att = self.extractor, self.attention
        rec: dict[str, Any] = {
            "event": "start", "format": TRACE_FORMAT, "pose": self.obs.pose,
            "features": bool(self.map.feature_dim), "objects_seen": len(self._reported),
            "frame": {"width": intr.width, "height": intr.height, "hfov_deg": round(intr.hfov_deg, 9),
                      "camera_height": intr.camera_height},
            "intrinsics": {"fx": intr.fx, "fy": intr.fy, "cx": intr.cx, "cy": intr.cy},
            "map_config": self.map.config.to_dict(), "feature_dim": self.map.feature_dim,
            "extractor": None if ext is None else {"class": type(ext).__name__, "module": type(ext).__module__,
                                                   "dim": int(ext.dim)},
            "attention": None if att is None else {"mode": att.mode, "logit_scale": att.logit_scale,
                                                   "seed": att.seed},
            "targets": list(self.targets), "agent_radius": self.agent_radius, "reach": self.reach,
            "max_steps": self.max_steps, "seed": self.seed,
        }
        if scene is not None:
            rec["scene"] = scene.to_dict() if hasattr(scene, "to_dict") else dict(scene)
        return rec

    # ------------------------------------------------------------------ views
    @property
    def pose(self) -> Pose:
        return self.obs.pose

    @property
    def held_handle(self) -> str | None:
        """The short name of the held object (``Apple_1``), or None."""
        return None if self.held is None else self.map.objects.handle_of(self.held)

    def handle(self, object_id: str) -> str:
        """The map's short handle of an objectId (assigned on first sight)."""
        return self.map.objects.handle_of(object_id)

    def in_view(self) -> set[str]:
        """objectIds the detector reports in the current frame."""
        return set(self.obs.segments.values())

    def counters(self) -> dict[str, Any]:
        return {"steps": self.steps, "failures": self.failures, "collisions": self.collisions,
                "metres": round(self.metres, 2)}

    def scrub(self, text: str) -> str:
        """``text`` with objectIds replaced by handles (or class names if never seen).

        Why: an AI2-THOR objectId spells out the object's exact position, more
        than the map knows; the model should only ever see handles.
        """
        handles: dict[str, str] = self.map.objects.to_dict()["handles"]
        return _OBJECT_ID.sub(lambda m: handles.get(m.group(0)) or Observation.class_of(m.group(0)), text)

    def record(self, rec: dict[str, Any]) -> None:
        """Send one record to the trace sink (the time and the step count are added)."""
        if self.trace is None:
            return
        self.trace(json_safe({"t": round(time.time(), 3), "step": self.steps, **rec}))

    def new_objects(self) -> list[str]:
        """Handles seen since the last call (for "you now also see ..." texts)."""
        now = [o.handle for o in self.map.known_objects()]
        fresh = [h for h in now if h not in self._reported]
        self._reported.update(fresh)
        return fresh

    # ------------------------------------------------------------------ primitives
    def step(self, action: str, **args: Any) -> Observation:
        """One environment action: counters, collision memory, map update, trace record."""
        if self.max_steps is not None and self.steps >= self.max_steps:
            raise SessionError(f"the step budget of {self.max_steps} actions is spent", kind="budget",
                               hint="stop and report what was achieved")
        before = self.obs.pose
        obs = self.env.step(action, **args)
        self.steps += 1
        if obs.last_action_success:
            if action in _MOVES:
                self.metres += math.hypot(obs.pose.x - before.x, obs.pose.z - before.z)
                self.navigator.on_moved(obs.pose)
        else:
            self.failures += 1
            if action in _MOVES:
                self.collisions += 1
                self.navigator.on_collision(obs.pose, action)
        self._sync_held(obs)  # first: the frame after a pickup must not map the object in hand
        self._fold(obs)
        self.obs = obs
        self._note_sightings(obs)
        self._confirm_openings(obs.pose)
        self.record({"event": "step", "action": action, "args": args, "success": obs.last_action_success,
                     "error": obs.error_message, "pose": obs.pose})
        return obs

    def _note_sightings(self, obs: Observation) -> None:
        """Remember, per object in the frame and within reach, the pose that shows it (:attr:`sighted_from`)."""
        for oid in set(obs.segments.values()):
            box = self.map.objects.footprint(oid)
            if box is not None and box_distance(box, obs.pose.x, obs.pose.z) <= self.reach:
                self.sighted_from[oid] = obs.pose

    def _fold(self, obs: Observation) -> None:
        """Fold one frame into the map (:func:`~eif_agent.mapping.explore.fold_frame`), stamped with this step.

        The frame may grow the map's grid (a house longer than the first
        extent): the cells held here (:attr:`swing_cells`) move with it.
        """
        grid = self.map.grid
        fold_frame(self.map, obs, self.extractor, self.attention, self.targets, step=self.steps)
        if self.map.grid != grid:
            self.swing_cells = {oid: self.map.cells_on_grid(c, grid) for oid, c in self.swing_cells.items()}

    def _confirm_openings(self, pose: Pose) -> None:
        """An open receptacle whose contents just came into view opens towards where the agent stands.

        :meth:`look_inside` guesses the open face from the free floor around
        it; the guess can be wrong, and the contents may first show from
        across the room. Seeing them is proof of the face, and the pose
        search for those contents must use it (else it keeps choosing a side
        from which they cannot be seen).
        """
        for rid in self.open_now - self.openings_seen:
            rec = self.known(rid)
            if rec is not None and self.seen_inside(rid):
                self._confirm_opening(rec, pose)

    def _confirm_opening(self, rec: KnownObject, pose: Pose) -> None:
        """Contents of ``rec`` were seen from ``pose``: its open face is the one the sight line crossed.

        The face comes from the line to the contents in view (:func:`entry_face`);
        towards the agent only when no line says (contents seen before, none
        in this frame).
        """
        if rec.object_type in self.catalog and self.catalog.get(rec.object_type).opens_on_top:
            self.openings_seen.add(rec.object_id)  # open on top: there is no face to confirm
            return
        eye = (pose.x, self.obs.intrinsics.camera_height, pose.z)
        shrunk, grown = _grown(rec, -FACE_MARGIN_M), _grown(rec, FACE_MARGIN_M)
        faces, grazing = [], False
        for o in self.seen_inside(rec.object_id):
            seen = (o.centroid[0], (o.y_range[0] + o.y_range[1]) / 2, o.centroid[1])
            inner, outer = entry_face(shrunk, eye, seen), entry_face(grown, eye, seen)
            if inner != outer:
                grazing = True  # a line along a face: a few cm of footprint error decide which it enters
            elif inner is not None:
                faces.append(inner)
        if grazing and not faces:
            return  # no evidence of the face yet: keep the guess, and let a clearer view confirm it
        if faces:
            self.openings[rec.object_id] = Counter(faces).most_common(1)[0][0]
        elif rec.object_id not in self.openings_seen:  # a confirmed face is not undone by a guess
            self.openings[rec.object_id] = opening_towards(rec, pose)
        self.openings_seen.add(rec.object_id)

    def _sync_held(self, obs: Observation) -> None:
        """The held object from the agent's own inventory (what its hand reports)."""
        held = obs.inventory[0]["objectId"] if obs.inventory else None
        if held != self.held:
            self.map.note_held(held)
            self.held = held

    def look_around(self, keep_yaw: bool = True) -> int:
        """The scan of two horizons in four directions; returns the steps taken.

        ``keep_yaw=False`` drops the turn per horizon that only brings the
        agent back to its first yaw: three turns at each horizon still show
        all eight views (the first horizon ends facing the last direction,
        where the second begins). Eight actions instead of ten; where the
        agent faces afterwards does not matter at a frontier, the next walk
        turns it anyway.
        """
        n = 0
        for action in look_around_actions(start_horizon=self.obs.pose.horizon, turns=4 if keep_yaw else 3):
            self.step(action)
            n += 1
        return n

    # ------------------------------------------------------------------ frontiers
    def navgrid(self, unknown: Literal["optimistic", "pessimistic"] = "optimistic",
                occupancy: np.ndarray | None = None) -> NavGrid:
        """The lattice from the map as it is now (or with another ``occupancy``: what if a door were
        shut), with remembered collisions applied."""
        m = self.map
        occ = m.occupancy if occupancy is None else occupancy
        ng = NavGrid.from_map(occ, m.explored, m.grid, agent_radius=self.agent_radius, unknown=unknown)
        return self.navigator.apply_memory(ng)

    def frontiers(self) -> list[Frontier]:
        """This step's tracked frontiers that are worth walking to, nearest (by path) first.

        Ids are the tracker's (stable across steps); ``label`` is the letter
        by distance; ``distance_m`` is the A* path length on the map. Left out:
        frontiers no path reaches, the one the agent stands on (looking did
        not clear it), those walked to twice already (by id or by place,
        :data:`SAME_FRONTIER_M`) and those that still border the point where
        a walk to them arrived and looked round (the same look from the same
        place would clear nothing more: :meth:`frontier_arrived_at`). When none passes the
        paper's size threshold, smaller ones are tried (:data:`FALLBACK_FRACTIONS`).
        When no floor frontier is left at all, the surface frontiers are the
        list (``kind="surface"``, :func:`extract_surface_frontiers`): spots
        from which a furniture top never seen would show, under the same
        walk-count rules.
        """
        m = self.map
        # Asked twice without a map update in between (a controller looks, then the
        # tool walks), the answer must be the same list with the same ids: tracking
        # again would hand the fallback frontiers fresh ids on every call. Every walk is counted
        # by count_frontier_walk, so the number of walks stands for the attempt counts too.
        key = (m.visits, self.pose, len(self.frontier_walks), len(self.frontier_arrivals))
        cached = getattr(self, "_frontier_cache", None)
        if cached is not None and cached[0] == key:
            return list(cached[1])
        navgrid = self.navgrid()
        cost = path_cost_field(navgrid, (self.pose.x, self.pose.z), tight_penalty=self.navigator.tight_penalty)
        base = self.tracker.extract_kwargs.get("min_cells") or paper_min_area(m.grid.resolution)
        passes: tuple[float | str | None, ...] = (None, *FALLBACK_FRACTIONS, "surface")
        for fraction in passes:
            if fraction == "surface":
                found = extract_surface_frontiers(m.explored, m.occupancy, m.height, m.grid)
                tracked = self.surface_tracker.assign(found, m.grid)
            elif isinstance(fraction, float):
                found = extract_frontiers(m.explored, m.occupancy, m.grid, min_cells=base * fraction)
                tracked = self.tracker.assign(found, m.grid)
            else:
                tracked = self.tracker.update(m.explored, m.occupancy, m.grid)
            out = []
            for f in tracked:
                if self.frontier_walks_to(f) >= MAX_FRONTIER_ATTEMPTS:
                    continue
                goals = frontier_goal_points(m.grid, navgrid, f, self.navigator.tight_penalty)
                if self.frontier_arrived_at(f, goals):
                    continue
                steps = cheapest_cost(navgrid, cost, goals)
                if steps is None or steps < 1:
                    continue
                out.append(replace(f, distance_m=steps * STEP))
            if out:
                break
        out.sort(key=lambda f: (f.distance_m, -f.size, f.id))
        out = relabel(out)
        if m.config.features and m.feature_dim and out:
            out, _ = frontier_tokens(out, m.explored, m.features_at, m.feature_dim, seed=self.seed)
        self.last_frontiers = out
        self._frontier_cache = (key, list(out))
        return out

    def count_frontier_walk(self, f: Frontier) -> None:
        """Remember a walk to ``f`` (by id and by place), before it starts: a failed walk counts too."""
        self.frontier_attempts[f.id] = self.frontier_attempts.get(f.id, 0) + 1
        self.frontier_walks.append((float(f.centroid_xz[0]), float(f.centroid_xz[1])))

    def frontier_walks_to(self, f: Frontier) -> int:
        """Walks so far to this frontier: under its id, or to any frontier centred within :data:`SAME_FRONTIER_M`."""
        x, z = f.centroid_xz
        near = sum(1 for wx, wz in self.frontier_walks if (wx - x) ** 2 + (wz - z) ** 2 <= SAME_FRONTIER_M ** 2)
        return max(self.frontier_attempts.get(f.id, 0), near)

    def frontier_arrived_at(self, f: Frontier, goals: np.ndarray) -> bool:
        """Whether a walk to this frontier (its id, or one centred within the tracker's match radius)
        arrived and looked round at a point that is still one of its ``goals``.

        Why: a frontier that still runs past the point its walk ended at, after
        the look round there, borders floor those eyes cannot see from there
        (under a bed, past a low wall); a second walk stands in the same place
        and looks the same way. Two such walks, to two frontiers 6 m apart,
        cost 164 actions of val_long_large_s11:3, which ran out of actions
        before it opened the box the alarm clock was in. A failed walk still
        gets its second try (:data:`MAX_FRONTIER_ATTEMPTS`), and a frontier
        that receded past the point is walked to again.
        """
        if not len(goals):
            return False
        x, z = f.centroid_xz
        radius = self.tracker.match_radius_m
        for a in self.frontier_arrivals:
            if a.frontier_id != f.id and (a.centroid_xz[0] - x) ** 2 + (a.centroid_xz[1] - z) ** 2 > radius ** 2:
                continue
            if float(np.min(np.hypot(goals[:, 0] - a.point_xz[0], goals[:, 1] - a.point_xz[1]))) < STEP / 2:
                return True
        return False

    def navigate_to_frontier(self, frontier_id: int, look_around: bool = True) -> NavResult:
        """Walk to a frontier (by its stable id) with re-planning, then look around there."""
        frontiers = {f.id: f for f in self.frontiers()}
        if frontier_id not in frontiers:
            known = ", ".join(str(i) for i in sorted(frontiers)) or "none"
            raise SessionError(f"there is no frontier with id {frontier_id} now (frontiers: {known})",
                               kind="bad_argument",
                               hint="call list_frontiers for the current ids; ids of explored frontiers retire")
        f = frontiers[frontier_id]
        self.count_frontier_walk(f)
        goals = frontier_goal_points(self.map.grid, self.navgrid(), f, self.navigator.tight_penalty)
        res, ok, why = self._walk_and_look(goals, look_around, f"frontier {f.id}", detour=True)
        if ok and look_around:
            self.frontier_arrivals.append(FrontierArrival(
                f.id, (float(f.centroid_xz[0]), float(f.centroid_xz[1])), (self.pose.x, self.pose.z)))
        if not ok:
            seen = f"; on the way you saw {', '.join(res.new_objects)}" if res.new_objects else ""
            raise SessionError(
                f"could not reach frontier {f.id}: {why} (walked {res.metres:.1f} m, "
                f"{res.collisions} collisions){seen}", kind="unreachable",
                hint="call list_frontiers again: the map has changed", details=res.to_dict())
        return res

    def navigate_to_point(self, x: float, z: float, radius_m: float = 1.0, look_around: bool = True,
                          face: tuple[float, float] | None = None) -> NavResult:
        """Walk to the map's passable points within ``radius_m`` of a world point, then look around.

        Why: the oracle-exploration ablation (and a user's own explorer) names
        *where* to look rather than a frontier; the walk is the same. ``face``
        (yaw, horizon) ends the walk facing that way instead of looking
        around: a caller who knows what the point shows (the oracle) turns to it.
        """
        ng = self.navgrid()
        pts = ng.points(ng.walkable())
        near = pts[np.hypot(pts[:, 0] - x, pts[:, 1] - z) <= radius_m] if len(pts) else pts
        res, ok, why = self._walk_and_look(near, look_around and face is None, f"point ({x:.2f}, {z:.2f})",
                                           face=face)
        if not ok:
            raise SessionError(f"could not reach ({x:.2f}, {z:.2f}): {why}", kind="unreachable",
                               hint="try another place", details=res.to_dict())
        return res

    def _walk_and_look(self, goals: Iterable[Point] | np.ndarray, look_around: bool,
                       target: str, detour: bool = False,
                       face: tuple[float, float] | None = None) -> tuple[NavResult, bool, str]:
        """Walk to the nearest goal, look around where the walk ended (if it moved or arrived), and report.

        ``detour``: stop when the way grows much longer than first planned (:data:`~eif_agent.mapping.navigation.DETOUR_FACTOR`).
        ``face``: (yaw, horizon) to end the walk turned to."""
        start = self._mark()
        ok, why = self._walk(goals, detour=detour, final_yaw=None if face is None else face[0],
                             final_horizon=None if face is None else face[1])
        if look_around and (ok or self.steps > start[0]):
            self.look_around(keep_yaw=False)
        return self._nav_result(start, ok, "arrived" if ok else why, target), ok, why

    # ------------------------------------------------------------------ objects
    def known(self, key: str) -> KnownObject | None:
        """The map's current record of an objectId or handle, or None."""
        return self.map.objects.get(key)

    def interaction_pose(
        self, obj: KnownObject
    ) -> tuple[InteractionPose, Literal["optimistic", "pessimistic"]] | None:
        """Where to stand to interact with ``obj``, and the lattice it was found on.

        Known floor first (a pose that must really be reachable); then through
        unseen floor, as a last resort before "explore more"; and only when
        neither shows a fifth of the target, the same two for a sliver of it
        at the edge of reach (:data:`POSE_TIERS`). Points the object already
        failed to show from (:attr:`blind_spots`) are tried last: something
        the map does not hold hid it there, and will again.
        """
        _, support = infer_support(obj, self.map.known_objects(), self.openings, self.catalog)
        intr = self.obs.intrinsics
        modes: tuple[Literal["optimistic", "pessimistic"], ...] = ("pessimistic", "optimistic")
        blind = self.blind_spots.get(obj.object_id, [])
        # once a pose failed to show a thing in an open-topped container, poses beside the container
        # count too: a CD on a box floor on a dresser shows only from 0.25 m (val_long_large_s17:29)
        near = BOX_FLOOR_MIN_DISTANCE_M if blind and support is not None and support.opening == "top" \
            else MIN_POSE_DISTANCE_M
        for avoid in ((blind, []) if blind else ([],)):
            for visible, margin in POSE_TIERS:
                for unknown in modes:
                    plan = plan_interaction(
                        obj.footprint, obj.y_range, self.navgrid(unknown), self.map.occupancy, self.map.grid,
                        self.pose, reach=self.reach, camera_height=intr.camera_height, hfov=intr.hfov_deg,
                        obstacle_height=self.map.height, support=support, min_visible=visible, margin=margin,
                        avoid=avoid, min_distance=near,
                    )
                    if plan is not None:
                        return plan.pose, unknown
        return None

    def navigate_to_object(self, key: str) -> NavResult:
        """Walk to an interaction pose for a known object and face it (yaw and horizon).

        The pose comes from the map's estimate of the object (see
        :mod:`eif_agent.mapping.poses`); the walk re-plans on collisions and
        when the map shows the path blocked. On arrival the object must be in
        the frame; if it is not (the estimate was off), the pose is searched
        again from the improved map, up to :data:`POSE_ATTEMPTS` times.
        """
        obj = self.known(key)
        if obj is None:
            raise SessionError(f"{key} is not on the map", kind="unknown_object",
                               hint="look_around or explore (list_frontiers) to find it")
        handle = obj.handle
        start = self._mark()
        if obj.object_id in self.in_view() and footprint_distance(obj, self.pose.x, self.pose.z) <= self.reach \
                and obj.object_type not in OPENABLE_RECEPTACLES:
            # in the frame and in reach already: a walk could only lose it (a cloth just seen in a toilet).
            # Not a fridge or microwave: its pose faces the door, through which the agent puts and takes
            return self._nav_result(start, True, "arrived", handle, obj.object_id)
        why = "no interaction pose"
        sighted = self.sighted_from.get(obj.object_id)
        # the walk to a sighting is an attempt of its own: the scene may have changed since (a bat put
        # into a sink hides the faucet seen before), and the searched poses keep their three tries
        for _ in range(POSE_ATTEMPTS + (sighted is not None)):
            obj = self.known(obj.object_id) or obj
            found = self.interaction_pose(obj)
            target: Pose | InteractionPose
            if sighted is not None and (found is None or found[0].visible_fraction < SIGHTING_TRUST
                                        or obj.object_id in self.blind_spots) \
                    and (sighted.x, sighted.z) not in self.blind_spots.get(obj.object_id, []):
                # the map's geometry says no pose shows it (or one failed to), yet a pose did: a CD on
                # the floor of a box showed in a grazing look over its rim (val_long_large_s17:29)
                target, unknown, sighted = sighted, "pessimistic", None
            elif found is None:
                why = "no interaction pose"
                break
            else:
                target, unknown = found
            ok, why = self._walk([(target.x, target.z)], final_yaw=target.yaw, final_horizon=target.horizon,
                                 unknown=unknown, detour=True)
            if ok and obj.object_id in self.in_view():
                return self._nav_result(start, True, "arrived", handle, obj.object_id)
            if ok:
                why = "arrived but it is not in view"
                self.blind_spots.setdefault(obj.object_id, []).append((self.pose.x, self.pose.z))
                self._next_face_guess(obj)
        res = self._nav_result(start, False, why, handle, obj.object_id)
        hint = {
            "no interaction pose": "no spot on the seen floor shows it within reach: look_around, explore "
                                   "nearby (list_frontiers), or open what it is inside",
        }.get(why, "try again (the map has changed), look_around, or explore another way (list_frontiers)")
        raise SessionError(f"could not reach {handle}: {why}", kind="no_pose" if why == "no interaction pose"
                           else "unreachable", hint=hint, details=res.to_dict())

    def interact(self, kind: str, key: str, look_inside: bool = True) -> InteractResult:
        """One interaction on a known object; updates the map with what the agent now knows.

        ``key`` is an objectId or handle the map knows. Checks the agent can
        make from its own knowledge come first (hands full, nothing to put,
        target out of the frame), so a doomed action costs no step; the
        environment's own failure message comes back with a hint otherwise.
        An ``open`` then looks inside (:meth:`look_inside`: a sweep, and a
        walk round to another face when nothing shows); ``look_inside=False``
        skips that, for a caller who opens only to put something in: an
        empty microwave shows nothing from any face, and the walk round left
        the agent where the put could not see it.
        """
        if kind not in INTERACTIONS:
            raise SessionError(f"unknown interaction {kind!r}", kind="bad_argument",
                               hint=f"one of {', '.join(INTERACTIONS)}")
        action = INTERACTIONS[kind]
        obj = self.known(key)
        if obj is None:
            if self.held is not None and key in (self.held, self.held_handle):
                raise SessionError(f"you are holding {self.held_handle}", kind="bad_argument",
                                   hint="put it somewhere first (put) to act on it")
            raise SessionError(f"{key} is not on the map", kind="unknown_object",
                               hint="look_around or explore (list_frontiers) to find it")
        handle = obj.handle
        if kind == "pickup" and self.held is not None:
            raise SessionError(f"your hand is full: you are holding {self.held_handle}", kind="bad_argument",
                               hint=f"put {self.held_handle} somewhere first")
        if kind == "put" and self.held is None:
            raise SessionError("you are not holding anything to put", kind="bad_argument",
                               hint="pickup an object first")
        if obj.object_id not in self.in_view():
            raise SessionError(f"{handle} is not in view", kind="not_in_view",
                               hint=f"navigate_to_object({handle!r}) first")
        dist = footprint_distance(obj, self.pose.x, self.pose.z)
        if dist > self.reach + 0.25:
            raise SessionError(f"{handle} is {dist:.1f} m away (reach {self.reach:g} m)", kind="not_in_view",
                               hint=f"navigate_to_object({handle!r}) first")
        if kind == "open" and obj.object_type in DEEP_OPEN_TOPS:
            return self._look_into(obj, look_inside)
        steps0 = self.steps
        # ALFRED and the paper put with forceAction=True: no receptacle-type whitelist (thor-alfred-spec §1.4)
        extra = {"forceAction": True} if kind == "put" else {}
        held_before = self.held  # the step's own inventory sync clears it after a put
        occupied_before = self.map.occupancy.copy() if kind == "open" else None
        grid_before = self.map.grid
        obs = self.step(action, objectId=obj.object_id, **extra)
        # Found open (the house started so, or the map missed it): the environment's word is the
        # news the agent wanted. Record it as open and look inside, as after opening it.
        already_open = kind == "open" and "already open" in obs.error_message.lower()
        if not obs.last_action_success and not already_open:
            raise SessionError(f"{kind} {handle} failed: {self.scrub(obs.error_message)}", kind="action_failed",
                               hint=self._failure_hint(kind, obj, obs.error_message),
                               details={"action": action, "object": handle})
        result = InteractResult(kind, action, handle, None, already=already_open)
        if kind == "pickup":
            self.map.note_held(obj.object_id)
            self.held = obj.object_id
            self.map.forget(obj.object_id)
            self.sighted_from.pop(obj.object_id, None)  # it moves with the hand
        elif kind == "put":
            self.map.note_held(None)
            self.held = None  # the frame after the put mapped it where it landed, if it shows
            if held_before is not None and self.known(held_before) is None:
                self.map.place(held_before, obj, (self.pose.x, self.pose.z), self.steps)  # remember where it went
        elif kind == "open":
            self.map.note_opened(obj.object_id)
            if look_inside and _is_receptacle(self.catalog, obj.object_type):
                self.look_inside(obj)
            if occupied_before is not None and not already_open:
                occupied_before = self.map.layer_on_grid(occupied_before, grid_before)  # the look may grow the map
                self.swing_cells[obj.object_id] = self._swing_cells(obj, occupied_before)
                self.in_the_way(recheck=[obj.object_id])
            result.seen_inside = [o.handle for o in self.map.known_objects() if o.receptacle_id == obj.object_id]
        elif kind == "slice":
            self.map.forget(obj.object_id)  # it is pieces now; the pieces are new objects
        if kind == "close" and obj.object_id in self.swing_cells:
            freed = self.swing_cells.pop(obj.object_id)
            self.map.release(freed)
            self.in_the_way_ids.discard(obj.object_id)
            # a replay (eif show) re-applies it from here: the swing was judged over the look inside
            self.record({"event": "release", "object": obj.object_id, "cells": freed.tolist()})
        if kind in ("open", "close"):
            (self.open_now.add if kind == "open" else self.open_now.discard)(obj.object_id)
        elif kind in ("toggle_on", "toggle_off"):
            (self.toggled_on.add if kind == "toggle_on" else self.toggled_on.discard)(obj.object_id)
        result.held = self.held_handle
        result.steps = self.steps - steps0
        result.new_objects = self.new_objects()
        return result

    def _look_into(self, obj: KnownObject, look: bool = True) -> InteractResult:
        """``open`` on a lidless container (:data:`~eif_agent.mapping.objects.DEEP_OPEN_TOPS`): no
        simulator action, a look in from above (:meth:`_look_in_from_above`).

        Why: a garbage can or a bathtub has nothing to open, yet its floor
        shows only from close by, over the rim, and things lie there: a soap
        bar in the bathroom's garbage can never showed to a search that
        walked past it twice (long_large_40:7). The map then counts it as
        looked into (``note_opened``: it is in ``MapView.searched``, and what
        shows within it lies in it), and a replay re-applies that from the
        trace's ``looked_into`` record.
        """
        steps0 = self.steps
        self.map.note_opened(obj.object_id)
        self.record({"event": "looked_into", "object": obj.object_id})
        if look:
            self._look_in_from_above(obj)
        result = InteractResult("open", "LookInside", obj.handle, self.held_handle)
        result.seen_inside = [o.handle for o in self.map.known_objects() if o.receptacle_id == obj.object_id]
        result.steps = self.steps - steps0
        result.new_objects = self.new_objects()
        return result

    def _swing_cells(self, obj: KnownObject, occupied_before: np.ndarray) -> np.ndarray:
        """Flat indices of the cells that became obstacles between just before opening ``obj`` and the
        end of its look inside, within a swing's reach of it (:data:`SWING_REACH_M`): its door or
        drawer, open.

        Why over the whole look and not the frame after the open: from where
        the agent stood, steeply looking down, that frame did not map a drawer
        at its knees; the sweep of the look did (val_long_large_s9:34). The
        window keeps out what the look's walk maps elsewhere. A close gives
        these cells back (:meth:`SemanticMap.release`).
        """
        grid = self.map.grid
        x0, z0, x1, z1 = obj.footprint
        r0, c0 = (int(v) for v in grid.to_cell(x0 - SWING_REACH_M, z0 - SWING_REACH_M))
        r1, c1 = (int(v) for v in grid.to_cell(x1 + SWING_REACH_M, z1 + SWING_REACH_M))
        near = np.zeros(grid.shape, dtype=bool)
        near[max(r0, 0):max(r1 + 1, 0), max(c0, 0):max(c1 + 1, 0)] = True
        return np.flatnonzero(near & self.map.occupancy & ~occupied_before)

    def in_the_way(self, recheck: Sequence[str] | bool = ()) -> list[str]:
        """Objects this agent opened whose open doors or drawers cut it off from floor its map knows.

        An object is in the way when freeing the cells its opening filled
        (:attr:`swing_cells`) lets the agent reach known floor it cannot
        reach now, beyond the swing itself (:data:`IN_THE_WAY_MARGIN_M` round
        those cells): three open drawers closing the passage between a bed
        and a dresser (val_long_large_s9:34). Judged on the pessimistic lattice
        (unseen floor blocks), so only floor the map has seen counts.
        Why a check and not always closing: an open door also lets the
        contents show from across the room later, which found a dish sponge
        in a cabinet looked into from its side (val_long_large_s7:37).

        The verdict is kept from the open (``recheck=[objectId]``) and
        judged again for every open object with ``recheck=True``: the
        search does so once nothing is left to explore.
        """
        ids = []
        for oid in sorted(self.open_now) if recheck is True else (recheck or ()):
            if oid in self.swing_cells and self.swing_cells[oid].size > 0:
                ids.append(oid)
            else:
                self.in_the_way_ids.discard(oid)  # no swing mapped: nothing to free
        if ids:  # the reachability runs only when some swing is to be judged
            here = (self.pose.x, self.pose.z)
            tight = self.navigator.tight_penalty
            now = self._reachable_points(self.map.occupancy, here, tight)
            for oid in ids:
                cells = self.swing_cells[oid]
                freed = self.map.occupancy.copy()
                freed.flat[cells] = False
                gained = self._reachable_points(freed, here, tight) - now
                rows, cols = np.divmod(cells, self.map.grid.cols)
                xs, zs = self.map.grid.to_world(rows, cols)
                m = IN_THE_WAY_MARGIN_M
                beyond = [p for p in gained if not (xs.min() - m <= p[0] <= xs.max() + m
                                                    and zs.min() - m <= p[1] <= zs.max() + m)]
                (self.in_the_way_ids.add if len(beyond) >= 2 else self.in_the_way_ids.discard)(oid)
        return sorted(self.in_the_way_ids & self.open_now)

    def _reachable_points(self, occupancy: np.ndarray, start: Point, tight: float | None) -> set[tuple[float, float]]:
        """Lattice points (x, z) reachable from ``start`` over floor the map has seen, with ``occupancy``."""
        ng = self.navgrid("pessimistic", occupancy)
        cost = path_cost_field(ng, start, tight_penalty=tight)
        return {(round(float(x), 3), round(float(z), 3)) for x, z in ng.points(np.isfinite(cost))}

    def inside(self, object_id: str) -> list[KnownObject]:
        """Known objects the map places inside an opened receptacle."""
        return [o for o in self.map.known_objects() if o.receptacle_id == object_id]

    def seen_inside(self, object_id: str) -> list[KnownObject]:
        """Those of :meth:`inside` in the current frame: only they show which way the receptacle opens.

        Objects remembered inside from an earlier look (or put there by the
        agent and guessed, :meth:`SemanticMap.place`) say nothing about the
        face the agent looks through now.
        """
        view = self.in_view()
        return [o for o in self.inside(object_id) if o.object_id in view]

    def sweep(self) -> None:
        """A vertical sweep without turning (60°, 30°, 0°, then back): shows shelves at every height."""
        h = self.pose.horizon
        for a in look_around_actions((60.0, 30.0, 0.0), start_horizon=h, turns=0, end_horizon=h):
            self.step(a)

    def opening_candidates(self, rec: KnownObject) -> list[float]:
        """Yaws the open face of an opened receptacle may look to, likeliest first.

        Sides with free floor in front (see :func:`side_free_fraction`) come
        first; a side the agent stands in front of wins ties, since it could
        see the object from there.
        """
        here = opening_towards(rec, self.pose)
        scored = [(side_free_fraction(self.map, rec.footprint, y), y == here, y) for y in (0.0, 90.0, 180.0, 270.0)]
        scored = [s for s in scored if s[0] >= 0.2 or s[1]]
        scored.sort(key=lambda s: (-round(s[0], 1), not s[1], s[2]))
        return [s[2] for s in scored]

    def look_inside(self, rec: KnownObject, max_walks: int = 2) -> list[KnownObject]:
        """After opening a receptacle: look in from where the agent stands, then from its likely front.

        The pose that reached a *closed* fridge may be at its side, from
        where the shelves cannot be seen. The map knows no facing, so the
        open face is judged from the free floor around it; the agent walks
        to a pose from which the inside shows through that face
        (:class:`~eif_agent.mapping.poses.Support` with the opening) and sweeps
        again, for at most ``max_walks`` candidate faces. The face that showed
        the contents (or the likeliest one) is kept in :attr:`openings`.
        """
        spec = self.catalog.get(rec.object_type) if rec.object_type in self.catalog else None
        if spec is not None and spec.opens_on_top:
            return self._look_in_from_above(rec)
        depth = min(spec.size[0], spec.size[2]) if spec is not None else THIN_FOOTPRINT_M
        viewer = self.pose  # the face on the map is the one seen from here: the body lies beyond it
        rec = replace(rec, footprint=solid_footprint(rec.footprint, viewer, depth))
        here = opening_towards(rec, self.pose)
        candidates = self.opening_candidates(rec) or [here]
        self.sweep()
        seen_here = bool(self.seen_inside(rec.object_id))
        if seen_here or rec.object_id in self.openings_seen:
            # seen from here, or its face already known from an earlier look: no walk round
            if seen_here:
                self._confirm_opening(rec, self.pose)
            return self.inside(rec.object_id)
        for yaw in [y for y in candidates if y != here][:max_walks]:
            fresh = self.known(rec.object_id) or rec
            rec = replace(fresh, footprint=solid_footprint(fresh.footprint, viewer, depth))
            if not self._walk_to_look_in(rec, yaw):
                continue
            if self.seen_inside(rec.object_id):
                self._confirm_opening(rec, self.pose)
                return self.inside(rec.object_id)
        self.openings[rec.object_id] = candidates[0]
        return self.inside(rec.object_id)

    def _look_in_from_above(self, rec: KnownObject) -> list[KnownObject]:
        """An opened Box (or a lidless can) has no front to guess: look from here, else from a pose that
        sees in over its rim.

        Why: its flaps open on top, so the pose search for its inside uses the
        open-topped rule (``Support(..., "top")``: the sight line must enter
        through the top face) and no face is recorded in :attr:`openings`
        (whose absence means "top" to :func:`infer_support`).
        """
        self.sweep()
        looked = [self.pose]
        if not self.seen_inside(rec.object_id) and self._walk_to_look_in(rec, "top"):
            looked.append(self.pose)
        for _ in range(BOX_FLOOR_LOOKS):
            floor = self._floor_look(rec, looked)
            if floor is None or not self._walk_to_look_in(rec, "top", plan=floor):
                break
            looked.append(self.pose)
        return self.inside(rec.object_id)

    def _floor_look(self, rec: KnownObject, looked: Sequence[Pose]) -> InteractionPlan | None:
        """A pose that shows the least-seen quarter of an opened box's floor better (by
        :data:`BOX_FLOOR_GAIN`) than every pose in ``looked`` did, or None once each quarter was
        seen (:data:`BOX_FLOOR_SEEN`).

        Why: something seen inside is no proof that the inside was seen. A
        pen at the far side of a box on a dresser showed from a metre away,
        while the key chain on the box floor hid behind the near rim
        (val_long_large_s7:5); boxes are deep, and from the usual distance
        only their far wall shows. Why quarters: from beside the box most of
        the floor shows, all but the strip behind the near rim, and a CD lay
        in that strip (val_long_large_s17:29); a fraction of the whole floor
        called that look good. The floor band (:data:`BOX_FLOOR_BAND_M`) is
        judged with the open-topped sight rule, from the poses looked from and
        from every pose down to :data:`BOX_FLOOR_MIN_DISTANCE_M` from the box.
        """
        intr = self.obs.intrinsics
        y0 = rec.y_range[0]
        band = (y0, min(y0 + BOX_FLOOR_BAND_M, rec.y_range[1]))
        ng = self.navgrid("optimistic")
        kw: dict[str, Any] = dict(reach=self.reach, camera_height=intr.camera_height, hfov=intr.hfov_deg,
                                  obstacle_height=self.map.height, support=Support(rec.footprint, rec.y_range, "top"))

        def seen_from(quarter: Footprint, p: Pose) -> float:
            at = (p.x, p.z)
            pose = interaction_pose(quarter, band, ng, self.map.occupancy, self.map.grid, start_xz=at, only=at,
                                    min_visible=0.0, min_distance=0.0, **kw)
            return pose.visible_fraction if pose is not None else 0.0

        quarters = footprint_quarters(rec.footprint)
        cover = [max(seen_from(q, p) for p in looked) for q in quarters]
        unseen = [i for i in sorted(range(len(quarters)), key=lambda i: (cover[i], i)) if cover[i] < BOX_FLOOR_SEEN]
        for gain in (BOX_FLOOR_GAIN, BOX_FLOOR_MIN_GAIN):
            for i in unseen:
                plan = plan_interaction(quarters[i], band, ng, self.map.occupancy, self.map.grid, self.pose,
                                        min_visible=cover[i] + gain, min_distance=BOX_FLOOR_MIN_DISTANCE_M, **kw)
                if plan is not None:
                    return plan  # the least-seen quarter some pose shows better (a corner behind the rim may show from none)
        return None

    def _walk_to_look_in(self, rec: KnownObject, opening: float | str, plan: InteractionPlan | None = None) -> bool:
        """Walk (within :data:`LOOK_INSIDE_STEP_LIMIT`) to a pose that sees into ``rec`` through
        ``opening`` (or to ``plan``'s) and sweep there; False if no such pose or the walk failed."""
        intr = self.obs.intrinsics
        if plan is None:
            plan = plan_interaction(
                rec.footprint, rec.y_range, self.navgrid("optimistic"), self.map.occupancy, self.map.grid,
                self.pose, reach=self.reach, camera_height=intr.camera_height, hfov=intr.hfov_deg,
                obstacle_height=self.map.height, support=Support(rec.footprint, rec.y_range, opening),
            )
        if plan is None:
            return False
        p = plan.pose
        ok, _ = self._walk([(p.x, p.z)], final_yaw=p.yaw, final_horizon=p.horizon, limit=LOOK_INSIDE_STEP_LIMIT)
        if ok:
            self.sweep()
        return ok

    def _next_face_guess(self, obj: KnownObject) -> None:
        """``obj`` did not show from a pose chosen through its receptacle's *guessed* open face: guess the next.

        The guess (:meth:`look_inside`, or a grazing sight line) can be wrong,
        and every pose search through a wrong face walks to the same blind
        spot (short_dev 118 walked to one nine times). A confirmed face is kept.
        """
        rid = obj.receptacle_id
        if rid is None or rid in self.openings_seen or rid not in self.openings:
            return
        rec = self.known(rid)
        if rec is None:
            return
        tried = self.faces_tried.setdefault(rid, set())
        tried.add(self.openings[rid])
        guess = self.openings[rid]
        for yaw in [y for y in self.opening_candidates(rec) if y not in tried]:
            self.openings[rid] = yaw
            if self.interaction_pose(obj) is not None:
                return  # the next likeliest face that offers a pose at all
            tried.add(yaw)
        self.openings[rid] = guess  # no other face offers one: keep the guess

    def _failure_hint(self, kind: str, obj: KnownObject, error: str) -> str:
        """A next step for the model from the environment's failure message."""
        e = error.lower()
        if "closed" in e and "open it" in e:
            return f"open({obj.handle!r}) first, then put"
        if "not a valid object type" in e:
            held = Observation.class_of(self.held) if self.held else "it"
            fits = self.catalog.receptacles_for(held)[:8]
            return f"{obj.object_type} does not take {held}; receptacles that do: {', '.join(fits) or 'none'}"
        if "not a receptacle" in e:
            return f"{obj.handle} is not a receptacle: put things on a counter, table, shelf, …"
        if "pickupable" in e:
            return f"{obj.handle} cannot be picked up"
        if "knife" in e:
            return "pickup a Knife (or ButterKnife) first, then slice"
        if "already" in e:
            return "nothing to do: it is already in that state"
        if "interactable" in e or "occluded" in e:
            return f"navigate_to_object({obj.handle!r}) again to stand where it is in view"
        if "no valid positions" in e:
            return "it is full there: choose another receptacle"
        if "must be off" in e:
            return f"toggle_off({obj.handle!r}) first"
        if "openable" in e:
            return f"{obj.handle} does not open or close"
        if "toggleable" in e:
            return f"{obj.handle} cannot be switched on or off"
        return "check the object and the state of your hand (describe_map)"

    # ------------------------------------------------------------------ walking
    def _mark(self) -> tuple[int, float, int]:
        return self.steps, self.metres, self.collisions

    def _nav_result(self, start: tuple[int, float, int], ok: bool, reason: str, target: str,
                    object_id: str | None = None) -> NavResult:
        steps0, metres0, coll0 = start
        res = NavResult(ok, reason, self.steps - steps0, self.metres - metres0, self.collisions - coll0,
                        self.pose, target, new_objects=self.new_objects())
        if object_id is not None:
            res.in_view = object_id in self.in_view()
            obj = self.known(object_id)
            if obj is not None:
                res.distance_m = footprint_distance(obj, self.pose.x, self.pose.z)
        return res

    def _walk(
        self,
        goals: Iterable[Point] | np.ndarray,
        final_yaw: float | None = None,
        final_horizon: float | None = None,
        unknown: Literal["optimistic", "pessimistic"] = "optimistic",
        limit: int = WALK_STEP_LIMIT,
        detour: bool = False,
    ) -> tuple[bool, str]:
        """Walk to the nearest goal, re-planning on collisions and when the map blocks the path.

        The package's one walk loop (:func:`~eif_agent.mapping.navigation.walk_plan`,
        which the explorer shares) on this session's map and odometry. With ``detour``,
        a re-plan whose way (walked plus left) is longer than
        ``DETOUR_FACTOR`` times the first plan plus ``DETOUR_SLACK_M``
        ends the walk: the goal lies behind something the first plan did not know.
        """
        return walk_plan(self.navigator, [(float(x), float(z)) for x, z in goals], step=self.step,
                         pose=lambda: self.pose, navgrid=lambda: self.navgrid(unknown), limit=limit,
                         final_yaw=final_yaw, final_horizon=final_horizon, detour=detour)


__all__ = [
    "INTERACTIONS",
    "TRACE_FORMAT",
    "AgentSession",
    "InteractResult",
    "JsonlTrace",
    "NavResult",
    "SessionError",
    "TraceSink",
    "cardinal",
    "footprint_distance",
    "infer_support",
    "json_safe",
    "redact",
]
