"""Top-down pictures of a house: rooms, walls, furniture, small objects, reachable grid, agent.

This is a *ground-truth* picture (it draws everything, seen or not), for
people: checking a generated or rebuilt house, illustrating docs, debugging.
The agent's own picture of what it knows is the semantic map's ``render()``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import FancyArrow, Rectangle

from eif_agent.envs.base import Pose
from eif_agent.envs.house.geometry import DEFAULT_FLOOR, FLOOR_COLORS, WALL_COLOR
from eif_agent.envs.house.world import World


def _rgb(c: Sequence[float]) -> tuple[float, float, float]:
    return (c[0] / 255.0, c[1] / 255.0, c[2] / 255.0)


def draw_topdown(
    world: World,
    pose: Pose | None = None,
    path: Sequence[tuple[float, float]] = (),
    ax: plt.Axes | None = None,
    labels: bool = True,
    title: str | None = None,
) -> plt.Axes:
    """Draw the house into ``ax`` (a new figure if None). x to the right, z up."""
    house = world.house
    if ax is None:
        x0, z0, x1, z1 = house.bounds
        scale = 9.0 / max(x1 - x0, z1 - z0, 1.0)
        _, ax = plt.subplots(figsize=(max(4.0, (x1 - x0) * scale), max(4.0, (z1 - z0) * scale)), dpi=110)
    x0, z0, x1, z1 = house.bounds
    ax.add_patch(Rectangle((x0, z0), x1 - x0, z1 - z0, color=_rgb(DEFAULT_FLOOR), alpha=0.35, lw=0))
    for room in house.rooms:
        color = _rgb(FLOOR_COLORS.get(room.room_type, DEFAULT_FLOOR))
        ax.add_patch(Rectangle((room.x0, room.z0), room.x1 - room.x0, room.z1 - room.z0, color=color, alpha=0.55, lw=0))
        ax.text((room.x0 + room.x1) / 2, room.z1 - 0.25, room.room_type, ha="center", va="top",
                fontsize=8, color="0.25", style="italic")
    wall_rgb = tuple(v * 0.45 for v in _rgb(WALL_COLOR))
    for w in house.walls:
        if w.y0 > 0.5:  # lintels over doorways: draw faintly so the gap shows
            ax.add_patch(Rectangle((w.x0, w.z0), w.x1 - w.x0, w.z1 - w.z0, color=wall_rgb, alpha=0.25, lw=0))
        else:
            ax.add_patch(Rectangle((w.x0, w.z0), w.x1 - w.x0, w.z1 - w.z0, color=wall_rgb, lw=0))
    if house.reachable:
        pts = np.asarray(house.reachable)
        ax.scatter(pts[:, 0], pts[:, 1], s=2.5, c="#2f7d32", alpha=0.45, lw=0, zorder=2)
    objs = [o for o in world.objects.values() if not o.removed and not o.is_picked_up]
    for o in sorted(objs, key=lambda o: (world.spec(o).kind != "furniture", o.y)):
        spec = world.spec(o)
        fx0, fz0, fx1, fz1 = o.footprint()
        small = spec.kind == "small"
        hidden = world.is_hidden(o)
        ax.add_patch(Rectangle(
            (fx0, fz0), fx1 - fx0, fz1 - fz0, facecolor=_rgb(spec.color),
            edgecolor="0.15" if not small else "black", lw=0.5 if not small else 0.3,
            alpha=0.45 if hidden else 0.95, hatch="///" if hidden else None, zorder=3 if not small else 4,
        ))
        if labels and spec.kind == "furniture" and max(o.size_x, o.size_z) >= 0.35:
            ax.text(o.x, o.z, o.object_type, ha="center", va="center", fontsize=5.5, zorder=6,
                    color="black", bbox={"boxstyle": "round,pad=0.1", "fc": "white", "alpha": 0.6, "lw": 0})
    if path:
        p = np.asarray(path)
        ax.plot(p[:, 0], p[:, 1], "-", color="#1565c0", lw=1.4, alpha=0.8, zorder=7)
    if pose is not None:
        dx, dz = math.sin(math.radians(pose.yaw)) * 0.35, math.cos(math.radians(pose.yaw)) * 0.35
        ax.add_patch(FancyArrow(pose.x - dx / 2, pose.z - dz / 2, dx, dz, width=0.09, head_width=0.28,
                                head_length=0.18, color="#d32f2f", zorder=8, length_includes_head=True))
    ax.set_xlim(x0 - 0.3, x1 + 0.3)
    ax.set_ylim(z0 - 0.3, z1 + 0.3)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.tick_params(labelsize=7)
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def save_topdown(world: World, out: str | Path, pose: Pose | None = None,
                 path: Sequence[tuple[float, float]] = (), title: str | None = None) -> Path:
    ax = draw_topdown(world, pose=pose, path=path, title=title)
    fig = ax.figure
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)
    return out


def topdown_array(world: World, pose: Pose | None = None, dpi: int = 80) -> np.ndarray:
    """The picture as an RGB uint8 array (for traces and vision-language prompts)."""
    ax = draw_topdown(world, pose=pose, labels=False)
    fig = ax.figure
    fig.set_dpi(dpi)
    fig.canvas.draw()
    img = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    plt.close(fig)
    return img
