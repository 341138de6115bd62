"""``eif report``: results folders of ``eif eval`` as paper-style tables and bar charts.

Each folder is one configuration (``run.json``) with its ``results.jsonl``;
the metrics are recomputed from the results with the same code that wrote
``summary.json`` (:func:`eif_agent.eval.runner.summarize`), so a report can
never disagree with its runs. Layout:

- **Table I**: one block per instruction group (target-specific short,
  target-specific long, abstract), one row per method (runs without an
  ablation), and a Normal-scale and a Large-scale column group, each
  ``n SR PLWSR GC PLWGC Path``. ``n`` is the episode count of the cell: a
  number over 3 episodes is not a number over 200.
- **Ablations**: the same blocks with one row per ablation (and the full
  method as the reference row).
- **Paired comparison**: every other run against a reference run (the
  full method by default) on the episodes both ran: the episodes only one
  of them solves, the exact McNemar p-value of the SR gap and a bootstrap
  95 % interval of the GC gap (:mod:`eif_agent.eval.paired`). A gap of one
  or two episodes reads as what it is.
- Per task type SR, failure causes, and PNG bar charts per metric plus one
  of failure causes.

``--published`` adds the paper's own numbers, labelled as not comparable:
they were measured in AI2-THOR on the authors' ProcTHOR houses and test
files, ours in the embedded simulator on rebuilt houses and the dev subset.
Only numbers written in ``../shared/docs`` are used (see :data:`PUBLISHED`).
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from eif_agent.errors import InvalidArgumentError, MissingDataError
from eif_agent.eval.episodes import GROUP_TITLES, GROUPS, SCALE_TITLES, SCALES
from eif_agent.eval.paired import compare_runs
from eif_agent.eval.runner import MANIFEST, RESULTS, read_results, summarize

METRICS: tuple[str, ...] = ("SR", "PLWSR", "GC", "PLWGC", "Path")
PUBLISHED_LABEL = "published (paper, AI2-THOR/ProcTHOR; not comparable)"
PUBLISHED_SOURCE = ("../shared/docs/paper-code-spec.md §1.3, 'Table 1 denominators': the SR of each "
                    "subset and the episode count it was recovered from (45.09 ≈ 92/204). The docs give "
                    "no other Table I column, so PLWSR, GC, PLWGC and Path are left blank.")
#: (group, scale) -> (SR %, episodes) of the paper's Table 1, as written in PUBLISHED_SOURCE.
PUBLISHED: dict[tuple[str, str], tuple[float, int]] = {
    ("short", "normal"): (45.77, 201),
    ("short", "large"): (45.09, 204),
    ("long", "normal"): (13.43, 67),
    ("long", "large"): (19.70, 66),
    ("abstract", "normal"): (10.53, 152),
    ("abstract", "large"): (9.59, 146),
}
_DASH = "—"


@dataclass
class Run:
    """One results folder: its configuration, its results and their summary."""

    path: Path
    config: dict[str, Any]
    records: list[dict[str, Any]]
    summary: dict[str, Any]
    label: str = ""

    @property
    def ablation(self) -> str | None:
        value = self.config.get("ablation")
        return None if value in (None, "", "none", "ours") else str(value)

    def cell(self, group: str, scale: str) -> dict[str, Any] | None:
        return next((c for c in self.summary["cells"] if c["group"] == group and c["scale"] == scale), None)


def load_run(directory: str | Path) -> Run:
    """Read one ``eif eval`` folder; a folder without results is an error, not an empty row."""
    path = Path(directory)
    records = read_results(path / RESULTS)
    if not records:
        raise MissingDataError(f"{path} has no results ({RESULTS} missing or empty)",
                               hint="give folders written by eif eval --out DIR")
    manifest = path / MANIFEST
    if manifest.is_file():
        config = dict(json.loads(manifest.read_text(encoding="utf-8")).get("config", {}))
    else:  # results copied without their run.json: take what the records say
        config = {"method": records[0].get("method"), "ablation": records[0].get("ablation")}
    averaging = config.get("averaging") or "alfred"
    config["averaging"] = averaging
    return Run(path, config, records, summarize(records, config=config, averaging=averaging))


def _labels(runs: list[Run]) -> None:
    """Row names: the method (or ablation), plus what tells two rows apart."""
    for run in runs:
        c = run.config
        base = run.ablation or str(c.get("method") or "?")
        extras = [f"{k}={c[k]}" for k in ("planner", "controller") if c.get(k)]
        if c.get("goal_rules") not in (None, "correct"):
            extras.append(f"{c['goal_rules']} rules")
        run.label = base + (f" ({', '.join(extras)})" if extras else "")
    seen: dict[str, int] = {}
    for run in runs:
        seen[run.label] = seen.get(run.label, 0) + 1
    for run in runs:
        if seen[run.label] > 1:
            run.label += f" [{run.path.name}]"


def _fmt(value: Any) -> str:
    return _DASH if value is None else f"{value:.2f}" if isinstance(value, float) else str(value)


def _header(first: str = "Method") -> list[str]:
    cols = [first]
    for scale in SCALES:
        title = SCALE_TITLES[scale]
        cols += [f"{title} n", *(f"{m}" for m in METRICS)]
    head = "| " + " | ".join(cols) + " |"
    rule = "|" + "|".join(["---"] + ["--:"] * (len(cols) - 1)) + "|"
    return [head, rule]


def _row(label: str, cells: dict[str, dict[str, Any] | None]) -> str:
    parts = [label]
    for scale in SCALES:
        c = cells.get(scale)
        parts += [str(c["n"]) if c else "0", *(_fmt(c.get(m)) if c else _DASH for m in METRICS)]
    return "| " + " | ".join(parts) + " |"


def _published_row(group: str) -> str:
    cells: dict[str, dict[str, Any] | None] = {}
    for scale in SCALES:
        sr, n = PUBLISHED[(group, scale)]
        cells[scale] = {"n": n, "SR": sr}
    return _row(PUBLISHED_LABEL, cells)


def _blocks(rows: list[tuple[str, Run]], published: bool, first: str = "Method") -> list[str]:
    """One table per instruction group; ``rows`` are (row label, run)."""
    out: list[str] = []
    for group in GROUPS:
        out += ["", f"**{GROUP_TITLES[group]}**", "", *_header(first)]
        for label, run in rows:
            out.append(_row(label, {s: run.cell(group, s) for s in SCALES}))
        if published:
            out.append(_published_row(group))
    return out


#: Discordant episodes listed by key in a paired cell when a side has at most this many.
LIST_KEYS_UP_TO = 8


def pick_reference(runs: list[Run], reference: str | Path | None = None) -> Run | None:
    """The run the others are paired against: ``reference`` (a folder given), else the first full method
    run of ``ours``, else the first run without an ablation."""
    if reference is not None:
        want = Path(reference).resolve()
        found = next((r for r in runs if r.path.resolve() == want), None)
        if found is None:
            raise InvalidArgumentError(f"--reference {reference} is not one of the folders given",
                                       hint="name one of the DIR arguments")
        return found
    full = [r for r in runs if r.ablation is None]
    return next((r for r in full if r.config.get("method") in (None, "ours")), full[0] if full else None)


def _p(value: float) -> str:
    """A p-value to three decimals; below 0.001 as "<0.001" (20 discordant episodes to 0 is 2e-06)."""
    return "<0.001" if value < 0.001 else f"{value:.3f}"


def _paired_section(runs: list[Run], reference: Run | None) -> list[str]:
    if reference is None or len(runs) < 2:
        return ["", "(needs two runs, one of them without an ablation)"]
    setting = (reference.config.get("goal_rules"), reference.config.get("averaging"))
    out = ["", f"Reference: **{reference.label}**. Each table pairs it with one run on the episodes both ran. "
           "*only …*: episodes that run solves and the other does not (listed when few); *p*: exact McNemar "
           "test of the SR gap (two-sided; small means unlikely to be chance); GC Δ with a paired bootstrap "
           f"95 % interval ({reference.config.get('averaging')} averaging). Differences are reference minus other, "
           "in percentage points."]
    for other in runs:
        if other is reference:
            continue
        if (other.config.get("goal_rules"), other.config.get("averaging")) != setting:
            out += ["", f"**vs {other.label}**: not paired (other goal rules or averaging)."]
            continue
        cells = compare_runs(reference.records, other.records, setting[1] or "alfred")
        out += ["", f"**vs {other.label}**", "",
                f"| Cell | n | only {reference.label} | only {other.label} | SR Δ | p | GC Δ [95 % CI] |",
                "|---|--:|---|---|--:|--:|--:|"]
        for c in cells:
            sides = [f"{len(keys)}" + (f" ({', '.join(keys)})" if 0 < len(keys) <= LIST_KEYS_UP_TO else "")
                     for keys in (c.only_reference, c.only_other)]
            out.append(f"| {GROUP_TITLES[c.group]} · {c.scale} | {c.n} | {sides[0]} | {sides[1]} | "
                       f"{c.sr_diff:+.2f} | {_p(c.p_value)} | {c.gc_diff:+.2f} [{c.gc_low:+.2f}, {c.gc_high:+.2f}] |")
        if not cells:
            out.append("| (no shared episodes) | 0 | | | | | |")
    return out


def render_markdown(runs: list[Run], *, published: bool = False, charts: dict[str, str] | None = None,
                    reference: str | Path | None = None) -> str:
    """The report as Markdown (``charts``: metric -> image path relative to the report)."""
    _labels(runs)
    ref = pick_reference(runs, reference)
    methods = [r for r in runs if r.ablation is None]
    ablations = [r for r in runs if r.ablation is not None]
    lines = ["# Evaluation report", ""]
    settings = {(r.config.get("goal_rules"), r.config.get("averaging")) for r in runs}
    lines.append("Rates are percentages and Path is metres walked per episode; `n` is the number of "
                 "episodes in the cell. Groups and scales follow docs/evaluation.md.")
    if len(settings) > 1:
        lines += ["", "**Note:** these rows differ in goal rules or averaging "
                  f"({', '.join(f'{g} rules / {a}' for g, a in sorted(settings, key=str))}); "
                  "compare only rows that share both."]
    lines += ["", "## Table I: methods"]
    if methods or published:
        lines += _blocks([(r.label, r) for r in methods], published)
    else:
        lines += ["", "(no method runs without an ablation were given)"]
    if published:
        lines += ["", f"The *{PUBLISHED_LABEL}* rows: {PUBLISHED_SOURCE}"]
    lines += ["", "## Ablations"]
    if ablations:
        reference = [(f"none (full method: {r.label})", r) for r in methods if r.config.get("method") == "ours"]
        lines += _blocks(reference + [(r.label, r) for r in ablations], False, "Ablation")
    else:
        lines += ["", "(no ablation runs were given)"]
    lines += ["", "## Paired comparison", *_paired_section(runs, ref)]
    lines += ["", "## SR by task type", "", *_task_type_table(runs)]
    lines += ["", "## Failure causes", "", *_failure_table(runs)]
    if charts:
        lines += ["", "## Charts", ""]
        lines += [f"![{name}]({rel})" for name, rel in charts.items()]
    lines += ["", "## Runs", ""]
    for r in runs:
        s = r.summary
        conf = ", ".join(f"{k}={v}" for k, v in r.config.items() if v is not None)
        lines.append(f"- **{r.label}**: `{r.path}`, {s['n']} episodes ({conf})"
                     + (f"; {len(s['errors'])} raised: {', '.join(s['errors'][:5])}" if s["errors"] else ""))
    return "\n".join(lines) + "\n"


def _task_type_table(runs: list[Run]) -> list[str]:
    types = sorted({t["task_type"] for r in runs for t in r.summary["by_task_type"]})
    head = "| Task type | " + " | ".join(f"{r.label} SR (n)" for r in runs) + " |"
    rule = "|---|" + "|".join(["--:"] * len(runs)) + "|"
    rows = [head, rule]
    for tt in types:
        cells = []
        for r in runs:
            t = next((x for x in r.summary["by_task_type"] if x["task_type"] == tt), None)
            cells.append(f"{t['SR']:.2f} ({t['n']})" if t else _DASH)
        rows.append(f"| {tt} | " + " | ".join(cells) + " |")
    return rows


def _cause(cause: str) -> str:
    return "error (raised)" if cause.startswith("error: ") else cause


def _failure_table(runs: list[Run]) -> list[str]:
    causes = sorted({_cause(c) for r in runs for c in r.summary["failures"]})
    if not causes:
        return ["(no failures)"]
    head = "| Cause | " + " | ".join(r.label for r in runs) + " |"
    rows = [head, "|---|" + "|".join(["--:"] * len(runs)) + "|"]
    for cause in causes:
        counts = [sum(v for c, v in r.summary["failures"].items() if _cause(c) == cause) for r in runs]
        rows.append(f"| {cause} | " + " | ".join(str(c) for c in counts) + " |")
    return rows


def save_charts(runs: list[Run], out_dir: Path, stem: str, *, published: bool = False) -> dict[str, Path]:
    """One grouped bar chart per metric (cells on x, runs as bars) and one of failure causes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    cells = [(g, s) for g in GROUPS for s in SCALES if any(r.cell(g, s) for r in runs)]
    names = [f"{GROUP_TITLES[g]}\n{s}" for g, s in cells]
    files: dict[str, Path] = {}
    for metric in METRICS:
        series = [(r.label, [(r.cell(g, s) or {}).get(metric) for g, s in cells], None) for r in runs]
        if published and metric == "SR":
            series.append(("published (not comparable)", [PUBLISHED[c][0] for c in cells], "//"))
        fig, ax = plt.subplots(figsize=(max(6.0, 1.6 * len(cells) + 2), 4))
        width = 0.8 / max(len(series), 1)
        for k, (label, values, hatch) in enumerate(series):
            xs = [i + (k - (len(series) - 1) / 2) * width for i in range(len(cells))]
            ax.bar(xs, [v or 0.0 for v in values], width, label=label, hatch=hatch,
                   fill=hatch is None, edgecolor="0.3" if hatch else None)
        ax.set_xticks(range(len(cells)), names, fontsize=8)
        ax.set_ylabel("metres per episode" if metric == "Path" else f"{metric} (%)")
        ax.set_title(metric)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
        fig.tight_layout()
        files[metric] = out_dir / f"{stem}_{metric}.png"
        fig.savefig(files[metric], dpi=110)
        plt.close(fig)
    causes = sorted({_cause(c) for r in runs for c in r.summary["failures"]})
    fig, ax = plt.subplots(figsize=(7, max(2.5, 0.45 * max(len(causes), 1) * max(len(runs), 1) + 1)))
    height = 0.8 / max(len(runs), 1)
    for k, r in enumerate(runs):
        share = [100 * sum(v for c, v in r.summary["failures"].items() if _cause(c) == cause) / r.summary["n"]
                 for cause in causes]
        ax.barh([i + (k - (len(runs) - 1) / 2) * height for i in range(len(causes))], share, height, label=r.label)
    ax.set_yticks(range(len(causes)), causes, fontsize=8)
    ax.set_xlabel("% of the run's episodes")
    ax.set_title("Failure causes")
    if runs:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.tight_layout()
    files["failures"] = out_dir / f"{stem}_failures.png"
    fig.savefig(files["failures"], dpi=110)
    plt.close(fig)
    return files


