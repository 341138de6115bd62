"""The benchmark runner: every job through one per-episode callable, resumable, in parallel.

``run_eval(jobs, run_one, out_dir)`` calls ``run_one(job) -> dict`` once per
episode and appends each result to ``out_dir/results.jsonl`` the moment it
arrives, written by the parent process only (one writer, so lines never
interleave) and fsync-ed, so a killed run loses at most the episodes that were
still running. Re-running with the same ``out_dir`` skips every key already in
the file; a torn last line (the writer was killed mid-line) is detected, cut
off and that episode run again. ``summary.json`` is rebuilt from the whole file
at the end, sorted by key, so it is the same for any worker count or
completion order.

Why a callable: the runner knows nothing of agents. The real ``run_one`` is
``eif_agent.eval.methods.run_episode``; tests pass fakes. For ``workers > 1``
(a spawn-context process pool) and for Ray it must be picklable, i.e. a
top-level function of an importable module.

An exception inside ``run_one`` becomes a result with ``failure="error: ..."``
and its traceback in ``out_dir/errors/<key>.txt``; a worker process that dies
(segfault, out of memory) breaks the pool, and the episodes that were running
are retried one at a time, so the one that kills its worker is recorded as an
error and the others are not blamed. Nothing ends the run but the caller.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import pickle
import subprocess
import sys
import threading
import time
import traceback
import warnings
from collections import Counter
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from eif_agent.errors import InvalidArgumentError, MissingDependencyError
from eif_agent.eval import metrics
from eif_agent.eval.episodes import GROUPS, SCALES, EvalJob
from eif_agent.graphs.context import DEFAULT_MAX_ACTIONS

RunOne = Callable[[EvalJob], dict[str, Any]]
Averaging = Literal["alfred", "paper"]

RESULTS = "results.jsonl"
SUMMARY = "summary.json"
MANIFEST = "run.json"
ERRORS = "errors"
#: The failure taxonomy a result's ``failure`` is drawn from (or ``"error: <what>"``), None on success.
FAILURE_CAUSES: tuple[str, ...] = (
    "object never found",
    "found but not reachable",
    "interaction failed",
    "wrong plan",
    "step or failure limit",
    "model output unusable",
    "instruction not understood",
)
#: Fields of a per-episode result; the runner fills the job-derived ones when run_one leaves them out.
JOB_FIELDS = ("key", "split", "index", "group", "scale", "method", "ablation", "instruction", "task_type")
METRIC_FIELDS = ("success", "gc_met", "gc_total", "steps", "decisions", "expert_steps", "expert_path_m", "path_m")
RESULT_FIELDS = (*JOB_FIELDS, *METRIC_FIELDS, "failure", "seconds", "trace")


# ------------------------------------------------------------------ the results file


def read_results(path: str | Path, *, repair: bool = False) -> list[dict[str, Any]]:
    """Every complete result line of ``path`` (first one per key), oldest first.

    A line that is not a JSON object with a ``key`` (a torn write, a killed run)
    is dropped with a warning; with ``repair`` the file is rewritten without it,
    atomically, so the next append starts on a clean line.
    """
    path = Path(path)
    if not path.is_file():
        return []
    raw = path.read_bytes()
    records: list[dict[str, Any]] = []
    seen: set[str] = set()
    dropped: list[int] = []
    duplicates = 0
    lines = raw.split(b"\n")
    for n, line in enumerate(lines, 1):
        if not line.strip():
            continue
        complete = n < len(lines)  # the part after the last newline was never finished
        try:
            rec = json.loads(line) if complete else None
        except (json.JSONDecodeError, UnicodeDecodeError):
            rec = None
        if not isinstance(rec, dict) or not isinstance(rec.get("key"), str):
            dropped.append(n)
            continue
        if rec["key"] in seen:
            duplicates += 1
            continue
        seen.add(rec["key"])
        records.append(rec)
    if dropped:
        warnings.warn(f"{path}: dropped unreadable line(s) {dropped} (an interrupted write); "
                      "those episodes run again", stacklevel=2)
    if repair and (dropped or duplicates):
        tmp = path.with_suffix(".jsonl.tmp")
        with open(tmp, "w", encoding="utf-8") as f:
            for rec in records:
                f.write(json.dumps(rec, sort_keys=True) + "\n")
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    return records


class ResultWriter:
    """Appends one JSON line per result and fsyncs it, so a finished episode survives a kill."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._f = open(path, "a", encoding="utf-8")  # noqa: SIM115 - held open for the run

    def write(self, record: dict[str, Any]) -> None:
        self._f.write(json.dumps(record, sort_keys=True) + "\n")
        self._f.flush()
        os.fsync(self._f.fileno())

    def close(self) -> None:
        self._f.close()


