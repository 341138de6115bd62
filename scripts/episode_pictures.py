"""Pictures for docs/episode-rebuild.md: a rebuilt house next to the object list it came from.

Each picture puts the top-down view of the rebuilt house (walls, cut-back furniture, low
structure, reachable grid, spawn arrow) beside the episode's own ``input`` list, each entry
annotated with where the rebuild put it, so a reader can check the conventions by eye. The
unlisted supports are drawn dark like all structure, so they are outlined in orange, and each
doorway is outlined green when it starts open (it crosses reachable floor) or red when closed.

    .venv/bin/python scripts/episode_pictures.py                  # the three doc pictures
    .venv/bin/python scripts/episode_pictures.py hard_dev:5 --out /tmp/pics
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib.pyplot as plt
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle

from eif_agent.envs.house.episodes import episode_ref, load_eif_episode
from eif_agent.envs.house.scene import House
from eif_agent.envs.house.topdown import draw_topdown  # selects the Agg backend
from eif_agent.envs.house.world import World

DEFAULT_REFS = ("short_dev:0", "short_dev:88", "hard_dev:11")
SUPPORT_EDGE, OPEN_EDGE, CLOSED_EDGE = "#ef6c00", "#2e7d32", "#c62828"
OUT = Path(__file__).resolve().parents[1] / "docs" / "img"


def _listing(house_source: dict, objects: dict) -> list[str]:
    """One line per listed object: the file's tuple, then what the rebuild made of it."""
    lines = []
    for oid, (name, x, z, sx, sz) in house_source["listed"].items():
        if name == "SinkBasin":
            continue
        obj = objects[oid]
        where = house_source["placement"][oid]
        if obj.parent_id:
            where += " " + obj.parent_id.split("|")[0]
        if oid in house_source["shrunk"]:
            where += f", box {house_source['shrunk'][oid]:.0%}"
        if oid in house_source["shifted"]:
            where += ", shifted"
        lines.append(f"{name}: ({x:g}, {z:g}, {sx:g}, {sz:g}) -> {where}, y={obj.y:.2f}")
    return lines


def _outline(ax: plt.Axes, box: tuple[float, float, float, float], color: str, style: str = "-") -> None:
    x0, z0, x1, z1 = box
    ax.add_patch(Rectangle((x0, z0), x1 - x0, z1 - z0, fill=False, edgecolor=color, lw=1.1, ls=style, zorder=5))


def _overlay(ax: plt.Axes, house: House) -> None:
    """Outline what the plain top-down view draws as anonymous structure or as a wall object."""
    for support in house.source["unlisted_supports"]:
        _outline(ax, tuple(support["box"]), SUPPORT_EDGE, "--")
    for oid, state in house.source["doorways"].items():
        _outline(ax, house.object(oid).footprint(), OPEN_EDGE if state == "open" else CLOSED_EDGE)
    handles = [
        Line2D([], [], color=SUPPORT_EDGE, ls="--", label="unlisted support"),
        Line2D([], [], color=OPEN_EDGE, label="doorway, open"),
        Line2D([], [], color=CLOSED_EDGE, label="doorway, closed"),
    ]
    ax.legend(handles=handles, loc="upper right", fontsize=6, framealpha=0.8)


def draw(ref: str, out_dir: Path) -> Path:
    episode = episode_ref(ref).load()
    house = load_eif_episode(episode)
    lines = _listing(house.source, {o.object_id: o for o in house.objects})
    fig, (ax_map, ax_text) = plt.subplots(
        1, 2, figsize=(16, 8.5), dpi=100, gridspec_kw={"width_ratios": [1.0, 1.0]}
    )
    title = f"{ref}  house {episode.house_id}: {episode.instruction[:70]}"
    draw_topdown(World(house), pose=house.start, ax=ax_map, title=title)
    _overlay(ax_map, house)
    ax_text.axis("off")
    per_col = 50  # one column in a larger font when it fits, else two
    size = 6.5 if len(lines) <= per_col else 5.0
    for col in range(0, len(lines), per_col):
        ax_text.text(
            0.51 * (col // per_col), 1.0, "\n".join(lines[col : col + per_col]),
            va="top", ha="left", family="monospace", fontsize=size, transform=ax_text.transAxes,
        )
    n_sup = len(house.source["unlisted_supports"])
    ax_text.set_title(
        f"input list ({len(lines)} entries) -> placement; {len(house.walls)} wall boxes, {n_sup} of them unlisted supports",
        fontsize=9,
    )
    fig.tight_layout()
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"episode_{ref.replace(':', '_')}.png"
    fig.savefig(path)
    plt.close(fig)
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("refs", nargs="*", default=list(DEFAULT_REFS), help="FILE:INDEX episode references")
    parser.add_argument("--out", type=Path, default=OUT, help="output folder (default docs/img)")
    args = parser.parse_args()
    for ref in args.refs:
        print(draw(ref, args.out))


if __name__ == "__main__":
    main()
