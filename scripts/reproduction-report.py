#!/usr/bin/python3
"""Writes docs/reproduction.md: each claim of Vijayakumar & Alam (2007) in
docs/reproduction/claims.json judged by its own criterion against the committed results files
docs/reproduction/results/<sweep>/<point>.json (scripts/reproduction-results.py makes them from
the runs).

    scripts/reproduction-report.py [--results DIR] [--claims FILE] [--out FILE] [--check]

A verdict is its claim's criterion evaluated on replica means, with replica standard errors
(the standard deviation over a point's independent seeds divided by sqrt(R)); a claim whose points
are missing, or have fewer than MIN_REPLICAS replicas, is "not judged". The single-run block
errors are shown beside the replica errors. Every results file must come from the same gpf
commit, which the report names.

--check regenerates the report from the results and claims files and exits 1 if it differs from
--out, or if the results files disagree with each other on the commit: CI runs it (ctest -R
reproduction_report), so a report that does not follow from its results cannot land.
Needs only Python 3 (no HDF5): the results files are JSON.
"""
import argparse
import hashlib
import json
import math
import os
import sys

MIN_REPLICAS = 4
GAUSS = 0.10  # the claims file's "gaussian": |excess kurtosis| and |skewness| at or below
SIGNIFICANT = 3.0  # the claims file's "significant": more than 3 replica standard errors

FIGURE_SWEEPS = ["fig1-smooth", "fig2-3-dissipation", "fig4-rough", "fig4-roughness",
                 "fig2-alpha-density", "fig4-rough-tails", "fields-fine-bins"]


def fail(message):
    sys.exit(f"reproduction-report: {message}")


# ---- results ------------------------------------------------------------------------------

class Stat:
    """One observable over a point's replicas: the replica mean, its standard error, and the mean
    of the replicas' own single-run errors."""

    def __init__(self, samples, singles=None):
        xs = [x for x in samples if x is not None and math.isfinite(x)]
        self.n, self.of = len(xs), len(samples)
        self.mean = sum(xs) / self.n if xs else float("nan")
        if self.n >= 2:
            var = sum((x - self.mean) ** 2 for x in xs) / (self.n - 1)
            self.sd = math.sqrt(var)
            self.se = self.sd / math.sqrt(self.n)
        else:
            self.sd = self.se = float("nan")
        ss = [s for s in (singles or []) if s is not None and math.isfinite(s)]
        self.single = sum(ss) / len(ss) if ss else float("nan")

    def text(self, digits=2):
        """mean ± replica error [single-run error], and how many replicas have a value when
        not all do (a refused fit, an empty bin)."""
        missing = f" ({self.n} of {self.of})" if self.n < self.of else ""
        return pm(self.mean, self.se, digits, self.single) + missing


def pm(value, error, digits=2, single=None):
    if value is None or not math.isfinite(value):
        return "n/a"
    if error is not None and math.isfinite(error) and error > 0:
        digits = max(digits, min(6, 1 - int(math.floor(math.log10(error)))))
        text = f"{value:.{digits}f} ± {error:.{digits}f}"
    else:
        text = f"{value:.{digits}f}"
    if single is not None and math.isfinite(single):
        text += f" [{single:.{digits}f}]"
    return text


class Point:
    def __init__(self, path, data):
        self.path = path
        self.data = data
        self.sweep = data["sweep"]
        self.key = data["point"]
        self.parameters = data["parameters"]
        self.replicas = data["replicas"]
        self.commit = data["commit"]
        nu = self.replicas[0]["values"]["profiles/nu"]
        self.bins = len(nu)
        for r in self.replicas:
            if r["values"].get("profiles/nu") is None or len(r["values"]["profiles/nu"]) != self.bins:
                fail(f"{path}: replicas with different bin counts")

    @property
    def R(self):
        return len(self.replicas)

    def param(self, key):
        """A swept parameter, or else the scene's value of section.key."""
        if key in self.parameters:
            return self.parameters[key]
        section, _, name = key.partition(".")
        return self.data.get("scene", {}).get(section, {}).get(name)

    def bin_at(self, paper_bin):
        """0-based bin of this point containing the centre of the paper's 18-bin bin."""
        return min(self.bins - 1, int((paper_bin - 0.5) / 18.0 * self.bins))

    def values(self, key, index=None):
        out = []
        for r in self.replicas:
            v = r["values"].get(key)
            if isinstance(v, list) and index is not None:
                v = v[index]
            out.append(float("nan") if v is None else v)
        return out

    def stat(self, key, index=None, transform=None):
        vals = self.values(key, index)
        if transform:
            vals = [transform(v, r) for v, r in zip(vals, self.replicas)]
        singles = []
        for r in self.replicas:
            e = r["errors"].get(key)
            if isinstance(e, list) and index is not None:
                e = e[index]
            singles.append(e if isinstance(e, (int, float)) else None)
        return Stat(vals, singles if not transform else None)

    def combined(self, fn):
        """Stat of a function of one replica's values (fn(values) -> number)."""
        return Stat([fn(r["values"]) for r in self.replicas])