# ------------------------------------------------------------------ one episode


def _now() -> float:
    return time.perf_counter()


def call_run_one(run_one: RunOne, job: EvalJob) -> tuple[dict[str, Any] | None, str | None, float]:
    """Run one episode, catching everything: ``(result, traceback_text, seconds)``.

    Top-level so the pool and Ray can ship it to a worker; the traceback travels
    back as text because not every exception pickles.
    """
    t0 = _now()
    try:
        result = run_one(job)
        if not isinstance(result, dict):
            raise TypeError(f"run_one returned {type(result).__name__}, expected a dict")
        return result, None, _now() - t0
    except (Exception, SystemExit) as exc:  # one episode must never end the run; Ctrl-C still does
        tb = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
        return None, f"{type(exc).__name__}: {exc}\n\n{tb}", _now() - t0


def _safe_name(key: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "-" for c in key)


def error_record(job: EvalJob, what: str, seconds: float, traceback_file: str | None) -> dict[str, Any]:
    """The result of an episode that raised or whose worker died: a failure, not a gap."""
    return {
        **job_fields(job), "success": False, "gc_met": 0, "gc_total": job.goal_total or 0, "steps": 0,
        "decisions": 0,
        "expert_steps": None, "expert_path_m": None, "path_m": 0.0, "failure": f"error: {what}",
        "seconds": round(seconds, 3), "trace": job.trace, "traceback": traceback_file,
    }


def job_fields(job: EvalJob) -> dict[str, Any]:
    """The fields a result inherits from its job (run_one may return them too; they must agree)."""
    return {"key": job.key, "split": job.split, "index": job.index, "group": job.group, "scale": job.scale,
            "method": job.method, "ablation": job.ablation, "instruction": job.instruction,
            "task_type": job.task_type, "expert_plan_steps": job.expert_plan_steps, "seed": job.seed}


_warned_causes: set[str] = set()


def finish_record(job: EvalJob, result: dict[str, Any], seconds: float) -> dict[str, Any]:
    """Merge run_one's result over the job's fields and check it; a bad result raises ValueError."""
    if "key" in result and result["key"] != job.key:
        raise ValueError(f"run_one returned key {result['key']!r} for job {job.key!r}")
    record = {**job_fields(job), "trace": job.trace, **result}
    record.setdefault("seconds", round(seconds, 3))
    missing = [f for f in ("success", "gc_met", "gc_total", "steps", "decisions", "path_m") if f not in record]
    if missing:
        raise ValueError(f"run_one's result for {job.key} lacks {missing}")
    for name in ("gc_met", "gc_total", "steps", "decisions"):
        value = record[name]
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise ValueError(f"run_one's result for {job.key}: {name}={value!r}, expected a count >= 0")
    if record["gc_met"] > record["gc_total"]:
        raise ValueError(f"run_one's result for {job.key}: gc_met {record['gc_met']} > gc_total {record['gc_total']}")
    record.setdefault("failure", None)
    cause = record["failure"]
    known = cause is None or cause in FAILURE_CAUSES or str(cause).startswith("error: ")
    if not known and cause not in _warned_causes:
        _warned_causes.add(cause)
        warnings.warn(f"failure cause {cause!r} is not in the taxonomy {FAILURE_CAUSES}", stacklevel=2)
    record["success"] = bool(record["success"])
    return record


# ------------------------------------------------------------------ summary


def _key_order(key: str) -> tuple[str, int, str]:
    split, _, index = key.rpartition(":")
    return (split, int(index), "") if index.isdigit() else (key, -1, key)