def write_report(dirs: list[str | Path], out: str | Path = "report.md", *, published: bool = False,
                 charts: bool = True, reference: str | Path | None = None) -> Path:
    """Read the folders, write ``out`` and its PNGs beside it; returns the Markdown path."""
    if not dirs:
        raise InvalidArgumentError("no results folders given")
    runs = [load_run(d) for d in dirs]
    _labels(runs)
    pick_reference(runs, reference)  # a bad --reference fails before anything is written
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    images: dict[str, str] = {}
    if charts:
        for name, path in save_charts(runs, out.parent, out.stem, published=published).items():
            images[name] = path.name
    out.write_text(render_markdown(runs, published=published, charts=images, reference=reference), encoding="utf-8")
    return out


def add_report_parser(sub: Any) -> argparse.ArgumentParser:
    """Register ``eif report`` on the ``eif`` subparsers (``cli.py`` calls this)."""
    p = sub.add_parser("report", help="tables (paper Table I layout) and charts from eif eval folders",
                       description="Markdown tables and PNG charts from one or more eif eval --out folders.")
    p.add_argument("dirs", nargs="+", metavar="DIR", help="results folders written by eif eval")
    p.add_argument("--out", default="report.md", help="Markdown file; the PNGs go beside it (default report.md)")
    p.add_argument("--published", action="store_true",
                   help="add the paper's published numbers (labelled not comparable)")
    p.add_argument("--no-charts", action="store_true", help="tables only")
    p.add_argument("--reference", metavar="DIR", default=None,
                   help="the folder the paired comparison pairs every other run with (default: the first "
                        "full-method run of ours)")
    p.set_defaults(func=cmd_report)
    return p


def cmd_report(args: argparse.Namespace) -> int:
    """``eif report``: 0 on success, 2 when a folder has no results."""
    from eif_agent.errors import EifError

    try:
        path = write_report(args.dirs, args.out, published=args.published, charts=not args.no_charts,
                            reference=args.reference)
    except EifError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {path}")
    return 0