def load_results(folder):
    points, files = {}, []
    if not os.path.isdir(folder):
        return points, files
    for sweep in sorted(os.listdir(folder)):
        sub = os.path.join(folder, sweep)
        if not os.path.isdir(sub):
            continue
        for name in sorted(os.listdir(sub)):
            if not name.endswith(".json"):
                continue
            path = os.path.join(sub, name)
            with open(path, "rb") as f:
                raw = f.read()
            try:
                data = json.loads(raw)
            except json.JSONDecodeError as e:
                fail(f"{path}: not valid JSON ({e})")
            for key in ["schema", "sweep", "point", "parameters", "commit", "replicas"]:
                if key not in data:
                    fail(f"{path}: no '{key}'; not a results file of scripts/reproduction-results.py")
            if data["sweep"] != sweep:
                fail(f"{path}: says sweep {data['sweep']!r} but lies under {sweep}/")
            p = Point(path, data)
            points.setdefault(sweep, []).append(p)
            files.append((path, data["commit"], p.R, hashlib.sha256(raw).hexdigest()))
    return points, files


# ---- claims -------------------------------------------------------------------------------

NOT_JUDGED = "not judged"


def need(points, sweep, select=None, count=None):
    """The points of a sweep a claim needs; (points, None) or (None, reason)."""
    pts = [p for p in points.get(sweep, []) if select is None or select(p)]
    if not pts or (count is not None and len(pts) < count):
        return None, f"{sweep}: no results" if not pts else f"{sweep}: {len(pts)} of {count} points"
    few = [p for p in pts if p.R < MIN_REPLICAS]
    if few:
        return None, (f"{sweep}: {len(few)} point(s) with fewer than {MIN_REPLICAS} replicas "
                      f"({', '.join(f'{p.key}: {p.R}' for p in few)})")
    return pts, None


def agrees(ok):
    return "agrees" if ok else "**disagrees**"


def diff_se(a, b):
    return math.sqrt(a.se ** 2 + b.se ** 2)


def sorted_by(pts, key, reverse=False):
    return sorted(pts, key=lambda p: p.param(key), reverse=reverse)


def claim_fig1a_gaussian(points):
    pts, why = need(points, "fig1-smooth", count=8)
    if why:
        return why, NOT_JUDGED
    worst, ok = None, True
    for p in sorted_by(pts, "system.area_fraction"):
        for key, label in [("gaussianity/excess_kurtosis_x", "excess kurtosis of u_x"),
                           ("gaussianity/excess_kurtosis_y", "excess kurtosis of u_y"),
                           ("profiles/skew_ux", "skewness of u_x"), ("profiles/skew_uy", "skewness of u_y")]:
            for b in range(p.bins):
                s = p.stat(key, b)
                ok &= abs(s.mean) <= GAUSS
                if worst is None or abs(s.mean) > abs(worst[0].mean):
                    worst = (s, label, b, p.param("system.area_fraction"))
    s, label, b, nu = worst
    return (f"largest: {label} = {s.text(3)} in bin {b + 1} at ν = {nu:g}", agrees(ok))


def claim_fig1a_knudsen(points):
    pts, why = need(points, "fig1-smooth", count=8)
    if why:
        return why, NOT_JUDGED
    pts = sorted_by(pts, "system.area_fraction")
    kn = [p.combined(lambda v, p=p: (v["profiles/Kn"][p.bin_at(9)] + v["profiles/Kn"][p.bin_at(10)]) / 2)
          for p in pts]
    formula = [p.combined(lambda v, p=p: (v["profiles/Kn_enskog"][p.bin_at(9)] +
                                           v["profiles/Kn_enskog"][p.bin_at(10)]) / 2) for p in pts]
    falling = all(a.mean - b.mean > SIGNIFICANT * diff_se(a, b) for a, b in zip(kn, kn[1:]))
    ok = 0.2 <= kn[0].mean <= 2 and falling
    text = "measured Kn of bins 9-10 (formula at the measured ν): " + ", ".join(
        f"{k.text(3)} ({f.mean:.3g}) at ν = {p.param('system.area_fraction'):g}"
        for k, f, p in zip(kn, formula, pts)) + f"; falls at every step by > 3 errors: {'yes' if falling else 'no'}"
    return text, agrees(ok)


def claim_fields_flat(points):
    pts, why = need(points, "fields-fine-bins", count=2)
    if why:
        return why, NOT_JUDGED
    worst, ok = [], True
    for p in sorted_by(pts, "collisions.e_n", reverse=True):
        if p.bins != 36:
            return f"fields-fine-bins/{p.key}: {p.bins} bins, not 36", NOT_JUDGED
        for field in ["profiles/nu", "profiles/Ux", "profiles/T"]:
            def spread(v, field=field):
                nu, f = v["profiles/nu"], v[field]
                out = 0.0
                for k in range(2, 16):  # 18-bin bins 3..16: all but the two next to each wall
                    a, b = 2 * k, 2 * k + 1
                    whole = (nu[a] + nu[b]) / 2 if field == "profiles/nu" else \
                        (nu[a] * f[a] + nu[b] * f[b]) / (nu[a] + nu[b])
                    out = max(out, abs(f[a] - f[b]) / abs(whole))
                return out
            s = p.combined(spread)
            ok &= s.mean <= 0.10
            worst.append(f"{field.split('/')[1]} {s.text(3)} (e_n = {p.param('collisions.e_n'):g})")
    return "largest relative difference inside an 18-bin bin: " + ", ".join(worst), agrees(ok)


