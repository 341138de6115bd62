"""``eif show TRACE --out DIR``: pictures of a run, rebuilt from its JSONL trace.

A trace (``eif run --trace``, :class:`~eif_agent.tools.session.JsonlTrace`)
holds one "start" record, one "step" record per simulator action and, when
present, tool and graph-node records (docs/traces.md). Pictures drawn from
the recorded poses alone could show the path, but not what the agent *knew*:
its map, its frames, its attention. So this module **replays** the run. The
simulator is deterministic, so rebuilding the house from the start record,
resetting a :class:`~eif_agent.envs.house.env.HouseEnv` at the recorded start
pose and re-issuing the recorded actions through a fresh
:class:`~eif_agent.tools.session.AgentSession` gives back the run's frames
and its map, fold for fold. Every replayed pose is checked against the
recorded one; a divergence (another simulator version, a different
extractor) is reported, never hidden.

The pictures (:func:`show_trace`):

- ``topdown.png``: the ground-truth plan of the house with the path, start
  and end, the frontiers the agent chose (numbered in order) and the objects
  it interacted with;
- ``map.png``: the agent's final online semantic map with the same overlays;
- ``attention.png``: how strongly each mapped cell matches the plan steps'
  targets, plus the fusion weight of every frame;
- ``run.gif``: the egocentric frame beside the growing map, every N steps;
- ``summary.json``: steps, metres, plan steps, outcome, replay check.

This is the eval layer: it may read ground truth (the house, the world),
which the agent-side session never does.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from eif_agent.errors import InvalidArgumentError, MissingDataError

if TYPE_CHECKING:  # imported where used: `eif --help` builds this parser and must stay instant
    from eif_agent.envs.base import Observation, Pose
    from eif_agent.envs.house.env import HouseEnv
    from eif_agent.envs.house.scene import House
    from eif_agent.mapping.frontiers import Frontier
    from eif_agent.mapping.grid import MapGrid
    from eif_agent.mapping.semantic_map import SemanticMap
    from eif_agent.perception.attention import RegionAttention
    from eif_agent.perception.base import FeatureExtractor
    from eif_agent.tools.session import AgentSession

#: Interaction actions and the word a picture labels them with.
INTERACTION_WORDS: dict[str, str] = {
    "PickupObject": "pickup", "PutObject": "put", "OpenObject": "open", "CloseObject": "close",
    "ToggleObjectOn": "on", "ToggleObjectOff": "off", "SliceObject": "slice",
}
#: Metres of context around the house in the GIF's map panel.
HOUSE_MARGIN_M = 0.5
#: Cells of context around what is drawn in ``map.png`` (as render_map's own crop).
MAP_MARGIN_CELLS = 10
#: GIF frames when ``every`` is not given (about this many: one every ``ceil(steps / AUTO_FRAMES)``).
AUTO_FRAMES = 60
#: Attention panels drawn at most (distinct target sets of the plan steps).
MAX_ATTENTION_PANELS = 4
#: Fields of the runner's final "result" record copied into the summary.
RESULT_KEYS = ("success", "goal_conditions_met", "goal_conditions_total", "goal_source", "status",
               "planner_calls", "controller_calls", "replans", "failures", "method", "ablation")
#: Tolerance of the replay check, in metres and degrees.
POSE_TOLERANCE = 1e-6


class TraceFormatError(InvalidArgumentError):
    """A file that is not an ``eif`` trace, or is damaged before its last line."""


# ----------------------------------------------------------------------------- reading
@dataclass
class Trace:
    """A parsed trace: the start record, the records after it, and what was wrong with the file.

    ``truncated`` is set when the last line was not complete JSON (the run was
    killed while writing it); the records up to it are kept, since
    :class:`~eif_agent.tools.session.JsonlTrace` flushes every record.
    """

    path: Path
    header: dict[str, Any]
    records: list[dict[str, Any]]
    truncated: bool = False
    warnings: list[str] = field(default_factory=list)

    @property
    def steps(self) -> list[dict[str, Any]]:
        return [r for r in self.records if r.get("event") == "step"]

    @property
    def nodes(self) -> list[dict[str, Any]]:
        return [r for r in self.records if r.get("event") == "node"]


def read_trace(path: str | Path) -> Trace:
    """Parse a JSONL trace; the last run in the file when several were appended to it.

    Raises :class:`TraceFormatError` naming the line for anything that is not
    a trace: a line before the last that is not a JSON object, no "start"
    record, a step record without an action or pose. A partial last line is
    what an interrupted run leaves, so it is dropped with a warning instead.
    """
    from eif_agent.tools.session import TRACE_FORMAT

    path = Path(path)
    if not path.is_file():
        raise MissingDataError(f"no trace at {path}", hint="write one with `eif run ... --trace PATH`")
    lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    while lines and not lines[-1].strip():
        lines.pop()
    records: list[tuple[int, dict[str, Any]]] = []
    truncated = False
    for n, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
        except json.JSONDecodeError as exc:
            if n == len(lines) and records:
                truncated = True
                break
            raise TraceFormatError(f"{path}:{n}: not a JSON line ({exc.msg} at column {exc.colno})",
                                   hint="a trace is one JSON object per line, written by `eif run --trace`") from exc
        if not isinstance(rec, dict) or not isinstance(rec.get("event"), str):
            raise TraceFormatError(f"{path}:{n}: not a trace record (a JSON object with an \"event\" field)",
                                   hint="a trace is written by `eif run --trace` (tools/session.py JsonlTrace)")
        records.append((n, rec))
    starts = [i for i, (_, r) in enumerate(records) if r["event"] == "start"]
    if not starts:
        where = f"{path}:{records[0][0]}" if records else str(path)
        raise TraceFormatError(f"{where}: no \"start\" record, so this is not an agent trace",
                               hint="the first record of a trace is the session's start (AgentSession.start)")
    warnings: list[str] = []
    if len(starts) > 1:
        warnings.append(f"{len(starts)} runs were appended to this file; showing the last (line {records[starts[-1]][0]})")
    if truncated:
        warnings.append(f"line {len(lines)} is incomplete (an interrupted run): showing the records before it")
    first = starts[-1]
    for n, rec in records[first + 1:]:
        if rec["event"] == "step" and (not isinstance(rec.get("action"), str) or not isinstance(rec.get("pose"), dict)):
            raise TraceFormatError(f"{path}:{n}: a step record needs \"action\" and \"pose\"",
                                   hint="was this trace edited by hand?")
    header = records[first][1]
    if header.get("format") not in (None, TRACE_FORMAT):
        warnings.append(f"trace format {header.get('format')!r}, this reader knows {TRACE_FORMAT!r}")
    return Trace(path, header, [r for _, r in records[first + 1:]], truncated, warnings)


# ----------------------------------------------------------------------------- replay
@dataclass
class PlanStepInfo:
    """One plan step as a node record gave it, and the classes it is about."""

    index: int
    text: str
    action: str
    targets: tuple[str, ...]
    step: int  # simulator steps before it was planned


@dataclass
class ChosenFrontier:
    """A frontier the agent chose to walk to; ``exact`` is False when it was placed at the walk's end."""

    order: int
    frontier_id: int
    xz: tuple[float, float]
    step: int
    exact: bool


