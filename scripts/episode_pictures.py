"""Pictures for docs/episode-rebuild.md: a rebuilt house next to the object list it came from.

Each picture puts the top-down view of the rebuilt house (walls, cut-back furniture, low
structure, reachable grid, spawn arrow) beside the episode's own ``input`` list, each entry
annotated with where the rebuild put it, so a reader can check the conventions by eye.

    .venv/bin/python scripts/episode_pictures.py                  # the three doc pictures
    .venv/bin/python scripts/episode_pictures.py hard_dev:5 --out /tmp/pics
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib.pyplot as plt

from eif_agent.envs.house.episodes import episode_ref, load_eif_episode
from eif_agent.envs.house.topdown import draw_topdown  # selects the Agg backend
from eif_agent.envs.house.world import World

DEFAULT_REFS = ("short_dev:0", "short_dev:88", "hard_dev:11")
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


def draw(ref: str, out_dir: Path) -> Path:
    episode = episode_ref(ref).load()
    house = load_eif_episode(episode)
    lines = _listing(house.source, {o.object_id: o for o in house.objects})
    fig, (ax_map, ax_text) = plt.subplots(
        1, 2, figsize=(16, 8.5), dpi=100, gridspec_kw={"width_ratios": [1.0, 1.0]}
    )
    title = f"{ref}  house {episode.house_id}: {episode.instruction[:70]}"
    draw_topdown(World(house), pose=house.start, ax=ax_map, title=title)
    ax_text.axis("off")
    per_col = 50  # one column in a larger font when it fits, else two
    size = 6.5 if len(lines) <= per_col else 5.0
    for col in range(0, len(lines), per_col):
        ax_text.text(
            0.51 * (col // per_col), 1.0, "\n".join(lines[col : col + per_col]),
            va="top", ha="left", family="monospace", fontsize=size, transform=ax_text.transAxes,
        )
    ax_text.set_title(
        f"input list ({len(lines)} entries) -> placement; {len(house.walls)} wall boxes", fontsize=9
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