def dissipation(points, count=5):
    return need(points, "fig2-3-dissipation", count=count)


def dissipation_at(points, e_n):
    """The point of the dissipation sweep at one e_n, as need() gives it."""
    return need(points, "fig2-3-dissipation", lambda p: abs(p.param("collisions.e_n") - e_n) < 1e-9, 1)


def claim_bin1_gaussian(points):
    pts, why = dissipation(points)
    if why:
        return why, NOT_JUDGED
    k = [(p.param("collisions.e_n"), p.stat("gaussianity/excess_kurtosis_x", p.bin_at(1)),
          p.stat("profiles/skew_ux", p.bin_at(1))) for p in sorted_by(pts, "collisions.e_n", True)]
    ok = all(abs(a.mean) <= 3 * GAUSS and abs(b.mean) <= 3 * GAUSS for _, a, b in k)
    return ("bin 1, excess kurtosis and skewness of u_x: " +
            ", ".join(f"{a.text()}, {b.text()} (e_n = {e:g})" for e, a, b in k), agrees(ok))


def claim_bin5_skew(points):
    pts, why = dissipation(points)
    if why:
        return why, NOT_JUDGED
    s = [(p.param("collisions.e_n"), p.stat("profiles/skew_ux", p.bin_at(5)))
         for p in sorted_by(pts, "collisions.e_n", True)]
    negative = all(x.mean < -SIGNIFICANT * x.se for e, x in s if e <= 0.9 + 1e-9)
    steps = all(b.mean - a.mean < -SIGNIFICANT * diff_se(a, b) for (_, a), (_, b) in zip(s, s[1:]))
    return ("skewness of u_x in bin 5: " + ", ".join(f"{x.text()} (e_n = {e:g})" for e, x in s) +
            f"; every step significant: {'yes' if steps else 'no'}", agrees(negative and steps))


def at_en(pts, en):
    return next((p for p in pts if abs(p.param("collisions.e_n") - en) < 1e-9), None)


def centre(v, p, key):
    return (v[key][p.bin_at(9)] + v[key][p.bin_at(10)]) / 2


def claim_plug(points):
    pts, why = dissipation_at(points, 0.8)
    if why:
        return why, NOT_JUDGED
    p = pts[0]
    nu = p.combined(lambda v: centre(v, p, "profiles/nu"))
    return f"ν in bins 9-10: {nu.text(4)} (hexagonal close packing 0.9069)", agrees(0.85 <= nu.mean <= 0.9069)


def tail(p, comp, b=None, side="pos"):
    return p.stat(f"tails/alpha_{comp}_{side}", p.bin_at(9) if b is None else b)


def mle_text(p, comp):
    key = f"tails/mle_{comp}_pos/alpha"
    if key not in p.replicas[0]["values"]:
        return ""
    return f", maximum likelihood {p.stat(key, p.bin_at(9)).text()}"


def claim_tail_exponents(points):
    pts, why = dissipation_at(points, 0.8)
    if why:
        return why, NOT_JUDGED
    p = pts[0]
    ax, ay = tail(p, "x"), tail(p, "y")
    gauss = p.stat("tails/alpha_gaussian_x_pos", p.bin_at(9))
    order = ax.mean - ay.mean > SIGNIFICANT * diff_se(ax, ay)
    near = abs(ax.mean - 7) <= 1 and abs(ay.mean - 5.5) <= 1
    return (f"positive tail of bin 9, least squares: α_x = {ax.text()}{mle_text(p, 'x')}; "
            f"α_y = {ay.text()}{mle_text(p, 'y')}; a Gaussian gives {gauss.mean:.1f} over the same "
            f"range; α_x − α_y > 3 errors: {'yes' if order else 'no'}", agrees(order and near))


def lr_verdict(values, b, comp):
    """One replica's reading of the positive tail of bin b: 'power law', 'not a power law' or
    'undecided', by the claims file's criterion (Vuong tests at p < 0.01)."""
    prefix = f"tails/mle_{comp}_pos/"
    try:
        le, pe = values[prefix + "lr_exponential"][b], values[prefix + "p_exponential"][b]
        ls, ps = values[prefix + "lr_stretched"][b], values[prefix + "p_stretched"][b]
    except (KeyError, TypeError):
        return None
    if None in (le, pe, ls, ps):
        return "undecided"
    if le > 0 and pe < 0.01 and ls > 0 and ps < 0.01:
        return "power law"
    if (le < 0 and pe < 0.01) or (ls < 0 and ps < 0.01):
        return "not a power law"
    return "undecided"


def replica_reading(p, comp):
    readings = [lr_verdict(r["values"], p.bin_at(9), comp) for r in p.replicas]
    if None in readings:
        return None, readings
    agreed = readings[0] if all(r == readings[0] for r in readings) else "undecided"
    return agreed, readings


