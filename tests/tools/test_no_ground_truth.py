"""The tools read only what an agent may read, and say only what the agent knows.

Three checks (user-needs §5 item 8):

1. the source of ``tools/`` never names the simulator's ground truth
   (``.world``, ``.house``, an observation's ``.objects``/``.metadata``,
   ``get_state``, the reachable-positions action);
2. the whole pick-and-place and fridge flows run on an environment whose
   observations raise on ``.objects`` and whose ``world``/``house`` raise;
3. every tool output is audited: no objectId (it spells the true position),
   no simulator metadata field, and every handle it names is one the map has seen.
"""

from __future__ import annotations

import ast
import json
import re
from pathlib import Path

import pytest

from eif_agent.tools import EIFToolkit

from .conftest import FRIDGE_SEED, Caller, GroundTruthRead, GuardedObservation, make_session
from .test_toolkit import pick_and_place

TOOLS_DIR = Path(__file__).resolve().parents[2] / "tools"

#: Attribute names that reach ground truth wherever they appear.
FORBIDDEN_ATTRS = frozenset({"world", "house", "_world", "_house", "metadata", "get_state", "set_state",
                             "reachable", "_reachable"})
#: ``.objects`` is the map's object memory on a map, ground truth on an observation or a world.
MAP_NAMES = frozenset({"map", "smap", "semantic_map"})
FORBIDDEN_STRINGS = ("GetReachablePositions",)
#: Metadata fields of AI2-THOR objects: none may appear as a key in an artifact.
GT_KEYS = frozenset({"objectId", "isOpen", "isPickedUp", "parentReceptacles", "receptacleObjectIds", "visible",
                     "isInteractable", "axisAlignedBoundingBox", "position", "isToggled", "isSliced"})
HANDLE = re.compile(r"\b([A-Z][A-Za-z]*_\d+)\b")


def _violations(path: Path) -> list[str]:
    out = []
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute):
            if node.attr in FORBIDDEN_ATTRS:
                out.append(f"{path.name}:{node.lineno} .{node.attr}")
            if node.attr == "objects":
                recv = node.value
                name = recv.attr if isinstance(recv, ast.Attribute) else recv.id if isinstance(recv, ast.Name) else ""
                if name not in MAP_NAMES:
                    out.append(f"{path.name}:{node.lineno} {ast.unparse(node)} (only a map's .objects is allowed)")
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            out += [f"{path.name}:{node.lineno} {s!r}" for s in FORBIDDEN_STRINGS if s in node.value]
    return out


def test_tools_source_never_names_ground_truth() -> None:
    files = sorted(TOOLS_DIR.rglob("*.py"))
    assert {p.name for p in files} >= {"session.py", "toolkit.py", "resolve.py"}
    violations = [v for p in files for v in _violations(p)]
    assert not violations, "\n".join(violations)


def test_the_scan_would_catch_a_leak(tmp_path: Path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text("def f(env, obs, session):\n    return env.world, obs.objects, session.map.objects, "
                   "env.step('GetReachablePositions')\n")
    found = _violations(bad)
    assert len(found) == 3 and not any("map.objects" in v for v in found)


def test_the_guard_raises() -> None:
    s, _ = make_session(guarded=True)
    assert isinstance(s.obs, GuardedObservation)
    with pytest.raises(GroundTruthRead):
        _ = s.obs.objects
    with pytest.raises(GroundTruthRead):
        _ = s.env.world  # type: ignore[attr-defined]


def _audit(c: Caller, seen_handles: set[str]) -> None:
    for m, args in zip(c.replies, c.calls, strict=True):
        blob = m.content if isinstance(m.content, str) else json.dumps(m.content)
        art = json.dumps(m.artifact) if m.artifact is not None else ""
        assert "|" not in blob and "|" not in art, f"{m.name} leaked an objectId"

        def keys(v: object) -> set[str]:
            if isinstance(v, dict):
                return set(v) | {k for x in v.values() for k in keys(x)}
            if isinstance(v, list):
                return {k for x in v for k in keys(x)}
            return set()

        assert not keys(m.artifact) & GT_KEYS, f"{m.name} artifact has metadata keys {keys(m.artifact) & GT_KEYS}"
        named = set(HANDLE.findall(blob)) | set(HANDLE.findall(art))
        named -= set(HANDLE.findall(json.dumps(args)))  # echoing the model's own words is no leak
        assert named <= seen_handles, f"{m.name} named objects the agent never saw: {named - seen_handles}"


def test_pick_and_place_runs_without_ground_truth_and_says_only_what_was_seen() -> None:
    s, env = make_session(guarded=True)
    c = Caller(EIFToolkit(s, strict=True).get_tools())
    pick_and_place(c)
    c("describe_map")
    c("list_frontiers")
    c("pickup", object="unicorn")
    c("navigate_to_object", object="Fridge_7")
    assert env.world.held is None  # the test (not the agent) may check the world
    _audit(c, set(s.map.objects.to_dict()["handles"].values()))


def test_fridge_flow_runs_without_ground_truth() -> None:
    s, env = make_session(FRIDGE_SEED, guarded=True)
    c = Caller(EIFToolkit(s, strict=True).get_tools())
    c("look_around")
    c("navigate_to_object", object="fridge")
    opened = c("open", object="fridge")
    handle = opened.artifact["seen_inside"][0]
    c("navigate_to_object", object=handle)
    assert c("pickup", object=handle).status == "success"
    c("update_map")
    assert env.world.held is not None
    _audit(c, set(s.map.objects.to_dict()["handles"].values()))
