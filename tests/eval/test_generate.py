"""Generated episodes: benchmark format, file round trip, determinism, groups, goals that need work.

Small numbers of episodes (the generator spends most of its time in the expert), generated once
per module; the expert renders at 128 px here to keep the file fast.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

from eif_agent.envs.house.env import HouseEnv
from eif_agent.envs.house.episodes import (
    HOUSE_SCALES,
    load_eif_episode,
    load_episodes,
    parse_episode,
)
from eif_agent.envs.house.procedural import generate_house
from eif_agent.envs.house.scene import House
from eif_agent.errors import InvalidArgumentError, MalformedEpisodeError
from eif_agent.eval.episodes import classify_group
from eif_agent.eval.expert import run_expert
from eif_agent.eval.generate import (
    SCALES,
    add_episodes_parser,
    cmd_episodes,
    generate_episodes,
    words,
    write_episodes,
)
from eif_agent.eval.goals import FinalState, check_goals

RES = 128
REQUIRED = ("instruction", "thought", "task_type", "pddl_params", "output", "input", "positions_set", "house_id",
            "object_name_list")


@pytest.fixture(scope="module")
def short() -> list[dict[str, Any]]:
    return generate_episodes(3, "normal", "short", seed=5, resolution=RES)


@pytest.fixture(scope="module")
def long_and_abstract() -> dict[str, list[dict[str, Any]]]:
    return {g: generate_episodes(1, "normal", g, seed=2, resolution=RES) for g in ("long", "abstract")}


def test_records_have_the_benchmark_fields(short: list[dict[str, Any]]) -> None:
    for rec in short:
        assert all(k in rec for k in REQUIRED)
        assert rec["house_seed"] == rec["house_id"] and rec["house_scale"] == "normal" and rec["group"] == "short"
        assert rec["output"][0]["planning"].startswith("Step 1. Go to the ")
        assert rec["output"][-1]["action"] == "End"
        assert rec["object_name_list"] == [s["arg"] for s in rec["output"] if s["action"] != "End"]
        ep = parse_episode(rec)
        house = generate_house(rec["house_seed"], "normal")
        assert ep.reachable == [tuple(p) for p in house.reachable]
        assert ep.reachable[0] == (house.start.x, house.start.z)  # BFS order from the spawn
        names = {o.name for o in ep.objects}
        assert {"door"} <= names and "SinkBasin" not in names
        assert len(names) == len(ep.objects)  # one entry per category


def test_file_round_trip(short: list[dict[str, Any]], tmp_path: Path) -> None:
    path = write_episodes(short, tmp_path / "gen.json")
    episodes = load_episodes(path)
    assert [e.instruction for e in episodes] == [r["instruction"] for r in short]
    for ep, rec in zip(episodes, short, strict=True):
        house = load_eif_episode(ep)
        assert house.to_dict() == generate_house(rec["house_seed"], "normal").to_dict()
        assert classify_group(ep) == "short"


def test_deterministic_per_seed(short: list[dict[str, Any]]) -> None:
    again = generate_episodes(3, "normal", "short", seed=5, resolution=RES)
    assert json.dumps(again) == json.dumps(short)
    other = generate_episodes(1, "normal", "short", seed=6, resolution=RES)
    assert other[0]["house_seed"] != short[0]["house_seed"]


def test_goal_needs_the_expert(short: list[dict[str, Any]]) -> None:
    """Doing nothing does not meet the goal; the expert's plan does, in the reloaded house."""
    env = HouseEnv(width=RES, height=RES)
    for rec in short:
        ep = parse_episode(rec)
        house = load_eif_episode(ep)
        env.reset(house)
        idle = check_goals(ep.task_type, ep.pddl_params, FinalState.from_env(env))
        assert not idle.success
        result = run_expert(env, house, ep)
        assert result.success and result.goal is not None and result.goal.success
        assert len(result.plan) == len(rec["output"]) - 1


def test_groups(long_and_abstract: dict[str, list[dict[str, Any]]]) -> None:
    (lng,), (abstract,) = long_and_abstract["long"], long_and_abstract["abstract"]
    assert len(lng["output"]) - 1 >= 15
    assert classify_group(parse_episode(lng)) == "long"
    assert classify_group(parse_episode(abstract)) == "abstract"


