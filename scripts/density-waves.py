#!/usr/bin/python3
"""The density-wave study: where travelling density waves and slugs appear in gpf's channel, and
docs/density-waves.md, the report, generated from the committed results.

  scripts/density-waves.py collect [--runs /tmp/waves-study] [--gpf build/gpf]
      reads the finished sweep points under RUNS (one folder per scenes/waves-*.toml sweep, as
      `gpf sweep SCENE -j 2 --out RUNS/<name>` leaves them), runs `gpf waves RUN.h5 --json` on
      each, adds the numbers this script measures on the stored field and trajectory (slug
      segments, hexatic order) and writes one compact file per sweep,
      docs/density-waves/results/<name>.json, with the commit of the gpf that made the runs.
  scripts/density-waves.py figures      draws docs/density-waves/*.png from the results
      (needs python3-matplotlib; the report and --check do not).
  scripts/density-waves.py report       writes docs/density-waves.md from the results files.
  scripts/density-waves.py report --check   re-derives the report from the results files and
      fails (exit 1) if docs/density-waves.md differs from it.

The criteria of the verdicts are the constants below, fixed before the runs and quoted in the
report. Uses Debian's python3-numpy and python3-h5py (collect only needs h5py).
"""
import argparse
import glob
import json
import math
import os
import subprocess
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = os.path.join(ROOT, "docs", "density-waves", "results")
REPORT = os.path.join(ROOT, "docs", "density-waves.md")
FIGURES = os.path.join(ROOT, "docs", "density-waves")

# ---------------------------------------------------------------------------------------------
# Criteria, fixed before the runs (quoted in the report's section of that name).
WAVE_S = 20.0        # travelling waves: S_max/S_noise above this ...
WAVE_PF = 0.5        # ... and the dominant mode's power_fraction above this
WEAK_S = 3.0         # S_max/S_noise above this but not a wave: "weak structure"
SLUG_NU = 0.6        # slug: columns of band 0 (whole width) with nu above this ...
SLUG_LEN = 5.0       # ... forming contiguous (periodic) segments at least this long (d) ...
SLUG_ROWS = 0.5      # ... in at least this share of the sampled rows: the point "has slugs"
AGREE_SIGMA = 3.0    # two speeds agree if they differ by at most this many combined errors
PLUG_NU = 0.75       # dense case: a crystalline segment of the centre band (bins 8-11) is ...
PLUG_SMOOTH = 3      # ... a run of the PLUG_SMOOTH-column running mean of nu above PLUG_NU ...
PLUG_LEN = 5.0       # ... at least PLUG_LEN long (d); a neck is a gap between two segments
PSI6_NEIGHBOURS = 6  # |psi_6| of a disk from its six nearest neighbours
PSI6_CRYSTAL = 0.7   # mean |psi_6| of the disks inside slugs above this: "crystalline"
PSI6_LIQUID = 0.5    # below this: "disordered"; between: "partially ordered"
SEED_RATIO = 2.0     # block errors adequate if the seed-to-seed std <= this x rms block error
CONTROL_FACTOR = 3.0  # a parameter is a control if changing it alone changes the class of a
                      # point or S_max/S_noise by at least this factor
LINEAR_R2 = 0.9      # "linear" growth of wave speed with mass flux: slope > 0 at AGREE_SIGMA
                     # standard errors and R^2 of the straight-line fit at least this
CENTRE_BAND = [8, 11]
UNSTEADY = 0.05  # descriptive: |wall/Nmg - 1| above this flags a run as not steady
SUMMARY = []  # one line per finding, filled by the sections of the report

SWEEPS = {
    "waves-en-nu010": "phase", "waves-en-nu020": "phase", "waves-en-nu040": "phase",
    "waves-beta-nu010": "phase", "waves-beta-nu020": "phase", "waves-beta-nu040": "phase",
    "waves-seeds-nu010": "seeds", "waves-seeds-nu020": "seeds", "waves-seeds-nu040": "seeds",
    "waves-length": "length", "waves-dense-long": "dense",
}
SCENES = ["density-waves", "slug-formation"]  # scenes/<name>.toml run into RUNS/scene-<name>
KEY_POINTS = [(0.1, 0.7), (0.2, 0.8), (0.4, 0.8)]  # (nu, e_n) at beta_w = 0.9 with three seeds


# ---------------------------------------------------------------------------------------------
# Measurements on the stored field and trajectory (collect).

def runs_of(mask):
    """Maximal runs of True in a periodic 1-d mask: (start, length) pairs; all True is one run
    of the whole length starting at 0."""
    n = len(mask)
    if mask.all():
        return [(0, n)]
    if not mask.any():
        return []
    shift = int(np.argmin(mask))  # a False column: no run crosses the rotated ends
    r = np.roll(mask, -shift).astype(np.int8)
    d = np.diff(np.concatenate([[0], r, [0]]))
    starts, ends = np.nonzero(d == 1)[0], np.nonzero(d == -1)[0]
    return [((int(s) + shift) % n, int(e - s)) for s, e in zip(starts, ends)]


def segment_stats(nu, dx, threshold, min_length, smooth=1):
    """Segments of each row of nu [rows][columns] above threshold, at least min_length long:
    share of rows holding one, their lengths, the mean nu inside them and the gaps between."""
    rows, cols = nu.shape
    if smooth > 1:
        k = np.ones(smooth) / smooth
        pad = smooth // 2
        ext = np.concatenate([nu[:, -pad:], nu, nu[:, :pad]], axis=1)
        nu = np.array([np.convolve(r, k, mode="valid") for r in ext])
    min_cols = int(math.ceil(min_length / dx - 1e-9))
    lengths, gaps, counts, inner_sum, inner_n, spanning = [], [], [], 0.0, 0, 0
    merged = []
    for r in range(rows):
        segs = [(s, l) for s, l in runs_of(nu[r] > threshold) if l >= min_cols]
        counts.append(len(segs))
        for s, l in segs:
            idx = (s + np.arange(l)) % cols
            inner_sum += float(nu[r, idx].sum())
            inner_n += l
            lengths.append(l * dx)
            if l == cols:
                spanning += 1
        if len(segs) >= 2:
            segs.sort()
            row_gaps = []
            for a, b in zip(segs, segs[1:] + [(segs[0][0] + cols, 0)]):
                row_gaps.append(((b[0] - (a[0] + a[1])) % cols) * dx)
            gaps += row_gaps
            # descriptive (not a criterion): segments joined across gaps shorter than min_length
            merged.append(_merged(segs, row_gaps, dx, min_length, cols))
        elif segs:
            merged.append([segs[0][1] * dx])
    counts = np.array(counts)
    lengths = np.array(lengths)
    out = {
        "threshold": threshold, "min_length": min_length, "smooth_columns": smooth,
        "row_fraction": float(np.mean(counts > 0)),
        "rows_two_or_more": float(np.mean(counts >= 2)),
        "segments_per_row": float(np.mean(counts)),
        "segments_per_row_with": float(np.mean(counts[counts > 0])) if (counts > 0).any() else 0.0,
        "inner_nu": inner_sum / inner_n if inner_n else None,
        "spanning_rows": spanning,
    }
    if len(lengths):
        out.update({"length_mean": float(lengths.mean()), "length_median": float(np.median(lengths)),
                    "length_p90": float(np.percentile(lengths, 90)), "length_max": float(lengths.max())})
    if gaps:
        g = np.array(gaps)
        out.update({"gap_mean": float(g.mean()), "gap_median": float(np.median(g))})
    if merged:
        m = np.concatenate([np.array(v) for v in merged])
        out.update({"merged_per_row": float(np.mean([len(v) for v in merged])),
                    "merged_length_mean": float(m.mean()), "merged_length_max": float(m.max())})
    return out


def _merged(segs, gaps, dx, bridge, cols):
    """Lengths (d) of the groups of consecutive segments (sorted, periodic) whose gaps are all
    shorter than bridge: each group from its first segment's start to its last one's end."""
    k = len(segs)
    cut = [i for i in range(k) if gaps[i] >= bridge]  # gap after segment i ends a group
    if not cut:
        return [cols * dx]
    out = []
    for a, b in zip(cut, cut[1:] + [cut[0] + k]):
        first, last = segs[(a + 1) % k], segs[b % k]
        out.append(((last[0] + last[1] - first[0]) % cols or cols) * dx)
    return out


def cap_area(u):
    """Area of a disk of diameter 1 centred at 0 lying at x <= u."""
    u = np.clip(u, -0.5, 0.5)
    return 0.25 * np.arccos(-u / 0.5) + u * np.sqrt(np.maximum(0.25 - u * u, 0.0))


def column_nu(x, L, cols, area_height):
    """Area fraction of the columns (cols of width dx = L / cols >= 1) from disk centres x, each
    disk's area split exactly between the columns it overlaps (at most three)."""
    dx = L / cols
    c = np.floor(x / dx).astype(int)
    left = c * dx
    acc = np.zeros(cols)
    for off in (-1, 0, 1):
        share = cap_area(left + (off + 1) * dx - x) - cap_area(left + off * dx - x)
        acc += np.bincount((c + off) % cols, share, cols)
    return acc / (dx * area_height)


def psi6(x, y, L):
    """|psi_6| of every disk from its six nearest neighbours (periodic in x)."""
    n = len(x)
    order = np.argsort(x)
    xs, ys = x[order], y[order]
    lo, hi = xs < 4, xs > L - 4
    ex = np.concatenate([xs[hi] - L, xs, xs[lo] + L])
    ey = np.concatenate([ys[hi], ys, ys[lo]])
    out = np.empty(n)
    a = np.searchsorted(ex, xs - 3.0)
    b = np.searchsorted(ex, xs + 3.0)
    for i in range(n):
        dxv = ex[a[i]:b[i]] - xs[i]
        dyv = ey[a[i]:b[i]] - ys[i]
        r2 = dxv * dxv + dyv * dyv
        r2[r2 < 1e-12] = np.inf  # the disk itself
        m = min(PSI6_NEIGHBOURS, len(r2) - 1)
        if m < 1:
            out[i] = 0.0
            continue
        nb = np.argpartition(r2, m - 1)[:m]
        theta = np.arctan2(dyv[nb], dxv[nb])
        out[i] = abs(np.mean(np.exp(6j * theta)))
    res = np.empty(n)
    res[order] = out
    return res


