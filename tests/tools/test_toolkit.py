"""The LangChain tools: schemas, the whole pick-and-place and fridge flows, and every kind of bad call."""

from __future__ import annotations

import json
from typing import Any

import pytest
from langchain_core.messages import AIMessage, ToolMessage
from langchain_core.tools import BaseTool, StructuredTool
from langgraph.checkpoint.serde.jsonplus import JsonPlusSerializer
from langgraph.graph import END, START, MessagesState, StateGraph
from langgraph.prebuilt import ToolNode
from pydantic import BaseModel

from eif_agent.envs.house.catalog import default_catalog
from eif_agent.tools import TOOL_NAMES, AgentSession, EIFToolkit

from .conftest import FRIDGE_SEED, Caller, make_session

CATALOG = default_catalog()


def _assert_json(msg: ToolMessage) -> None:
    if msg.artifact is not None:
        json.loads(json.dumps(msg.artifact))
        JsonPlusSerializer().dumps_typed(msg.artifact)  # what a LangGraph checkpointer stores


def pick_and_place(c: Caller) -> tuple[dict[str, Any], dict[str, Any]]:
    """look_around -> describe_map -> navigate_to_object -> pickup -> navigate_to_object -> put."""
    assert c("look_around").status == "success"
    desc = c("describe_map")
    objects = desc.artifact["objects"]
    obj = next(o for o in objects if CATALOG.get(o["type"]).pickupable and not o["where"].startswith("in "))
    nav = c("navigate_to_object", object=obj["handle"])
    assert nav.status == "success", nav.content
    pick = c("pickup", object=obj["handle"])
    assert pick.status == "success", pick.content
    support = obj["where"].split(" ")[-1] if obj["where"] else None
    recs = [o for o in c("describe_map").artifact["objects"]
            if CATALOG.get(o["type"]).accepts(obj["type"]) and o["handle"] != support
            and not CATALOG.get(o["type"]).pickupable and not CATALOG.get(o["type"]).openable]
    rec = recs[0]
    nav = c("navigate_to_object", object=rec["handle"])
    assert nav.status == "success", nav.content
    put = c("put", receptacle=rec["handle"])
    assert put.status == "success", put.content
    return obj, rec


# ----------------------------------------------------------------------------- the tools themselves
def test_toolkit_gives_every_tool_with_a_schema_and_artifacts(session: AgentSession) -> None:
    tools = EIFToolkit(session).get_tools()
    assert [t.name for t in tools] == list(TOOL_NAMES)
    assert set(TOOL_NAMES) >= {"look_around", "update_map", "list_frontiers", "describe_map", "navigate_to_frontier",
                               "navigate_to_object", "pickup", "put", "open", "close", "toggle_on", "toggle_off",
                               "slice"}
    for t in tools:
        assert isinstance(t, StructuredTool)
        assert isinstance(t.args_schema, type) and issubclass(t.args_schema, BaseModel)
        assert t.response_format == "content_and_artifact"
        assert t.handle_tool_error and t.handle_validation_error
        assert len(t.description) > 40 and t.description.endswith(".")
        json.dumps(t.tool_call_schema.model_json_schema())
    schema = {t.name: t.tool_call_schema.model_json_schema() for t in tools}
    assert schema["navigate_to_frontier"]["properties"]["frontier_id"]["type"] == "integer"
    assert schema["put"]["required"] == ["receptacle"] and schema["pickup"]["required"] == ["object"]
    assert schema["look_around"].get("properties", {}) == {}
    sub = EIFToolkit(session, include=["describe_map", "pickup"]).get_tools()
    assert [t.name for t in sub] == ["describe_map", "pickup"]
    with pytest.raises(ValueError, match="unknown tool"):
        EIFToolkit(session, include=["teleport"]).get_tools()


