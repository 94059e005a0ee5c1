#!/usr/bin/python3
"""Extracts the numbers docs/reproduction.md uses from finished sweeps into compact results files,
one per point: docs/reproduction/results/<sweep>/<point>.json.

    scripts/reproduction-results.py --runs renders [--out docs/reproduction/results] [SWEEP ...]

Reads each sweep folder written by `gpf sweep` (index.json; one run.h5 and summary.json per run;
a point with `[run] replicas = R` has R runs, one per seed). A results file holds the point's
swept parameters, its scene as run (the first replica's, seed removed), the git commit of the gpf
that made every replica (all must share one, and it must not be "-dirty"), and per replica the
values the report reads, with their single-run errors. The report (scripts/reproduction-report.py)
reads only these files, so it can be regenerated and checked without the runs.

Uses Debian's python3-h5py and python3-numpy (scripts/install-deps.sh).
"""
import argparse
import json
import math
import os
import sys

import h5py
import numpy as np

SCHEMA = 1
SIGNIFICANT = 7  # digits kept: far below every error bar, and the files stay small

# Per-bin profiles and scalars copied as they are (with their `_err` where run.h5 has one).
COPIED = [
    "profiles/nu", "profiles/Ux", "profiles/T", "profiles/skew_ux", "profiles/skew_uy",
    "profiles/Kn", "profiles/Kn_enskog", "profiles/collision_rate",
    "gaussianity/excess_kurtosis_x", "gaussianity/excess_kurtosis_y",
    "momentum_balance", "energy_balance", "mean_flow_rate", "mean_tc_fraction", "collision_rate",
    "Kn", "Kn_dilute",
]
TAIL_SIDES = ["x_pos", "x_neg", "y_pos", "y_neg"]
# Of each side's maximum-likelihood table, what the report reads (alpha against u_min is in the
# figures).
MLE_FIELDS = ["alpha", "alpha_err", "u_min", "tail_count", "lr_exponential", "p_exponential",
              "lr_stretched", "p_stretched"]


def fail(message):
    sys.exit(f"reproduction-results: {message}")


def rounded(x):
    """Floats to SIGNIFICANT digits, recursively; NaN and infinities become None (JSON has none)."""
    if isinstance(x, (list, tuple)):
        return [rounded(v) for v in x]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    x = float(x)
    if not math.isfinite(x):
        return None
    return float(f"{x:.{SIGNIFICANT}g}")


def smoothed(values, width=5):
    return np.convolve(values, np.ones(width) / width, mode="same")


def smoothed_modes(P, edges):
    """Per bin: the centre of the histogram bin where P peaks after a five-bin moving average."""
    centres = (edges[1:] + edges[:-1]) / 2
    return [float(centres[int(np.argmax(smoothed(row)))]) for row in P]


def count_maxima(row, floor=0.1, dip=0.9):
    """Maxima of a five-bin smoothed histogram that stand out: above `floor` times the highest,
    and separated from the next such maximum by a minimum below `dip` times the lower of the two
    (so counting noise on a flat top is not a second peak)."""
    s = smoothed(row)
    top = float(np.max(s)) if len(s) else 0.0
    if top <= 0:
        return 0
    peaks = [k for k in range(1, len(s) - 1) if s[k] >= s[k - 1] and s[k] > s[k + 1]
             and s[k] >= floor * top]
    kept = []
    for k in peaks:
        if kept and float(np.min(s[kept[-1]:k + 1])) >= dip * min(s[kept[-1]], s[k]):
            if s[k] > s[kept[-1]]:
                kept[-1] = k
            continue
        kept.append(k)
    return len(kept)


def histogram_moments(P, edges):
    """Skewness and excess kurtosis of each row's density over the bin centres."""
    centres = (edges[1:] + edges[:-1]) / 2
    widths = np.diff(edges)
    skew, kurt = [], []
    for row in P:
        w = row * widths
        total = float(np.sum(w))
        if total <= 0:
            skew.append(float("nan"))
            kurt.append(float("nan"))
            continue
        mean = float(np.sum(w * centres)) / total
        m2 = float(np.sum(w * (centres - mean) ** 2)) / total
        m3 = float(np.sum(w * (centres - mean) ** 3)) / total
        m4 = float(np.sum(w * (centres - mean) ** 4)) / total
        skew.append(m3 / m2 ** 1.5 if m2 > 0 else float("nan"))
        kurt.append(m4 / m2 ** 2 - 3 if m2 > 0 else float("nan"))
    return skew, kurt


