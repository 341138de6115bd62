"""How well :func:`~eif_agent.models.language.parse_instruction` reads the benchmark's instructions.

The benchmark episodes carry the goal the authors' checker tests
(``task_type`` and ``pddl_params``), so the parser can be scored against
them without running an episode. The instructions are only *read* here:
no rule or table in the parser was written from them.

- ``short_dev`` (the 7 ALFRED types): task-type accuracy; object accuracy
  (the parsed object classes equal the ``object_target`` list, as a set, so
  pick-two's "Pillow, RemoteControl" is one answer); parent accuracy over
  the episodes whose type places the object (look_at is left out: ALFRED's
  look_at has no receptacle, and the file's ``parent_target`` there names
  where the object was found); ``parent_in_candidates`` also counts a
  parent that is among the ambiguous readings ("table"); mrecep accuracy
  on the movable-receptacle type; toggle accuracy on look_at.
- ``hard_dev`` (15 abstract types): the parser cannot name the authors'
  type, so the question is whether the expanded goal would lead the agent
  to the right things: the share of episodes where *some* ``object_target``
  class is among the goal's object candidates (the checker accepts any
  target object), where *all* are, and where some ``parent_target`` is
  among its receptacle candidates.
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path
from typing import Any

from eif_agent.envs.house.episodes import EPISODE_SUBDIR, benchmark_dir
from eif_agent.models.embeddings import default_embedder
from eif_agent.models.goal import Goal
from eif_agent.models.language import parse_instruction, prepare


def _names(value: str) -> list[str]:
    """A ``pddl_params`` string as class names: comma lists split, ``""`` and ``","`` empty."""
    return [v.strip().lower() for v in str(value).split(",") if v.strip()]


def _low(xs: list[str]) -> list[str]:
    return [x.lower() for x in xs]


def load_records(split: str, root: str | Path | None = None) -> list[dict[str, Any]]:
    """The raw episode records of ``<benchmark>/eif_unknown/<split>.json``."""
    path = benchmark_dir(root) / EPISODE_SUBDIR / f"{split}.json"
    return json.loads(path.read_text(encoding="utf-8"))


def score_short(records: list[dict[str, Any]], goals: list[Goal]) -> dict[str, Any]:
    """Accuracies of parses against the 7-type file (see module docstring)."""
    n = len(records)
    c: Counter[str] = Counter()
    per_type: dict[str, list[int]] = {}
    for rec, g in zip(records, goals, strict=True):
        p, tt = rec["pddl_params"], rec["task_type"]
        ok_type = g.task_type == tt
        c["type"] += ok_type
        per_type.setdefault(tt, [0, 0])[0] += ok_type
        per_type[tt][1] += 1
        units = g.units()
        want_obj = sorted(set(_names(p["object_target"])))
        c["object"] += sorted({(u.object_target or "").lower() for u in units}) == want_obj
        want_par = set(_names(p["parent_target"]))
        if tt != "look_at_obj_in_light" and want_par:
            c["parent_n"] += 1
            c["parent"] += {(u.parent_target or "").lower() for u in units} == want_par
            c["parent_in_candidates"] += all(
                any(w in _low(u.parent_candidates) for u in units) for w in want_par)
        if tt == "pick_and_place_with_movable_recep":
            c["mrecep_n"] += 1
            c["mrecep"] += (g.mrecep_target or "").lower() in _names(p["mrecep_target"])
        if tt == "look_at_obj_in_light":
            c["toggle_n"] += 1
            c["toggle"] += (g.toggle_target or "").lower() in _names(p["toggle_target"])
    return {
        "episodes": n,
        "task_type": c["type"] / n,
        "object": c["object"] / n,
        "parent": c["parent"] / max(c["parent_n"], 1),
        "parent_in_candidates": c["parent_in_candidates"] / max(c["parent_n"], 1),
        "parent_episodes": c["parent_n"],
        "mrecep": c["mrecep"] / max(c["mrecep_n"], 1),
        "toggle": c["toggle"] / max(c["toggle_n"], 1),
        "task_type_by_type": {k: f"{a}/{b}" for k, (a, b) in sorted(per_type.items())},
    }


def score_hard(records: list[dict[str, Any]], goals: list[Goal]) -> dict[str, Any]:
    """Coverage of the hard file's targets by the expanded goals (see module docstring)."""
    c: Counter[str] = Counter()
    sources: Counter[str] = Counter()
    for rec, g in zip(records, goals, strict=True):
        p = rec["pddl_params"]
        have_obj, have_par = set(_low(g.object_classes())), set(_low(g.parent_classes()))
        want_obj, want_par = set(_names(p["object_target"])), set(_names(p["parent_target"]))
        sources[g.source] += 1
        if want_obj:
            c["obj_n"] += 1
            c["obj_any"] += bool(want_obj & have_obj)
            c["obj_all"] += want_obj <= have_obj
        if want_par:
            c["par_n"] += 1
            c["par_any"] += bool(want_par & have_par)
        c["empty"] += g.is_empty()
    return {
        "episodes": len(records),
        "object_any": c["obj_any"] / max(c["obj_n"], 1),
        "object_all": c["obj_all"] / max(c["obj_n"], 1),
        "object_episodes": c["obj_n"],
        "parent_any": c["par_any"] / max(c["par_n"], 1),
        "parent_episodes": c["par_n"],
        "no_goal": c["empty"] / max(len(records), 1),
        "sources": dict(sources),
    }


def evaluate(root: str | Path | None = None, embedder: Any | None = None,
             use_embeddings: bool = True) -> dict[str, dict[str, Any]]:
    """Parse both dev files and score them; raises MissingDataError when the benchmark is absent.

    ``use_embeddings=False`` scores the word rules alone (no paraphrases, no common sense).
    """
    splits = {split: load_records(split, root) for split in ("short_dev", "hard_dev")}
    emb = (embedder or default_embedder()) if use_embeddings else None
    if emb is not None:
        prepare([r["instruction"] for records in splits.values() for r in records], emb)
    scorers = {"short_dev": score_short, "hard_dev": score_hard}
    return {split: scorers[split](records, [parse_instruction(r["instruction"], embedder=emb,
                                                              use_embeddings=use_embeddings) for r in records])
            for split, records in splits.items()}
