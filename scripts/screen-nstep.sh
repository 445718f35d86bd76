#!/usr/bin/env bash
# Issue 12 screen of one lever, stated before the runs: each CONFIG trained with seeds 0 and 1
# for STEPS steps (two runs at once on the 2 cores), every final Actor evaluated with
# scripts/eval-mix.sh. A lever is kept when its mean arena success over the two seeds
# (100 episodes, evaluation seed 0) beats the default's; two seeds only rank, they do not
# prove, so the 5-seed run of docs/results/train-default.md decides.
# Each run uses one thread (`threads = 1`, same numbers as 2): two runs with two threads each
# on two cores spend their time spinning in each other's thread pools.
# SEEDS (default "0 1") runs more seeds, two at a time.
# Usage: [SEEDS="0 1 2 3 4"] scripts/screen-nstep.sh STEPS OUT_DIR CONFIG...
set -euo pipefail
steps=$1; out=$2; shift 2
read -r -a seeds <<< "${SEEDS:-0 1}"
bin=target/release/photonav
mkdir -p "$out"
for config in "$@"; do
  name=$(basename "$config" .toml)
  sed 's/^threads = .*/threads = 1/' "$config" > "$out/$name.toml"
  for i in "${!seeds[@]}"; do
    s=${seeds[$i]}
    "$bin" train --config "$out/$name.toml" --seed "$s" --steps "$steps" --quiet \
      --out "$out/$name-s$s" > "$out/$name-s$s.log" 2>&1 &
    if (( i % 2 == 1 )); then wait; fi
  done
  wait
  for s in "${seeds[@]}"; do
    echo "== $name seed $s" >> "$out/eval.txt"
    scripts/eval-mix.sh "$out/$name-s$s/model.safetensors" "$bin" >> "$out/eval.txt"
  done
done
