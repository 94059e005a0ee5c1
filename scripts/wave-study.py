#!/usr/bin/python3
"""The density-wave study: how wavelength, speed and slugs scale with the channel's width.

  scripts/wave-study.py run [--out DIR] [-j N]     runs the points with gpf sweep (3 replicas)
  scripts/wave-study.py results [--out DIR]        gpf waves --json and summary.json of every run
                                                   -> docs/density-wave-study/results.json
  scripts/wave-study.py report [--check]           results.json -> docs/density-wave-study.md
                                                   (--check: fail if the two disagree)

Every number comes from gpf (`gpf waves RUN --json`, summary.json): this script runs the sweeps,
tabulates and applies the criteria written in the report's first section, and computes nothing
gpf computes. The replica statistics are the mean and the standard error of the mean over the
steady replicas that covered their transits.
"""
import argparse
import json
import math
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
GPF = os.environ.get("GPF_BINARY", os.path.join(ROOT, "build", "gpf"))
SCENE = os.path.join(ROOT, "scenes", "wave-study.toml")
RESULTS = os.path.join(ROOT, "docs", "density-wave-study", "results.json")
DOC = os.path.join(ROOT, "docs", "density-wave-study.md")

NU, L = 0.2, 380.0  # fixed across the widths: N = 4 nu W L / pi

# name, W, e_n, and what a point needs beyond the scene. The e_n = 0.99 control must come out
# without waves. The wider channels flow faster and take longer to become steady: with the
# scene's 5000 collisions per particle of warm-up their runs were not steady by the balances,
# and 40 times the time of the first 1000 did not reach 10 transits, so they warm up for 20000
# and may sample up to 200 times that time (the criteria of the report are the same for all).
POINTS = [
    ("W21", 21.0, 0.8, []),
    ("W31", 31.0, 0.8, []),
    ("W41", 41.0, 0.8, ["run.warmup=20000", "waves.transits_max_factor=200"]),
    ("W61", 61.0, 0.8, ["run.warmup=20000", "waves.transits_max_factor=200"]),
    ("W31-elastic", 31.0, 0.99, []),
]

# The criteria, fixed before the runs (the report prints them).
STEADY_TOLERANCE = 0.02  # |momentum_balance - 1|: steady within this
FLAT_ERRORS = 3.0        # a pattern's measure is flat if its two halves agree within this
AGREE_ERRORS = 3.0       # two speeds agree within this many combined errors


def particles(width):
    return int(round(4 * NU * width * L / math.pi))


def gpf(args, **kw):
    return subprocess.run([GPF] + args, check=True, **kw)


def run(out, jobs, quick, only):
    for name, width, e_n, more in POINTS:
        if only and name not in only:
            continue
        sets = [f"system.width={width}", f"system.particles={particles(width)}",
                f"collisions.e_n={e_n}"] + more
        if quick:  # the test's: tiny, short, 2 replicas
            sets = [f"system.width={width / 2}", f"system.particles={particles(width) // 8}",
                    f"collisions.e_n={e_n}", "run.warmup=200", "run.sample=300",
                    "run.replicas=2", "waves.transits=1", "waves.transits_max_factor=2"]
        args = ["sweep", SCENE, "--out", os.path.join(out, name), "-j", str(jobs), "--quiet"]
        for s in sets:
            args += ["--set", s]
        gpf(args)


def value(q):
    return None if q is None or not isinstance(q, dict) else q.get("value")


def error(q):
    return None if q is None or not isinstance(q, dict) else q.get("err")


