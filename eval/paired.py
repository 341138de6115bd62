"""Paired comparison of two runs on the episodes they share: who solves what the other does not.

Why paired: two rows of Table I measured on the same episodes are paired
samples. Their SR difference is made of the few *discordant* episodes (one
row solves it, the other does not); the many episodes both solve or both fail
say nothing about which row is better. A one-episode gap in a 101-episode
cell (13 against 14 solved) is one discordant pair more on one side, and a
reader should see that, not two percentages.

Per Table I cell this gives:

- the discordant episodes, by key, on each side (``eif run --episode KEY``
  replays one);
- the exact McNemar test: under "neither row is better", each discordant
  episode is a fair coin, so the two-sided p-value is the binomial
  probability of a split at least as uneven as the one seen
  (:func:`mcnemar_exact`; ``scipy.stats.binomtest``);
- the GC difference with a paired bootstrap 95 % interval: episodes are
  resampled with replacement, both rows together, and GC is recomputed with
  the run's own averaging (:func:`eif_agent.eval.runner.cell_metrics`, the
  arithmetic behind ``summary.json``), so the interval is about the number
  the table shows. The resampling seed is fixed: a report is reproducible.

Only episodes present in both runs count, so an ablation run on the first 40
episodes per file is compared with the full method on those same 40.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from eif_agent.eval.episodes import GROUPS, SCALES
from eif_agent.eval.metrics import Averaging
from eif_agent.eval.runner import _key_order, cell_metrics

#: Bootstrap resamples per cell for the GC interval (a 95 % interval needs ~1000 to be stable to 0.5 pp).
BOOTSTRAP_RESAMPLES = 2000
BOOTSTRAP_SEED = 0


@dataclass(frozen=True)
class PairedCell:
    """One Table I cell of a paired comparison (rates and differences in percentage points)."""

    group: str
    scale: str
    n: int  # episodes in both runs
    only_reference: tuple[str, ...]  # keys the reference solves and the other does not
    only_other: tuple[str, ...]
    sr_diff: float  # reference SR − other SR on the shared episodes
    p_value: float  # exact McNemar, two-sided
    gc_diff: float
    gc_low: float
    gc_high: float


def mcnemar_exact(only_a: int, only_b: int) -> float:
    """Two-sided exact McNemar p-value from the two discordant counts (1.0 when there are none)."""
    from scipy.stats import binomtest

    n = only_a + only_b
    if n == 0:
        return 1.0
    return float(binomtest(min(only_a, only_b), n, 0.5).pvalue)


def _gc(records: Sequence[dict[str, Any]], averaging: Averaging) -> float:
    return float(cell_metrics(list(records), averaging)["GC"])


def gc_of_resamples(met: np.ndarray, total: np.ndarray, picks: np.ndarray, averaging: Averaging) -> np.ndarray:
    """GC (percent) of each resample (rows of ``picks``: episode indices), vectorised.

    The same two formulas as :mod:`eif_agent.eval.metrics`: ``alfred`` is the
    micro-average Σ met / Σ total, ``paper`` the mean of per-episode fractions
    (0 for an episode without conditions). A test pins both to
    :func:`~eif_agent.eval.runner.cell_metrics`.
    """
    if averaging == "alfred":
        totals = total[picks].sum(axis=1)
        return 100.0 * np.divide(met[picks].sum(axis=1), totals, out=np.zeros(len(picks)), where=totals > 0)
    frac = np.divide(met, total, out=np.zeros(len(met)), where=total > 0)
    return 100.0 * frac[picks].mean(axis=1)


def paired_cell(group: str, scale: str, reference: Sequence[dict[str, Any]], other: Sequence[dict[str, Any]],
                averaging: Averaging, *, resamples: int = BOOTSTRAP_RESAMPLES,
                seed: int = BOOTSTRAP_SEED) -> PairedCell:
    """One cell's comparison of non-empty records paired by position (``reference[i]`` is ``other[i]``'s episode)."""
    n = len(reference)
    if n == 0 or n != len(other):
        raise ValueError("paired records must be non-empty and of the same length")
    ref_ok = [bool(r["success"]) for r in reference]
    oth_ok = [bool(r["success"]) for r in other]
    only_ref = tuple(r["key"] for r, a, b in zip(reference, ref_ok, oth_ok, strict=True) if a and not b)
    only_oth = tuple(r["key"] for r, a, b in zip(reference, ref_ok, oth_ok, strict=True) if b and not a)
    sr_diff = round(100.0 * (len(only_ref) - len(only_oth)) / n, 2)
    gc_diff = round(_gc(reference, averaging) - _gc(other, averaging), 2)
    picks = np.random.default_rng(seed).integers(0, n, size=(resamples, n))
    arrays = [(np.array([int(r.get("gc_met") or 0) for r in rs], dtype=float),
               np.array([int(r.get("gc_total") or 0) for r in rs], dtype=float)) for rs in (reference, other)]
    diffs = gc_of_resamples(*arrays[0], picks, averaging) - gc_of_resamples(*arrays[1], picks, averaging)
    low, high = np.percentile(diffs, [2.5, 97.5])
    return PairedCell(group, scale, n, only_ref, only_oth, sr_diff, mcnemar_exact(len(only_ref), len(only_oth)),
                      gc_diff, round(float(low), 2), round(float(high), 2))


def compare_runs(reference: Sequence[dict[str, Any]], other: Sequence[dict[str, Any]], averaging: Averaging,
                 *, resamples: int = BOOTSTRAP_RESAMPLES, seed: int = BOOTSTRAP_SEED) -> list[PairedCell]:
    """Every Table I cell with shared episodes; a cell is taken from the reference's record of each key."""
    theirs = {r["key"]: r for r in other}
    cells = []
    for group in GROUPS:
        for scale in SCALES:
            ours = sorted((r for r in reference if r.get("group") == group and r.get("scale") == scale
                           and r["key"] in theirs), key=lambda r: _key_order(str(r["key"])))
            if not ours:
                continue
            cells.append(paired_cell(group, scale, ours, [theirs[r["key"]] for r in ours], averaging,
                                     resamples=resamples, seed=seed))
    return cells