def claim_tails_power_law(points):
    pts, why = dissipation_at(points, 0.8)
    if why:
        return why, NOT_JUDGED
    p = pts[0]
    out, verdicts = [], []
    for comp in ["x", "y"]:
        agreed, readings = replica_reading(p, comp)
        if agreed is None:
            return "the results hold no likelihood-ratio tests (tails/mle_*)", NOT_JUDGED
        out.append(f"u_{comp}: " + ", ".join(readings))
        verdicts.append(agreed)
    verdict = verdicts[0] if verdicts[0] == verdicts[1] else f"u_x: {verdicts[0]}; u_y: {verdicts[1]}"
    return "per replica, " + "; ".join(out), verdict


def claim_alpha_density(points):
    dense, why = need(points, "fig2-alpha-density", count=3)
    if why:
        return why, NOT_JUDGED
    base, why = dissipation_at(points, 0.8)
    if why:
        return why, NOT_JUDGED
    series = sorted(dense, key=lambda p: p.param("system.area_fraction")) + base
    nus = [p.param("system.area_fraction") or 0.56 for p in series]
    out, ok = [], True
    for comp in ["x", "y"]:
        a = [tail(p, comp) for p in series]
        spread = max(x.mean for x in a) - min(x.mean for x in a)
        ok &= spread <= 1
        out.append(f"α_{comp}: " + ", ".join(f"{x.text()} (ν = {n:g})" for x, n in zip(a, nus)) +
                   f", range {spread:.2f}")
    return "; ".join(out), agrees(ok)


def claim_uy_mirror(points):
    pts, why = dissipation(points)
    if why:
        return why, NOT_JUDGED
    out, ok = [], True
    for p in sorted_by(pts, "collisions.e_n", True):
        b5, b14 = p.bin_at(5), p.bin_at(14)
        s = p.combined(lambda v: v["profiles/skew_uy"][b5] + v["profiles/skew_uy"][b14])
        l1 = p.stat("derived/mirror_l1_uy", b5)
        noise = p.stat("derived/mirror_l1_uy_noise", b5)
        ok &= abs(s.mean) <= SIGNIFICANT * s.se and l1.mean <= 3 * noise.mean
        out.append(f"skew_5 + skew_14 = {s.text()}, L1 = {l1.mean:.4f} (noise {noise.mean:.4f}) "
                   f"at e_n = {p.param('collisions.e_n'):g}")
    return "; ".join(out), agrees(ok)


def claim_g_order(points):
    pts, why = dissipation(points)
    if why:
        return why, NOT_JUDGED
    lo, hi = at_en(pts, 0.8), at_en(pts, 0.99)
    s08, s099 = lo.stat("derived/g_order", lo.bin_at(9)), hi.stat("derived/g_order", hi.bin_at(9))
    return (f"standard deviation of g over 3 <= x/d <= 8 in bin 9: {s08.text(3)} (e_n = 0.8), "
            f"{s099.text(3)} (e_n = 0.99)", agrees(s08.mean >= max(0.1, 3 * s099.mean)))


def crossing(centres, averages):
    """Window centre beyond which the averages stay negative; nan if the last is not negative."""
    if not averages or averages[-1] is None or averages[-1] >= 0:
        return float("nan")
    last = max((k for k, a in enumerate(averages) if a is None or a >= 0), default=-1)
    return centres[last + 1]


def claim_cxx_sign(points):
    pts, why = dissipation_at(points, 0.8)
    if why:
        return why, NOT_JUDGED
    p = pts[0]
    b = p.bin_at(9)
    c1 = p.stat("derived/cxx_at_1d", b)
    centres = p.replicas[0]["values"]["derived/cxx_window_centres"]
    windows = [p.combined(lambda v, k=k: v["derived/cxx_weighted_1d"][b][k]) for k in range(len(centres))]
    cross = crossing(centres, [w.mean for w in windows])
    far = [(w, c) for w, c in zip(windows, centres) if 10 <= c <= 20]
    low, at = min(far, key=lambda wc: wc[0].mean)
    base = p.stat("derived/centring_baseline", b)
    below = base.mean - low.mean > SIGNIFICANT * low.se
    ok = c1.mean >= 0.1 and 5 <= cross <= 15 and below
    return (f"C_xx(1 d) = {c1.text()}; pair-weighted 1 d averages stay negative beyond "
            f"x/d = {cross:.1f}; minimum over 10-20 d: {low.text(3)} at {at:g} d against the "
            f"centring baseline −1/(n−1) = {base.mean:.4f}", agrees(ok))


def claim_cxx_elastic(points):
    pts, why = dissipation_at(points, 0.99)
    if why:
        return why, NOT_JUDGED
    p = pts[0]
    b = p.bin_at(9)
    centres = p.replicas[0]["values"]["derived/cxx_window_centres"]
    base = p.stat("derived/centring_baseline", b).mean
    dev = max((abs(p.combined(lambda v, k=k: v["derived/cxx_weighted_1d"][b][k]).mean - base), c)
              for k, c in enumerate(centres) if c >= 1)
    return (f"largest |C_xx − (−1/(n−1))| over 1-20 d in bin 9: {dev[0]:.4f} (at {dev[1]:g} d; "
            f"baseline {base:.4f})", agrees(dev[0] <= 0.02))


def rough(points):
    return need(points, "fig4-rough", count=8)


