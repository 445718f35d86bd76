#!/usr/bin/env python3
"""Share of layer-2 channel-samples near V_th, pooled over an eval-hw folder.

For each OUT_DIR written by scripts/eval-hw.sh, reads every run's coinfer.json
(`error_by_margin`: bins of |u - V_th| / V_th with samples and mismatches) and prints, for
task1, task2 and the generated worlds, the share of channel-samples within 1% and 2% of
V_th and the mismatches. Usage: scripts/margin-share.py OUT_DIR...
"""
import glob
import json
import sys

for out in sys.argv[1:]:
    groups = {"task1": [], "task2": [], "worlds": []}
    for path in sorted(glob.glob(out + "/*/coinfer.json")):
        name = path.split("/")[-2]
        group = name.split("-")[0]  # task1-s0 -> task1; barn-003 -> worlds
        groups[group if group in groups else "worlds"].append(json.load(open(path)))
    for group, runs in groups.items():
        bins = [b for d in runs for b in d["error_by_margin"]["bins"]]
        total = sum(b["samples"] for b in bins)
        if total == 0:
            continue
        near = lambda edge: sum(
            b["samples"] for b in bins if b["hi"] is not None and b["hi"] <= edge
        )
        print(json.dumps({
            "dir": out, "group": group, "runs": len(runs), "channel_samples": total,
            "within_1pct": near(0.01) / total, "within_2pct": near(0.02) / total,
            "mismatches": sum(b["mismatches"] for b in bins),
        }))
