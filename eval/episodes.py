"""Evaluation jobs: which benchmark episodes to run, and which Table I cell each one belongs to.

The paper reports every metric per *instruction group* (target-specific short,
target-specific long, abstract) and per *house scale* (normal, large), but the
released files carry neither label: the authors' split is baked into which file
an episode came from (``../shared/docs/paper-code-spec.md`` §1.3). So each
episode is classified here from what it contains, by a rule written out below
and in ``docs/evaluation.md``, and the rule's counts on the dev files are pinned
by ``tests/eval/test_eval_episodes.py`` so that a change shows up in review.

Group (:func:`classify_group`):

1. *abstract* unless the instruction names every goal class: each class of
   ``object_target`` and, except for ``look_at_obj_in_light`` (where
   ``parent_target`` says where the object was found, not where it goes),
   each class of ``parent_target``. "Names" means the rule-based mention
   finder of :mod:`eif_agent.models.names` (catalog names, CamelCase split,
   plurals, catalog and everyday aliases such as "refrigerator" -> Fridge;
   no embeddings, so the rule is deterministic) finds a mention whose readings
   include the class. A kind-of-thing word ("a drink", "some fruit") is not a
   name. An episode whose ``object_target`` is empty (``""``/``","``: "find an
   object") names nothing and is abstract.
2. otherwise *short* when the expert plan has fewer than
   :data:`SHORT_MAX_STEPS` high-level steps (``End`` not counted, the paper's
   ``L_exp = len(output) - 1``), else *long*.

Scale (:func:`classify_scale`): the paper's rule is the house's side length,
[0, 10] m normal and (10, 16] m large. The files carry no floor polygons, so
the side is the longer side of the rebuilt house's bounds
(:func:`~eif_agent.envs.house.episodes.load_eif_episode`), i.e. the extent of
free floor plus listed furniture: the same geometry the simulator runs on.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from eif_agent.errors import InvalidArgumentError, MalformedEpisodeError, MissingDataError
from eif_agent.graphs.context import DEFAULT_MAX_ACTIONS

if TYPE_CHECKING:  # the house layer pulls in numpy: imported where used, so `eif --help` stays instant
    from eif_agent.envs.house.episodes import EifEpisode
    from eif_agent.envs.house.scene import House

Group = Literal["short", "long", "abstract"]
Scale = Literal["normal", "large"]
GoalRules = Literal["correct", "paper"]

GROUPS: tuple[Group, ...] = ("short", "long", "abstract")
SCALES: tuple[Scale, ...] = ("normal", "large")
#: The paper's names for the groups (Table I row blocks).
GROUP_TITLES: dict[str, str] = {
    "short": "Target-specific short",
    "long": "Target-specific long",
    "abstract": "Abstract",
}
SCALE_TITLES: dict[str, str] = {"normal": "Normal-scale", "large": "Large-scale"}
METHODS: tuple[str, ...] = ("ours", "llm-planner", "llm-planner-noreplan", "film")
#: A plan with fewer high-level steps than this is "short" (the paper's 15-step split).
SHORT_MAX_STEPS = 15
#: A house whose longer side is at most this many metres is "normal" scale.
NORMAL_MAX_SIDE_M = 10.0
#: ALFRED's look_at checker has no receptacle; the file's parent_target is where the object was.
_PARENT_NOT_A_GOAL = frozenset({"look_at_obj_in_light"})


# ------------------------------------------------------------------ classification


def pddl_classes(value: str) -> list[str]:
    """A ``pddl_params`` string as class names: comma lists split, ``""``/``","`` give none."""
    return [v.strip() for v in value.split(",") if v.strip()]


def goal_classes(ep: EifEpisode) -> list[str]:
    """The classes an instruction must name to be target-specific (see the module docstring)."""
    classes = pddl_classes(ep.pddl_params.object_target)
    if ep.task_type not in _PARENT_NOT_A_GOAL:
        classes += pddl_classes(ep.pddl_params.parent_target)
    return classes


def named_classes(instruction: str) -> set[str]:
    """Lower-cased catalog classes that the instruction names (rule-based mentions only)."""
    from eif_agent.models.names import find_mentions, tokenize  # loads the catalog vocabulary

    return {c.lower() for m in find_mentions(tokenize(instruction)) if not m.category for c in m.classes}


def names_its_objects(ep: EifEpisode) -> bool:
    """True when every goal class is named; an episode without an object target names nothing."""
    if not pddl_classes(ep.pddl_params.object_target):
        return False
    named = named_classes(ep.instruction)
    return all(c.lower() in named for c in goal_classes(ep))


def expert_plan_steps(ep: EifEpisode) -> int:
    """High-level expert steps without ``End`` (5 hard_dev plans end without one)."""
    return sum(1 for s in ep.plan if s.action != "End")


def classify_group(ep: EifEpisode) -> Group:
    """Instruction group: abstract, else short (< 15 expert steps) or long."""
    if not names_its_objects(ep):
        return "abstract"
    return "short" if expert_plan_steps(ep) < SHORT_MAX_STEPS else "long"


def house_side_m(ep: EifEpisode, house: House | None = None) -> float:
    """Longer side of the rebuilt house's bounds, in metres (rebuilds when ``house`` is None)."""
    from eif_agent.envs.house.episodes import load_eif_episode

    x0, z0, x1, z1 = (house or load_eif_episode(ep)).bounds
    return max(x1 - x0, z1 - z0)