def trajectory_order(f, L, W, bins, t_start, slug=True, max_frames=8):
    """Hexatic order from the stored trajectory's frames during sampling: the mean |psi_6| of
    the disks inside slugs (band 0 segments as in segment_stats, from the frame's own disks) and
    outside, and of the centre band's disks."""
    part = f["particles/all"]
    pos = part["position/value"]
    times = part["position/time"][()] if "time" in part["position"] else None
    frames = [i for i in range(pos.shape[0]) if times is None or times[i] >= t_start - 1e-9]
    if len(frames) > max_frames:
        frames = [frames[int(round(k))] for k in np.linspace(0, len(frames) - 1, max_frames)]
    h = W / bins
    inside, outside, centre, nu_in = [], [], [], []
    widths = []
    for i in frames:
        p = pos[i]
        x = np.mod(p[:, 0], L)
        y = p[:, 1]
        q = psi6(x, y, L)
        # plug width (descriptive, added after the runs): crystalline disks (|psi_6| > 0.8) per
        # column of PLUG_COLUMN d, over the number density of a crystal at PLUG_CRYSTAL_NU
        wc = int(round(L / PLUG_COLUMN))
        cnt = np.bincount((np.floor(x / (L / wc)).astype(int)) % wc, (q > 0.8).astype(float), wc)
        widths.append(cnt / ((L / wc) * 4 * PLUG_CRYSTAL_NU / math.pi))
        cols = int(round(L))
        nu = column_nu(x, L, cols, W)
        mask = np.zeros(cols, bool)
        for s, l in runs_of(nu > SLUG_NU):
            if l * (L / cols) >= SLUG_LEN - 1e-9:
                mask[(s + np.arange(l)) % cols] = True
        col = np.floor(x / (L / cols)).astype(int) % cols
        ins = mask[col]
        inside.append(q[ins])
        outside.append(q[~ins])
        if ins.any():
            nu_in.append(float(nu[mask].mean()))
        b = np.clip(np.floor(y / h).astype(int), 0, bins - 1) + 1
        cen = (b >= CENTRE_BAND[0]) & (b <= CENTRE_BAND[1])
        centre.append(q[cen])
    cat = lambda v: np.concatenate(v) if v else np.array([])
    inside, outside, centre = cat(inside), cat(outside), cat(centre)
    stat = lambda v: {"mean": float(v.mean()), "disks": int(len(v))} if len(v) else None
    wid = plug_width_stats(np.array(widths), L / int(round(L / PLUG_COLUMN))) if widths else None
    return {"plug_width": wid, "frames": len(frames), "frame_times": [float(times[i]) for i in frames] if times is not None else None,
            "psi6_in_slugs": stat(inside), "psi6_outside": stat(outside),
            "psi6_centre_band": stat(centre),
            "slug_nu_from_frames": float(np.mean(nu_in)) if nu_in else None}


PLUG_COLUMN = 2.0       # d, columns of the plug width (descriptive, added after the runs)
PLUG_CRYSTAL_NU = 0.875  # area fraction of the plug's crystal (the centre band's, measured)


def plug_width_stats(w, dx):
    """w [frames][columns]: the plug's width (d) per column. Necks: columns narrower than half the
    median width; segments: runs between necks at least PLUG_LEN long."""
    med = float(np.median(w))
    if med <= 0:  # no crystalline plug (most columns hold no ordered disk)
        return None
    st = segment_stats(w / med, dx, 0.5, PLUG_LEN)
    return {"column": dx, "median_width": med, "width_p10": float(np.percentile(w, 10)),
            "width_p90": float(np.percentile(w, 90)), "neck_column_fraction": float(np.mean(w < 0.5 * med)),
            "segments": st}


def collect_point(folder, gpf):
    import h5py
    h5 = os.path.join(folder, "run.h5")
    with open(os.path.join(folder, "summary.json")) as fh:
        summary = json.load(fh)
    waves = json.loads(subprocess.run([gpf, "waves", h5, "--json"], check=True,
                                      capture_output=True, text=True).stdout)
    sc = summary["scene"]
    sysd, col = sc["system"], sc["collisions"]
    N, W, nu0 = sysd["particles"], sysd["width"], sysd["area_fraction"]
    L = math.pi * N / (4 * nu0 * W)
    bins = sc["stats"]["bins"]
    extra = []
    order = None
    with h5py.File(h5, "r") as f:
        wg = f["observables/waves"]
        nb = len([k for k in wg.keys() if k.startswith("band_")])
        for b in range(nb):
            g = wg[f"band_{b}"]
            an = g["analysis"]
            sval = lambda k: float(an[k][()]) if k in an else None
            nu = g["nu/value"][()]
            e = {
                "bins": [int(v) for v in g.attrs["bins"]],
                "rows": int(nu.shape[0]), "columns": int(nu.shape[1]),
                "dx": float(g.attrs["dx"]), "sample_every": float(g.attrs["sample_every"]),
                "frame_velocity": float(g.attrs["frame_velocity"]),
                "rows_dropped": int(g.attrs["rows_dropped"]),
                "mean_nu": sval("mean_nu"), "mean_count": sval("mean_count"),
                "mean_flow_err": sval("mean_flow_err"), "S_max_wavelength": sval("S_max_wavelength"),
                "omega_peak": sval("omega_peak"),
                "nu_p99": float(np.percentile(nu, 99)), "nu_max": float(nu.max()),
            }
            if b == 0:
                e["slugs"] = segment_stats(nu, e["dx"], SLUG_NU, SLUG_LEN)
                k, so = an["k"][()], an["S_over_noise"][()]
                ok = np.isfinite(so) & (2 * math.pi / k >= 5.0)
                top = np.argsort(-np.where(ok, so, -np.inf))[:5]
                e["top_modes"] = [[float(2 * math.pi / k[i]), float(so[i])] for i in top if ok[i]]
            if e["bins"] == CENTRE_BAND:
                e["plug_segments"] = segment_stats(nu, e["dx"], PLUG_NU, PLUG_LEN, PLUG_SMOOTH)
            extra.append(e)
        if "particles/all/position" in f:
            t_start = float(summary["time"]) - float(summary["sampling"]["time"]) \
                if "time" in summary.get("sampling", {}) else 0.0
            order = trajectory_order(f, L, W, bins, t_start)
    keep = ["collisions_per_particle", "time", "wall_seconds", "collisions_per_second",
            "momentum_balance", "energy_balance", "mean_flow_rate", "temperature"]
    return {
        "folder": os.path.basename(folder.rstrip("/")),
        "scene": {"particles": N, "width": W, "area_fraction": nu0, "length": L,
                  "e_n": col["e_n"], "e_w": col.get("e_w"), "beta_w": col["beta_w"],
                  "seed": sysd["seed"], "warmup": sc["run"]["warmup"], "sample": sc["run"]["sample"],
                  "bands": sc["waves"]["bands"]},
        "summary": {k: summary.get(k) for k in keep},
        "sampling_time": summary.get("sampling", {}).get("time"),
        "waves": waves["bands"],
        "extra": extra,
        "order": order,
    }


def cmd_collect(args):
    commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "HEAD"], capture_output=True,
                            text=True).stdout.strip()
    # the last commit that changed what gpf is built from (the runs' binary)
    source = subprocess.run(["git", "-C", ROOT, "log", "-1", "--format=%H", "--", "src", "CMakeLists.txt",
                             "shaders"], capture_output=True, text=True).stdout.strip()
    os.makedirs(RESULTS, exist_ok=True)
    for name in list(SWEEPS) + ["scene-" + n for n in SCENES]:
        points = []
        if name.startswith("scene-"):  # a plain `gpf run scenes/<name>.toml --out RUNS/scene-<name>`
            if not os.path.exists(os.path.join(args.runs, name, "summary.json")):
                print(f"{name}: not run", file=sys.stderr)
                continue
            rec = collect_point(os.path.join(args.runs, name), args.gpf)
            rec["parameters"] = {}
            points.append(rec)
        else:
            idx = os.path.join(args.runs, name, "index.json")
            if not os.path.exists(idx):
                print(f"{name}: not run", file=sys.stderr)
                continue
            with open(idx) as fh:
                index = json.load(fh)
            for p in index["points"]:
                if p.get("status") != "finished":
                    continue
                rec = collect_point(os.path.join(args.runs, name, p["folder"]), args.gpf)
                rec["parameters"] = p["parameters"]
                points.append(rec)
        cpu = None
        # "user sys wall" of each invocation of the sweep: the lines that
        # `/usr/bin/time -f "%U %S %e" gpf sweep ... >> RUNS/<name>.log 2>&1` appends (a sweep
        # extended later runs only its new points)
        tfile = os.path.join(args.runs, name + ".log")
        if os.path.exists(tfile):
            for line in open(tfile).read().splitlines():
                f3 = line.split()
                try:
                    t = [float(v) for v in f3]
                except ValueError:
                    continue
                if len(t) == 3:
                    cpu = round((cpu or 0) + t[0] + t[1], 1)
        out = {"sweep": name, "scene_file": f"scenes/{name.replace('scene-', '', 1)}.toml", "gpf_commit": commit,
               "gpf_source_commit": source,
               "cpu_seconds": cpu, "points": points}
        with open(os.path.join(RESULTS, name + ".json"), "w") as fh:
            json.dump(out, fh, indent=1, sort_keys=False)
            fh.write("\n")
        print(f"{name}: {len(points)} points", file=sys.stderr)


