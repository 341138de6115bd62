"""`eif report` on fixture results: Table I layout, counts per cell, ablations, published rows, charts."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import pytest

from eif_agent.eval.report import (
    PUBLISHED,
    PUBLISHED_LABEL,
    add_report_parser,
    load_run,
    write_report,
)
from eif_agent.eval.runner import MANIFEST, RESULTS, run_eval
from tests.eval.test_runner import fake_run_one, make_jobs


def result(key: str, group: str, scale: str, success: bool, *, met: int, total: int, steps: int = 10,
           expert: int = 10, path: float = 4.0, failure: str | None = None, task: str = "pick_and_place_simple",
           method: str = "ours") -> dict[str, Any]:
    return {"key": key, "split": key.split(":")[0], "index": int(key.split(":")[1]), "group": group,
            "scale": scale, "method": method, "ablation": None, "instruction": "", "task_type": task,
            "success": success, "gc_met": met, "gc_total": total, "steps": steps, "decisions": 3,
            "expert_steps": expert, "expert_plan_steps": 3, "expert_path_m": 3.0, "path_m": path,
            "failure": failure, "seconds": 1.0, "trace": None}


def write_run(folder: Path, records: list[dict[str, Any]], **config: Any) -> Path:
    folder.mkdir(parents=True)
    (folder / RESULTS).write_text("".join(json.dumps(r) + "\n" for r in records))
    base = {"method": "ours", "ablation": None, "planner": None, "controller": None, "goal_rules": "correct",
            "seed": 0, "max_actions": 600, "averaging": "alfred"}
    (folder / MANIFEST).write_text(json.dumps({"config": {**base, **config}}))
    return folder


@pytest.fixture
def hand_made(tmp_path: Path) -> Path:
    """Two short/normal episodes (one success), one abstract/large failure: numbers known by hand."""
    return write_run(tmp_path / "ours", [
        result("d:0", "short", "normal", True, met=1, total=1, steps=20, expert=10, path=6.0),
        result("d:1", "short", "normal", False, met=0, total=1, path=2.0, failure="object never found"),
        result("d:2", "abstract", "large", False, met=1, total=3, failure="wrong plan", task="pick_clean_and_cool_obj"),
    ])


def table_row(md: str, block: str, label: str) -> list[str]:
    """The cells of the row called ``label`` in the block after the bold title ``block``."""
    part = md.split(f"**{block}**", 1)[1].split("**", 1)[0]
    for line in part.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if cells[0] == label:
            return cells[1:]
    raise AssertionError(f"no row {label!r} in block {block!r}")


def test_table_one_numbers_and_counts(hand_made: Path, tmp_path: Path) -> None:
    out = write_report([hand_made], tmp_path / "rep" / "report.md", charts=False)
    md = out.read_text()
    header = next(line for line in md.splitlines() if line.startswith("| Method"))
    assert header.split("|")[2:8] == [" Normal-scale n ", " SR ", " PLWSR ", " GC ", " PLWGC ", " Path "]
    assert "Large-scale n" in header
    short = table_row(md, "Target-specific short", "ours")
    # normal: n=2, SR 50, PLWSR = (1 * 10/20 * 10) / 20 = 25, GC 1/2, PLWGC 25, Path (6+2)/2
    assert short[:6] == ["2", "50.00", "25.00", "50.00", "25.00", "4.00"]
    assert short[6:] == ["0", "—", "—", "—", "—", "—"]
    abstract = table_row(md, "Abstract", "ours")
    assert abstract[6:8] == ["1", "0.00"] and abstract[9] == "33.33"
    assert table_row(md, "Target-specific long", "ours")[0] == "0"
    assert "| object never found | 1 |" in md and "| wrong plan | 1 |" in md
    assert "| pick_clean_and_cool_obj | 0.00 (1) |" in md
    assert PUBLISHED_LABEL not in md and "(no ablation runs were given)" in md


def test_published_rows_are_labelled(hand_made: Path, tmp_path: Path) -> None:
    md = write_report([hand_made], tmp_path / "report.md", published=True, charts=False).read_text()
    row = table_row(md, "Target-specific short", PUBLISHED_LABEL)
    assert row[:3] == ["201", "45.77", "—"] and row[6:8] == ["204", "45.09"]
    assert table_row(md, "Abstract", PUBLISHED_LABEL)[6:8] == ["146", "9.59"]
    assert "paper-code-spec.md §1.3" in md
    assert PUBLISHED[("long", "normal")] == (13.43, 67)


def test_methods_ablations_charts(tmp_path: Path) -> None:
    dirs = []
    for name, config in (("ours", {}), ("film", {"method": "film"}), ("nofront", {"ablation": "no-frontiers"})):
        dirs.append(tmp_path / name)
        run_eval(make_jobs(8, **config), fake_run_one, dirs[-1], progress=False)
    out = write_report(dirs, tmp_path / "rep" / "table.md")
    md = out.read_text()
    methods = md.split("## Table I", 1)[1].split("## Ablations", 1)[0]
    ablations = md.split("## Ablations", 1)[1].split("## Paired comparison", 1)[0]
    assert "| ours |" in methods and "| film |" in methods and "no-frontiers" not in methods
    assert "| no-frontiers |" in ablations and "| none (full method: ours) |" in ablations
    assert "film" not in ablations
    summary = json.loads((tmp_path / "ours" / "summary.json").read_text())
    cell = next(c for c in summary["cells"] if c["group"] == "short" and c["scale"] == "normal")
    assert table_row(md, "Target-specific short", "ours")[:2] == [str(cell["n"]), f"{cell['SR']:.2f}"]
    for name in ("SR", "PLWSR", "GC", "PLWGC", "Path", "failures"):
        png = out.parent / f"table_{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        assert f"![{name}](table_{name}.png)" in md


def test_report_matches_the_run_summary(tmp_path: Path) -> None:
    summary = run_eval(make_jobs(12), fake_run_one, tmp_path / "r", progress=False)
    assert load_run(tmp_path / "r").summary["cells"] == summary["cells"]


def test_cli(hand_made: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    parser = argparse.ArgumentParser()
    add_report_parser(parser.add_subparsers())
    args = parser.parse_args(["report", str(hand_made), "--out", str(tmp_path / "r.md"), "--published"])
    assert args.func(args) == 0 and (tmp_path / "r_SR.png").is_file()
    (tmp_path / "empty").mkdir()
    args = parser.parse_args(["report", str(tmp_path / "empty"), "--out", str(tmp_path / "x.md")])
    assert args.func(args) == 2 and "no results" in capsys.readouterr().err