def pair_weighted_windows(dx, values, weights, width=1.0, reach=20.0):
    """Averages of `values` over windows [k width, (k + 1) width) of dx, each dx bin weighted by
    `weights` (g: the pairs it holds). Returns the window centres and the averages."""
    centres, averages = [], []
    k = 0
    while (k + 1) * width <= reach + 1e-9:
        sel = (dx >= k * width) & (dx < (k + 1) * width)
        w = weights[sel]
        centres.append((k + 0.5) * width)
        averages.append(float(np.sum(w * values[sel]) / np.sum(w)) if np.sum(w) > 0 else float("nan"))
        k += 1
    return centres, averages


class Run:
    """One finished run of a point: its run.h5 and summary.json."""

    def __init__(self, folder):
        self.folder = folder
        path = os.path.join(folder, "run.h5")
        self.obs = {}
        with h5py.File(path, "r") as f:
            if int(f["parameters"].attrs.get("complete", 0)) != 1:
                fail(f"{path}: not marked complete")
            f["observables"].visititems(
                lambda name, item: self.obs.__setitem__(name, item[()])
                if isinstance(item, h5py.Dataset) else None)
            self.commit = (f["parameters/commit"][()].decode() if "commit" in f["parameters"]
                           else "unknown")
            self.seed = int(f["parameters/seed"][()])
            attrs = f["observables"].attrs
            self.vscale = float(attrs["velocity_scale"])
            self.tscale = float(attrs["temperature_scale"])
        with open(os.path.join(folder, "summary.json")) as f:
            self.summary = json.load(f)

    def get(self, key):
        return np.asarray(self.obs[key], dtype=float)

    def has(self, key):
        return key in self.obs


def replica_values(run):
    """The numbers of one replica the report uses: values, their single-run errors, and which
    errors are lower bounds (blocking found no plateau)."""
    values, errors, lower = {}, {}, {}

    def put(name, value, error=None, bound=None):
        values[name] = rounded(np.asarray(value).tolist())
        if error is not None:
            errors[name] = rounded(np.asarray(error).tolist())
        if bound is not None:
            lower[name] = rounded(np.asarray(bound, dtype=bool).tolist())

    for key in COPIED:
        if not run.has(key):
            continue
        put(key, run.get(key), run.get(key + "_err") if run.has(key + "_err") else None,
            run.get(key + "_err_lower_bound") if run.has(key + "_err_lower_bound") else None)
    for side in TAIL_SIDES:
        for stem in ["alpha", "alpha_gaussian", "range", "chi2"]:
            key = f"tails/{stem}_{side}"
            if run.has(key):
                put(key, run.get(key), run.get(key + "_err") if run.has(key + "_err") else None)
    for side in TAIL_SIDES:  # maximum-likelihood tails, where the run has them
        for field in MLE_FIELDS:
            key = f"tails/mle_{side}/{field}"
            if run.has(key):
                put(key, run.get(key))

    bins = len(run.get("profiles/nu"))
    edges_u = run.get("vdf/edges_u")
    put("derived/mode_ux", smoothed_modes(run.get("vdf/ux"), edges_u))
    put("derived/mode_uy", smoothed_modes(run.get("vdf/uy"), edges_u))
    # P(u_y) of the mirror bins: P_b(u) against P_{bins-1-b}(-u), their L1 distance and the
    # counting noise of that distance (independent Poisson counts in each histogram bin).
    if np.allclose(edges_u, -edges_u[::-1]):
        P = run.get("vdf/uy")
        widths = np.diff(edges_u)
        nu = run.get("profiles/nu")
        h = run.summary["width"] / bins
        samples = float(run.get("sampling/samples"))
        visits = nu * run.summary["length"] * h / (math.pi / 4) * samples
        l1, noise = [], []
        for b in range(bins):
            m = bins - 1 - b
            a, c = P[b], P[m][::-1]
            l1.append(float(np.sum(np.abs(a - c) * widths)))
            var = a / (visits[b] * widths) + c / (visits[m] * widths)
            noise.append(float(math.sqrt(2 / math.pi) * np.sum(np.sqrt(var) * widths)))
        put("derived/mirror_l1_uy", l1)
        put("derived/mirror_l1_uy_noise", noise)
    skew_cx, kurt_cx = histogram_moments(run.get("vdf/cx"), run.get("vdf/edges_cx"))
    put("derived/skew_cx", skew_cx)
    put("derived/exkurt_cx", kurt_cx)
    put("derived/maxima_cx", [count_maxima(row) for row in run.get("vdf/cx")])

    dx_g, g = run.get("pair_correlation/dx"), run.get("pair_correlation/g")
    put("derived/g_order", [float(np.std(g[b][(dx_g >= 3) & (dx_g <= 8)])) for b in range(bins)])
    dx_c, C = run.get("velocity_correlation/dx"), run.get("velocity_correlation/Cxx")
    windows, weighted = None, []
    for b in range(bins):
        weights = np.interp(dx_c, dx_g, g[b]) if not np.array_equal(dx_c, dx_g) else g[b]
        windows, averages = pair_weighted_windows(dx_c, C[b], weights)
        weighted.append(averages)
    put("derived/cxx_window_centres", windows)
    put("derived/cxx_weighted_1d", weighted)
    put("derived/cxx_at_1d", [float(C[b][int(np.argmin(np.abs(dx_c - 1.0)))]) for b in range(bins)])
    # Centring every u on the bin's instantaneous mean makes sum_j u_j = 0 over the bin's n disks,
    # so <u_i u_j> / <u^2> = -1 / (n - 1) for i != j at every separation.
    n = run.get("profiles/nu") * run.summary["length"] * (run.summary["width"] / bins) / (math.pi / 4)
    put("derived/centring_baseline", [(-1 / (k - 1) if k > 1 else float("nan")) for k in n])

    steady = run.summary.get("balances_steady")
    values["balances_steady"] = bool(steady) if steady is not None else None
    values["collisions_per_particle"] = rounded(run.summary.get("collisions_per_particle"))
    values["wall_seconds"] = rounded(run.summary.get("wall_seconds"))
    values["collisions_per_second"] = rounded(run.summary.get("collisions_per_second"))
    values["velocity_scale"] = rounded(run.vscale)
    values["temperature_scale"] = rounded(run.tscale)
    return values, errors, lower


