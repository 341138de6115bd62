"""The picture for docs/mapping-frontiers.md: the surface frontiers of a map with no floor frontier left.

Replays a trace (``eif run --trace``) up to the controller's first walk to a
surface frontier, extracts the surface frontiers of the map at that moment
and draws them (numbered by rank) over the map, with the agent's pose and
path. Without a surface walk in the trace it draws the map at the end.

    EIF_BENCHMARK_DIR=../shared/benchmark .venv/bin/eif run --episode short_dev:106 --trace /tmp/t106.jsonl
    EIF_BENCHMARK_DIR=../shared/benchmark .venv/bin/python scripts/surface_picture.py /tmp/t106.jsonl
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

from PIL import Image

from eif_agent.eval.show import replay_trace
from eif_agent.mapping.render import render_map
from eif_agent.mapping.surfaces import extract_surface_frontiers
from eif_agent.tools.session import SURFACE_FIRST_ID

OUT = Path(__file__).resolve().parents[1] / "docs" / "img" / "surface_frontiers.png"


def until_first_surface_walk(trace: Path) -> tuple[list[str], int | None]:
    """The trace's lines before the first controller decision to walk to a surface frontier, and its step."""
    lines = trace.read_text().splitlines()
    for i, line in enumerate(lines):
        rec = json.loads(line)
        action = rec.get("action") if rec.get("event") == "node" else None
        if isinstance(action, dict) and action.get("kind") == "explore" \
                and int(action.get("frontier_id") or -1) >= SURFACE_FIRST_ID:
            return lines[:i], int(rec.get("step", 0))
    return lines, None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("trace", type=Path)
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args()
    lines, step = until_first_surface_walk(args.trace)
    with tempfile.NamedTemporaryFile("w", suffix=".jsonl", delete=False) as tmp:
        tmp.write("\n".join(lines) + "\n")
    replay = replay_trace(tmp.name, features=False)
    Path(tmp.name).unlink()
    m = replay.session.map
    surfaces = extract_surface_frontiers(m.explored, m.occupancy, m.height, m.grid)
    pose = replay.poses[-1]
    img = render_map(m.explored, m.occupancy, m.grid, m.category, m.class_names, frontiers=surfaces,
                     agent_pose=(pose.x, pose.z, pose.yaw), path=[(p.x, p.z) for p in replay.poses],
                     known_objects=m.known_objects())
    args.out.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(img).save(args.out)
    when = f"before step {step}'s first surface walk" if step is not None else "at the end (no surface walk)"
    print(f"wrote {args.out}: {len(surfaces)} surface frontiers {when}")
    for f in surfaces:
        print(f"  {f.label}: {f.size} cells at ({f.centroid_xz[0]:.2f}, {f.centroid_xz[1]:.2f})")


if __name__ == "__main__":
    main()
