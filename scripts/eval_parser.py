"""Score the instruction parser on the benchmark's dev files and print the figures for docs/models.md.

Usage: ``.venv/bin/python scripts/eval_parser.py [--benchmark-dir DIR] [--rules-only] [--json]``.
The benchmark folder is found as everywhere else (``eif_agent.envs.house.episodes.benchmark_dir``:
the flag, ``$EIF_BENCHMARK_DIR``, or a ``shared/benchmark`` above the working directory).
"""

from __future__ import annotations

import argparse
import json

from eif_agent.models.parser_eval import evaluate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--benchmark-dir", default=None)
    ap.add_argument("--rules-only", action="store_true", help="word rules alone: no encoder, no common sense")
    ap.add_argument("--json", action="store_true", help="print the raw scores as JSON")
    args = ap.parse_args()
    scores = evaluate(args.benchmark_dir, use_embeddings=not args.rules_only)
    if args.json:
        print(json.dumps(scores, indent=2))
        return
    s, h = scores["short_dev"], scores["hard_dev"]
    mode = "rules only" if args.rules_only else "rules + encoder + common sense"
    print(f"parser ({mode})")
    print(f"short_dev ({s['episodes']} episodes, 7 ALFRED types)")
    print(f"  task type     {s['task_type']:.1%}   {s['task_type_by_type']}")
    print(f"  object        {s['object']:.1%}")
    print(f"  parent        {s['parent']:.1%}  (in candidates {s['parent_in_candidates']:.1%}, "
          f"{s['parent_episodes']} episodes)")
    print(f"  mrecep        {s['mrecep']:.1%}   toggle (look_at) {s['toggle']:.1%}")
    print(f"hard_dev ({h['episodes']} episodes, 15 abstract types)")
    print(f"  some target object among the candidates  {h['object_any']:.1%}  (all: {h['object_all']:.1%}, "
          f"{h['object_episodes']} episodes)")
    print(f"  some parent among the candidates         {h['parent_any']:.1%}  ({h['parent_episodes']} episodes)")
    print(f"  no goal at all                           {h['no_goal']:.1%}   sources {h['sources']}")


if __name__ == "__main__":
    main()
