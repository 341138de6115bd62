"""The ``eif`` command.

Subcommands import what they need lazily, so ``eif --help`` is instant and a
missing optional extra only matters to the subcommand that uses it.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any


def _house_from_args(args: argparse.Namespace) -> Any:
    if getattr(args, "episode", None):
        from eif_agent.envs.house.episodes import episode_ref, load_eif_episode

        episode = episode_ref(args.episode, root=getattr(args, "benchmark_dir", None)).load()
        print(f"episode {args.episode}: {episode.instruction!r} ({episode.task_type})")
        return load_eif_episode(episode)
    from eif_agent.envs.house.procedural import generate_house

    return generate_house(args.seed, scale=args.scale)


def cmd_demo(args: argparse.Namespace) -> int:
    from eif_agent.envs.house.demo import run_demo

    house = _house_from_args(args)
    result = run_demo(house, args.out, width=args.resolution, height=args.resolution)
    print(f"\nOpen {Path(args.out) / 'topdown.png'} and {Path(args.out) / 'frames.png'} to look at the walk.")
    return 0 if result.success else 1


def cmd_house(args: argparse.Namespace) -> int:
    from eif_agent.envs.house.env import HouseEnv
    from eif_agent.envs.house.pictures import frame_strip, save_png
    from eif_agent.envs.house.topdown import save_topdown

    house = _house_from_args(args)
    out = Path(args.out)
    env = HouseEnv(width=args.resolution, height=args.resolution)
    observations = [env.reset(house)]
    for _ in range(3):
        observations.append(env.step("RotateRight"))
    top = save_topdown(env.world, out / "topdown.png", pose=house.start, title=house.house_id)
    strip = save_png(frame_strip(observations, max_frames=4), out / "frames.png")
    (out / "house.json").write_text(json.dumps(house.to_dict(), indent=1))
    rooms = ", ".join(r.room_type for r in house.rooms) or "not given"
    print(f"{house.house_id}: bounds {house.bounds}, rooms: {rooms}")
    print(f"  {len(house.objects)} objects, {len(house.walls)} wall boxes, {len(house.reachable)} reachable positions")
    for path in (top, strip, out / "house.json"):
        print(f"wrote {path}")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    if args.what != "sim":
        print(f"unknown benchmark {args.what!r}; available: sim", file=sys.stderr)
        return 2
    from eif_agent.benchmarks.sim import run_sim_bench
    from eif_agent.errors import EifError

    episode_house, episodes = None, None
    try:
        from eif_agent.envs.house.episodes import benchmark_dir, load_eif_episode, load_episodes

        root = benchmark_dir(args.benchmark_dir) / "eif_unknown"
        episodes = [e for name in ("short_dev", "hard_dev") for e in load_episodes(root / f"{name}.json")]
        episode_house = load_eif_episode(episodes[0])
    except EifError as exc:  # the benchmark folder is optional for this bench
        print(f"(benchmark houses skipped: {exc})")
    results = run_sim_bench(quick=args.quick, episode_house=episode_house, episodes=episodes)
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(results, indent=1))
        print(f"wrote {args.out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="eif", description="Embodied instruction following in unknown houses.")
    sub = parser.add_subparsers(dest="command", required=True)

    def scene_options(p: argparse.ArgumentParser) -> None:
        p.add_argument("--seed", type=int, default=0, help="procedural house seed (default 0)")
        p.add_argument("--scale", choices=("normal", "large"), default="normal", help="procedural house scale")
        p.add_argument("--episode", metavar="FILE:INDEX",
                       help="a benchmark episode instead, e.g. short_dev:3 or path/to/hard_dev.json:0")
        p.add_argument("--benchmark-dir", help="folder holding eif_unknown/ (default: $EIF_BENCHMARK_DIR or ../shared/benchmark)")
        p.add_argument("--resolution", type=int, default=224, help="frame width and height in pixels")

    p = sub.add_parser("demo", help="a scripted walk through a generated house, with pictures (no agent yet)")
    scene_options(p)
    p.add_argument("--out", default="out/demo", help="output folder")
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("house", help="pictures of a house: top-down plan and egocentric RGB/depth/segmentation")
    scene_options(p)
    p.add_argument("--out", default="out/house", help="output folder")
    p.set_defaults(func=cmd_house)

    p = sub.add_parser("bench", help="speed benchmarks (sim)")
    p.add_argument("what", nargs="?", default="sim", help="which benchmark: sim")
    p.add_argument("--quick", action="store_true", help="fewer repeats (for CI smoke runs)")
    p.add_argument("--out", help="write the figures as JSON here")
    p.add_argument("--benchmark-dir", help="folder holding eif_unknown/")
    p.set_defaults(func=cmd_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    # One core per process: numba kernels are single-threaded, keep numpy so too.
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    args = build_parser().parse_args(argv)
    from eif_agent.errors import EifError

    try:
        return int(args.func(args))
    except EifError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
