"""LangChain tools over one :class:`~eif_agent.tools.session.AgentSession`.

Every tool returns ``(text, artifact)`` (``response_format="content_and_artifact"``):
the text is short and written for the model (handles, distances, what to do
next); the artifact is a JSON-safe dict for the trace and for graphs that want
structure (poses, counters, frontier summaries), and it is not sent to the
model. Names of objects are resolved with :mod:`eif_agent.tools.resolve`.

Errors never escape as exceptions. A :class:`~eif_agent.tools.session.SessionError`
(unknown object, no pose, a failed action, a spent budget) becomes a
``ToolException`` that the tool itself turns into an error ``ToolMessage``
(``handle_tool_error``); bad arguments become one through
``handle_validation_error``. So a plain ``ToolNode`` (whose default handler
re-raises anything else) answers every tool call, with ``status="error"`` and a
hint, and the model can try something else. Unexpected exceptions (bugs) are
reported the same way, unless the toolkit is ``strict`` (tests).

Outputs carry only what the agent knows: handles and map estimates, never
objectIds (an objectId spells the object's true position) or simulator metadata.
"""

from __future__ import annotations

import threading
import traceback
from collections.abc import Callable, Sequence
from typing import Any

from langchain_core.tools import BaseTool, BaseToolkit, StructuredTool, ToolException
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from eif_agent.errors import EifError
from eif_agent.mapping.frontiers import Frontier
from eif_agent.mapping.objects import KnownObject

from .resolve import Resolution, resolve_object
from .session import (
    AgentSession,
    SessionError,
    cardinal,
    footprint_distance,
    infer_support,
    json_safe,
)

ToolOutput = tuple[str, dict[str, Any]]


# ----------------------------------------------------------------------------- argument schemas
class NoArgs(BaseModel):
    """This tool takes no arguments."""


class FrontierArgs(BaseModel):
    frontier_id: int = Field(
        description="The id of a frontier, as listed by list_frontiers or describe_map (e.g. 3).", ge=0
    )


class ObjectArgs(BaseModel):
    object: str = Field(
        description="The object: a handle from the map such as 'Apple_1' (exact), or a name such as "
                    "'apple' / 'the fridge' (the nearest one seen).",
        min_length=1,
    )


class ReceptacleArgs(BaseModel):
    receptacle: str = Field(
        description="Where to put the held object: a handle such as 'CounterTop_1', or a name such as "
                    "'counter' / 'fridge' (the one in view, else the nearest seen).",
        min_length=1,
    )


# ----------------------------------------------------------------------------- descriptions
DESCRIPTIONS: dict[str, str] = {
    "look_around": (
        "Turn in place to look all around you (down at the floor, then at eye level, four directions) and "
        "add everything seen to your map. Use at the start, after arriving somewhere new, or when you cannot "
        "find something nearby. Returns the newly seen objects and how many frontiers are open."
    ),
    "update_map": (
        "Look again from where you stand without moving (one action) and refresh the map and the frontiers. "
        "Use after something changed in front of you. Returns objects seen for the first time since the last "
        "report."
    ),
    "list_frontiers": (
        "List the frontiers: edges between the explored floor and unexplored space, where unseen rooms and "
        "objects may be. Use when the object you need is not on the map. Returns each frontier's id, walking "
        "distance, position and a nearby known object; pass an id to navigate_to_frontier."
    ),
    "describe_map": (
        "Describe what you know: your position and what you hold, every object seen so far (handle, distance, "
        "what it is on or in), and the open frontiers. Use to plan, or to look up an object's handle. Takes no "
        "action in the house."
    ),
    "navigate_to_frontier": (
        "Walk to a frontier (by its id from list_frontiers) to explore unseen space, then look around there. "
        "Use when the object you need has not been seen yet. Returns the distance walked and the objects "
        "newly seen."
    ),
    "navigate_to_object": (
        "Walk to a spot from which a seen object is in view and within reach, and face it. Call this before "
        "pickup, put, open, close, toggle_on, toggle_off or slice on an object that is not right in front of "
        "you. The object must be on the map (see describe_map); a name such as 'apple' means the nearest seen."
    ),
    "pickup": (
        "Pick up a seen object that is in view and within reach (navigate_to_object first). Your hand must be "
        "empty. Returns what you now hold."
    ),
    "put": (
        "Put the object you hold on or in a receptacle (a counter, table, shelf, sink, an opened fridge, ...) "
        "that is in view and within reach (navigate_to_object to the receptacle first; open it first if it is "
        "closed). Returns where the object now is."
    ),
    "open": (
        "Open a seen object (fridge, cabinet, drawer, microwave, box, ...) that is in view and within reach, "
        "and look inside. Use to find objects hidden inside receptacles, or before putting something in. "
        "A garbage can or a bathtub has no lid: open looks into it from above. Returns the objects seen inside."
    ),
    "close": "Close an opened object that is in view and within reach.",
    "toggle_on": (
        "Switch on a seen device (lamp, microwave, faucet, stove burner, television, ...) that is in view and "
        "within reach."
    ),
    "toggle_off": "Switch off a seen device that is in view and within reach.",
    "slice": (
        "Slice a seen sliceable object (apple, bread, tomato, lettuce, potato, ...) that is in view and within "
        "reach. You must be holding a knife. Returns the slices seen."
    ),
}

