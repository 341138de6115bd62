"""``eif show``: a real traced run replays to the same poses, frontiers and map, and draws its pictures.

One short episode (house 3, "Put an apple in the fridge.", 96 px frames, the
torch-free hashing features) is run once through the real graph with a
JSONL trace; the tests replay it, damage copies of it, and check the files.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image

from eif_agent.envs.base import Pose
from eif_agent.envs.house.env import HouseEnv
from eif_agent.envs.house.procedural import generate_house
from eif_agent.errors import EifError, MissingDataError
from eif_agent.eval.show import (
    TraceFormatError,
    _house_box,
    add_show_parser,
    cmd_show,
    draw_attention_png,
    read_trace,
    replay_trace,
    show_trace,
)
from eif_agent.graphs.builder import AgentSpec, build_agent
from eif_agent.graphs.context import AgentContext, Limits
from eif_agent.mapping.config import MapConfig
from eif_agent.mapping.semantic_map import SemanticMap
from eif_agent.models.base import handle_class
from eif_agent.models.offline_controller import OfflineController
from eif_agent.models.offline_planner import OfflinePlanner
from eif_agent.perception import HashingTextFeatures
from eif_agent.perception.attention import RegionAttention
from eif_agent.tools.session import AgentSession, JsonlTrace

SEED = 3
INSTRUCTION = "Put an apple in the fridge."
SIZE = 96


@dataclass
class Run:
    """The traced run and what the test knows about it from the inside."""

    trace: Path
    map: SemanticMap
    poses: list[Pose]
    frontiers: list[tuple[int, tuple[float, float]]]  # (id, centroid) as the session saw them when walking
    steps: int
    metres: float
    status: str


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Run:
    """The graph on a small house, traced as ``eif run --trace`` does, with the house in the start record.

    The planner is wrapped to set the session's attention targets (and say so
    in the trace), so the replay must reproduce attention-weighted features.
    """
    path = tmp_path_factory.mktemp("show") / "trace.jsonl"
    house = generate_house(SEED)
    env = HouseEnv(SIZE, SIZE)
    obs = env.reset(house)
    feats = HashingTextFeatures()
    trace = JsonlTrace(path, mode="w")
    s = AgentSession.start(env, obs, extractor=feats, attention=RegionAttention(feats), trace=trace, scene=house)
    poses = [obs.pose]
    step = s.step

    def counted(action: str, **args: Any) -> Any:
        o = step(action, **args)
        poses.append(o.pose)
        return o

    s.step = counted  # type: ignore[method-assign]
    chosen: list[tuple[int, tuple[float, float]]] = []
    walk = s.navigate_to_frontier

    def navigate(frontier_id: int, look_around: bool = True) -> Any:
        f = {f.id: f for f in s.frontiers()}[frontier_id]  # cached: the same list the controller saw
        chosen.append((frontier_id, f.centroid_xz))
        return walk(frontier_id, look_around)

    s.navigate_to_frontier = navigate  # type: ignore[method-assign]
    planner = OfflinePlanner(embedder=feats, use_embeddings=False)
    plan = planner.next_step

    def next_step(*a: Any, **k: Any) -> Any:
        st = plan(*a, **k)
        s.targets = tuple(dict.fromkeys(handle_class(c) for c in (st.target, st.receptacle) if c))
        s.record({"event": "targets", "targets": list(s.targets)})
        return st

    planner.next_step = next_step  # type: ignore[method-assign]
    ctx = AgentContext(session=s, planner=planner, controller=OfflineController(embedder=feats),
                       limits=Limits(max_actions=150))
    state: dict[str, Any] = {}
    for chunk in build_agent(AgentSpec()).stream({"instruction": INSTRUCTION}, context=ctx, stream_mode="updates"):
        for update in chunk.values():
            state.update(update or {})
    s.record({"event": "result", "instruction": INSTRUCTION, "status": state.get("status")})
    trace.close()
    assert state.get("status") == "done" and chosen, "the fixture episode should explore, then finish"
    return Run(path, s.map, poses, chosen, s.steps, s.metres, str(state["status"]))


def _copy(run: Run, tmp_path: Path, edit: Any) -> Path:
    lines = run.trace.read_text().splitlines(keepends=True)
    out = tmp_path / "edited.jsonl"
    out.write_text("".join(edit(lines)))
    return out


# ----------------------------------------------------------------------------- replay
def test_replay_matches_the_run_pose_for_pose_frontier_for_frontier_and_cell_for_cell(run: Run) -> None:
    r = replay_trace(run.trace)
    assert r.matched, r.divergences[:2]
    assert r.poses == run.poses and r.recorded == run.poses
    assert [(c.frontier_id, c.xz) for c in r.chosen] == run.frontiers and all(c.exact for c in r.chosen)
    m = r.session.map
    assert np.array_equal(m.explored, run.map.explored) and np.array_equal(m.occupancy, run.map.occupancy)
    assert np.array_equal(m.category, run.map.category) and m.class_names == run.map.class_names
    # the features went through the same attention weights (targets came from the trace)
    assert r.weights and min(r.weights) < 1.0
    np.testing.assert_allclose(m.feature_rows(), run.map.feature_rows(), atol=1e-6)
    assert r.session.steps == run.steps and r.session.metres == pytest.approx(run.metres)
    assert r.status == run.status and r.plan_steps and r.plan_steps[0].targets
    kinds = [i.action for i in r.interactions if i.success]
    assert {"OpenObject", "PickupObject", "PutObject"} <= set(kinds)


def test_a_diverging_replay_is_reported_with_its_step(run: Run, tmp_path: Path) -> None:
    def shift(lines: list[str]) -> list[str]:
        n = 0
        out = []
        for line in lines:
            rec = json.loads(line)
            if rec["event"] == "step":
                n += 1
                if n == 5:
                    rec["pose"]["x"] += 0.25
            out.append(json.dumps(rec) + "\n")
        return out

    r = replay_trace(_copy(run, tmp_path, shift))
    assert not r.matched and r.divergences[0]["step"] == 5 and len(r.divergences) == 1
    assert any("diverges" in w for w in r.warnings)


# ----------------------------------------------------------------------------- pictures
def _valid_image(path: Path) -> Image.Image:
    with Image.open(path) as img:
        img.verify()
    img = Image.open(path)
    assert img.width > 100 and img.height > 100
    return img


def test_show_writes_the_pictures_and_a_summary(run: Run, tmp_path: Path) -> None:
    files = show_trace(run.trace, tmp_path / "show", every=10)
    assert [f.name for f in files] == ["topdown.png", "map.png", "attention.png", "run.gif", "summary.json"]
    for f in files[:3]:
        assert _valid_image(f).format == "PNG"
    gif = _valid_image(files[3])
    assert gif.format == "GIF" and gif.n_frames == run.steps // 10 + 1 + (run.steps % 10 > 0)
    info = json.loads(files[4].read_text())
    assert info["steps"] == run.steps and info["metres"] == round(run.metres, 2)
    assert info["outcome"] == "done" and info["instruction"] == INSTRUCTION and not info["truncated"]
    assert info["replay"]["matched"] and info["plan_steps"] and info["frontiers_chosen"]
    assert info["features"] and info["warnings"] == []


def test_an_eval_trace_shows_its_episode_goal_check_and_failure_cause(run: Run, tmp_path: Path) -> None:
    # eif eval writes an "episode" record and a "result" with the goal check, not eif run's fields
    def as_eval(lines: list[str]) -> list[str]:
        episode = {"event": "episode", "split": "short_dev", "index": 7, "instruction": INSTRUCTION,
                   "task_type": "pick_and_place_simple", "method": "ours", "ablation": None}
        result = {"event": "result", "failure": "wrong plan", "goal": {
            "task_type": "pick_and_place_simple", "rules": "correct", "success": False, "met": 0, "total": 1,
            "conditions": [{"name": "object in parent", "met": False}]}}
        body = [line for line in lines if '"event": "result"' not in line]
        return [body[0], json.dumps(episode) + "\n", *body[1:], json.dumps(result) + "\n"]

    files = show_trace(_copy(run, tmp_path, as_eval), tmp_path / "eval", gif=False)
    info = json.loads(files[-1].read_text())
    assert info["instruction"] == INSTRUCTION and info["outcome"] == "failed: wrong plan"
    assert info["success"] is False and info["goal_conditions"] == "0/1"
    assert info["result"]["split"] == "short_dev" and info["result"]["index"] == 7
    assert info["result"]["failure"] == "wrong plan" and info["result"]["goal_rules"] == "correct"


def test_a_truncated_trace_still_gives_pictures_up_to_its_last_record(run: Run, tmp_path: Path) -> None:
    def cut(lines: list[str]) -> list[str]:
        steps = [i for i, line in enumerate(lines) if '"event": "step"' in line]
        k = steps[40]
        return [*lines[:k], lines[k][: len(lines[k]) // 2]]  # killed while writing step 41

    path = _copy(run, tmp_path, cut)
    trace = read_trace(path)
    assert trace.truncated and len(trace.steps) == 40 and "incomplete" in trace.warnings[0]
    parser = argparse.ArgumentParser()
    add_show_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["show", str(path), "--out", str(tmp_path / "cut"), "--no-gif", "--no-features"])
    assert args.func is cmd_show and cmd_show(args) == 0
    info = json.loads((tmp_path / "cut" / "summary.json").read_text())
    assert info["steps"] == 40 and info["truncated"] and info["outcome"].startswith("interrupted")
    assert info["replay"]["matched"] and not info["features"] and "switched off" in info["features_note"]
    for name in ("topdown.png", "map.png", "attention.png"):
        _valid_image(tmp_path / "cut" / name)


def test_a_run_without_features_says_so_instead_of_failing(tmp_path: Path) -> None:
    env = HouseEnv(SIZE, SIZE)
    house = generate_house(SEED)
    path = tmp_path / "plain.jsonl"
    with JsonlTrace(path, mode="w") as trace:
        n = AgentSession.start(env, env.reset(house), trace=trace, scene=house.to_dict()).look_around()
    r = replay_trace(path)
    assert r.matched and len(r.poses) == n + 1 and not r.session.map.feature_dim
    assert "No Feature" in r.features_note
    _valid_image(draw_attention_png(r, tmp_path / "attention.png"))


def test_a_run_whose_map_grew_replays_cell_for_cell_and_its_gif_keeps_one_size(tmp_path: Path) -> None:
    """A 4 m first grid grows on the first look round (SemanticMap.grow_to): the replay grows it
    the same way, and the GIF's window stays on the house, so every frame has one size."""
    env = HouseEnv(SIZE, SIZE)
    house = generate_house(SEED)
    path = tmp_path / "grown.jsonl"
    with JsonlTrace(path, mode="w") as trace:
        s = AgentSession.start(env, env.reset(house), extractor=HashingTextFeatures(), trace=trace,
                               scene=house.to_dict(), config=MapConfig(extent_m=4.0))
        first = s.map.grid
        s.look_around()
        s.navigate_to_frontier(s.frontiers()[0].id)
    assert s.map.grid != first and s.map.grid.offset_of(first) is not None
    r = replay_trace(path)
    assert r.matched and r.session.map.grid == s.map.grid
    np.testing.assert_array_equal(r.session.map.explored, s.map.explored)
    np.testing.assert_array_equal(r.session.map.occupancy, s.map.occupancy)
    files = show_trace(path, tmp_path / "show", every=5)
    gif = Image.open(next(f for f in files if f.suffix == ".gif"))
    sizes = set()
    for i in range(gif.n_frames):
        gif.seek(i)
        sizes.add(gif.convert("RGB").size)
    assert gif.n_frames > 2 and len(sizes) == 1
    # the window is the house's, whichever grid it is read on: on the 4 m first grid it runs past
    # the grid's edges (and is padded as unseen), and on the grown one it is the same size
    x0, z0, x1, z1 = house.bounds
    box, _ = _house_box(first, house)
    grown, _ = _house_box(s.map.grid, house)
    assert (box[1] - box[0]) * first.resolution >= z1 - z0 and (box[3] - box[2]) * first.resolution >= x1 - x0
    assert (box[1] - box[0], box[3] - box[2]) == (grown[1] - grown[0], grown[3] - grown[2])