def summarize(records: Iterable[dict[str, Any]], *, config: dict[str, Any] | None = None,
              averaging: Averaging = "alfred") -> dict[str, Any]:
    """``summary.json``: metrics per (group, scale) cell and per task type, failure counts.

    Rates are percentages; ``Path`` is metres. Records are sorted by key first, so
    the summary does not depend on the order in which episodes finished.
    """
    recs = sorted(records, key=lambda r: _key_order(r["key"]))
    config = config or {}
    cells = []
    for group in GROUPS:
        for scale in SCALES:
            part = [r for r in recs if r.get("group") == group and r.get("scale") == scale]
            if part:
                cells.append({"group": group, "scale": scale, **cell_metrics(part, averaging)})
    by_type = []
    for tt in sorted({str(r.get("task_type", "")) for r in recs}):
        part = [r for r in recs if str(r.get("task_type", "")) == tt]
        by_type.append({"task_type": tt, **cell_metrics(part, averaging)})
    failures = Counter(str(r["failure"]) for r in recs if r.get("failure"))
    return {
        "method": config.get("method", recs[0].get("method") if recs else None),
        "ablation": config.get("ablation", recs[0].get("ablation") if recs else None),
        "goal_rules": config.get("goal_rules"),
        "averaging": averaging,
        "planner": config.get("planner"),
        "controller": config.get("controller"),
        "seed": config.get("seed"),
        "n": len(recs),
        "all": cell_metrics(recs, averaging) if recs else None,
        "cells": cells,
        "by_task_type": by_type,
        "failures": dict(sorted(failures.items(), key=lambda kv: (-kv[1], kv[0]))),
        "errors": sorted(r["key"] for r in recs if str(r.get("failure") or "").startswith("error: ")),
    }


def cell_metrics(records: list[dict[str, Any]], averaging: Averaging) -> dict[str, Any]:
    """SR, PLWSR, GC, PLWGC (percent) and Path (m) of one group of results, with its ``n``.

    :func:`eif_agent.eval.metrics.summarize` does the arithmetic; this picks the
    step counts each averaging compares. ``alfred``: T = low-level ``steps``,
    L* = the expert's low-level ``expert_steps``. ``paper`` (its PLW counts
    high-level steps, paper-code-spec §2.2): T = controller ``decisions``,
    L* = ``expert_plan_steps``. An episode that raised has no measured L*; it
    gets the mean L* of the others in the group, so it weighs like an average
    episode in the L*-weighted PLW instead of dropping out of the denominator.
    """
    if averaging == "alfred":
        known = [int(r["expert_steps"]) for r in records if r.get("expert_steps") is not None]
        fill = round(sum(known) / len(known)) if known else 1
        pairs = [(int(r.get("steps") or 0), int(r["expert_steps"]) if r.get("expert_steps") is not None else fill)
                 for r in records]
    else:
        pairs = [(int(r.get("decisions") or 0), int(r.get("expert_plan_steps") or 0)) for r in records]
    results = [metrics.EpisodeResult(success=bool(r["success"]), gc_met=int(r.get("gc_met") or 0),
                             gc_total=int(r.get("gc_total") or 0), steps_taken=t, expert_steps=e,
                             path_m=float(r.get("path_m") or 0.0))
               for r, (t, e) in zip(records, pairs, strict=True)]
    m = metrics.summarize(results, averaging)
    return {"n": m.n, "SR": m.sr, "PLWSR": m.plwsr, "GC": m.gc, "PLWGC": m.plwgc, "Path": m.path_m}


# ------------------------------------------------------------------ the run


