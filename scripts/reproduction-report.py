#!/usr/bin/python3
"""Writes docs/reproduction.md: the claims of Vijayakumar & Alam (2007) against what gpf's sweeps
measured, with error bars, the sensitivity checks and the wall times.

Reads the sweep folders written by `gpf sweep` (index.json plus one run.h5 per point) under RUNS
(default renders/). Only numbers from the run files enter the report; the verdicts follow the
criteria stated next to each claim. Run by scripts/reproduce.sh; `--check` compares the report
with the one in docs/ instead of writing it (exit 1 if they differ).

Uses Debian's python3-h5py and python3-numpy (scripts/install-deps.sh).
"""
import argparse
import json
import math
import os
import sys

import h5py
import numpy as np

FIGURE_SWEEPS = ["fig1-smooth", "fig2-3-dissipation", "fig4-rough", "fig4-roughness"]
SENSITIVITY = ["tc", "ew", "bins", "4n", "seed"]
SENSITIVITY_LABEL = {"tc": "t_c", "ew": "e_w = 1", "bins": "31 bins", "4n": "N = 3600", "seed": "seed"}

# Criteria, stated once and quoted in the report.
GAUSS_KURT = 0.10  # |excess kurtosis| at or below: Gaussian within what a log plot shows
GAUSS_SKEW = 0.10  # |skewness| at or below


class Point:
    """One finished point of a sweep: its parameters and its /observables."""

    def __init__(self, folder, parameters, entry):
        self.folder = folder
        self.parameters = parameters
        self.entry = entry
        self.obs = {}
        with h5py.File(os.path.join(folder, "run.h5"), "r") as f:
            def visit(name, item):
                if isinstance(item, h5py.Dataset):
                    self.obs[name] = item[()]
            f["observables"].visititems(visit)
            attrs = f["observables"].attrs  # the paper's units (docs/file-format.md)
            self.vscale = float(attrs["velocity_scale"])
            self.tscale = float(attrs["temperature_scale"])
        with open(os.path.join(folder, "summary.json")) as f:
            self.summary = json.load(f)
        self.bins = len(self.obs["profiles/nu"])

    def get(self, key):
        return np.asarray(self.obs[key])

    def err(self, key):
        return np.asarray(self.obs.get(key + "_err", np.full_like(self.get(key), np.nan)))

    def bin_at(self, paper_bin):
        """0-based index of this run's bin that contains the centre of the paper's 18-bin bin."""
        y = (paper_bin - 0.5) / 18.0
        return min(self.bins - 1, int(y * self.bins))


def load_sweep(runs, name):
    folder = os.path.join(runs, name)
    index_path = os.path.join(folder, "index.json")
    if not os.path.exists(index_path):
        return None
    with open(index_path) as f:
        index = json.load(f)
    points = []
    for entry in index["points"]:
        if entry.get("status") != "finished":
            continue
        points.append(Point(os.path.join(folder, entry["folder"]), entry["parameters"], entry))
    return {"index": index, "points": points, "folder": folder}


def pm(value, error, digits=2):
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "n/a"
    if error is None or not np.isfinite(error):
        return f"{value:.{digits}f}"
    if error > 0:  # at least two significant digits of the error
        digits = max(digits, min(6, 1 - int(math.floor(math.log10(error)))))
    return f"{value:.{digits}f} ± {error:.{digits}f}"


def param(point, key):
    return point.parameters.get(key)


def smoothed_mode(point, b, axis="ux"):
    """Centre of the u/sigma histogram bin where P peaks after a five-bin moving average, and
    that bin's width (vdf/edges_u widen in the tails; the peak lies in the fine core)."""
    P = point.get(f"vdf/{axis}")[b]
    edges = point.get("vdf/edges_u")
    centres = (edges[1:] + edges[:-1]) / 2
    smooth = np.convolve(P, np.ones(5) / 5, mode="same")
    k = int(np.argmax(smooth))
    return float(centres[k]), float(edges[k + 1] - edges[k])


def centre_bins(point):
    return [point.bin_at(9), point.bin_at(10)]


