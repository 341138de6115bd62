"""LangChain's standard tool suites (``langchain_tests``) on our tools.

``ToolsUnitTests`` (construction, name, input schema, example arguments)
applies to every tool and runs here on four of them. ``ToolsIntegrationTests``
(invoke with and without a ``ToolCall``, sync and async; the artifact must not
be None) runs on the two that need no precondition in the house:
``describe_map`` and ``list_frontiers`` are read-only, so repeated
invocations do not depend on each other. It does *not* fit the action tools:
``pickup({"object": "Apple_1"})`` succeeds only after the agent has seen the
apple and walked to it, and an error reply carries no artifact (LangChain
drops the artifact of a handled ``ToolException``), which the suite rejects.
Those tools' error and success paths are covered in ``test_toolkit.py``.

The integration suite's async tests carry no asyncio mark (LangChain's own
repositories run pytest-asyncio in auto mode); this module marks them, since
this project runs it in strict mode and may not override the suite's tests.

The suites take a tool *instance* here (``tool_constructor`` may be one):
our tools close over an :class:`~eif_agent.tools.AgentSession`, which a tool
class could not build from keyword arguments alone.
"""

from __future__ import annotations

import inspect
from functools import cache
from typing import Any

import pytest
from langchain_core.tools import BaseTool
from langchain_tests.integration_tests import ToolsIntegrationTests
from langchain_tests.unit_tests import ToolsUnitTests

from eif_agent.tools import EIFToolkit

from .conftest import make_session

for _name in dir(ToolsIntegrationTests):
    _fn = getattr(ToolsIntegrationTests, _name)
    if _name.startswith("test_") and inspect.iscoroutinefunction(_fn) and not hasattr(_fn, "pytestmark"):
        pytest.mark.asyncio(_fn)


@cache
def _tools() -> dict[str, BaseTool]:
    session, _ = make_session()
    session.look_around()
    return {t.name: t for t in EIFToolkit(session).get_tools()}


class TestLookAroundUnit(ToolsUnitTests):
    @property
    def tool_constructor(self) -> BaseTool:
        return _tools()["look_around"]

    @property
    def tool_invoke_params_example(self) -> dict[str, Any]:
        return {}


class TestNavigateToObjectUnit(ToolsUnitTests):
    @property
    def tool_constructor(self) -> BaseTool:
        return _tools()["navigate_to_object"]

    @property
    def tool_invoke_params_example(self) -> dict[str, Any]:
        return {"object": "Apple_1"}


class TestNavigateToFrontierUnit(ToolsUnitTests):
    @property
    def tool_constructor(self) -> BaseTool:
        return _tools()["navigate_to_frontier"]

    @property
    def tool_invoke_params_example(self) -> dict[str, Any]:
        return {"frontier_id": 3}


class TestPutUnit(ToolsUnitTests):
    @property
    def tool_constructor(self) -> BaseTool:
        return _tools()["put"]

    @property
    def tool_invoke_params_example(self) -> dict[str, Any]:
        return {"receptacle": "CounterTop_1"}


class TestDescribeMapIntegration(ToolsIntegrationTests):
    @property
    def tool_constructor(self) -> BaseTool:
        return _tools()["describe_map"]

    @property
    def tool_invoke_params_example(self) -> dict[str, Any]:
        return {}


class TestListFrontiersIntegration(ToolsIntegrationTests):
    @property
    def tool_constructor(self) -> BaseTool:
        return _tools()["list_frontiers"]

    @property
    def tool_invoke_params_example(self) -> dict[str, Any]:
        return {}
