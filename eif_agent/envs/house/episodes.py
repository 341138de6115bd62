"""The benchmark's episode files: typed records, file discovery, house rebuild.

An EIF episode (``../shared/benchmark/eif_unknown/*.json``) is one instruction
in one ProcTHOR house, but the files carry no house JSON: only an object list
(one entry per category, pivot x/z and AABB footprint) and the reachable
0.25 m grid. This module parses the records strictly, because a silently
mis-read tuple would corrupt a whole evaluation, and every error names the
JSON path of the bad field. :func:`load_eif_episode` turns a record into a
:class:`~eif_agent.envs.house.scene.House` (the geometry lives in
:mod:`eif_agent.envs.house.rebuild`); the conventions are written up in
``docs/episode-rebuild.md``.
"""

from __future__ import annotations

import ast
import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from eif_agent.envs.house.catalog import Catalog
from eif_agent.envs.house.scene import House
from eif_agent.errors import InvalidArgumentError, MalformedEpisodeError, MissingDataError

ENV_VAR = "EIF_BENCHMARK_DIR"
CLI_OPTION = "--benchmark-dir"
EPISODE_SUBDIR = "eif_unknown"
_REQUIRED = ("instruction", "task_type", "pddl_params", "output", "input", "positions_set", "house_id")
_PDDL_STR = ("object_target", "parent_target", "mrecep_target", "toggle_target", "object_accepted")
HOUSE_SCALES = ("normal", "large")  # procedural scales a generated episode may name
_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_TUPLE_RE = re.compile(rf"\(\s*({_NUM}(?:\s*,\s*{_NUM})*)\s*,?\s*\)")
_ENTRY_RE = re.compile(r"\s*([A-Za-z][A-Za-z0-9_]*)\s*:\s*(\([^()]*\))\s*(?:,|$)")
_PAIR = rf"\(\s*({_NUM})\s*,\s*({_NUM})\s*\)"
_PAIRS_RE = re.compile(rf"\[\s*(?:{_PAIR}\s*,\s*)*(?:{_PAIR}\s*,?\s*)?\]")
_PAIR_RE = re.compile(_PAIR)


@dataclass(frozen=True)
class PddlParams:
    """Goal parameters; string values may be comma lists, ``""`` or ``","`` (kept verbatim)."""

    object_target: str = ""
    parent_target: str = ""
    mrecep_target: str = ""
    toggle_target: str = ""
    object_sliced: bool = False
    #: Further classes that count as "a target object" wherever the goal takes any one
    #: (our generated tidy requests list every small thing the box takes here, while
    #: ``object_target`` holds the ones the expert moves). Not in the benchmark's files.
    object_accepted: str = ""

    @property
    def target_names(self) -> str:
        """``object_target`` with ``object_accepted`` joined on, as one comma list.

        An empty target stays empty: it already takes any object.
        """
        if self.object_accepted.strip(", ") and self.object_target.strip(", "):
            return f"{self.object_target},{self.object_accepted}"
        return self.object_target


@dataclass(frozen=True)
class PlanStep:
    """One expert step; positions are ``None`` where the file has ``" "`` (End, unlisted objects)."""

    action: str
    arg: str
    planning: str
    nav_position: tuple[float, float] | None
    object_position: tuple[float, float, float, float] | None


@dataclass(frozen=True)
class ListedObject:
    """One ``input`` entry: the category's pivot (x, z) and full AABB footprint."""

    name: str
    x: float
    z: float
    size_x: float
    size_z: float


@dataclass(frozen=True)
class EifEpisode:
    """One parsed benchmark episode (``split`` is the file stem, ``index`` the list position)."""

    index: int
    split: str
    instruction: str
    task_type: str
    pddl_params: PddlParams
    plan: list[PlanStep]
    objects: list[ListedObject]
    reachable: list[tuple[float, float]]
    house_id: int
    thought: str = ""
    object_name_list: list[str] = field(default_factory=list)
    #: Generated episodes (``eif episodes generate``) name a procedural house instead of a
    #: ProcTHOR id: ``load_eif_episode`` then calls ``generate_house(house_seed, house_scale)``.
    house_seed: int | None = None
    house_scale: str | None = None


def _bad(where: str, what: str) -> MalformedEpisodeError:
    return MalformedEpisodeError(f"{where}: {what}", hint="compare with the format in docs/episode-rebuild.md")


def parse_tuple(text: Any, n: int, where: str) -> tuple[float, ...] | None:
    """A ``"(a, b, ...)"`` string of ``n`` numbers; ``" "``/``""`` means absent (None)."""
    if not isinstance(text, str):
        raise _bad(where, f"expected a string like '({', '.join('x' * n)})', got {type(text).__name__}")
    if not text.strip():
        return None
    m = _TUPLE_RE.fullmatch(text.strip())
    values = [float(v) for v in m.group(1).split(",")] if m else []
    if len(values) != n:
        raise _bad(where, f"expected a tuple of {n} numbers, got {text[:60]!r}")
    return tuple(values)