# ---------------------------------------------------------------------------------------------
# Derived quantities and verdicts (report, figures).

class P:
    """One point of the results."""

    def __init__(self, sweep, rec):
        self.sweep, self.rec = sweep, rec
        s = rec["scene"]
        self.N, self.nu, self.L = s["particles"], s["area_fraction"], s["length"]
        self.e_n, self.beta_w, self.seed = s["e_n"], s["beta_w"], s["seed"]
        self.w = rec["waves"][0]
        self.x = rec["extra"][0]
        self.centre = next((w for w in rec["waves"] if w["bins"] == CENTRE_BAND), None)
        self.xc = next((x for x in rec["extra"] if x["bins"] == CENTRE_BAND), None)

    def get(self, k):
        w = self.w
        # gpf waves --json gives {"value", "err", "unit", "counts"} per number, and the waves'
        # phase_speed only where it classes the band travelling waves; this study's criteria use
        # the dominant mode's drift (mode_phase_speed) whatever gpf's class.
        if k.startswith("phase_speed") and "mode_phase_speed" in w:
            k = "mode_" + k
        v = w.get(k)
        if v is None and k.endswith("_err") and isinstance(w.get(k[:-4]), dict):
            v = w[k[:-4]].get("err")
        elif isinstance(v, dict):
            v = v.get("value")
        return float("nan") if v is None else float(v)

    @property
    def S(self):
        return self.get("S_max_over_noise")

    @property
    def cls(self):
        S, pf = self.S, self.get("power_fraction")
        if S > WAVE_S and pf > WAVE_PF:
            return "waves"
        if S > WAVE_S:
            return "structure"
        if S > WEAK_S:
            return "weak"
        return "none"

    @property
    def slugs(self):
        return self.x["slugs"]["row_fraction"] >= SLUG_ROWS

    @property
    def mode_n(self):
        lam = self.get("wavelength")
        return int(round(self.L / lam)) if np.isfinite(lam) and lam > 0 else None

    @property
    def U_err(self):
        v = self.x.get("mean_flow_err")
        return float("nan") if v is None else float(v)

    def agree(self, a, ea, b, eb):
        return abs(a - b) <= AGREE_SIGMA * math.hypot(ea, eb)

    @property
    def agree_kin(self):
        return self.agree(self.get("phase_speed"), self.get("phase_speed_err"),
                          self.get("kinematic_speed"), self.get("kinematic_speed_err"))

    @property
    def agree_flow(self):
        return self.agree(self.get("phase_speed"), self.get("phase_speed_err"),
                          self.get("mean_flow"), self.U_err)

    @property
    def Q(self):
        return self.x["mean_nu"] * self.get("mean_flow")


# Records collected from summary.json before its schema version 2 name these quantities
# differently: wall_momentum_ratio is momentum_balance, mean_velocity_x is mean_flow_rate, and
# energy_balance_ratio is the inverse of energy_balance.
def normalise_summary(sm):
    if "momentum_balance" not in sm and "wall_momentum_ratio" in sm:
        sm["momentum_balance"] = sm.pop("wall_momentum_ratio")
    if "mean_flow_rate" not in sm and "mean_velocity_x" in sm:
        sm["mean_flow_rate"] = sm.pop("mean_velocity_x")
    if "energy_balance" not in sm and "energy_balance_ratio" in sm:
        r = sm.pop("energy_balance_ratio")
        sm["energy_balance"] = 1 / r if r else None
    return sm


def load_results():
    pts = []
    meta = {}
    for fn in sorted(glob.glob(os.path.join(RESULTS, "*.json"))):
        with open(fn) as fh:
            r = json.load(fh)
        meta[r["sweep"]] = r
        for rec in r["points"]:
            normalise_summary(rec["summary"])
            pts.append(P(r["sweep"], rec))
    return pts, meta


def fmt_pm(v, e, digits=1):
    if v is None or not np.isfinite(v):
        return "n/a"
    if e is None or not np.isfinite(e) or e <= 0:
        return f"{v:.{digits}f}"
    digits = max(0, min(6, 1 - int(math.floor(math.log10(e)))))
    return f"{v:.{digits}f} ± {e:.{digits}f}"


def g3(v):
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "n/a"
    return f"{v:.3g}"


def linfit(x, y):
    """Least-squares y = a + b x: a, b, standard error of b, R^2."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    n = len(x)
    A = np.vstack([np.ones(n), x]).T
    coef, res, _, _ = np.linalg.lstsq(A, y, rcond=None)
    yhat = A @ coef
    ss_res = float(np.sum((y - yhat) ** 2))
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    sb = math.sqrt(ss_res / (n - 2) / np.sum((x - x.mean()) ** 2)) if n > 2 else float("nan")
    return float(coef[0]), float(coef[1]), sb, (1 - ss_res / ss_tot) if ss_tot > 0 else float("nan")


CRITERIA_MD = f"""## Criteria, fixed before the runs

These were written into this report and into `scripts/density-waves.py` (its constants) before
any of the study's runs was made; the verdicts below apply them mechanically.

- **Travelling waves.** A point has travelling density waves if, in band 0 (the whole width),
  S_max/S_noise > {WAVE_S:g} **and** the dominant mode's power_fraction > {WAVE_PF:g} (one coherent
  wave carries most of that mode's power). S_max/S_noise > {WAVE_S:g} with power_fraction <= {WAVE_PF:g}
  is **structure** (strong clustering that is not one steadily travelling wave);
  {WEAK_S:g} < S_max/S_noise <= {WAVE_S:g} is **weak**; S_max/S_noise <= {WEAK_S:g} is **none**.
- **Slugs.** A slug is a run of adjacent columns of band 0 (periodic in x) whose width-averaged
  area fraction exceeds {SLUG_NU:g}, at least {SLUG_LEN:g} d long, in one sampled row of the field.
  A point **has slugs** if at least {SLUG_ROWS:.0%} of the sampled rows hold one. The slugs' inner area
  fraction is the mean nu of the columns inside them, their length the run's length; both are
  pooled over all rows.
- **Speeds.** The phase speed c **agrees** with the kinematic speed c_kin = dj/dnu (or with the
  mean flow U) if |c - c_kin| <= {AGREE_SIGMA:g} sqrt(err_c^2 + err_kin^2) (likewise with U and its
  block error); otherwise it differs, and the report gives the difference and its sign.
- **Wavelength selection.** n = L / wavelength of the dominant mode (an integer; n = 1 is the
  longest mode the periodic box allows). The longest mode **wins** at a point if n = 1; the
  verdict for the study is "the longest mode wins" if n = 1 at every point with waves. The
  growth of S_max/S_noise with L is the slope p of log S_max/S_noise against log L over the
  points with waves (least squares); "grows" if p > 0 by {AGREE_SIGMA:g} standard errors.
- **Errors.** The block errors (8 blocks in time) are **adequate** if, at each key point
  (three seeds), the seed-to-seed standard deviation of a quantity is at most {SEED_RATIO:g} times the
  root-mean-square of its quoted block errors; otherwise they underestimate the scatter.
- **Hexatic order.** |psi_6| of a disk = |(1/6) sum over its {PSI6_NEIGHBOURS} nearest neighbours of
  exp(6 i theta)|, theta the bond angle. Slugs are **crystalline** if the mean |psi_6| of the disks
  inside them is above {PSI6_CRYSTAL:g}, **disordered** below {PSI6_LIQUID:g}, **partially ordered**
  between.
- **Dense long channel.** A crystalline segment is a run of the {PLUG_SMOOTH}-column running mean of
  the centre band's area fraction (bins {CENTRE_BAND[0]}-{CENTRE_BAND[1]}) above {PLUG_NU:g}, at least
  {PLUG_LEN:g} d long, in one sampled row; a neck is the gap between two segments. The plug "breaks
  into segments" if most rows (>= {SLUG_ROWS:.0%}) hold two or more segments.
- **Literature.** Raafat, Hulin & Herrmann's "wave speed grows linearly with the mass flow" is
  reproduced if, over the points with waves, the straight-line fit of c against the mass flux
  Q = nu_bar U (per unit width, m = d = 1) has a slope > 0 by {AGREE_SIGMA:g} standard errors and
  R^2 >= {LINEAR_R2:g}. Peng & Herrmann's controls: dissipation (e_n), mean density (nu) and wall
  roughness (beta_w) each **is a control** if changing it alone (the others fixed, seed 1,
  L = 760 d) changes the class of a point or S_max/S_noise by a factor of at least
  {CONTROL_FACTOR:g}.
"""

DEFINITIONS_MD = """# Density waves and slugs in the channel

