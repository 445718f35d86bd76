#!/usr/bin/env bash
# Issue 11's hardware-aware Actor as it was measured: the hardware-unaware recipe
# (configs/nstep3-preact.toml) for 100k steps, then 30k more steps resumed with the layer-2
# margin term of configs/hw-aware.toml (`layer2_*` keys) in the run's config.toml. The
# resumed run refills its (not checkpointed) replay buffer for 5k steps with the loaded Actor.
# CONTROL=1 resumes without the term: the like-for-like control of docs/results/hw-aware.md.
# Usage: [CONTROL=1] scripts/train-hw.sh SEED OUT_DIR [BIN]
set -euo pipefail
seed=$1; out=$2
bin=${3:-target/release/photonav}
sed 's/^threads = .*/threads = 1/' configs/nstep3-preact.toml > "$out.base.toml"
"$bin" train --config "$out.base.toml" --seed "$seed" --steps 100000 --quiet --out "$out"
if [ "${CONTROL:-0}" != 1 ]; then
  # The four keys, with hw-aware.toml's values, right after `preact_penalty`.
  keys=$(grep -E '^layer2_(margin_penalty|margin_width|rate_penalty|rate_target) =' configs/hw-aware.toml)
  python3 - "$out/config.toml" "$keys" <<'PY'
import re, sys
path, keys = sys.argv[1], sys.argv[2]
text = re.sub(r"^layer2_.*\n", "", open(path).read(), flags=re.M)
text = re.sub(r"^(preact_penalty = .*\n)", lambda m: m.group(1) + keys + "\n", text, count=1, flags=re.M)
open(path, "w").write(text)
PY
fi
"$bin" train --resume --out "$out" --steps 130000 --quiet