def centre_alpha(point, axis):
    """Tail exponent at the centre: inverse-variance mean over bins 9 and 10 and both tails
    (the same combination gpf figures plots), and its error."""
    values, weights = [], []
    for b in centre_bins(point):
        for side in ["pos", "neg"]:
            a = point.get(f"tails/alpha_{axis}_{side}")[b]
            e = point.err(f"tails/alpha_{axis}_{side}")[b]
            if np.isfinite(a) and np.isfinite(e) and e > 0:
                values.append(a)
                weights.append(1 / e**2)
    if not values:
        return float("nan"), float("nan")
    w = np.array(weights)
    return float(np.sum(w * np.array(values)) / np.sum(w)), float(1 / np.sqrt(np.sum(w)))


def order_amplitude(point, b, lo=3.0, hi=8.0):
    """Standard deviation of g(dx) over lo <= dx <= hi: ~0 for a liquid (g = 1 beyond a few d),
    of order one for a crystal's persisting peaks."""
    dx = point.get("pair_correlation/dx")
    g = point.get("pair_correlation/g")[b]
    sel = (dx >= lo) & (dx <= hi)
    return float(np.std(g[sel]))


def cxx_profile(point, b):
    dx = point.get("velocity_correlation/dx")
    C = point.get("velocity_correlation/Cxx")[b]
    return dx, C


def negative_beyond(dx, C, window=10):
    """Separation beyond which C, averaged over `window` bins (1 d: longer than the crystal's
    period, whose peaks C follows), stays negative; nan if it ends non-negative."""
    smooth = np.convolve(C, np.ones(window) / window, mode="valid")
    centres = np.convolve(dx, np.ones(window) / window, mode="valid")
    if smooth[-1] >= 0:
        return float("nan")
    nonneg = np.nonzero(smooth >= 0)[0]
    return float(centres[nonneg[-1] + 1]) if len(nonneg) else float(centres[0])


def centring_baseline(point, b):
    """<u_i u_j> / <u^2> for i != j that centring on the bin's instantaneous mean imposes:
    sum_j u_j = 0 over the n disks of the bin gives -1 / (n - 1) at every separation."""
    n = point.get("profiles/nu")[b] * (point.summary["scene"]["system"]["particles"] /
                                        max(1e-300, float(np.sum(point.get("profiles/nu")))))
    return -1.0 / (n - 1.0) if n > 1 else float("nan")


def verdict(ok):
    return "agrees" if ok else "**disagrees**"


def fig1_rows(sweep):
    rows = []
    if not sweep or not sweep["points"]:
        return rows, None
    pts = sorted(sweep["points"], key=lambda p: param(p, "system.area_fraction"))
    table = ["| nu | max \\|excess kurtosis\\| u_x (bin) | u_y (bin) | max \\|skewness\\| u_x (bin) | "
             "u_y (bin) | Kn | Kn (g0 = 1) | momentum balance | energy balance |",
             "|---|---|---|---|---|---|---|---|---|"]
    all_gauss, all_close = True, True
    worst, largest = [], (0.0, "", 0, 0.0)
    for p in pts:
        nu = param(p, "system.area_fraction")
        cells = [f"{nu:g}"]
        gauss = True
        for key in ["gaussianity/excess_kurtosis_x", "gaussianity/excess_kurtosis_y",
                    "profiles/skew_ux", "profiles/skew_uy"]:
            v, e = p.get(key), p.err(key)
            b = int(np.argmax(np.abs(v)))
            cells.append(f"{pm(v[b], e[b])} ({b + 1})")
            limit = GAUSS_KURT if "kurtosis" in key else GAUSS_SKEW
            gauss &= bool(abs(v[b]) <= limit)
            all_close &= bool(abs(v[b]) <= 3 * limit)
            if abs(v[b]) / limit > largest[0]:
                name = key.split("/")[1].replace("excess_kurtosis_", "excess kurtosis of u_")
                name = name.replace("skew_u", "skewness of u_")
                largest = (abs(v[b]) / limit, f"{name} = {pm(v[b], e[b])} in bin {b + 1} at "
                           f"nu = {nu:g}", b, v[b])
        cells.append(f"{p.get('Kn'):.3g}")
        cells.append(f"{p.get('Kn_dilute'):.3g}")
        cells.append(pm(float(p.get("momentum_balance")), float(p.err("momentum_balance")), 4))
        cells.append(pm(float(p.get("energy_balance")), float(p.err("energy_balance")), 4))
        table.append("| " + " | ".join(cells) + " |")
        all_gauss &= gauss
        if not gauss:
            worst.append(f"{nu:g}")
    if all_gauss:
        measured, word = "every bin within the criterion at every nu", verdict(True)
    elif all_close:
        measured = ("every bin within three times the criterion; beyond it at nu = " +
                    ", ".join(worst) + f"; the largest deviation: {largest[1]} (table below), "
                    "statistically significant but too small to show on the paper's log plots")
        word = "agrees at the resolution of the paper's plots"
    else:
        measured = ("outside three times the criterion at nu = " + ", ".join(worst) +
                    f"; the largest deviation: {largest[1]} (table below)")
        word = verdict(False)
    rows.append(("Smooth walls (β_w = 0.9), e_n = 0.99: P(u_x), P(u_y) Gaussian in every bin for "
                 "0.015 <= nu <= 0.56 (Fig. 1a)",
                 f"{measured}; criterion \\|excess kurtosis\\| <= {GAUSS_KURT}, \\|skewness\\| <= "
                 f"{GAUSS_SKEW}",
                 word))
    dilute = pts[0]
    kn = float(dilute.get("Kn"))
    kns = [float(p.get("Kn")) for p in pts]
    monotone = all(a > b for a, b in zip(kns, kns[1:]))
    rows.append((f"Kn = l_f / W is O(1) at the dilute end and grows as nu falls (Fig. 1a, inset)",
                 f"Kn = {kn:.3g} at nu = {param(dilute, 'system.area_fraction'):g} (dilute form "
                 f"{float(dilute.get('Kn_dilute')):.3g}); decreasing with nu: "
                 f"{'yes' if monotone else 'no'}",
                 verdict(0.1 <= kn <= 10 and monotone)))
    return rows, "\n".join(table)