A study of where gpf's gravity-driven channel flow of inelastic disks (W = 31 d, periodic along
x, walls with normal restitution e_w = e_n and tangential restitution beta_w; units d = m = g = 1,
speeds in sqrt(g d)) forms travelling density waves and slugs: in area fraction nu, restitution
e_n and wall roughness beta_w, in channel length L, and in the paper's dense case in a long
channel. **This file is generated** by `scripts/density-waves.py report` from the committed
results in [density-waves/results/](density-waves/results/) (one JSON file per sweep, with the
commit of gpf that made the runs); `scripts/density-waves.py report --check` fails if the two
disagree. How to rerun: [at the end](#reproducing).

> **Read with care.** This survey's verdicts rest on criteria a referee does not accept: its
> coherence test (`power_fraction`) cannot fail at the block lengths it used, most points have
> one seed, and 11 of its 48 runs end unsteady, yet enter the findings. gpf gives each band a
> verdict that can fail (docs/model.md#density-waves) and samples wave runs for a number of
> transits of the pattern (`waves.transits`); the study that uses both, with replicas and
> steadiness by the balances and the pattern, is [density-wave-study.md](density-wave-study.md).
> This page is kept for its phase diagram and length scan, which that study has not redone.

## The field and how it is sampled
<a id="sampling"></a>

With `[waves] enabled = true` (scene keys: [scenes.md](scenes.md#waves)) `gpf run` samples,
from the start of the sampling phase, two fields along the channel in columns of width
dx = L / round(L / column_width) (1 d here):

- **nu(x, t)**, the area fraction of a band of bins in each column: the area of the band's disks
  that lies in the column divided by the column's area dx x (band height). Every disk's area
  pi/4 is split exactly between the columns it overlaps (circle segments), so no disk is counted
  twice or dropped. A disk belongs to a band by the bin of its centre (18 bins of W/18 = 1.72 d).
  Band 0 is the whole width; further bands are listed in `bands` (here the centre band, bins
  8-11, 6.9 d wide).
- **j(x, t)**, the flux: the same area shares weighted by each disk's lab-frame velocity c_x,
  over the same area, so that j / nu is the area-weighted mean velocity in the column.

The columns are not fixed in the lab: they move at the velocity V = mean c_x of all disks at the
start of sampling (`frame = "mean_flow"`), so that the fast mean flow does not sweep the pattern
through many columns between samples. The interval between samples is chosen then, once
(`every = "auto"`): for every band, its disks' mean c_x U_b and standard deviation sigma_b give
the time dx / (|U_b - V| + sigma_b) in which a pattern carried by them crosses one column in the
moving frame; the interval is the shortest of these over the bands. So no band moves more than
one column between two samples and no wavenumber up to the columns' resolution aliases. The
field is analysed at the end of the run (`gpf waves RUN.h5 --json` repeats the analysis); speeds
are converted back to the lab frame.

## What each number means

The field's rows (one per sample) are cut into 8 consecutive blocks of equal length (a remainder
at the end is dropped); errors ("±") are the standard deviation of the 8 block values divided by
sqrt(8). In each row the column counts c = nu dx (band height) / (pi/4) (disks per column) have
their row mean removed; a_k(t) is their Fourier sum over x at wavenumber k = 2 pi n / L, n = 1,
2, ..., i.e. wavelengths L, L/2, L/3, ...

- **S_max/S_noise.** S(k) = <|a_k|^2> / <N> (time mean, <N> the mean number of disks in the
  band) is the static structure factor of the columns. S_noise(k) is what S(k) would be if the
  disks were placed independently and uniformly (it is 1 at long wavelengths and falls at short
  ones because a disk is spread over its columns). S_max/S_noise is the largest ratio over the
  wavelengths of at least 5 d: how many times the strongest long-wave density fluctuation exceeds
  Poisson noise. A uniform hard-disk fluid gives less than 1 (excluded volume suppresses
  long-wave fluctuations); clusters and waves give much more.
- **wavelength.** Of the dominant mode: among the wavelengths of at least 5 d, the one with the
  largest power summed over all frequencies (in practice the one with the largest S).
  **n = L / wavelength** says which harmonic of the box it is (n = 1: the longest the box allows).
- **phase_speed** (c). In each block the phase of a_k(t) of the dominant mode, unwrapped, is
  fitted by a straight line in time; minus its slope over k is the mode's speed in the moving
  frame, plus V in the lab. c is the mean over the blocks.
- **power_fraction.** The space-time spectrum P(k, omega) is the block mean of the squared
  Hann-windowed Fourier transform in time of a_k(t). power_fraction is the share of the dominant
  mode's power in its highest frequency bin and the two next to it: 1 for a wave of constant
  shape and speed, about 3 / (rows per block) for noise spread over all frequencies. It cannot
  tell coherent waves from anything else in these runs: a block lasts 1.5-3.3 time units, so a
  frequency bin is 1.9-4.3 wide, far wider than the dominant mode's frequency in the moving frame
  (0.11-0.25); the whole of that mode's power then sits in the central bins whatever it does.
- **coherence** (gpf's own verdict, [model.md](model.md#density-waves)). The smallest, over lags
  up to one block, of the amplitude-weighted mean of e^{i (phi(t + tau) - phi(t))} of the dominant
  mode: 1 for a pattern that moves at a steady speed, near 0 for noise, clusters that form at new
  places and standing waves. With it `gpf waves` classes each band none / weak / structure /
  travelling waves, says whether it has slugs, what the slugs are (core velocity and shock speed
  against c) and how fast each mode grows; the criteria of this study below are the script's.
- **mean_flow** (U). sum j / sum nu over the whole field: the area-weighted mean lab-frame
  velocity of the band's disks (for band 0, the mean c_x of all disks).
- **kinematic_speed** (c_kin). nu and j are averaged over windows of 5 columns (5 d) at every
  row; all (window, row) pairs are fitted by j = a + b (nu - nu_bar) + c (nu - nu_bar)^2, nu_bar the
  mean nu. c_kin = b = dj/dnu at nu_bar: the speed of a small density perturbation if the local
  flux were a function of the local density alone (Lighthill-Whitham kinematic waves; Lee &
  Leibig 1994). It exceeds U where denser regions flow faster, falls below U where they are
  held back.
- Numbers the script adds, from the stored field: **Q = nu_bar U** the mass flux per unit width
  (disk area per unit time and width, m = d = 1: mass flow / (W rho_disk)); the **slug** statistics (row
  share, inner area fraction, lengths) and the **segments** of the dense case as the criteria
  below define them; **nu_p99**, the 99th percentile of band 0's column area fraction over the
  field (how dense the densest columns get); and, from a stored trajectory, the hexatic order
  |psi_6|.

"""


def section_runs(pts, meta):
    lines = ["## What was run", ""]
    if not pts:
        return lines + ["No results yet.", ""]
    commits = sorted({m.get("gpf_source_commit") or m["gpf_commit"] for m in meta.values()})
    total = sum(p.rec["summary"]["wall_seconds"] or 0 for p in pts)
    cpu = sum(m.get("cpu_seconds") or 0 for m in meta.values())
    lines += [
        f"{len(pts)} runs: {sum(1 for m in meta if not m.startswith('scene-'))} sweeps "
        f"(`scenes/waves-*.toml`, `gpf sweep -j 2`) and the two movie scenes (`gpf run`), each "
        f"a warm-up plus sampling in collisions per particle as in its scene, all with `nice -n 10`; "
        f"{cpu / 60:.1f} minutes of CPU in all (user + system time of the sweeps, their "
        f"analysis included; summed `wall_seconds` of the runs: {total / 60:.1f} minutes, on a machine "
        f"shared with other work). gpf built from commit(s) "
        + ", ".join(f"`{c[:12]}`" for c in commits) + ".", "",
        "| sweep | points | N | nu | L (d) | e_n | beta_w | seeds | warm-up + sample | CPU (s) |",
        "|---|---|---|---|---|---|---|---|---|---|"]
    for name in list(SWEEPS) + ["scene-" + n for n in SCENES]:
        ps = [p for p in pts if p.sweep == name]
        if not ps:
            continue
        u = lambda f: ", ".join(f"{v:g}" if isinstance(v, float) else str(v)
                                for v in sorted({f(p) for p in ps}))
        ws = ps[0].rec["scene"]
        lines.append(f"| {name} | {len(ps)} | {u(lambda p: p.N)} | {u(lambda p: p.nu)} | "
                     f"{u(lambda p: round(p.L))} | {u(lambda p: p.e_n)} | {u(lambda p: p.beta_w)} | "
                     f"{u(lambda p: p.seed)} | {ws['warmup']:g} + {ws['sample']:g} | "
                     f"{g3(meta[name].get('cpu_seconds'))} |")
    steady = [p.rec["summary"]["momentum_balance"] for p in pts
              if p.rec["summary"]["momentum_balance"] is not None]
    unsteady = [p for p in pts if abs(p.rec["summary"]["momentum_balance"] - 1) > UNSTEADY]
    lines += ["", f"Steady state: the walls' x-momentum over N m g (1 when steady; the tables' `wall/Nmg`) lies "
              f"between {min(steady):.3f} and {max(steady):.3f} over the runs. Off by more than "
              f"{UNSTEADY:.0%} (still accelerating below 1, slowing down above) at {len(unsteady)} runs: "
              + "; ".join(f"{p.sweep} (nu {g3(p.nu)}, e_n {g3(p.e_n)}, beta_w {g3(p.beta_w)}, N {p.N}, seed {p.seed}) "
                          f"{p.rec['summary']['momentum_balance']:.3f}" for p in unsteady) + ".", ""]
    if unsteady:
        by = {}
        for p in unsteady:
            by.setdefault(p.sweep, []).append(f"{p.rec['summary']['momentum_balance']:.2f}")
        SUMMARY.append(f"Not steady by the end of the run (|wall/Nmg - 1| > {UNSTEADY:g}): {len(unsteady)} of "
                       f"{len(pts)} runs (wall/Nmg): " + "; ".join(f"{k} {', '.join(v)}" for k, v in by.items())
                       + ". Their numbers describe a flow still changing.")
    return lines


def phase_points(pts):
    return [p for p in pts if p.sweep.startswith(("waves-en-", "waves-beta-"))]


def point_row(p, extra_cols=()):
    w = p.w
    cells = [g3(p.nu), g3(p.e_n), g3(p.beta_w), p.cls + (" + slugs" if p.slugs else ""),
             f"{p.S:.3g}", g3(p.get("power_fraction")),
             f"{p.mode_n}" if p.mode_n else "n/a",
             fmt_pm(p.get("phase_speed"), p.get("phase_speed_err")),
             fmt_pm(p.get("mean_flow"), p.U_err),
             fmt_pm(p.get("kinematic_speed"), p.get("kinematic_speed_err")),
             f"{p.x['slugs']['row_fraction']:.2f}", g3(p.x["nu_p99"]),
             f"{p.rec['summary']['momentum_balance']:.3f}"]
    return "| " + " | ".join(cells) + " |"


POINT_HEAD = ("| nu | e_n | beta_w | class | S_max/S_noise | power_fraction | n | c | U | c_kin | "
              "slug rows | nu_p99 | wall/Nmg |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|")


def section_phase(pts):
    lines = ["## 1. Where waves and slugs appear (W = 31 d, L = 760 d)", ""]
    ph = phase_points(pts)
    if not ph:
        return lines + ["No results yet.", ""]
    ens = sorted({p.e_n for p in ph})
    nus = sorted({p.nu for p in ph})
    lines += ["Class of each point at beta_w = 0.9 (criteria above; `+ slugs` where the point has "
              "slugs), with S_max/S_noise:", "",
              "| nu \\ e_n | " + " | ".join(g3(e) for e in ens) + " |",
              "|---|" + "---|" * len(ens)]
    for nu in nus:
        cells = []
        for e in ens:
            q = [p for p in ph if p.nu == nu and p.e_n == e and p.beta_w == 0.9]
            cells.append(f"{q[0].cls}{' + slugs' if q[0].slugs else ''} ({q[0].S:.3g})" if q else "")
        lines.append(f"| {g3(nu)} | " + " | ".join(cells) + " |")
    lines += ["", "![Phase diagram](density-waves/phase-diagram.png)", "",
              "All points (c phase speed, U mean flow, c_kin kinematic speed, in sqrt(g d); n = "
              "L / wavelength; slug rows = share of rows with a slug):", "", POINT_HEAD]
    for p in sorted(ph, key=lambda p: (p.beta_w, p.nu, p.e_n)):
        lines.append(point_row(p))
    for nu in nus:
        row = sorted([p for p in ph if p.nu == nu and p.beta_w == 0.9 and p.seed == 1], key=lambda p: p.e_n)
        SUMMARY.append(f"beta_w = 0.9, nu = {g3(nu)}: " + "; ".join(
            f"e_n {g3(p.e_n)} {p.cls}{' + slugs' if p.slugs else ''} ({p.S:.3g})" for p in row)
            + " (class, S_max/S_noise).")
    for bw in sorted({p.beta_w for p in ph} - {0.9}):
        row = sorted([p for p in ph if p.beta_w == bw and p.seed == 1], key=lambda p: (p.nu, p.e_n))
        SUMMARY.append(f"beta_w = {g3(bw)}: " + "; ".join(
            f"(nu {g3(p.nu)}, e_n {g3(p.e_n)}) {p.cls}{' + slugs' if p.slugs else ''} ({p.S:.3g})"
            for p in row) + ".")
    waves = [p for p in ph if p.cls == "waves"]
    slugs = [p for p in ph if p.slugs]
    lines += ["", f"**Waves** at {len(waves)} of {len(ph)} points; **slugs** at {len(slugs)}"
              + (": " + ", ".join(f"(nu {g3(p.nu)}, e_n {g3(p.e_n)}, beta_w {g3(p.beta_w)})"
                                  for p in slugs) if slugs else "") + ".", ""]
    return lines


def section_seeds(pts):
    lines = ["## Errors: three seeds against the block errors", ""]
    groups = []
    for nu, e in KEY_POINTS:
        g = [p for p in pts if p.nu == nu and p.e_n == e and p.beta_w == 0.9 and abs(p.L - 760) < 1
             and p.sweep.startswith(("waves-en-", "waves-seeds-"))]
        if len(g) >= 2:
            groups.append((f"nu {g3(nu)}, e_n {g3(e)}", g))
    dense = [p for p in pts if p.sweep == "waves-dense-long"]
    if len(dense) >= 2:
        groups.append(("dense, nu 0.56, L 407 d", dense))
    if not groups:
        return lines + ["No results yet.", ""]
    lines += ["Per key point: the mean over seeds ± its standard error (std / sqrt(seeds)), the "
              "seed-to-seed std, the rms of the quoted block errors and their ratio.", "",
              "| point | seeds | quantity | mean ± s.e. | seed std | rms block error | ratio | "
              "block errors |", "|---|---|---|---|---|---|---|---|"]
    verdicts = []
    for label, g in groups:
        for q, qe in [("phase_speed", "phase_speed_err"), ("kinematic_speed", "kinematic_speed_err"),
                      ("mean_flow", None), ("S_max_over_noise", None), ("power_fraction", None)]:
            v = np.array([p.get(q) for p in g])
            if not np.all(np.isfinite(v)):
                continue
            sd = float(np.std(v, ddof=1))
            if qe:
                eb = float(np.sqrt(np.mean([p.get(qe) ** 2 for p in g])))
            elif q == "mean_flow":
                eb = float(np.sqrt(np.mean([p.U_err ** 2 for p in g])))
            else:
                eb = float("nan")
            ratio = sd / eb if np.isfinite(eb) and eb > 0 else float("nan")
            ok = "n/a (no block error)" if not np.isfinite(ratio) else \
                ("adequate" if ratio <= SEED_RATIO else "**underestimate**")
            if np.isfinite(ratio):
                verdicts.append((label, q, ratio <= SEED_RATIO))
            lines.append(f"| {label} | {len(g)} | {q} | {fmt_pm(float(v.mean()), sd / math.sqrt(len(g)))} | "
                         f"{sd:.3g} | {g3(eb)} | {g3(ratio)} | {ok} |")
    bad = [f"{q} at {l}" for l, q, ok in verdicts if not ok]
    SUMMARY.append(f"Seeds: block errors adequate for {sum(ok for _, _, ok in verdicts)} of "
                   f"{len(verdicts)} (point, quantity) pairs" + (
                       "; they underestimate the seed scatter of " + "; ".join(bad) if bad else "") + ".")
    lines += ["", "Verdict: the block errors are " + (
        "adequate at every key point." if not bad else
        "adequate except for " + "; ".join(bad) + " (there the seed scatter is larger than the "
        "quoted errors: quote the seed scatter).") + " S_max/S_noise and power_fraction carry no "
              "block error; their seed scatter is the error to quote.", ""]
    return lines


def section_length(pts):
    lines = ["## 2. Channel length: wavelength selection and growth of S", ""]
    lp = [p for p in pts if (p.sweep == "waves-length" or
                             (p.sweep == "waves-en-nu020" and p.e_n == 0.8)) and p.seed == 1]
    if not lp:
        return lines + ["No results yet.", ""]
    lp.sort(key=lambda p: p.L)
    lines += ["nu = 0.2, e_n = 0.8, beta_w = 0.9, W = 31 d, seed 1; L/W from 1.3 to 200 (the L = 760 d "
              "point is that of the phase diagram).", "",
              "| N | L (d) | L/W | class | S_max/S_noise | n | next strongest wavelengths (d): S/S_noise | "
              "power_fraction | c | U | c_kin | slug rows | rows |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for p in lp:
        lines.append(f"| {p.N} | {p.L:.0f} | {p.L / 31:.1f} | {p.cls}{' + slugs' if p.slugs else ''} | "
                     f"{p.S:.3g} | {p.mode_n} | "
                     + ", ".join(f"{w:.0f}: {v:.3g}" for w, v in p.x.get("top_modes", [])[1:4]) + " | "
                     f"{g3(p.get('power_fraction'))} | "
                     f"{fmt_pm(p.get('phase_speed'), p.get('phase_speed_err'))} | "
                     f"{fmt_pm(p.get('mean_flow'), p.U_err)} | "
                     f"{fmt_pm(p.get('kinematic_speed'), p.get('kinematic_speed_err'))} | "
                     f"{p.x['slugs']['row_fraction']:.2f} | {p.x['rows']} |")
    wv = [p for p in lp if p.cls == "waves"]
    if wv:
        ns = [p.mode_n for p in wv]
        longest = all(n == 1 for n in ns)
        sp_ = [(p.L, p.L / p.xc["plug_segments"]["segments_per_row"]) for p in wv
               if p.xc and p.xc["plug_segments"]["segments_per_row"] >= 1]
        if sp_:
            lines += ["", "Slug cores (section 4; lengths with at least one core per row): L / (cores per row) = " + ", ".join(
                f"{d:.0f} d (L {L:.0f} d)" for L, d in sp_) + "."]
            SUMMARY.append("Slug spacing L / (cores per row): " + ", ".join(f"{d:.0f} d at L {L:.0f} d" for L, d in sp_)
                           + ".")
        SUMMARY.append("Length (nu 0.2, e_n 0.8): dominant mode n = " + ", ".join(
            f"{p.mode_n} (L {p.L:.0f} d, wavelength {p.get('wavelength'):.0f} d)" for p in wv) + ".")
        lines += ["", "**Wavelength selection:** " + (
            "the longest mode wins: n = 1 at every length with waves." if longest else
            "the longest mode does **not** always win: n = " + ", ".join(
                f"{p.mode_n} at L = {p.L:.0f} d" for p in wv) + ".")]
        if len(wv) >= 3:
            a, b, sb, r2 = linfit(np.log([p.L for p in wv]), np.log([p.S for p in wv]))
            grows = b > AGREE_SIGMA * sb
            SUMMARY.append(f"S_max/S_noise ~ L^p, p = {fmt_pm(b, sb)} over {len(wv)} lengths with waves"
                           f" (from {min(p.S for p in wv):.3g} at L {min(p.L for p in wv):.0f} d to "
                           f"{max(p.S for p in wv):.3g}); the shortest channel (L {lp[0].L:.0f} d) is "
                           f"{lp[0].cls} ({lp[0].S:.3g}).")
            lines += ["", f"**Growth of S_max/S_noise with L** over the {len(wv)} lengths with waves: "
                      f"S_max/S_noise ~ L^p with p = {fmt_pm(b, sb)} (R^2 = {r2:.2f}): "
                      + ("grows." if grows else "no significant growth.")]
    lines += ["", "![S against L](density-waves/length.png)", ""]
    return lines


def section_speeds(pts):
    lines = ["## 3. Phase speed, mean flow and kinematic speed", ""]
    wv = [p for p in pts if p.cls == "waves" and p.seed == 1 and p.sweep.startswith("waves-")
          and p.sweep != "waves-dense-long"]
    if not wv:
        return lines + ["No results yet.", ""]
    nk = sum(p.agree_kin for p in wv)
    nf = sum(p.agree_flow for p in wv)
    above_kin = sum(p.get("phase_speed") > p.get("kinematic_speed") for p in wv)
    above_flow = sum(p.get("phase_speed") > p.get("mean_flow") for p in wv)
    rk = np.array([p.get("phase_speed") / p.get("kinematic_speed") for p in wv])
    rf = np.array([p.get("phase_speed") / p.get("mean_flow") for p in wv])
    SUMMARY.append(f"Speeds ({len(wv)} points with waves): c > U at {above_flow}, c/U {rf.min():.3f}-{rf.max():.3f} "
                   f"(median {np.median(rf):.3f}), agrees with U at {nf}; c > c_kin at {above_kin}, c/c_kin "
                   f"{rk.min():.3f}-{rk.max():.3f} (median {np.median(rk):.3f}), agrees with c_kin at {nk}.")
    lines += [f"Over the {len(wv)} seed-1 points with travelling waves (phase diagram and lengths):", "",
              f"- c agrees with c_kin (within {AGREE_SIGMA:g} combined errors) at **{nk} of {len(wv)}**; "
              f"c > c_kin at {above_kin}; c / c_kin from {rk.min():.3f} to {rk.max():.3f} "
              f"(median {np.median(rk):.3f}).",
              f"- c agrees with U at **{nf} of {len(wv)}**; c > U at {above_flow}; c / U from "
              f"{rf.min():.3f} to {rf.max():.3f} (median {np.median(rf):.3f}).", "",
              "| nu | e_n | beta_w | L (d) | c | U | c_kin | (c - c_kin) / err | c vs c_kin | "
              "(c - U) / err | c vs U |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for p in sorted(wv, key=lambda p: (p.L, p.beta_w, p.nu, p.e_n)):
        c, ec = p.get("phase_speed"), p.get("phase_speed_err")
        k, ek = p.get("kinematic_speed"), p.get("kinematic_speed_err")
        U, eU = p.get("mean_flow"), p.U_err
        lines.append(f"| {g3(p.nu)} | {g3(p.e_n)} | {g3(p.beta_w)} | {p.L:.0f} | {fmt_pm(c, ec)} | "
                     f"{fmt_pm(U, eU)} | {fmt_pm(k, ek)} | {(c - k) / math.hypot(ec, ek):+.1f} | "
                     f"{'agrees' if p.agree_kin else 'differs'} | {(c - U) / math.hypot(ec, eU):+.1f} | "
                     f"{'agrees' if p.agree_flow else 'differs'} |")
    lines += ["", "![Phase speed against mean flow and kinematic speed](density-waves/speeds.png)", ""]
    return lines


def core_cells(p):
    c = (p.xc or {}).get("plug_segments")
    if not c:
        return "n/a | n/a | n/a | n/a"
    return (f"{c['segments_per_row']:.2f} | {g3(c['inner_nu'])} | {g3(c.get('length_mean'))} | "
            f"{g3(c.get('length_max'))}")


def section_slugs(pts):
    lines = ["## 4. The slugs: inner area fraction, order, length", ""]
    sp = [p for p in pts if p.slugs and p.seed == 1 and p.sweep.startswith("waves-")
          and p.sweep != "waves-dense-long"]
    op = [p for p in pts if p.rec.get("order") and p.sweep != "waves-dense-long"]
    if not sp and not op:
        return lines + ["No slugs found yet.", ""]
    if sp:
        lines += ["Seed-1 points with slugs (band 0, nu > 0.6 over >= 5 d; lengths pooled over all rows):", "",
                  "| nu | e_n | beta_w | L (d) | slug rows | slugs per row | inner nu | mean length (d) | "
                  "median | 90 % | longest | median gap (d) | joined per row | joined mean length (d) | "
                  "cores per row | core nu | core mean length (d) | longest core (d) |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        inn = [p.x["slugs"]["inner_nu"] for p in sp]
        jl = [p.x["slugs"].get("merged_length_mean") for p in sp if p.x["slugs"].get("merged_length_mean")]
        cores = [p.xc["plug_segments"] for p in sp if p.xc and p.xc["plug_segments"].get("length_mean")]
        SUMMARY.append(f"Slug cores (centre band, nu > {PLUG_NU:g}) at the same points: area fraction "
                       f"{min(c['inner_nu'] for c in cores):.3f}-{max(c['inner_nu'] for c in cores):.3f}, mean length "
                       f"{min(c['length_mean'] for c in cores):.3g}-{max(c['length_mean'] for c in cores):.3g} d.")
        SUMMARY.append(f"Slugs at {len(sp)} seed-1 points: inner area fraction {min(inn):.3f}-{max(inn):.3f} "
                       f"(width-averaged), segments {min(p.x['slugs']['length_mean'] for p in sp):.3g}-"
                       f"{max(p.x['slugs']['length_mean'] for p in sp):.3g} d long on average"
                       + (f", joined across short gaps {min(jl):.3g}-{max(jl):.3g} d" if jl else "") + ".")
        for p in sorted(sp, key=lambda p: (p.L, p.beta_w, p.nu, p.e_n)):
            s = p.x["slugs"]
            lines.append(f"| {g3(p.nu)} | {g3(p.e_n)} | {g3(p.beta_w)} | {p.L:.0f} | {s['row_fraction']:.2f} | "
                         f"{s['segments_per_row_with']:.2f} | {g3(s['inner_nu'])} | {g3(s.get('length_mean'))} | "
                         f"{g3(s.get('length_median'))} | {g3(s.get('length_p90'))} | {g3(s.get('length_max'))} | "
                         f"{g3(s.get('gap_median'))} | {g3(s.get('merged_per_row'))} | "
                         f"{g3(s.get('merged_length_mean'))} | " + core_cells(p) + " |")
        lines += ["", "*Cores* (descriptive, added after the runs): the dense-case criterion applied to these "
                  f"points, i.e. runs of the {PLUG_SMOOTH}-column running mean of the centre band's (bins 8-11) area "
                  f"fraction above {PLUG_NU:g}, at least {PLUG_LEN:g} d long: the slugs' crystalline cores, which fill "
                  "only the middle of the width (the frames in section 7), so that the width-averaged criterion "
                  "cuts each slug into a few short segments.",
                  "", "*Joined* (descriptive, added after the runs, not a criterion): segments of a row "
                  f"separated by gaps shorter than {SLUG_LEN:g} d counted as one slug, from the first "
                  "segment's start to the last one's end. Slugs per row and lengths count rows with a "
                  "slug only.", ""]
    else:
        lines += ["No seed-1 point has slugs by the criterion.", ""]
    if op:
        lines += ["Hexatic order from stored trajectories (frames during sampling; slugs found in each "
                  "frame from its own disks, the same criterion):", "",
                  "| nu | e_n | seed | frames | slug nu (frames) | mean \\|psi_6\\| in slugs (disks) | "
                  "outside | centre band | verdict |", "|---|---|---|---|---|---|---|---|---|"]
        for p in op:
            o = p.rec["order"]
            pin = o["psi6_in_slugs"]
            if pin:
                m = pin["mean"]
                v = "crystalline" if m > PSI6_CRYSTAL else "disordered" if m < PSI6_LIQUID else \
                    "partially ordered"
            else:
                v = "no slugs in the frames"
            f = lambda d: f"{d['mean']:.3f} ({d['disks']})" if d else "n/a"
            SUMMARY.append(f"Hexatic order (nu {g3(p.nu)}, e_n {g3(p.e_n)}, seed {p.seed}): mean |psi_6| "
                           f"{f(pin)} in slugs, {f(o['psi6_outside'])} outside (disks in parentheses): {v}.")
            lines.append(f"| {g3(p.nu)} | {g3(p.e_n)} | {p.seed} | {o['frames']} | "
                         f"{g3(o['slug_nu_from_frames'])} | {f(pin)} | {f(o['psi6_outside'])} | "
                         f"{f(o['psi6_centre_band'])} | {v} |")
        lines.append("")
    return lines


def section_literature(pts):
    lines = ["## 5. The literature", ""]
    ph = [p for p in phase_points(pts) if p.seed == 1]
    if not ph:
        return lines + ["No results yet.", ""]
    wv = [p for p in ph if p.cls == "waves"]
    lines += ["**Raafat, Hulin & Herrmann (PRE 53, 4345, 1996)**: in tubes, the wave speed grows "
              "linearly with the mass flow."]
    if len(wv) >= 3:
        a, b, sb, r2 = linfit([p.Q for p in wv], [p.get("phase_speed") for p in wv])
        a2, b2, sb2, r22 = linfit([p.get("mean_flow") for p in wv], [p.get("phase_speed") for p in wv])
        ok = b > AGREE_SIGMA * sb and r2 >= LINEAR_R2
        SUMMARY.append(f"Raafat et al.: c against mass flux Q, slope {fmt_pm(b, sb)}, R^2 {r2:.3f}: "
                       + ("reproduced." if ok else "not reproduced by the criterion."))
        lines += ["", f"Over the {len(wv)} points with waves of the phase diagram (L = 760 d), c against "
                  f"Q = nu_bar U: slope {fmt_pm(b, sb)}, intercept {a:.3g}, R^2 = {r2:.3f}: "
                  + ("**reproduced**" if ok else "**not reproduced**") +
                  f" by the criterion. Against U alone: c = {a2:.3g} + ({fmt_pm(b2, sb2)}) U, "
                  f"R^2 = {r22:.3f}."]
        for label, g in [("beta_w = 0.9 only", [p for p in wv if p.beta_w == 0.9]),
                         (f"steady points only (|wall/Nmg - 1| <= {UNSTEADY:g})",
                          [p for p in wv if abs(p.rec["summary"]["momentum_balance"] - 1) <= UNSTEADY])]:
            if len(g) >= 3:
                a4, b4, sb4, r4 = linfit([p.Q for p in g], [p.get("phase_speed") for p in g])
                lines.append(f"Supplementary ({label}, {len(g)} points): slope {fmt_pm(b4, sb4)}, "
                             f"R^2 = {r4:.3f}.")
        for nu in sorted({p.nu for p in wv}):
            g = [p for p in wv if p.nu == nu]
            if len(g) >= 3:
                a3, b3, sb3, r3 = linfit([p.Q for p in g], [p.get("phase_speed") for p in g])
                lines.append(f"At nu = {g3(nu)} alone ({len(g)} points): slope {fmt_pm(b3, sb3)}, R^2 = {r3:.3f}.")
    else:
        lines += ["", "Fewer than three points with waves: no fit."]
    lines += ["", "**Peng & Herrmann (PRE 49, R1796, 1994)**: dissipation, mean density and wall "
              "roughness control the waves.", ""]
    base = [p for p in ph if abs(p.L - 760) < 1]

    def control(key, label):
        others = {"e_n": ("nu", "beta_w"), "nu": ("e_n", "beta_w"), "beta_w": ("nu", "e_n")}[key]
        groups = {}
        for p in base:
            groups.setdefault(tuple(getattr(p, o) for o in others), []).append(p)
        hits, n = [], 0
        for kv, g in sorted(groups.items()):
            if len(g) < 2:
                continue
            n += 1
            cl = {p.cls for p in g}
            S = [p.S for p in g]
            ratio = max(S) / max(min(S), 1e-12)
            if len(cl) > 1 or ratio >= CONTROL_FACTOR:
                hits.append((len(cl) > 1, ratio, f"{others[0]} {g3(kv[0])}, {others[1]} {g3(kv[1])}: " +
                            ", ".join(f"{label} {g3(getattr(p, key))} {p.cls} ({p.S:.3g})"
                                      for p in sorted(g, key=lambda p: getattr(p, key)))))
        hits.sort(key=lambda h: (not h[0], -h[1]))  # class changes first, then the largest ratio
        return n, [h[2] for h in hits]
    for key, label, name in [("e_n", "e_n", "Dissipation (e_n)"), ("nu", "nu", "Mean density (nu)"),
                             ("beta_w", "beta_w", "Wall roughness (beta_w)")]:
        n, hits = control(key, label)
        SUMMARY.append(f"Peng & Herrmann, {name}: " + (f"a control ({len(hits)} of {n} comparisons)."
                                                       if hits else f"not a control ({n} comparisons)."))
        lines.append(f"- {name}: " + (f"**a control** at {len(hits)} of {n} comparisons; the clearest: "
                                      + hits[0] if hits else f"**not a control** in {n} comparisons") + ".")
    lines.append("")
    return lines


def section_dense(pts):
    lines = ["## 6. The paper's dense case in a long channel (N = 9000, L = 407 d)", ""]
    dp = [p for p in pts if p.sweep == "waves-dense-long"]
    if not dp:
        return lines + ["No results yet.", ""]
    lines += ["nu = 0.56, e_n = 0.8, beta_w = 0.9. Segments of the centre band (bins 8-11) as the "
              "criteria define them, pooled over the sampled rows:", "",
              "| seed | rows | centre nu | rows with >= 2 segments | segments per row | inner nu | mean length (d) | "
              "median | 90 % | longest | median neck (d) | mean neck (d) | spanning rows | S_max/S_noise (band 0) | "
              "n | c | U | \\|psi_6\\| centre band |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    breaks = []
    for p in sorted(dp, key=lambda p: p.seed):
        s = p.xc["plug_segments"]
        o = p.rec.get("order") or {}
        pc = o.get("psi6_centre_band")
        lines.append(f"| {p.seed} | {p.xc['rows']} | {g3(p.xc['mean_nu'])} | {g3(s.get('rows_two_or_more'))} | "
                     f"{s['segments_per_row']:.2f} | {g3(s['inner_nu'])} | {g3(s.get('length_mean'))} | "
                     f"{g3(s.get('length_median'))} | {g3(s.get('length_p90'))} | {g3(s.get('length_max'))} | "
                     f"{g3(s.get('gap_median'))} | {g3(s.get('gap_mean'))} | {s['spanning_rows']} | {p.S:.3g} | {p.mode_n} | "
                     f"{fmt_pm(p.get('phase_speed'), p.get('phase_speed_err'))} | "
                     f"{fmt_pm(p.get('mean_flow'), p.U_err)} | {g3(pc['mean']) if pc else 'n/a'} |")
        breaks.append(s.get("rows_two_or_more", 0) >= SLUG_ROWS)
    wrows = [p for p in sorted(dp, key=lambda p: p.seed) if (p.rec.get("order") or {}).get("plug_width")]
    if wrows:
        lines += ["", f"The plug's width (descriptive, added after the runs, as the criterion above found no "
                  f"necks in the centre band): in each stored frame during sampling, the disks with "
                  f"|psi_6| > 0.8 in columns of {PLUG_COLUMN:g} d, divided by the number density of a crystal "
                  f"at nu = {PLUG_CRYSTAL_NU:g} (4 nu / pi per d^2), give the width w(x) of the crystal in each "
                  "column. A neck is a column narrower than half the median width; a segment a run of columns "
                  f"between necks at least {PLUG_LEN:g} d long.", "",
                  "| seed | frames | median w (d) | 10 % | 90 % | neck columns | segments per frame | "
                  "mean segment (d) | median | longest | median neck (d) |", "|---|---|---|---|---|---|---|---|---|---|---|"]
        for p in wrows:
            o = p.rec["order"]
            w = o["plug_width"]
            sg = w["segments"]
            lines.append(f"| {p.seed} | {o['frames']} | {w['median_width']:.3g} | {w['width_p10']:.3g} | "
                         f"{w['width_p90']:.3g} | {w['neck_column_fraction']:.3f} | {sg['segments_per_row']:.2f} | "
                         f"{g3(sg.get('length_mean'))} | {g3(sg.get('length_median'))} | {g3(sg.get('length_max'))} | "
                         f"{g3(sg.get('gap_median'))} |")
        SUMMARY.append("Dense long channel, plug width from the frames: median " + ", ".join(
            f"{p.rec['order']['plug_width']['median_width']:.3g}" for p in wrows) + " d (seeds " +
            ", ".join(str(p.seed) for p in wrows) + "); necks (narrower than half of it) in " + ", ".join(
            f"{p.rec['order']['plug_width']['neck_column_fraction']:.1%}" for p in wrows) +
            " of the columns; " + ", ".join(f"{p.rec['order']['plug_width']['segments']['segments_per_row']:.2f}"
                                           for p in wrows) + " segments per frame.")
    L = np.array([p.xc["plug_segments"].get("length_mean", np.nan) for p in dp])
    SUMMARY.append(f"Dense long channel ({len(dp)} seeds): centre-band segments "
                   f"{fmt_pm(float(np.nanmean(L)), float(np.nanstd(L, ddof=1)) / math.sqrt(len(L)) if len(L) > 1 else None)} d "
                   f"long on average, {np.mean([p.xc['plug_segments']['segments_per_row'] for p in dp]):.2f} per row; "
                   + ("breaks into segments in every seed." if all(breaks) else
                      f"breaks into segments in {sum(breaks)} of {len(breaks)} seeds."))
    lines += ["", f"Mean segment length over the seeds: {fmt_pm(float(np.nanmean(L)), float(np.nanstd(L, ddof=1)) / math.sqrt(len(L)))} d "
              f"(seed mean ± standard error). The plug "
              + ("**breaks into segments** (two or more in most rows) in every seed." if all(breaks) else
                 "breaks into segments in " + f"{sum(breaks)} of {len(breaks)} seeds.") , ""]
    return lines


def section_scenes(pts, meta):
    lines = ["## 7. Scenes", ""]
    text = {
        "density-waves": ("`scenes/density-waves.toml`: the N = 6000 channel (nu = 0.2, e_n = 0.8, beta_w = 0.9, "
                          "L = 760 d), warm-up 6000 and sampling 2000 collisions per particle with `[waves]`, a "
                          "movie (frames every 0.5 time units from t = 0, camera moving with the centre bins 8-11) "
                          "and the space-time diagram of the whole width.",
                          ["density-waves-frame.png", "density-waves-spacetime.png"]),
        "slug-formation": ("`scenes/slug-formation.toml`: the same channel from its homogeneous start, no warm-up: "
                           "sampling, frames and the `[waves]` field start at t = 0 (camera with the mean flow of "
                           "all disks).", ["slug-formation-frame.png", "slug-formation-spacetime.png"]),
    }
    for name in SCENES:
        ps = [p for p in pts if p.sweep == "scene-" + name]
        desc, figs = text[name]
        if not ps:
            lines += [f"- {desc} (not run yet)", ""]
            continue
        p = ps[0]
        sm = p.rec["summary"]
        cpu = meta["scene-" + name].get("cpu_seconds")
        lines += [f"- {desc} Measured: t = 0 ... {sm['time']:.0f}, {sm['collisions_per_particle']:.0f} "
                  f"collisions per particle, {g3(cpu)} s of CPU ({sm['wall_seconds']:.0f} s of run time on the "
                  f"shared machine); band 0: {p.cls}{' + slugs' if p.slugs else ''}, S_max/S_noise = {p.S:.3g}, "
                  f"n = {p.mode_n}, c = {fmt_pm(p.get('phase_speed'), p.get('phase_speed_err'))}, "
                  f"U = {fmt_pm(p.get('mean_flow'), p.U_err)}, c_kin = "
                  f"{fmt_pm(p.get('kinematic_speed'), p.get('kinematic_speed_err'))}.", ""]
        lines += [f"![{f}](density-waves/{f})" for f in figs] + [""]
    lines += ["The frames (local area fraction, viridis) show the slugs as crystalline cores (yellow, "
              "local nu ~ 0.85) across the middle of the channel with looser gas along the walls; in "
              "the space-time diagrams each slug is a stripe tilted forwards (faster than the camera), "
              "and slugs merge where stripes join. `scenes/waves-*.toml` are the sweeps of this study "
              "(their headers give the command).", ""]
    return lines


LIMITS_MD = """## Limits of this study and of the tool

- The runs are short (warm-up 5000 and sampling 2000 collisions per particle: about 300 time
  units at nu = 0.2, of which about 25 are sampled): `wall/Nmg` (the walls' x-momentum over gravity's) shows
  which points were still speeding up or slowing down. In the longest channels the dominant
  wavelength may still be coarsening; these runs cannot tell a selected wavelength from slow
  coarsening.
- The field is only sampled during the sampling phase; formation is seen by starting sampling
  at t = 0 (`scenes/slug-formation.toml`). Frames too start at t = 0: there is no key to start
  drawing later, so a movie of the steady waves also shows their formation.
- The co-moving camera follows the mean c_x of a band of bins; a camera moving at a set velocity
  (the wave's phase speed, `render.comoving_velocity`) would hold a slug still.
- This script reads the error of the mean flow and the wavelength of S_max from run.h5
  (`analysis/mean_flow_err`, `analysis/S_max_wavelength`; `gpf waves --json` gives both as well).
  Slug segments and the hexatic order are computed here, not by gpf.
"""


REPRO_MD = """## Reproducing

About 32 minutes of CPU (2 cores, `-j 2`):

```sh
mkdir -p /tmp/waves-study
for s in scenes/waves-*.toml; do n=$(basename $s .toml)
  /usr/bin/time -f "%U %S %e" nice -n 10 build/gpf sweep $s -j 2 --quiet --out /tmp/waves-study/$n >> /tmp/waves-study/$n.log 2>&1
done
for n in density-waves slug-formation; do
  /usr/bin/time -f "%U %S %e" nice -n 10 build/gpf run scenes/$n.toml --quiet --out /tmp/waves-study/scene-$n >> /tmp/waves-study/scene-$n.log 2>&1
done
/usr/bin/python3 scripts/density-waves.py collect --runs /tmp/waves-study --gpf build/gpf
/usr/bin/python3 scripts/density-waves.py figures    # needs python3-matplotlib
/usr/bin/python3 scripts/density-waves.py report     # this file; --check to compare
```

The frames and space-time diagrams of section 7 are the scenes' `movie.mp4` (a frame at 15 s and
at 8 s) and `spacetime.png`, scaled to 960 pixels wide with ffmpeg.
"""


def build_report():
    pts, meta = load_results()
    SUMMARY.clear()
    secs = [section_phase(pts), section_seeds(pts), section_length(pts), section_speeds(pts),
            section_slugs(pts), section_literature(pts), section_dense(pts), section_scenes(pts, meta)]
    parts = [DEFINITIONS_MD, CRITERIA_MD, "\n".join(section_runs(pts, meta))]
    if SUMMARY:
        parts.append("\n".join(["## Findings", "",
                                "Each from the sections below, which give the numbers per point.", ""]
                               + [f"- {b}" for b in SUMMARY] + [""]))
    for sec in secs:
        parts.append("\n".join(sec))
    parts.append(LIMITS_MD)
    parts.append(REPRO_MD)
    text = "\n".join(parts)
    return text.rstrip() + "\n"


def cmd_report(args):
    text = build_report()
    if args.check:
        old = open(REPORT).read() if os.path.exists(REPORT) else ""
        if old != text:
            import difflib
            sys.stdout.writelines(difflib.unified_diff(old.splitlines(True), text.splitlines(True),
                                                       "docs/density-waves.md", "from results"))
            print("density-waves.py: docs/density-waves.md disagrees with the results", file=sys.stderr)
            return 1
        print("docs/density-waves.md agrees with the results", file=sys.stderr)
        return 0
    with open(REPORT, "w") as fh:
        fh.write(text)
    return 0


def cmd_figures(args):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    pts, _ = load_results()
    markers = {"waves": "o", "structure": "s", "weak": "^", "none": "x"}
    ph = [p for p in phase_points(pts) if p.seed == 1]
    if ph:
        betas = sorted({p.beta_w for p in ph})
        fig, axes = plt.subplots(1, len(betas), figsize=(3.6 * len(betas) + 1.5, 4.0), sharey=True,
                                 constrained_layout=True)
        axes = np.atleast_1d(axes)
        norm = matplotlib.colors.LogNorm(vmin=0.3, vmax=max(p.S for p in ph))
        for ax, bw in zip(axes, betas):
            for p in [q for q in ph if q.beta_w == bw]:
                sc = ax.scatter(p.e_n, p.nu, marker=markers[p.cls], c=[p.S], norm=norm, cmap="viridis",
                                s=160, edgecolors="k" if p.cls != "none" else None, linewidths=0.6)
                if p.slugs:
                    ax.scatter(p.e_n, p.nu, marker="o", s=420, facecolors="none", edgecolors="r", linewidths=1.5)
            ax.set_title(f"beta_w = {bw:g}")
            ax.set_xlabel("e_n")
            ax.set_xlim(0.66, 1.01)
            ax.set_ylim(0.0, 0.5)
        axes[0].set_ylabel("nu")
        for cls, m in markers.items():
            axes[-1].scatter([], [], marker=m, c="grey", label=cls)
        axes[-1].scatter([], [], marker="o", facecolors="none", edgecolors="r", label="slugs")
        axes[-1].legend(loc="lower left", fontsize=8)
        fig.colorbar(sc, ax=axes.tolist(), label="S_max / S_noise")
        fig.suptitle("W = 31 d, L = 760 d, seed 1")
        fig.savefig(os.path.join(FIGURES, "phase-diagram.png"), dpi=110)
        plt.close(fig)
    lp = sorted([p for p in pts if (p.sweep == "waves-length" or (p.sweep == "waves-en-nu020" and p.e_n == 0.8))
                 and p.seed == 1], key=lambda p: p.L)
    if lp:
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.8), constrained_layout=True)
        a1.loglog([p.L / 31 for p in lp], [p.S for p in lp], "o-")
        a1.set_xlabel("L / W")
        a1.set_ylabel("S_max / S_noise (band 0)")
        Ls = np.array([p.L for p in lp])
        a2.loglog(Ls, [p.get("wavelength") for p in lp], "o", ms=8, label="dominant mode")
        for p in lp:
            tm = p.x.get("top_modes", [])[1:4]
            a2.loglog([p.L] * len(tm), [w for w, _ in tm], "x", color="C1")
        a2.loglog([], [], "x", color="C1", label="next three by S/S_noise")
        a2.loglog(Ls, Ls, "k--", lw=0.8, label="wavelength = L")
        a2.set_xlabel("L (d)")
        a2.set_ylabel("wavelength (d)")
        a2.legend(fontsize=8)
        fig.suptitle("nu = 0.2, e_n = 0.8, beta_w = 0.9, W = 31 d")
        fig.savefig(os.path.join(FIGURES, "length.png"), dpi=110)
        plt.close(fig)
    wv = [p for p in pts if p.cls == "waves" and p.seed == 1 and p.sweep.startswith("waves-")
          and p.sweep != "waves-dense-long"]
    if wv:
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4.2), constrained_layout=True)
        for ax, key, lab in [(a1, "mean_flow", "mean flow U"), (a2, "kinematic_speed", "kinematic speed dj/dnu")]:
            x = np.array([p.get(key) for p in wv])
            y = np.array([p.get("phase_speed") for p in wv])
            ey = np.array([p.get("phase_speed_err") for p in wv])
            ex = np.array([p.U_err if key == "mean_flow" else p.get("kinematic_speed_err") for p in wv])
            cols = [p.nu for p in wv]
            ax.errorbar(x, y, xerr=ex, yerr=ey, fmt="none", ecolor="grey", lw=0.8)
            s = ax.scatter(x, y, c=cols, cmap="plasma", s=25, zorder=3)
            lo, hi = min(x.min(), y.min()) * 0.9, max(x.max(), y.max()) * 1.05
            ax.plot([lo, hi], [lo, hi], "k--", lw=0.8, label="c = " + ("U" if key == "mean_flow" else "c_kin"))
            ax.set_xlabel(lab + " (sqrt(g d))")
            ax.set_ylabel("phase speed c (sqrt(g d))")
            ax.legend(fontsize=8)
        fig.colorbar(s, ax=[a1, a2], label="nu")
        fig.suptitle("Points with travelling waves (band 0)")
        fig.savefig(os.path.join(FIGURES, "speeds.png"), dpi=110)
        plt.close(fig)
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd")
    c = sub.add_parser("collect")
    c.add_argument("--runs", default="/tmp/waves-study")
    c.add_argument("--gpf", default=os.path.join(ROOT, "build", "gpf"))
    sub.add_parser("figures")
    r = sub.add_parser("report")
    r.add_argument("--check", action="store_true")
    args = ap.parse_args()
    if args.cmd == "collect":
        return cmd_collect(args)
    if args.cmd == "figures":
        return cmd_figures(args)
    if args.cmd in ("report", None):
        if args.cmd is None:
            args.check = False
        return cmd_report(args)


if __name__ == "__main__":
    sys.exit(main())