@dataclass
class Interaction:
    """One interaction action: what, on which object, where the object stood, whether it worked."""

    step: int
    action: str
    object_id: str
    object_type: str
    handle: str
    xz: tuple[float, float] | None
    success: bool
    held: str | None = None  # for a put: the handle of what was put

    @property
    def label(self) -> str:
        """``pickup Apple_1``, ``put Apple_1 in Fridge_1``."""
        if self.action == "PutObject" and self.held:
            return f"put {self.held} in/on {self.handle}"
        return f"{INTERACTION_WORDS[self.action]} {self.handle}"


@dataclass
class Replay:
    """What re-issuing a trace's actions gave: the session at the end and what was seen on the way."""

    trace: Trace
    house: House
    env: HouseEnv
    session: AgentSession
    poses: list[Pose]  # replayed, index 0 = the start
    recorded: list[Pose]  # from the trace, index 0 = the start
    divergences: list[dict[str, Any]] = field(default_factory=list)
    plan_steps: list[PlanStepInfo] = field(default_factory=list)
    chosen: list[ChosenFrontier] = field(default_factory=list)
    interactions: list[Interaction] = field(default_factory=list)
    weights: list[float] = field(default_factory=list)  # fusion weight w_i of each step's frame
    status: str | None = None
    instruction: str | None = None
    result: dict[str, Any] = field(default_factory=dict)  # the runner's "result" record (goal check), if any
    features_note: str = ""  # why the replay has no features, when it has none
    gif_frames: list[np.ndarray] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    @property
    def matched(self) -> bool:
        """Whether every replayed pose and success flag equals the recorded one."""
        return not self.divergences


def _house_of(trace: Trace, house: House | Mapping[str, Any] | int | None) -> House:
    """The house to replay in: the caller's, else the start record's ``scene``."""
    from eif_agent.envs.house.scene import House

    if house is None:
        scene = trace.header.get("scene")
        if scene is None:
            raise MissingDataError(
                f"{trace.path}: the start record holds no house (\"scene\"), so the run cannot be replayed",
                hint="pass the house: `eif show TRACE --house SEED` or `--episode FILE:INDEX` "
                     "(and pass scene=house to AgentSession.start when writing traces)")
        house = scene
    if isinstance(house, House):
        return house
    if isinstance(house, bool):
        raise InvalidArgumentError("house must be a House, a house dict or a procedural seed")
    if isinstance(house, int):
        from eif_agent.envs.house.procedural import generate_house

        return generate_house(house)
    try:
        return House.from_dict(dict(house))
    except (KeyError, TypeError, ValueError) as exc:
        raise TraceFormatError(f"{trace.path}: the start record's scene is not a house ({exc!r})") from exc


def _extractor_of(header: Mapping[str, Any], extractor: FeatureExtractor | None,
                  features: bool) -> tuple[FeatureExtractor | None, str]:
    """The extractor to replay with and, when there is none, why (for titles and the summary).

    The offline extractors are rebuilt from the start record's class name;
    OpenCLIP needs its weights, so it must be passed in.
    """
    if not header.get("features"):
        return None, "the run had no features (the \"No Feature\" map)"
    if not features:
        return None, "features were switched off for the replay"
    want = header.get("extractor") or {}
    dim = want.get("dim")
    if extractor is None:
        name = want.get("class")
        if name == "HashingTextFeatures":
            from eif_agent.perception.text_features import HashingTextFeatures

            extractor = HashingTextFeatures(int(dim or 64))
        elif name == "SentenceEncoderFeatures":
            from eif_agent.perception.text_features import SentenceEncoderFeatures

            extractor = SentenceEncoderFeatures()
        else:
            return None, f"the run's extractor {name or '(unnamed)'} cannot be rebuilt here: pass extractor="
    if dim is not None and int(extractor.dim) != int(dim):
        return None, f"the extractor has {extractor.dim} dims, the run's had {dim}"
    return extractor, ""


def _pose(d: Mapping[str, Any]) -> Pose:
    from eif_agent.envs.base import Pose

    return Pose.from_dict(dict(d))


def _same_pose(a: Pose, b: Pose) -> bool:
    return all(abs(u - v) <= POSE_TOLERANCE for u, v in
               ((a.x, b.x), (a.z, b.z), (a.yaw % 360.0, b.yaw % 360.0), (a.horizon, b.horizon)))


def _step_targets(step: Mapping[str, Any]) -> tuple[str, ...]:
    """The classes a plan step is about (its target, receptacle and alternatives), handles made classes."""
    from eif_agent.models.base import handle_class

    names = [step.get("target"), step.get("receptacle"), *(step.get("alternatives") or [])]
    return tuple(dict.fromkeys(handle_class(str(n)) for n in names if n))


def _plan_step_of(rec: Mapping[str, Any]) -> Mapping[str, Any] | None:
    """The plan step a planner record carries, under whichever key it was written.

    graphs/builder.py writes it as ``step=``, which the session's own step
    counter (also ``step``) gives way to; ``plan_step`` / ``current_step``
    are read too, so a renamed field keeps working.
    """
    for key in ("plan_step", "current_step", "step"):
        v = rec.get(key)
        if isinstance(v, Mapping):
            return v
    return None