def run_record(folder):
    """What the report needs of one run, as gpf wrote it."""
    summary = json.load(open(os.path.join(folder, "summary.json")))
    waves = json.loads(subprocess.run([GPF, "waves", os.path.join(folder, "run.h5"), "--json"],
                                      check=True, capture_output=True, text=True).stdout)
    band = waves["bands"][0]
    slugs = band.get("slug_states") or {}
    sampling = summary["sampling"]
    rec = {
        "seed": summary["seed"],
        "commit": summary.get("commit"),
        "particles": summary["particles"],
        "width": summary["width"],
        "length": summary["length"],
        "e_n": summary["scene"]["collisions"]["e_n"],
        "momentum_balance": summary.get("momentum_balance"),
        "sampling_time": sampling["time"],
        "transits": sampling.get("transits"),
        "transits_reached": sampling.get("transits_reached"),
        "class": band["class"],
        "slugs": band.get("slugs"),
        "coherence": value(band.get("coherence")),
        "S_max_over_noise": value(band.get("S_max_over_noise")),
        "wavelength": value(band.get("wavelength")),
        "rows_used": band["counts"]["rows_used"],
    }
    for key in ("phase_speed", "mean_flow", "kinematic_speed"):
        rec[key], rec[key + "_err"] = value(band.get(key)), error(band.get(key))
    for key in ("core_velocity", "shock_speed", "slug_nu", "gas_nu"):
        rec[key], rec[key + "_err"] = value(slugs.get(key)), error(slugs.get(key))
    rec["nature"] = slugs.get("nature")
    growth = band.get("growth") or {}
    # The dominant mode's S and the slugs per length in gpf's time windows, for the flatness test.
    k = (growth.get("k") or {}).get("values") or []
    S = (growth.get("S") or {}).get("values") or []
    wl = rec["wavelength"]
    if k and S and wl:
        ik = min(range(len(k)), key=lambda i: abs(k[i] - 2 * math.pi / wl))
        rec["S_dominant_windows"] = [row[ik] for row in S]
    rec["slugs_per_length_windows"] = (growth.get("slugs_per_length") or {}).get("values")
    return rec


def results(out):
    points = []
    for name, width, e_n, _ in POINTS:
        folder = os.path.join(out, name)
        runs = sorted(d for d in os.listdir(folder) if d.startswith("seed="))
        points.append({"name": name, "width": width, "e_n": e_n,
                       "runs": [run_record(os.path.join(folder, d)) for d in runs]})
    os.makedirs(os.path.dirname(RESULTS), exist_ok=True)
    with open(RESULTS, "w") as f:
        json.dump({"points": points}, f, indent=1)
        f.write("\n")


def flat(windows):
    """Whether a series over gpf's time windows has no trend: the means of its two halves agree
    within FLAT_ERRORS standard errors (the windows' scatter in each half). None: too short."""
    v = [x for x in (windows or []) if x is not None]
    if len(v) < 8:
        return None
    a, b = v[: len(v) // 2], v[len(v) // 2:]
    ma, ea, _ = mean_err(a)
    mb, eb, _ = mean_err(b)
    return abs(ma - mb) <= FLAT_ERRORS * math.hypot(ea, eb)


def pattern_flat(r):
    """The pattern has stopped changing: S of the dominant mode and the slugs per length flat."""
    tests = [flat(r.get("S_dominant_windows"))]
    if r.get("slugs"):
        tests.append(flat(r.get("slugs_per_length_windows")))
    return all(t is not False for t in tests)


def why_not(r):
    """Why a run enters no verdict ("" if it does): not steady by the balances or by the
    pattern, or its travelling wave not sampled for its transits."""
    mb = r["momentum_balance"]
    reasons = []
    if mb is None or abs(mb - 1) > STEADY_TOLERANCE:
        reasons.append(f"momentum balance {fmt(mb)}")
    if not pattern_flat(r):
        reasons.append("pattern still changing")
    if r["class"] == "travelling waves" and not r["transits_reached"]:
        reasons.append(f"{fmt(r['transits'], digits=3)} of 10 transits")
    return ", ".join(reasons)


def usable(r):
    """A run enters a verdict only if it was steady (balances and pattern) and covered its
    transits (or had no travelling wave to count them by)."""
    return why_not(r) == ""


def mean_err(values):
    v = [x for x in values if x is not None]
    if not v:
        return None, None, 0
    m = sum(v) / len(v)
    if len(v) < 2:
        return m, None, len(v)
    s = math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1))
    return m, s / math.sqrt(len(v)), len(v)


def fmt(x, e=None, digits=4):
    if x is None:
        return "-"
    text = f"{x:.{digits}g}"
    return text if e is None else f"{text} ± {e:.2g}"


