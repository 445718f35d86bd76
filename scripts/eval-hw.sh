#!/usr/bin/env bash
# Issue 11's co-inference figures for one Actor under `--noise paper`: task1 and task2 with
# noise seeds 0, 1, 2, and one noise seed on each of 20 fixed tasks in generated cluttered
# worlds (`photonav worlds barn --count 20 --seed 4242`, never trained or tuned on). Prints one
# JSON line per run (task, seed, mismatches, channel-samples, layer-2 firing; also kept in
# OUT_DIR/runs.jsonl), then the pooled error rates. Usage: scripts/eval-hw.sh MODEL OUT_DIR [BIN]
set -euo pipefail
model=$1; out=$2
bin=${3:-target/release/photonav}
tasks=${HW_TASKS_DIR:-/tmp/hw-tasks4242}
[ -d "$tasks" ] || "$bin" worlds barn --count 20 --seed 4242 --out "$tasks" > /dev/null
mkdir -p "$out"
run() { # TASK SEED NAME
  "$bin" coinfer --model "$model" --task "$1" --noise paper --seed "$2" --out "$out/$3" --json > /dev/null
  python3 - "$out/$3/coinfer.json" "$3" "$2" <<'PY'
import json, sys
d = json.load(open(sys.argv[1])); s = d["score"]
print(json.dumps({"task": sys.argv[2], "seed": int(sys.argv[3]), "mismatches": s["mismatches"],
                  "channel_samples": s["samples"] * s["channels"], "layer2_firing": d["layer2_firing"],
                  "always_on": d["layer2_always_on_channels"], "reached": d["reached"]}))
PY
}
: > "$out/runs.jsonl"
for t in task1 task2; do for s in 0 1 2; do run "$t" "$s" "$t-s$s" | tee -a "$out/runs.jsonl"; done; done
for f in "$tasks"/*.toml; do run "$f" 0 "$(basename "$f" .toml)" | tee -a "$out/runs.jsonl"; done
python3 - "$out/runs.jsonl" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
def pool(name, rs):
    m = sum(r["mismatches"] for r in rs); n = sum(r["channel_samples"] for r in rs)
    fire = sum(r["layer2_firing"] * r["channel_samples"] for r in rs) / n
    print(json.dumps({"pooled": name, "runs": len(rs), "mismatches": m, "channel_samples": n,
                      "error_rate": m / n, "layer2_firing": fire}))
pool("task1", [r for r in rows if r["task"].startswith("task1")])
pool("task2", [r for r in rows if r["task"].startswith("task2")])
pool("worlds", [r for r in rows if not r["task"].startswith("task")])
pool("all", rows)
PY
