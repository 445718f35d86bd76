#!/usr/bin/env python3
"""scipy LSODA on photonav bench's laser workload, for `photonav bench --compare`.

The workload of `laser_channel_samples_per_s`: Yamada lasers (the paper's equations (1)-(3),
Table 1 with the gain coefficient 1.8794e-11 m^3/s and beta_sp = 1e-4) biased at 0.95 I_th,
each driven from its resting state by 100 samples of 5 ns, one 100 ps rectangular pulse per
sample of peak k*u photons, u in [0, 2) from the same SplitMix64 hash as
`dfbsa::array::standard_workload`. Each pulse and each gap is one solve_ivp(method="LSODA")
call (the drive's edges are never crossed), with photonav's own tolerances by default
(rtol 2e-4, atol 1e20 m^-3 on the carriers and 1 photon on S; `photonav bench --compare`
passes the array's tolerances explicitly, so the two solvers cannot drift apart). Spikes are counted on the
solver's steps as photonav counts them: S - S_ext rising through 1e6 photons, ending below
half of that.

Channels run in parallel processes (--procs, default: every core), as photonav uses every
core. Prints `key: value` lines; the figure is `channel_samples_per_s`.
"""

import argparse
import multiprocessing
import os
import time

import numpy as np
from scipy.integrate import solve_ivp

Q = 1.602176634e-19
# Table 1: gain region (1) and absorber (2).
G1, GAMMA1, V1, NG1 = 1.8794e-11, 0.08, 172.8e-18, 1.4e24
G2, GAMMA2, V2, NG2 = 0.594e-11, 0.08, 7.2e-18, 1.6e24
TAU_PH, TAU_S, BETA = 2.56e-12, 1e-9, 1e-4
C1, C2 = GAMMA1 * G1, GAMMA2 * G2
C1V, C2V = C1 / V1, C2 / V2
SP = BETA * V1 / TAU_S
N1_TH = NG1 + (1.0 / TAU_PH + C2 * NG2) / C1
I_TH = Q * V1 * N1_TH / TAU_S
PUMP = 0.95 * I_TH / (Q * V1)
MASK = (1 << 64) - 1


def workload_input(j, c, v_th=1.0):
    """Input u of sample j, channel c: standard_workload's SplitMix64."""
    z = (((j << 32) | c) + 0x9E3779B97F4A7C15) & MASK
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
    z ^= z >> 31
    return 2.0 * v_th * (z >> 11) / float(1 << 53)


def rhs(_t, y, s_ext):
    n1, n2, s = y
    return [
        PUMP - n1 / TAU_S - C1V * (n1 - NG1) * s,
        -n2 / TAU_S - C2V * (n2 - NG2) * s,
        (C1 * (n1 - NG1) + C2 * (n2 - NG2)) * s - (s - s_ext) / TAU_PH + SP * n1,
    ]


def rest_state():
    """The lowest fixed point without injection (bisection on S, carriers in equilibrium)."""

    def carriers(s):
        return (PUMP + C1V * NG1 * s) / (1 / TAU_S + C1V * s), C2V * NG2 * s / (1 / TAU_S + C2V * s)

    def f(s):
        n1, n2 = carriers(s)
        return (C1 * (n1 - NG1) + C2 * (n2 - NG2) - 1 / TAU_PH) * s + SP * n1

    lo, hi = 0.0, 1e-3
    while f(hi) > 0:
        lo, hi = hi, 2 * hi
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(mid) > 0 else (lo, mid)
    s = 0.5 * (lo + hi)
    n1, n2 = carriers(s)
    return [n1, n2, s]


def run_channel(args):
    """Spikes of channel c over `samples` slots."""
    c, samples, k, period, width, rtol, atol = args
    y = rest_state()
    spikes, in_spike, prev_s = 0, False, float("inf")
    for j in range(samples):
        amp = k * workload_input(j, c)
        t0 = j * period
        for a, b, s_ext in ((t0, t0 + width, amp), (t0 + width, t0 + period, 0.0)):
            sol = solve_ivp(rhs, (a, b), y, method="LSODA", args=(s_ext,), rtol=rtol, atol=atol)
            if not sol.success:
                raise RuntimeError(f"LSODA failed on channel {c}, sample {j}: {sol.message}")
            for s in sol.y[2][1:]:
                v = s - s_ext
                rising, prev_s = s > prev_s, s
                if in_spike and v < 0.5e6:
                    in_spike = False
                    spikes += 1
                elif not in_spike and v >= 1e6 and rising:
                    in_spike = True
            y = sol.y[:, -1]
    return spikes + int(in_spike)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--channels", type=int, default=8, help="lasers to run (default 8 of the workload's 128)")
    p.add_argument("--samples", type=int, default=100, help="samples per laser (default 100)")
    p.add_argument("--k", type=float, default=8783.691, help="photons per unit input (photonav's calibrated k)")
    p.add_argument("--period", type=float, default=5e-9, help="sample period, s")
    p.add_argument("--width", type=float, default=100e-12, help="pulse width, s")
    p.add_argument("--rtol", type=float, default=2e-4, help="LSODA rtol (photonav's default)")
    p.add_argument("--atol-n", type=float, default=1e20, help="LSODA atol on the carriers, m^-3 (photonav's default)")
    p.add_argument("--atol-s", type=float, default=1.0, help="LSODA atol on S, photons (photonav's default)")
    p.add_argument("--procs", type=int, default=os.cpu_count(), help="parallel processes")
    a = p.parse_args()
    if not (1 <= a.channels <= 128 and 1 <= a.samples <= 100_000 and a.procs >= 1):
        p.error("--channels must lie in 1..128, --samples in 1..100000, --procs >= 1")
    if not (0 < a.rtol < 1 and a.atol_n > 0 and a.atol_s > 0):
        p.error("--rtol must lie in (0, 1), --atol-n and --atol-s above 0")
    atol = np.array([a.atol_n, a.atol_n, a.atol_s])
    jobs = [(c, a.samples, a.k, a.period, a.width, a.rtol, atol) for c in range(a.channels)]
    t = time.perf_counter()
    # fork: the script may arrive on stdin, which a spawned child could not re-import.
    with multiprocessing.get_context("fork").Pool(a.procs) as pool:
        spikes = pool.map(run_channel, jobs)
    secs = time.perf_counter() - t
    print(f"channels: {a.channels}")
    print(f"samples: {a.samples}")
    print(f"procs: {a.procs}")
    print(f"rtol: {a.rtol:g}")
    print(f"spikes: {sum(spikes)}")
    print(f"seconds: {secs:.3f}")
    print(f"channel_samples_per_s: {a.channels * a.samples / secs:.2f}")


if __name__ == "__main__":
    main()
