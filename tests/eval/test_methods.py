"""The per-episode function and its bookkeeping: failure causes, goal roles, a free instruction's goals,
and one real benchmark episode end to end (result fields, both rule sets, trace)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from eif_agent.envs.house.episodes import PddlParams
from eif_agent.errors import InvalidArgumentError
from eif_agent.eval.methods import (
    RunConfig,
    RunOutcome,
    failure_cause,
    goal_roles,
    parsed_goal_tasks,
)


class Goal:
    def __init__(self, success: bool) -> None:
        self.success = success


def outcome(status: str = "done", kinds: tuple[str, ...] = (), error: str | None = None,
            done_steps: int = 1) -> RunOutcome:
    state = {"status": status, "done_steps": [{"index": k + 1, "text": "x", "action": "navigate"}
                                              for k in range(done_steps)]}
    return RunOutcome(state=state, counters={"steps": 10}, seconds=1.0, failure_kinds=list(kinds), model_error=error)


def test_failure_causes_in_order() -> None:
    roles = [["Apple", "Tomato"], ["DiningTable"]]
    assert failure_cause(outcome(), Goal(True), set(), roles) is None
    assert failure_cause(outcome(error="ModelOutputError: x"), Goal(False), set(), roles) == "model output unusable"
    # any one object class seen is enough for the object role; the parent was never seen
    assert failure_cause(outcome("failed: no DiningTable"), Goal(False), {"tomato"}, roles) == "object never found"
    seen = {"tomato", "diningtable"}
    assert failure_cause(outcome(kinds=("unreachable",)), Goal(False), seen, roles) == "found but not reachable"
    # a frontier out of reach is not the target out of reach
    assert failure_cause(outcome(kinds=("explore:unreachable",)), Goal(False), seen, roles) == "wrong plan"
    assert failure_cause(outcome(kinds=("action_failed",)), Goal(False), seen, roles) == "interaction failed"
    assert failure_cause(outcome("failed: action limit"), Goal(False), seen, roles) == "step or failure limit"
    assert failure_cause(outcome(), Goal(False), seen, roles) == "wrong plan"
    # the planner ended before a first step ("make a meal using objects available in the room" matched nothing):
    # the agent never looked, so "never found" would blame the search
    assert failure_cause(outcome(done_steps=0), Goal(False), set(), roles) == "instruction not understood"
    assert failure_cause(outcome("failed: action limit", done_steps=0), Goal(False), set(), roles) \
        == "object never found"
    # a plan that ran to its end on a bread never asked for the goal's apple: the plan was wrong
    bread = outcome(done_steps=0)
    bread.state["done_steps"] = [{"index": 1, "text": "Go to the Bread", "action": "navigate", "target": "Bread_1"}]
    assert failure_cause(bread, Goal(False), {"bread", "diningtable"}, roles) == "wrong plan"
    # but one that looked for the apple and took a tomato instead did not find it
    stood_in = outcome(done_steps=0)
    stood_in.state["done_steps"] = [{"index": 1, "text": "Go to the Potato", "action": "navigate", "target": "Potato_1",
                                     "substitution": {"wanted": "Apple", "used": "Potato_1", "used_type": "Potato",
                                                      "reason": "x"}}]
    assert failure_cause(stood_in, Goal(False), {"potato", "diningtable"}, roles) == "object never found"


def test_a_failed_walk_to_a_frontier_is_tagged_apart_from_one_to_an_object() -> None:
    from eif_agent.graphs.assemble import failure_kind

    failed = {"ok": False, "kind": "unreachable"}
    assert failure_kind({"kind": "explore", "frontier_id": 3}, failed) == "explore:unreachable"
    assert failure_kind({"kind": "navigate", "target": "Apple_1"}, failed) == "unreachable"
    assert failure_kind(None, {"ok": False, "kind": "budget"}) == "budget"


def test_goal_roles_split_comma_lists_and_alias_sinks() -> None:
    p = PddlParams(object_target="Tomato, Lettuce", parent_target="Sink", mrecep_target=",", toggle_target="")
    assert goal_roles(p) == [["Tomato", "Lettuce"], ["SinkBasin"]]


def test_a_free_instruction_gets_the_goal_its_words_say() -> None:
    (task, params), = parsed_goal_tasks("Put a washed apple in the fridge")
    assert task == "pick_clean_then_place_in_recep" and params.object_target.startswith("Apple")
    assert "Fridge" in params.parent_target
    assert parsed_goal_tasks("asdf qwer") == []


def test_run_config_rejects_unknown_methods_and_ablations() -> None:
    with pytest.raises(InvalidArgumentError, match="film"):
        RunConfig(method="gpt")
    with pytest.raises(InvalidArgumentError, match="no-frontiers"):
        RunConfig(ablation="no-such")


@pytest.mark.benchmark_data
def test_one_benchmark_episode_end_to_end(tmp_path: Path, benchmark_root: Path) -> None:
    from eif_agent.eval.episodes import EvalJob
    from eif_agent.eval.methods import run_episode

    path = benchmark_root / "eif_unknown" / "short_dev.json"
    trace = tmp_path / "t.jsonl"
    rec = run_episode(EvalJob(path=str(path), index=1, split="short_dev", trace=str(trace)))
    assert rec["key"] == "short_dev:1" and rec["success"] is True and rec["failure"] is None
    assert rec["gc_met"] == rec["gc_total"] == 1 and rec["paper_rules"]["success"] is True
    assert rec["expert_success"] and 0 < rec["expert_steps"] <= rec["steps"]
    json.dumps(rec)
    events = [json.loads(line)["event"] for line in trace.read_text().splitlines()]
    assert events[0] == "start" and "episode" in events and events[-1] == "result" and "node" in events