def _action_of(rec: Mapping[str, Any]) -> Mapping[str, Any] | None:
    """The controller's decision in a node record: a dict ``action``/``last_action``, or an act record's fields."""
    for key in ("last_action", "action"):
        v = rec.get(key)
        if isinstance(v, Mapping) and v.get("kind"):
            return v
    if isinstance(rec.get("action"), str):  # act: action=kind, target=, frontier_id=
        return {"kind": rec["action"], "target": rec.get("target"), "frontier_id": rec.get("frontier_id")}
    return None


@dataclass
class _Event:
    """A non-step record placed at the number of steps done when it happened."""

    position: int
    order: int
    record: dict[str, Any]
    explore_start: bool = False


def _schedule(records: Sequence[dict[str, Any]]) -> tuple[list[dict[str, Any]], list[_Event]]:
    """Step records in order, and the other records keyed by how many steps preceded them.

    A ``navigate_to_frontier`` tool record is written after its walk; its
    frontier was chosen ``steps`` actions earlier, so it is moved back there.
    """
    steps: list[dict[str, Any]] = []
    events: list[_Event] = []
    for i, rec in enumerate(records):
        ev = rec.get("event")
        if ev == "step":
            steps.append(rec)
            continue
        pos = len(steps)
        if ev == "tool" and rec.get("tool") == "navigate_to_frontier":
            walked = (rec.get("artifact") or rec.get("details") or {}).get("steps")
            pos = max(0, pos - int(walked or 0))
            events.append(_Event(pos, i, rec, explore_start=True))
        else:
            events.append(_Event(pos, i, rec))
    events.sort(key=lambda e: (e.position, e.order))
    return steps, events