TOOL_NAMES: tuple[str, ...] = tuple(DESCRIPTIONS)


def _validation_handler(name: str, schema: type[BaseModel]) -> Callable[[ValidationError], str]:
    """An error text for bad arguments that names the expected ones (what a model can fix)."""
    fields = ", ".join(f"{k}: {_type_name(v.annotation)}" for k, v in schema.model_fields.items()) or "none"

    def handle(e: ValidationError) -> str:
        problems = []
        for err in e.errors():
            loc = ".".join(str(p) for p in err.get("loc", ())) or "arguments"
            got = err.get("input")
            shown = f" (got {got!r})" if not isinstance(got, dict) and got is not None else ""
            problems.append(f"{loc}: {err.get('msg', 'invalid')}{shown}")
        hint = "call list_frontiers for valid ids" if name == "navigate_to_frontier" else (
            "use a handle from describe_map such as 'Apple_1'" if fields != "none" else "call it with no arguments")
        return f"Error (bad_argument): invalid arguments for {name}: {'; '.join(problems)}. " \
               f"It takes: {fields}.\nHint: {hint}."

    return handle


def _type_name(annotation: Any) -> str:
    return getattr(annotation, "__name__", str(annotation))


# ----------------------------------------------------------------------------- the toolkit
_LOCKS_GUARD = threading.Lock()


def _session_lock(session: Any) -> threading.RLock:
    """The session's tool lock (created on first use; re-entrant for tools that call tools)."""
    with _LOCKS_GUARD:
        lock = getattr(session, "_tool_lock", None)
        if lock is None:
            lock = threading.RLock()
            session._tool_lock = lock
        return lock


