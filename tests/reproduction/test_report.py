#!/usr/bin/python3
"""The reproduction report follows from its committed results, and nothing else passes --check:

1. docs/reproduction.md is what scripts/reproduction-report.py makes of docs/reproduction/results/
   and claims.json (the committed report, checked as CI sees it).
2. The whole chain on a short real sweep: four seeds of a small dense, dissipative channel run by
   gpf sweep under the name of the paper's sweep, extracted by scripts/reproduction-results.py;
   the report judges the claims that need only that point (the plug) and leaves the others "not
   judged"; --check passes on what it wrote, and fails when one number of the results file is
   edited, when the file is said to come from another build, and when a results file of another
   build is added.

Needs GPF_BINARY (ctest sets it) and Debian's python3-h5py, python3-numpy.
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile

SOURCE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
REPORT = os.path.join(SOURCE, "scripts", "reproduction-report.py")
RESULTS = os.path.join(SOURCE, "scripts", "reproduction-results.py")
CLAIMS = os.path.join(SOURCE, "docs", "reproduction", "claims.json")

SCENE = """name = "fig2-3-dissipation"
[system]
particles = 240
width = 11.0
area_fraction = 0.56
seed = 1
[collisions]
e_n = 0.8
beta_w = 0.9
[run]
warmup = 1500
sample = 1500
[stats]
bins = 18
[sweep]
"system.seed" = [1, 2, 3, 4]
"""

failures = []


def check(condition, what):
    print(("ok   " if condition else "FAIL ") + what)
    if not condition:
        failures.append(what)


def run(args, **kw):
    return subprocess.run(args, capture_output=True, text=True, **kw)


def report(work, *extra):
    return run([sys.executable, REPORT, "--results", os.path.join(work, "results"), "--claims", CLAIMS,
                "--out", os.path.join(work, "reproduction.md"), "--figures",
                os.path.join(work, "figures"), "--allow-dirty", *extra])


def main():
    committed = run([sys.executable, REPORT, "--check"], cwd=SOURCE)
    check(committed.returncode == 0,
          "docs/reproduction.md follows from the committed results: " + (committed.stderr.strip() or "yes"))

    gpf = os.environ["GPF_BINARY"]
    with tempfile.TemporaryDirectory(prefix="gpf-report-") as work:
        if os.environ.get("GPF_KEEP"):
            work = os.environ["GPF_KEEP"]
            os.makedirs(work, exist_ok=True)
        with open(os.path.join(work, "scene.toml"), "w") as f:
            f.write(SCENE)
        sweep = run([gpf, "sweep", os.path.join(work, "scene.toml"), "--out",
                     os.path.join(work, "runs", "fig2-3-dissipation"), "-j", "2", "--quiet"])
        check(sweep.returncode == 0, "gpf sweep of four seeds: " + sweep.stderr.strip()[-300:])
        extract = run([sys.executable, RESULTS, "--runs", os.path.join(work, "runs"), "--out",
                       os.path.join(work, "results"), "--allow-dirty", "fig2-3-dissipation"])
        check(extract.returncode == 0, "reproduction-results.py: " + extract.stderr.strip())
        files = sorted(os.listdir(os.path.join(work, "results", "fig2-3-dissipation")))
        check(len(files) == 1, f"one results file for the one point of four seeds: {files}")
        path = os.path.join(work, "results", "fig2-3-dissipation", files[0])
        with open(path) as f:
            data = json.load(f)
        check([r["seed"] for r in data["replicas"]] == [1, 2, 3, 4], "the four seeds are its replicas")
        nus = [r["values"]["profiles/nu"][8] for r in data["replicas"]]
        check(len(set(nus)) == 4, f"the replicas differ (bin 9: {nus})")

        written = report(work)
        check(written.returncode == 0, "the report is written: " + written.stderr.strip())
        with open(os.path.join(work, "reproduction.md")) as f:
            text = f.read()
        plug = next((line for line in text.splitlines() if line.startswith("| fig3a-plug |")), "")
        check(plug.endswith("| agrees |") or plug.endswith("| **disagrees** |"),
              f"the plug claim, which needs only this point, is judged: {plug[-80:]}")
        gaussian = next((line for line in text.splitlines() if line.startswith("| fig1a-gaussian |")), "")
        check(gaussian.endswith("| not judged |"), "a claim without its points is not judged")
        check(report(work, "--check").returncode == 0, "--check passes on the report it wrote")

        original = open(path).read()
        data["replicas"][2]["values"]["profiles/nu"][8] += 0.01
        with open(path, "w") as f:
            json.dump(data, f)
        edited = report(work, "--check")
        check(edited.returncode != 0 and "is not what" in edited.stderr,
              "--check fails on an edited number: " + edited.stderr.strip())

        with open(path, "w") as f:
            f.write(original)
        check(report(work, "--check").returncode == 0, "--check passes again once it is restored")
        other = json.loads(original)
        other["commit"] = "0123456789ab"
        other["point"] = "other"
        with open(os.path.join(os.path.dirname(path), "other.json"), "w") as f:
            json.dump(other, f)
        mixed = report(work, "--check")
        check(mixed.returncode != 0 and "different gpf builds" in mixed.stderr,
              "--check fails when a results file came from another build: " + mixed.stderr.strip())
        os.remove(os.path.join(os.path.dirname(path), "other.json"))
        relabelled = json.loads(original)
        relabelled["commit"] = "0123456789ab"
        with open(path, "w") as f:
            json.dump(relabelled, f)
        check(report(work, "--check").returncode != 0,
              "--check fails when the results file claims another build than the report names")
    if failures:
        sys.exit(f"{len(failures)} check(s) failed")


if __name__ == "__main__":
    main()