def code_version() -> str | None:
    """``git describe`` of this checkout (``-dirty`` when modified), to stamp a summary; None outside git."""
    try:
        out = subprocess.run(["git", "describe", "--always", "--dirty"], cwd=Path(__file__).resolve().parent,
                             capture_output=True, text=True, timeout=5, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def _check_manifest(out_dir: Path, jobs: list[EvalJob], averaging: Averaging) -> dict[str, Any]:
    """One directory holds one configuration: refuse to mix another method's results into it."""
    configs = {json.dumps(j.config(), sort_keys=True) for j in jobs}
    if len(configs) > 1:
        raise InvalidArgumentError("jobs of one run must share method, ablation, planner, controller, "
                                   f"goal rules and seed; got {sorted(configs)}")
    config = {**jobs[0].config(), "averaging": averaging}
    path = out_dir / MANIFEST
    if path.is_file():
        old = json.loads(path.read_text(encoding="utf-8"))
        old_config = old.get("config", {})
        if old_config != config:
            diff = {k: (old_config.get(k), config.get(k)) for k in config if old_config.get(k) != config.get(k)}
            raise InvalidArgumentError(f"{out_dir} holds results of another configuration: {diff} (was, now)",
                                       hint="use another --out, or the same flags to resume that run")
        return old
    manifest = {"config": config, "episode_files": sorted({j.path for j in jobs}),
                "code": code_version(), "created": time.strftime("%Y-%m-%dT%H:%M:%S")}
    path.write_text(json.dumps(manifest, indent=1) + "\n", encoding="utf-8")
    return manifest


@dataclass
class _Outcome:
    job: EvalJob
    result: dict[str, Any] | None
    tb: str | None
    seconds: float


def run_eval(
    jobs: list[EvalJob],
    run_one: RunOne,
    out_dir: str | Path,
    workers: int = 1,
    progress: bool = True,
    ray_address: str | None = None,
    *,
    averaging: Averaging = "alfred",
) -> dict[str, Any]:
    """Run every job not yet in ``out_dir/results.jsonl``; write and return the summary.

    ``workers == 1`` runs in this process (no pickling, easy to debug); more uses
    a spawn-context :class:`ProcessPoolExecutor`; ``ray_address`` (``"local"`` or a
    cluster address) sends the episodes to Ray tasks instead. The summary is the
    same whichever is used.
    """
    if not jobs:
        raise InvalidArgumentError("no episodes to run")
    if workers < 1:
        raise InvalidArgumentError(f"workers={workers}: expected at least 1")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    manifest = _check_manifest(out, jobs, averaging)
    config = manifest["config"]
    records = read_results(out / RESULTS, repair=True)
    done = {r["key"] for r in records}
    pending = [j for j in jobs if j.key not in done]
    if pending and (workers > 1 or ray_address):
        try:
            pickle.dumps(run_one)
        except Exception as exc:
            raise InvalidArgumentError(f"run_one {run_one!r} cannot be sent to a worker ({exc})",
                                       hint="use a top-level function of an importable module, "
                                            "not a lambda or a nested function") from None
    writer = ResultWriter(out / RESULTS)
    bar = _progress_bar(total=len(jobs), initial=len(jobs) - len(pending), enabled=progress)
    wins = [sum(1 for r in records if r.get("success")), len(records)]
    t0 = time.perf_counter()

    def accept(o: _Outcome) -> None:
        rec = None
        if o.result is not None:
            try:
                rec = finish_record(o.job, o.result, o.seconds)
            except ValueError as exc:
                o.tb = f"{exc}\n"
        if rec is None:
            tb_file = None
            if o.tb is not None:
                (out / ERRORS).mkdir(exist_ok=True)
                tb_path = out / ERRORS / f"{_safe_name(o.job.key)}.txt"
                tb_path.write_text(o.tb, encoding="utf-8")
                tb_file = str(tb_path.relative_to(out))
            first = (o.tb or "worker died").strip().splitlines()[0]
            rec = error_record(o.job, first, o.seconds, tb_file)
        writer.write(rec)
        records.append(rec)
        wins[0] += bool(rec["success"])
        wins[1] += 1
        if bar is not None:
            bar.update(1)
            bar.set_postfix_str(f"SR {100 * wins[0] / wins[1]:.1f}% ({wins[0]}/{wins[1]})", refresh=False)

    try:
        if not pending:
            pass
        elif ray_address:
            _run_ray(pending, run_one, ray_address, workers, accept)
        elif workers == 1:
            for job in pending:
                accept(_Outcome(job, *call_run_one(run_one, job)))
        else:
            _run_pool(pending, run_one, workers, accept)
    finally:
        writer.close()
        if bar is not None:
            bar.close()
    summary = summarize(records, config=config, averaging=averaging)
    summary["episodes_in_run"] = len(jobs)
    summary["ran_now"] = len(pending)
    summary["code"] = manifest.get("code")
    summary["timing"] = {"wall_s": round(time.perf_counter() - t0, 2), "workers": workers, "ray": ray_address,
                         "episode_s": round(sum(float(r.get("seconds") or 0) for r in records), 2)}
    (out / SUMMARY).write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")
    return summary


def _progress_bar(total: int, initial: int, enabled: bool) -> Any:
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, desc="episodes", unit="ep", file=sys.stderr, dynamic_ncols=True)


