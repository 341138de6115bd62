"""The parser on the benchmark's dev files: accuracy floors (measured figures minus a margin).

Figures measured when this test was written (docs/models.md): short_dev task type 95.3 %, object
100 %, parent 100 %, movable receptacle 94.7 %; hard_dev some target object among the candidates
79.6 %, some parent 55.4 %. The floors sit about 5 points lower, so a rule change that costs a few
episodes shows here, while the test does not pin every episode.
"""

from __future__ import annotations

import pytest

from eif_agent.errors import MissingDataError
from eif_agent.models.parser_eval import evaluate

pytestmark = pytest.mark.benchmark_data


@pytest.fixture(scope="module")
def scores(embedder) -> dict:
    try:
        return evaluate(embedder=embedder)
    except MissingDataError as err:
        pytest.skip(f"benchmark folder not found ({err.message}); set EIF_BENCHMARK_DIR to ../shared/benchmark")


def test_short_dev_floors(scores: dict) -> None:
    s = scores["short_dev"]
    assert s["episodes"] > 100
    assert s["task_type"] >= 0.90, s["task_type_by_type"]
    assert s["object"] >= 0.95 and s["parent"] >= 0.95 and s["mrecep"] >= 0.85


def test_hard_dev_coverage_floors(scores: dict) -> None:
    h = scores["hard_dev"]
    assert h["episodes"] > 80
    assert h["object_any"] >= 0.74 and h["object_all"] >= 0.68 and h["parent_any"] >= 0.50
    assert h["no_goal"] <= 0.12
