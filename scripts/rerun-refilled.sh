#!/usr/bin/env bash
# Clears every finished run of the ablation folders given whose `refills` column in
# ablation-seeds.csv is above 0 (resumed with an empty replay buffer, before 2026-12-25),
# keeping its config.toml, so that the next `photonav ablate --grid` trains it again from
# scratch (the rule in docs/results/ablation-preface.md). The old files stay in git history.
# Until every rerun has finished, the folder's page no longer matches what is committed:
# commit finished reruns from a worktree of HEAD (copy them in, `collect` there, copy the
# pages back), or commit once all of them are done.
#   scripts/rerun-refilled.sh docs/results/table2-200k docs/results/table2-200k-clamp
set -euo pipefail
[ $# -ge 1 ] || { echo "usage: $0 ABLATION_DIR..." >&2; exit 2; }
for out in "$@"; do
  csv="$out/ablation-seeds.csv"
  [ -f "$csv" ] || { echo "$out: no ablation-seeds.csv (run photonav ablate collect first)" >&2; exit 1; }
  col=$(head -1 "$csv" | tr ',' '\n' | grep -nx refills | cut -d: -f1)
  [ -n "$col" ] || { echo "$csv: no refills column (collect with a newer photonav)" >&2; exit 1; }
  tail -n +2 "$csv" | awk -F, -v c="$col" '$c > 0 { print $1 "/seed-" $2 }' | while read -r run; do
    find "$out/$run" -maxdepth 1 -type f ! -name config.toml -delete
    echo "$out/$run: cleared for a rerun"
  done
done