class _Replayer:
    """Re-issues a trace's actions through a fresh session, mirroring what the run did between them."""

    def __init__(self, trace: Trace, house: House, extractor: FeatureExtractor | None, note: str,
                 every: int, gif: bool, log: Callable[[str], None] | None) -> None:
        from eif_agent.envs.house.env import HouseEnv
        from eif_agent.mapping.config import MapConfig
        from eif_agent.perception.attention import RegionAttention
        from eif_agent.tools.session import AgentSession

        h = trace.header
        frame = h.get("frame") or {}
        self.trace = trace
        self.log = log
        self.every = max(1, int(every))
        self.gif = gif
        width, height = int(frame.get("width", 224)), int(frame.get("height", 224))
        kwargs: dict[str, Any] = {}
        if "hfov_deg" in frame:
            kwargs["hfov_deg"] = float(frame["hfov_deg"])
        if "camera_height" in frame:
            kwargs["camera_height"] = float(frame["camera_height"])
        self.env = HouseEnv(width, height, **kwargs)
        start = _pose(h["pose"])
        obs = self.env.reset(house, pose=start)
        config = MapConfig.from_dict(dict(h["map_config"])) if h.get("map_config") else None
        if config is not None and extractor is None and config.features:
            config = replace(config, features=False)
        att = h.get("attention")
        attention = None
        if extractor is not None and att:
            attention = RegionAttention(extractor, mode=att.get("mode", "mean"),
                                        logit_scale=att.get("logit_scale"), seed=int(att.get("seed", 0)))
        self.session = AgentSession.start(
            self.env, obs, extractor=extractor, attention=attention, config=config,
            agent_radius=float(h.get("agent_radius", 0.2)), seed=int(h.get("seed", 0)))
        self.session.reach = float(h.get("reach", self.session.reach))
        self.session.targets = tuple(h.get("targets") or ())
        self.replay = Replay(trace, house, self.env, self.session, [obs.pose], [start], features_note=note)
        if not _same_pose(obs.pose, start):
            self._diverged(0, "reset", start, obs.pose)
        self.replay.instruction = h.get("instruction")
        self.last_action: dict[str, Any] | None = None
        self.pending_end: list[ChosenFrontier] = []  # placed at the walk's end, once it ends
        self.gif_scale: int | None = None  # set by the first frame, then kept: every frame has one size
        self.plan_text = ""

    # ------------------------------------------------------------------ events
    def _diverged(self, step: int, action: str, want: Pose, got: Pose, success: tuple[bool, bool] | None = None) -> None:
        d: dict[str, Any] = {"step": step, "action": action, "recorded": want.to_dict(), "replayed": got.to_dict()}
        if success is not None:
            d["recorded_success"], d["replayed_success"] = success
        if not self.replay.divergences and self.log:
            self.log(f"warning: the replay diverges at step {step} ({action}): recorded {want}, replayed {got}")
        self.replay.divergences.append(d)

    def _choose(self, frontier_id: int, record: Mapping[str, Any]) -> None:
        """A frontier choice: its centroid from the replayed tracker (or the record), else the walk's end."""
        s = self.session
        s.frontiers()
        found = {f.id: f for f in s.last_frontiers}
        given = record.get("frontier") if isinstance(record.get("frontier"), Mapping) else None
        n = len(self.replay.chosen) + 1
        if given and given.get("centroid_xz"):
            xz = (float(given["centroid_xz"][0]), float(given["centroid_xz"][1]))
            c = ChosenFrontier(n, frontier_id, xz, s.steps, True)
        elif frontier_id in found:
            x, z = found[frontier_id].centroid_xz
            c = ChosenFrontier(n, frontier_id, (float(x), float(z)), s.steps, True)
        else:
            c = ChosenFrontier(n, frontier_id, (s.pose.x, s.pose.z), s.steps, False)
            self.pending_end.append(c)
            self.replay.warnings.append(
                f"frontier {frontier_id} (choice {n}) is not among the replayed frontiers; placed at the walk's end")
        self.replay.chosen.append(c)
        if frontier_id in found:  # navigate_to_frontier counts the attempt only for a frontier it knows
            s.count_frontier_walk(found[frontier_id])

    def _node(self, rec: Mapping[str, Any]) -> None:
        """A graph node record (graphs/builder.py ``_trace``): plan step, decision, targets.

        The planner and controller read the frontiers before they decide
        (``_view``), which updates the session's frontier tracker; the replay
        makes the same calls at the same points, so its frontier ids are the
        run's and a chosen id can be looked up.
        """
        s = self.session
        node = rec.get("node")
        if isinstance(rec.get("targets"), list):
            s.targets = tuple(str(t) for t in rec["targets"])
        if node in ("planner", "controller"):
            s.frontiers()
        plan = _plan_step_of(rec) if node == "planner" else None
        if plan is not None and plan.get("text"):
            info = PlanStepInfo(int(plan.get("index", len(self.replay.plan_steps) + 1)), str(plan["text"]),
                                str(plan.get("action", "")), _step_targets(plan), s.steps)
            last = self.replay.plan_steps[-1] if self.replay.plan_steps else None
            if last is None or (last.index, last.text) != (info.index, info.text):
                self.replay.plan_steps.append(info)
            self.plan_text = info.text
            if plan.get("done") or plan.get("action") == "done":
                self.replay.status = self.replay.status or "done"
        action = _action_of(rec)
        if action is None:
            return
        # the controller's record is the decision; an act record repeats it after running it,
        # so it counts only when the trace has no controller record for that action
        decision = node == "controller" or (node == "act" and self.last_action is None)
        if decision and action.get("kind") == "explore" and action.get("frontier_id") is not None:
            self._choose(int(action["frontier_id"]), rec)
        self.last_action = dict(action) if node == "controller" else None

    def _tool(self, ev: _Event) -> None:
        """A toolkit record (chat agents): frontier listings and walks re-query the tracker."""
        rec = ev.record
        name = rec.get("tool")
        if name == "list_frontiers":
            self.session.frontiers()
        elif name == "navigate_to_frontier" and ev.explore_start:
            fid = (rec.get("args") or {}).get("frontier_id")
            if fid is not None:
                self._choose(int(fid), rec)

    def _event(self, ev: _Event) -> None:
        kind = ev.record.get("event")
        if kind == "node":
            self._node(ev.record)
        elif kind == "tool":
            self._tool(ev)
        elif kind == "release" and isinstance(ev.record.get("cells"), list):  # a close gave its door's cells back
            self.session.map.release(np.asarray(ev.record["cells"], dtype=np.int64))
        elif kind == "looked_into" and isinstance(ev.record.get("object"), str):  # an "open" of a lidless can
            self.session.map.note_opened(ev.record["object"])
        elif kind == "targets" and isinstance(ev.record.get("targets"), list):
            self.session.targets = tuple(str(t) for t in ev.record["targets"])
        elif kind == "episode":  # eif eval: which benchmark episode this is
            rec = ev.record
            if rec.get("instruction"):
                self.replay.instruction = str(rec["instruction"])
            self.replay.result.update({k: rec[k] for k in ("split", "index", "method", "ablation") if k in rec})
        elif kind in ("result", "end"):
            rec = ev.record
            if rec.get("status"):
                self.replay.status = str(rec["status"])
            if rec.get("instruction"):
                self.replay.instruction = str(rec["instruction"])
            self.replay.result.update({k: rec[k] for k in RESULT_KEYS if k in rec})
            goal = rec.get("goal")
            if isinstance(goal, Mapping):  # eif eval's record: the goal check and the failure cause
                self.replay.result.update({
                    "success": bool(goal.get("success")), "goal_conditions_met": goal.get("met"),
                    "goal_conditions_total": goal.get("total"), "goal_rules": goal.get("rules"),
                    "failure": rec.get("failure")})
                if not rec.get("status"):
                    self.replay.status = f"failed: {rec['failure']}" if rec.get("failure") else "done"

    # ------------------------------------------------------------------ steps
    def _step(self, rec: Mapping[str, Any]) -> None:
        from eif_agent.envs.base import Observation

        s, env = self.session, self.env
        action, args = str(rec["action"]), dict(rec.get("args") or {})
        oid = args.get("objectId")
        where = None
        if action in INTERACTION_WORDS and isinstance(oid, str) and oid in env.world.objects:
            o = env.world.objects[oid]
            where = (float(o.x), float(o.z))
        held = (s.map.objects.to_dict()["handles"].get(s.held) if action == "PutObject" and s.held else None)
        n_weights = len(s.attention.weights) if s.attention is not None else 0
        obs = s.step(action, **args)
        if s.attention is not None and len(s.attention.weights) > n_weights:
            self.replay.weights.append(float(s.attention.weights[-1]))
        elif s.extractor is not None and s.map.config.features:
            self.replay.weights.append(1.0)
        if obs.last_action_success and isinstance(oid, str):
            self._after_interaction(action, oid)  # what AgentSession.interact does after its step
        if action in INTERACTION_WORDS and isinstance(oid, str):
            # the map's handle if it has one; never handle_of, which would assign one and shift later handles
            handles: dict[str, str] = s.map.objects.to_dict()["handles"]
            otype = Observation.class_of(oid)
            self.replay.interactions.append(Interaction(s.steps, action, oid, otype, handles.get(oid, otype),
                                                        where, bool(obs.last_action_success), held))
        want = _pose(rec["pose"])
        self.replay.poses.append(obs.pose)
        self.replay.recorded.append(want)
        ok = rec.get("success")
        if not _same_pose(obs.pose, want) or (isinstance(ok, bool) and ok != obs.last_action_success):
            self._diverged(s.steps, action, want, obs.pose, None if not isinstance(ok, bool)
                           else (ok, bool(obs.last_action_success)))
        if self.gif and (s.steps % self.every == 0):
            self.replay.gif_frames.append(self._gif_frame(obs, action))

    def _after_interaction(self, action: str, oid: str) -> None:
        """The map bookkeeping :meth:`AgentSession.interact` does after a successful interaction.

        Keep in step with tools/session.py: a pickup forgets the object and
        holds it, a put empties the hand, an open marks the receptacle opened,
        a slice forgets the whole object; open and toggle states are tracked.
        """
        s = self.session
        if action == "PickupObject":
            s.map.note_held(oid)
            s.held = oid
            s.map.forget(oid)
        elif action == "PutObject":
            s.map.note_held(None)
            s.held = None
        elif action == "OpenObject":
            s.map.note_opened(oid)
            s.open_now.add(oid)
        elif action == "CloseObject":
            s.open_now.discard(oid)
        elif action == "SliceObject":
            s.map.forget(oid)
        elif action in ("ToggleObjectOn", "ToggleObjectOff"):
            (s.toggled_on.add if action == "ToggleObjectOn" else s.toggled_on.discard)(oid)

    def _gif_frame(self, obs: Observation, action: str) -> np.ndarray:
        s = self.session
        box, scale = _house_box(s.map.grid, self.replay.house)  # on this frame's grid: the map may have grown
        if self.gif_scale is None:
            self.gif_scale = scale
        panel = _map_panel(s.map, box, self.gif_scale, [(p.x, p.z) for p in self.replay.poses],
                           s.pose, self.replay.chosen, labels=False)
        caption = f"step {s.steps}  {action}" + (f"  ·  {self.plan_text}" if self.plan_text else "")
        return _side_by_side(obs.rgb, panel, caption)

    def run(self) -> Replay:
        steps, events = _schedule(self.trace.records)
        k = 0
        if self.gif:
            self.replay.gif_frames.append(self._gif_frame(self.session.obs, "start"))
        for i, rec in enumerate(steps):
            while k < len(events) and events[k].position <= i:
                self._event(events[k])
                k += 1
            self._step(rec)
            if self.log and (i + 1) % 100 == 0:
                self.log(f"  replayed {i + 1}/{len(steps)} steps")
        while k < len(events):
            self._event(events[k])
            k += 1
        self._place_pending()
        if self.gif and self.session.steps % self.every:
            self.replay.gif_frames.append(self._gif_frame(self.session.obs, steps[-1]["action"] if steps else "start"))
        return self.replay

    def _place_pending(self) -> None:
        """Choices whose frontier the replay did not know: the position where that walk stopped.

        The walk after a choice ends where the agent stood longest before the
        next choice (a walk, then a look-around in place), i.e. at the last
        pose before the next choice, or the end of the run.
        """
        chosen = self.replay.chosen
        poses = self.replay.poses
        for c in self.pending_end:
            nxt = next((d.step for d in chosen if d.order > c.order), len(poses) - 1)
            p = poses[min(max(nxt, 0), len(poses) - 1)]
            c.xz = (p.x, p.z)
        self.pending_end.clear()