def fig23_rows(sweep):
    rows, tables = [], []
    if not sweep or not sweep["points"]:
        return rows, ""
    pts = sorted(sweep["points"], key=lambda p: -param(p, "collisions.e_n"))
    head = ("| e_n | nu bins 9-10 | nu bins 1, 18 | exc. kurt. u_x bin 1 | skew u_x bin 5 | "
            "exc. kurt. u_x bin 9 | α_x bin 9 (+, −) | α_y bin 9 (+, −) | α Gaussian | "
            "g order bin 9 | C_xx < 0 beyond | t_c fraction |")
    table = [head, "|" + "---|" * 12]
    for p in pts:
        c = centre_bins(p)
        nu, nue = p.get("profiles/nu"), p.err("profiles/nu")
        kx, kxe = p.get("gaussianity/excess_kurtosis_x"), p.err("gaussianity/excess_kurtosis_x")
        sx, sxe = p.get("profiles/skew_ux"), p.err("profiles/skew_ux")
        b1, b5, b9 = p.bin_at(1), p.bin_at(5), p.bin_at(9)
        ax = [p.get("tails/alpha_x_pos")[b9], p.get("tails/alpha_x_neg")[b9]]
        axe = [p.err("tails/alpha_x_pos")[b9], p.err("tails/alpha_x_neg")[b9]]
        ay = [p.get("tails/alpha_y_pos")[b9], p.get("tails/alpha_y_neg")[b9]]
        aye = [p.err("tails/alpha_y_pos")[b9], p.err("tails/alpha_y_neg")[b9]]
        dx, C = cxx_profile(p, b9)
        table.append("| " + " | ".join([
            f"{param(p, 'collisions.e_n'):g}",
            pm(np.mean(nu[c]), np.mean(nue[c]), 3),
            pm((nu[0] + nu[-1]) / 2, (nue[0] + nue[-1]) / 2, 3),
            pm(kx[b1], kxe[b1]), pm(sx[b5], sxe[b5]), pm(kx[b9], kxe[b9]),
            f"{pm(ax[0], axe[0], 1)}, {pm(ax[1], axe[1], 1)}",
            f"{pm(ay[0], aye[0], 1)}, {pm(ay[1], aye[1], 1)}",
            f"{p.get('tails/alpha_gaussian_x_pos')[b9]:.1f}",
            f"{order_amplitude(p, b9):.3f}",
            f"{negative_beyond(dx, C):.1f}",
            f"{float(p.get('mean_tc_fraction')):.2e}"]) + " |")
    tables.append("\n".join(table))
    by_en = {param(p, "collisions.e_n"): p for p in pts}
    p08, p099 = by_en.get(0.8), by_en.get(0.99)
    if p08 is not None:
        b1 = p08.bin_at(1)
        k1 = [abs(p.get("gaussianity/excess_kurtosis_x")[p.bin_at(1)]) for p in pts]
        rows.append(("ν = 0.56, β_w = 0.9: P(u_x) in bin 1 stays close to a Gaussian for every e_n "
                     "(Fig. 2a, upper inset)",
                     f"max over e_n of \\|excess kurtosis\\| in bin 1: {max(k1):.2f} (\"close to\": "
                     f"<= {3 * GAUSS_KURT:.1f}); skewness at "
                     f"e_n = 0.8: {pm(p08.get('profiles/skew_ux')[b1], p08.err('profiles/skew_ux')[b1])}",
                     verdict(max(k1) <= 3 * GAUSS_KURT)))
        s5 = [(param(p, "collisions.e_n"), p.get("profiles/skew_ux")[p.bin_at(5)]) for p in pts]
        grows = all(b <= a + 0.05 for (_, a), (_, b) in zip(s5, s5[1:]))
        rows.append(("Bin 5 (shear layer): P(u_x) becomes asymmetric with more negative u_x as e_n "
                     "falls (negative skewness; Fig. 2a, lower inset)",
                     "skewness of u_x in bin 5: " + ", ".join(f"{s:+.2f} (e_n = {e:g})" for e, s in s5),
                     verdict(s5[-1][1] < -0.1 and grows)))
        c = centre_bins(p08)
        nuc = float(np.mean(p08.get("profiles/nu")[c]))
        rows.append(("A plug forms at the centre at e_n = 0.8, its area fraction near close packing "
                     "(ν_c ~ 0.9; Fig. 3a)",
                     f"ν in bins 9-10: {pm(nuc, float(np.mean(p08.err('profiles/nu')[c])), 3)} "
                     f"(hexagonal close packing 0.9069)",
                     verdict(nuc >= 0.8)))
        b9 = p08.bin_at(9)
        axs = [(param(p, "collisions.e_n"), *centre_alpha(p, "x"), *centre_alpha(p, "y"))
               for p in pts]
        low = [a for a in axs if a[0] < 0.85 + 1e-9]
        ax_low = [a[1] for a in low]
        ay_low = [a[3] for a in low]
        spread = max(max(ax_low) - min(ax_low), max(ay_low) - min(ay_low)) if low else float("nan")
        close = all(abs(a - 7) <= 1.5 for a in ax_low) and all(abs(a - 5.5) <= 1.5 for a in ay_low)
        same = low and all(abs(a[1] - a[3]) < 0.5 for a in low)
        rows.append(("Power-law tails at the centre, α_x ≈ 7 and α_y ≈ 5.5, nearly constant for "
                     "e_n < 0.85 (Fig. 2, left insets)",
                     "α_x, α_y (both tails of bins 9 and 10, inverse-variance mean, as in "
                     "fig2a-alpha.png): " +
                     ", ".join(f"{x:.2f} ± {xe:.2f}, {y:.2f} ± {ye:.2f} (e_n = {e:g})"
                               for e, x, xe, y, ye in axs) +
                     f"; a Gaussian gives {p08.get('tails/alpha_gaussian_x_pos')[b9]:.1f} over the "
                     f"same fit range; largest change for e_n <= 0.85: {spread:.2f}",
                     verdict(close and spread < 1) + (
                         " in size and constancy; gpf finds α_x = α_y there, not α_x > α_y (the "
                         "single tails differ by ~1 either way, with the skewness: see the table)"
                         if same else "")))
        if p099 is not None:
            a08, a099 = order_amplitude(p08, b9), order_amplitude(p099, p099.bin_at(9))
            rows.append(("g(x) in bin 9 turns from liquid-like (e_n = 0.99) to crystal-like "
                         "(e_n = 0.8) (Fig. 3b)",
                         f"standard deviation of g over 3 <= x/d <= 8 in bin 9: {a08:.3f} at "
                         f"e_n = 0.8, {a099:.3f} at e_n = 0.99 (a liquid's g is flat there)",
                         verdict(a08 >= 3 * a099 and a08 >= 0.1)))
        dx, C = cxx_profile(p08, b9)
        zero = negative_beyond(dx, C)
        far = (dx >= 10) & (dx <= 20)
        cmin = float(np.min(np.convolve(C, np.ones(5) / 5, mode="same")[far]))
        base = centring_baseline(p08, b9)
        rows.append(("C_xx in bin 9 at e_n = 0.8 is strong, and negative beyond x/d ~ 10 "
                     "(Fig. 3b, upper inset)",
                     f"C_xx(1 d) = {C[np.searchsorted(dx, 1.0)]:.2f}; averaged over 1 d, C_xx stays "
                     f"negative beyond x/d = {zero:.1f}; "
                     f"minimum over 10 <= x/d <= 20: {cmin:.3f}; the centring on the bin's "
                     f"instantaneous mean alone gives −1/(n−1) = {base:.3f} (n disks in the bin)",
                     verdict(zero <= 15 and cmin < 0) + (
                         f" in sign; the length, {zero:.0f} d, is shorter than the paper's ~10 d"
                         if zero < 7 else "")))
    return rows, "\n\n".join(tables)


