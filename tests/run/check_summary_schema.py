#!/usr/bin/python3
"""summary.json has exactly the keys docs/file-format.md documents, each with its documented unit.

ctest runs it as the test `summary_schema` (GPF_BINARY names gpf): two tiny runs, a channel with
the density-wave field and a periodic box without gravity, and for each the keys of summary.json
(nested objects flattened to `a.b`, the elements of `waves` to `waves[].key`; the scene is one
key) against the table after "<!-- summary keys" in docs/file-format.md: every documented key
is there (`waves[]...` only in the run with [waves]), no undocumented key is, `units` names
exactly the documented keys with a unit, with the documented units, and no number lacks one;
the `_err_lower_bound` flags are booleans.
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

GPF = os.path.abspath(os.environ.get("GPF_BINARY", "build/gpf"))

CHANNEL = """name = "channel"
[system]
particles = 80
width = 9
area_fraction = 0.3
[run]
warmup = 20
sample = 300       # enough rows of the density-wave field for its analysis (8 blocks of 8)
[waves]
enabled = true
"""

BOX = """name = "box"
[system]
particles = 60
width = 8
area_fraction = 0.3
boundary_y = "periodic"
gravity = 0
[collisions]
e_n = 1
[run]
warmup = "auto"
steady_window = 10
warmup_max = 20
sample = 20
"""


def documented(doc):
    """{key: unit or None} from the table after the '<!-- summary keys' marker, and the keys
    whose meaning starts with "(optional)"."""
    lines = open(doc, encoding="utf-8").read().split("\n")
    start = next(i for i, l in enumerate(lines) if l.startswith("<!-- summary keys"))
    keys, optional = {}, set()
    for line in lines[start + 3:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip("|").split("|")]
        unit = None if cells[1] == "-" else cells[1]
        for k in re.findall(r"`([^`]+)`", cells[0]):
            keys[k] = unit
            if cells[2].startswith("(optional)"):
                optional.add(k)
    return keys, optional


def flatten(summary):
    """Every key of summary.json as a path, with its value."""
    out = {}
    for k, v in summary.items():
        if k in ("scene", "units"):
            out[k] = v
        elif k == "waves":
            for band in v:
                for kk, vv in band.items():
                    out[f"waves[].{kk}"] = vv
        elif isinstance(v, dict):
            for kk, vv in v.items():
                out[f"{k}.{kk}"] = vv
        else:
            out[k] = v
    return out


def check(name, summary, docs, optional, with_waves):
    problems = []
    got = flatten(summary)
    want = {k: u for k, u in docs.items() if with_waves or not k.startswith("waves[]")}
    for k in sorted(set(want) - set(got) - optional):
        problems.append(f"{name}: documented key {k} is missing")
    for k in sorted(set(got) - set(want)):
        problems.append(f"{name}: key {k} is not documented in docs/file-format.md")
    units = summary.get("units", {})
    want_units = {k: u for k, u in want.items() if u is not None}
    for k in sorted(set(want_units) - set(units)):
        problems.append(f"{name}: units has no entry for {k}")
    for k in sorted(set(units) - set(want_units)):
        problems.append(f"{name}: units names {k}, which has no documented unit")
    for k in sorted(set(units) & set(want_units)):
        if units[k] != want_units[k]:
            problems.append(f"{name}: units[{k}] = {units[k]!r}, documented {want_units[k]!r}")
    for k, v in got.items():
        if k in ("schema_version", "seed", "units", "scene"):
            continue
        if isinstance(v, (int, float)) and not isinstance(v, bool) and k not in units:
            problems.append(f"{name}: {k} is a number without a unit")
    for k, v in got.items():
        # Flags are booleans (null where the quantity is not defined), never 1.0 / 0.0.
        if k.endswith("_err_lower_bound") and not (v is None or isinstance(v, bool)):
            problems.append(f"{name}: {k} = {v!r} is not a boolean")
    if not any(k.endswith("_err_lower_bound") and isinstance(v, bool) for k, v in got.items()):
        problems.append(f"{name}: no _err_lower_bound flag is a boolean")
    if summary.get("schema_version") != 2:
        problems.append(f"{name}: schema_version {summary.get('schema_version')!r}, not 2")
    return problems


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--doc", default="docs/file-format.md")
    args = ap.parse_args()
    docs, optional = documented(args.doc)
    work = tempfile.mkdtemp(prefix="gpf-test-summary-schema-")
    problems, checked = [], 0
    try:
        for name, text, with_waves in (("channel", CHANNEL, True), ("box", BOX, False)):
            with open(os.path.join(work, name + ".toml"), "w") as f:
                f.write(text)
            r = subprocess.run([GPF, "run", name + ".toml", "--out", name, "--quiet"], cwd=work,
                               capture_output=True, text=True)
            if r.returncode != 0:
                problems.append(f"{name}: gpf run failed: {r.stderr}")
                continue
            with open(os.path.join(work, name, "summary.json")) as f:
                summary = json.load(f)
            p = check(name, summary, docs, optional, with_waves)
            checked += 1
            print(f"{'ok  ' if not p else 'FAIL'}  {name}: {len(flatten(summary))} keys, "
                  f"{len(summary.get('units', {}))} units")
            problems += p
    finally:
        shutil.rmtree(work, ignore_errors=True)
    for p in problems:
        print("  " + p)
    failed = 1 if problems else 0
    print(f"{checked - failed if checked else 0} passed, {failed if checked else 1} failed")
    return 1 if problems or not checked else 0


if __name__ == "__main__":
    sys.exit(main())