def _parse_positions(text: Any, where: str) -> list[tuple[float, float]]:
    """``positions_set``: a Python-literal list of (x, z); ``ast.literal_eval`` never runs code."""
    msg = "expected a list of (x, z) pairs"
    if not isinstance(text, str):
        raise _bad(where, f"{msg}, got {type(text).__name__}")
    if _PAIRS_RE.fullmatch(text.strip()):  # the usual shape: a regex is 5x faster than the parser
        pairs = [(float(a), float(b)) for a, b in _PAIR_RE.findall(text)]
        if pairs:
            return pairs
        raise _bad(where, f"{msg} (non-empty)")
    try:
        raw = ast.literal_eval(text)
    except (ValueError, SyntaxError, MemoryError, RecursionError):
        raise _bad(where, f"{msg} (not a Python literal: {text[:60]!r})") from None
    if not isinstance(raw, (list, tuple)) or not raw:
        raise _bad(where, f"{msg} (non-empty)")
    out: list[tuple[float, float]] = []
    for k, p in enumerate(raw):
        ok = isinstance(p, (list, tuple)) and len(p) == 2
        ok = ok and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in p)
        if not ok:
            raise _bad(f"{where}[{k}]", f"{msg}, got {p!r}")
        out.append((float(p[0]), float(p[1])))
    return out


def _parse_input(text: Any, where: str) -> list[ListedObject]:
    """``input``: ``"[Name: (x, z, sx, sz), ...]"``; every character must belong to an entry."""
    if not isinstance(text, str) or not (text.strip().startswith("[") and text.strip().endswith("]")):
        raise _bad(where, "expected a string '[Name: (x, z, sx, sz), ...]'")
    body = text.strip()[1:-1]
    objects: list[ListedObject] = []
    pos = 0
    while body[pos:].strip():
        m = _ENTRY_RE.match(body, pos)
        if m is None:
            raise _bad(where, f"cannot parse an entry at {body[pos : pos + 40]!r}")
        vals = parse_tuple(m.group(2), 4, f"{where}[{len(objects)}] ({m.group(1)})")
        assert vals is not None  # the regex guarantees a non-blank tuple
        objects.append(ListedObject(m.group(1), *vals))
        pos = m.end()
    return objects


def _parse_step(step: Any, where: str) -> PlanStep:
    if not isinstance(step, dict):
        raise _bad(where, "expected an object with action, arg, planning, nav_position, object_position")
    for key in ("action", "arg"):
        if not isinstance(step.get(key), str):
            raise _bad(f"{where}.{key}", "expected a string")
    nav = parse_tuple(step.get("nav_position", " "), 2, f"{where}.nav_position")
    obj = parse_tuple(step.get("object_position", " "), 4, f"{where}.object_position")
    return PlanStep(step["action"], step["arg"], str(step.get("planning", "")), nav, obj)  # type: ignore[arg-type]


def _parse_pddl(raw: Any, where: str) -> PddlParams:
    if not isinstance(raw, dict):
        raise _bad(where, "expected an object")
    kw: dict[str, Any] = {}
    for key in _PDDL_STR:
        value = raw.get(key, "")
        if not isinstance(value, str):
            raise _bad(f"{where}.{key}", f"expected a string, got {value!r}")
        kw[key] = value
    sliced = raw.get("object_sliced", False)
    if not isinstance(sliced, bool):
        raise _bad(f"{where}.object_sliced", f"expected true/false, got {sliced!r}")
    return PddlParams(object_sliced=sliced, **kw)


def parse_episode(record: dict[str, Any], index: int = 0, split: str = "") -> EifEpisode:
    """Validate and type one record; errors name ``episode[index].field``."""
    here = f"episode[{index}]"
    if not isinstance(record, dict):
        raise _bad(here, f"expected an object, got {type(record).__name__}")
    for key in _REQUIRED:
        if key not in record:
            raise _bad(f"{here}.{key}", "missing")
    for key in ("instruction", "task_type"):
        if not isinstance(record[key], str):
            raise _bad(f"{here}.{key}", "expected a string")
    house_id = record["house_id"]
    if not isinstance(house_id, int) or isinstance(house_id, bool):
        raise _bad(f"{here}.house_id", f"expected an integer, got {house_id!r}")
    if not isinstance(record["output"], list):
        raise _bad(f"{here}.output", "expected a list of plan steps")
    plan = [_parse_step(s, f"{here}.output[{k}]") for k, s in enumerate(record["output"])]
    house_seed, house_scale = record.get("house_seed"), record.get("house_scale")
    if house_seed is not None and (not isinstance(house_seed, int) or isinstance(house_seed, bool) or house_seed < 0):
        raise _bad(f"{here}.house_seed", f"expected a non-negative integer, got {house_seed!r}")
    if house_scale is not None and house_scale not in HOUSE_SCALES:
        raise _bad(f"{here}.house_scale", f"expected one of {', '.join(HOUSE_SCALES)}, got {house_scale!r}")
    if house_scale is not None and house_seed is None:
        raise _bad(f"{here}.house_scale", "given without house_seed")
    names = record.get("object_name_list")
    if names is None:
        names = [s.arg for s in plan if s.action != "End"]
    elif not (isinstance(names, list) and all(isinstance(n, str) for n in names)):
        raise _bad(f"{here}.object_name_list", "expected a list of strings")
    return EifEpisode(
        index=index,
        split=split,
        instruction=record["instruction"],
        task_type=record["task_type"],
        pddl_params=_parse_pddl(record["pddl_params"], f"{here}.pddl_params"),
        plan=plan,
        objects=_parse_input(record["input"], f"{here}.input"),
        reachable=_parse_positions(record["positions_set"], f"{here}.positions_set"),
        house_id=house_id,
        thought=str(record.get("thought", "")),
        object_name_list=list(names),
        house_seed=house_seed,
        house_scale=house_scale,
    )