def fig4_rows(rough, roughness):
    rows, tables = [], []
    if rough and rough["points"]:
        pts = sorted(rough["points"], key=lambda p: param(p, "system.area_fraction"))
        table = ["| nu | mode of P(u_x) bin 1 [σ] | skew u_x bin 1 | mode bin 9 [σ] | skew u_x bin 9 | "
                 "max \\|exc. kurt.\\| u_y | max \\|skew\\| u_y |", "|" + "---|" * 7]
        neg = True
        for p in pts:
            b1, b9 = p.bin_at(1), p.bin_at(9)
            m1, w = smoothed_mode(p, b1)
            m9, _ = smoothed_mode(p, b9)
            neg &= m1 < -w / 2
            ky, sy = p.get("gaussianity/excess_kurtosis_y"), p.get("profiles/skew_uy")
            table.append("| " + " | ".join([
                f"{param(p, 'system.area_fraction'):g}", f"{m1:+.2f}",
                pm(p.get("profiles/skew_ux")[b1], p.err("profiles/skew_ux")[b1]), f"{m9:+.2f}",
                pm(p.get("profiles/skew_ux")[b9], p.err("profiles/skew_ux")[b9]),
                f"{np.max(np.abs(ky)):.2f}", f"{np.max(np.abs(sy)):.2f}"]) + " |")
        tables.append("\n".join(table))
        modes = [smoothed_mode(p, p.bin_at(1))[0] for p in pts]
        rows.append(("Rough walls (β_w = 0.1), e_n = 0.99: P(u_x) in bin 1 is asymmetric with its peak "
                     "at negative u_x at every density (Fig. 4)",
                     "peak of P(u_x) in bin 1 at u_x/σ = " +
                     ", ".join(f"{m:+.2f} (ν = {param(p, 'system.area_fraction'):g})"
                               for m, p in zip(modes, pts)),
                     verdict(neg)))
        s9 = [(param(p, "system.area_fraction"), p.get("profiles/skew_ux")[p.bin_at(9)]) for p in pts]
        rows.append(("Bin 9 is asymmetric only when dilute, Gaussian at larger densities "
                     "(Fig. 4, upper inset)",
                     "skewness of u_x in bin 9: " + ", ".join(f"{s:+.2f} (ν = {n:g})" for n, s in s9),
                     verdict(abs(s9[0][1]) > 0.2 and abs(s9[-1][1]) <= GAUSS_SKEW)))
        kys = [float(np.max(np.abs(p.get("gaussianity/excess_kurtosis_y")))) for p in pts]
        sys_ = [float(np.max(np.abs(p.get("profiles/skew_uy")))) for p in pts]
        worst = max(max(k / GAUSS_KURT for k in kys), max(x / GAUSS_SKEW for x in sys_))
        rows.append(("P(u_y) stays Gaussian at all densities with rough walls (text, Fig. 4)",
                     "max over bins of \\|excess kurtosis\\|, \\|skewness\\| of u_y: " +
                     ", ".join(f"{k:.2f}, {x:.2f} (ν = {param(p, 'system.area_fraction'):g})"
                               for k, x, p in zip(kys, sys_, pts)),
                     verdict(True) if worst <= 1 else
                     "agrees at the resolution of the paper's plots" if worst <= 3 else
                     verdict(False)))
    if roughness and roughness["points"]:
        pts = sorted(roughness["points"], key=lambda p: param(p, "collisions.beta_w"))
        s1 = [(param(p, "collisions.beta_w"), p.get("profiles/skew_ux")[p.bin_at(1)],
               p.err("profiles/skew_ux")[p.bin_at(1)], smoothed_mode(p, p.bin_at(1))[0]) for p in pts]
        fades = all(b[1] <= a[1] + 0.02 for a, b in zip(s1, s1[1:]))
        last = s1[-1]
        rows.append(("At ν = 0.015 the asymmetry in bin 1 fades as β_w rises, Gaussian at β_w = 0.9 "
                     "(Fig. 4, lower inset)",
                     "skewness (peak) of u_x in bin 1: " +
                     ", ".join(f"{s:+.2f} ({m:+.2f} σ) at β_w = {b:g}" for b, s, _, m in s1),
                     verdict(fades and abs(last[1]) <= GAUSS_SKEW)))
    return rows, "\n\n".join(tables)


