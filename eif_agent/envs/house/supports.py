"""Unlisted supports: structure boxes under surface objects whose furniture the episode omits.

An episode lists one object per category, so a Toaster on the third counter, a TV on a wall
bracket or a bathroom sink on its vanity has no listed support beneath its pivot and would
stand on the floor. ProcTHOR had furniture there; we do not know which, so we stand in a plain
box of the height that would plausibly hold that type (:data:`SUPPORT_OF`) and put the object
on top of it. Boxes near each other merge, so a row of kitchen items becomes one counter-like
slab and not a dozen pillars; every box keeps clear of the agent's discs around the reachable
positions, which are the truth about free floor. Conventions: ``docs/episode-rebuild.md``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from eif_agent.envs.house.catalog import Catalog
from eif_agent.envs.house.navgrid import AGENT_RADIUS

Box = tuple[float, float, float, float]  # x0, z0, x1, z1

SUPPORT_GROW = 0.1  # metres a support reaches past the objects it holds, on each side, where clear
MERGE_GAP = 0.3  # supports this close (or overlapping) merge into one box
SUPPORT_RES = 0.05  # metres: the growth margin is cut back in steps of the raster cell
VANITY_HEIGHT = 0.8  # metres: bathroom vanity / pedestal top, so a Sink's rim is at ~0.95 m
CONTEXT_REACH = 2.5  # metres: how far a Sink looks for listed kitchen or bathroom company
_EPS = 1e-9

COUNTER, TV_STAND, VANITY, SIDE_TABLE = "CounterTop", "TVStand", "Vanity", "SideTable"
KITCHEN_CONTEXT = "context"  # a Sink or Faucet: counter in a kitchen, vanity otherwise

#: The support each type would stand on in ProcTHOR. Kitchen items are what a CounterTop
#: accepts and is an appliance, dish, utensil or food; bathroom items stand on a vanity.
#: Anything not named stands on a side table (the commonest small-object holder).
SUPPORT_OF: dict[str, str] = {
    **dict.fromkeys(
        (
            "Toaster", "CoffeeMachine", "Microwave", "Kettle", "Pan", "Pot", "Bowl", "Plate", "Cup", "Mug",
            "Fork", "Spoon", "Knife", "ButterKnife", "Spatula", "Ladle", "PepperShaker", "SaltShaker",
            "DishSponge", "PaperTowelRoll", "PaperTowel", "AluminumFoil", "Bottle", "WineBottle",
            "Apple", "AppleSliced", "Bread", "BreadSliced", "Egg", "EggCracked", "Lettuce", "LettuceSliced",
            "Potato", "PotatoSliced", "Tomato", "TomatoSliced",
        ),
        COUNTER,
    ),
    "Television": TV_STAND,
    **dict.fromkeys(
        ("SoapBar", "SoapBottle", "ToiletPaper", "ToiletPaperRoll", "HandTowel", "Towel", "ScrubBrush", "Cloth", "SprayBottle"),
        VANITY,
    ),
    "Sink": KITCHEN_CONTEXT,
    "Faucet": KITCHEN_CONTEXT,
}

#: Listed types that say "this is a kitchen" or "this is a bathroom" to a nearby Sink.
KITCHEN_MARKERS = frozenset({"CounterTop", "Fridge", "StoveBurner", "StoveKnob", "DiningTable"}) | frozenset(
    t for t, s in SUPPORT_OF.items() if s == COUNTER
)
BATHROOM_MARKERS = frozenset(
    {"Toilet", "Bathtub", "ShowerHead", "ShowerCurtain", "ShowerDoor", "ShowerGlass", "ToiletPaperHanger",
     "TowelHolder", "HandTowelHolder", "Plunger"}
) | frozenset(t for t, s in SUPPORT_OF.items() if s == VANITY)


def support_kind(object_type: str, x: float, z: float, listed: Sequence[tuple[str, float, float]]) -> str:
    """The support an unsupported object of ``object_type`` at pivot (x, z) would stand on.

    A Sink (or a Faucet without one) is a kitchen sink when the nearest listed kitchen or
    bathroom marker within :data:`CONTEXT_REACH` is a kitchen one, and a vanity sink otherwise:
    the files carry no rooms, and one listed Sink per house may be either.
    """
    kind = SUPPORT_OF.get(object_type, SIDE_TABLE)
    if kind != KITCHEN_CONTEXT:
        return kind
    best: tuple[float, str] | None = None
    for name, ox, oz in listed:
        if name in KITCHEN_MARKERS or name in BATHROOM_MARKERS:
            d = math.hypot(ox - x, oz - z)
            if d <= CONTEXT_REACH and (best is None or d < best[0]):
                best = (d, COUNTER if name in KITCHEN_MARKERS else VANITY)
    return best[1] if best else VANITY


def support_height(kind: str, catalog: Catalog) -> float:
    """Top height of a support kind: the catalog median of the furniture it stands in for."""
    return VANITY_HEIGHT if kind == VANITY else round(float(catalog.get(kind).size[1]), 4)


def _edges(lo: float, hi: float, grow: float, res: float) -> tuple[np.ndarray, int]:
    """Cell edges across ``[lo - grow, hi + grow]``: ``res`` steps outside, ``[lo, hi]`` as one
    middle cell (so the object's own footprint is tested exactly); returns edges and its index."""
    k = max(0, math.ceil(grow / res - 1e-6))
    left = [lo - min(grow, res * j) for j in range(k, 0, -1)]
    right = [hi + min(grow, res * j) for j in range(1, k + 1)]
    return np.array([*left, lo, hi, *right]), k


def support_box(
    required: Box,
    points: np.ndarray,
    avoid: Sequence[Box] = (),
    grow: float = SUPPORT_GROW,
    radius: float = AGENT_RADIUS,
    res: float = SUPPORT_RES,
) -> Box | None:
    """The largest box that holds ``required`` (the objects' footprints), reaches at most
    ``grow`` past it, keeps ``radius`` from every point and overlaps no ``avoid`` box; ``None``
    when ``required`` itself is not clear (then the object stays on the floor)."""
    xe, mx = _edges(required[0], required[2], grow, res)
    ze, mz = _edges(required[1], required[3], grow, res)
    x0, x1, z0, z1 = xe[:-1], xe[1:], ze[:-1], ze[1:]
    blocked = np.zeros((len(z0), len(x0)), dtype=bool)
    gx = np.maximum(np.maximum(xe[0] - points[:, 0], 0.0), points[:, 0] - xe[-1])
    gz = np.maximum(np.maximum(ze[0] - points[:, 1], 0.0), points[:, 1] - ze[-1])
    near = points[gx * gx + gz * gz < radius * radius - _EPS]  # the few points that matter
    if len(near):
        px, pz = near[:, 0:1], near[:, 1:2]
        ddx = np.maximum(np.maximum(x0[None, :] - px, 0.0), px - x1[None, :])  # (P, nx)
        ddz = np.maximum(np.maximum(z0[None, :] - pz, 0.0), pz - z1[None, :])  # (P, nz)
        blocked |= (ddz[:, :, None] ** 2 + ddx[:, None, :] ** 2 < radius * radius - _EPS).any(axis=0)
    for ax0, az0, ax1, az1 in avoid:
        cols = (x0 < ax1 - _EPS) & (x1 > ax0 + _EPS)
        rows = (z0 < az1 - _EPS) & (z1 > az0 + _EPS)
        blocked |= rows[:, None] & cols[None, :]
    if blocked[mz, mx]:
        return None
    free = ~blocked
    best: tuple[float, Box] | None = None
    for r0 in range(mz, -1, -1):
        for r1 in range(mz + 1, len(z0) + 1):
            run = free[r0:r1].all(axis=0)
            if not run[mx]:
                break
            c0, c1 = mx, mx + 1
            while c0 > 0 and run[c0 - 1]:
                c0 -= 1
            while c1 < len(x0) and run[c1]:
                c1 += 1
            area = (xe[c1] - xe[c0]) * (ze[r1] - ze[r0])
            if best is None or area > best[0] + _EPS:
                best = (area, (float(xe[c0]), float(ze[r0]), float(xe[c1]), float(ze[r1])))
        if not free[r0, mx]:
            break
    assert best is not None  # the middle cell is free, so at least ``required`` fits
    bx0, bz0, bx1, bz1 = best[1]
    return (round(bx0, 4), round(bz0, 4), round(bx1, 4), round(bz1, 4))


def seat(footprint: Box, pivot: tuple[float, float], avoid: Sequence[Box]) -> Box | None:
    """The part of ``footprint`` a support may hold: cut away from every ``avoid`` box it
    overlaps, on the side that keeps the pivot and the most area (a bowl whose footprint grazes
    a dresser's box stands on a support beside the dresser and overhangs it by the graze).
    ``None`` when the pivot itself lies in an ``avoid`` box."""
    x0, z0, x1, z1 = footprint
    px, pz = pivot
    for ax0, az0, ax1, az1 in avoid:
        if min(x1, ax1) - max(x0, ax0) <= _EPS or min(z1, az1) - max(z0, az0) <= _EPS:
            continue
        cuts = [
            c for c in ((x0, z0, min(x1, ax0), z1), (max(x0, ax1), z0, x1, z1), (x0, z0, x1, min(z1, az0)), (x0, max(z0, az1), x1, z1))
            if c[2] - c[0] > _EPS and c[3] - c[1] > _EPS and c[0] - _EPS <= px <= c[2] + _EPS and c[1] - _EPS <= pz <= c[3] + _EPS
        ]
        if not cuts:
            return None
        x0, z0, x1, z1 = max(cuts, key=lambda c: (c[2] - c[0]) * (c[3] - c[1]))  # first of equals
    return (x0, z0, x1, z1)


def box_gap(a: Box, b: Box) -> float:
    """Euclidean distance between two boxes (0 when they touch or overlap)."""
    gx = max(a[0] - b[2], b[0] - a[2], 0.0)
    gz = max(a[1] - b[3], b[1] - a[3], 0.0)
    return math.hypot(gx, gz)


def _union(a: Box, b: Box) -> Box:
    return (min(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]), max(a[3], b[3]))