def _watch_parent(parent_pid: int) -> None:
    """Pool-worker initializer: exit when the parent is gone.

    A parent killed with SIGKILL cannot shut its pool down, and a spawn worker
    would wait on its task queue forever; polling the parent id leaves no orphans.
    """

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, name="eif-parent-watch", daemon=True).start()


def _run_pool(pending: list[EvalJob], run_one: RunOne, workers: int, accept: Callable[[_Outcome], None]) -> None:
    """At most ``workers`` episodes in flight, so the ones running when a worker dies are known."""
    queue = list(reversed(pending))
    suspects: list[EvalJob] = []
    ctx = multiprocessing.get_context("spawn")

    def drain(queue: list[EvalJob], width: int, on_crash: Callable[[list[EvalJob]], None]) -> None:
        while queue:
            pool = ProcessPoolExecutor(max_workers=width, mp_context=ctx, initializer=_watch_parent,
                                       initargs=(os.getpid(),))
            flying: dict[Future[Any], EvalJob] = {}
            try:
                while queue or flying:
                    broken = False
                    while queue and len(flying) < width:
                        job = queue.pop()
                        try:
                            flying[pool.submit(call_run_one, run_one, job)] = job
                        except BrokenProcessPool:  # a worker died between two submissions
                            queue.append(job)  # never started: it goes back in line, blameless
                            broken = True
                            break
                    if broken:
                        on_crash(list(flying.values()))
                        flying.clear()
                        break
                    finished, _ = wait(flying, return_when=FIRST_COMPLETED)
                    for fut in finished:
                        job = flying.pop(fut)
                        try:
                            accept(_Outcome(job, *fut.result()))
                        except BrokenProcessPool:
                            flying[fut] = job
                            broken = True
                    if broken:
                        on_crash(list(flying.values()))
                        flying.clear()
                        break
            finally:
                pool.shutdown(wait=True, cancel_futures=True)

    drain(queue, workers, suspects.extend)

    def record_crash(jobs: list[EvalJob]) -> None:
        for job in jobs:
            accept(_Outcome(job, None, "worker process died (crash or out of memory) while running this "
                            "episode alone\n", 0.0))

    drain(list(reversed(suspects)), 1, record_crash)


def _run_ray(pending: list[EvalJob], run_one: RunOne, address: str, workers: int,
             accept: Callable[[_Outcome], None]) -> None:
    """The same episodes as Ray tasks; results come back to this process, which alone writes."""
    try:
        import ray
    except ImportError:
        raise MissingDependencyError("--ray needs Ray, which is not installed",
                                     hint="pip install 'eif-agent[ray]'") from None
    started = not ray.is_initialized()
    if started:
        if address == "local":
            ray.init(num_cpus=workers if workers > 1 else None, include_dashboard=False, log_to_driver=False)
        else:
            ray.init(address=address, log_to_driver=False)
    try:
        task = ray.remote(max_retries=1)(call_run_one)
        refs = {task.remote(run_one, job): job for job in pending}
        while refs:
            ready, _ = ray.wait(list(refs), num_returns=1)
            job = refs.pop(ready[0])
            try:
                accept(_Outcome(job, *ray.get(ready[0])))
            except ray.exceptions.RayError as exc:
                accept(_Outcome(job, None, f"ray task failed: {type(exc).__name__}: {exc}\n", 0.0))
    finally:
        if started:
            ray.shutdown()


# ------------------------------------------------------------------ the `eif eval` command