def point_summary(p):
    good = [r for r in p["runs"] if usable(r)]
    classes = sorted({r["class"] for r in good})
    verdict = classes[0] if len(classes) == 1 else ("mixed: " + ", ".join(classes) if classes
                                                     else "no usable run")
    s = {"usable": len(good), "runs": len(p["runs"]), "verdict": verdict}
    for key in ("phase_speed", "mean_flow", "kinematic_speed", "core_velocity", "shock_speed",
                "wavelength", "coherence", "S_max_over_noise", "slug_nu", "gas_nu"):
        s[key] = mean_err([r[key] for r in good])
        errs = [r.get(key + "_err") for r in good if r.get(key + "_err") is not None]
        s[key + "_block"] = math.sqrt(sum(e * e for e in errs) / len(errs)) if errs else None
    return s


def explains(s, key):
    c, ce, _ = s["phase_speed"]
    x, xe, _ = s[key]
    if c is None or x is None or ce is None or xe is None:
        return None
    return abs(c - x) <= AGREE_ERRORS * math.hypot(ce, xe)


def report_text(data):
    out = []
    w = out.append
    w("# The density-wave study: width, replicas, transits")
    w("")
    w("**Generated** by `scripts/wave-study.py report` from "
      "[density-wave-study/results.json](density-wave-study/results.json) (what `gpf waves "
      "--json` and `summary.json` say of each run); `scripts/wave-study.py report --check` fails "
      "if the two disagree.")
    w("")
    commits = sorted({r["commit"] for p in data["points"] for r in p["runs"]})
    w("## Criteria, fixed before the runs")
    w("")
    w(f"- Each point is the channel of `scenes/wave-study.toml` (nu = {NU}, L = {L:g} d, walls "
      "beta_w = 0.9) at one width W and e_n, run as independent replicas (seeds 1, 2, 3). Each "
      "run warms up for 5000 collisions per particle, then samples 1000 and on until the whole "
      "width's travelling wave has crossed the box 10 times relative to the flow "
      "(`waves.transits = 10`; at most 40 times the time the 1000 took). W = 41 and 61 d warm "
      "up for 20000 and may sample up to 200 times that time: with 5000 and 40 their first "
      "runs were not steady by the balances or stopped short of 10 transits (the criteria "
      "below did not change).")
    w(f"- A run **enters a verdict** only if it is steady, by the balances (|momentum_balance - "
      f"1| <= {STEADY_TOLERANCE}) and by the pattern (in gpf's 16 time windows of the sampling, "
      "the dominant mode's S and, with slugs, the slugs per length have no trend: the means of "
      f"the two halves agree within {FLAT_ERRORS:g} standard errors), and covered its 10 "
      "transits (or has no travelling wave to count). Others are listed, marked, and enter "
      "nothing.")
    w("- The class of a run is gpf's own verdict for the whole width "
      "([model.md](model.md#density-waves): none, weak, structure, travelling waves). A point's "
      "verdict is the class all its usable runs share, else \"mixed\".")
    w("- Numbers of a point are the mean over its usable replicas ± the standard error of that "
      "mean (replica scatter / sqrt(n)); beside it the root-mean-square of the runs' own block "
      "errors, so that the two can be compared.")
    w(f"- A speed **explains** the phase speed c if it agrees with c within {AGREE_ERRORS:g} "
      "combined replica errors: the slug cores' material velocity (a moving cluster), the "
      "shock speed (j_slug - j_gas) / (nu_slug - nu_gas) of the measured states, or the "
      "kinematic speed dj/dnu.")
    w("")
    w(f"gpf built from commit(s) {', '.join(f'`{c}`' for c in commits)}.")
    w("")
    w("## Every run")
    w("")
    w("| point | seed | N | W (d) | e_n | momentum balance | sampling time | transits | class | "
      "coherence | S_max/S_noise | c | U | pattern flat | enters |")
    w("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for p in data["points"]:
        for r in p["runs"]:
            w(f"| {p['name']} | {r['seed']} | {r['particles']} | {r['width']:g} | {r['e_n']:g} | "
              f"{fmt(r['momentum_balance'])} | {fmt(r['sampling_time'])} | "
              f"{fmt(r['transits'], digits=3)} | {r['class']}{' + slugs' if r['slugs'] else ''} | "
              f"{fmt(r['coherence'], digits=3)} | {fmt(r['S_max_over_noise'], digits=3)} | "
              f"{fmt(r['phase_speed'], r['phase_speed_err'])} | "
              f"{fmt(r['mean_flow'], r['mean_flow_err'])} | "
              f"{'yes' if pattern_flat(r) else 'no'} | "
              f"{'yes' if usable(r) else 'no: ' + why_not(r)} |")
    w("")
    w("## Each point over its replicas")
    w("")
    w("| point | usable / runs | verdict | wavelength (d) | c | U | c_kin | core velocity | "
      "shock speed | block error of c (rms) |")
    w("|---|---|---|---|---|---|---|---|---|---|")
    summaries = []
    for p in data["points"]:
        s = point_summary(p)
        summaries.append((p, s))
        w(f"| {p['name']} | {s['usable']} / {s['runs']} | {s['verdict']} | "
          f"{fmt(*s['wavelength'][:2])} | {fmt(*s['phase_speed'][:2])} | "
          f"{fmt(*s['mean_flow'][:2])} | {fmt(*s['kinematic_speed'][:2])} | "
          f"{fmt(*s['core_velocity'][:2])} | {fmt(*s['shock_speed'][:2])} | "
          f"{fmt(s['phase_speed_block'], digits=2)} |")
    w("")
    w("## Verdicts")
    w("")
    for p, s in summaries:
        if s["usable"] == 0:
            w(f"- {p['name']}: no usable run; no verdict.")
            continue
        line = f"- {p['name']} (W = {p['width']:g} d, e_n = {p['e_n']:g}): {s['verdict']}"
        if s["verdict"] == "travelling waves":
            parts = []
            for key, label in (("core_velocity", "core velocity"), ("shock_speed", "shock speed"),
                               ("kinematic_speed", "c_kin")):
                e = explains(s, key)
                parts.append(f"{label} {'explains c' if e else ('does not' if e is False else 'n/a')}")
            line += "; " + ", ".join(parts)
            c, ce, _ = s["phase_speed"]
            if s["phase_speed_block"] is not None and ce is not None and ce > 0:
                line += (f"; replica error of c {ce:.2g} against rms block error "
                         f"{s['phase_speed_block']:.2g}")
        w(line + ".")
    w("")
    w("## What this study does not show")
    w("")
    none = [p["name"] for p, s in summaries if s["usable"] == 0]
    if none:
        w(f"- No verdict at {', '.join(none)}: their runs are listed above with the reason each "
          "enters nothing. Wider channels flow faster and take longer to become steady: a "
          "longer warm-up than this study gave them is needed there, and is not done.")
    w("- One length (L = 380 d, where the longest mode the box allows is the dominant one at "
      "W = 31 d): whether the wavelength is selected or set by the box, and when coarsening "
      "ends, is not decided here.")
    w("- Growth from a homogeneous start and the comparison with a linear stability analysis "
      "are not part of these runs (each starts sampling after its warm-up).")
    w("")
    return "\n".join(out) + "\n"


def report(check):
    data = json.load(open(RESULTS))
    text = report_text(data)
    if check:
        if not os.path.exists(DOC) or open(DOC).read() != text:
            sys.exit(f"wave-study: {DOC} is not what {RESULTS} gives: run "
                     "scripts/wave-study.py report")
        return
    with open(DOC, "w") as f:
        f.write(text)


def main():
    global RESULTS, DOC
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("what", choices=["run", "results", "report"])
    ap.add_argument("--out", default=os.path.join(ROOT, "renders", "wave-study"))
    ap.add_argument("-j", type=int, default=2)
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--quick", action="store_true", help="tiny runs, for the test")
    ap.add_argument("--points", default="", help="run only these points (comma-separated)")
    ap.add_argument("--results", default=RESULTS)
    ap.add_argument("--doc", default=DOC)
    a = ap.parse_args()
    RESULTS, DOC = a.results, a.doc
    if a.what == "run":
        run(a.out, a.j, a.quick, [p for p in a.points.split(",") if p])
    elif a.what == "results":
        results(a.out)
    else:
        report(a.check)


if __name__ == "__main__":
    main()
