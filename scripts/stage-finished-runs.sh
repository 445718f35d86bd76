#!/usr/bin/env bash
# Stages for git (past the folders' .gitignore) what `photonav ablate collect` reads of each finished run in the ablation
# folders given (config.toml, metrics.csv, summary.json, final-eval.json), plus each
# folder's plan.json, .gitignore and reports. Unfinished runs stay out: a later sitting
# starts them again (their checkpoints are not kept).
#   scripts/stage-finished-runs.sh docs/results/table2-200k docs/results/table2-200k-clamp
set -euo pipefail
[ $# -ge 1 ] || { echo "usage: $0 ABLATION_DIR..." >&2; exit 2; }
for out in "$@"; do
  [ -f "$out/plan.json" ] || { echo "$out: no plan.json (not an ablation folder)" >&2; exit 1; }
  git add "$out/plan.json" "$out"/ablation*
  [ -f "$out/.gitignore" ] && git add "$out/.gitignore"
  n=0
  for run in "$out"/*/seed-*/; do
    run=${run%/}
    grep -q '"interrupted": false' "$run/summary.json" 2>/dev/null || continue
    files=("$run/config.toml" "$run/metrics.csv" "$run/summary.json")
    [ -f "$run/final-eval.json" ] && files+=("$run/final-eval.json")
    git add -f "${files[@]}"
    n=$((n + 1))
  done
  echo "$out: $n finished runs staged"
done
