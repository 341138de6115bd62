"""Paired comparison of two runs: discordant episodes, exact McNemar, bootstrap GC interval, report section."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from eif_agent.eval.paired import compare_runs, gc_of_resamples, mcnemar_exact
from eif_agent.eval.report import add_report_parser, write_report
from eif_agent.eval.runner import cell_metrics
from tests.eval.test_report import result, table_row, write_run


def test_mcnemar_exact_by_hand() -> None:
    assert mcnemar_exact(0, 0) == 1.0
    assert mcnemar_exact(1, 2) == pytest.approx(1.0)
    assert mcnemar_exact(5, 0) == pytest.approx(2 * 0.5**5)  # all five coins on one side, two-sided
    assert mcnemar_exact(0, 10) == pytest.approx(2 / 1024)
    assert mcnemar_exact(7, 3) == mcnemar_exact(3, 7)


@pytest.mark.parametrize("averaging", ["alfred", "paper"])
def test_resampled_gc_is_the_table_formula(averaging: Any) -> None:
    rng = np.random.default_rng(3)
    records = []
    for i in range(30):
        total = int(rng.integers(0, 4))
        records.append(result(f"d:{i}", "short", "normal", False, met=int(rng.integers(0, total + 1)), total=total))
    met = np.array([r["gc_met"] for r in records], dtype=float)
    total = np.array([r["gc_total"] for r in records], dtype=float)
    picks = rng.integers(0, len(records), size=(5, len(records)))
    got = gc_of_resamples(met, total, picks, averaging)
    want = [cell_metrics([records[j] for j in row], averaging)["GC"] for row in picks]
    assert got == pytest.approx(want, abs=0.006)  # cell_metrics rounds to 2 decimals


def two_runs() -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Reference solves d:0, d:1, d:2; the other d:1, d:3. d:9 only in the reference (not shared)."""
    ref = [result("d:0", "short", "normal", True, met=1, total=1),
           result("d:1", "short", "normal", True, met=1, total=1),
           result("d:2", "short", "normal", True, met=2, total=2),
           result("d:3", "short", "normal", False, met=0, total=2),
           result("a:0", "abstract", "large", False, met=1, total=3),
           result("d:9", "short", "normal", False, met=0, total=1)]
    other = [result("d:0", "short", "normal", False, met=0, total=1),
             result("d:1", "short", "normal", True, met=1, total=1),
             result("d:2", "short", "normal", False, met=1, total=2),
             result("d:3", "short", "normal", True, met=2, total=2),
             result("a:0", "abstract", "large", False, met=1, total=3)]
    return ref, other


def test_compare_runs_counts_only_shared_episodes() -> None:
    ref, other = two_runs()
    cells = {(c.group, c.scale): c for c in compare_runs(ref, other, "alfred")}
    short = cells[("short", "normal")]
    assert short.n == 4  # d:9 ran only in the reference
    assert short.only_reference == ("d:0", "d:2") and short.only_other == ("d:3",)
    assert short.sr_diff == 25.0  # 3 of 4 against 2 of 4
    assert short.p_value == pytest.approx(1.0)
    assert short.gc_diff == pytest.approx(100 * 4 / 6 - 100 * 4 / 6)  # both meet 4 of 6 conditions
    assert short.gc_low <= short.gc_diff <= short.gc_high
    flat = cells[("abstract", "large")]
    assert (flat.n, flat.only_reference, flat.only_other, flat.gc_low, flat.gc_high) == (1, (), (), 0.0, 0.0)
    assert compare_runs(ref, other, "alfred") == compare_runs(ref, other, "alfred")  # fixed resampling seed


def test_report_section_and_reference(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    ref, other = two_runs()
    a = write_run(tmp_path / "ours", ref)
    b = write_run(tmp_path / "film", [{**r, "method": "film"} for r in other], method="film")
    c = write_run(tmp_path / "lax", other, method="llm-planner", goal_rules="paper", averaging="paper")
    md = write_report([b, a, c], tmp_path / "r.md", charts=False).read_text()
    section = md.split("## Paired comparison", 1)[1].split("## SR by task type", 1)[0]
    assert "Reference: **ours**" in section  # the full method of ours, though given second
    row = table_row(section, "vs film", "Target-specific short · normal")
    assert row[:5] == ["4", "2 (d:0, d:2)", "1 (d:3)", "+25.00", "1.000"]
    assert "**vs llm-planner (paper rules)**: not paired" in section
    md = write_report([a, b], tmp_path / "r2.md", charts=False, reference=b).read_text()
    assert "Reference: **film**" in md
    parser = argparse.ArgumentParser()
    add_report_parser(parser.add_subparsers())
    args = parser.parse_args(["report", str(a), str(b), "--reference", str(tmp_path), "--out",
                              str(tmp_path / "x.md"), "--no-charts"])
    assert args.func(args) == 2 and "is not one of the folders" in capsys.readouterr().err
    assert not (tmp_path / "x.md").exists()