def claim_rough_bin1(points):
    pts, why = rough(points)
    if why:
        return why, NOT_JUDGED
    out, ok = [], True
    for p in sorted_by(pts, "system.area_fraction"):
        b1 = p.bin_at(1)
        m, s = p.stat("derived/mode_ux", b1), p.stat("profiles/skew_ux", b1)
        ok &= m.mean < -0.1 and s.mean > SIGNIFICANT * s.se
        out.append(f"{m.mean:+.2f} σ, {s.text()} (ν = {p.param('system.area_fraction'):g})")
    return "peak and skewness of u_x in bin 1: " + "; ".join(out), agrees(ok)


def claim_rough_bin9(points):
    pts, why = rough(points)
    if why:
        return why, NOT_JUDGED
    pts = sorted_by(pts, "system.area_fraction")
    s = [(p.param("system.area_fraction"), p.stat("profiles/skew_ux", p.bin_at(9)),
          p.stat("gaussianity/excess_kurtosis_x", p.bin_at(9))) for p in pts]
    ok = abs(s[0][1].mean) > GAUSS and all(abs(a.mean) <= GAUSS and abs(k.mean) <= GAUSS
                                          for nu, a, k in s if nu >= 0.1 - 1e-9)
    return ("skewness, excess kurtosis of u_x in bin 9: " +
            "; ".join(f"{a.text()}, {k.text()} (ν = {nu:g})" for nu, a, k in s), agrees(ok))


def claim_rough_uy(points):
    pts, why = rough(points)
    if why:
        return why, NOT_JUDGED
    worst, ok = None, True
    for p in pts:
        for key in ["gaussianity/excess_kurtosis_y", "profiles/skew_uy"]:
            for b in range(p.bins):
                s = p.stat(key, b)
                ok &= abs(s.mean) <= GAUSS
                if worst is None or abs(s.mean) > abs(worst[0].mean):
                    worst = (s, key, b, p.param("system.area_fraction"))
    s, key, b, nu = worst
    name = "excess kurtosis" if "kurtosis" in key else "skewness"
    return f"largest: {name} of u_y = {s.text(3)} in bin {b + 1} at ν = {nu:g}", agrees(ok)


def claim_rough_tails(points):
    r, why = need(points, "fig4-rough-tails", count=1)
    if why:
        return why, NOT_JUDGED
    s, why = dissipation_at(points, 0.8)
    if why:
        return why, NOT_JUDGED
    out, ok = [], True
    for comp in ["x", "y"]:
        a, b = tail(r[0], comp), tail(s[0], comp)
        ok &= abs(a.mean - b.mean) <= SIGNIFICANT * diff_se(a, b)
        out.append(f"α_{comp} = {a.text()} (β_w = 0.1) against {b.text()} (β_w = 0.9)")
    agreed, _ = replica_reading(r[0], "x")
    reading = f"; likelihood ratio at β_w = 0.1 (u_x): {agreed}" if agreed else ""
    return "; ".join(out) + reading, agrees(ok)


def roughness(points):
    return need(points, "fig4-roughness", count=5)


def claim_roughness_inset(points):
    pts, why = roughness(points)
    if why:
        return why, NOT_JUDGED
    pts = sorted_by(pts, "collisions.beta_w")
    s = [(p.param("collisions.beta_w"), p.stat("profiles/skew_ux", p.bin_at(1)),
          p.stat("gaussianity/excess_kurtosis_x", p.bin_at(1))) for p in pts]
    steps = all(b.mean - a.mean < -SIGNIFICANT * diff_se(a, b) for (_, a, _), (_, b, _) in zip(s, s[1:]))
    last = s[-1]
    ok = steps and abs(last[1].mean) <= GAUSS and abs(last[2].mean) <= GAUSS
    return ("skewness of u_x in bin 1: " + ", ".join(f"{a.text()} (β_w = {b:g})" for b, a, _ in s) +
            f"; every step significant: {'yes' if steps else 'no'}", agrees(ok))


def claim_cx_peak(points):
    pts, why = roughness(points)
    if why:
        return why, NOT_JUDGED
    pts = sorted_by(pts, "collisions.beta_w")
    rows, one = [], True
    for p in pts:
        b1 = p.bin_at(1)
        maxima = [r["values"]["derived/maxima_cx"][b1] for r in p.replicas]
        one &= all(m == 1 for m in maxima)
        rows.append((p.param("collisions.beta_w"), maxima, p.stat("derived/skew_cx", b1),
                     p.stat("derived/exkurt_cx", b1)))
    falling = all(abs(b[2].mean) < abs(a[2].mean) for a, b in zip(rows, rows[1:]))
    last = rows[-1]
    gauss = abs(last[2].mean) <= GAUSS and abs(last[3].mean) <= GAUSS
    return ("P(c_x) in bin 1, maxima per replica, skewness, excess kurtosis: " +
            "; ".join(f"{'/'.join(str(m) for m in mx)}, {s.text()}, {k.text()} (β_w = {b:g})"
                      for b, mx, s, k in rows), agrees(one and falling and gauss))


def claim_balances(points):
    everything = [p for pts in points.values() for p in pts]
    if not everything:
        return "no results", NOT_JUDGED
    bad = [f"{p.sweep}/{p.key} seed {r['seed']}" for p in everything for r in p.replicas
           if r["values"].get("balances_steady") is not True]
    runs = sum(p.R for p in everything)
    return (f"{runs} runs of {len(everything)} points; not steady: {', '.join(bad) if bad else 'none'}",
            agrees(not bad))


