"""Shared pieces for the tool tests: small generated houses, sessions, a ground-truth guard.

Sessions use small frames (96-128 px) and the torch-free ``HashingTextFeatures``
so the whole folder runs in seconds; the sentence encoder is exercised by the
perception tests and the example.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest
from langchain_core.messages import ToolMessage
from langchain_core.tools import BaseTool

from eif_agent.envs.base import Observation, Pose
from eif_agent.envs.house.env import HouseEnv
from eif_agent.envs.house.procedural import generate_house
from eif_agent.perception import HashingTextFeatures
from eif_agent.tools import AgentSession, EIFToolkit

#: A house whose start room holds small objects and receptacles (pick-and-place without exploring).
PNP_SEED = 3
#: A house whose fridge, seen from the start, holds a tomato and a lettuce.
FRIDGE_SEED = 23


class GroundTruthRead(AssertionError):
    """Raised when agent code touches what only the evaluator may read."""


class GuardedObservation:
    """An observation proxy whose ground-truth fields raise (``objects`` and ``metadata``)."""

    _FORBIDDEN = frozenset({"objects", "metadata"})

    def __init__(self, obs: Observation) -> None:
        object.__setattr__(self, "_obs", obs)

    def __getattr__(self, name: str) -> Any:
        if name in self._FORBIDDEN:
            raise GroundTruthRead(f"agent code read obs.{name} (ground truth)")
        return getattr(object.__getattribute__(self, "_obs"), name)


class NoGroundTruthEnv:
    """An Env wrapper that exposes only reset/step and guards every observation it returns.

    ``world``, ``house`` and ``get_state`` (which holds the world) raise, so
    a session built on it proves the tools never read them.
    """

    def __init__(self, env: HouseEnv) -> None:
        self._env = env

    def reset(self, scene: Any = None, pose: Pose | None = None) -> Any:
        return GuardedObservation(self._env.reset(scene, pose))

    def step(self, action: str, **args: Any) -> Any:
        return GuardedObservation(self._env.step(action, **args))

    def get_state(self) -> dict[str, Any]:
        raise GroundTruthRead("agent code called env.get_state() (it holds the world)")

    def set_state(self, state: dict[str, Any]) -> Any:
        raise GroundTruthRead("agent code called env.set_state()")

    def __getattr__(self, name: str) -> Any:
        raise GroundTruthRead(f"agent code read env.{name}")


def make_session(seed: int = PNP_SEED, size: int = 112, *, features: bool = True, guarded: bool = False,
                 **kwargs: Any) -> tuple[AgentSession, HouseEnv]:
    """A started session in procedural house ``seed`` (and the raw env, for checks in tests only)."""
    env = HouseEnv(size, size)
    agent_env: Any = NoGroundTruthEnv(env) if guarded else env
    obs = agent_env.reset(generate_house(seed))
    session = AgentSession.start(agent_env, obs, extractor=HashingTextFeatures() if features else None, **kwargs)
    return session, env


class Caller:
    """Invoke tools the way a ToolNode does (with a ToolCall), keeping every reply."""

    def __init__(self, tools: list[BaseTool]) -> None:
        self.tools = {t.name: t for t in tools}
        self.replies: list[ToolMessage] = []
        self.calls: list[dict[str, Any]] = []  # the arguments of each call, in order

    def __call__(self, name: str, **args: Any) -> ToolMessage:
        call = {"type": "tool_call", "id": f"call_{len(self.replies)}", "name": name, "args": args}
        msg = self.tools[name].invoke(call)
        assert isinstance(msg, ToolMessage)
        self.replies.append(msg)
        self.calls.append(args)
        return msg


@pytest.fixture
def session() -> AgentSession:
    return make_session()[0]


@pytest.fixture
def caller_for() -> Callable[..., Caller]:
    def build(session: AgentSession, **kw: Any) -> Caller:
        return Caller(EIFToolkit(session, **kw).get_tools())

    return build