def replay_trace(
    trace: Trace | str | Path,
    *,
    extractor: FeatureExtractor | None = None,
    house: House | Mapping[str, Any] | int | None = None,
    features: bool = True,
    every: int | None = None,
    gif: bool = False,
    log: Callable[[str], None] | None = None,
) -> Replay:
    """Re-issue a trace's actions in its house and return the replayed session and what it saw.

    ``extractor`` is rebuilt from the start record when it is one of the
    offline extractors (and ``features``); pass the run's own for others.
    ``gif`` collects an animation frame every ``every`` steps.
    """
    trace = trace if isinstance(trace, Trace) else read_trace(trace)
    h = _house_of(trace, house)
    ext, note = _extractor_of(trace.header, extractor, features)
    n = len(trace.steps)
    every = every or max(1, math.ceil(n / AUTO_FRAMES))
    replay = _Replayer(trace, h, ext, note, every, gif, log).run()
    replay.warnings[:0] = trace.warnings
    if replay.divergences:
        d = replay.divergences[0]
        replay.warnings.append(f"the replay diverges from the recorded poses at step {d['step']} ({d['action']}); "
                               f"{len(replay.divergences)} steps differ")
    return replay


# ----------------------------------------------------------------------------- drawing helpers
def _font(size: int) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    return ImageFont.load_default(size=size)


def _box_of(grid: MapGrid, x0: float, z0: float, x1: float, z1: float, margin: int = 0) -> tuple[int, int, int, int]:
    """(r0, r1, c0, c1), half-open, of a world rectangle in the grid's cells; it may run past the
    grid (:func:`_window` fills what lies outside as unseen)."""
    ra, ca = grid.to_cell(x0, z0)
    rb, cb = grid.to_cell(x1, z1)
    return int(ra) - margin, int(rb) + margin + 1, int(ca) - margin, int(cb) + margin + 1


def _window(a: np.ndarray, box: tuple[int, int, int, int], fill: object) -> np.ndarray:
    """``a[r0:r1, c0:c1]`` where the box may run past ``a``'s edges: cells outside are ``fill``."""
    r0, r1, c0, c1 = box
    if r0 >= 0 and c0 >= 0 and r1 <= a.shape[0] and c1 <= a.shape[1]:
        return a[r0:r1, c0:c1]
    out = np.full((r1 - r0, c1 - c0, *a.shape[2:]), fill, a.dtype)
    rs, re, cs, ce = max(r0, 0), min(r1, a.shape[0]), max(c0, 0), min(c1, a.shape[1])
    if rs < re and cs < ce:
        out[rs - r0:re - r0, cs - c0:ce - c0] = a[rs:re, cs:ce]
    return out


def _house_box(grid: MapGrid, house: House, target_px: int = 360) -> tuple[tuple[int, int, int, int], int]:
    """The GIF's fixed map window (the house plus a margin) and a scale that makes it ~``target_px`` wide.

    The window is the house's, not the grid's: a map that grows keeps the
    same window (a frame from before the growth shows the rest as unseen)."""
    x0, z0, x1, z1 = house.bounds
    m = HOUSE_MARGIN_M
    box = _box_of(grid, x0 - m, z0 - m, x1 + m, z1 + m)
    side = max(box[1] - box[0], box[3] - box[2], 1)
    return box, max(1, int(round(target_px / side)))


def _map_box(m: SemanticMap, points: Iterable[tuple[float, float]]) -> tuple[int, int, int, int]:
    """Explored cells and the given points, plus :data:`MAP_MARGIN_CELLS` (what render_map's crop does)."""
    rows = np.flatnonzero(m.explored.any(axis=1))
    cols = np.flatnonzero(m.explored.any(axis=0))
    rs, cs = ([int(rows[0]), int(rows[-1])], [int(cols[0]), int(cols[-1])]) if rows.size else ([], [])
    for x, z in points:
        r, c = m.grid.to_cell(x, z)
        rs.append(int(r))
        cs.append(int(c))
    if not rs:
        return 0, m.grid.rows, 0, m.grid.cols
    g, k = m.grid, MAP_MARGIN_CELLS
    return max(min(rs) - k, 0), min(max(rs) + k + 1, g.rows), max(min(cs) - k, 0), min(max(cs) + k + 1, g.cols)


def _sub(grid: MapGrid, box: tuple[int, int, int, int]) -> MapGrid:
    from eif_agent.mapping.grid import MapGrid

    r0, r1, c0, c1 = box
    return MapGrid(grid.x0 + c0 * grid.resolution, grid.z0 + r0 * grid.resolution, r1 - r0, c1 - c0, grid.resolution)