EVALUATORS = {
    "fig1a-gaussian": claim_fig1a_gaussian,
    "fig1a-knudsen": claim_fig1a_knudsen,
    "fig1-fields-flat-in-a-bin": claim_fields_flat,
    "fig2a-bin1-gaussian": claim_bin1_gaussian,
    "fig2a-bin5-skew": claim_bin5_skew,
    "fig3a-plug": claim_plug,
    "fig2-tail-exponents": claim_tail_exponents,
    "fig2-tails-power-law": claim_tails_power_law,
    "fig2-alpha-density": claim_alpha_density,
    "fig2b-uy-mirror": claim_uy_mirror,
    "fig3b-g-order": claim_g_order,
    "fig3b-cxx-sign": claim_cxx_sign,
    "fig3b-correlations-vanish-elastic": claim_cxx_elastic,
    "fig4-rough-bin1-peak": claim_rough_bin1,
    "fig4-rough-bin9": claim_rough_bin9,
    "fig4-rough-uy-gaussian": claim_rough_uy,
    "fig4-rough-tails": claim_rough_tails,
    "fig4-inset-roughness": claim_roughness_inset,
    "fig5-cx-peak": claim_cx_peak,
    "balances": claim_balances,
}


# ---- tables -------------------------------------------------------------------------------

def cell(text):
    return str(text).replace("|", "\\|")


def centre_value(key):
    return lambda v, p: centre(v, p, key)


def at_bin(key, paper_bin):
    return lambda v, p: v[key][p.bin_at(paper_bin)]


def largest(key):
    return lambda v, p: max(v[key], key=lambda x: abs(x) if x is not None else -1)


def cxx_crossing(v, p):
    b = p.bin_at(9)
    return crossing(v["derived/cxx_window_centres"], v["derived/cxx_weighted_1d"][b])


# Per sweep: the parameter that labels its points, and the columns of its table (label, value
# of one replica, digits).
SWEEP_TABLES = {
    "fig1-smooth": ("system.area_fraction", "ν", [
        ("largest exc. kurt. u_x", largest("gaussianity/excess_kurtosis_x"), 2),
        ("largest exc. kurt. u_y", largest("gaussianity/excess_kurtosis_y"), 2),
        ("largest skew u_x", largest("profiles/skew_ux"), 2),
        ("largest skew u_y", largest("profiles/skew_uy"), 2),
        ("Kn bins 9-10", centre_value("profiles/Kn"), 3),
        ("Kn formula", centre_value("profiles/Kn_enskog"), 3),
        ("momentum balance", lambda v, p: v["momentum_balance"], 3),
        ("energy balance", lambda v, p: v["energy_balance"], 3)]),
    "fig2-3-dissipation": ("collisions.e_n", "e_n", [
        ("ν bins 9-10", centre_value("profiles/nu"), 3),
        ("exc. kurt. u_x bin 1", at_bin("gaussianity/excess_kurtosis_x", 1), 2),
        ("skew u_x bin 5", at_bin("profiles/skew_ux", 5), 2),
        ("exc. kurt. u_x bin 9", at_bin("gaussianity/excess_kurtosis_x", 9), 2),
        ("α_x bin 9 (+)", at_bin("tails/alpha_x_pos", 9), 2),
        ("α_y bin 9 (+)", at_bin("tails/alpha_y_pos", 9), 2),
        ("α Gaussian", at_bin("tails/alpha_gaussian_x_pos", 9), 1),
        ("g order bin 9", at_bin("derived/g_order", 9), 3),
        ("C_xx < 0 beyond [d]", cxx_crossing, 1)]),
    "fig4-rough": ("system.area_fraction", "ν", [
        ("peak u_x bin 1 [σ]", at_bin("derived/mode_ux", 1), 2),
        ("skew u_x bin 1", at_bin("profiles/skew_ux", 1), 2),
        ("skew u_x bin 9", at_bin("profiles/skew_ux", 9), 2),
        ("largest exc. kurt. u_y", largest("gaussianity/excess_kurtosis_y"), 2),
        ("largest skew u_y", largest("profiles/skew_uy"), 2)]),
    "fig4-roughness": ("collisions.beta_w", "β_w", [
        ("skew u_x bin 1", at_bin("profiles/skew_ux", 1), 2),
        ("peak u_x bin 1 [σ]", at_bin("derived/mode_ux", 1), 2),
        ("skew c_x bin 1", at_bin("derived/skew_cx", 1), 2),
        ("exc. kurt. c_x bin 1", at_bin("derived/exkurt_cx", 1), 2)]),
    "fig2-alpha-density": ("system.area_fraction", "ν", [
        ("α_x bin 9 (+)", at_bin("tails/alpha_x_pos", 9), 2),
        ("α_y bin 9 (+)", at_bin("tails/alpha_y_pos", 9), 2),
        ("ν bins 9-10", centre_value("profiles/nu"), 3)]),
    "fig4-rough-tails": ("collisions.beta_w", "β_w", [
        ("α_x bin 9 (+)", at_bin("tails/alpha_x_pos", 9), 2),
        ("α_y bin 9 (+)", at_bin("tails/alpha_y_pos", 9), 2),
        ("ν bins 9-10", centre_value("profiles/nu"), 3)]),
    "fields-fine-bins": ("collisions.e_n", "e_n", [
        ("ν bins 17-20 of 36", lambda v, p: sum(v["profiles/nu"][16:20]) / 4, 3)]),
}


