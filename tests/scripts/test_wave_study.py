#!/usr/bin/python3
"""scripts/wave-study.py end to end on tiny runs, and its --check on the committed study.

ctest runs it as `wave_study` (GPF_BINARY names gpf): the study's points as tiny replicas
(`run --quick`), their results file and report; the report lists every run and applies its own
criteria (a run that is not steady enters no verdict); --check passes on the report just written
and fails once a number in the results file is edited; and the committed
docs/density-wave-study.md is what the committed results file gives.
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPT = os.path.join(ROOT, "scripts", "wave-study.py")
sys.path.insert(0, os.path.join(ROOT, "scripts"))


def study(*args):
    return subprocess.run(["/usr/bin/python3", SCRIPT, *args], capture_output=True, text=True)


def main():
    failures = []
    check = lambda ok, what: ok or failures.append(what)
    tmp = tempfile.mkdtemp(prefix="gpf-wave-study-")
    try:
        out, results, doc = (os.path.join(tmp, n) for n in ("runs", "results.json", "doc.md"))
        r = study("run", "--quick", "--out", out, "-j", "2")
        check(r.returncode == 0, f"run --quick failed: {r.stderr[-2000:]}")
        r = study("results", "--out", out, "--results", results)
        check(r.returncode == 0, f"results failed: {r.stderr[-2000:]}")
        r = study("report", "--results", results, "--doc", doc)
        check(r.returncode == 0, f"report failed: {r.stderr[-2000:]}")
        data = json.load(open(results))
        text = open(doc).read()
        runs = [run for p in data["points"] for run in p["runs"]]
        check(len(data["points"]) == 5 and all(len(p["runs"]) == 2 for p in data["points"]),
              "every point has its 2 quick replicas")
        rows = [l for l in text.splitlines() if l.startswith("| W")]
        check(len(rows) == len(runs) + len(data["points"]),
              f"one table row per run and per point ({len(rows)} rows)")
        # The criterion can say no: an unsteady run enters nothing.
        import importlib.util
        spec = importlib.util.spec_from_file_location("wave_study", SCRIPT)
        ws = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(ws)
        bad = dict(runs[0], momentum_balance=0.5)
        check(not ws.usable(bad), "a run with momentum_balance 0.5 is not usable")
        good = dict(runs[0], momentum_balance=1.0, transits_reached=True)
        check(ws.usable(good), "a steady run that covered its transits is usable")
        r = study("report", "--check", "--results", results, "--doc", doc)
        check(r.returncode == 0, "--check passes on the report just written")
        data["points"][0]["runs"][0]["momentum_balance"] = 0.123
        json.dump(data, open(results, "w"))
        r = study("report", "--check", "--results", results, "--doc", doc)
        check(r.returncode != 0, "--check fails once the results file is edited")
        if os.path.exists(os.path.join(ROOT, "docs", "density-wave-study", "results.json")):
            r = study("report", "--check")
            check(r.returncode == 0, f"committed study: {r.stderr.strip()}")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    for f in failures:
        print("FAIL", f)
    print("wave_study:", "ok" if not failures else f"{len(failures)} failures")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
