#!/usr/bin/env bash
# Evaluates one Actor the way docs/results/train-mix.md does: 100 episodes on the arena
# (seed 0), the unseen rooms and the office (seed 1), and one episode per world of a
# BARN-style suite that no run trains or is tuned on (seed 777, 100 worlds).
# Usage: scripts/eval-mix.sh MODEL [BIN]   (prints one JSON line per evaluation)
# EVAL_FLAGS is passed to every `photonav eval`, e.g. the robustness set of
# docs/results/train-robust.md: EVAL_FLAGS="--lidar-noise 0.02 --lidar-dropout 0.05 --action-delay 1"
set -euo pipefail
model=$1
bin=${2:-target/release/photonav}
suite=${SUITE_DIR:-/tmp/barn777}
[ -d "$suite" ] || "$bin" worlds barn --count 100 --seed 777 --out "$suite" > /dev/null
for s in arena:0 unseen-rooms:1 office:1; do
  name=${s%%:*}; seed=${s##*:}
  printf '%s %s ' "$name" "$seed"
  "$bin" eval --model "$model" --scenario "scenarios/$name.toml" --episodes 100 --seed "$seed" ${EVAL_FLAGS:-} --json | tr -d '\n '
  echo
done
printf 'barn777 - '
"$bin" eval --model "$model" --suite "$suite" --jobs 1 ${EVAL_FLAGS:-} --json | python3 -c 'import json,sys; d=json.load(sys.stdin); t=d.get("total",d); print(json.dumps({k:t[k] for k in t if not isinstance(t[k],(list,dict))}))'