def test_pick_and_place_through_the_tools_succeeds() -> None:
    s, env = make_session()
    c = Caller(EIFToolkit(s, strict=True).get_tools())
    obj, rec = pick_and_place(c)
    assert all(m.status == "success" for m in c.replies)
    for m in c.replies:
        _assert_json(m)
        assert m.artifact["ok"] is True and m.artifact["tool"] == m.name
    assert "Picked up" in c.replies[3].content and f"on {rec['handle']}" in c.replies[-1].content
    # ground truth, read by the test only
    handles = s.map.objects.to_dict()["handles"]
    oid = next(k for k, v in handles.items() if v == obj["handle"])
    rid = next(k for k, v in handles.items() if v == rec["handle"])
    assert env.world.objects[oid].parent_id == rid and env.world.held is None
    assert s.held is None and s.known(oid) is not None  # seen again where it was put


def test_fridge_is_opened_and_the_object_inside_picked() -> None:
    s, env = make_session(FRIDGE_SEED)
    c = Caller(EIFToolkit(s, strict=True).get_tools())
    c("look_around")
    assert s.map.find("Fridge") and not s.map.find("Tomato")
    early = c("pickup", object="tomato")
    assert early.status == "error" and "no Tomato has been seen yet" in early.content
    assert c("navigate_to_object", object="the fridge").status == "success"
    opened = c("open", object="fridge")
    assert opened.status == "success", opened.content
    inside = opened.artifact["seen_inside"]
    assert "Tomato_1" in inside and "looked inside: " in opened.content and "Tomato_1" in opened.content
    desc = c("describe_map")
    assert "in Fridge_1" in desc.content and "Opened by you: Fridge_1" in desc.content
    assert c("navigate_to_object", object="Tomato_1").status == "success"
    pick = c("pickup", object="the tomato")
    assert pick.status == "success", pick.content
    assert env.world.held is not None and env.world.objects[env.world.held].object_type == "Tomato"
    closed = c("close", object="fridge")
    assert closed.status == "success", closed.content
    again = c("close", object="fridge")
    assert again.status == "error" and "already" in again.content
    for m in c.replies:
        _assert_json(m)


def test_observation_tools() -> None:
    s, _ = make_session(0)
    c = Caller(EIFToolkit(s, strict=True).get_tools())
    look = c("look_around")
    assert "newly seen:" in look.content and look.artifact["new_objects"]
    upd = c("update_map")
    assert upd.status == "success" and "nothing new seen" in upd.content and s.steps == look.artifact["counters"]["steps"] + 1
    fr = c("list_frontiers")
    ids = [f["id"] for f in fr.artifact["frontiers"]]
    assert ids and all(f"id {i}:" in fr.content for i in ids) and "navigate_to_frontier" in fr.content
    desc = c("describe_map")
    assert desc.artifact["objects"] and "Known objects" in desc.content and "Frontiers" in desc.content
    assert desc.artifact["held"] is None
    go = c("navigate_to_frontier", frontier_id=ids[0])
    assert go.status == "success" and f"to frontier {ids[0]}" in go.content and go.artifact["metres"] >= 0


def test_ambiguous_names_go_to_the_nearest_and_say_which() -> None:
    s, _ = make_session(0)
    c = Caller(EIFToolkit(s, strict=True).get_tools())
    c("look_around")
    pillows = s.map.find("Pillow")
    assert len(pillows) >= 2
    nav = c("navigate_to_object", object="pillow")
    assert nav.status == "success"
    assert "chose the nearest" in nav.content and nav.artifact["resolved"] == "nearest"
    assert set(nav.artifact["others"]) | {nav.artifact["object"]} == {p.handle for p in pillows}


