#!/usr/bin/python3
"""Scatter over seeds of g and C sampled at every sample (pair_every = 1) and at the automatic K.

For runs DIR/s<seed>-k1 (stats.pair_every = 1) and DIR/s<seed>-k0 (automatic) of the same scene
and seeds (the statistics never change the trajectory, so each pair of runs differs only in the
pair sampling), prints per quantity and dx range the RMS over bins and dx of the standard
deviation over seeds, the median of its ratio, and the stored g_err of both:
    for s in 1 2 3 4; do for k in 1 0; do
      build/gpf run SCENE --out DIR/s$s-k$k -q --set system.seed=$s --set stats.pair_every=$k
    done; done
    scripts/pair-every-scatter.py DIR 1,2,3,4
docs/performance.md#statistics quotes its output. Uses Debian's python3-h5py (/usr/bin/python3).
"""
import sys

import h5py
import numpy as np

NAMES = ["pair_correlation/g", "velocity_correlation/Cxx", "velocity_correlation/Cyy",
         "velocity_correlation/Cxy"]


def load(path):
    o = h5py.File(path + "/run.h5", "r")["observables"]
    keep = NAMES + ["pair_correlation/g_err", "sampling/samples", "sampling/pair_every",
                    "sampling/pair_samples"]
    return {n: o[n][()] for n in keep}


def main(directory, seeds):
    runs = {k: [load(f"{directory}/s{s}-k{k}") for s in seeds] for k in (1, 0)}
    K = runs[0][0]["sampling/pair_every"]
    print(f"{directory}: seeds {seeds}, {runs[1][0]['sampling/samples']:.0f} samples, K = {K:.0f}"
          f" ({runs[0][0]['sampling/pair_samples']:.0f} pair samples)")
    for name in NAMES:
        for lo, hi, label in [(0, 20, "dx < 2"), (20, None, "dx 2-20")]:
            sd = {k: np.nanstd(np.array([r[name][:, lo:hi] for r in runs[k]]), axis=0, ddof=1)
                  for k in (1, 0)}
            ok = np.isfinite(sd[1]) & np.isfinite(sd[0]) & (sd[1] > 0)
            rms = {k: np.sqrt(np.mean(sd[k][ok] ** 2)) for k in (1, 0)}
            print(f"  {name:26s} {label:8s} scatter K=1 {rms[1]:.4f}, K={K:.0f} {rms[0]:.4f}, "
                  f"median ratio {np.median(sd[0][ok] / sd[1][ok]):.2f}")
    err = {k: np.nanmean([r["pair_correlation/g_err"] for r in runs[k]]) for k in (1, 0)}
    print(f"  stored g_err, mean: K=1 {err[1]:.4f}, K={K:.0f} {err[0]:.4f}, ratio "
          f"{err[0] / err[1]:.2f} (sqrt K = {np.sqrt(K):.2f})")


if __name__ == "__main__":
    main(sys.argv[1], [int(s) for s in sys.argv[2].split(",")])