def _markers(sub: MapGrid, chosen: Sequence[ChosenFrontier]) -> list[Frontier]:
    """The chosen frontiers as render_map frontiers: numbered circles, no cells (they are explored now)."""
    from eif_agent.mapping.frontiers import Frontier

    out = []
    for c in chosen:
        r, col = sub.to_cell(*c.xz)
        out.append(Frontier(c.frontier_id, str(c.order), c.xz, (int(r), int(col)), np.zeros((0, 2), np.int64), 0))
    return out


def _px(sub: MapGrid, scale: int, x: float, z: float) -> tuple[float, float]:
    """World (x, z) -> pixel (u, v) of a render_map(crop=False) picture of ``sub``."""
    return (x - sub.x0) / sub.resolution * scale, (sub.rows - (z - sub.z0) / sub.resolution) * scale


def _map_panel(
    m: SemanticMap,
    box: tuple[int, int, int, int],
    scale: int,
    path: Sequence[tuple[float, float]],
    pose: Pose | None,
    chosen: Sequence[ChosenFrontier] = (),
    attention: np.ndarray | None = None,
    labels: bool = True,
    start: tuple[float, float] | None = None,
    objects: bool = True,
) -> np.ndarray:
    """render_map on a fixed window of the map (so GIF frames line up), with a start marker.

    ``objects=False`` leaves out the category colours and object squares, so
    an attention heat map is not hidden under them.
    """
    from eif_agent.mapping.render import render_map

    sub = _sub(m.grid, box)
    img = render_map(
        _window(m.explored, box, False), _window(m.occupancy, box, False), sub,
        category=_window(m.category, box, -1) if objects else None, class_names=m.class_names,
        frontiers=_markers(sub, chosen), agent_pose=None if pose is None else (pose.x, pose.z, pose.yaw),
        path=path, attention=None if attention is None else _window(attention, box, 0),
        known_objects=m.known_objects() if objects else (), crop=False, scale=scale, object_labels=labels,
    )
    if start is not None:
        pil = Image.fromarray(img)
        u, v = _px(sub, scale, *start)
        rad = max(4.0, 0.12 / sub.resolution * scale)
        ImageDraw.Draw(pil).rectangle([u - rad, v - rad, u + rad, v + rad], fill=(40, 170, 60), outline=(0, 0, 0))
        img = np.asarray(pil)
    return img