def test_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    parser = argparse.ArgumentParser(prog="eif")
    add_episodes_parser(parser.add_subparsers(dest="command", required=True))
    out = tmp_path / "cli.json"
    args = parser.parse_args(["episodes", "generate", "--n", "1", "--group", "short", "--seed", "5",
                              "--out", str(out), "--resolution", str(RES)])
    assert args.func(args) == 0 and args.func is cmd_episodes
    assert len(load_episodes(out)) == 1
    assert "wrote 1 short episodes" in capsys.readouterr().out


def test_bad_arguments() -> None:
    assert SCALES == HOUSE_SCALES  # the CLI's literal choices are the loader's scales
    with pytest.raises(InvalidArgumentError):
        generate_episodes(1, "normal", "medium")
    with pytest.raises(InvalidArgumentError):
        generate_episodes(1, "huge", "short")


def test_house_seed_is_validated(short: list[dict[str, Any]]) -> None:
    for bad in ({"house_seed": -1}, {"house_seed": "3"}, {"house_seed": True},
                {"house_scale": "huge"}, {"house_seed": None, "house_scale": "large"}):
        rec = {**short[0], **bad}
        with pytest.raises(MalformedEpisodeError):
            parse_episode(rec)
    plain = {k: v for k, v in short[0].items() if k not in ("house_seed", "house_scale")}
    assert parse_episode(plain).house_seed is None  # a benchmark record: rebuilt, as before


def test_words() -> None:
    assert words("DiningTable") == "dining table"
    assert words("TVStand") == "TV stand"
    assert words("SinkBasin") == "sink"


def _drafts(sampler: Any, seeds: int) -> Iterator[tuple[House, Any, Any]]:
    """(house, facts, draft) for each normal house seed below ``seeds`` where ``sampler`` drafts one."""
    import numpy as np

    from eif_agent.envs.house.catalog import default_catalog
    from eif_agent.eval.generate import Facts

    for seed in range(seeds):
        house = generate_house(seed=seed, scale="normal")
        facts = Facts(house, default_catalog())
        draft = sampler(np.random.default_rng(seed), facts)
        if draft is not None:
            yield house, facts, draft


def test_a_request_for_some_light_accepts_every_lamp_in_the_house() -> None:
    """ "Give me some light" names no lamp: the goal must not single one out (seed 1 once asked for a
    FloorLamp where the agent rightly lit a DeskLamp)."""
    from eif_agent.eval.generate import LAMPS, _abstract_read

    checked = 0
    for _, facts, draft in _drafts(_abstract_read, 40):
        lamps = [t.strip() for t in draft.params.toggle_target.split(",")]
        assert lamps == facts.present(LAMPS)
        checked += len(lamps) > 1
    assert checked, "no house with two lamp types among the seeds tried"


def test_a_tidy_request_accepts_every_small_thing_the_box_takes() -> None:
    """ "Put the small things lying around into a box" names none of them: boxing a remote control
    the generator did not draw must count (``val_abstract_large_s3:33`` once failed for it), while
    the expert still boxes only the two drawn things."""
    from eif_agent.eval.expert import ExpertGoal
    from eif_agent.eval.generate import SMALL_THINGS, _abstract_tidy

    checked = 0
    for house, facts, draft in _drafts(_abstract_tidy, 60):
        drawn = [t.strip() for t in draft.params.object_target.split(",")]
        accepted = [t.strip() for t in draft.params.object_accepted.split(",") if t.strip()]
        assert len(drawn) == 2 and not set(drawn) & set(accepted)
        assert set(drawn + accepted) == {t for t in facts.present(SMALL_THINGS) if facts.accepts("Box", t)
                                         and "Box" not in facts.parent_types.get(t, set())}
        if not accepted:
            continue
        env = HouseEnv(width=RES, height=RES)
        env.reset(house)
        other = next(o for o in house.objects if o.object_type == accepted[0])
        box = next(o for o in house.objects if o.object_type == "Box")
        state = FinalState.from_env(env)
        objects = [dict(o) for o in state.objects]
        for o in objects:  # the remote (or whatever else was not drawn) in the box, nothing else
            if o["objectId"] == box.object_id:
                o["receptacleObjectIds"] = [*(o.get("receptacleObjectIds") or []), other.object_id]
        boxed = FinalState(objects=objects)
        assert check_goals(draft.task_type, draft.params, boxed).success
        assert not check_goals(draft.task_type, replace(draft.params, object_accepted=""), boxed).success
        result = run_expert(env, house, ExpertGoal(draft.task_type, draft.params))
        assert result.success and {s.arg for s in result.plan if s.action == "PickupObject"} == set(drawn)
        checked += 1
        break
    assert checked, "no house with a box and three small things among the seeds tried"