def sweep_tables(points):
    out = []
    for sweep in FIGURE_SWEEPS:
        pts = points.get(sweep, [])
        if not pts or sweep not in SWEEP_TABLES:
            continue
        key, symbol, columns = SWEEP_TABLES[sweep]
        rows = [f"| {symbol} | replicas | " + " | ".join(c[0] for c in columns) + " |",
                "|---|---|" + "---|" * len(columns)]
        for p in sorted(pts, key=lambda p: p.param(key)):
            cells = []
            for _, fn, digits in columns:
                try:
                    cells.append(p.combined(lambda v, fn=fn, p=p: fn(v, p)).text(digits))
                except (KeyError, TypeError, IndexError, ValueError):
                    cells.append("n/a")
            rows.append(f"| {p.param(key):g} | {p.R} | " + " | ".join(cells) + " |")
        out.append(f"### {sweep}\n\n" + "\n".join(rows) + "\n")
    return "\n".join(out) if out else "_No results yet._"


def error_table(points):
    """Replica scatter against the single-run errors, for the quantities a referee asks about."""
    rows = ["| point | quantity | replicas | replica mean ± replica error | mean single-run error | "
            "replica sd / single-run error |", "|---|---|---|---|---|---|"]
    picks = [("profiles/Ux", 9, "U_x bin 9"), ("profiles/T", 9, "T bin 9"), ("profiles/nu", 9, "ν bin 9"),
             ("gaussianity/excess_kurtosis_x", 9, "exc. kurt. u_x bin 9"),
             ("tails/alpha_x_pos", 9, "α_x bin 9 (+)"), ("momentum_balance", None, "momentum balance")]
    for sweep in FIGURE_SWEEPS:
        for p in points.get(sweep, []):
            for key, paper_bin, label in picks:
                if key not in p.replicas[0]["values"]:
                    continue
                s = p.stat(key, p.bin_at(paper_bin) if paper_bin else None)
                ratio = s.sd / s.single if s.single > 0 and math.isfinite(s.sd) else float("nan")
                rows.append(f"| {sweep}/{p.key} | {label} | {p.R} | {pm(s.mean, s.se, 3)} | "
                            f"{pm(s.single, None, 3)} | {pm(ratio, None, 2)} |")
    return "\n".join(rows) if len(rows) > 2 else "_No results yet._"


def wall_table(points):
    rows = ["| sweep | points | runs | core-minutes | collisions per particle per run (mean) |",
            "|---|---|---|---|---|"]
    total = 0.0
    for sweep in FIGURE_SWEEPS:
        pts = points.get(sweep, [])
        if not pts:
            continue
        secs = sum(r["values"].get("wall_seconds") or 0 for p in pts for r in p.replicas)
        cpp = [r["values"].get("collisions_per_particle") or 0 for p in pts for r in p.replicas]
        total += secs
        rows.append(f"| {sweep} | {len(pts)} | {len(cpp)} | {secs / 60:.1f} | {sum(cpp) / len(cpp):.3g} |")
    rows.append(f"| all | | | {total / 60:.1f} | |")
    return "\n".join(rows)


def history_section(claims):
    lines = []
    for c in claims["claims"]:
        notes = []
        if c.get("seen_before"):
            notes.append(f"- written {c['written']} after earlier numbers were seen: {c['seen_before']}")
        for h in c.get("history", []):
            notes.append(f"- changed {h['date']}: was \"{h['criterion']}\"; {h['reason']}")
        if notes:
            lines.append(f"**{c['id']}**\n" + "\n".join(notes) + "\n")
    return "\n".join(lines) if lines else "_No criterion has changed since it was written._"


def figures_commit(folder):
    try:
        with open(os.path.join(folder, "figures.json")) as f:
            return json.load(f).get("runs_commit")
    except (OSError, json.JSONDecodeError):
        return None


def figures_section(figures_dir, doc_dir, commit):
    """The figures gpf figures drew from the runs, two to a row, grouped by sweep; a sweep whose
    figures came from runs of another build than the results says so."""
    out = []
    for sweep in sorted(os.listdir(figures_dir)) if os.path.isdir(figures_dir) else []:
        folder = os.path.join(figures_dir, sweep)
        pngs = sorted(f for f in os.listdir(folder) if f.endswith(".png")) if os.path.isdir(folder) else []
        if pngs:
            drawn = figures_commit(folder)
            note = ("" if drawn and drawn == commit else
                    (f"_Drawn from runs of gpf {drawn}" if drawn else "_Drawn from runs of an earlier gpf build") + (", not from the runs "
                    "behind the results above; scripts/reproduce.sh redraws them._\n\n"))
            out.append(f"### {sweep}\n\n{note}<p>" + "\n".join(
                f'<img src="{os.path.relpath(os.path.join(folder, f), doc_dir)}" width="49%" '
                f'alt="{sweep}: {f[:-4]}">' for f in pngs) + "</p>\n")
    return "\n".join(out) if out else "_No figures yet: scripts/reproduce.sh draws them with gpf figures._"


