"""A LangChain agent (``langchain.agents.create_agent``) that moves an object using our tools alone.

The chat model is *scripted*: :class:`ScriptedChatModel` plays a small
pick-and-place policy instead of calling an LLM, so the example runs offline
and deterministically. Everything else is the real thing: ``create_agent``
builds its LangGraph loop, the model emits ``AIMessage(tool_calls=[...])``, the
agent's ``ToolNode`` runs :class:`~eif_agent.tools.EIFToolkit` tools against an
:class:`~eif_agent.tools.AgentSession` in a generated house, and the tool
messages (text for the model, artifact for the trace) come back.

The policy reads the tools' artifacts (structured twins of the texts) to choose
its arguments: look around, describe the map, walk to a visible small object,
pick it up, walk to a receptacle that accepts it, put it there. An error
message (an object out of reach, a full shelf) makes it try the next
candidate, as an LLM would after reading the hint.

Swap ``ScriptedChatModel`` for any tool-calling chat model (``init_chat_model``,
``ChatOpenAI`` on a vLLM server, ...) and the same agent runs on a real LLM.

Run: ``python examples/create_agent_drives_tools.py --seed 3 [--features hashing|sentence|none]``
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Generator, Sequence
from typing import Any

from langchain.agents import create_agent
from langchain_core.language_models import BaseChatModel
from langchain_core.messages import AIMessage, BaseMessage, ToolMessage
from langchain_core.outputs import ChatGeneration, ChatResult
from pydantic import ConfigDict, PrivateAttr

from eif_agent.envs.house.catalog import default_catalog
from eif_agent.envs.house.env import HouseEnv
from eif_agent.envs.house.procedural import generate_house
from eif_agent.perception import FeatureExtractor, HashingTextFeatures
from eif_agent.tools import AgentSession, EIFToolkit, JsonlTrace

Policy = Generator[AIMessage, list[ToolMessage], None]

SYSTEM_PROMPT = (
    "You are a household robot in a house you have never seen. Use the tools to look around, find objects, "
    "walk to them and move them. Only objects on your map can be acted on."
)


class ScriptedChatModel(BaseChatModel):
    """A chat model that plays a policy generator instead of calling an LLM.

    The generator yields the next ``AIMessage`` and receives the tool messages
    that answered the previous one; when it finishes, the model says it is done.
    ``bind_tools`` returns the model itself: the script already knows the tools.
    """

    model_config = ConfigDict(arbitrary_types_allowed=True)

    policy_factory: Callable[[], Policy]
    _policy: Policy | None = PrivateAttr(default=None)
    _turn: int = PrivateAttr(default=0)

    @property
    def _llm_type(self) -> str:
        return "scripted"

    def bind_tools(self, tools: Sequence[Any], **kwargs: Any) -> ScriptedChatModel:  # type: ignore[override]
        return self

    def _generate(self, messages: list[BaseMessage], stop: list[str] | None = None,
                  run_manager: Any = None, **kwargs: Any) -> ChatResult:
        replies: list[ToolMessage] = []
        for m in reversed(messages):
            if not isinstance(m, ToolMessage):
                break
            replies.insert(0, m)
        try:
            if self._policy is None:
                self._policy = self.policy_factory()
                message = next(self._policy)
            else:
                message = self._policy.send(replies)
        except StopIteration:
            message = AIMessage(content="I am done.")
        return ChatResult(generations=[ChatGeneration(message=message)])


def call(name: str, turn: list[int], **args: Any) -> AIMessage:
    """An AIMessage with one tool call (a unique id per call, as a provider would give)."""
    turn[0] += 1
    return AIMessage(content="", tool_calls=[{"name": name, "args": args, "id": f"call_{turn[0]}", "type": "tool_call"}])


def pick_and_place() -> Policy:
    """Look, pick the nearest small object that can be taken, put it on another receptacle that accepts it."""
    catalog = default_catalog()
    turn = [0]
    yield call("look_around", turn)
    [desc] = yield call("describe_map", turn)
    objects = desc.artifact["objects"]
    candidates = [o for o in objects if catalog.get(o["type"]).pickupable and not o["where"].startswith("in ")]
    held = None
    for obj in candidates[:4]:
        [nav] = yield call("navigate_to_object", turn, object=obj["handle"])
        if nav.status == "error":
            continue
        [pick] = yield call("pickup", turn, object=obj["handle"])
        if pick.status != "error":
            held = obj
            break
    if held is None:
        yield AIMessage(content="I could not pick anything up here.")
        return
    support = held["where"].split(" ")[-1] if held["where"] else None
    [desc] = yield call("describe_map", turn)
    receptacles = [o for o in desc.artifact["objects"]
                   if catalog.get(o["type"]).accepts(held["type"]) and o["handle"] != support
                   and not catalog.get(o["type"]).pickupable and not catalog.get(o["type"]).openable]
    for rec in receptacles[:4]:
        [nav] = yield call("navigate_to_object", turn, object=rec["handle"])
        if nav.status == "error":
            continue
        [put] = yield call("put", turn, receptacle=rec["handle"])
        if put.status != "error":
            yield AIMessage(content=f"Done: {held['handle']} is now on {rec['handle']}.")
            return
    yield AIMessage(content=f"I hold {held['handle']} but found no receptacle to put it on.")


def make_extractor(kind: str) -> FeatureExtractor | None:
    if kind == "none":
        return None
    if kind == "hashing":
        return HashingTextFeatures()
    from eif_agent.perception import SentenceEncoderFeatures

    return SentenceEncoderFeatures()


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=3, help="procedural house seed")
    ap.add_argument("--size", type=int, default=160, help="camera resolution (pixels)")
    ap.add_argument("--features", choices=("sentence", "hashing", "none"), default="sentence",
                    help="map features: the offline sentence encoder (default), a fast hashing stand-in, none")
    ap.add_argument("--trace", default=None, help="write a JSONL trace of every action and tool call here")
    args = ap.parse_args(argv)

    env = HouseEnv(args.size, args.size)
    obs = env.reset(generate_house(args.seed))
    trace = JsonlTrace(args.trace) if args.trace else None
    session = AgentSession.start(env, obs, extractor=make_extractor(args.features), trace=trace, max_steps=500)
    tools = EIFToolkit(session).get_tools()
    agent = create_agent(ScriptedChatModel(policy_factory=pick_and_place), tools, system_prompt=SYSTEM_PROMPT)

    result = agent.invoke({"messages": [("user", "Tidy up: put one small object somewhere else.")]},
                          {"recursion_limit": 100})
    for m in result["messages"]:
        if isinstance(m, ToolMessage):
            print(f"[{m.name} {m.status}] {m.content}")
            json.dumps(m.artifact)  # artifacts are JSON-safe
        elif isinstance(m, AIMessage) and m.content:
            print(f"[assistant] {m.content}")
    final = result["messages"][-1].content
    if trace is not None:
        trace.close()
    print(f"steps {session.steps}, walked {session.metres:.1f} m, holding {session.held_handle or 'nothing'}")
    return 0 if isinstance(final, str) and final.startswith("Done") else 1


if __name__ == "__main__":
    sys.exit(main())
