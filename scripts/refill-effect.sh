#!/usr/bin/env bash
# How runs resumed with an empty replay buffer compare with the others of their setting:
# reads an ablation-seeds.csv with a refills column (stdin or a file) and prints, for the
# runs with refills > 0 and for the rest, how many there are and their mean success (the paper's metric) minus
# their setting's mean, in points.
#   git show ca5a73a:docs/results/table2-200k/ablation-seeds.csv | scripts/refill-effect.sh
set -euo pipefail
awk -F, '
  NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
  {
    s = $(col["setting"]); v = $(col["success_mean"]); r = $(col["refills"])
    n++; set[n] = s; val[n] = v; ref[n] = (r > 0)
    sum[s] += v; cnt[s]++
  }
  END {
    for (i = 1; i <= n; i++) {
      d = val[i] - sum[set[i]] / cnt[set[i]]
      k = ref[i] ? "refilled" : "others"
      dev[k] += d; num[k]++
    }
    for (k in num) printf "%s: %d runs, %+.1f points from their setting mean\n", k, num[k], 100 * dev[k] / num[k]
  }' "${1:-/dev/stdin}"
