"""LangChain tools over one agent session (installed as ``eif_agent.tools``).

- :class:`AgentSession`: the heavy objects of one agent in one house (env,
  semantic map, perception, frontier tracker, navigator) and the primitives
  every tool and graph calls (step, look_around, frontiers, navigate, interact).
- :func:`resolve_object`: object names as a model writes them, resolved
  against what the map has seen.
- :class:`EIFToolkit`: the session's LangChain tools (``get_tools()``), each
  returning a short text for the model and a JSON-safe artifact for the trace.

This layer may import envs, perception, mapping and models, never graphs or
eval; it reads only what an agent may (see docs/tools.md).
"""

from eif_agent.tools.resolve import Resolution, class_in_phrase, resolve_object
from eif_agent.tools.session import (
    INTERACTIONS,
    AgentSession,
    InteractResult,
    JsonlTrace,
    NavResult,
    SessionError,
    TraceSink,
    infer_support,
    json_safe,
)
from eif_agent.tools.toolkit import DESCRIPTIONS, TOOL_NAMES, EIFToolkit

__all__ = [
    "DESCRIPTIONS",
    "INTERACTIONS",
    "TOOL_NAMES",
    "AgentSession",
    "EIFToolkit",
    "InteractResult",
    "JsonlTrace",
    "NavResult",
    "Resolution",
    "SessionError",
    "TraceSink",
    "class_in_phrase",
    "infer_support",
    "json_safe",
    "resolve_object",
]
