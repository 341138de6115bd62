#!/usr/bin/env bash
# The README's benchmark tables: ours, the baselines and every ablation on the development
# episodes, then the report. Resumable: re-running skips finished episodes.
#   bash scripts/eval_all.sh                 # ablations on the first $ABLATION_LIMIT episodes per file
#   ABLATION_LIMIT=0 bash scripts/eval_all.sh    # ablations on all 231 episodes too
set -euo pipefail
cd "$(dirname "$0")/.."
EIF=.venv/bin/eif
WORKERS=${WORKERS:-2}
OUT=${OUT:-out/eval}
ABLATION_LIMIT=${ABLATION_LIMIT:-40}
FILES=(short_dev hard_dev)

run() { local name=$1; shift; echo "== $name"; "$EIF" eval --episodes "${FILES[@]}" --workers "$WORKERS" --out "$OUT/$name" "$@"; }

run ours
run ours-paper-rules --goal-rules paper --averaging alfred   # the README's paper-rules row
run llm-planner --method llm-planner
run llm-planner-noreplan --method llm-planner-noreplan
run film --method film
limit=()
if [ "$ABLATION_LIMIT" != "0" ]; then
  limit=(--limit "$ABLATION_LIMIT")
  run "ours-first$ABLATION_LIMIT" "${limit[@]}"   # the reference row for the ablation table
fi
for a in no-exploration no-frontiers random-frontier no-features no-attention random-attention \
         gt-plan gt-exploration gt-both; do
  run "ablation-$a" --ablation "$a" "${limit[@]}"
done
"$EIF" report "$OUT"/*/ --published --out "$OUT/report.md"   # folders only: a re-run finds report.md there
echo "wrote $OUT/report.md"