def load_episodes(path: str | Path) -> list[EifEpisode]:
    """Every episode of one file; a corrupt file or bad record names the file (and index)."""
    path = Path(path)
    if not path.is_file():
        raise MissingDataError(f"episode file {path} does not exist", hint=_dir_hint())
    try:
        raw = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise MalformedEpisodeError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(raw, list):
        raise MalformedEpisodeError(f"{path}: expected a JSON list of episodes, got {type(raw).__name__}")
    try:
        return [parse_episode(rec, i, path.stem) for i, rec in enumerate(raw)]
    except MalformedEpisodeError as exc:
        raise MalformedEpisodeError(f"{path}: {exc.message}", hint=exc.hint) from None


def _dir_hint() -> str:
    return f"set {ENV_VAR} or pass {CLI_OPTION} to the folder that holds {EPISODE_SUBDIR}/"


def benchmark_dir(explicit: str | Path | None = None) -> Path:
    """The benchmark folder: ``explicit``, else ``$EIF_BENCHMARK_DIR``, else a ``shared/benchmark``
    above the working directory or this repository. A path that was given but is wrong raises
    rather than falling back, so a typo never evaluates on other data."""
    for given, origin in ((explicit, f"{CLI_OPTION}/explicit path"), (os.environ.get(ENV_VAR), ENV_VAR)):
        if given:
            path = Path(given).expanduser()
            if not path.is_dir():
                raise MissingDataError(f"benchmark folder {path} (from {origin}) does not exist", hint=_dir_hint())
            return path.resolve()
    starts = [Path.cwd().resolve(), Path(__file__).resolve().parents[3]]
    for start in starts:
        for folder in (start, *start.parents):
            candidate = folder / "shared" / "benchmark"
            if candidate.is_dir():
                return candidate
    raise MissingDataError(
        f"no benchmark folder found ({ENV_VAR} unset, no shared/benchmark above {starts[0]} or {starts[1]})",
        hint=_dir_hint(),
    )


@dataclass(frozen=True)
class EpisodeRef:
    """A ``FILE:INDEX`` reference resolved to a file path."""

    path: Path
    index: int

    def load(self) -> EifEpisode:
        episodes = load_episodes(self.path)
        if not 0 <= self.index < len(episodes):
            raise InvalidArgumentError(f"{self.path} has {len(episodes)} episodes; index {self.index} is out of range")
        return episodes[self.index]


def episode_ref(spec: str, root: str | Path | None = None) -> EpisodeRef:
    """Parse ``FILE:INDEX``; a bare FILE (``short_dev``) is looked up in ``<benchmark>/eif_unknown/``."""
    file, sep, idx = spec.rpartition(":")
    if not sep or not file or not re.fullmatch(r"\d+", idx.strip()):
        raise InvalidArgumentError(f"episode reference {spec!r}: expected FILE:INDEX, e.g. short_dev:0")
    path = Path(file).expanduser()
    if not path.is_file() and os.sep not in file and "/" not in file:
        name = file if file.endswith(".json") else f"{file}.json"
        path = benchmark_dir(root) / EPISODE_SUBDIR / name
    if not path.is_file():
        raise MissingDataError(f"episode reference {spec!r}: no file {path}", hint=_dir_hint())
    return EpisodeRef(path, int(idx))


def load_eif_episode(record: EifEpisode | dict[str, Any], catalog: Catalog | None = None) -> House:
    """Rebuild the episode's house for the embedded simulator (see ``docs/episode-rebuild.md``).

    A generated episode (one with ``house_seed``) is regenerated instead: its
    house is procedural and exact, so there is nothing to infer.
    """
    episode = record if isinstance(record, EifEpisode) else parse_episode(record)
    if episode.house_seed is not None:
        from eif_agent.envs.house.procedural import generate_house

        return generate_house(episode.house_seed, episode.house_scale or "normal", catalog=catalog)
    from eif_agent.envs.house.rebuild import rebuild_house  # geometry kept in its own module

    return rebuild_house(episode, catalog)