def _side_by_side(rgb: np.ndarray, panel: np.ndarray, caption: str) -> np.ndarray:
    """The egocentric frame scaled to the map panel's height, the panel, a caption strip above."""
    h = panel.shape[0]
    ego = Image.fromarray(np.ascontiguousarray(rgb)).resize(
        (max(1, round(rgb.shape[1] * h / rgb.shape[0])), h), Image.Resampling.BILINEAR)
    gap = 6
    bar = 22
    canvas = Image.new("RGB", (ego.width + gap + panel.shape[1], h + bar), (30, 30, 34))
    canvas.paste(ego, (0, bar))
    canvas.paste(Image.fromarray(panel), (ego.width + gap, bar))
    draw = ImageDraw.Draw(canvas)
    text = caption if len(caption) <= 110 else caption[:107] + "..."
    draw.text((6, bar // 2), text, fill=(240, 240, 240), font=_font(13), anchor="lm")
    return np.asarray(canvas)


def attention_heat(m: SemanticMap, attention: RegionAttention, targets: Sequence[str]) -> np.ndarray:
    """How well each mapped cell's stored feature matches ``targets``: RegionAttention's score, per cell.

    Why this and not a stored layer: the map keeps no attention layer; a
    frame's weight ``w_i`` only sets how much that frame overwrites the
    feature rows S of the cells it saw (``S ← (1−w)·S + w·F``). What the
    attention *does* to the map shows in S itself, so the picture scores
    every row of S as :meth:`RegionAttention.score` scores a frame: the
    softmax over the three prompts' scaled cosines, ``L_dec``'s share,
    times the row's norm (capped at 1), so rows that faded (seen empty
    since) fade here too. Cells without a feature row are 0.
    """
    from eif_agent.perception.base import normalize

    heat = np.zeros(m.grid.shape, np.float32)
    if not m.feature_dim or not m.n_feature_rows or not targets:
        return heat
    rows = m.feature_rows()
    norms = np.linalg.norm(rows, axis=1)
    prompts = attention.prompt_features(targets)
    logits = attention.logit_scale * (normalize(rows) @ prompts.T)
    logits -= logits.max(axis=1, keepdims=True)
    p = np.exp(logits)
    c = p[:, 0] / p.sum(axis=1)
    r, col = m.feature_cells()
    heat[r, col] = (c * np.minimum(norms, 1.0)).astype(np.float32)
    return heat


def _stretch(m: SemanticMap, heat: np.ndarray) -> tuple[np.ndarray, float, float]:
    """The heat above the median over the map's feature cells, scaled to [0, 1]; and (median, max).

    Why: the attention score of any object against "one of either a mug"
    sits well above "nothing" (c ≈ 0.6 for most objects with the sentence
    encoder, 0.8 for mugs), so drawn as it is every object glows alike. What
    a reader wants is which cells stand out, i.e. the upper half.
    """
    r, c = m.feature_cells()
    vals = heat[r, c] if len(r) else np.zeros(0, np.float32)
    if not vals.size or float(vals.max()) <= 0:
        return heat, 0.0, 0.0
    mid, top = float(np.median(vals)), float(vals.max())
    shown = np.clip((heat - mid) / max(top - mid, 1e-6), 0.0, 1.0).astype(np.float32)
    return shown, mid, top


# ----------------------------------------------------------------------------- the pictures
def _title(replay: Replay) -> str:
    h = replay.house.house_id
    what = f"{replay.instruction!r}  " if replay.instruction else ""
    res = replay.result
    goal = ""
    if "success" in res:
        met = (f" ({res['goal_conditions_met']}/{res['goal_conditions_total']} goal conditions)"
               if "goal_conditions_met" in res else "")
        goal = f", {'goal achieved' if res['success'] else 'goal NOT achieved'}{met}"
    return f"{h}: {what}{replay.status or 'outcome unknown'}{goal}"


def draw_topdown_png(replay: Replay, out: Path) -> Path:
    """The ground-truth plan with the path, start/end, chosen frontiers and interactions."""
    import matplotlib.pyplot as plt
    from matplotlib.text import OffsetFrom

    from eif_agent.envs.house.topdown import draw_topdown

    path = [(p.x, p.z) for p in replay.poses]
    ax = draw_topdown(replay.env.world, pose=replay.poses[-1], path=path, title=_title(replay))
    sx, sz = path[0]
    ax.plot([sx], [sz], "s", color="#2e7d32", ms=9, mec="black", zorder=9)
    ax.annotate("start", (sx, sz), xytext=(6, -12), textcoords="offset points", fontsize=7, color="#1b5e20",
                zorder=9, fontweight="bold")
    ex, ez = path[-1]
    ax.annotate("end", (ex, ez), xytext=(6, 6), textcoords="offset points", fontsize=7, color="#b71c1c",
                zorder=9, fontweight="bold")
    for c in replay.chosen:
        x, z = c.xz
        ax.plot([x], [z], "o", color="#00e5ff", ms=11, mec="black", alpha=0.95 if c.exact else 0.55, zorder=9)
        ax.text(x, z, str(c.order), ha="center", va="center", fontsize=7, fontweight="bold", zorder=10)
    done = [i for i in replay.interactions if i.success and i.xz is not None]
    placed: list[tuple[float, float]] = []
    for k, it in enumerate(done, 1):
        x, z = it.xz  # type: ignore[misc]
        # an open, a pickup and a put often happen at one fridge: stack their labels above the first
        near = [(px, pz) for px, pz in placed if math.hypot(px - x, pz - z) < 1.0]
        base = near[0] if near else (x, z)
        placed.append((x, z))
        ax.plot([x], [z], "*", color="#ffd600", ms=12, mec="black", zorder=9)
        ax.annotate(f"{k}. {it.label}", (x, z), xytext=(12, 10 + 13 * len(near)),
                    textcoords=OffsetFrom(ax.transData, base), fontsize=7, zorder=10,
                    bbox={"boxstyle": "round,pad=0.15", "fc": "#fff8c4", "alpha": 0.9, "lw": 0.4},
                    arrowprops={"arrowstyle": "-", "lw": 0.5})
    fig = ax.figure
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def draw_map_png(replay: Replay, out: Path, scale: int = 3) -> Path:
    """The agent's final map (what it knew) with its path, start and chosen frontiers."""
    m = replay.session.map
    path = [(p.x, p.z) for p in replay.poses]
    box = _map_box(m, [*path, *(c.xz for c in replay.chosen)])
    img = _map_panel(m, box, scale, path, replay.poses[-1], replay.chosen, start=path[0])
    Image.fromarray(img).save(out)
    return out


def _attention_sets(replay: Replay) -> list[tuple[str, tuple[str, ...]]]:
    """(caption, targets) for each distinct target set of the plan steps, in plan order."""
    seen: dict[tuple[str, ...], str] = {}
    for st in replay.plan_steps:
        if st.targets and st.targets not in seen:
            seen[st.targets] = st.text
    if not seen:
        kinds = tuple(dict.fromkeys(i.object_type for i in replay.interactions if i.success))
        if kinds:
            seen[kinds] = "the objects it interacted with (no plan steps in the trace)"
    sets = [(text, t) for t, text in seen.items()]
    return sets[-MAX_ATTENTION_PANELS:] if len(sets) > MAX_ATTENTION_PANELS else sets


def draw_attention_png(replay: Replay, out: Path, scale: int = 2) -> Path:
    """Per-cell target relevance of the final map for each plan step's targets, and w_i per frame.

    Without features there is nothing to score: the picture is the plain map
    and its title says why, so a "No Feature" run still gets all its files.
    """
    import matplotlib.pyplot as plt

    from eif_agent.perception.attention import RegionAttention

    s = replay.session
    m = s.map
    path = [(p.x, p.z) for p in replay.poses]
    box = _map_box(m, path)
    sets = _attention_sets(replay) if s.extractor is not None and m.feature_dim else []
    attention = s.attention or (RegionAttention(s.extractor) if s.extractor is not None else None)
    n = max(1, len(sets))
    has_curve = bool(replay.weights)
    fig = plt.figure(figsize=(4.2 * n, 4.6 + (1.6 if has_curve else 0.0)), dpi=110)
    grid = fig.add_gridspec(2 if has_curve else 1, n, height_ratios=[4.6, 1.6] if has_curve else [1])
    if not sets or attention is None:
        why = replay.features_note or ("no plan-step targets in the trace (no node records)" if s.extractor
                                       is not None else "no features")
        ax = fig.add_subplot(grid[0, 0])
        ax.imshow(_map_panel(m, box, scale, path, replay.poses[-1], start=path[0]))
        ax.set_title(f"no region attention to show: {why}", fontsize=8, wrap=True)
        ax.axis("off")
    else:
        for i, (text, targets) in enumerate(sets):
            heat = attention_heat(m, attention, targets)
            shown, mid, top = _stretch(m, heat)
            ax = fig.add_subplot(grid[0, i])
            ax.imshow(_map_panel(m, box, scale, path, replay.poses[-1], attention=shown, objects=False,
                                 start=path[0]))
            short = text if len(text) <= 48 else text[:45] + "..."
            ax.set_title(f"{short}\ntargets: {', '.join(targets)}  (c: median {mid:.2f}, max {top:.2f})",
                         fontsize=8)
            ax.axis("off")
    if has_curve:
        ax = fig.add_subplot(grid[1, :])
        ax.plot(np.arange(1, len(replay.weights) + 1), replay.weights, lw=0.8, color="#6a1b9a")
        for st in replay.plan_steps:
            ax.axvline(st.step, color="0.6", lw=0.6, ls="--")
        ax.set_xlim(0, max(len(replay.weights), 1))
        ax.set_ylim(-0.05, 1.05)
        ax.set_xlabel("step", fontsize=8)
        ax.set_ylabel("w_i", fontsize=8)
        ax.tick_params(labelsize=7)
        flat = all(w == 1.0 for w in replay.weights)
        note = ("every frame fused with w = 1: the run set no attention targets (AgentSession.targets)" if flat
                else "w = 1 where no targets were set: the frame overwrites the cells it sees")
        ax.set_title(f"fusion weight w_i of each frame ({note}); dashed: a new plan step", fontsize=7)
    fig.suptitle(_title(replay) + "  ·  region attention over the final map", fontsize=9)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def save_gif(frames: Sequence[np.ndarray], out: Path, ms_per_frame: int = 150) -> Path:
    """Frames (all one size) as a looping GIF; the last frame lingers so the end can be read."""
    images = [Image.fromarray(f) for f in frames]
    durations = [ms_per_frame] * len(images)
    durations[-1] = max(ms_per_frame, 1500)
    images[0].save(out, save_all=True, append_images=images[1:], duration=durations, loop=0, optimize=True)
    return out


def summary(replay: Replay) -> dict[str, Any]:
    """What the run did, from the replay and the trace: JSON-safe."""
    s = replay.session
    t = replay.trace
    outcome = replay.status or ("interrupted (the trace is truncated)" if t.truncated
                                else "unknown (the trace has no node records with a status)")
    return {
        "trace": str(t.path),
        "house": replay.house.house_id,
        "instruction": replay.instruction,
        "outcome": outcome,
        "success": replay.result.get("success"),
        "goal_conditions": (f"{replay.result['goal_conditions_met']}/{replay.result['goal_conditions_total']}"
                            if "goal_conditions_met" in replay.result else None),
        "result": replay.result,
        "truncated": t.truncated,
        "steps": s.steps,
        "metres": round(s.metres, 2),
        "collisions": s.collisions,
        "failed_actions": s.failures,
        "plan_steps": [{"index": p.index, "text": p.text, "action": p.action, "targets": list(p.targets),
                        "at_step": p.step} for p in replay.plan_steps],
        "frontiers_chosen": [{"n": c.order, "id": c.frontier_id, "xz": [round(c.xz[0], 2), round(c.xz[1], 2)],
                              "at_step": c.step, "exact": c.exact} for c in replay.chosen],
        "interactions": [{"step": i.step, "action": i.action, "object": i.handle, "held": i.held,
                          "success": i.success, "what": i.label} for i in replay.interactions],
        "features": bool(s.map.feature_dim),
        "features_note": replay.features_note,
        "replay": {"matched": replay.matched, "divergent_steps": len(replay.divergences),
                   "first_divergence": replay.divergences[0] if replay.divergences else None},
        "warnings": replay.warnings,
    }


def show_trace(
    trace_path: str | Path,
    out_dir: str | Path,
    *,
    extractor: FeatureExtractor | None = None,
    every: int | None = None,
    house: House | Mapping[str, Any] | int | None = None,
    features: bool = True,
    gif: bool = True,
    log: Callable[[str], None] | None = None,
) -> list[Path]:
    """Replay a trace and write topdown.png, map.png, attention.png, run.gif and summary.json.

    ``every``: one GIF frame every N steps (default: about 60 frames in all).
    ``house`` replaces the trace's own (for traces written without one).
    ``features=False`` replays without the feature map (faster; no attention
    picture). Returns the files written, in that order.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    replay = replay_trace(trace_path, extractor=extractor, house=house, features=features, every=every,
                          gif=gif, log=log)
    files = [draw_topdown_png(replay, out / "topdown.png"), draw_map_png(replay, out / "map.png"),
             draw_attention_png(replay, out / "attention.png")]
    if gif and replay.gif_frames:
        files.append(save_gif(replay.gif_frames, out / "run.gif"))
    info = summary(replay)
    info["files"] = [p.name for p in files] + ["summary.json"]
    (out / "summary.json").write_text(json.dumps(info, indent=1))
    files.append(out / "summary.json")
    return files


# ----------------------------------------------------------------------------- the command
def add_show_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``eif show`` to the ``eif`` subcommands (``sub`` is ``parser.add_subparsers()``)."""
    p = sub.add_parser("show", help="pictures of a run from its JSONL trace (replays it): "
                                    "topdown, map, attention, GIF, summary")
    p.add_argument("trace", help="a trace written by `eif run --trace PATH`")
    p.add_argument("--out", default=None, help="output folder (default: next to the trace)")
    p.add_argument("--every", type=int, default=None, help="one GIF frame every N steps (default: ~60 frames)")
    p.add_argument("--no-gif", action="store_true", help="skip the animation (the slowest part)")
    p.add_argument("--no-features", action="store_true", help="replay without the feature map (no attention)")
    p.add_argument("--house", type=int, default=None, help="procedural house seed, for a trace without a house")
    p.add_argument("--episode", metavar="FILE:INDEX", help="a benchmark episode's house, for a trace without one")
    p.add_argument("--benchmark-dir", help="folder holding eif_unknown/")
    p.set_defaults(func=cmd_show)
    return p


def cmd_show(args: argparse.Namespace) -> int:
    """Run ``eif show``: print what was written and any replay warnings; 1 if the replay diverged."""
    house: House | int | None = args.house
    if args.episode:
        from eif_agent.envs.house.episodes import episode_ref, load_eif_episode

        house = load_eif_episode(episode_ref(args.episode, root=args.benchmark_dir).load())
    out = Path(args.out) if args.out else Path(args.trace).parent / "show"
    files = show_trace(args.trace, out, every=args.every, house=house, features=not args.no_features,
                       gif=not args.no_gif, log=print)
    info = json.loads((out / "summary.json").read_text())
    for w in info["warnings"]:
        print(f"warning: {w}")
    print(f"{info['house']}: {info['outcome']}; {info['steps']} steps, {info['metres']} m, "
          f"{len(info['plan_steps'])} plan steps; replay {'matches' if info['replay']['matched'] else 'DIVERGES'}")
    for f in files:
        print(f"wrote {f}")
    return 0 if info["replay"]["matched"] else 1


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m eif_agent.eval.show TRACE --out DIR``: the same as ``eif show``, before it is wired in."""
    show = add_show_parser(argparse.ArgumentParser().add_subparsers(dest="command"))
    show.prog = "python -m eif_agent.eval.show"
    args = show.parse_args(argv)
    from eif_agent.errors import EifError

    try:
        return cmd_show(args)
    except EifError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


__all__ = [
    "ChosenFrontier",
    "Interaction",
    "PlanStepInfo",
    "Replay",
    "Trace",
    "TraceFormatError",
    "add_show_parser",
    "attention_heat",
    "cmd_show",
    "draw_attention_png",
    "draw_map_png",
    "draw_topdown_png",
    "read_trace",
    "replay_trace",
    "show_trace",
    "summary",
]


if __name__ == "__main__":
    raise SystemExit(main())