class EIFToolkit(BaseToolkit):
    """The embodied tools of one agent session, as LangChain tools.

    ``EIFToolkit(session=s).get_tools()`` gives every tool; ``include``
    selects a subset (an ablation without exploration drops the frontier
    tools). ``strict`` lets unexpected exceptions propagate (for tests); by
    default they become error messages like every other failure.
    """

    model_config = ConfigDict(arbitrary_types_allowed=True)

    session: AgentSession
    include: Sequence[str] | None = None
    strict: bool = False
    max_listed: int = 40

    def __init__(self, session: AgentSession | None = None, /, **data: Any) -> None:
        if session is not None:
            data["session"] = session
        super().__init__(**data)

    def get_tools(self) -> list[BaseTool]:
        specs: dict[str, tuple[type[BaseModel], Callable[..., ToolOutput]]] = {
            "look_around": (NoArgs, self._look_around),
            "update_map": (NoArgs, self._update_map),
            "list_frontiers": (NoArgs, self._list_frontiers),
            "describe_map": (NoArgs, self._describe_map),
            "navigate_to_frontier": (FrontierArgs, self._navigate_to_frontier),
            "navigate_to_object": (ObjectArgs, self._navigate_to_object),
            "pickup": (ObjectArgs, lambda object: self._interact("pickup", object)),
            "put": (ReceptacleArgs, lambda receptacle: self._interact("put", receptacle)),
            "open": (ObjectArgs, lambda object: self._interact("open", object)),
            "close": (ObjectArgs, lambda object: self._interact("close", object)),
            "toggle_on": (ObjectArgs, lambda object: self._interact("toggle_on", object)),
            "toggle_off": (ObjectArgs, lambda object: self._interact("toggle_off", object)),
            "slice": (ObjectArgs, lambda object: self._interact("slice", object)),
        }
        names = list(TOOL_NAMES) if self.include is None else list(self.include)
        unknown = [n for n in names if n not in specs]
        if unknown:
            raise ValueError(f"unknown tool name(s) {unknown}; known: {', '.join(TOOL_NAMES)}")
        return [self._tool(n, *specs[n]) for n in names]

    def _tool(self, name: str, schema: type[BaseModel], fn: Callable[..., ToolOutput]) -> StructuredTool:
        def run(**kwargs: Any) -> ToolOutput:
            return self._call(name, fn, kwargs)

        return StructuredTool.from_function(
            func=run, name=name, description=DESCRIPTIONS[name], args_schema=schema,
            response_format="content_and_artifact", handle_tool_error=True,
            handle_validation_error=_validation_handler(name, schema),
        )

    def _call(self, name: str, fn: Callable[..., ToolOutput], kwargs: dict[str, Any]) -> ToolOutput:
        """Run one tool: scrub, trace, and turn every failure into a ToolException with a hint.

        Tool calls are serialised on the session's lock: LangGraph's ToolNode runs
        a message's tool calls in parallel threads, but there is one robot, and its
        actions must happen one after another, in the order they were asked for.
        """
        s = self.session
        with _session_lock(s):
            return self._call_locked(name, fn, kwargs)

    def _call_locked(self, name: str, fn: Callable[..., ToolOutput], kwargs: dict[str, Any]) -> ToolOutput:
        s = self.session
        try:
            text, artifact = fn(**kwargs)
        except SessionError as e:
            return self._fail(name, kwargs, e.kind, e.message, e.hint, e.details)
        except EifError as e:
            return self._fail(name, kwargs, e.code.value.lower(), e.message, e.hint or "", {})
        except Exception as e:
            if self.strict:
                raise
            s.record({"event": "tool_bug", "tool": name, "args": kwargs, "traceback": traceback.format_exc()})
            return self._fail(name, kwargs, "internal", f"internal error in {name}: {type(e).__name__}: {e}",
                              "try a different action; the trace has the details", {})
        text = s.scrub(text)
        artifact = _scrub_all(s, json_safe({"tool": name, "ok": True, **artifact, "counters": s.counters()}))
        s.record({"event": "tool", "tool": name, "args": kwargs, "ok": True, "text": text, "artifact": artifact})
        return text, artifact

    def _fail(self, name: str, kwargs: dict[str, Any], kind: str, message: str, hint: str,
              details: dict[str, Any]) -> ToolOutput:
        s = self.session
        text = s.scrub(f"Error ({kind}): {message}" + (f"\nHint: {hint}" if hint else ""))
        s.record({"event": "tool", "tool": name, "args": kwargs, "ok": False, "kind": kind, "text": text,
                  "details": _scrub_all(s, json_safe(details))})
        raise ToolException(text)

    # ------------------------------------------------------------------ text helpers
    def _status(self) -> str:
        s = self.session
        p = s.pose
        held = s.held_handle or "nothing"
        return (f"You are at ({p.x:.2f}, {p.z:.2f}) facing {cardinal(p.yaw)}, holding {held}; "
                f"{s.steps} actions so far.")

    def _where(self, obj: KnownObject, known: list[KnownObject]) -> str:
        """'on CounterTop_1' / 'in Fridge_1' from the map's boxes, or ''."""
        sup, support = infer_support(obj, known, self.session.openings, self.session.catalog)
        if sup is None or support is None:
            return ""
        return f"{'on' if support.opening is None else 'in'} {sup.handle}"

    def _object_dict(self, obj: KnownObject, known: list[KnownObject]) -> dict[str, Any]:
        p = self.session.pose
        return {"handle": obj.handle, "type": obj.object_type, "x": round(obj.x, 2), "z": round(obj.z, 2),
                "distance_m": round(footprint_distance(obj, p.x, p.z), 2), "where": self._where(obj, known),
                "last_seen": obj.last_seen, "in_view": obj.object_id in self.session.in_view()}

    def _frontier_lines(self, frontiers: list[Frontier], known: list[KnownObject]) -> list[str]:
        res = self.session.map.grid.resolution
        lines = []
        for f in frontiers:
            x, z = f.centroid_xz
            near = min(known, key=lambda o: (o.x - x) ** 2 + (o.z - z) ** 2, default=None)
            near_txt = ""
            if near is not None and ((near.x - x) ** 2 + (near.z - z) ** 2) ** 0.5 <= 2.0:
                near_txt = f", near {near.handle}"
            if f.kind == "surface":  # a look spot: its size is floor to stand on, not a width of border
                lines.append(f"- id {f.id}: {f.distance_m or 0.0:.1f} m walk, at ({x:.1f}, {z:.1f}), "
                             f"a surface not yet seen from close by{near_txt}")
                continue
            lines.append(f"- id {f.id}: {f.distance_m or 0.0:.1f} m walk, at ({x:.1f}, {z:.1f}), "
                         f"about {f.size * res:.1f} m wide{near_txt}")
        return lines

    def _frontier_dicts(self, frontiers: list[Frontier]) -> list[dict[str, Any]]:
        return [f.to_dict() for f in frontiers]

    def _new_text(self, new: list[str]) -> str:
        if not new:
            return "nothing new seen"
        shown = ", ".join(new[:20]) + (f" and {len(new) - 20} more" if len(new) > 20 else "")
        return f"newly seen: {shown}"

    # ------------------------------------------------------------------ tools
    def _look_around(self) -> ToolOutput:
        s = self.session
        n = s.look_around()
        new = s.new_objects()
        frontiers = s.frontiers()
        known = s.map.known_objects()
        text = (f"Looked around ({n} actions); {self._new_text(new)}. The map knows {len(known)} objects and "
                f"{len(frontiers)} frontiers (list_frontiers). {self._status()}")
        return text, {"new_objects": new, "n_known": len(known), "n_frontiers": len(frontiers), "pose": s.pose}

    def _update_map(self) -> ToolOutput:
        s = self.session
        s.step("Pass")
        new = s.new_objects()
        frontiers = s.frontiers()
        known = s.map.known_objects()
        text = (f"Looked again from here (1 action); {self._new_text(new)}. The map knows {len(known)} objects "
                f"and {len(frontiers)} frontiers. {self._status()}")
        return text, {"new_objects": new, "n_known": len(known), "frontiers": self._frontier_dicts(frontiers),
                      "pose": s.pose}

    def _list_frontiers(self) -> ToolOutput:
        s = self.session
        frontiers = s.frontiers()
        known = s.map.known_objects()
        if not frontiers:
            text = ("No frontiers left to walk to: the reachable house looks explored (or the rest is out of "
                    "sight). Use describe_map for what is known; open receptacles to look inside them.")
        else:
            what = ("spots to look at furniture tops not yet seen from close by (the floor is explored)"
                    if all(f.kind == "surface" for f in frontiers) else "edges of the explored area")
            text = (f"{len(frontiers)} frontiers ({what}), nearest first:\n"
                    + "\n".join(self._frontier_lines(frontiers, known))
                    + "\nCall navigate_to_frontier(frontier_id) to explore one.")
        return text, {"frontiers": self._frontier_dicts(frontiers), "pose": s.pose}

    def _describe_map(self) -> ToolOutput:
        s = self.session
        known = s.map.known_objects()
        p = s.pose
        known.sort(key=lambda o: footprint_distance(o, p.x, p.z))
        objects = [self._object_dict(o, known) for o in known]
        lines = [self._status()]
        if objects:
            lines.append(f"Known objects ({len(objects)}), nearest first:")
            for d in objects[: self.max_listed]:
                extra = f", {d['where']}" if d["where"] else ""
                view = ", in view" if d["in_view"] else ""
                lines.append(f"- {d['handle']}: {d['distance_m']:.1f} m away at ({d['x']:.1f}, {d['z']:.1f})"
                             f"{extra}{view}")
            if len(objects) > self.max_listed:
                lines.append(f"... and {len(objects) - self.max_listed} more farther away.")
        else:
            lines.append("No objects seen yet: look_around.")
        opened = [s.handle(o) for o in sorted(s.openings)]
        if opened:
            lines.append(f"Opened by you: {', '.join(opened)}.")
        frontiers = s.frontiers()
        if frontiers:
            lines.append(f"Frontiers ({len(frontiers)}), nearest first:")
            lines += self._frontier_lines(frontiers[:10], known)
        else:
            lines.append("No frontiers left to explore.")
        explored = float(s.map.explored.sum()) * s.map.grid.resolution ** 2
        lines.append(f"Explored floor and furniture: {explored:.0f} m².")
        return "\n".join(lines), {"objects": objects, "frontiers": self._frontier_dicts(frontiers),
                                  "held": s.held_handle, "pose": p, "explored_m2": round(explored, 1)}

    def _navigate_to_frontier(self, frontier_id: int) -> ToolOutput:
        s = self.session
        res = s.navigate_to_frontier(int(frontier_id))
        frontiers = s.frontiers()
        text = (f"Walked {res.metres:.1f} m to frontier {frontier_id} ({res.steps} actions, {res.collisions} "
                f"collisions) and looked around; {self._new_text(res.new_objects)}. {len(frontiers)} frontiers "
                f"remain. {self._status()}")
        return text, {**res.to_dict(), "frontiers": self._frontier_dicts(frontiers)}

    def _resolve(self, name: str, *, for_action: bool) -> Resolution:
        s = self.session
        prefer = frozenset(s.in_view()) if for_action else frozenset()
        return resolve_object(s.map, name, (s.pose.x, s.pose.z), held=s.held, prefer=prefer, catalog=s.catalog)

    def _navigate_to_object(self, object: str) -> ToolOutput:
        s = self.session
        r = self._resolve(object, for_action=False)
        res = s.navigate_to_object(r.obj.object_id)
        note = f" ({r.note})" if r.note else ""
        text = (f"Arrived {res.distance_m or 0.0:.1f} m from {r.handle}{note}, facing it; it is in view "
                f"(walked {res.metres:.1f} m, {res.steps} actions, {res.collisions} collisions). {self._status()}")
        return text, {**res.to_dict(), "object": r.handle, "resolved": r.how, "others": list(r.others)}

    def _interact(self, kind: str, name: str) -> ToolOutput:
        s = self.session
        r = self._resolve(name, for_action=True)
        held_before = s.held_handle
        res = s.interact(kind, r.obj.object_id)
        h = r.handle
        note = f" ({r.note})" if r.note else ""
        if kind == "pickup":
            text = f"Picked up {h}{note}."
        elif kind == "put":
            spec_in = s.catalog.get(r.obj.object_type).contain == "in" if r.obj.object_type in s.catalog else False
            text = f"Put {held_before} {'in' if spec_in else 'on'} {h}{note}; your hand is empty."
        elif kind == "open" and res.action == "LookInside":  # a lidless can: nothing was opened
            inside = ", ".join(res.seen_inside) if res.seen_inside else "nothing"
            text = f"Looked into {h}{note} from above (it has no lid): {inside}."
        elif kind == "open":
            inside = ", ".join(res.seen_inside) if res.seen_inside else "nothing"
            verb = "Found" if res.already else "Opened"
            state = " already open" if res.already else ""
            text = f"{verb} {h}{note}{state} and looked inside: {inside}."
        elif kind == "close":
            text = f"Closed {h}{note}."
        elif kind == "toggle_on":
            text = f"Switched on {h}{note}."
        elif kind == "toggle_off":
            text = f"Switched off {h}{note}."
        else:
            pieces = [n for n in res.new_objects if "Sliced" in n or "Cracked" in n]
            text = f"Sliced {h}{note}" + (f": pieces {', '.join(pieces)}." if pieces else ".")
        if res.new_objects and kind != "slice":
            new = self._new_text(res.new_objects)
            text += f" {new[0].upper()}{new[1:]}."
        return f"{text} {self._status()}", {**res.to_dict(), "resolved": r.how, "others": list(r.others),
                                            "pose": s.pose}


def _scrub_all(session: AgentSession, value: Any) -> Any:
    """Every string in a JSON-safe value with objectIds replaced by handles."""
    if isinstance(value, str):
        return session.scrub(value) if "|" in value else value
    if isinstance(value, dict):
        return {k: _scrub_all(session, v) for k, v in value.items()}
    if isinstance(value, list):
        return [_scrub_all(session, v) for v in value]
    return value


__all__ = ["DESCRIPTIONS", "TOOL_NAMES", "EIFToolkit", "FrontierArgs", "NoArgs", "ObjectArgs", "ReceptacleArgs"]