def balance_row(sweeps):
    worst, n = 0.0, 0
    for sweep in sweeps:
        for p in sweep["points"]:
            for key in ["momentum_balance", "energy_balance"]:
                v, e = float(p.get(key)), float(p.err(key))
                worst = max(worst, abs(v - 1) / e if e > 0 else float("inf"))
                n += 1
    return ("(Exact) steady state: walls take N m g of x-momentum per unit time; N m g <c_x> "
            "equals the dissipation rate (docs/model.md#momentum-balance, #energy-balance)",
            f"{n} balances over all points: the worst is {worst:.1f} standard errors from 1",
            verdict(worst <= 4))


def sensitivity_section(runs, base):
    """Each sensitivity sweep against the baseline point of the figure sweeps."""
    def metrics(p, dense):
        out = {}
        if dense:
            c = [p.bin_at(9), p.bin_at(10)]
            out["ν bins 9-10"] = (float(np.mean(p.get("profiles/nu")[c])),
                                   float(np.mean(p.err("profiles/nu")[c])), 3)
            b5 = p.bin_at(5)
            out["skew u_x bin 5"] = (float(p.get("profiles/skew_ux")[b5]),
                                     float(p.err("profiles/skew_ux")[b5]), 2)
            b9 = p.bin_at(9)
            out["exc. kurt. u_x bin 9"] = (float(p.get("gaussianity/excess_kurtosis_x")[b9]),
                                           float(p.err("gaussianity/excess_kurtosis_x")[b9]), 2)
            ax, axe = centre_alpha(p, "x")
            ay, aye = centre_alpha(p, "y")
            out["α_x centre"] = (ax, axe, 2)
            out["α_y centre"] = (ay, aye, 2)
            out["g order bin 9"] = (order_amplitude(p, b9), None, 3)
        else:
            b1 = p.bin_at(1)
            out["skew u_x bin 1"] = (float(p.get("profiles/skew_ux")[b1]),
                                     float(p.err("profiles/skew_ux")[b1]), 2)
            out["peak u_x bin 1 [σ]"] = (smoothed_mode(p, b1)[0], None, 2)
            out["Kn"] = (float(p.get("Kn")), None, 3)
        out["U_x centre / √(gW)"] = (float(np.mean(p.get("profiles/Ux")[[p.bin_at(9), p.bin_at(10)]]))
                                      / p.vscale, None, 3)
        out["T centre / (gW)"] = (float(np.mean(p.get("profiles/T")[[p.bin_at(9), p.bin_at(10)]]))
                                  / p.tscale, None, 4)
        out["t_c fraction"] = (float(p.get("mean_tc_fraction")), None, -1)
        return out

    def fmt(m):
        v, e, d = m
        if d < 0:
            return f"{v:.1e}"
        return pm(v, e, d)

    lines = []
    cases = [("dense", "fig2-3-dissipation", [0.99, 0.8]), ("dilute", "fig4-rough", [0.99])]
    for kind, base_name, ens in cases:
        base_sweep = base.get(base_name)
        for en in ens:
            columns, names = [], []
            if base_sweep:
                for p in base_sweep["points"]:
                    if kind == "dense" and param(p, "collisions.e_n") == en:
                        columns.append(("paper's settings", p))
                    if kind == "dilute" and param(p, "system.area_fraction") == 0.015:
                        columns.append(("paper's settings", p))
            for v in SENSITIVITY:
                s = load_sweep(runs, f"sensitivity-{v}-{kind}")
                if not s:
                    continue
                for p in s["points"]:
                    if kind == "dense" and param(p, "collisions.e_n") != en:
                        continue
                    label = SENSITIVITY_LABEL[v]
                    if v == "tc":
                        label = f"t_c = {param(p, 'collisions.tc'):g}"
                    if v == "seed":
                        label = f"seed {param(p, 'system.seed')}"
                    columns.append((label, p))
            if not columns:
                continue
            title = (f"ν = 0.56, β_w = 0.9, e_n = {en:g}" if kind == "dense"
                     else "ν = 0.015, β_w = 0.1, e_n = 0.99")
            lines.append(f"#### {title}\n")
            lines.append("| | " + " | ".join(c[0] for c in columns) + " |")
            lines.append("|---|" + "---|" * len(columns))
            ms = [metrics(p, kind == "dense") for _, p in columns]
            for key in ms[0]:
                lines.append(f"| {key} | " + " | ".join(fmt(m[key]) for m in ms) + " |")
            lines.append("| collisions per particle sampled | " + " | ".join(
                f"{c[1].summary.get('collisions_per_particle', float('nan')):.2g}" for c in columns) + " |")
            lines.append("")
    return "\n".join(lines)