# ----------------------------------------------------------------------------- bad input
def test_a_file_that_is_not_a_trace_is_a_clear_error_naming_the_line(run: Run, tmp_path: Path) -> None:
    bad = _copy(run, tmp_path, lambda lines: [lines[0], "this is not json\n", *lines[1:5]])
    with pytest.raises(TraceFormatError, match=r"edited\.jsonl:2: not a JSON line"):
        read_trace(bad)
    other = tmp_path / "other.jsonl"
    other.write_text('{"event": "step", "action": "MoveAhead", "pose": {}}\n{"event": "step"}\n')
    with pytest.raises(TraceFormatError, match=r"other\.jsonl:1: no \"start\" record"):
        read_trace(other)
    notes = tmp_path / "notes.txt"
    notes.write_text("hello\nworld\n")
    with pytest.raises(EifError, match=r"notes\.txt:1"):
        show_trace(notes, tmp_path / "x")
    with pytest.raises(MissingDataError):
        read_trace(tmp_path / "missing.jsonl")


def test_a_trace_without_its_house_needs_one_given(run: Run, tmp_path: Path) -> None:
    def drop_scene(lines: list[str]) -> list[str]:
        head = json.loads(lines[0])
        head.pop("scene")
        return [json.dumps(head) + "\n", *lines[1:30]]

    path = _copy(run, tmp_path, drop_scene)
    with pytest.raises(MissingDataError, match="no house"):
        replay_trace(path)
    assert replay_trace(path, house=SEED, features=False).matched