@dataclass(frozen=True)
class Support:
    """One unlisted support box: the objects on it (their indices), its box and top height."""

    members: tuple[int, ...]
    required: Box  # bounding box of the members' footprints
    box: Box
    height: float


def plan_supports(
    needs: Sequence[tuple[int, Box, float]],
    points: np.ndarray,
    avoid: Sequence[Box] = (),
    merge_gap: float = MERGE_GAP,
) -> tuple[list[Support], list[int]]:
    """Supports for ``needs`` (index, footprint, support height), and the indices that get none.

    Every object first gets its own box; then the two closest boxes within ``merge_gap`` are
    merged (union of footprints, height the max) as long as the union still fits clear of the
    points and the ``avoid`` boxes. A merge that does not fit (an L of items around reachable
    floor) is refused and both keep their boxes. Closest-first with index tie-breaks makes the
    result independent of anything but the inputs.
    """
    groups: list[Support] = []
    refused: list[int] = []
    for i, foot, height in needs:
        box = support_box(foot, points, avoid)
        if box is None:
            refused.append(i)
        else:
            groups.append(Support((i,), foot, box, height))
    tried: set[tuple[tuple[int, ...], tuple[int, ...]]] = set()
    while len(groups) > 1:
        boxes = np.array([g.box for g in groups])
        gx = np.maximum(np.maximum(boxes[:, None, 0] - boxes[None, :, 2], boxes[None, :, 0] - boxes[:, None, 2]), 0.0)
        gz = np.maximum(np.maximum(boxes[:, None, 1] - boxes[None, :, 3], boxes[None, :, 1] - boxes[:, None, 3]), 0.0)
        gap = np.hypot(gx, gz)
        gap[np.tril_indices(len(groups))] = np.inf
        gap[gap > merge_gap + _EPS] = np.inf
        for a, b in zip(*np.nonzero(np.isfinite(gap)), strict=True):
            if (groups[a].members, groups[b].members) in tried:
                gap[a, b] = np.inf
        if not np.isfinite(gap).any():
            break
        a, b = (int(v) for v in np.unravel_index(int(np.argmin(gap)), gap.shape))  # row-major: ties to lowest
        ga, gb = groups[a], groups[b]
        tried.add((ga.members, gb.members))
        required = _union(ga.required, gb.required)
        box = support_box(required, points, avoid)
        if box is None:
            continue
        groups[a] = Support(tuple(sorted(ga.members + gb.members)), required, box, max(ga.height, gb.height))
        del groups[b]
    return _untangle(groups, points, avoid), refused


def _untangle(groups: list[Support], points: np.ndarray, avoid: Sequence[Box]) -> list[Support]:
    """Where a merge was refused, neighbouring supports can overlap in their growth margins and
    a taller one can swallow the edge of a lower one's object. Cut each margin back off the
    other groups' objects and off the boxes already final (in order); keep the first of those
    that still holds the group's own objects."""
    out: list[Support] = []
    for k, g in enumerate(groups):
        others = [h.required for j, h in enumerate(groups) if j != k]
        for extra in ([*others, *(h.box for h in out)], others):
            box = support_box(g.required, points, [*avoid, *extra])
            if box is not None:
                g = Support(g.members, g.required, box, g.height)
                break
        out.append(g)
    return out