def report(results_dir, claims_path, out_path, figures_dir, allow_dirty=False):
    with open(claims_path) as f:
        claims = json.load(f)
    points, files = load_results(results_dir)
    commits = sorted({c for _, c, _, _ in files})
    if len(commits) > 1:
        by = {c: [os.path.relpath(p, results_dir) for p, cc, _, _ in files if cc == c] for c in commits}
        fail("results files from different gpf builds: " +
             "; ".join(f"{c}: {', '.join(v)}" for c, v in by.items()))
    for path, commit, _, _ in files:
        if not allow_dirty and (commit == "unknown" or commit.endswith("-dirty")):
            fail(f"{path}: made by gpf {commit}, which no commit describes")
    ids = [c["id"] for c in claims["claims"]]
    missing = [i for i in ids if i not in EVALUATORS]
    if missing:
        fail(f"{claims_path}: claims without an evaluator in this script: {', '.join(missing)}")

    rows, tally, verdicts = [], {}, []
    for c in claims["claims"]:
        measured, verdict = EVALUATORS[c["id"]](points)
        verdicts.append(verdict)
        tally[verdict] = tally.get(verdict, 0) + 1
        rows.append(f"| {cell(c['id'])} | {cell(c['paper'])} | {cell(c['criterion'])} | "
                    f"{cell(measured)} | {cell(verdict)} |")
    doc_dir = os.path.dirname(os.path.abspath(out_path))
    file_rows = "\n".join(f"| {os.path.relpath(p, doc_dir)} | {c} | {r} | `{h[:16]}` |"
                          for p, c, r, h in files)
    made_by = (f"gpf at commit `{commits[0]}`" if commits else "no results yet")
    summary = ", ".join(f"{n} {v}" for v, n in sorted(tally.items()))
    differ = [c["id"] for c, v in zip(claims["claims"], verdicts) if v == agrees(False)]
    if differ:
        summary += "; where gpf and the paper differ: " + ", ".join(differ)
    return f"""# Reproducing Vijayakumar & Alam (2007) with gpf

Generated by `scripts/reproduction-report.py` from the results files in
[reproduction/results/](reproduction/results/) (made by {made_by}) and the claims file
[reproduction/claims.json](reproduction/claims.json), which states each claim's criterion; `ctest
-R reproduction_report` checks that this page is what they give. `scripts/reproduce.sh` runs the
sweeps (`scenes/fig*.toml` and the scenes named below, each point as {MIN_REPLICAS} or more
independent seeds) and makes the results files.

How to read it. A verdict is its claim's criterion and nothing else, evaluated on replica means;
"not judged" means the points the criterion needs have no results yet, or too few replicas.
Values are given as replica mean ± replica error (the standard deviation over the point's seeds
over √R) and, in brackets, the mean single-run error from blocking (docs/model.md#errors). Bins
are the paper's: 1 and 18 next to the walls, 9 and 10 at the centre; u_x = c_x − U_x(t) about the
bin's instantaneous mean, u_y = c_y, σ_i = √⟨u_i²⟩. α is the exponent of the positive tail of
P(u/σ) (the paper's reading) by least squares on log-log axes from 2.4σ, beside the
maximum-likelihood exponent above the u_min the Kolmogorov-Smirnov distance chooses.
With R = 4 replicas a replica error has R - 1 = 3 degrees of freedom: a difference of 3 errors
("significant" in the claims file) has a two-sided probability of about 0.06 by chance
(Student's t), not 0.003 as for a Gaussian.

Verdicts: {summary or 'none'}.

## Claims

| claim | the paper says | criterion | gpf measures | verdict |
|---|---|---|---|---|
""" + "\n".join(rows) + f"""

## Criteria written after numbers were seen, and changed criteria

{history_section(claims)}

## The points

Replica mean ± replica error of each point (single-run errors are in the results files).

{sweep_tables(points)}

## Replica errors against single-run errors

{error_table(points)}

## Wall time

{wall_table(points)}

## Figures

{figures_section(figures_dir, doc_dir, commits[0] if commits else None)}

## Results files

| file | gpf commit | replicas | sha256 |
|---|---|---|---|
{file_rows}
"""


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--results", default="docs/reproduction/results")
    ap.add_argument("--claims", default="docs/reproduction/claims.json")
    ap.add_argument("--out", default="docs/reproduction.md")
    ap.add_argument("--figures", default="docs/reproduction/figures",
                    help="folder of the figures, one sub-folder per sweep")
    ap.add_argument("--check", action="store_true", help="compare with --out instead of writing")
    ap.add_argument("--allow-dirty", action="store_true",
                    help="accept results of a build no commit describes (for trials and tests only)")
    args = ap.parse_args()
    text = report(args.results, args.claims, args.out, args.figures, args.allow_dirty)
    if args.check:
        try:
            with open(args.out) as f:
                same = f.read() == text
        except OSError:
            same = False
        if not same:
            fail(f"{args.out} is not what {args.results}/ and {args.claims} give: regenerate it with "
                 f"scripts/reproduction-report.py (and the results with scripts/reproduce.sh)")
        print(f"reproduction-report: {args.out} follows from {args.results}/ and {args.claims}")
        return
    tmp = args.out + ".partial"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