def reachable_side_m(ep: EifEpisode) -> float:
    """Longer side of the reachable grid's extent plus one 0.25 m cell (for comparison only)."""
    xs = [p[0] for p in ep.reachable]
    zs = [p[1] for p in ep.reachable]
    return max(max(xs) - min(xs), max(zs) - min(zs)) + 0.25


def classify_scale(ep: EifEpisode, house: House | None = None) -> Scale:
    """House scale: normal when the longer side is at most 10 m, else large."""
    return "normal" if house_side_m(ep, house) <= NORMAL_MAX_SIDE_M + 1e-9 else "large"


def classify(ep: EifEpisode, house: House | None = None) -> tuple[Group, Scale]:
    """The Table I cell of an episode: ``(group, scale)``."""
    return classify_group(ep), classify_scale(ep, house)


# ------------------------------------------------------------------ jobs


def derive_seed(run_seed: int, key: str) -> int:
    """A per-episode seed from the run's seed and the episode key.

    Hashing (not ``run_seed + index``) keeps episodes' seeds independent of one
    another and of the order or worker on which they run, so a result depends
    only on ``(run_seed, key)``.
    """
    digest = hashlib.sha256(f"{run_seed}:{key}".encode()).digest()
    return int.from_bytes(digest[:4], "big") & 0x7FFFFFFF


@dataclass(frozen=True)
class EvalJob:
    """One episode to run under one configuration; picklable, so it crosses process and Ray borders.

    ``key`` (``"short_dev:7"``, the same ``FILE:INDEX`` form ``eif run --episode``
    takes) identifies the episode inside one results directory; the configuration
    fields (method .. run_seed) are the same for every job of a directory and are
    checked against ``run.json`` when a run resumes.
    """

    path: str
    index: int
    split: str
    method: str = "ours"
    ablation: str | None = None
    planner: str | None = None
    controller: str | None = None
    goal_rules: GoalRules = "correct"
    seed: int = 0
    trace: str | None = None
    run_seed: int = 0
    max_actions: int = DEFAULT_MAX_ACTIONS
    group: Group = "short"
    scale: Scale = "normal"
    task_type: str = ""
    instruction: str = ""
    expert_plan_steps: int = 0
    goal_total: int | None = None

    @property
    def key(self) -> str:
        return f"{self.split}:{self.index}"

    def config(self) -> dict[str, Any]:
        """What must match for results to share a directory (and a summary)."""
        return {"method": self.method, "ablation": self.ablation, "planner": self.planner,
                "controller": self.controller, "goal_rules": self.goal_rules, "seed": self.run_seed,
                "max_actions": self.max_actions}

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def episode(self) -> EifEpisode:
        """The parsed episode (files are parsed once per process)."""
        return _cached_file(self.path)[self.index]


_FILE_CACHE: dict[tuple[str, float], list[EifEpisode]] = {}


def _cached_file(path: str) -> list[EifEpisode]:
    from eif_agent.envs.house.episodes import load_episodes

    stamp = (path, os.path.getmtime(path))
    if stamp not in _FILE_CACHE:
        _FILE_CACHE.clear()  # one file at a time is what a worker needs
        _FILE_CACHE[stamp] = load_episodes(path)
    return _FILE_CACHE[stamp]


def resolve_episode_path(spec: str, root: str | Path | None = None) -> tuple[Path, int | None]:
    """``PATH``, ``PATH:INDEX``, or a bare name (``short_dev``) under ``<benchmark>/eif_unknown/``."""
    from eif_agent.envs.house.episodes import EPISODE_SUBDIR, benchmark_dir

    file, index = spec, None
    head, sep, tail = spec.rpartition(":")
    if sep and head and re.fullmatch(r"\d+", tail.strip()):
        file, index = head, int(tail)
    path = Path(file).expanduser()
    if not path.is_file() and "/" not in file and os.sep not in file:
        name = file if file.endswith(".json") else f"{file}.json"
        path = benchmark_dir(root) / EPISODE_SUBDIR / name
    if not path.is_file():
        raise MissingDataError(f"episode file {spec!r}: no file {path}",
                               hint="give a path to an episode JSON file, or short_dev / hard_dev "
                                    "(looked up under $EIF_BENCHMARK_DIR or ../shared/benchmark)")
    return path.resolve(), index