def point_key(folder):
    """The point a run folder belongs to: its folder without a trailing replica part seed=N."""
    parts = folder.replace("\\", "/").strip("/").split("/")
    if parts and parts[-1].startswith("seed=") and len(parts) > 1:
        parts = parts[:-1]
    elif parts and parts[-1].startswith("seed="):
        parts = ["."]
    return "/".join(parts) or "."


def extract_sweep(runs, name, out, allow_dirty=False):
    folder = os.path.join(runs, name)
    index_path = os.path.join(folder, "index.json")
    if not os.path.exists(index_path):
        fail(f"{index_path} not found: run `gpf sweep scenes/{name}.toml --out {folder}` first")
    with open(index_path) as f:
        index = json.load(f)
    points = {}
    for entry in index["points"]:
        if entry.get("status") != "finished":
            continue
        key = point_key(entry["folder"])
        parameters = {k: v for k, v in entry.get("parameters", {}).items() if k != "system.seed"}
        points.setdefault(key, {"parameters": parameters, "runs": []})["runs"].append(
            os.path.join(folder, entry["folder"]))
    os.makedirs(os.path.join(out, name), exist_ok=True)
    written = []
    for key, point in sorted(points.items()):
        runs_of_point = [Run(f) for f in sorted(point["runs"])]
        commits = sorted({r.commit for r in runs_of_point})
        if len(commits) != 1:
            fail(f"{folder}/{key}: replicas made by different gpf builds ({', '.join(commits)})")
        if not allow_dirty and (commits[0] == "unknown" or commits[0].endswith("-dirty")):
            fail(f"{folder}/{key}: made by gpf {commits[0]}, which no commit describes; rebuild "
                 "from a clean checkout and rerun")
        def without_seed(run):
            scene = json.loads(json.dumps(run.summary["scene"]))
            scene.get("system", {}).pop("seed", None)
            scene["overrides"] = [o for o in scene.get("overrides", []) if not o.startswith("system.seed=")]
            return scene
        scene = without_seed(runs_of_point[0])
        for r in runs_of_point[1:]:
            if without_seed(r) != scene:
                fail(f"{r.folder}: its scene differs from {runs_of_point[0].folder} in more than "
                     "the seed, so the two are not replicas of one point")
        replicas = []
        for r in sorted(runs_of_point, key=lambda r: r.seed):
            values, errors, lower = replica_values(r)
            replicas.append({"seed": r.seed, "folder": os.path.relpath(r.folder, folder),
                             "values": values, "errors": errors, "errors_lower_bound": lower})
        result = {"schema": SCHEMA, "sweep": name, "point": key, "parameters": point["parameters"],
                  "commit": commits[0], "scene": scene, "replicas": replicas}
        path = os.path.join(out, name, ("point" if key == "." else key.replace("/", "_")) + ".json")
        tmp = path + ".partial"
        with open(tmp, "w") as f:
            json.dump(result, f, indent=None, separators=(",", ":"), sort_keys=True)
            f.write("\n")
        os.replace(tmp, path)
        written.append(path)
    return written


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", default="renders", help="folder holding the sweep folders")
    ap.add_argument("--out", default="docs/reproduction/results")
    ap.add_argument("--allow-dirty", action="store_true",
                    help="accept runs of a build no commit describes (for trials and tests only)")
    ap.add_argument("sweeps", nargs="+", help="sweep folder names under --runs")
    args = ap.parse_args()
    for name in args.sweeps:
        for path in extract_sweep(args.runs, name, args.out, args.allow_dirty):
            print(f"wrote {path}")


if __name__ == "__main__":
    main()
