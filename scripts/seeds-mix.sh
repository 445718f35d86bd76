#!/usr/bin/env bash
# The 5-seed protocol of docs/results/train-mix.md: trains CONFIG with seeds 0-4, at most
# two runs at once (they share the 2 cores: say so when quoting wall times), then evaluates
# every final Actor with scripts/eval-mix.sh. The bundled model is the median seed by arena
# success (100 episodes, evaluation seed 0), a rule fixed before the runs.
# Usage: scripts/seeds-mix.sh CONFIG OUT_PREFIX   (e.g. configs/mix.toml runs/mix-seed)
set -euo pipefail
config=$1
prefix=$2
bin=target/release/photonav
train() {
  local s=$1
  # summary.json records the wall time.
  "$bin" train --config "$config" --seed "$s" --quiet \
    --out "$prefix$s" > "$prefix$s.log" 2>&1
}
for pair in "0 1" "2 3" "4"; do
  for s in $pair; do train "$s" & done
  wait
done
for s in 0 1 2 3 4; do
  echo "== seed $s"
  scripts/eval-mix.sh "$prefix$s/model.safetensors" "$bin"
done