# ----------------------------------------------------------------------------- bad calls
BAD_CALLS: list[tuple[str, dict[str, Any], str]] = [
    ("navigate_to_object", {"object": "unicorn"}, "names no object type"),
    ("navigate_to_object", {"object": "Fridge_3"}, "no Fridge_3 has been seen"),
    ("navigate_to_object", {"object": 42}, "valid string"),
    ("navigate_to_object", {}, "Field required"),
    ("navigate_to_object", {"object": ""}, "at least 1 character"),
    ("navigate_to_frontier", {"frontier_id": 999}, "no frontier with id 999"),
    ("navigate_to_frontier", {"frontier_id": "north"}, "valid integer"),
    ("navigate_to_frontier", {"frontier_id": -1}, "greater than or equal to 0"),
    ("navigate_to_frontier", {"frontier_id": 2.5}, "valid integer"),
    ("pickup", {"object": "tomato"}, "no Tomato has been seen yet"),
    ("pickup", {"object": None}, "valid string"),
    ("put", {"receptacle": "sofa"}, "not holding anything"),
    ("put", {"object": "sofa"}, "receptacle: Field required"),
    ("open", {"object": "Microwave_1"}, "no Microwave_1 has been seen"),
    ("close", {"object": ["a", "b"]}, "valid string"),
    ("toggle_on", {"object": "teleporter"}, "names no object type"),
    ("toggle_off", {"object": "Lamp_9"}, "has been seen"),
    ("slice", {"object": "bread"}, "no Bread has been seen yet"),
]


@pytest.mark.parametrize(("tool", "args", "expected"), BAD_CALLS)
def test_bad_calls_become_error_messages_with_a_hint(tool: str, args: dict[str, Any], expected: str) -> None:
    s, _ = make_session()
    c = Caller(EIFToolkit(s, strict=True).get_tools())
    c("look_around")
    msg = c(tool, **args)
    assert msg.status == "error"
    assert expected in msg.content, msg.content
    assert "Hint:" in msg.content
    assert msg.tool_call_id == c.replies[-1].tool_call_id and msg.name == tool


def test_failed_actions_explain_what_to_do() -> None:
    s, _ = make_session()
    c = Caller(EIFToolkit(s, strict=True).get_tools())
    c("look_around")
    sofa = s.map.find("Sofa")[0].handle
    assert c("navigate_to_object", object=sofa).status == "success"
    heavy = c("pickup", object=sofa)
    assert heavy.status == "error" and "cannot be picked up" in heavy.content
    shut = c("open", object=sofa)
    assert shut.status == "error" and "does not open" in shut.content
    dark = c("toggle_on", object=sofa)
    assert dark.status == "error" and "cannot be switched" in dark.content
    blunt = c("slice", object=sofa)
    assert blunt.status == "error" and "Hint:" in blunt.content
    far = max(s.map.known_objects(), key=lambda o: (o.x - s.pose.x) ** 2 + (o.z - s.pose.z) ** 2)
    away = c("pickup", object=far.handle)
    assert away.status == "error" and "navigate_to_object" in away.content
    # nothing above may leak an objectId (it spells the true position)
    assert not any("|" in m.content for m in c.replies)


def test_budget_and_internal_errors_are_messages_too(monkeypatch: pytest.MonkeyPatch) -> None:
    s, _ = make_session(max_steps=5)
    tools = {t.name: t for t in EIFToolkit(s).get_tools()}
    out = tools["look_around"].invoke({"type": "tool_call", "id": "b", "name": "look_around", "args": {}})
    assert out.status == "error" and "budget" in out.content

    def boom() -> int:
        raise RuntimeError("kaboom")

    s2, _ = make_session()
    monkeypatch.setattr(s2, "look_around", boom)
    records: list[dict] = []
    s2.trace = records.append
    soft = {t.name: t for t in EIFToolkit(s2).get_tools()}["look_around"]
    msg = soft.invoke({"type": "tool_call", "id": "i", "name": "look_around", "args": {}})
    assert msg.status == "error" and "internal error in look_around" in msg.content and "kaboom" in msg.content
    assert any(r["event"] == "tool_bug" and "RuntimeError" in r["traceback"] for r in records)
    strict = {t.name: t for t in EIFToolkit(s2, strict=True).get_tools()}["look_around"]
    with pytest.raises(RuntimeError):
        strict.invoke({"type": "tool_call", "id": "j", "name": "look_around", "args": {}})