def _episode_line(path: Path, index: int) -> int | None:
    """The 1-based line where top-level element ``index`` of a JSON list starts (for error messages)."""
    try:
        text = path.read_text(encoding="utf-8")
        decoder, pos = json.JSONDecoder(), text.index("[") + 1
        for k in range(index + 1):
            while text[pos] in " \t\r\n,":
                pos += 1
            if k == index:
                return text.count("\n", 0, pos) + 1
            _, pos = decoder.raw_decode(text, pos)
    except (ValueError, IndexError, OSError):
        return None
    return None


def load_checked(path: Path) -> list[EifEpisode]:
    """``load_episodes``, with the line of the offending episode added to a field error."""
    from eif_agent.envs.house.episodes import load_episodes

    try:
        return load_episodes(path)
    except MalformedEpisodeError as exc:
        m = re.search(r"episode\[(\d+)\]", exc.message)
        line = _episode_line(path, int(m.group(1))) if m else None
        if line is None:
            raise
        raise MalformedEpisodeError(f"{exc.message} (the episode starts on line {line})", hint=exc.hint) from None


def goal_total(ep: EifEpisode, rules: GoalRules) -> int:
    """How many goal conditions the episode's checker has (the paper's ``ts``).

    The list of conditions depends on the task type and its parameters only, not
    on the final state, so it is known before the episode runs: an episode that
    raises still counts its conditions as unmet in a micro-averaged GC. An unknown
    task type fails here, before any episode runs, instead of scoring 0/0.
    """
    from eif_agent.eval.goals import FinalState, check_goals

    return check_goals(ep.task_type, ep.pddl_params, FinalState(objects=[]), rules=rules).total


def check_ablation(name: str | None) -> str | None:
    """``None`` for the full method (``None``, ``"none"``, ``"ours"``), else a known ablation name.

    Checked here, before any episode runs, so a typo fails in a second with the
    list of names instead of as an error record on every episode.
    """
    if name in (None, "", "none", "ours"):
        return None
    from eif_agent.graphs.ablations import ABLATIONS  # the graph layer: imported only when asked

    if name not in ABLATIONS:
        raise InvalidArgumentError(f"unknown ablation {name!r}", hint="one of: " + ", ".join(ABLATIONS))
    return name


def load_jobs(
    paths: list[str] | tuple[str, ...],
    limit: int | None = None,
    *,
    method: str = "ours",
    ablation: str | None = None,
    planner: str | None = None,
    controller: str | None = None,
    goal_rules: GoalRules = "correct",
    seed: int = 0,
    max_actions: int = DEFAULT_MAX_ACTIONS,
    trace_dir: str | Path | None = None,
    root: str | Path | None = None,
) -> list[EvalJob]:
    """Jobs for every episode of ``paths`` (``limit``: the first N of *each* file), in file order.

    Every file is parsed and every episode classified up front, so a malformed
    file fails before any episode runs, naming the file, the JSON path and line.
    """
    if method not in METHODS:
        raise InvalidArgumentError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    if goal_rules not in ("correct", "paper"):
        raise InvalidArgumentError(f"goal rules {goal_rules!r}: expected 'correct' or 'paper'")
    ablation = check_ablation(ablation)
    if limit is not None and limit < 1:
        raise InvalidArgumentError(f"--limit {limit}: expected a positive number of episodes per file")
    jobs: list[EvalJob] = []
    seen: dict[str, str] = {}
    for spec in paths:
        path, only = resolve_episode_path(spec, root)
        episodes = load_checked(path)
        if only is not None:
            if not 0 <= only < len(episodes):
                raise InvalidArgumentError(f"{path} has {len(episodes)} episodes; index {only} is out of range")
            episodes = [episodes[only]]
        elif limit is not None:
            episodes = episodes[:limit]
        for ep in episodes:
            key = f"{ep.split}:{ep.index}"
            if key in seen:
                if seen[key] == str(path):
                    continue  # the same episode listed twice (short_dev and short_dev:3)
                raise InvalidArgumentError(f"two episode files give the key {key}: {seen[key]} and {path}",
                                           hint="rename one file; the file stem names the split")
            seen[key] = str(path)
            group, scale = classify(ep)
            trace = str(Path(trace_dir) / f"{ep.split}-{ep.index}.jsonl") if trace_dir is not None else None
            jobs.append(EvalJob(
                path=str(path), index=ep.index, split=ep.split, method=method, ablation=ablation,
                planner=planner, controller=controller, goal_rules=goal_rules, seed=derive_seed(seed, key),
                trace=trace, run_seed=seed, max_actions=max_actions, group=group, scale=scale, task_type=ep.task_type,
                instruction=ep.instruction, expert_plan_steps=expert_plan_steps(ep),
                goal_total=goal_total(ep, goal_rules),
            ))
    return jobs