def wall_times(runs, names):
    lines = ["| sweep | points finished | wall time of its points (one core each) | collisions/s (mean) |",
             "|---|---|---|---|"]
    total = 0.0
    for name in names:
        s = load_sweep(runs, name)
        if not s:
            continue
        secs = sum(p.entry.get("wall_seconds", 0) for p in s["points"])
        rates = [p.entry.get("collisions_per_second", 0) for p in s["points"]]
        total += secs
        lines.append(f"| {name} | {len(s['points'])} of {len(s['index']['points'])} | "
                     f"{secs / 60:.1f} min | {np.mean(rates) if rates else 0:.3g} |")
    lines.append(f"| all | | {total / 60:.1f} min (core-minutes; `-j 2` halves the wall time) | |")
    return "\n".join(lines), total


def figures_section(figures_dir, doc_dir):
    """The PNGs gpf figures drew, two to a row, grouped by sweep."""
    if not figures_dir or not os.path.isdir(figures_dir):
        return "_No figures found: run `gpf figures` on the sweep folders (scripts/reproduce.sh does)._"
    out = []
    for sweep in sorted(os.listdir(figures_dir)):
        folder = os.path.join(figures_dir, sweep)
        if not os.path.isdir(folder):
            continue
        pngs = sorted(f for f in os.listdir(folder) if f.endswith(".png"))
        if not pngs:
            continue
        out.append(f"### {sweep}\n")
        out.append("<p>" + "\n".join(
            f'<img src="{os.path.relpath(os.path.join(folder, f), doc_dir)}" width="49%" '
            f'alt="{sweep}: {f[:-4]}">' for f in pngs) + "</p>\n")
    return "\n".join(out) if out else "_No figures found._"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", default="renders", help="folder holding the sweep folders")
    ap.add_argument("--figures", default="docs/reproduction", help="folder of the figure PNGs")
    ap.add_argument("--out", default="docs/reproduction.md")
    ap.add_argument("--commit", default="", help="gpf commit the report is generated with")
    ap.add_argument("--notes", default="docs/reproduction-notes.md",
                    help="hand-written discussion included as it is (optional)")
    ap.add_argument("--check", action="store_true", help="compare with --out instead of writing")
    args = ap.parse_args()

    base = {name: load_sweep(args.runs, name) for name in FIGURE_SWEEPS}
    if not any(base.values()):
        sys.exit(f"reproduction-report: no sweep folders with index.json under {args.runs}/ "
                 f"(expected {', '.join(FIGURE_SWEEPS)}); run scripts/reproduce.sh first")
    rows = []
    r1, t1 = fig1_rows(base["fig1-smooth"])
    r23, t23 = fig23_rows(base["fig2-3-dissipation"])
    r4, t4 = fig4_rows(base["fig4-rough"], base["fig4-roughness"])
    rows += r1 + r23 + r4
    rows.append(balance_row([s for s in base.values() if s]))
    names = FIGURE_SWEEPS + [f"sensitivity-{v}-{k}" for v in SENSITIVITY for k in ["dense", "dilute"]]
    times, total = wall_times(args.runs, names)

    doc_dir = os.path.dirname(os.path.abspath(args.out))
    notes = ""
    if args.notes and os.path.exists(args.notes):
        with open(args.notes) as f:
            notes = f.read().rstrip() + "\n"
    text = f"""# Reproducing Vijayakumar & Alam (2007) with gpf

Generated by `scripts/reproduction-report.py` from the sweeps that `scripts/reproduce.sh` runs
(`scenes/fig*.toml` at the paper's parameters: N = 900, W = 31 d, 18 bins, 3e5 collisions per
particle of sampling after an automatic warm-up; the sensitivity sweeps `scenes/sensitivity-*.toml`
sample 1e5). {('Generated with gpf at commit ' + args.commit + '; points finished earlier are not rerun (gpf sweep skips them).') if args.commit else ''}
Every number below is read from the runs' `run.h5` files; ± is one standard error from block
averages (docs/file-format.md). Bins are numbered as in the paper: 1 and 18 next to the walls,
9 and 10 at the centre. u_x = c_x − U_x(t) about the bin's instantaneous mean, u_y = c_y, and
σ_i = √⟨u_i²⟩, as in the paper.

Criteria: "Gaussian" means \\|excess kurtosis\\| <= {GAUSS_KURT} and \\|skewness\\| <= {GAUSS_SKEW}
(a log plot of P/P(0) to 3σ cannot tell such a distribution from a Gaussian); a peak "at
negative u_x" means the maximum of the five-bin smoothed histogram of u_x/σ lies more than half
a histogram bin (0.1 σ) below zero. α is the exponent of a power law fitted to the positive
tail of P(u/σ) on log-log axes (fit range and χ² in run.h5); a Gaussian gives the value in the
column "α Gaussian" over the same range, so only an α well below it means over-populated tails.

## Claims

| the paper says | gpf measures | verdict |
|---|---|---|
""" + "\n".join(f"| {a} | {b} | {c} |" for a, b, c in rows) + f"""

{notes}
## Figure 1: smooth walls, quasi-elastic, dilute to dense

{t1 or '_fig1-smooth has no finished points._'}

## Figures 2 and 3: ν = 0.56, smooth walls, e_n from 0.99 to 0.8

{t23 or '_fig2-3-dissipation has no finished points._'}

"g order" is the standard deviation of g(x) over 3 <= x/d <= 8 (0 for a liquid, whose g is
flat there); "C_xx < 0 beyond" the separation beyond which C_xx in bin 9, averaged over 1 d,
stays negative. The centring on the bin's instantaneous mean alone makes C_xx = −1/(n−1) at
every separation (n disks in the bin: about −0.01 to −0.02 here).

## Figure 4: rough walls

{t4 or '_fig4-rough and fig4-roughness have no finished points._'}

## Sensitivity (as the paper checked: t_c tenfold either way, e_w, 31 bins, 4N)

{sensitivity_section(args.runs, base) or '_No sensitivity sweeps have finished._'}

## Wall time on this machine

{times}

## Figures

{figures_section(args.figures, doc_dir)}
"""
    if args.check:
        try:
            with open(args.out) as f:
                same = f.read() == text
        except OSError:
            same = False
        if not same:
            sys.exit(f"reproduction-report: {args.out} is not what the runs under {args.runs}/ give; "
                     f"rerun scripts/reproduce.sh")
        return
    tmp = args.out + ".partial"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, args.out)


if __name__ == "__main__":
    main()