def test_direct_invoke_without_a_tool_call_returns_text() -> None:
    s, _ = make_session()
    tools: dict[str, BaseTool] = {t.name: t for t in EIFToolkit(s).get_tools()}
    assert tools["describe_map"].invoke({}).startswith("You are at")
    assert tools["pickup"].invoke({"object": "unicorn"}).startswith("Error (unknown_object)")


# ----------------------------------------------------------------------------- ToolNode
@pytest.mark.parametrize("handle_tool_errors", [None, True, False])
def test_toolnode_answers_every_call_and_marks_errors(handle_tool_errors: bool | None) -> None:
    s, _ = make_session()
    tools = EIFToolkit(s).get_tools()
    node = ToolNode(tools) if handle_tool_errors is None else ToolNode(tools, handle_tool_errors=handle_tool_errors)
    calls = [
        ("look_around", {}),
        ("describe_map", {}),
        ("pickup", {"object": "unicorn"}),  # unknown object
        ("navigate_to_frontier", {"frontier_id": 999}),  # no such frontier
        ("navigate_to_frontier", {"frontier_id": "abc"}),  # wrong type
        ("put", {}),  # missing argument
        ("pickup", {"object": "sofa"}),  # not pickupable / not in view
    ]
    if handle_tool_errors is not False:
        calls.append(("fly", {"to": "moon"}))  # a tool that does not exist: ToolNode itself answers
    ai = AIMessage(content="", tool_calls=[{"name": n, "args": a, "id": f"tc{i}", "type": "tool_call"}
                                           for i, (n, a) in enumerate(calls)])
    graph = StateGraph(MessagesState)
    graph.add_node("tools", node)
    graph.add_edge(START, "tools")
    graph.add_edge("tools", END)
    out = graph.compile().invoke({"messages": [ai]})["messages"][1:]
    assert sorted(m.tool_call_id for m in out) == sorted(f"tc{i}" for i in range(len(calls)))
    status = {m.tool_call_id: m.status for m in out}
    assert status["tc0"] == status["tc1"] == "success"
    assert all(status[f"tc{i}"] == "error" for i in range(2, len(calls)))
    for m in out:
        assert isinstance(m, ToolMessage) and m.content
        if m.status == "error" and m.name != "fly":
            assert "Hint:" in m.content
        _assert_json(m)
    by_id = {m.tool_call_id: m for m in out}
    assert by_id["tc0"].artifact["tool"] == "look_around"  # artifacts come through the ToolNode


def test_tool_calls_are_traced(tmp_path: Any) -> None:
    from eif_agent.tools import JsonlTrace

    path = tmp_path / "trace.jsonl"
    with JsonlTrace(path) as trace:
        s, _ = make_session(trace=trace)
        c = Caller(EIFToolkit(s).get_tools())
        c("look_around")
        c("pickup", object="unicorn")
    recs = [json.loads(line) for line in path.read_text().splitlines()]
    tools = [r for r in recs if r["event"] == "tool"]
    assert [(r["tool"], r["ok"]) for r in tools] == [("look_around", True), ("pickup", False)]
    assert tools[1]["kind"] == "unknown_object" and "Hint" in tools[1]["text"]
    assert sum(r["event"] == "step" for r in recs) == s.steps


def test_open_on_a_garbage_can_looks_in_from_above_and_what_shows_can_be_picked() -> None:
    """House 2's garbage can holds a cloth; "open" on the lidless can is a look over its rim."""
    s, env = make_session(2)
    c = Caller(EIFToolkit(s, strict=True).get_tools())
    c("look_around")
    assert c("navigate_to_object", object="the garbage can").status == "success"
    looked = c("open", object="garbage can")
    assert looked.status == "success", looked.content
    assert looked.content.startswith("Looked into GarbageCan_1 from above") and "Cloth_1" in looked.content
    assert "Opened by you" not in c("describe_map").content  # nothing to close again
    assert c("navigate_to_object", object="Cloth_1").status == "success"
    pick = c("pickup", object="Cloth_1")
    assert pick.status == "success", pick.content
    assert env.world.objects[env.world.held].object_type == "Cloth"