def add_eval_parser(sub: Any) -> argparse.ArgumentParser:
    """Register ``eif eval`` on the ``eif`` subparsers (``cli.py`` calls this)."""
    from eif_agent.eval.episodes import METHODS

    p = sub.add_parser("eval", help="run a method on benchmark episodes (resumable; results.jsonl + summary.json)",
                       description="Run one method/ablation on benchmark episodes. Results go to "
                                   "OUT/results.jsonl as each episode ends; running again with the same "
                                   "--out resumes. See docs/evaluation.md.")
    p.add_argument("--episodes", nargs="+", required=True, metavar="PATH",
                   help="episode files: a path, short_dev / hard_dev (under the benchmark folder), "
                        "or FILE:INDEX for one episode")
    p.add_argument("--method", choices=METHODS, default="ours", help="table row (default ours)")
    p.add_argument("--ablation", help="an ablation preset (eif_agent.graphs.ablations), e.g. no-frontiers")
    p.add_argument("--planner", metavar="SPEC", help="planner model spec (default: the offline planner)")
    p.add_argument("--controller", metavar="SPEC", help="controller model spec (default: the offline controller)")
    p.add_argument("--goal-rules", choices=("correct", "paper"), default="correct",
                   help="goal checker: 'correct' or the authors' lax 'paper' rules (default correct)")
    p.add_argument("--averaging", choices=("alfred", "paper"),
                   help="metric averaging: ALFRED's (micro GC, L*-weighted PLW) or the paper code's "
                        "per-episode means (default: paper with --goal-rules paper, else alfred)")
    p.add_argument("--limit", type=int, metavar="N", help="only the first N episodes of each file")
    p.add_argument("--workers", type=int, default=1, metavar="N", help="parallel episode processes (default 1)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="run seed; each episode derives its own")
    p.add_argument("--max-actions", type=int, default=DEFAULT_MAX_ACTIONS, help="low-level action budget per episode (default: ALFRED's 1000)")
    p.add_argument("--ray", metavar="ADDRESS", help="run the episodes as Ray tasks: 'local' or a cluster address "
                   "(extra [ray])")
    p.add_argument("--out", required=True, metavar="DIR", help="results folder (one configuration per folder)")
    p.add_argument("--benchmark-dir", help="folder holding eif_unknown/ (default: $EIF_BENCHMARK_DIR or "
                   "../shared/benchmark)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--run-one", metavar="MODULE:FUNC", help=argparse.SUPPRESS)  # another per-episode callable
    p.set_defaults(func=cmd_eval)
    return p


def _load_callable(spec: str | None) -> RunOne:
    """``MODULE:FUNC``, or the real per-episode function, imported only now (it pulls in the agent)."""
    import importlib

    module, _, name = (spec or "eif_agent.eval.methods:run_episode").partition(":")
    try:
        return getattr(importlib.import_module(module), name)  # type: ignore[no-any-return]
    except (ImportError, AttributeError) as exc:
        raise MissingDependencyError(f"cannot import the per-episode function {module}:{name} ({exc})",
                                     hint="eif eval runs eif_agent.eval.methods.run_episode; check the install "
                                          "(pip install -e .)") from None


def cmd_eval(args: argparse.Namespace) -> int:
    """``eif eval``: 0 when every episode ran, 1 when some raised (see OUT/errors/), 2 on bad input."""
    from eif_agent.errors import EifError
    from eif_agent.eval.episodes import load_jobs

    averaging: Averaging = args.averaging or ("paper" if args.goal_rules == "paper" else "alfred")
    try:
        jobs = load_jobs(args.episodes, args.limit, method=args.method, ablation=args.ablation,
                         planner=args.planner, controller=args.controller, goal_rules=args.goal_rules,
                         seed=args.seed, max_actions=args.max_actions, trace_dir=Path(args.out) / "traces",
                         root=args.benchmark_dir)
        run_one = _load_callable(args.run_one)
        summary = run_eval(jobs, run_one, args.out, workers=args.workers, progress=not args.no_progress,
                           ray_address=args.ray, averaging=averaging)
    except EifError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(format_summary(summary))
    print(f"wrote {Path(args.out) / RESULTS} and {Path(args.out) / SUMMARY}")
    return 1 if summary["errors"] else 0


def format_summary(summary: dict[str, Any]) -> str:
    """A few console lines: one per Table I cell, then the failure causes."""
    from eif_agent.eval.episodes import GROUP_TITLES

    head = f"{summary['method']}" + (f" [{summary['ablation']}]" if summary.get("ablation") else "")
    lines = [f"{head}: {summary['n']} episodes ({summary['ran_now']} run now), "
             f"goal rules {summary['goal_rules']}, {summary['averaging']} averaging"]
    for c in summary["cells"]:
        lines.append(f"  {GROUP_TITLES[c['group']]:<22} {c['scale']:<6} n={c['n']:<4} SR {c['SR']:6.2f}  "
                     f"PLWSR {c['PLWSR']:6.2f}  GC {c['GC']:6.2f}  PLWGC {c['PLWGC']:6.2f}  Path {c['Path']:6.2f} m")
    if summary["failures"]:
        lines.append("  failures: " + ", ".join(f"{k} {v}" for k, v in summary["failures"].items()))
    return "\n".join(lines)
